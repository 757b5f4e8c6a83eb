//! [`NloptSolver`]: NLopt (bundled 2.9.1; SLSQP by default, MMA, CCSAQ and AUGLAG+SLSQP
//! selectable) driving an [`Nlp`], with its evaluation cache (one evaluation per point, values
//! alone at line-search points where they match), screening rounds and fallback runs.

use super::nlp::{Nlp, NlpSolver, SolveOutcome};
use super::screening::{SCREENING_ROUNDS, grow, initial_working_set};
use super::status::Status;
use crate::problem::FEASIBILITY_TOLERANCE;
use crate::problem::{Algorithm, SolverConfig};
use std::cell::RefCell;
use std::time::Instant;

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
