//! Running `flatsense experiment`: the output folder checked and locked first, the paths computed
//! in parallel, the whole folder written aside and renamed into place, then the summary.

use super::Args;
use super::args::{settings, threads};
use super::identity::{check_folder, default_folder};
use super::outcome::{all_paths_failed, time_limit_warning, time_limited_solves};
use super::record::{Run, command_line, cores, results_json};
use super::shard::{SHARD_FILE, Shard, ShardFile};
use super::study::Study;
use super::tables::{Cells, consistency_table, correlation_table, fig1_table, online_table, pairwise_table, panels};
use crate::commands::load;
use crate::figures::{PathSet, fig1, paths_figure};
use crate::output::{self, OutputFolder};
use crate::report::{Table, html_report, markdown_table};
use anyhow::Result;
use flatsense::estimate::{Control, EstimatorKind};
use flatsense::experiment::Reading;
use flatsense::problem::FINE_REFINEMENT;
use indicatif::{ProgressBar, ProgressStyle};
use std::path::Path;

/// Runs the subcommand. Every check that can fail on the inputs (counts, threads, the output
/// folder, its lock, the identity of a run already there) comes before the computation.
pub fn run(args: Args) -> Result<()> {
    let (s, problem) = load(&args.scenario)?;
    let settings = settings(&s, &args)?;
    let shard = args.shard.as_deref().map(|text| Shard::parse(text, settings.paths)).transpose()?;
    let threads = threads(&args)?;
    // each worker thread holds one planner's work memory
    let field = if args.threads.is_some() { "--threads" } else { "horizon.step" };
    flatsense::scenario::check_plan_memory(s.steps(), threads.min(settings.paths), field)?;
    let (dir, create_parent) = match &args.out {
        Some(dir) => (dir.clone(), false),
        None => {
            let dir = default_folder(&s, settings.seed);
            match shard {
                Some(sh) => {
                    (dir.with_file_name(format!("{}-shard-{}-of-{}", file_name(&dir), sh.index, sh.count)), true)
                }
                None => (dir, true),
            }
        }
    };
    let folder = OutputFolder::claim("--out", &dir, create_parent)?;
    let (_, identity, _, _) = Study::identities(&s, &settings, shard);
    check_folder("--out", &dir, &identity, args.force)?;
    let bar = ProgressBar::new(shard.map_or(settings.paths, |sh| sh.paths(settings.paths).len()) as u64);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {msg} [{bar:30}] {pos}/{len} paths, {elapsed} (eta {eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message(format!("{} experiment", s.name));
    let study = Study::compute(s, problem, settings, shard, threads, &|| bar.inc(1))?;
    bar.finish_and_clear();
    let run = study.view();
    folder.replace_with(|temp| write_files(temp, &run))?;
    print_summary(&run, folder.path());
    let time_limited = time_limited_solves(&study.results);
    if time_limited > 0 {
        eprintln!("{}", time_limit_warning(time_limited));
    }
    match all_paths_failed(&study.results) {
        Some(failed) => Err(failed.into()),
        None => Ok(()),
    }
}

/// `open_loop`, or `tracking (poles -1, -2)`.
fn control_label(control: &Control) -> String {
    match control {
        Control::OpenLoop => control.protocol().name().to_string(),
        Control::Tracking(law) => {
            let poles: Vec<String> = law.poles().iter().map(|p| format!("{p}")).collect();
            format!("{} (poles {})", control.protocol(), poles.join(", "))
        }
    }
}

/// The last component of `dir`, as text.
fn file_name(dir: &Path) -> String {
    dir.file_name().map_or_else(String::new, |n| n.to_string_lossy().into_owned())
}

/// Writes every file of the run into `dir` (the temporary folder); a shard's also `shard.json`.
pub fn write_files(dir: &Path, run: &Run<'_>) -> Result<()> {
    let (s, settings, summary) = (run.scenario, run.settings, run.summary);
    let write = |name: &str, bytes: &[u8]| output::write_file("--out", &dir.join(name), bytes);
    let letter = fig1_table(summary, &settings.methods, Reading::Letter);
    let same: Vec<(EstimatorKind, Cells)> =
        settings.estimators.iter().map(|&k| (k, fig1_table(summary, &settings.methods, Reading::With(k)))).collect();
    let n = s.robot.state_dim();
    let consistency = consistency_table(summary, &settings.methods, &settings.estimators, n, settings.runs);
    let pairwise = pairwise_table(summary, Reading::Letter);
    let correlation = correlation_table(summary, &settings.methods, &settings.estimators);
    let online = online_table(summary, &settings.methods, &settings.estimators);
    let online_md = if online.1.is_empty() {
        String::new()
    } else {
        format!(
            "## Online (replanned every {} steps from the estimate) against the offline plans, same paths and noise\n\n{}\n",
            settings.online.replan_every,
            markdown_table(&online.0, &online.1)
        )
    };
    let failed = format!(
        "Paths without a random feasible path: {}. Paths left out per method (no complete estimate): {}.",
        summary.failed_paths.len(),
        summary.excluded.iter().map(|(m, n)| format!("{} {n}", m.name())).collect::<Vec<_>>().join(", ")
    );
    let failed = format!(
        "{failed} Paths violating a constraint between the solver's samples (a grid {FINE_REFINEMENT} times finer): {}.",
        summary
            .infeasible_between_samples
            .iter()
            .map(|(m, n)| format!("{} {n}", m.name()))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let md = format!(
        "# {} experiment (letter Fig. 1)\n\n`{}` — {} x {} estimator runs, seed {}, truth {}, control {}, {} threads on {} cores, wall time {:.2} s.\n\n{}\n\n\
         ## Fig. 1 table, the letter's pairing (random and AS with `ekf`, AS-FL with `flat_ekf`)\n\n{}\n\
         {}\
         ## Consistency: NEES at t_f (n = {n} for a consistent filter), and tracking\n\n{}\n\
         {}\
         ## Which Gramian predicts the information: Spearman's rho of lambda_min(Gramian) against the filter's lambda_min(P^-1(t_f)) over the paths (first run)\n\n{}\n\
         ## Pairwise comparisons (letter pairing; p < 1e-4 shown as 0)\n\n{}\n",
        s.name,
        command_line(),
        paths_label(run),
        settings.runs,
        settings.seed,
        settings.truth,
        control_label(&settings.control),
        run.threads,
        cores(),
        run.wall,
        failed,
        markdown_table(&letter.0, &letter.1),
        same.iter()
            .map(|(k, t)| format!(
                "## Every path estimated with the same `{k}` (comparing paths, not filters)\n\n{}\n",
                markdown_table(&t.0, &t.1)
            ))
            .collect::<String>(),
        markdown_table(&consistency.0, &consistency.1),
        online_md,
        markdown_table(&correlation.0, &correlation.1),
        markdown_table(&pairwise.0, &pairwise.1),
    );
    let fig1 = fig1(&panels(summary, &settings.methods))?;
    fig1.write("--out", &dir.join("fig1.svg"), &dir.join("fig1.png"))?;
    let sets: Vec<PathSet> = settings
        .methods
        .iter()
        .map(|&m| PathSet {
            method: m.name().to_string(),
            paths: run.results.iter().filter_map(|p| p.methods.get(&m)).map(|r| positions(run, r)).collect(),
        })
        .collect();
    let bounds = crate::commands::plan::box_of(s);
    let paths = paths_figure(&sets, &s.sensor.markers, bounds)?;
    paths.write("--out", &dir.join("paths.svg"), &dir.join("paths.png"))?;
    let mut tables: Vec<Table> = vec![("Fig. 1 table, the letter's pairing".into(), letter.0, letter.1)];
    tables.extend(same.into_iter().map(|(k, t)| (format!("Every path estimated with {k}"), t.0, t.1)));
    tables.push(("Consistency: NEES at t_f, and tracking".into(), consistency.0, consistency.1));
    if !online.1.is_empty() {
        tables.push(("Online against the offline plans".into(), online.0, online.1));
    }
    tables.push(("Which Gramian predicts the information (Spearman's rho)".into(), correlation.0, correlation.1));
    tables.push(("Pairwise comparisons (letter pairing)".into(), pairwise.0, pairwise.1));
    let svgs = vec![
        ("Fig. 1: RMS of the final error, information, optimisation time".to_string(), fig1.svg),
        ("Every path per method".to_string(), paths.svg),
    ];
    let html = html_report(&format!("flatsense: {} experiment", s.name), &command_line(), cores(), &tables, &svgs);
    write("report.html", html.as_bytes())?;
    write("summary.md", md.as_bytes())?;
    write("results.csv", super::results_csv::results_csv(run).as_bytes())?;
    if let Some((shard, whole_run)) = run.shard {
        let file = ShardFile {
            run: whole_run.clone(),
            shard,
            scenario_toml: run.scenario_toml.to_string(),
            settings: settings.clone(),
            wall_seconds: run.wall,
            threads: run.threads,
            paths: run.results.to_vec(),
        };
        write(SHARD_FILE, format!("{}\n", serde_json::to_string(&file)?).as_bytes())?;
    }
    write("results.json", format!("{}\n", serde_json::to_string_pretty(&results_json(run))?).as_bytes())
}

/// The sampled positions of one method's path (none when it cannot be evaluated).
fn positions(run: &Run<'_>, r: &flatsense::experiment::MethodResult) -> Vec<[f64; 2]> {
    run.problem.evaluate(&r.control_points).map(|e| e.positions).unwrap_or_default()
}

/// `8 paths`, or for a shard `4 paths (shard 2/2 of the run's 8)`.
fn paths_label(run: &Run<'_>) -> String {
    match run.shard {
        Some((shard, _)) => {
            format!("{} paths (shard {} of the run's {})", run.results.len(), shard.label(), run.settings.paths)
        }
        None => format!("{} paths", run.settings.paths),
    }
}

/// The Fig. 1 table and a one-line account on stdout.
pub fn print_summary(run: &Run<'_>, dir: &Path) {
    let (header, rows) = fig1_table(run.summary, &run.settings.methods, Reading::Letter);
    crate::outln!("{}", markdown_table(&header, &rows).trim_end());
    crate::outln!(
        "\n{}: {} x {} runs in {:.2} s wall on {} threads; results in {}",
        run.scenario.name,
        paths_label(run),
        run.settings.runs,
        run.wall,
        run.threads,
        dir.display()
    );
}
