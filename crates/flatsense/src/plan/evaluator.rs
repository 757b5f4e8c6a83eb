//! Objective and constraints of Problem 1 at a decision vector, with exact gradients: one
//! forward pass of `W`-wide dual numbers per `W` variables gives the trajectory's tangents and the
//! constraint Jacobian, and [`Problem::objective_gradient`] turns them into the objective's
//! gradient by a reverse sweep through the Gramian. The rows at instants between the samples
//! that refinement adds are in `between.rs`.

mod between;

use super::decision::Decision;
use crate::error::Error;
use crate::gramian::CoefficientSensitivities;
use crate::gramian::Method;
use crate::model::FlatSystem;
use crate::objective::{Spectrum, spectrum};
use crate::problem::{BetweenRow, ConstraintKind, FineGrid, Problem};
use crate::real::{Grad, derivative_of, unit};
use crate::sensor::{BuiltinSensor, Sensor};
use crate::timing::JetTangents;
use crate::trajectory::{PartialTrajectory, Sampler, Trajectory};
use nalgebra::SVector;
use std::any::Any;

/// Evaluates `||G||_mu` of one method and the constraints `g <= 0` of Problem 1, holding the work
/// memory (create once per solve).
#[derive(Debug, Clone)]
pub struct Evaluator<'a, M, const N: usize, const K: usize, const NE: usize, S = BuiltinSensor> {
    problem: &'a Problem<M, N, K, NE, S>,
    decision: Decision<K>,
    method: Method,
    sampler: Sampler,
    points: Vec<SVector<f64, K>>,
    trajectory: Trajectory<f64, N, K, NE>,
    constraints: Vec<f64>,
    passes: PassBuffers<N, K, NE>,
    adjoint: CoefficientSensitivities<N>,
    /// what each constraint bounds, at which sample ([`Problem::constraint_kinds`])
    kinds: Vec<(ConstraintKind, usize)>,
    /// the rows at instants between the samples, after the sample rows (added by
    /// [`Self::refine`])
    between: Vec<BetweenRow>,
    /// the work memory of the check between the samples (built on the first [`Self::refine`])
    fine: Option<FineGrid<N, K, NE>>,
    /// the Jacobian rows selected in the last [`Self::evaluate_with_selected_rows`]
    rows: Vec<usize>,
    /// the samples whose states those rows (and the objective's end points) need, for a partial
    /// pass
    wanted: Vec<usize>,
    /// the result of the last [`Self::evaluate`] while `trajectory` and `constraints` still hold
    /// its values, at the point `valued_at` (a partial pass at the same point reuses them)
    valued: Option<Spectrum>,
    valued_at: Vec<f64>,
}

/// Work memory of the gradient passes, one set per dual width (allocated on first use, reused).
#[derive(Debug, Clone, Default)]
struct PassBuffers<const N: usize, const K: usize, const NE: usize> {
    w4: PassBuffer<4, N, K, NE>,
    w8: PassBuffer<8, N, K, NE>,
    w10: PassBuffer<10, N, K, NE>,
    w12: PassBuffer<12, N, K, NE>,
    w16: PassBuffer<16, N, K, NE>,
}

#[derive(Debug, Clone, Default)]
struct PassBuffer<const W: usize, const N: usize, const K: usize, const NE: usize> {
    x: Vec<Grad<W>>,
    points: Vec<SVector<Grad<W>, K>>,
    trajectory: Trajectory<Grad<W>, N, K, NE>,
    /// the dual trajectory of a partial pass
    partial: PartialTrajectory<Grad<W>, N, K, NE>,
    /// the jets' derivative parts, reused while the seeds do not change
    kept: JetTangents<W, K>,
}

impl<const N: usize, const K: usize, const NE: usize> PassBuffers<N, K, NE> {
    fn get<const W: usize>(&mut self) -> &mut PassBuffer<W, N, K, NE> {
        let any: &mut dyn Any = match W {
            4 => &mut self.w4,
            8 => &mut self.w8,
            10 => &mut self.w10,
            12 => &mut self.w12,
            _ => &mut self.w16,
        };
        any.downcast_mut().expect("pass widths are 4, 8, 10, 12 or 16")
    }
}

