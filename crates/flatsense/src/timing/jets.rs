//! The flat jets `xi^(m)(t_j)`, `m = 0..=r`, on the half-step grid, and the [`JetSampler`] that
//! computes them for a spline, a timing law and a horizon.

use super::arc_length::arc_length;
use super::constant_speed;
use super::uniform::UniformMaps;
use super::{TimingError, TimingLaw};
use crate::Real;
use crate::horizon::Horizon;
use crate::spline::{BSpline, Piecewise};
use crate::taylor::MAX_ORDER;
use nalgebra::SVector;

/// The output of [`JetSampler::jets`].
#[derive(Debug, Clone)]
pub struct Jets<T, const K: usize> {
    /// jet order `r` (derivatives `0..=r` are stored)
    pub order: usize,
    /// `values[j * (order + 1) + m] = xi^(m)(t_j)` on the half-step grid
    pub values: Vec<SVector<T, K>>,
    /// curve parameter `s(t_j)`
    pub s: Vec<T>,
    /// total curve length `integral_0^1 ||gamma'||` (m; computed for every law)
    pub curve_length: T,
    /// the samples that fall on a spline knot, where `xi^(alpha)` jumps (their left-limit jets
    /// are in `left_values`; see [`Self::left_jets`])
    pub left: Vec<usize>,
    /// the left-limit jets of the samples in `left`, one after the other (each laid out as one
    /// jet of `values`)
    pub left_values: Vec<SVector<T, K>>,
    /// work memory kept between calls: the piecewise form of the curve, and of its `f64` values
    pub(super) pieces: Piecewise<T, K>,
    pub(super) value_pieces: Piecewise<f64, K>,
    pub(super) value_points: Vec<SVector<f64, K>>,
}

impl<T: Real, const K: usize> Jets<T, K> {
    /// Empty buffers, to be filled by [`JetSampler::jets`].
    pub fn new() -> Self {
        Self {
            order: 0,
            values: Vec::new(),
            s: Vec::new(),
            curve_length: T::zero(),
            left: Vec::new(),
            left_values: Vec::new(),
            pieces: Piecewise::new(),
            value_pieces: Piecewise::new(),
            value_points: Vec::new(),
        }
    }
    /// The jet `xi, xi', ..., xi^(r)` at half-step sample `j` (right limit on a knot).
    pub fn at(&self, j: usize) -> &[SVector<T, K>] {
        let w = self.order + 1;
        &self.values[j * w..(j + 1) * w]
    }

    /// The left-limit jet at half-step sample `j` (equal to [`Self::at`] off the knots).
    pub fn left_at(&self, j: usize) -> &[SVector<T, K>] {
        match self.left_jets().find(|(i, _)| *i == j) {
            Some((_, jet)) => jet,
            None => self.at(j),
        }
    }

    /// The samples on a knot with their left-limit jets.
    pub fn left_jets(&self) -> impl Iterator<Item = (usize, &[SVector<T, K>])> {
        let w = self.order + 1;
        self.left.iter().enumerate().map(move |(k, &j)| (j, &self.left_values[k * w..(k + 1) * w]))
    }
}

impl<T: Real, const K: usize> Default for Jets<T, K> {
    fn default() -> Self {
        Self::new()
    }
}

/// Computes flat jets for curves of one spline basis, timed by one law over one horizon, up to
/// one order (the model's relative degree `r`), holding the work memory: the arc-length
/// parameters of the constant-speed law and the uniform law's sample maps (allocate once, sample
/// many times).
#[derive(Debug, Clone)]
pub struct JetSampler {
    pub(super) spline: BSpline,
    pub(super) law: TimingLaw,
    pub(super) horizon: Horizon,
    pub(super) order: usize,
    /// `s(t_j)` of the constant-speed law
    pub(super) s: Vec<f64>,
    pub(super) uniform: UniformMaps,
    /// whether the uniform law's jets are evaluated from the curve's polynomial pieces instead of
    /// maps built for the samples (a sampler used once or twice: the checks between the samples)
    pub(super) direct: bool,
}

