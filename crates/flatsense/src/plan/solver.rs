//! A thin solver interface and its NLopt implementation (SLSQP by default; MMA, CCSAQ and
//! AUGLAG+SLSQP selectable), so that another backend (a pure-Rust one) can be added.

use super::status::Status;
use crate::problem::FEASIBILITY_TOLERANCE;
use crate::problem::{Algorithm, SolverConfig};
use std::cell::RefCell;
use std::time::Instant;

/// A smooth NLP: maximise `f(x)` subject to `g(x) <= 0` and `lower <= x <= upper`.
pub trait Nlp {
    /// Number of variables `n`.
    fn dimension(&self) -> usize;
    /// Number of inequality constraints `m`.
    fn constraint_count(&self) -> usize;
    /// Variable bounds `(lower, upper)`.
    fn bounds(&self) -> (Vec<f64>, Vec<f64>);
    /// Evaluates `f(x)` (returned), `g(x)` into `constraints`, and when asked the gradient of `f`
    /// (`n`) and the Jacobian of `g` (`m x n` row-major). `Err` when the point cannot be evaluated
    /// (singular path, non-finite value).
    fn evaluate(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        derivatives: Option<(&mut [f64], &mut [f64])>,
    ) -> Result<f64, String>;
    /// Like [`Self::evaluate`] with derivatives, but only the Jacobian rows that `select` picks:
    /// `select` receives every constraint value (once) and pushes the indices of the rows wanted
    /// onto its second argument (cleared), and row `k` of `jacobian` (`n` entries) is the
    /// gradient of the `k`-th of them. The default evaluates the whole Jacobian and copies those
    /// rows; an `Nlp` whose full Jacobian is costly to write overrides it.
    fn evaluate_selected(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        gradient: &mut [f64],
        select: &mut dyn FnMut(&[f64], &mut Vec<usize>),
        jacobian: &mut [f64],
    ) -> Result<f64, String> {
        let n = self.dimension();
        let mut full = vec![0.0; n * self.constraint_count()];
        let f = self.evaluate(x, constraints, Some((gradient, &mut full)))?;
        let mut rows = Vec::new();
        select(constraints, &mut rows);
        for (k, &i) in rows.iter().enumerate() {
            jacobian[k * n..(k + 1) * n].copy_from_slice(&full[i * n..(i + 1) * n]);
        }
        Ok(f)
    }
    /// A typical magnitude of each constraint (e.g. the width of the bound it encodes), in the
    /// constraint's units. When given, the solver may leave out the constraints that are far from
    /// active (`g_i < -SCREENING * scale_i`) and adds them back once they come close; `None` (the
    /// default) hands every constraint to the solver.
    fn constraint_scales(&self) -> Option<Vec<f64>> {
        None
    }
    /// Whether [`Self::evaluate`] without derivatives gives bit for bit the values (objective and
    /// constraints) of an evaluation with them, so that a solver may evaluate the values alone
    /// where it asks for no derivatives (SLSQP's line-search trial points, half of which it
    /// rejects) and the derivatives later at the same point. False by default.
    fn values_match_derivatives(&self) -> bool {
        false
    }
    /// Whether [`Self::evaluate`] without derivatives gives bit for bit the values of
    /// [`Self::evaluate_selected`] (for an adaptor that differentiates through it). False by
    /// default.
    fn values_match_selected(&self) -> bool {
        false
    }
}

/// Constraints with `g_i < -SCREENING * scale_i` at the current point are left out of the
/// solver's working set (see [`Nlp::constraint_scales`]).
pub const SCREENING: f64 = 0.1;

/// Rounds of working-set growth before every constraint is handed to the solver.
const SCREENING_ROUNDS: usize = 4;

/// What a solver returns: always a status and the best point it knows.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveOutcome {
    /// how the solve ended
    pub status: Status,
    /// the best feasible point found (the initial point if nothing better was feasible)
    pub x: Vec<f64>,
    /// `f(x)`
    pub objective: f64,
    /// largest `max(0, g_i(x))`
    pub max_violation: f64,
    /// objective evaluations used
    pub evaluations: usize,
    /// wall time, s
    pub seconds: f64,
    /// the last evaluation error, if any
    pub message: Option<String>,
}

/// A constrained NLP solver.
pub trait NlpSolver {
    /// Maximises `nlp` from `x0`.
    fn solve(&self, nlp: &mut dyn Nlp, x0: &[f64]) -> SolveOutcome;
}