impl<'a, M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize>
    Evaluator<'a, M, N, K, NE, S>
{
    /// An evaluator of `method`'s objective on `problem`.
    pub fn new(problem: &'a Problem<M, N, K, NE, S>, method: Method) -> Self {
        Self {
            problem,
            decision: Decision::new(problem),
            method,
            sampler: problem.sampler(),
            points: Vec::new(),
            trajectory: Trajectory::new(),
            constraints: Vec::new(),
            passes: PassBuffers::default(),
            adjoint: CoefficientSensitivities::default(),
            kinds: problem.constraint_kinds(),
            between: Vec::new(),
            fine: None,
            rows: Vec::new(),
            wanted: Vec::new(),
            valued: None,
            valued_at: Vec::new(),
        }
    }

    /// The decision vector's layout and bounds.
    pub fn decision(&self) -> &Decision<K> {
        &self.decision
    }

    /// The method whose Gramian is the objective.
    pub fn method(&self) -> Method {
        self.method
    }

    /// The problem.
    pub fn problem(&self) -> &'a Problem<M, N, K, NE, S> {
        self.problem
    }

    /// Number of inequality constraints: the rows at the samples, then those between them.
    pub fn constraint_count(&self) -> usize {
        self.kinds.len() + self.between.len()
    }

    /// A readable name of constraint `i` ([`Problem::constraint_label`],
    /// [`Problem::between_label`]; `None` past the last).
    pub fn constraint_name(&self, i: usize) -> Option<String> {
        match self.kinds.get(i) {
            Some(&(kind, sample)) => Some(self.problem.constraint_label(kind, sample)),
            None => self.between.get(i - self.kinds.len()).map(|row| self.problem.between_label(row)),
        }
    }

    /// A typical magnitude of each constraint ([`Problem::constraint_scales`], then the rows
    /// between the samples).
    pub fn constraint_scales(&self) -> Vec<f64> {
        let mut scales = self.problem.constraint_scales();
        scales.extend(self.between.iter().map(|row| self.problem.constraint_scale(row.kind)));
        scales
    }

    /// Constraint values of the last evaluation.
    pub fn constraints(&self) -> &[f64] {
        &self.constraints
    }

    /// The trajectory of the last `f64` evaluation.
    pub fn trajectory(&self) -> &Trajectory<f64, N, K, NE> {
        &self.trajectory
    }

    /// All `L` control points of decision vector `x`.
    pub fn control_points(&self, x: &[f64]) -> Vec<SVector<f64, K>> {
        let mut out = Vec::new();
        self.decision.control_points(self.problem, x, &mut out);
        out
    }

    /// The trajectory of decision vector `x` alone (no Gramian, no constraints), by the
    /// evaluator's own sampler: [`Self::trajectory`] afterwards, the same as an evaluation's.
    pub fn sample(&mut self, x: &[f64]) -> Result<&Trajectory<f64, N, K, NE>, Error> {
        self.valued = None;
        self.decision.control_points(self.problem, x, &mut self.points);
        self.sampler.sample(&self.problem.model, &self.points, &mut self.trajectory)?;
        Ok(&self.trajectory)
    }

    /// `||G||_mu` and `lambda_min` at `x`, and the constraint values (see [`Self::constraints`]).
    pub fn evaluate(&mut self, x: &[f64]) -> Result<Spectrum, Error> {
        self.sample(x)?;
        let g = self.problem.gramian(self.method, &self.trajectory)?;
        let s = spectrum(&g, self.problem.mu)?;
        self.problem.constraints(&self.trajectory, &mut self.constraints);
        let values = &mut self.constraints;
        self.problem.between_rows(&self.sampler, &self.points, &self.trajectory, &self.between, |g| values.push(g))?;
        check_finite(&self.constraints)?;
        self.valued = Some(s);
        self.valued_at.clear();
        self.valued_at.extend_from_slice(x);
        Ok(s)
    }

    /// [`Self::evaluate`], or its result kept from the last call if that was at `x`.
    fn values_at(&mut self, x: &[f64]) -> Result<Spectrum, Error> {
        match self.valued {
            Some(s) if self.valued_at == x => Ok(s),
            _ => self.evaluate(x),
        }
    }

    /// Whether [`Self::evaluate`] gives the values of [`Self::evaluate_with_selected_rows`] bit for
    /// bit, so that a solver may ask for values alone at some points (its line searches' trial
    /// points) and for the derivatives later: true when the selected-rows passes are partial
    /// (the problem's partial passes), whose values are those of `evaluate`.
    pub fn values_match_selected_rows(&self) -> bool {
        self.problem.partial_passes(self.method)
    }

    /// Like [`Self::evaluate`], also writing the objective gradient (`n`) and the constraint
    /// Jacobian (`m x n`, row-major: `jacobian[i * n + j] = d g_i / d x_j`).
    pub fn evaluate_with_gradient(
        &mut self,
        x: &[f64],
        gradient: &mut [f64],
        jacobian: &mut [f64],
    ) -> Result<Spectrum, Error> {
        self.passes(x, gradient, Rows::All(jacobian))
    }

    /// Like [`Self::evaluate_with_gradient`], but only the Jacobian rows that `select` picks from
    /// the constraint values (it pushes their indices onto its second argument, cleared): row `k`
    /// of `jacobian` (`n` entries) is the gradient of the `k`-th. Bit for bit the rows of the full
    /// Jacobian, without writing the ~1800 others (`solver.constraint_rows = "blocks"` needs one
    /// in ~10).
    pub fn evaluate_with_selected_rows(
        &mut self,
        x: &[f64],
        gradient: &mut [f64],
        select: &mut dyn FnMut(&[f64], &mut Vec<usize>),
        jacobian: &mut [f64],
    ) -> Result<Spectrum, Error> {
        self.passes(x, gradient, Rows::Selected { select, jacobian })
    }

    /// The forward passes of `W`-wide duals covering the `n` variables.
    fn passes(&mut self, x: &[f64], gradient: &mut [f64], mut rows: Rows<'_>) -> Result<Spectrum, Error> {
        let n = x.len();
        let mut offset = 0;
        let mut spectrum = None;
        while offset < n {
            let remaining = n - offset;
            let s = match remaining {
                0..=4 => self.pass::<4>(x, offset, gradient, &mut rows)?,
                5..=8 => self.pass::<8>(x, offset, gradient, &mut rows)?,
                9..=10 => self.pass::<10>(x, offset, gradient, &mut rows)?,
                11..=12 => self.pass::<12>(x, offset, gradient, &mut rows)?,
                _ => self.pass::<16>(x, offset, gradient, &mut rows)?,
            };
            spectrum = Some(s);
            offset += remaining.min(16);
        }
        check_finite(gradient)?;
        spectrum.ok_or_else(|| Error::Invalid { field: "decision".into(), message: "is empty".into() })
    }

    /// One forward pass seeding variables `offset..offset + W`.
    fn pass<const W: usize>(
        &mut self,
        x: &[f64],
        offset: usize,
        gradient: &mut [f64],
        rows: &mut Rows<'_>,
    ) -> Result<Spectrum, Error> {
        if let Rows::Selected { select, jacobian } = rows
            && self.problem.partial_passes(self.method)
        {
            return self.partial_pass::<W>(x, offset, gradient, &mut **select, jacobian);
        }
        let n = x.len();
        self.valued = None;
        let buf = self.passes.get::<W>();
        buf.x.clear();
        buf.x.extend(x.iter().enumerate().map(|(i, &v)| unit::<W>(v, i.wrapping_sub(offset).min(W))));
        self.decision.control_points(self.problem, &buf.x, &mut buf.points);
        self.sampler.sample_reusing(&self.problem.model, &buf.points, &mut buf.kept, &mut buf.trajectory)?;
        let (s, d) = self.problem.objective_gradient(self.method, &buf.trajectory, &mut self.adjoint)?;
        let seeded = W.min(n - offset);
        gradient[offset..offset + seeded].copy_from_slice(&d.as_slice()[..seeded]);
        // values and Jacobian rows written in place (a buffer of W-wide duals costs a copy each)
        let values = &mut self.constraints;
        values.clear();
        let mut finite = true;
        let mut write = |out: &mut [f64], c: &Grad<W>| finite &= write_derivative(out, c);
        match rows {
            Rows::All(jacobian) => {
                let mut sink = |c: Grad<W>| {
                    let row = values.len() * n + offset;
                    write(&mut jacobian[row..row + seeded], &c);
                    values.push(c.re);
                };
                self.problem.for_each_constraint(&buf.trajectory, &mut sink);
                self.problem.between_rows(&self.sampler, &buf.points, &buf.trajectory, &self.between, sink)?;
                check_finite(values)?;
                if !finite {
                    check_finite(jacobian)?;
                }
            }
            Rows::Selected { select, jacobian } => {
                self.problem.for_each_constraint(&buf.trajectory, |c: Grad<W>| values.push(c.re));
                let mut between = Vec::with_capacity(self.between.len());
                self.problem.between_rows(&self.sampler, &buf.points, &buf.trajectory, &self.between, |c| {
                    values.push(c.re);
                    between.push(c);
                })?;
                check_finite(values)?;
                if offset == 0 {
                    select(values, &mut self.rows);
                }
                for (k, &i) in self.rows.iter().enumerate() {
                    let c = match self.kinds.get(i) {
                        Some(&(kind, sample)) => self.problem.constraint_at(&buf.trajectory, kind, sample),
                        None => between[i - self.kinds.len()],
                    };
                    write(&mut jacobian[k * n + offset..k * n + offset + seeded], &c);
                }
                if !finite {
                    check_finite(jacobian)?;
                }
            }
        }
        Ok(s)
    }
}

