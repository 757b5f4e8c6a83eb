//! How an experiment ended beyond its numbers: whether any path gave an estimate at all (exit
//! code 3 when none did), and whether a solve hit its time limit (results then depend on the
//! machine's load).

use flatsense::experiment::PathResult;
use flatsense::plan::Status;
use std::fmt;

/// How many of the first error messages an all-paths-failed error quotes.
const QUOTED_ERRORS: usize = 3;

/// Every path of an experiment failed: no path has a method with a finite estimate. The CLI
/// exits with code 3 on it (code 2 is for bad input), after writing the run's folder, whose
/// `results.json` holds every path's error.
#[derive(Debug, Clone, PartialEq)]
pub struct AllPathsFailed {
    /// Number of paths.
    pub paths: usize,
    /// The first distinct error messages, `path <i>: <message>`.
    pub first_errors: Vec<String>,
}

impl fmt::Display for AllPathsFailed {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "every one of the {} paths failed: no method gave a finite estimate on any path", self.paths)?;
        if self.first_errors.is_empty() {
            return Ok(());
        }
        write!(f, "; first errors: {}", self.first_errors.join("; "))
    }
}

impl std::error::Error for AllPathsFailed {}

/// Whether path `p` has at least one method with a finite estimator result.
fn usable(p: &PathResult) -> bool {
    p.error.is_none() && p.methods.values().any(|m| m.estimators.values().flatten().any(|e| e.rms_final.is_finite()))
}

/// `Some` error when no path is usable ([`usable`]); it quotes the first distinct messages.
pub fn all_paths_failed(results: &[PathResult]) -> Option<AllPathsFailed> {
    if results.iter().any(usable) {
        return None;
    }
    let mut first_errors: Vec<String> = Vec::new();
    let mut messages: Vec<&str> = Vec::new();
    for p in results {
        let message = p.error.as_deref().or_else(|| p.methods.values().find_map(|m| m.message.as_deref()));
        if let Some(message) = message
            && !messages.contains(&message)
        {
            messages.push(message);
            first_errors.push(format!("path {}: {message}", p.index));
            if first_errors.len() == QUOTED_ERRORS {
                break;
            }
        }
    }
    Some(AllPathsFailed { paths: results.len(), first_errors })
}

/// The number of solves that ended at `solver.max_seconds`.
pub fn time_limited_solves(results: &[PathResult]) -> usize {
    results.iter().flat_map(|p| p.methods.values()).filter(|m| m.status == Status::TimeLimit).count()
}

/// The warning printed when [`time_limited_solves`] is not zero.
pub fn time_limit_warning(count: usize) -> String {
    format!(
        "warning: {count} solve{} stopped at solver.max_seconds (status time_limit): the results depend on the \
         machine's speed and load, and an identical run may differ; raise solver.max_seconds for reproducible \
         results",
        if count == 1 { "" } else { "s" }
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::BTreeMap;

    fn failed(index: usize, error: &str) -> PathResult {
        PathResult { index, methods: BTreeMap::new(), error: Some(error.to_owned()) }
    }

    #[test]
    fn all_failed_paths_quote_the_first_distinct_errors() {
        let results: Vec<PathResult> =
            vec![failed(0, "no feasible path"), failed(1, "no feasible path"), failed(2, "other")];
        let error = all_paths_failed(&results).expect("every path failed");
        assert_eq!(
            error.to_string(),
            "every one of the 3 paths failed: no method gave a finite estimate on any path; \
             first errors: path 0: no feasible path; path 2: other"
        );
        assert_eq!(all_paths_failed(&[]).map(|e| e.paths), Some(0));
        assert_eq!(time_limited_solves(&results), 0);
        assert!(time_limit_warning(1).starts_with("warning: 1 solve stopped"));
    }
}