/// NLopt (bundled 2.9.1) with the scenario's `[solver]` settings.
#[derive(Debug, Clone, PartialEq)]
pub struct NloptSolver {
    /// algorithm, tolerances and limits
    pub settings: SolverConfig,
}

struct Shared<'a> {
    nlp: &'a mut dyn Nlp,
    tolerance: f64,
    constraints: Vec<f64>,
    gradient: Vec<f64>,
    jacobian: Vec<f64>,
    evaluations: usize,
    best: Option<(Vec<f64>, f64, f64)>,
    message: Option<String>,
    cached_x: Vec<f64>,
    cached: Option<f64>,
    /// whether the cached point's gradient and Jacobian were computed
    cached_derivatives: bool,
    /// evaluate values alone where NLopt asks for no derivatives ([`Nlp::values_match_derivatives`])
    lazy: bool,
    /// objective scale `1 / |f(x0)|`: SLSQP starts from an identity Hessian, so an unscaled
    /// objective of ~100 with gradients of ~10 per metre would first jump ~10 m
    scale: f64,
}

impl Shared<'_> {
    /// Evaluates at `x` (with the derivatives when `derivatives` or when values alone could round
    /// differently) unless the cached point has what is asked; records the best feasible point.
    /// A point counts as one evaluation, whether its derivatives come at once or later.
    fn at(&mut self, x: &[f64], derivatives: bool) -> Option<f64> {
        let needed = derivatives || !self.lazy;
        let same = self.cached_x.as_slice() == x;
        if same && (self.cached_derivatives || !needed || self.cached.is_none()) {
            return self.cached;
        }
        if !same {
            self.cached_x.clear();
            self.cached_x.extend_from_slice(x);
            self.evaluations += 1;
        }
        self.cached_derivatives = needed;
        let derivatives = needed.then_some((&mut self.gradient[..], &mut self.jacobian[..]));
        let result = self.nlp.evaluate(x, &mut self.constraints, derivatives);
        self.cached = match result {
            Ok(f) => {
                let violation = self.constraints.iter().fold(0.0f64, |a, &c| a.max(c));
                let better = self.best.as_ref().is_none_or(|b| f > b.1);
                if violation <= self.tolerance && better {
                    self.best = Some((x.to_vec(), f, violation));
                }
                Some(f)
            }
            Err(e) => {
                self.message = Some(e);
                None
            }
        };
        self.cached
    }
}

fn algorithm(a: Algorithm) -> nlopt::Algorithm {
    match a {
        Algorithm::Slsqp => nlopt::Algorithm::Slsqp,
        Algorithm::Mma => nlopt::Algorithm::Mma,
        Algorithm::Ccsaq => nlopt::Algorithm::Ccsaq,
        Algorithm::Auglag => nlopt::Algorithm::Auglag,
    }
}

impl NlpSolver for NloptSolver {
    /// Runs NLopt on the raw objective. When that ends without improving on the start by 0.1 %
    /// (SLSQP's first quasi-Newton step from an identity Hessian can overshoot into a region it
    /// does not come back from, or its merit function settles on a feasible point worse than the
    /// start), it runs again from the best point with the objective scaled to 10 there (shorter
    /// first steps), then, if still stalled, with CCSAQ (conservative, feasible, monotone
    /// iterations). The best result is kept; evaluations and time add up.
    ///
    /// With [`Nlp::constraint_scales`], NLopt sees only the working set of constraints near
    /// activity (SLSQP's least-squares subproblem costs grow with their number: ~1800 rows, most
    /// of them far inside the state box, took ~40 % of a solve); after each run the constraints
    /// that came close at its final point join the set and it runs again from the best point, up
    /// to a last run with all of them. The best point is always feasible for *every* constraint.
    fn solve(&self, nlp: &mut dyn Nlp, x0: &[f64]) -> SolveOutcome {
        let m = nlp.constraint_count();
        let scales = nlp.constraint_scales().unwrap_or_default();
        let mut working = if scales.len() == m {
            let mut values = vec![0.0; m];
            match nlp.evaluate(x0, &mut values, None) {
                Ok(_) => initial_working_set(&values, &scales),
                Err(_) => (0..m).collect(),
            }
        } else {
            (0..m).collect()
        };
        let scales = if scales.len() == m { scales } else { vec![f64::INFINITY; m] };
        let first = self.screened(nlp, x0, None, self.settings.algorithm, &mut working, &scales);
        let f0 = first.initial_objective;
        let mut best = first.outcome;
        if !f0.is_finite() || f0 == 0.0 || best.status == Status::Infeasible {
            return best;
        }
        let fallbacks = [(Some(10.0 / f0.abs()), self.settings.algorithm), (None, Algorithm::Ccsaq)];
        for (scale, algorithm) in fallbacks {
            let stalled = best.objective.is_nan() || best.objective <= f0 + 1e-3 * f0.abs();
            if !stalled {
                break;
            }
            let next = self.screened(nlp, &best.x, scale, algorithm, &mut working, &scales).outcome;
            let (evaluations, seconds) = (best.evaluations + next.evaluations, best.seconds + next.seconds);
            let message = best.message.clone();
            if next.objective > best.objective {
                best = next;
            }
            best.evaluations = evaluations;
            best.seconds = seconds;
            best.message = best.message.or(message);
        }
        best
    }
}

