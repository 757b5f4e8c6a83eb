//! Letter Problem 1 for one scenario: the model, the sensor and priors, the spline and timing
//! law, the bounds — everything fixed while the control points vary.

use crate::Real;
use crate::error::Error;
use crate::gramian::brunovsky::{as_fl_gramian, as_fl_gramian_gradient, position_is_linear};
use crate::gramian::sensitivity::{as_gramian, as_gramian_gradient, dynamics_curvature_pattern, dynamics_pattern};
use crate::gramian::{CoefficientSensitivities, GramianError, Information, Method};
use crate::horizon::Horizon;
use crate::model::{FlatSystem, PlanarQuadrotor, Unicycle};
use crate::objective::{Spectrum, spectrum, spectrum_with_gradient};
use crate::real::Grad;
use crate::scenario::{RandomConfig, RobotConfig, Scenario, SolverConfig};
use crate::sensor::RangeSensor;
use crate::spline::BSpline;
use crate::timing::TimingLaw;
use crate::trajectory::{PartialTrajectory, Sampler, Trajectory};
use nalgebra::{SMatrix, SVector};
use std::collections::BTreeMap;

/// Largest control-point coordinate accepted in a plan, m (beyond it the curve's derivatives
/// would overflow long before any scenario makes sense).
pub const MAX_COORDINATE: f64 = 1e9;

/// A path is called feasible when every constraint holds to this tolerance (constraint units).
pub const FEASIBILITY_TOLERANCE: f64 = 1e-6;

/// Which quantity a constraint bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ConstraintKind {
    /// `lower <= q_c` (component `c`)
    StateLower(usize),
    /// `q_c <= upper`
    StateUpper(usize),
    /// `lower <= u_c`
    InputLower(usize),
    /// `u_c <= upper`
    InputUpper(usize),
    /// singularity margin `>= bounds.singularity_margin`
    Singularity,
    /// curve length `>= speed T` (constant-speed law only)
    CurveLength,
}

/// Letter Problem 1 for robot `M` (see the module doc).
#[derive(Debug, Clone)]
pub struct Problem<M, const N: usize, const K: usize, const NE: usize> {
    /// the robot
    pub model: M,
    /// sensor and priors
    pub info: Information<N, NE>,
    /// the spline basis
    pub spline: BSpline,
    /// the timing law
    pub law: TimingLaw,
    /// `T`, `dT`, `N`
    pub horizon: Horizon,
    /// exponent of the mu-norm
    pub mu: f64,
    /// nominal initial state `q0`
    pub initial_state: SVector<f64, N>,
    /// `(component, lower, upper)` state bounds
    pub state_bounds: Vec<(usize, f64, f64)>,
    /// `(component, lower, upper)` input bounds
    pub input_bounds: Vec<(usize, f64, f64)>,
    /// minimum singularity margin (`v_min` or `f_min`)
    pub singularity_margin: f64,
    /// names of the state components
    pub state_names: &'static [&'static str],
    /// names of the input components
    pub input_names: &'static [&'static str],
    /// names of the extended states absent from `q`
    pub extended_names: &'static [&'static str],
    /// possibly non-zero entries of `A = df/dq`
    pub pattern: Vec<(usize, usize)>,
    /// `(column of A, variable of (q, u))` pairs with possibly non-zero second derivatives of `f`
    pub curvature: Vec<(usize, usize)>,
    /// whether the position is linear in `eta` (then `as-fl*` gradients use the reverse quadrature)
    pub position_linear: bool,
    /// the scenario's `[solver]` settings
    pub solver: SolverConfig,
    /// the scenario's `[random]` settings
    pub random: RandomConfig,
}

/// A [`Problem`] for the robot chosen at run time.
// Built once per run: boxing the larger variant would buy nothing.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum AnyProblem {
    /// letter Case A
    Unicycle(Problem<Unicycle, 3, 2, 4>),
    /// letter Case B
    PlanarQuadrotor(Problem<PlanarQuadrotor, 6, 2, 8>),
}

