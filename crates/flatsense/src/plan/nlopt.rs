//! [`NloptSolver`]: NLopt (bundled 2.9.1; SLSQP by default, MMA, CCSAQ and AUGLAG+SLSQP
//! selectable) driving an [`Nlp`], with its evaluation cache (one evaluation per point, values
//! alone at line-search points where they match) and screening rounds; its fallback runs are in
//! `fallback.rs`.

use super::budget::Budget;
use super::evaluation_cache::EvaluationCache;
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

fn algorithm(a: Algorithm) -> nlopt::Algorithm {
    match a {
        Algorithm::Slsqp => nlopt::Algorithm::Slsqp,
        Algorithm::Mma => nlopt::Algorithm::Mma,
        Algorithm::Ccsaq => nlopt::Algorithm::Ccsaq,
        Algorithm::Auglag => nlopt::Algorithm::Auglag,
    }
}

/// How one NLopt run is set up: the objective's scale (`None`: unscaled), the algorithm, the
/// most evaluations of each of its rounds (`None`: the budget's share of a run) and a trust
/// region (`Some(share)`: each variable within `share` of its range of the run's start).
#[derive(Debug, Clone, Copy)]
pub(super) struct RunSetup {
    pub(super) scale: Option<f64>,
    pub(super) method: Algorithm,
    pub(super) max_evaluations: Option<usize>,
    pub(super) trust: Option<f64>,
}

impl RunSetup {
    pub(super) fn new(scale: Option<f64>, method: Algorithm) -> Self {
        Self { scale, method, max_evaluations: None, trust: None }
    }
}

/// The constraint rows NLopt sees (`solver.constraint_rows = "screened"`), with each row's scale.
pub(super) struct WorkingSet {
    pub(super) rows: Vec<usize>,
    pub(super) scales: Vec<f64>,
}

impl NlpSolver for NloptSolver {
    /// Runs NLopt on the raw objective. When that ends without improving on the start by 0.1 %
    /// (SLSQP's first quasi-Newton step from an identity Hessian can overshoot into a region it
    /// does not come back from, or its merit function settles on a feasible point worse than the
    /// start), it runs again from the best point with the objective scaled to 10 there (shorter
    /// first steps), then, while still stalled, with a few CCSAQ steps (conservative, feasible,
    /// monotone) and the configured algorithm again from where they ended (see
    /// [`Self::rescue`]). The best result is kept; every run draws on the solve's one budget of
    /// evaluations and time (`solver.max_evaluations`, `solver.max_seconds`), and the solve
    /// never ends below its feasible start.
    ///
    /// With [`Nlp::constraint_scales`], NLopt sees only the working set of constraints near
    /// activity (SLSQP's least-squares subproblem costs grow with their number: ~1800 rows, most
    /// of them far inside the state box, took ~40 % of a solve); after each run the constraints
    /// that came close at its final point join the set and it runs again from the best point, up
    /// to a last run with all of them. The best point is always feasible for *every* constraint.
    fn solve(&self, nlp: &mut dyn Nlp, x0: &[f64]) -> SolveOutcome {
        let started = Instant::now();
        let mut budget = Budget::new(&self.settings, started);
        let (lower, upper) = nlp.bounds();
        let x0: Vec<f64> = x0.iter().zip(lower.iter().zip(&upper)).map(|(v, (lo, hi))| v.clamp(*lo, *hi)).collect();
        let m = nlp.constraint_count();
        let mut seed = EvaluationCache::new(nlp, self.feasibility_tolerance());
        // the start's evaluation chooses the working set and is the first run's first point
        let mut working = match nlp.constraint_scales().filter(|s| s.len() == m) {
            Some(scales) => {
                let rows = match seed.at(nlp, &x0, false) {
                    Some(_) => initial_working_set(&seed.constraints, &scales),
                    None => (0..m).collect(),
                };
                WorkingSet { rows, scales }
            }
            None => WorkingSet { rows: (0..m).collect(), scales: vec![f64::INFINITY; m] },
        };
        let setup = RunSetup::new(None, self.settings.algorithm);
        let first = self.screened(nlp, &x0, Some(seed), setup, &mut working, &mut budget);
        let (floor, start_evaluated) = (first.start, first.start_evaluated);
        let f0 = first.initial_objective;
        let mut best = first.outcome;
        if self.settings.rescue_stalls && f0.is_finite() && f0 != 0.0 && best.status != Status::Infeasible {
            self.rescue(nlp, f0, &mut best, &mut working, &mut budget);
        }
        let between_samples = self.refinements(nlp, &mut best, floor.map(|f| (&x0[..], f)), &mut working, &mut budget);
        // (a start the first run evaluated needs no second look)
        let floor = match start_evaluated {
            true => floor,
            false => feasible_value(nlp, &x0, self.feasibility_tolerance(), &mut best),
        };
        best.start_objective = floor.map(|(f, _)| f);
        if let Some((f, violation)) = floor
            && (best.objective < f || best.objective.is_nan())
            && nlp.refine(&x0).violation <= self.feasibility_tolerance()
        {
            // never below the feasible start (a run that could not evaluate its start), when the
            // start holds every bound between its samples too
            best.x = x0;
            best.objective = f;
            best.max_violation = violation;
        }
        if let Some(limit) = budget.spent
            && !matches!(best.status, Status::Infeasible | Status::NumericalFailure)
        {
            best.status = limit;
        }
        if let Some(message) = between_samples {
            best.status = Status::InfeasibleBetweenSamples;
            best.message = Some(message);
        }
        if best.status == Status::Converged {
            // errors at trial points the line searches stepped back from are not notes of a solve
            // that converged
            best.message = None;
        }
        best.seconds = started.elapsed().as_secs_f64();
        best
    }
}

