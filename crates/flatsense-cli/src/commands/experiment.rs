//! `flatsense experiment` (filled in with the Monte-Carlo study).

use anyhow::{Result, bail};

/// Arguments of `flatsense experiment`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// scenario: `unicycle`, `quadrotor` or a path to a TOML file
    pub scenario: String,
}

/// Runs the subcommand.
pub fn run(args: Args) -> Result<()> {
    bail!("experiment for `{}` is not implemented yet", args.scenario)
}
