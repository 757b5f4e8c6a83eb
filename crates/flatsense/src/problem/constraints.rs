//! The constraints `g <= 0` of letter Problem 1 at the half-step samples (state and input
//! bounds, the singularity margin, the curve length of the constant-speed law), one at a time
//! ([`Problem::constraint_at`]), their labels, scales and the blocks the solver sees.

use super::Problem;
use crate::Real;
use crate::model::FlatSystem;
use crate::sensor::Sensor;
use crate::timing::TimingLaw;
use crate::trajectory::{PartialTrajectory, Trajectory};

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
    /// the least parametric speed `||gamma'(s)||` on polynomial piece `k` of the curve `>=`
    /// [`PARAMETRIC_SPEED_SHARE`] `speed T` (constant-speed law only; in `m^2` as `||gamma'||^2`)
    ParametricSpeed(usize),
}

/// The constant-speed law's guard: the curve's parametric speed `||gamma'(s)||` stays above this
/// share of its mean `speed T` everywhere on the curve (where it nearly vanishes, the law turns
/// the robot back between two samples).
pub const PARAMETRIC_SPEED_SHARE: f64 = 0.2;

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize> Problem<M, N, K, NE, S> {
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
            let floor = (PARAMETRIC_SPEED_SHARE * speed * self.horizon.duration).powi(2);
            for k in 0..traj.jets.piece_count() {
                sink(below(traj.jets.least_parametric_speed(k), floor));
            }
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
            ConstraintKind::ParametricSpeed(k) => traj.jets.least_parametric_speed(k),
        };
        self.bound(kind, value)
    }

    /// [`Self::constraint_at`] from a partial trajectory (the same numbers): `None` when the
    /// constraint needs the states at a sample it does not hold ([`Self::needs_states`]).
    pub(crate) fn partial_constraint_at<T: Real>(
        &self,
        traj: &PartialTrajectory<T, N, K, NE>,
        kind: ConstraintKind,
        sample: usize,
    ) -> Option<T> {
        let at = || traj.index_of(sample);
        let value = match kind {
            // the position components are the flat output (FlatSystem::flat_output_is_position)
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) if self.flat_slot(c).is_some() => {
                *traj.flat.zeroth.get(sample)?.get(self.flat_slot(c)?)?
            }
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => traj.state[at()?][c],
            ConstraintKind::InputLower(c) | ConstraintKind::InputUpper(c) => traj.input[at()?][c],
            ConstraintKind::Singularity => traj.margin[at()?],
            ConstraintKind::CurveLength => traj.flat.curve_length?,
            ConstraintKind::ParametricSpeed(_) => return None,
        };
        Some(self.bound(kind, value))
    }

    /// Whether a constraint of `kind` reads the states or inputs of its sample (not only the
    /// position or the curve length).
    pub(crate) fn needs_states(&self, kind: ConstraintKind) -> bool {
        match kind {
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => self.flat_slot(c).is_none(),
            ConstraintKind::CurveLength | ConstraintKind::ParametricSpeed(_) => false,
            _ => true,
        }
    }

    /// The flat output that state component `c` is, for a position component of a model whose
    /// position is its flat output (what a partial trajectory holds at every sample).
    fn flat_slot(&self, c: usize) -> Option<usize> {
        if !self.model.flat_output_is_position() {
            return None;
        }
        self.model.position_components().iter().position(|&p| p == c)
    }

    /// `g = bound - value` or `value - bound` for the bound `kind` puts on `value`.
    pub(super) fn bound<T: Real>(&self, kind: ConstraintKind, value: T) -> T {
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
            ConstraintKind::ParametricSpeed(_) => match self.law {
                TimingLaw::ConstantSpeed { speed } => {
                    below(value, (PARAMETRIC_SPEED_SHARE * speed * self.horizon.duration).powi(2))
                }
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
            let last = self.horizon.samples() - 1;
            out.extend(
                (0..self.spline.count() - self.spline.degree()).map(|k| (ConstraintKind::ParametricSpeed(k), last)),
            );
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
        // `(quantity, sample / length)` of every block, in the blocks' order: the rows come
        // sample by sample, so a row's block is among the last few (searched from the end)
        let mut keys: Vec<(ConstraintKind, usize)> = Vec::new();
        for (i, (kind, sample)) in self.constraint_kinds().into_iter().enumerate() {
            let quantity = self.constrained_quantity(kind);
            let length = if matches!(quantity, ConstraintKind::StateLower(_)) { state_samples } else { samples };
            let key = (quantity, sample / length);
            let block = match keys.iter().rposition(|k| *k == key) {
                Some(block) => block,
                None => {
                    keys.push(key);
                    blocks.push(Vec::new());
                    blocks.len() - 1
                }
            };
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
        self.constraint_kinds().into_iter().map(|(kind, _)| self.constraint_scale(kind)).collect()
    }

    /// The typical magnitude of a constraint of `kind` ([`Self::constraint_scales`]).
    pub fn constraint_scale(&self, kind: ConstraintKind) -> f64 {
        let width = |bounds: &[(usize, f64, f64)], c: usize| {
            bounds.iter().find(|b| b.0 == c).map_or(1.0, |&(_, lo, hi)| (hi - lo).abs().max(1e-6))
        };
        match kind {
            ConstraintKind::StateLower(c) | ConstraintKind::StateUpper(c) => width(&self.state_bounds, c),
            ConstraintKind::InputLower(c) | ConstraintKind::InputUpper(c) => width(&self.input_bounds, c),
            ConstraintKind::Singularity => self.singularity_margin.abs().max(1e-6),
            ConstraintKind::CurveLength => match self.law {
                TimingLaw::ConstantSpeed { speed } => (speed * self.horizon.duration).abs().max(1e-6),
                TimingLaw::Uniform => 1.0,
            },
            ConstraintKind::ParametricSpeed(_) => match self.law {
                TimingLaw::ConstantSpeed { speed } => {
                    (PARAMETRIC_SPEED_SHARE * speed * self.horizon.duration).powi(2).max(1e-6)
                }
                TimingLaw::Uniform => 1.0,
            },
        }
    }

    /// A readable name of a constraint at half-step sample `sample`
    /// (`"bounds.state.x upper at t = 3.20 s"`).
    pub fn constraint_label(&self, kind: ConstraintKind, sample: usize) -> String {
        match kind {
            ConstraintKind::CurveLength => "curve length >= speed * T".to_string(),
            ConstraintKind::ParametricSpeed(_) => self.constraint_name(kind),
            _ => {
                // as many decimals as tell the half steps apart (at least 2)
                let decimals = (-(0.5 * self.horizon.step).log10()).ceil().clamp(2.0, 9.0) as usize;
                format!("{} at t = {:.*} s", self.constraint_name(kind), decimals, self.horizon.time(sample))
            }
        }
    }

    /// The bound a constraint of `kind` names (`"bounds.state.x upper"`).
    pub fn constraint_name(&self, kind: ConstraintKind) -> String {
        match kind {
            ConstraintKind::StateLower(c) => format!("bounds.state.{} lower", self.model.state_names()[c]),
            ConstraintKind::StateUpper(c) => format!("bounds.state.{} upper", self.model.state_names()[c]),
            ConstraintKind::InputLower(c) => format!("bounds.input.{} lower", self.model.input_names()[c]),
            ConstraintKind::InputUpper(c) => format!("bounds.input.{} upper", self.model.input_names()[c]),
            ConstraintKind::Singularity => "bounds.singularity_margin".to_string(),
            ConstraintKind::CurveLength => "curve length >= speed * T".to_string(),
            ConstraintKind::ParametricSpeed(k) => format!("timing guard: parametric speed on piece {k}"),
        }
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
