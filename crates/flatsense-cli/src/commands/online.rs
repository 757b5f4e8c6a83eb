//! `flatsense online`: the offline plan, then the receding-horizon closed loop from the running
//! estimate, and the same start and noise without replanning; `online.json` and two figures.

use crate::commands::load;
use crate::commands::plan::box_of;
use crate::commands::{experiment::identity::slug, num};
use crate::figures::{information_figure, online_paths_figure};
use crate::output::{self, OutputFolder};
use anyhow::{Context, Result, bail};
use flatsense::estimate::{Control, ControlProtocol, EstimatorKind};
use flatsense::experiment::stats::{median, percentile};
use flatsense::online::{LoopRun, OnlineRun, OnlineSettings};
use flatsense::scenario::Scenario;
use flatsense::{InitialGuess, Method};
use serde_json::{Value, json};
use std::fs;
use std::io::ErrorKind;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `flatsense online`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
    pub scenario: String,
    /// as, as-fl, as-fl-brunovsky or as-fl-corrected
    #[arg(long, default_value = "as-fl")]
    pub method: String,
    /// replan every this many steps (default: the scenario's online.replan_every, 5)
    #[arg(long)]
    pub replan_every: Option<usize>,
    /// seed of the offline plan's random start and of the start and noise draws (default: the
    /// scenario's experiment.seed)
    #[arg(long)]
    pub seed: Option<u64>,
    /// output folder (default: results/<scenario name as a slug>-online-<seed>/); its parent must exist
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// print online.json's object on stdout instead of a summary
    #[arg(long)]
    pub json: bool,
    /// also solve every replan cold from a random start (not applied, not timed in the replan) to
    /// measure what the warm start saves: `cold` per replan, ratios under `timing`
    #[arg(long)]
    pub compare_cold: bool,
    /// replace an output folder that holds files other than an online run's
    #[arg(long)]
    pub force: bool,
}

/// The replan period: `--replan-every` (else `online.replan_every`), at least one step and at most
/// the horizon, on a horizon with at least as many steps as the spline has control points.
pub fn replan_period(s: &Scenario, flag: Option<usize>, steps: usize, control_points: usize) -> Result<usize> {
    let every = flag.unwrap_or(s.online.replan_every);
    let field = if flag.is_some() { "--replan-every" } else { "online.replan_every" };
    if every == 0 {
        bail!("{field} = 0: replanning needs a period of at least one step");
    }
    if every > steps {
        bail!("{field} = {every} is longer than the horizon ({steps} steps)");
    }
    if steps < control_points {
        bail!(
            "horizon.duration / horizon.step = {steps} steps: an online run needs at least as many steps as the \
             spline's {control_points} control points (spline.control_points)"
        );
    }
    Ok(every)
}

/// The settings of the run: the scenario's `[online]` and `[execution]`, the flags given.
fn settings(s: &Scenario, args: &Args, steps: usize, control_points: usize) -> Result<OnlineSettings> {
    let method: Method = args.method.parse().context("--method")?;
    let replan_every = replan_period(s, args.replan_every, steps, control_points)?;
    let Control::Tracking(law) = s.control_as(ControlProtocol::Tracking)? else {
        bail!("execution.poles: no tracking law");
    };
    let estimator: EstimatorKind = s.online.estimator.parse().context("online.estimator")?;
    Ok(OnlineSettings {
        method,
        replan_every,
        max_replan_seconds: s.online.max_replan_ms * 1e-3,
        replan_ftol_rel: s.online.ftol_rel,
        replan_constraint_tolerance: s.online.constraint_tolerance,
        max_replan_evaluations: s.online.max_replan_evaluations,
        estimator,
        law,
        truth: s.execution.truth,
        seed: args.seed.unwrap_or(s.experiment.seed),
        compare_cold: args.compare_cold,
    })
}