/// Runs `$body` with `$p` bound to the concrete [`Problem`].
#[macro_export]
macro_rules! with_problem {
    ($any:expr, |$p:ident| $body:expr) => {
        match $any {
            $crate::problem::AnyProblem::Unicycle($p) => $body,
            $crate::problem::AnyProblem::PlanarQuadrotor($p) => $body,
        }
    };
}

/// One method's Gramian and its spectrum.
#[derive(Debug, Clone, PartialEq)]
pub struct MethodEvaluation {
    /// `G_c(-inf, t_f)` of `q`, row-major
    pub gramian: Vec<Vec<f64>>,
    /// `lambda_min(G)`
    pub lambda_min: f64,
    /// `||G||_mu`
    pub mu_norm: f64,
}

/// Everything `flatsense evaluate` reports about a path.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// per method
    pub methods: BTreeMap<Method, MethodEvaluation>,
    /// `max_violation <= FEASIBILITY_TOLERANCE`
    pub feasible: bool,
    /// largest constraint violation over the samples (constraint units, >= 0), including the
    /// mismatch between the plan's initial state and `q0`
    pub max_violation: f64,
    /// which constraint is most violated (empty when none is)
    pub worst_constraint: String,
    /// length of the path travelled in `[0, T]`, m
    pub path_length: f64,
    /// planned `q(t0)`
    pub initial_state: Vec<f64>,
    /// planned `q(t_f)`
    pub final_state: Vec<f64>,
    /// sampled positions at `t_0..t_N`, m
    pub positions: Vec<[f64; 2]>,
}

fn invalid(field: &str, message: String) -> Error {
    Error::Invalid { field: field.to_string(), message }
}

fn bounds_of(map: &BTreeMap<String, [f64; 2]>, names: &[&str], table: &str) -> Result<Vec<(usize, f64, f64)>, Error> {
    map.iter()
        .map(|(name, [lo, hi])| {
            let c = names
                .iter()
                .position(|n| n == name)
                .ok_or_else(|| invalid(&format!("bounds.{table}.{name}"), "is not a component".into()))?;
            Ok((c, *lo, *hi))
        })
        .collect()
}

impl<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE> {
    fn build(model: M, scenario: &Scenario) -> Result<Self, Error> {
        let horizon = Horizon::new(scenario.horizon.duration, scenario.horizon.step);
        let sensor = RangeSensor::new(scenario.sensor.markers.clone(), scenario.noise_covariance(), horizon.step)?;
        let info = Information::new(sensor, &scenario.initial_covariance(), &scenario.extended_prior_variances())
            .ok_or_else(|| invalid("estimation.initial_covariance", "is not positive definite".into()))?;
        let q0 = &scenario.estimation.initial_state;
        if q0.len() != N {
            return Err(invalid("estimation.initial_state", format!("has {} components, expected {N}", q0.len())));
        }
        let law = scenario.timing;
        let pattern = dynamics_pattern(&model);
        let curvature = dynamics_curvature_pattern(&model, &pattern);
        Ok(Self {
            info,
            spline: BSpline::new(scenario.spline.degree, scenario.spline.control_points)?,
            law,
            horizon,
            mu: scenario.information.mu,
            initial_state: SVector::from_iterator(q0.iter().copied()),
            state_bounds: bounds_of(&scenario.bounds.state, scenario.robot.state_names(), "state")?,
            input_bounds: bounds_of(&scenario.bounds.input, scenario.robot.input_names(), "input")?,
            singularity_margin: scenario.bounds.singularity_margin,
            state_names: scenario.robot.state_names(),
            input_names: scenario.robot.input_names(),
            extended_names: scenario.robot.extended_names(),
            pattern,
            curvature,
            position_linear: position_is_linear(&model),
            solver: scenario.solver.clone(),
            random: scenario.random.clone(),
            model,
        })
    }

    /// `eta(t0) = F_eta(q0, extras)`: the Brunovsky state at the start for given values of the
    /// extended states absent from `q`.
    pub fn initial_eta<T: Real>(&self, extras: &[T]) -> SVector<T, NE> {
        let mut qe = SVector::<T, NE>::zeros();
        for i in 0..N {
            qe[i] = T::cst(self.initial_state[i]);
        }
        for (i, e) in extras.iter().enumerate().take(NE - N) {
            qe[N + i] = *e;
        }
        self.model.extended_to_eta(&qe)
    }

