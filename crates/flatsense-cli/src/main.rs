//! `flatsense`: the command-line interface of the flatsense library.
//!
//! Every subcommand takes the scenario (a built-in name or a TOML path) as its first argument.
//! Errors print their chain of causes and exit with code 2; an experiment in which every path
//! failed exits with code 3 (its folder is still written: `results.json` holds the errors).

use clap::{Parser, Subcommand};
use flatsense_cli::commands;
use std::path::PathBuf;
use std::process::ExitCode;

/// Active sensing for differentially flat robots (AS and AS-FL Constructibility Gramians).
#[derive(Debug, Parser)]
#[command(name = "flatsense", version, about, after_help = EXIT_CODES)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Evaluate every Gramian method and the constraints of Problem 1 along a given path.
    Evaluate {
        /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
        scenario: String,
        /// plan file with `{"control_points": [[x, y], ...]}` (all L control points)
        #[arg(long)]
        plan: PathBuf,
        /// print one JSON object instead of tables
        #[arg(long)]
        json: bool,
        /// check the constraints on a grid this many times finer than the half-step samples too
        /// (`max_violation_fine`, `worst_constraint_fine`)
        #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..))]
        check_grid: u64,
    },
    /// Solve Problem 1 for one method from a random feasible start or a given initial guess.
    Plan {
        /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
        scenario: String,
        /// as, as-fl, as-fl-brunovsky or as-fl-corrected
        #[arg(long, default_value = "as-fl")]
        method: String,
        /// seed of the random initial guess (default: the scenario's experiment.seed)
        #[arg(long, conflicts_with = "initial_guess")]
        seed: Option<u64>,
        /// plan file used as the initial guess (all L control points)
        #[arg(long)]
        initial_guess: Option<PathBuf>,
        /// write the plan (JSON) here
        #[arg(long)]
        out: Option<PathBuf>,
        /// print one JSON object instead of a summary
        #[arg(long)]
        json: bool,
        /// draw the planned path, the initial guess, the markers and the box (SVG)
        #[arg(long)]
        svg: Option<PathBuf>,
    },
    /// Run the letter's Monte-Carlo experiment (Fig. 1).
    Experiment(commands::experiment::Args),
    /// Receding-horizon replanning from the running estimate, in closed loop, against the offline
    /// plan on the same noise: online.json, online.svg/png, information.svg/png
    Online(commands::online::Args),
    /// Combine the folders of `experiment --shard i/n` runs of one experiment into the folder one
    /// run would have written
    Merge {
        /// the merged run's folder (its parent must exist)
        out: PathBuf,
        /// the shards' folders, one per shard
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// replace an output folder that holds a different run, or files that are not a run
        #[arg(long)]
        force: bool,
    },
    /// Show or check scenarios.
    Scenario {
        #[command(subcommand)]
        action: ScenarioAction,
    },
}

#[derive(Debug, Subcommand)]
enum ScenarioAction {
    /// Print the fully resolved scenario (defaults filled in) as TOML.
    Show {
        /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
        scenario: String,
    },
    /// Validate a scenario file.
    Check {
        /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
        scenario: String,
    },
}

/// The exit codes, shown by `--help`.
const EXIT_CODES: &str = "Exit codes: 0 success; 2 an error (bad input, an output that cannot be written, \
a folder in use or holding another run); 3 an experiment in which every path failed (no finite \
estimate on any path; the folder is written and its results.json holds the errors).";

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Evaluate { scenario, plan, json, check_grid } => {
            commands::evaluate::run(&scenario, &plan, json, check_grid)
        }
        Command::Plan { scenario, method, seed, initial_guess, out, json, svg } => commands::plan::run(
            &scenario,
            &method,
            seed,
            initial_guess.as_deref(),
            out.as_deref(),
            json,
            svg.as_deref(),
        ),
        Command::Experiment(args) => commands::experiment::run(args),
        Command::Online(args) => commands::online::run(args),
        Command::Merge { out, dirs, force } => commands::experiment::merge(&out, &dirs, force),
        Command::Scenario { action } => match action {
            ScenarioAction::Show { scenario } => commands::scenario::show(&scenario),
            ScenarioAction::Check { scenario } => commands::scenario::check(&scenario),
        },
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            for cause in e.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            let all_failed = e.downcast_ref::<commands::experiment::AllPathsFailed>().is_some();
            ExitCode::from(if all_failed { 3 } else { 2 })
        }
    }
}