/// Runs the subcommand: every check on the inputs and the folder comes before the computation.
pub fn run(args: Args) -> Result<()> {
    let (s, problem) = load(&args.scenario)?;
    let settings = settings(&s, &args, problem.steps(), problem.control_point_count())?;
    let (dir, create_parent) = match &args.out {
        Some(dir) => (dir.clone(), false),
        None => (Path::new("results").join(format!("{}-online-{}", slug(&s.name), settings.seed)), true),
    };
    let folder = OutputFolder::claim("--out", &dir, create_parent)?;
    check_folder(&dir, args.force)?;
    let start = Instant::now();
    let offline = problem
        .plan(settings.method, InitialGuess::Random { seed: settings.seed, index: 0 })
        .context("the offline plan's initial guess")?;
    let offline_seconds = start.elapsed().as_secs_f64();
    let clock = Instant::now();
    let run = problem.online(&settings, &offline.control_points)?;
    let online_seconds = clock.elapsed().as_secs_f64();
    let value = online_json(&settings, &offline.control_points, &run, offline_seconds, online_seconds);
    folder.replace_with(|temp| write_files(temp, &s, &settings, &run, &value))?;
    if args.json {
        crate::outln!("{}", serde_json::to_string(&value)?);
    } else {
        print_summary(&s, &settings, &run, online_seconds, &dir);
    }
    Ok(())
}

/// Refuses, unless `force`, a non-empty folder without `online.json`.
fn check_folder(dir: &Path, force: bool) -> Result<()> {
    let mut entries = match fs::read_dir(dir) {
        Ok(entries) => entries,
        Err(e) if e.kind() == ErrorKind::NotFound => return Ok(()),
        Err(e) => bail!("--out {}: {e}", dir.display()),
    };
    if force || fs::symlink_metadata(dir.join("online.json")).is_ok() || entries.next().is_none() {
        return Ok(());
    }
    bail!(
        "--out {} is not empty and holds no online.json, so it is not a flatsense online folder; choose another \
         folder or pass --force to replace it",
        dir.display()
    )
}

fn loop_json(r: &LoopRun) -> Value {
    let steps: Vec<Value> = r
        .steps
        .iter()
        .map(|s| {
            json!({"time": s.time, "state": s.state, "estimate": s.estimate,
                   "covariance_eigenvalues": s.covariance_eigenvalues, "lambda_min_info": s.lambda_min_info()})
        })
        .collect();
    let replans: Vec<Value> = r
        .replans
        .iter()
        .map(|p| {
            json!({"time": p.time, "wall_ms": p.wall_ms, "evaluations": p.evaluations, "status": p.status,
                   "objective_before": p.objective_before, "objective_after": p.objective_after,
                   "applied": p.decision == flatsense::online::ReplanDecision::Applied,
                   "decision": p.decision.name(), "message": p.message,
                   "cold": p.cold.as_ref().map(|c| json!({"wall_ms": c.wall_ms, "evaluations": c.evaluations,
                                                          "status": c.status, "objective": c.objective}))})
        })
        .collect();
    let final_metrics = r.final_metrics.map(
        |m| json!({"rms_final": m.rms_final, "lambda_min_info": m.lambda_min_info, "tracking_error": m.tracking_error}),
    );
    json!({"steps": steps, "replans": replans, "final": final_metrics, "stopped": r.stopped,
           "plan_starts": r.plans.iter().map(|p| p.0).collect::<Vec<_>>()})
}