    /// Bounds of the free extended initial states: an input's bounds when the extended state is
    /// that input (unicycle `v`, quadrotor `thrust`), raised to the singularity margin for the
    /// singular one; `[-10, 10]` (unit/s) otherwise (quadrotor `thrust_rate`).
    pub fn extra_bounds(&self) -> (Vec<f64>, Vec<f64>) {
        let mut lo = Vec::new();
        let mut hi = Vec::new();
        for (i, name) in self.extended_names.iter().enumerate() {
            let bound = self
                .input_names
                .iter()
                .position(|n| n == name)
                .and_then(|c| self.input_bounds.iter().find(|b| b.0 == c));
            let (l, h) = match bound {
                Some(&(_, l, h)) => (l, h),
                None if i == 0 => (self.singularity_margin, 100.0 * self.singularity_margin.max(1.0)),
                None => (-10.0, 10.0),
            };
            let l = if i == 0 { l.max(self.singularity_margin) } else { l };
            lo.push(l);
            hi.push(h.max(l));
        }
        (lo, hi)
    }

    /// The box for free control points: the state bounds of `(x, y)` widened by half their size on
    /// each side (`+-100 m` around the start where a coordinate is unbounded).
    pub fn position_box(&self) -> (SVector<f64, K>, SVector<f64, K>) {
        let mut lo = SVector::<f64, K>::zeros();
        let mut hi = SVector::<f64, K>::zeros();
        for d in 0..K {
            let start = self.initial_state[d.min(N - 1)];
            match self.state_bounds.iter().find(|b| b.0 == d) {
                Some(&(_, l, h)) => {
                    let w = 0.5 * (h - l);
                    lo[d] = l - w;
                    hi[d] = h + w;
                }
                None => {
                    lo[d] = start - 100.0;
                    hi[d] = start + 100.0;
                }
            }
        }
        (lo, hi)
    }

    /// A fresh sampler (work memory) for this problem.
    pub fn sampler(&self) -> Sampler {
        Sampler::new(self.spline.clone(), self.law, self.horizon, NE / K)
    }

    /// The Gramian of `q` by `method` along a sampled trajectory.
    pub fn gramian<T: Real>(
        &self,
        method: Method,
        traj: &Trajectory<T, N, K, NE>,
    ) -> Result<SMatrix<T, N, N>, GramianError> {
        match as_fl_gramian(&self.model, &self.info, traj, method) {
            Some(result) => result,
            None => as_gramian(&self.model, &self.info, &self.pattern, traj),
        }
    }

    /// Whether [`Self::partial_objective_gradient`] serves `method`: the `as-fl*` Gramians of a
    /// model whose position is its flat output read only the positions and the end points.
    pub fn reads_positions_only(&self, method: Method) -> bool {
        method != Method::As && self.position_linear && self.model.flat_output_is_position()
    }

    /// Whether a gradient pass that differentiates a few constraint rows may sample the states at
    /// some samples only (from an `f64` pass's values): for [`Self::reads_positions_only`] under
    /// the uniform law, where the `f64` and dual passes give the same values bit for bit (the
    /// constant-speed law's dual arc length, a linear form in the control points, rounds
    /// differently from the `f64` one).
    pub fn partial_passes(&self, method: Method) -> bool {
        self.reads_positions_only(method) && self.law == TimingLaw::Uniform
    }

    /// [`Self::objective_gradient`] from a partial trajectory holding the states at its first and
    /// last samples, for the methods of [`Self::reads_positions_only`] (the same numbers); `None`
    /// for the others.
    pub fn partial_objective_gradient<const W: usize>(
        &self,
        method: Method,
        traj: &PartialTrajectory<Grad<W>, N, K, NE>,
        work: &mut CoefficientSensitivities<N>,
    ) -> Option<Result<(Spectrum, SVector<f64, W>), Error>> {
        self.reads_positions_only(method)
            .then(|| as_fl_gramian_gradient(&self.model, &self.info, traj, method, self.mu, &mut work.measurement))
    }