/// The objective and largest constraint at `x` by values alone when feasible within `tolerance`
/// (counted on `outcome`): the floor of a solve whose first run could not evaluate its start.
fn feasible_value(nlp: &mut dyn Nlp, x: &[f64], tolerance: f64, outcome: &mut SolveOutcome) -> Option<(f64, f64)> {
    let mut constraints = vec![0.0; nlp.constraint_count()];
    outcome.evaluations += 1;
    let f = nlp.evaluate(x, &mut constraints, None).ok()?;
    let violation = constraints.iter().fold(0.0f64, |a, &c| a.max(c));
    (f.is_finite() && violation <= tolerance).then_some((f, violation))
}

pub(super) struct Attempt {
    pub(super) outcome: SolveOutcome,
    initial_objective: f64,
    /// the start's objective and largest constraint, when it could be evaluated and is feasible
    start: Option<(f64, f64)>,
    /// whether the run evaluated its start (feasible or not)
    start_evaluated: bool,
    /// every constraint at NLopt's final point (empty if it could not be evaluated)
    end_constraints: Vec<f64>,
    /// whether the budget left no room for the run
    skipped: bool,
    /// what the run costs the solve's budget
    charged: usize,
}

/// One NLopt run's shared state: the problem, its evaluations and the objective's scale.
struct Run<'a> {
    nlp: &'a mut dyn Nlp,
    cache: EvaluationCache,
    /// objective scale `1 / |f(x0)|`: SLSQP starts from an identity Hessian, so an unscaled
    /// objective of ~100 with gradients of ~10 per metre would first jump ~10 m
    scale: f64,
}

impl Run<'_> {
    fn at(&mut self, x: &[f64], derivatives: bool) -> Option<f64> {
        self.cache.at(self.nlp, x, derivatives)
    }
}

impl NloptSolver {
    /// A point counts as feasible (for the best point returned) within the library's feasibility
    /// tolerance; NLopt works to the tighter `solver.constraint_tolerance`.
    pub(super) fn feasibility_tolerance(&self) -> f64 {
        self.settings.constraint_tolerance.max(1e-12).max(FEASIBILITY_TOLERANCE)
    }