struct Attempt {
    outcome: SolveOutcome,
    initial_objective: f64,
    /// every constraint at NLopt's final point (empty if it could not be evaluated)
    end_constraints: Vec<f64>,
}

impl NloptSolver {
    /// Grows the working set of constraints until NLopt's final point keeps every left-out
    /// constraint far from active; the last round hands it all of them.
    fn screened(
        &self,
        nlp: &mut dyn Nlp,
        x0: &[f64],
        scale: Option<f64>,
        method: Algorithm,
        working: &mut Vec<usize>,
        scales: &[f64],
    ) -> Attempt {
        let m = nlp.constraint_count();
        let mut total: Option<Attempt> = None;
        let mut start = x0.to_vec();
        for round in 0..=SCREENING_ROUNDS {
            if round == SCREENING_ROUNDS {
                *working = (0..m).collect();
            }
            let mut attempt = self.attempt(nlp, &start, scale, method, working);
            if let Some(previous) = &total {
                attempt.outcome.evaluations += previous.outcome.evaluations;
                attempt.outcome.seconds += previous.outcome.seconds;
                attempt.initial_objective = previous.initial_objective;
                if attempt.outcome.message.is_none() {
                    attempt.outcome.message = previous.outcome.message.clone();
                }
            }
            let tolerance = self.settings.constraint_tolerance.max(1e-12).max(FEASIBILITY_TOLERANCE);
            let grown = grow(working, &attempt.end_constraints, scales, tolerance);
            let done = !grown || working.len() == m;
            start = attempt.outcome.x.clone();
            total = Some(attempt);
            if done {
                break;
            }
        }
        total.expect("at least one round")
    }