    /// `||G||_mu` of `method` along a trajectory sampled in dual numbers, with its gradient along
    /// the trajectory's `W` directions: by the adjoint of the information ODE for `as`
    /// ([`as_gramian_gradient`]); for `as-fl*`, eq. (21) in reverse with its end-point matrices
    /// in forward mode ([`as_fl_gramian_gradient`]) when the position is linear in `eta`, else
    /// forward mode throughout.
    pub fn objective_gradient<const W: usize>(
        &self,
        method: Method,
        traj: &Trajectory<Grad<W>, N, K, NE>,
        work: &mut CoefficientSensitivities<N>,
    ) -> Result<(Spectrum, SVector<f64, W>), Error> {
        match method {
            Method::As => {
                as_gramian_gradient(&self.model, &self.info, &self.pattern, &self.curvature, traj, self.mu, work)
            }
            _ if self.position_linear => {
                as_fl_gramian_gradient(&self.model, &self.info, traj, method, self.mu, &mut work.measurement)
            }
            _ => Ok(spectrum_with_gradient(&self.gramian(method, traj)?, self.mu)?),
        }
    }

    /// The constraints `g <= 0` of Problem 1 (in constraint units), at every half-step sample
    /// `t = j dT / 2` (the measurement times and the RK4 midpoints, i.e. every input the robot
    /// receives), in the order of [`Problem::constraint_kinds`]. Checking the midpoints too
    /// matters: constrained only at `t_i`, the optimiser can hide a near-cusp of the curve (a turn
    /// in place, `omega` in the thousands of rad/s) between two samples.
    pub fn constraints<T: Real>(&self, traj: &Trajectory<T, N, K, NE>, out: &mut Vec<T>) {
        out.clear();
        self.for_each_constraint(traj, |g| out.push(g));
    }

    /// Hands the constraints of [`Problem::constraints`] to `sink` one by one, in the same order
    /// (so that a gradient pass can write values and Jacobian rows in place).
    pub fn for_each_constraint<T: Real>(&self, traj: &Trajectory<T, N, K, NE>, mut sink: impl FnMut(T)) {
        for j in 0..traj.len() {
            let (q, u) = (&traj.state[j], &traj.input[j]);
            for &(c, lo, hi) in &self.state_bounds {
                sink(below(q[c], lo));
                sink(above(q[c], hi));
            }
            for &(c, lo, hi) in &self.input_bounds {
                sink(below(u[c], lo));
                sink(above(u[c], hi));
            }
            sink(below(traj.margin[j], self.singularity_margin));
        }
        if let TimingLaw::ConstantSpeed { speed } = self.law {
            sink(below(traj.jets.curve_length, speed * self.horizon.duration));
        }
    }

    /// The constraint of `kind` at half-step sample `sample`: the entry of
    /// [`Problem::constraints`] that [`Problem::constraint_kinds`] labels so, by the same formula
    /// (bit for bit, derivatives included). `kind` must be one of this problem's.
    pub fn constraint_at<T: Real>(&self, traj: &Trajectory<T, N, K, NE>, kind: ConstraintKind, sample: usize) -> T {
        let value = match kind {
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => traj.state[sample][c],
            ConstraintKind::InputLower(c) | ConstraintKind::InputUpper(c) => traj.input[sample][c],
            ConstraintKind::Singularity => traj.margin[sample],
            ConstraintKind::CurveLength => traj.jets.curve_length,
        };
        self.bound(kind, value)
    }

