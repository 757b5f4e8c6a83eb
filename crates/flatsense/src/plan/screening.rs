//! The working set of constraint rows for `solver.constraint_rows = "screened"`: the rows far from
//! active at the current point are left out of NLopt's subproblem, and added back in rounds once
//! they come close, up to a last round with all of them.

/// Constraints with `g_i < -SCREENING * scale_i` at the current point are left out of the
/// solver's working set (see [`Nlp::constraint_scales`]).
pub const SCREENING: f64 = 0.1;

/// Rounds of working-set growth before every constraint is handed to the solver.
pub(super) const SCREENING_ROUNDS: usize = 4;

/// `g < -SCREENING * scale` (false for NaN: a constraint that cannot be judged stays in).
fn far_from_active(g: f64, scale: f64) -> bool {
    g < -SCREENING * scale
}

/// The constraints with `g_i >= -SCREENING * scale_i` (all of them without scales).
pub(super) fn initial_working_set(constraints: &[f64], scales: &[f64]) -> Vec<usize> {
    if scales.len() != constraints.len() {
        return (0..constraints.len()).collect();
    }
    (0..constraints.len()).filter(|&i| !far_from_active(constraints[i], scales[i])).collect()
}

/// Adds to `working` the constraints that came close to active at NLopt's final point; true if
/// one of the left-out ones is violated there (beyond `tolerance`) or the point could not be
/// evaluated, so that the solve must go on with them. A final point that satisfies the left-out
/// constraints solves the full problem too: they are inactive there.
pub(super) fn grow(working: &mut Vec<usize>, constraints: &[f64], scales: &[f64], tolerance: f64) -> bool {
    let m = scales.len();
    let mut inside = vec![false; m];
    for &i in working.iter() {
        inside[i] = true;
    }
    let mut violated = constraints.len() != m;
    for i in 0..m {
        let c = constraints.get(i).copied().unwrap_or(f64::NAN);
        if !inside[i] && !far_from_active(c, scales[i]) {
            working.push(i);
            violated |= c.is_nan() || c > tolerance;
        }
    }
    working.sort_unstable();
    violated
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_working_set_leaves_out_only_constraints_far_from_active() {
        // scales 10: a constraint at -1 or above is close (SCREENING = 0.1), -5 is far
        let scales = [10.0; 5];
        let values = [-5.0, -0.5, 0.3, f64::NAN, -1.0];
        assert_eq!(initial_working_set(&values, &scales), vec![1, 2, 3, 4]);
        // without scales every constraint is handed over
        assert_eq!(initial_working_set(&values, &[]), vec![0, 1, 2, 3, 4]);
    }

    #[test]
    fn the_working_set_grows_and_asks_for_another_round_only_on_a_violation() {
        let scales = [10.0; 4];
        // a left-out constraint came close but holds: it joins, no new round
        let mut working = vec![0, 1];
        assert!(!grow(&mut working, &[-3.0, -3.0, -0.5, -9.0], &scales, 1e-6));
        assert_eq!(working, vec![0, 1, 2]);
        // a left-out constraint is violated: it joins and the solve goes on
        assert!(grow(&mut working, &[-3.0, -3.0, -0.5, 0.2], &scales, 1e-6));
        assert_eq!(working, vec![0, 1, 2, 3]);
        // an end point that could not be evaluated: everything joins, another round
        let mut working = vec![1];
        assert!(grow(&mut working, &[], &scales, 1e-6));
        assert_eq!(working, vec![0, 1, 2, 3]);
    }
}