    fn attempt(
        &self,
        nlp: &mut dyn Nlp,
        x0: &[f64],
        scale: Option<f64>,
        method: Algorithm,
        working: &[usize],
    ) -> Attempt {
        let start = Instant::now();
        let n = nlp.dimension();
        let m = nlp.constraint_count();
        let mw = working.len();
        let (lower, upper) = nlp.bounds();
        let tolerance = self.settings.constraint_tolerance.max(1e-12);
        let lazy = nlp.values_match_derivatives();
        let shared = RefCell::new(Shared {
            nlp,
            // a point counts as feasible (for the best point returned) within the library's
            // feasibility tolerance; NLopt works to the tighter solver.constraint_tolerance
            tolerance: tolerance.max(FEASIBILITY_TOLERANCE),
            constraints: vec![0.0; m],
            gradient: vec![0.0; n],
            jacobian: vec![0.0; n * m],
            evaluations: 0,
            best: None,
            message: None,
            cached_x: Vec::new(),
            cached: None,
            cached_derivatives: false,
            lazy,
            scale: 1.0,
        });
        // NLopt minimises -f; a point that cannot be evaluated returns +inf, which SLSQP's line
        // search rejects.
        let objective = |x: &[f64], grad: Option<&mut [f64]>, s: &mut &RefCell<Shared>| -> f64 {
            let mut s = s.borrow_mut();
            let value = s.at(x, grad.is_some());
            if let Some(g) = grad {
                match value {
                    Some(_) => {
                        let scale = s.scale;
                        g.iter_mut().zip(&s.gradient).for_each(|(o, v)| *o = -v * scale)
                    }
                    None => g.fill(0.0),
                }
            }
            value.map_or(f64::INFINITY, |f| -f * s.scale)
        };
        let constraint = |out: &mut [f64], x: &[f64], grad: Option<&mut [f64]>, s: &mut &RefCell<Shared>| {
            let mut s = s.borrow_mut();
            let ok = s.at(x, grad.is_some()).is_some();
            if ok {
                for (o, &i) in out.iter_mut().zip(working) {
                    *o = s.constraints[i];
                }
            } else {
                out.fill(1e10);
            }
            if let Some(g) = grad {
                if ok {
                    for (row, &i) in g.chunks_mut(n).zip(working) {
                        row.copy_from_slice(&s.jacobian[i * n..(i + 1) * n]);
                    }
                } else {
                    g.fill(0.0);
                }
            }
        };
        let mut opt = nlopt::Nlopt::new(algorithm(method), n, objective, nlopt::Target::Minimize, &shared);
        let mut x = x0.to_vec();
        for (v, (lo, hi)) in x.iter_mut().zip(lower.iter().zip(&upper)) {
            *v = v.clamp(*lo, *hi);
        }
        let initial_objective = {
            let mut s = shared.borrow_mut();
            s.scale = scale.unwrap_or(1.0);
            s.at(&x, false).unwrap_or(f64::NAN)
        };
        // setting options only fails on invalid arguments, which validated settings exclude
        let _ = opt.set_lower_bounds(&lower);
        let _ = opt.set_upper_bounds(&upper);
        let _ = opt.set_ftol_rel(self.settings.ftol_rel);
        let _ = opt.set_xtol_rel(self.settings.xtol_rel);
        let _ = opt.set_maxeval(self.settings.evaluation_limit().min(u32::MAX as usize) as u32);
        let _ = opt.set_maxtime(self.settings.max_seconds);
        if matches!(method, Algorithm::Auglag) {
            let local = nlopt::Nlopt::new(
                nlopt::Algorithm::Slsqp,
                n,
                |_: &[f64], _: Option<&mut [f64]>, _: &mut ()| 0.0,
                nlopt::Target::Minimize,
                (),
            );
            let _ = opt.set_local_optimizer(local);
        }
        let tolerances = vec![tolerance; mw];
        let added = opt.add_inequality_mconstraint(mw, constraint, &shared, &tolerances);
        let result = if added.is_ok() { opt.optimize(&mut x) } else { Err((nlopt::FailState::InvalidArgs, 0.0)) };
        drop(opt);
        let mut s = shared.into_inner();
        // the solver's final point, if feasible and better, else the best feasible point seen
        let final_feasible = s.at(&x, false).is_some() && s.constraints.iter().all(|&c| c <= s.tolerance);
        let end_constraints = if s.cached.is_some() { s.constraints.clone() } else { Vec::new() };
        let (status, x, objective, max_violation) = match (result, s.best.take()) {
            (Ok((state, _)), Some((bx, bf, bv))) => {
                let status = match state {
                    nlopt::SuccessState::MaxEvalReached => Status::IterationLimit,
                    nlopt::SuccessState::MaxTimeReached => Status::TimeLimit,
                    _ => Status::Converged,
                };
                (status, bx, bf, bv)
            }
            // SLSQP's usual ending near an optimum; it counts as converged only when the point
            // NLopt ended at is feasible
            (Err((nlopt::FailState::RoundoffLimited, _)), Some((bx, bf, bv))) if final_feasible => {
                (Status::Converged, bx, bf, bv)
            }
            (Err(_), Some((bx, bf, bv))) => (Status::NumericalFailure, bx, bf, bv),
            (_, None) => {
                let f = s.cached.unwrap_or(f64::NAN);
                let v = s.constraints.iter().fold(0.0f64, |a, &c| a.max(c));
                (Status::Infeasible, x, f, v)
            }
        };
        let outcome = SolveOutcome {
            status,
            x,
            objective,
            max_violation,
            evaluations: s.evaluations,
            seconds: start.elapsed().as_secs_f64(),
            message: s.message,
        };
        Attempt { outcome, initial_objective, end_constraints }
    }
}

/// `g < -SCREENING * scale` (false for NaN: a constraint that cannot be judged stays in).
fn far_from_active(g: f64, scale: f64) -> bool {
    g < -SCREENING * scale
}

/// The constraints with `g_i >= -SCREENING * scale_i` (all of them without scales).
fn initial_working_set(constraints: &[f64], scales: &[f64]) -> Vec<usize> {
    if scales.len() != constraints.len() {
        return (0..constraints.len()).collect();
    }
    (0..constraints.len()).filter(|&i| !far_from_active(constraints[i], scales[i])).collect()
}

/// Adds to `working` the constraints that came close to active at NLopt's final point; true if
/// one of the left-out ones is violated there (beyond `tolerance`) or the point could not be
/// evaluated, so that the solve must go on with them. A final point that satisfies the left-out
/// constraints solves the full problem too: they are inactive there.
fn grow(working: &mut Vec<usize>, constraints: &[f64], scales: &[f64], tolerance: f64) -> bool {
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