    /// Grows the working set of constraints until NLopt's final point keeps every left-out
    /// constraint far from active; the last round hands it all of them. The first round takes
    /// `seed` (the start already evaluated), the others start afresh.
    pub(super) fn screened(
        &self,
        nlp: &mut dyn Nlp,
        x0: &[f64],
        mut seed: Option<EvaluationCache>,
        setup: RunSetup,
        working: &mut WorkingSet,
        budget: &mut Budget,
    ) -> Attempt {
        let m = nlp.constraint_count();
        let mut total: Option<Attempt> = None;
        let mut start = x0.to_vec();
        for round in 0..=SCREENING_ROUNDS {
            if round == SCREENING_ROUNDS {
                working.rows = (0..m).collect();
            }
            let cache = seed.take().unwrap_or_else(|| EvaluationCache::new(nlp, self.feasibility_tolerance()));
            let mut attempt = match budget.next() {
                Ok((evaluations, seconds)) => {
                    let limits = (setup.max_evaluations.map_or(evaluations, |cap| cap.min(evaluations)), seconds);
                    self.attempt(nlp, cache, &start, setup, &working.rows, limits)
                }
                Err(limit) => skipped(&start, limit),
            };
            budget.charge(attempt.charged, attempt.outcome.status);
            if let Some(previous) = &total {
                attempt.outcome.evaluations += previous.outcome.evaluations;
                attempt.outcome.seconds += previous.outcome.seconds;
                attempt.initial_objective = previous.initial_objective;
                attempt.start = previous.start;
                attempt.start_evaluated = previous.start_evaluated;
                if attempt.outcome.message.is_none() {
                    attempt.outcome.message = previous.outcome.message.clone();
                }
                if attempt.skipped {
                    // a round the budget left no room for keeps the point of the round before
                    let (evaluations, seconds, status) =
                        (attempt.outcome.evaluations, attempt.outcome.seconds, attempt.outcome.status);
                    attempt.outcome = SolveOutcome { evaluations, seconds, status, ..previous.outcome.clone() };
                }
            }
            let tolerance = self.feasibility_tolerance();
            let grown = grow(&mut working.rows, &attempt.end_constraints, &working.scales, tolerance);
            let done = !grown || working.rows.len() == m || budget.spent.is_some();
            start = attempt.outcome.x.clone();
            total = Some(attempt);
            if done {
                break;
            }
        }
        total.expect("at least one round")
    }

