//! Upper bounds on the size of an experiment, checked before anything is allocated: a count of
//! paths or runs typed with a few digits too many must end with an error naming the field, not
//! with a failed multi-terabyte allocation or a capacity overflow.

use super::ScenarioError;

/// Most paths an experiment may have: far above any study (the letter uses 100), low enough
/// that the index arithmetic of the per-path random streams stays exact.
pub const MAX_PATHS: usize = 10_000_000;

/// Most estimator runs per path: each run is an estimator pass over the whole horizon, so
/// 10^5 runs of a single path already take hours; more is a typing error.
pub const MAX_RUNS: usize = 100_000;

/// Estimated memory one path costs until the experiment's files are written, in bytes: its
/// stored result (every method's control points, statuses and metrics), its share of
/// `results.json` as a JSON tree and as text, and its sampled positions and polylines for the
/// path figures (flatsense-cli). Measured: the peak resident memory of a unicycle experiment
/// with all five methods and one run grew by about 72 KB per path from 200 to 2000 paths
/// (`/usr/bin/time -f %M`); rounded up. So 100 000 paths (7.6 GiB) fit the fallback budget.
pub const BYTES_PER_PATH: u64 = 80 * 1024;

/// Most markers a range sensor may have: its noise covariance and whitening are dense `p x p`
/// matrices factored when the problem is built (`p^3 / 3` operations: ~0.3 s at 1000, minutes at
/// 5000).
pub const MAX_MARKERS: usize = 1000;

/// Estimated memory one planner (a solve's evaluator, its dual-number passes and the solver's
/// Jacobian) costs per step of the horizon, in bytes. Measured: the peak resident memory of
/// `flatsense plan` on the quadrotor (the larger robot) grew by about 9 KB per step from 100 to
/// 4000 steps (`/usr/bin/time -f %M`); rounded up.
pub const BYTES_PER_STEP: u64 = 12 * 1024;

/// Memory assumed available when `/proc/meminfo` cannot be read (8 GiB).
pub const FALLBACK_MEMORY_BUDGET: u64 = 8 * 1024 * 1024 * 1024;

/// The estimated memory of an experiment of `paths` paths, in bytes ([`BYTES_PER_PATH`] each).
pub fn experiment_memory_estimate(paths: usize) -> u64 {
    (paths as u64).saturating_mul(BYTES_PER_PATH)
}

/// The memory an experiment may use, in bytes: `MemAvailable` of `/proc/meminfo` where it can
/// be read (Linux), else [`FALLBACK_MEMORY_BUDGET`].
pub fn memory_budget() -> u64 {
    std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| mem_available(&text))
        .unwrap_or(FALLBACK_MEMORY_BUDGET)
}

/// The `MemAvailable:` line of a `/proc/meminfo` text, in bytes.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find_map(|line| line.strip_prefix("MemAvailable:"))?;
    let kib: u64 = line.trim().strip_suffix("kB")?.trim().parse().ok()?;
    kib.checked_mul(1024)
}

/// Checks an experiment of `paths` paths and `runs` estimator runs per path against
/// [`MAX_PATHS`], [`MAX_RUNS`] and the machine's memory ([`memory_budget`]); `field_paths` and
/// `field_runs` name the two counts in errors (`"--paths"`, `"experiment.paths"`).
///
/// Zero counts are left to the callers' own checks (they say "at least one").
pub fn check_experiment_size(
    paths: usize,
    runs: usize,
    field_paths: &str,
    field_runs: &str,
) -> Result<(), ScenarioError> {
    check_counts(paths, runs, (field_paths, field_runs))?;
    check_memory(paths, field_paths, memory_budget())
}

/// The two counts against their fixed limits.
fn check_counts(paths: usize, runs: usize, (field_paths, field_runs): (&str, &str)) -> Result<(), ScenarioError> {
    if paths > MAX_PATHS {
        let message = format!("= {paths} is more than the limit of {MAX_PATHS} paths");
        return Err(ScenarioError::Invalid { field: field_paths.to_owned(), message });
    }
    if runs > MAX_RUNS {
        let message = format!("= {runs} is more than the limit of {MAX_RUNS} estimator runs per path");
        return Err(ScenarioError::Invalid { field: field_runs.to_owned(), message });
    }
    Ok(())
}

