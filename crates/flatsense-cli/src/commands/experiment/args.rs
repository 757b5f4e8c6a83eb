//! The arguments of `flatsense experiment` and the settings they resolve to, with every count
//! bounded before anything is allocated.

use anyhow::{Context, Result, bail};
use flatsense::estimate::{Control, ControlProtocol, EstimatorKind, TruthProtocol};
use flatsense::experiment::{ExperimentSettings, OnlineVariants, PathMethod};
use flatsense::scenario::{Scenario, check_experiment_size};
use std::path::PathBuf;

/// Most worker threads: far above the cores of any machine this runs on; a larger count is a
/// typing error that would only exhaust the thread stacks.
pub const MAX_THREADS: usize = 1024;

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
    /// comma-separated estimators among ekf, flat_ekf, flat_ekf_linearized, flat_ekf_applied, ukf
    /// (default: the scenario's experiment.estimators, ekf and flat_ekf)
    #[arg(long, value_delimiter = ',')]
    pub estimators: Option<Vec<String>>,
    /// where the truth and the estimate start: on_plan (the letter's) or perturbed (default: the
    /// scenario's execution.truth, on_plan)
    #[arg(long)]
    pub truth: Option<String>,
    /// how the truth receives its inputs: open_loop (the letter's) or tracking (the flat tracking
    /// law on each run's estimate, poles from execution.poles) (default: the scenario's
    /// execution.control, open_loop)
    #[arg(long)]
    pub control: Option<String>,
    /// add the online variant of every plan (`as-online`, `as-fl-online`, ...): the plan tracked
    /// and replanned from the running estimate on the same paths and noise; needs tracking
    /// control (--control tracking)
    #[arg(long)]
    pub online: bool,
    /// with --online: replan every this many steps (default: the scenario's online.replan_every, 5)
    #[arg(long)]
    pub replan_every: Option<usize>,
    /// compute only the i-th of n contiguous shares of the paths (1 <= i <= n), for a study spread
    /// over machines; `flatsense merge` combines the shards' folders
    #[arg(long, value_name = "i/n")]
    pub shard: Option<String>,
    /// worker threads (default: all cores, at most 1024); results do not depend on it
    #[arg(long)]
    pub threads: Option<usize>,
    /// output folder (default: results/<scenario name as a slug>-<seed>/); its parent must exist
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// replace an output folder that holds a different run, or files that are not a run
    #[arg(long)]
    pub force: bool,
}

/// The experiment's settings: the scenario's, overridden by the flags given.
pub fn settings(s: &Scenario, args: &Args) -> Result<ExperimentSettings> {
    let names = args.methods.clone().unwrap_or_else(|| s.experiment.methods.clone());
    let offline = |name: &str| PathMethod::parse(name).filter(|m| !matches!(m, PathMethod::Online(_)));
    if let Some(online) = names.iter().find(|n| PathMethod::parse(n.trim()).is_some() && offline(n.trim()).is_none()) {
        bail!(
            "--methods: `{online}` is an online variant, which --methods does not take (as experiment.methods \
             does not): pass --online (with --control tracking) to add the online variant of every plan"
        );
    }
    let methods = parsed("--methods", "method", &names, &PathMethod::NAMES, offline)?;
    let default = || EstimatorKind::DEFAULT.map(|k| k.name().to_string()).to_vec();
    let names = args.estimators.clone().or_else(|| s.experiment.estimators.clone()).unwrap_or_else(default);
    let parse = |name: &str| name.parse::<EstimatorKind>().ok();
    let estimators = parsed("--estimators", "estimator", &names, &EstimatorKind::NAMES, parse)?;
    let truth = match &args.truth {
        Some(name) => name.parse::<TruthProtocol>().map_err(|e| anyhow::anyhow!("--truth: {e}"))?,
        None => s.execution.truth,
    };
    let control = match &args.control {
        Some(name) => s.control_as(name.parse::<ControlProtocol>().map_err(|e| anyhow::anyhow!("--control: {e}"))?)?,
        None => s.control()?,
    };
    let paths = args.paths.unwrap_or_else(|| s.paths());
    let runs = args.runs.unwrap_or(s.experiment.runs);
    if paths == 0 {
        bail!("--paths = 0: at least one path is needed");
    }
    if runs == 0 {
        bail!("--runs = 0: at least one estimator run is needed");
    }
    // The scenario's own counts were checked when it was validated; a flag names itself.
    let field_paths = if args.paths.is_some() { "--paths" } else { "experiment.paths" };
    let field_runs = if args.runs.is_some() { "--runs" } else { "experiment.runs" };
    check_experiment_size(paths, runs, field_paths, field_runs)?;
    let seed = args.seed.unwrap_or(s.experiment.seed);
    let mut settings = ExperimentSettings {
        paths,
        runs,
        seed,
        methods,
        estimators,
        truth,
        control,
        online: OnlineVariants {
            replan_every: s.online.replan_every,
            replan_ftol_rel: s.online.ftol_rel,
            replan_constraint_tolerance: s.online.constraint_tolerance,
            max_replan_evaluations: s.online.max_replan_evaluations,
        },
    };
    online_variants(s, args, &mut settings)?;
    Ok(settings)
}

/// With `--online`: an online variant after the methods for each plan requested, replanning
/// every `--replan-every` (or `online.replan_every`) steps.
fn online_variants(s: &Scenario, args: &Args, settings: &mut ExperimentSettings) -> Result<()> {
    if !args.online {
        if let Some(k) = args.replan_every {
            bail!("--replan-every = {k} needs --online");
        }
        return Ok(());
    }
    if settings.control == Control::OpenLoop {
        let field = if args.control.is_some() { "--control" } else { "execution.control" };
        bail!(
            "--online: an online variant tracks its plans, but {field} = \"open_loop\"; pass --control tracking \
             (the offline plans are then tracked too, so that the two compare)"
        );
    }
    let plans: Vec<PathMethod> = settings.methods.iter().filter_map(|m| m.gramian()).map(PathMethod::Online).collect();
    if plans.is_empty() {
        bail!("--online: no plan to replan among the methods (only random)");
    }
    let every = crate::commands::online::replan_period(s, args.replan_every, s.steps(), s.spline.control_points)?;
    settings.online.replan_every = every;
    settings.methods.extend(plans);
    Ok(())
}

/// The entries of a comma-separated list `flag` of `what`s, each one of `known`, none repeated.
fn parsed<T: PartialEq>(
    flag: &str,
    what: &str,
    names: &[String],
    known: &[&str],
    parse: impl Fn(&str) -> Option<T>,
) -> Result<Vec<T>> {
    if names.is_empty() {
        bail!("{flag} is empty");
    }
    let mut out = Vec::new();
    for name in names {
        let entry = parse(name.trim())
            .with_context(|| format!("{flag}: unknown {what} `{name}` (expected {})", known.join(", ")))?;
        if out.contains(&entry) {
            bail!("{flag}: `{name}` is listed twice");
        }
        out.push(entry);
    }
    Ok(out)
}

/// The number of worker threads: `--threads`, else every core (up to [`MAX_THREADS`]).
pub fn threads(args: &Args) -> Result<usize> {
    let cores = || std::thread::available_parallelism().map_or(1, |n| n.get()).min(MAX_THREADS);
    let threads = args.threads.unwrap_or_else(cores);
    if threads == 0 {
        bail!("--threads = 0: at least one thread is needed");
    }
    if threads > MAX_THREADS {
        bail!("--threads = {threads} is more than the limit of {MAX_THREADS}");
    }
    Ok(threads)
}