    /// One NLopt run from `x0` on the rows `working`, within `(evaluations, seconds)`.
    fn attempt(
        &self,
        nlp: &mut dyn Nlp,
        cache: EvaluationCache,
        x0: &[f64],
        setup: RunSetup,
        working: &[usize],
        (max_evaluations, max_seconds): (usize, f64),
    ) -> Attempt {
        let start = Instant::now();
        let n = nlp.dimension();
        let mw = working.len();
        let (mut lower, mut upper) = nlp.bounds();
        if let Some(share) = setup.trust {
            for ((lo, hi), &x) in lower.iter_mut().zip(upper.iter_mut()).zip(x0) {
                let radius = share * (*hi - *lo);
                (*lo, *hi) = ((x - radius).max(*lo), (x + radius).min(*hi));
            }
        }
        let tolerance = self.settings.constraint_tolerance.max(1e-12);
        let shared = RefCell::new(Run { nlp, cache, scale: 1.0 });
        // NLopt minimises -f; a point that cannot be evaluated returns +inf, which SLSQP's line
        // search rejects.
        let objective = |x: &[f64], grad: Option<&mut [f64]>, s: &mut &RefCell<Run>| -> f64 {
            let mut s = s.borrow_mut();
            s.cache.requests += 1;
            let value = s.at(x, grad.is_some());
            if let Some(g) = grad {
                match value {
                    Some(_) => {
                        let scale = s.scale;
                        g.iter_mut().zip(&s.cache.gradient).for_each(|(o, v)| *o = -v * scale)
                    }
                    None => g.fill(0.0),
                }
            }
            value.map_or(f64::INFINITY, |f| -f * s.scale)
        };
        let constraint = |out: &mut [f64], x: &[f64], grad: Option<&mut [f64]>, s: &mut &RefCell<Run>| {
            let mut s = s.borrow_mut();
            let ok = s.at(x, grad.is_some()).is_some();
            if ok {
                for (o, &i) in out.iter_mut().zip(working) {
                    *o = s.cache.constraints[i];
                }
            } else {
                out.fill(1e10);
            }
            if let Some(g) = grad {
                if ok {
                    for (row, &i) in g.chunks_mut(n).zip(working) {
                        row.copy_from_slice(&s.cache.jacobian[i * n..(i + 1) * n]);
                    }
                } else {
                    g.fill(0.0);
                }
            }
        };
        let mut opt = nlopt::Nlopt::new(algorithm(setup.method), n, objective, nlopt::Target::Minimize, &shared);
        let mut x = x0.to_vec();
        for (v, (lo, hi)) in x.iter_mut().zip(lower.iter().zip(&upper)) {
            *v = v.clamp(*lo, *hi);
        }
        let (initial_objective, start_value, start_evaluated, unmovable) = {
            let mut s = shared.borrow_mut();
            s.scale = setup.scale.unwrap_or(1.0);
            let f = s.at(&x, false);
            let feasible = s.cache.cached_is_feasible();
            // an infeasible start's derivatives, which NLopt asks for first anyway: a violated
            // row that no variable moves leaves nothing to search
            let unmovable = match (f, feasible) {
                (Some(_), false) => {
                    s.at(&x, true);
                    s.cache.unmovable_violation(&lower, &upper)
                }
                _ => None,
            };
            if let Some((row, value)) = unmovable {
                let name = s.nlp.constraint_name(row).unwrap_or_else(|| format!("constraint {row}"));
                s.cache.message = Some(format!(
                    "{name} is violated by {value:e} at the start and no decision variable moves it: no point is feasible"
                ));
            }
            let start = f.filter(|_| feasible).map(|f| (f, s.cache.largest_constraint()));
            (f.unwrap_or(f64::NAN), start, f.is_some(), unmovable)
        };
        // setting options only fails on invalid arguments, which validated settings exclude
        let _ = opt.set_lower_bounds(&lower);
        let _ = opt.set_upper_bounds(&upper);
        let _ = opt.set_ftol_rel(self.settings.ftol_rel);
        let _ = opt.set_xtol_rel(self.settings.xtol_rel);
        let _ = opt.set_maxeval(max_evaluations.min(u32::MAX as usize) as u32);
        let _ = opt.set_maxtime(max_seconds);
        if matches!(setup.method, Algorithm::Auglag) {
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
        // NLopt's SLSQP evaluates no constraint at a point whose objective is not finite, so from
        // a start that cannot be evaluated it would read constraint values never written
        let result = match (added, start_evaluated && unmovable.is_none()) {
            (Ok(_), true) => opt.optimize(&mut x),
            (Ok(_), false) => Err((nlopt::FailState::Failure, f64::INFINITY)),
            (Err(_), _) => Err((nlopt::FailState::InvalidArgs, 0.0)),
        };
        drop(opt);
        let Run { nlp, mut cache, .. } = shared.into_inner();
        // the solver's final point, if feasible and better, else the best feasible point seen;
        // evaluated only within the budget (NLopt's last point is usually the cached one)
        let within = cache.evaluations < max_evaluations;
        let final_feasible =
            (within && cache.at(nlp, &x, false).is_some() || cache.cached.is_some()) && cache.cached_is_feasible();
        let end_constraints = if cache.cached.is_some() { cache.constraints.clone() } else { Vec::new() };
        let (status, x, objective, max_violation) = match (result, cache.best.take()) {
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
            // points were evaluated but none was feasible; or none could be evaluated at all,
            // which is numerical trouble (a non-finite Gramian), not infeasibility
            (_, None) => {
                let f = cache.cached.unwrap_or(f64::NAN);
                match cache.evaluated {
                    true => (Status::Infeasible, x, f, cache.largest_constraint()),
                    false => (Status::NumericalFailure, x, f, f64::NAN),
                }
            }
        };
        let charged = cache.evaluations.max(cache.requests);
        let outcome = SolveOutcome {
            status,
            x,
            objective,
            max_violation,
            evaluations: cache.evaluations,
            start_objective: None,
            refinements: 0,
            seconds: start.elapsed().as_secs_f64(),
            message: cache.message,
        };
        Attempt {
            outcome,
            initial_objective,
            start: start_value,
            start_evaluated,
            end_constraints,
            skipped: false,
            charged,
        }
    }
}

/// A run the budget leaves no room for: the point as it is.
fn skipped(x: &[f64], limit: Status) -> Attempt {
    let outcome = SolveOutcome {
        status: limit,
        x: x.to_vec(),
        objective: f64::NAN,
        max_violation: f64::NAN,
        evaluations: 0,
        start_objective: None,
        refinements: 0,
        seconds: 0.0,
        message: None,
    };
    Attempt {
        outcome,
        initial_objective: f64::NAN,
        start: None,
        start_evaluated: false,
        end_constraints: Vec::new(),
        skipped: true,
        charged: 0,
    }
}