/// The object of `online.json` (its keys are a contract: add, never rename).
fn online_json(
    settings: &OnlineSettings,
    offline_points: &[Vec<f64>],
    run: &OnlineRun,
    offline_seconds: f64,
    online_seconds: f64,
) -> Value {
    let online = loop_json(&run.online);
    let offline = loop_json(&run.offline);
    let wall: Vec<f64> = run.online.replans.iter().map(|r| r.wall_ms).collect();
    let percentile = |q: f64| percentile(&wall, q);
    json!({
        "method": settings.method.name(),
        "replan_every": settings.replan_every,
        "estimator": settings.estimator.name(),
        "poles": settings.law.poles(),
        "truth": settings.truth.name(),
        "seed": settings.seed,
        "max_replan_ms": settings.max_replan_seconds * 1e3,
        "replan_ftol_rel": settings.replan_ftol_rel,
        "replan_constraint_tolerance": settings.replan_constraint_tolerance,
        "max_replan_evaluations": settings.max_replan_evaluations,
        "replans": online["replans"],
        "steps": online["steps"],
        "final": online["final"],
        "stopped": online["stopped"],
        "plan_starts": online["plan_starts"],
        "offline": {
            "rms_final": offline["final"]["rms_final"],
            "lambda_min_info": offline["final"]["lambda_min_info"],
            "tracking_error": offline["final"]["tracking_error"],
            "control_points": offline_points,
            "steps": offline["steps"],
            "stopped": offline["stopped"],
        },
        "timing": {
            "offline_plan_seconds": offline_seconds,
            "online_seconds": online_seconds,
            "replan_ms_median": percentile(0.5),
            "replan_ms_p99": percentile(0.99),
            "warm_evaluations_median": median(&evaluations(&run.online, false)),
            "cold_evaluations_median": median(&evaluations(&run.online, true)),
            "cold_ms_median": median(&run.online.replans.iter().filter_map(|r| Some(r.cold.as_ref()?.wall_ms)).collect::<Vec<_>>()),
        },
    })
}

/// The evaluations of the replans (warm) or of their cold solves.
fn evaluations(r: &LoopRun, cold: bool) -> Vec<f64> {
    let count =
        |p: &flatsense::online::Replan| if cold { Some(p.cold.as_ref()?.evaluations) } else { Some(p.evaluations) };
    r.replans.iter().filter_map(count).map(|e| e as f64).collect()
}

/// `lambda_min(P^-1)` against time, starting at 0 with the prior's.
fn information(r: &LoopRun) -> Vec<(f64, f64)> {
    r.steps.iter().map(|s| (s.time, s.lambda_min_info())).collect()
}

fn write_files(dir: &Path, s: &Scenario, settings: &OnlineSettings, run: &OnlineRun, value: &Value) -> Result<()> {
    let write = |name: &str, bytes: &[u8]| output::write_file("--out", &dir.join(name), bytes);
    write("online.json", format!("{}\n", serde_json::to_string_pretty(value)?).as_bytes())?;
    let plans: Vec<Vec<[f64; 2]>> = run.online.plans.iter().map(|p| p.1.clone()).collect();
    let executed: Vec<[f64; 2]> = run.online.steps.iter().map(|s| [s.state[0], s.state[1]]).collect();
    let paths = online_paths_figure(settings.method.name(), &plans, &executed, &s.sensor.markers, box_of(s))?;
    paths.write("--out", &dir.join("online.svg"), &dir.join("online.png"))?;
    let figure = information_figure(&information(&run.online), &information(&run.offline))?;
    figure.write("--out", &dir.join("information.svg"), &dir.join("information.png"))
}

fn print_summary(s: &Scenario, settings: &OnlineSettings, run: &OnlineRun, seconds: f64, dir: &Path) {
    let replans = &run.online.replans;
    let applied = replans.iter().filter(|r| r.decision == flatsense::online::ReplanDecision::Applied).count();
    let mut wall: Vec<f64> = replans.iter().map(|r| r.wall_ms).collect();
    wall.sort_by(f64::total_cmp);
    let median = wall.get(wall.len() / 2).copied().unwrap_or(f64::NAN);
    crate::outln!(
        "{} online {}: {} replans every {} steps, {applied} applied, median {} ms; {:.3} s wall (both runs)",
        s.name,
        settings.method,
        replans.len(),
        settings.replan_every,
        num(median),
        seconds
    );
    for (label, r) in [("online", &run.online), ("offline", &run.offline)] {
        match (&r.final_metrics, &r.stopped) {
            (Some(m), _) => crate::outln!(
                "{label:8} rms_final {}  lambda_min_info {}  tracking_error {} m",
                num(m.rms_final),
                num(m.lambda_min_info),
                num(m.tracking_error)
            ),
            (None, Some(why)) => crate::outln!("{label:8} stopped after {} steps: {why}", r.steps.len()),
            (None, None) => crate::outln!("{label:8} no final metrics"),
        }
    }
    crate::outln!("results in {}", dir.display());
}