/// The memory estimate of `paths` paths against `budget` bytes.
fn check_memory(paths: usize, field_paths: &str, budget: u64) -> Result<(), ScenarioError> {
    let estimate = experiment_memory_estimate(paths);
    if estimate < budget {
        return Ok(());
    }
    let message = format!(
        "= {paths} paths need an estimated {} MiB ({BYTES_PER_PATH} bytes per path), more than the {} MiB \
         of memory available",
        estimate / (1024 * 1024),
        budget / (1024 * 1024)
    );
    Err(ScenarioError::Invalid { field: field_paths.to_owned(), message })
}

/// Checks `workers` planners of a horizon of `steps` steps against the machine's memory
/// ([`BYTES_PER_STEP`] per step and planner); `field` names what sets the size in the error.
pub fn check_plan_memory(steps: usize, workers: usize, field: &str) -> Result<(), ScenarioError> {
    let estimate = (steps as u64).saturating_mul(BYTES_PER_STEP).saturating_mul(workers as u64);
    let budget = memory_budget();
    if estimate < budget {
        return Ok(());
    }
    let message = format!(
        "gives {workers} planner(s) of {steps} steps an estimated {} MiB ({BYTES_PER_STEP} bytes per step), more \
         than the {} MiB of memory available",
        estimate / (1024 * 1024),
        budget / (1024 * 1024)
    );
    Err(ScenarioError::Invalid { field: field.to_owned(), message })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_above_the_limits_name_their_field() {
        let error = check_counts(MAX_PATHS + 1, 1, ("--paths", "--runs")).unwrap_err();
        assert_eq!(error.to_string(), "--paths = 10000001 is more than the limit of 10000000 paths");
        let error = check_counts(1, usize::MAX, ("experiment.paths", "experiment.runs")).unwrap_err();
        assert_eq!(error.field(), Some("experiment.runs"));
        assert!(error.to_string().contains(&usize::MAX.to_string()), "{error}");
        assert!(check_counts(MAX_PATHS, MAX_RUNS, ("p", "r")).is_ok());
    }

    #[test]
    fn memory_check_compares_the_estimate_with_the_budget() {
        let budget = 1024 * BYTES_PER_PATH;
        assert!(check_memory(1023, "--paths", budget).is_ok());
        let error = check_memory(1024, "--paths", budget).unwrap_err();
        let message = error.to_string();
        assert!(message.starts_with("--paths = 1024 paths need an estimated 80 MiB"), "{message}");
        assert!(message.contains("more than the 80 MiB of memory available"), "{message}");
        assert_eq!(experiment_memory_estimate(usize::MAX), u64::MAX);
    }

    #[test]
    fn a_hundred_thousand_paths_fit_the_fallback_budget() {
        assert!(check_memory(100_000, "--paths", FALLBACK_MEMORY_BUDGET).is_ok());
    }

    #[test]
    fn planner_memory_grows_with_the_steps_and_the_workers() {
        assert!(check_plan_memory(100, 2, "horizon.step").is_ok());
        let error = check_plan_memory(usize::MAX / 2, 1, "horizon.step").unwrap_err();
        assert_eq!(error.field(), Some("horizon.step"));
        assert!(error.to_string().contains("bytes per step), more than the"), "{error}");
    }

    #[test]
    fn mem_available_reads_kib() {
        let text = "MemTotal:       24683536 kB\nMemFree: 1 kB\nMemAvailable:   23488920 kB\n";
        assert_eq!(mem_available(text), Some(23_488_920 * 1024));
        assert_eq!(mem_available("MemTotal: 5 kB\n"), None);
        assert_eq!(mem_available("MemAvailable: lots\n"), None);
    }
}