impl JetSampler {
    /// A sampler of jets up to `order` for curves of `spline`, timed by `law` over `horizon`.
    pub fn new(spline: BSpline, law: TimingLaw, horizon: Horizon, order: usize) -> Self {
        Self { spline, law, horizon, order, s: Vec::new(), uniform: UniformMaps::default(), direct: false }
    }

    /// The same sampler, evaluating the uniform law's jets from the curve's polynomial pieces at
    /// every call instead of building maps for its samples once: the same jets to rounding, for a
    /// sampler that samples a few times only (building the maps of a grid ten times finer cost
    /// more than the solve it checked).
    pub fn direct(mut self) -> Self {
        self.direct = true;
        self
    }

    /// The spline basis.
    pub fn spline(&self) -> &BSpline {
        &self.spline
    }

    /// The timing law.
    pub fn law(&self) -> &TimingLaw {
        &self.law
    }

    /// The horizon.
    pub fn horizon(&self) -> &Horizon {
        &self.horizon
    }

    /// The jets' highest order `r`.
    pub fn order(&self) -> usize {
        self.order
    }

    /// The same sampler over the first `steps` steps of its horizon ([`Horizon::prefix`]): its
    /// jets are the full horizon's at those samples, bit for bit (the arc-length solve runs
    /// forward in time).
    pub fn prefix(&self, steps: usize) -> Self {
        let mut prefix = self.clone();
        prefix.horizon = self.horizon.prefix(steps);
        prefix
    }

    /// Computes the flat jets `xi^(m)(t_j)`, `m = 0..=order`, of the curve with control points
    /// `points` on the half-step grid, into `out` (its buffers reused).
    ///
    /// For [`TimingLaw::ConstantSpeed`], `s(t_j)` solves `ell(s) = speed t_j` in `f64` (a
    /// predictor and second-order inverse-series steps on a Gauss–Legendre arc length, ~1e-16
    /// estimated error); its derivatives with respect to the control points follow by the
    /// implicit function theorem, `ds = -(d ell) / ||gamma'(s)||` (the value stays the `f64` one,
    /// so that `f64` and dual passes see the same trajectory), and the time derivatives of `s` in
    /// closed form (order <= 2) or by Taylor-series arithmetic on `s' = speed / ||gamma'(s)||`.
    pub fn jets<T: Real, const K: usize>(
        &mut self,
        points: &[SVector<T, K>],
        out: &mut Jets<T, K>,
    ) -> Result<(), TimingError> {
        let order = self.order;
        if order >= MAX_ORDER {
            return Err(TimingError::OrderTooHigh { order, max: MAX_ORDER - 1 });
        }
        let n = self.horizon.samples();
        let width = order + 1;
        out.order = order;
        // every entry is overwritten below: resize (and zero) only when the shape changes
        if out.values.len() != n * width {
            out.values.clear();
            out.values.resize(n * width, SVector::zeros());
        }
        out.s.clear();
        out.left.clear();
        out.left_values.clear();
        // the buffers are taken out of `out` while its other fields are written
        let mut pieces = std::mem::take(&mut out.pieces);
        self.spline.piecewise(points, &mut pieces);
        out.curve_length = arc_length(&pieces, 0.0, 1.0);
        let written = match self.law {
            TimingLaw::Uniform if self.direct => {
                super::uniform::write_direct(&pieces, &self.horizon, n, out);
                Ok(())
            }
            TimingLaw::Uniform => {
                self.uniform.prepare(&self.spline, &self.horizon, order, n);
                self.uniform.write(self.spline.degree(), points, n, out);
                Ok(())
            }
            TimingLaw::ConstantSpeed { speed } => constant_speed::write_jets(self, speed, points, &pieces, out),
        };
        out.pieces = pieces;
        written
    }
}
