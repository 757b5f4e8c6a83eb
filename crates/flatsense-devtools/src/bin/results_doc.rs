//! Regenerates the tables of `docs/results.md`: for each built-in robot, the letter's Fig. 1
//! metrics of every estimator under every execution protocol (truth x control), and which
//! Gramian predicts the information each filter achieves. Run from the repository root:
//! `cargo run --release -p flatsense-devtools --bin results_doc [paths]` (default: each
//! scenario's experiment.paths); the text between the markers of `docs/results.md` is replaced,
//! the prose around them kept.
use flatsense::AnyProblem;
use flatsense::estimate::{ControlProtocol, EstimatorKind, TruthProtocol};
use flatsense::experiment::correlation::CORRELATED_GRAMIANS;
use flatsense::experiment::stats::{mean_std, median};
use flatsense::experiment::summary::values;
use flatsense::experiment::{
    ExperimentSettings, Information, Metric, PathMethod, PathResult, Reading, Summary, summarize,
};
use flatsense::scenario::Scenario;
use rayon::prelude::*;
use std::fmt::Write as _;
use std::time::Instant;

const DOC: &str = "docs/results.md";
const BEGIN: &str = "<!-- results_doc: begin -->";
const END: &str = "<!-- results_doc: end -->";

/// How a column summarises its metric over the paths.
#[derive(Clone, Copy)]
enum Over {
    /// the mean (the letter's statistic)
    Mean,
    /// the median (robust to the few runs where a filter diverges without a non-finite number)
    Median,
}

/// The Fig. 1 columns: RMS(e_f) (each path's median over its runs) and lambda_min(P^-1) (first
/// run), means over the paths; the NEES (each path's mean over its runs) and the final tracking
/// error, medians over the paths.
const COLUMNS: [(Metric, &str, Over, usize); 4] = [
    (Metric::RmsFinalMedian, "RMS(e_f)", Over::Mean, 4),
    (Metric::LambdaMinInfo, "λ_min(P⁻¹)", Over::Mean, 1),
    (Metric::NeesFinal, "median NEES", Over::Median, 2),
    (Metric::TrackingErrorFinal, "median \\|p − p_plan\\|, m", Over::Median, 3),
];

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: Option<usize> = std::env::args().nth(1).map(|a| a.parse()).transpose()?;
    let mut out = String::new();
    for name in ["unicycle", "quadrotor"] {
        let scenario = Scenario::load(name)?;
        let problem = AnyProblem::from_scenario(&scenario)?;
        let paths = paths.unwrap_or_else(|| scenario.paths());
        let methods: Vec<PathMethod> = ["random", "as", "as-fl"].iter().filter_map(|m| PathMethod::parse(m)).collect();
        writeln!(
            out,
            "\n### {name} ({paths} paths x {} runs, seed {})\n",
            scenario.experiment.runs, scenario.experiment.seed
        )?;
        let mut pooled = Vec::new();
        for truth in TruthProtocol::ALL {
            for control in ControlProtocol::ALL {
                let settings = ExperimentSettings {
                    paths,
                    runs: scenario.experiment.runs,
                    seed: scenario.experiment.seed,
                    methods: methods.clone(),
                    estimators: EstimatorKind::ALL.to_vec(),
                    truth,
                    control: scenario.control_as(control)?,
                    online: Default::default(),
                };
                let start = Instant::now();
                let results: Vec<PathResult> =
                    (0..paths).into_par_iter().map(|i| problem.experiment_path(&settings, i)).collect();
                eprintln!("{name} {truth} {control}: {:.1} s", start.elapsed().as_secs_f64());
                let summary = summarize(&results, &methods, &settings.estimators);
                writeln!(out, "**truth `{truth}`, control `{control}`**\n")?;
                out.push_str(&fig1_table(&results, &methods));
                pooled.push((truth, control, summary));
            }
        }
        writeln!(out, "Spearman's rho over every path of the three methods ({} pairs each):\n", 3 * paths)?;
        out.push_str(&correlation_table(&pooled));
    }
    let doc = std::fs::read_to_string(DOC)?;
    let (Some(begin), Some(end)) = (doc.find(BEGIN), doc.find(END)) else {
        return Err(format!("{DOC} lacks the markers {BEGIN} and {END}").into());
    };
    let text = format!("{}{BEGIN}\n{out}\n{}", &doc[..begin], &doc[end..]);
    std::fs::write(DOC, text)?;
    Ok(())
}

/// One row per estimator, for each column one cell per method.
fn fig1_table(results: &[PathResult], methods: &[PathMethod]) -> String {
    let mut s = String::from("| estimator |");
    for (_, label, _, _) in COLUMNS {
        for m in methods {
            write!(s, " {label} {} |", m.name()).unwrap();
        }
    }
    s.push_str("\n|---|");
    s.push_str(&"---:|".repeat(COLUMNS.len() * methods.len()));
    s.push('\n');
    for kind in EstimatorKind::ALL {
        write!(s, "| `{kind}` |").unwrap();
        for (metric, _, over, digits) in COLUMNS {
            for &m in methods {
                let v = values(results, m, metric, Reading::With(kind));
                let statistic = match over {
                    Over::Mean => mean_std(&v).map(|ms| ms.mean),
                    Over::Median => median(&v),
                };
                match statistic {
                    Some(x) => write!(s, " {x:.digits$} |").unwrap(),
                    None => s.push_str(" n/a |"),
                }
            }
        }
        s.push('\n');
    }
    s.push('\n');
    s
}

/// Rows: protocol x Gramian; columns: each estimator's information (and, for the flat filters,
/// with the extension known); cells: rho pooled over the methods.
fn correlation_table(pooled: &[(TruthProtocol, ControlProtocol, Summary)]) -> String {
    let mut columns = Vec::new();
    for kind in EstimatorKind::ALL {
        columns.push((kind, Information::Filter));
        if kind.flat_propagation().is_some() {
            columns.push((kind, Information::KnownExtension));
        }
    }
    let mut s = String::from("| truth | control | Gramian |");
    for (kind, information) in &columns {
        match information {
            Information::Filter => write!(s, " `{kind}` |").unwrap(),
            Information::KnownExtension => write!(s, " `{kind}`, ext. known |").unwrap(),
        }
    }
    s.push_str("\n|---|---|---|");
    s.push_str(&"---:|".repeat(columns.len()));
    s.push('\n');
    for (truth, control, summary) in pooled {
        for gramian in CORRELATED_GRAMIANS {
            write!(s, "| {truth} | {control} | {} |", gramian.name()).unwrap();
            for &(kind, information) in &columns {
                let found = summary.correlations.iter().find(|c| {
                    c.paths.is_none() && c.gramian == gramian && c.estimator == kind && c.information == information
                });
                match found.and_then(|c| c.rho) {
                    Some(rho) => write!(s, " {rho:+.2} |").unwrap(),
                    None => s.push_str(" n/a |"),
                }
            }
            s.push('\n');
        }
    }
    s.push('\n');
    s
}