impl<M: FlatSystem<N, K, NE>, S: Sensor, const N: usize, const K: usize, const NE: usize>
    Evaluator<'_, M, N, K, NE, S>
{
    /// A pass of [`Self::evaluate_with_selected_rows`] for an objective that reads only the
    /// positions and the end points (the problem's partial passes): the values of
    /// [`Self::evaluate`] (states and constraints at every sample, the objective by the `f64`
    /// Gramian; on the first pass, the rows are selected from them), then the dual jets and
    /// positions at every sample and the dual states only at the end points and at the samples
    /// of the selected rows that read more than the position (the quadrotor's 164 block maxima
    /// need the thrust and torque at ~60 of its 201 samples): the gradient and rows of a full
    /// pass bit for bit.
    fn partial_pass<const W: usize>(
        &mut self,
        x: &[f64],
        offset: usize,
        gradient: &mut [f64],
        select: &mut dyn FnMut(&[f64], &mut Vec<usize>),
        jacobian: &mut [f64],
    ) -> Result<Spectrum, Error> {
        let n = x.len();
        let problem = self.problem;
        if offset == 0 {
            // the values of `evaluate` (the objective too: the dual pass below gives only its
            // gradient), perhaps already computed at this point
            self.values_at(x)?;
            select(&self.constraints, &mut self.rows);
            self.wanted.clear();
            self.wanted.extend([0, self.trajectory.last()]);
            let needed = self.rows.iter().filter_map(|&i| self.kinds.get(i)).filter(|k| problem.needs_states(k.0));
            self.wanted.extend(needed.map(|k| k.1));
            self.wanted.sort_unstable();
            self.wanted.dedup();
        }
        let buf = self.passes.get::<W>();
        buf.x.clear();
        buf.x.extend(x.iter().enumerate().map(|(i, &v)| unit::<W>(v, i.wrapping_sub(offset).min(W))));
        self.decision.control_points(problem, &buf.x, &mut buf.points);
        let (model, reference) = (&problem.model, &self.trajectory);
        self.sampler.sample_partial(model, &buf.points, &mut buf.kept, reference, &self.wanted, &mut buf.partial)?;
        let unsupported = || Error::Invalid { field: "method".into(), message: "reads more than the positions".into() };
        let (_, d) = problem
            .partial_objective_gradient(self.method, &buf.partial, &mut self.adjoint)
            .ok_or_else(unsupported)??;
        let seeded = W.min(n - offset);
        gradient[offset..offset + seeded].copy_from_slice(&d.as_slice()[..seeded]);
        let mut finite = true;
        let between = between::selected(
            problem,
            &self.sampler,
            &buf.points,
            &self.trajectory,
            &self.between,
            &self.rows,
            self.kinds.len(),
        )?;
        for (k, &i) in self.rows.iter().enumerate() {
            let c = match self.kinds.get(i) {
                Some(&(kind, sample)) => {
                    let missing =
                        || Error::Invalid { field: "constraint".into(), message: format!("{i} has no sampled state") };
                    problem.partial_constraint_at(&buf.partial, kind, sample).ok_or_else(missing)?
                }
                None => between.iter().find(|b| b.0 == i).map(|b| b.1).unwrap_or(Grad::<W>::from_re(f64::NAN)),
            };
            finite &= write_derivative(&mut jacobian[k * n + offset..k * n + offset + seeded], &c);
        }
        if !finite {
            check_finite(jacobian)?;
        }
        let lost = || Error::Invalid { field: "evaluation".into(), message: "lost its values".into() };
        self.valued.ok_or_else(lost)
    }
}

/// Writes the derivative parts of `c` into `out` (its length of them); false if one is not
/// finite. An element loop: `copy_from_slice` of a run-time length is a `memmove` call, which cost
/// ~7 % of a unicycle gradient evaluation at ~1800 rows; the finiteness check rides along (a
/// second pass over the Jacobian cost ~2 %).
fn write_derivative<const W: usize>(out: &mut [f64], c: &Grad<W>) -> bool {
    let mut finite = true;
    for (o, v) in out.iter_mut().zip(derivative_of(c).iter()) {
        *o = *v;
        finite &= v.is_finite();
    }
    finite
}

/// Which constraint Jacobian rows a gradient evaluation writes.
enum Rows<'a> {
    /// all of them, `m x n`
    All(&'a mut [f64]),
    /// those `select` picks from the values, in its order
    Selected { select: &'a mut dyn FnMut(&[f64], &mut Vec<usize>), jacobian: &'a mut [f64] },
}

fn check_finite(values: &[f64]) -> Result<(), Error> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::Invalid {
            field: "evaluation".into(),
            message: format!("entry {i} is not finite ({})", values[i]),
        }),
        None => Ok(()),
    }
}
