//! `flatsense experiment <scenario> [--paths N] [--seed S] [--runs M] [--methods random,as,as-fl,...]
//! [--threads K] [--out DIR] [--force]`: the letter's Monte-Carlo study (Fig. 1).

use super::load;
use crate::figures::{Bar, Panel, PathSet, fig1, paths_figure};
use crate::report::{Table, html_report, markdown_table, write_atomic};
use anyhow::{Context, Result, bail};
use flatsense::AnyProblem;
use flatsense::estimate::EstimatorKind;
use flatsense::experiment::stats::display_p_value;
use flatsense::experiment::{
    ExperimentSettings, MethodResult, Metric, PathMethod, PathResult, Reading, Summary, summarize, summary_key,
};
use flatsense::scenario::Scenario;
use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde_json::{Value, json};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `flatsense experiment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
    pub scenario: String,
    /// number of paths (default: the scenario's experiment.paths; 100 unicycle, 10 quadrotor)
    #[arg(long)]
    pub paths: Option<usize>,
    /// master seed (default: the scenario's experiment.seed)
    #[arg(long)]
    pub seed: Option<u64>,
    /// estimator runs per path (default: the scenario's experiment.runs, 20)
    #[arg(long)]
    pub runs: Option<usize>,
    /// comma-separated methods among random, as, as-fl, as-fl-brunovsky, as-fl-corrected
    #[arg(long, value_delimiter = ',')]
    pub methods: Option<Vec<String>>,
    /// worker threads (default: all cores); results do not depend on it
    #[arg(long)]
    pub threads: Option<usize>,
    /// output folder (default: results/<scenario>-<seed>/)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// overwrite an output folder that holds a different run
    #[arg(long)]
    pub force: bool,
}

fn settings(s: &Scenario, args: &Args) -> Result<ExperimentSettings> {
    let names = args.methods.clone().unwrap_or_else(|| s.experiment.methods.clone());
    if names.is_empty() {
        bail!("--methods is empty");
    }
    let mut methods = Vec::new();
    for name in &names {
        let m = PathMethod::parse(name.trim()).with_context(|| {
            format!("--methods: unknown method `{name}` (expected random, as, as-fl, as-fl-brunovsky, as-fl-corrected)")
        })?;
        if methods.contains(&m) {
            bail!("--methods: `{name}` is listed twice");
        }
        methods.push(m);
    }
    let paths = args.paths.unwrap_or_else(|| s.paths());
    let runs = args.runs.unwrap_or(s.experiment.runs);
    if paths == 0 {
        bail!("--paths = 0: at least one path is needed");
    }
    if runs == 0 {
        bail!("--runs = 0: at least one estimator run is needed");
    }
    Ok(ExperimentSettings { paths, runs, seed: args.seed.unwrap_or(s.experiment.seed), methods })
}

/// The identity of a run, stored in results.json to refuse overwriting another run's folder.
fn run_identity(s: &Scenario, settings: &ExperimentSettings) -> Value {
    json!({
        "scenario": s.name,
        "seed": settings.seed,
        "paths": settings.paths,
        "runs": settings.runs,
        "methods": settings.methods.iter().map(|m| m.name()).collect::<Vec<_>>(),
    })
}

fn check_out_dir(dir: &Path, identity: &Value, force: bool) -> Result<()> {
    let existing = dir.join("results.json");
    if force || !existing.exists() {
        return Ok(());
    }
    let text = std::fs::read_to_string(&existing).with_context(|| format!("cannot read {}", existing.display()))?;
    let same = serde_json::from_str::<Value>(&text).ok().and_then(|v| v.get("run").cloned()).as_ref() == Some(identity);
    if !same {
        bail!(
            "--out {} holds the results of a different run ({}); choose another folder or pass --force",
            dir.display(),
            existing.display()
        );
    }
    Ok(())
}

fn metrics_json(m: &Option<flatsense::experiment::EstimatorMetrics>) -> Value {
    match m {
        Some(m) => json!({
            "rms_final": m.rms_final,
            "rms_final_median": m.rms_final_median,
            "rms_position_final": m.rms_position_final,
            "lambda_min_info": m.lambda_min_info,
            "failed_runs": m.failed_runs,
        }),
        None => Value::Null,
    }
}

fn method_json(r: &MethodResult) -> Value {
    let mut v = json!({
        "control_points": r.control_points,
        "status": r.status.name(),
        "iterations": r.evaluations,
        "evaluations": r.evaluations,
        "solve_seconds": r.solve_seconds,
        "objective": r.objective,
        "lambda_min_gramian": r.lambda_min_gramian,
        "message": r.message,
    });
    for kind in EstimatorKind::ALL {
        v[kind.name()] = metrics_json(r.estimators.get(&kind).unwrap_or(&None));
    }
    v
}

fn summary_json(summary: &Summary) -> (Value, Value) {
    let mut methods = serde_json::Map::new();
    for (m, table) in &summary.methods {
        let mut t: serde_json::Map<String, Value> = table
            .iter()
            .map(|(k, ms)| (k.clone(), json!({"mean": ms.mean, "std": ms.std, "count": ms.count})))
            .collect();
        // the count is of objective evaluations; `iterations` is its former name, kept
        if let Some(v) = t.get(Metric::Evaluations.name()).cloned() {
            t.insert("evaluations".into(), v);
        }
        methods.insert(m.name().to_string(), Value::Object(t));
    }
    let comparisons = summary
        .comparisons
        .iter()
        .map(|c| {
            json!({
                "a": c.a.name(), "b": c.b.name(), "metric": c.metric.name(), "estimator": c.reading.name(),
                "improvement_percent": c.improvement_percent, "p_value": c.p_value,
            })
        })
        .collect();
    (Value::Object(methods), Value::Array(comparisons))
}

fn fmt_ms(summary: &Summary, m: PathMethod, key: &str) -> String {
    summary
        .methods
        .get(&m)
        .and_then(|t| t.get(key))
        .map_or("n/a".into(), |ms| format!("{:.4} ± {:.4}", ms.mean, ms.std))
}

fn comparison(summary: &Summary, a: PathMethod, b: PathMethod, metric: Metric, reading: Reading) -> (String, String) {
    summary.comparisons.iter().find(|c| c.a == a && c.b == b && c.metric == metric && c.reading == reading).map_or(
        ("".into(), "".into()),
        |c| {
            (
                c.improvement_percent.map_or("n/a".into(), |x| format!("{x:+.1} %")),
                c.p_value.map_or("n/a".into(), display_p_value),
            )
        },
    )
}

/// The Fig. 1 table for one reading of the estimator metrics.
fn fig1_table(summary: &Summary, methods: &[PathMethod], reading: Reading) -> (Vec<String>, Vec<Vec<String>>) {
    let header: Vec<String> = [
        "method",
        "estimator",
        "RMS(e_f)",
        "vs random",
        "p",
        "median RMS(e_f)",
        "λmin(P⁻¹(t_f))",
        "vs random",
        "p",
        "λmin(G_c) exact",
        "solve time (s)",
        "vs AS",
        "p",
    ]
    .map(String::from)
    .to_vec();
    let random = PathMethod::Random;
    let exact = PathMethod::Plan(flatsense::gramian::Method::As);
    let rows = methods
        .iter()
        .map(|&m| {
            let estimator = match reading {
                Reading::With(k) => k.name().to_string(),
                _ => m.letter_estimator().name().to_string(),
            };
            let (ri, rp) = if m == random {
                Default::default()
            } else {
                comparison(summary, m, random, Metric::RmsFinal, reading)
            };
            let (li, lp) = if m == random {
                Default::default()
            } else {
                comparison(summary, m, random, Metric::LambdaMinInfo, reading)
            };
            let (ti, tp) = if m == random || m == exact {
                Default::default()
            } else {
                comparison(summary, m, exact, Metric::SolveSeconds, Reading::Path)
            };
            vec![
                m.name().to_string(),
                estimator,
                fmt_ms(summary, m, &summary_key(Metric::RmsFinal, reading)),
                ri,
                rp,
                fmt_ms(summary, m, &summary_key(Metric::RmsFinalMedian, reading)),
                fmt_ms(summary, m, &summary_key(Metric::LambdaMinInfo, reading)),
                li,
                lp,
                fmt_ms(summary, m, Metric::LambdaMinGramian.name()),
                fmt_ms(summary, m, Metric::SolveSeconds.name()),
                ti,
                tp,
            ]
        })
        .collect();
    (header, rows)
}

fn pairwise_table(summary: &Summary, reading: Reading) -> (Vec<String>, Vec<Vec<String>>) {
    let header: Vec<String> =
        ["a", "b", "metric", "estimator", "improvement of a over b", "p (rank-sum)"].map(String::from).to_vec();
    let rows = summary
        .comparisons
        .iter()
        .filter(|c| c.reading == reading || c.reading == Reading::Path)
        .map(|c| {
            vec![
                c.a.name().to_string(),
                c.b.name().to_string(),
                c.metric.name().to_string(),
                c.reading.name().to_string(),
                c.improvement_percent.map_or("n/a".into(), |x| format!("{x:+.2} %")),
                c.p_value.map_or("n/a".into(), display_p_value),
            ]
        })
        .collect();
    (header, rows)
}

fn panels(summary: &Summary, methods: &[PathMethod]) -> Vec<Panel> {
    let random = PathMethod::Random;
    let exact = PathMethod::Plan(flatsense::gramian::Method::As);
    let bars = |metric: Metric, reading: Reading, against: PathMethod| -> Vec<Bar> {
        methods
            .iter()
            .filter(|&&m| metric != Metric::SolveSeconds || m != random)
            .map(|&m| {
                let ms = summary.methods.get(&m).and_then(|t| t.get(&summary_key(metric, reading)));
                let annotation = if m == against || (against == exact && m == random) {
                    None
                } else {
                    summary
                        .comparisons
                        .iter()
                        .find(|c| c.a == m && c.b == against && c.metric == metric && c.reading == reading)
                        .and_then(|c| c.improvement_percent)
                        .map(|x| format!("{x:+.1} %"))
                };
                Bar {
                    label: m.name().to_string(),
                    mean: ms.map_or(f64::NAN, |v| v.mean),
                    std: ms.map_or(f64::NAN, |v| v.std),
                    annotation,
                }
            })
            .collect()
    };
    vec![
        Panel {
            title: "RMS(e_f), letter pairing".into(),
            y_label: "RMS of the final error".into(),
            bars: bars(Metric::RmsFinal, Reading::Letter, random),
        },
        Panel {
            title: "λmin(P⁻¹(t_f)), letter pairing".into(),
            y_label: "smallest eigenvalue of the information".into(),
            bars: bars(Metric::LambdaMinInfo, Reading::Letter, random),
        },
        Panel {
            title: "optimisation time".into(),
            y_label: "solve time (s)".into(),
            bars: bars(Metric::SolveSeconds, Reading::Path, exact),
        },
    ]
}

fn positions(problem: &AnyProblem, r: &MethodResult) -> Vec<[f64; 2]> {
    problem.evaluate(&r.control_points).map(|e| e.positions).unwrap_or_default()
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<()> {
    let (s, problem) = load(&args.scenario)?;
    let settings = settings(&s, &args)?;
    let dir = args.out.clone().unwrap_or_else(|| PathBuf::from(format!("results/{}-{}", s.name, settings.seed)));
    let identity = run_identity(&s, &settings);
    check_out_dir(&dir, &identity, args.force)?;
    let threads = args.threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
    if threads == 0 {
        bail!("--threads = 0: at least one thread is needed");
    }
    let pool =
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("cannot start the worker threads")?;
    let bar = ProgressBar::new(settings.paths as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} paths, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} experiment", s.name));
    let start = Instant::now();
    let results: Vec<PathResult> = pool.install(|| {
        (0..settings.paths)
            .into_par_iter()
            .map(|i| {
                let r = problem.experiment_path(&settings, i);
                bar.inc(1);
                r
            })
            .collect()
    });
    bar.finish_and_clear();
    let wall = start.elapsed().as_secs_f64();
    let summary = summarize(&results, &settings.methods);
    write_outputs(&dir, &s, &problem, &settings, &identity, &results, &summary, wall, threads)?;
    print_summary(&s, &settings, &summary, wall, threads, &dir);
    Ok(())
}

fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

#[allow(clippy::too_many_arguments)]
fn write_outputs(
    dir: &Path,
    s: &Scenario,
    problem: &AnyProblem,
    settings: &ExperimentSettings,
    identity: &Value,
    results: &[PathResult],
    summary: &Summary,
    wall: f64,
    threads: usize,
) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    let (summary_value, comparisons) = summary_json(summary);
    let paths: Vec<Value> = results
        .iter()
        .map(|p| {
            let methods: serde_json::Map<String, Value> =
                p.methods.iter().map(|(m, r)| (m.name().to_string(), method_json(r))).collect();
            json!({"index": p.index, "methods": methods, "error": p.error})
        })
        .collect();
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results_json = json!({
        "scenario": s.name,
        "seed": settings.seed,
        "run": identity,
        "command": command_line(),
        "threads": threads,
        "cores": cores,
        "wall_seconds": wall,
        "failed_paths": summary.failed_paths,
        "excluded": summary.excluded.iter().map(|(m, n)| (m.name().to_string(), json!(n))).collect::<serde_json::Map<_, _>>(),
        "paths": paths,
        "summary": summary_value,
        "comparisons": comparisons,
    });
    let letter = fig1_table(summary, &settings.methods, Reading::Letter);
    let all_ekf = fig1_table(summary, &settings.methods, Reading::With(EstimatorKind::Ekf));
    let pairwise = pairwise_table(summary, Reading::Letter);
    let failed = format!(
        "Paths without a random feasible path: {}. Paths left out per method (no complete estimate): {}.",
        summary.failed_paths.len(),
        summary.excluded.iter().map(|(m, n)| format!("{} {n}", m.name())).collect::<Vec<_>>().join(", ")
    );
    let md = format!(
        "# {} experiment (letter Fig. 1)\n\n`{}` — {} paths x {} estimator runs, seed {}, {} threads on {} cores, wall time {:.2} s.\n\n{}\n\n\
         ## Fig. 1 table, the letter's pairing (random and AS with `ekf`, AS-FL with `flat_ekf`)\n\n{}\n\
         ## Every path estimated with the same `ekf` (comparing paths, not filters)\n\n{}\n\
         ## Pairwise comparisons (letter pairing; p < 1e-4 shown as 0)\n\n{}\n",
        s.name,
        command_line(),
        settings.paths,
        settings.runs,
        settings.seed,
        threads,
        cores,
        wall,
        failed,
        markdown_table(&letter.0, &letter.1),
        markdown_table(&all_ekf.0, &all_ekf.1),
        markdown_table(&pairwise.0, &pairwise.1),
    );
    let fig_panels = panels(summary, &settings.methods);
    fig1(&fig_panels, &dir.join("fig1.svg"), &dir.join("fig1.png"))?;
    let sets: Vec<PathSet> = settings
        .methods
        .iter()
        .map(|&m| PathSet {
            method: m.name().to_string(),
            paths: results.iter().filter_map(|p| p.methods.get(&m)).map(|r| positions(problem, r)).collect(),
        })
        .collect();
    let bounds = super::plan::box_of(s);
    paths_figure(&sets, &s.sensor.markers, bounds, &dir.join("paths.svg"), &dir.join("paths.png"))?;
    let tables: Vec<Table> = vec![
        ("Fig. 1 table, the letter's pairing".into(), letter.0, letter.1),
        ("Every path estimated with ekf".into(), all_ekf.0, all_ekf.1),
        ("Pairwise comparisons (letter pairing)".into(), pairwise.0, pairwise.1),
    ];
    let svgs = vec![
        (
            "Fig. 1: RMS of the final error, information, optimisation time".to_string(),
            std::fs::read_to_string(dir.join("fig1.svg"))?,
        ),
        ("Every path per method".to_string(), std::fs::read_to_string(dir.join("paths.svg"))?),
    ];
    let html = html_report(&format!("flatsense: {} experiment", s.name), &command_line(), cores, &tables, &svgs);
    write_atomic(&dir.join("report.html"), html.as_bytes())?;
    write_atomic(&dir.join("summary.md"), md.as_bytes())?;
    write_atomic(&dir.join("results.json"), format!("{}\n", serde_json::to_string_pretty(&results_json)?).as_bytes())?;
    Ok(())
}

fn print_summary(
    s: &Scenario,
    settings: &ExperimentSettings,
    summary: &Summary,
    wall: f64,
    threads: usize,
    dir: &Path,
) {
    let (header, rows) = fig1_table(summary, &settings.methods, Reading::Letter);
    crate::outln!("{}", markdown_table(&header, &rows).trim_end());
    crate::outln!(
        "\n{}: {} paths x {} runs in {:.2} s wall on {} threads; results in {}",
        s.name,
        settings.paths,
        settings.runs,
        wall,
        threads,
        dir.display()
    );
}