    /// [`Self::constraint_at`] from a partial trajectory (the same numbers): `None` when the
    /// constraint needs the states at a sample it does not hold ([`Self::needs_states`]).
    pub fn partial_constraint_at<T: Real>(
        &self,
        traj: &PartialTrajectory<T, N, K, NE>,
        kind: ConstraintKind,
        sample: usize,
    ) -> Option<T> {
        let at = || traj.index_of(sample);
        let value = match kind {
            // the first two state components are the position (FlatSystem::position_of_eta)
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) if c < 2 => {
                *traj.flat.zeroth.get(sample)?.get(c)?
            }
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => traj.state[at()?][c],
            ConstraintKind::InputLower(c) | ConstraintKind::InputUpper(c) => traj.input[at()?][c],
            ConstraintKind::Singularity => traj.margin[at()?],
            ConstraintKind::CurveLength => traj.flat.curve_length?,
        };
        Some(self.bound(kind, value))
    }

    /// Whether a constraint of `kind` reads the states or inputs of its sample (not only the
    /// position or the curve length).
    pub fn needs_states(kind: ConstraintKind) -> bool {
        !matches!(
            kind,
            ConstraintKind::StateLower(0 | 1) | ConstraintKind::StateUpper(0 | 1) | ConstraintKind::CurveLength
        )
    }

    /// `g = bound - value` or `value - bound` for the bound `kind` puts on `value`.
    fn bound<T: Real>(&self, kind: ConstraintKind, value: T) -> T {
        let bound = |bounds: &[(usize, f64, f64)], c: usize| {
            bounds.iter().find(|b| b.0 == c).map_or((f64::NAN, f64::NAN), |&(_, lo, hi)| (lo, hi))
        };
        match kind {
            ConstraintKind::StateLower(c) => below(value, bound(&self.state_bounds, c).0),
            ConstraintKind::StateUpper(c) => above(value, bound(&self.state_bounds, c).1),
            ConstraintKind::InputLower(c) => below(value, bound(&self.input_bounds, c).0),
            ConstraintKind::InputUpper(c) => above(value, bound(&self.input_bounds, c).1),
            ConstraintKind::Singularity => below(value, self.singularity_margin),
            ConstraintKind::CurveLength => match self.law {
                TimingLaw::ConstantSpeed { speed } => below(value, speed * self.horizon.duration),
                TimingLaw::Uniform => T::cst(f64::NAN),
            },
        }
    }

    /// What each entry of [`Problem::constraints`] bounds, with its half-step sample index.
    pub fn constraint_kinds(&self) -> Vec<(ConstraintKind, usize)> {
        let mut out = Vec::new();
        for i in 0..self.horizon.samples() {
            for &(c, _, _) in &self.state_bounds {
                out.push((ConstraintKind::StateLower(c), i));
                out.push((ConstraintKind::StateUpper(c), i));
            }
            for &(c, _, _) in &self.input_bounds {
                out.push((ConstraintKind::InputLower(c), i));
                out.push((ConstraintKind::InputUpper(c), i));
            }
            out.push((ConstraintKind::Singularity, i));
        }
        if matches!(self.law, TimingLaw::ConstantSpeed { .. }) {
            out.push((ConstraintKind::CurveLength, self.horizon.samples() - 1));
        }
        out
    }

    /// The entries of [`Problem::constraints`] grouped by constrained quantity into blocks of
    /// `samples` consecutive half-step samples (the last block of a quantity may be shorter; the
    /// curve length is a block of its own), in the order of their first entries: what
    /// `solver.constraint_rows = "blocks"` hands the solver the maximum of. A quantity is a state
    /// or input component with both sides of its bound (they cannot both be near active within a
    /// few samples), the singularity margin joining the input it equals
    /// ([`FlatSystem::margin_input`]); fewer rows mean less least-squares work in SLSQP. A
    /// state-box quantity takes blocks of `state_samples` samples.
    pub fn constraint_blocks(&self, samples: usize, state_samples: usize) -> Vec<Vec<usize>> {
        let (samples, state_samples) = (samples.max(1), state_samples.max(1));
        let mut blocks: Vec<Vec<usize>> = Vec::new();
        let mut index = std::collections::HashMap::new();
        for (i, (kind, sample)) in self.constraint_kinds().into_iter().enumerate() {
            let quantity = self.constrained_quantity(kind);
            let length = if matches!(quantity, ConstraintKind::StateLower(_)) { state_samples } else { samples };
            let block = *index.entry((quantity, sample / length)).or_insert_with(|| {
                blocks.push(Vec::new());
                blocks.len() - 1
            });
            blocks[block].push(i);
        }
        blocks
    }

    /// [`Self::constraint_blocks`] with the scenario's `solver.block_samples` and
    /// `solver.state_block_samples` (what the planner hands SLSQP).
    pub fn solver_blocks(&self) -> Vec<Vec<usize>> {
        let samples = self.solver.block_samples;
        self.constraint_blocks(samples, self.solver.state_block_samples.unwrap_or(samples))
    }

    /// The quantity a constraint of `kind` bounds, named by one of its kinds (see
    /// [`Problem::constraint_blocks`]).
    pub fn constrained_quantity(&self, kind: ConstraintKind) -> ConstraintKind {
        match kind {
            ConstraintKind::StateUpper(c) => ConstraintKind::StateLower(c),
            ConstraintKind::InputUpper(c) => ConstraintKind::InputLower(c),
            ConstraintKind::Singularity => match self.model.margin_input() {
                Some(c) if self.input_bounds.iter().any(|b| b.0 == c) => ConstraintKind::InputLower(c),
                _ => kind,
            },
            other => other,
        }
    }

    /// A typical magnitude of each constraint of [`Problem::constraints`], in its units: the
    /// width of the bound (state, input), the singularity margin, `speed T` for the curve length.
    /// The solver screens out constraints far from active relative to it.
    pub fn constraint_scales(&self) -> Vec<f64> {
        let width = |bounds: &[(usize, f64, f64)], c: usize| {
            bounds.iter().find(|b| b.0 == c).map_or(1.0, |&(_, lo, hi)| (hi - lo).abs().max(1e-6))
        };
        self.constraint_kinds()
            .into_iter()
            .map(|(kind, _)| match kind {
                ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => width(&self.state_bounds, c),
                ConstraintKind::InputLower(c) | ConstraintKind::InputUpper(c) => width(&self.input_bounds, c),
                ConstraintKind::Singularity => self.singularity_margin.abs().max(1e-6),
                ConstraintKind::CurveLength => match self.law {
                    TimingLaw::ConstantSpeed { speed } => (speed * self.horizon.duration).abs().max(1e-6),
                    TimingLaw::Uniform => 1.0,
                },
            })
            .collect()
    }

    /// A readable name of a constraint at half-step sample `sample`
    /// (`"bounds.state.x upper at t = 3.20 s"`).
    pub fn constraint_label(&self, kind: ConstraintKind, sample: usize) -> String {
        let t = self.horizon.time(sample);
        match kind {
            ConstraintKind::StateLower(c) => format!("bounds.state.{} lower at t = {t:.2} s", self.state_names[c]),
            ConstraintKind::StateUpper(c) => format!("bounds.state.{} upper at t = {t:.2} s", self.state_names[c]),
            ConstraintKind::InputLower(c) => format!("bounds.input.{} lower at t = {t:.2} s", self.input_names[c]),
            ConstraintKind::InputUpper(c) => format!("bounds.input.{} upper at t = {t:.2} s", self.input_names[c]),
            ConstraintKind::Singularity => format!("bounds.singularity_margin at t = {t:.2} s"),
            ConstraintKind::CurveLength => "curve length >= speed * T".to_string(),
        }
    }

    /// Largest component of `|q(t0) - q0|` (angles wrapped to `(-pi, pi]`).
    pub fn initial_mismatch<T: Real>(&self, traj: &Trajectory<T, N, K, NE>) -> f64 {
        let q = traj.state[0].map(|x| x.value());
        (0..N)
            .map(|c| {
                let d = q[c] - self.initial_state[c];
                if self.model.angle_components().contains(&c) { wrap_angle(d).abs() } else { d.abs() }
            })
            .fold(0.0, f64::max)
    }

    /// Checks the shape of a plan's control points and converts them.
    pub fn control_points(&self, points: &[Vec<f64>]) -> Result<Vec<SVector<f64, K>>, Error> {
        if points.len() != self.spline.count() {
            return Err(invalid(
                "control_points",
                format!("has {} points, the scenario's spline needs {}", points.len(), self.spline.count()),
            ));
        }
        points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                if p.len() != K {
                    return Err(invalid(
                        &format!("control_points[{i}]"),
                        format!("has {} coordinates, expected {K}", p.len()),
                    ));
                }
                if let Some(x) = p.iter().find(|x| !x.is_finite()) {
                    return Err(invalid(&format!("control_points[{i}]"), format!("= {x} is not finite")));
                }
                if let Some(x) = p.iter().find(|x| x.abs() > MAX_COORDINATE) {
                    return Err(invalid(
                        &format!("control_points[{i}]"),
                        format!("has the coordinate {x:e} m, beyond the {MAX_COORDINATE:e} m supported"),
                    ));
                }
                Ok(SVector::from_iterator(p.iter().copied()))
            })
            .collect()
    }

    /// Evaluates every method's Gramian and the constraints along the path with control points
    /// `points` (letter Problem 1 at a given point).
    pub fn evaluate(&self, points: &[Vec<f64>]) -> Result<Evaluation, Error> {
        let points = self.control_points(points)?;
        let mut sampler = self.sampler();
        let mut traj = Trajectory::new();
        sampler.sample(&self.model, &points, &mut traj)?;
        let mut methods = BTreeMap::new();
        for method in Method::ALL {
            let g = self.gramian(method, &traj)?;
            let s = spectrum(&g, self.mu)?;
            let gramian = (0..N).map(|i| (0..N).map(|j| g[(i, j)]).collect()).collect();
            methods.insert(method, MethodEvaluation { gramian, lambda_min: s.lambda_min, mu_norm: s.mu_norm });
        }
        let mut g = Vec::new();
        self.constraints(&traj, &mut g);
        let kinds = self.constraint_kinds();
        let (mut max_violation, mut worst_constraint) = (0.0, String::new());
        for (value, (kind, sample)) in g.iter().zip(&kinds) {
            if *value > max_violation {
                max_violation = *value;
                worst_constraint = self.constraint_label(*kind, *sample);
            }
        }
        let mismatch = self.initial_mismatch(&traj);
        if mismatch > max_violation {
            max_violation = mismatch;
            worst_constraint = "initial state differs from estimation.initial_state".to_string();
        }
        let path_length = match self.law {
            TimingLaw::ConstantSpeed { speed } => speed * self.horizon.duration,
            TimingLaw::Uniform => traj.jets.curve_length,
        };
        Ok(Evaluation {
            methods,
            feasible: max_violation <= FEASIBILITY_TOLERANCE,
            max_violation,
            worst_constraint,
            path_length,
            initial_state: traj.state[0].iter().copied().collect(),
            final_state: traj.state[traj.last()].iter().copied().collect(),
            positions: traj.positions(),
        })
    }
}

/// Wraps an angle difference to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let w = a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor();
    if w <= -std::f64::consts::PI { w + two_pi } else { w }
}

impl AnyProblem {
    /// Builds Problem 1 from a validated scenario.
    pub fn from_scenario(scenario: &Scenario) -> Result<Self, Error> {
        Ok(match scenario.robot {
            RobotConfig::Unicycle => AnyProblem::Unicycle(Problem::build(Unicycle, scenario)?),
            RobotConfig::PlanarQuadrotor { mass, inertia, gravity } => {
                AnyProblem::PlanarQuadrotor(Problem::build(PlanarQuadrotor { mass, inertia, gravity }, scenario)?)
            }
        })
    }

    /// Evaluates a path given by all `L` control points (see [`Problem::evaluate`]).
    pub fn evaluate(&self, points: &[Vec<f64>]) -> Result<Evaluation, Error> {
        with_problem!(self, |p| p.evaluate(points))
    }
}

/// The constraint `lower <= value` as `g <= 0`: `lower - value`, written `-value + lower` (a plain
/// number: a dual constant would cost a subtraction of its zero derivatives, ~1800 rows per
/// evaluation).
fn below<T: Real>(value: T, lower: f64) -> T {
    -value + lower
}

/// The constraint `value <= upper` as `g <= 0`: `value - upper`.
fn above<T: Real>(value: T, upper: f64) -> T {
    value - upper
}
