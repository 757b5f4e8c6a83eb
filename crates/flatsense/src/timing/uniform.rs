//! The uniform law `s = t / T`: every sample sits at a fixed curve parameter, so its jet is a
//! fixed linear map of the control points, built once per spline, horizon and order.

use super::{Jets, KNOT_SNAP};
use crate::Real;
use crate::horizon::Horizon;
use crate::spline::{BSpline, Piecewise, combine};
use crate::taylor::MAX_ORDER;
use nalgebra::SVector;

/// Under [`TimingLaw::Uniform`] the samples sit at fixed curve parameters `s_j = t_j / T`, so
/// the jet at sample `j` is a fixed linear map of the `degree + 1` control points whose basis
/// functions do not vanish there: `xi^(m)(t_j) = T^-m sum_i N_(first + i)^(m)(s_j) P_(first + i)`.
/// The weights are computed once per spline, horizon and order (the Cox-de Boor recursion),
/// and each evaluation is `(order + 1)(degree + 1)` multiply-adds per coordinate and sample.
#[derive(Debug, Clone, Default)]
pub(super) struct UniformMaps {
    /// `(T, dT, order, degree, L)` the maps were built for
    key: (f64, f64, usize, usize, usize),
    /// `s_j` (snapped to a knot within [`KNOT_SNAP`])
    s: Vec<f64>,
    /// index of the first control point of sample `j`
    first: Vec<usize>,
    /// `weights[(j * (order + 1) + m) * (degree + 1) + i]`
    weights: Vec<f64>,
    /// the samples on an interior knot: `(sample, first control point, weights)` of the left
    /// limits (the span that ends there)
    left: Vec<(usize, usize, Vec<f64>)>,
}

impl UniformMaps {
    /// Builds the maps of the first `samples` samples unless they are built.
    pub(super) fn prepare(&mut self, spline: &BSpline, horizon: &Horizon, order: usize, samples: usize) {
        let key = (horizon.duration, horizon.step, order, spline.degree(), spline.count());
        if self.key == key && self.s.len() >= samples {
            return;
        }
        let (p1, width) = (spline.degree() + 1, order + 1);
        let inv_t = 1.0 / horizon.duration;
        let mut ws = spline.workspace(order);
        let mut weights = |s: f64, span: usize, out: &mut Vec<f64>| {
            let first = spline.basis_in_span(s, span, order, &mut ws);
            let mut factor = 1.0;
            for m in 0..width {
                out.extend(ws.derivatives(m).iter().map(|w| w * factor));
                factor *= inv_t;
            }
            first
        };
        *self = Self { key, ..Self::default() };
        let knots = spline.interior_knots();
        for j in 0..samples {
            let s = horizon.time(j) * inv_t;
            let knot = knots.iter().copied().find(|b| (s - b).abs() <= KNOT_SNAP);
            let s = knot.unwrap_or(s);
            let span = spline.span(s);
            self.first.push(weights(s, span, &mut self.weights));
            self.s.push(s);
            if knot.is_some() {
                let mut left = Vec::with_capacity(width * p1);
                let first = weights(s, span - 1, &mut left);
                self.left.push((j, first, left));
            }
        }
    }

    /// Writes the jets of the first `n` samples of control points `points` into `out` (shaped by
    /// the caller: `n` jets of `width` entries), the left limits of the samples on a knot apart.
    pub(super) fn write<T: Real, const K: usize>(
        &self,
        degree: usize,
        points: &[SVector<T, K>],
        n: usize,
        out: &mut Jets<T, K>,
    ) {
        let width = out.order + 1;
        let block = width * (degree + 1);
        for j in 0..n {
            let jet = &mut out.values[j * width..(j + 1) * width];
            apply_map(&self.weights[j * block..(j + 1) * block], self.first[j], points, jet);
            out.s.push(T::cst(self.s[j]));
        }
        // a sample on a knot: right limit as the value, left limit kept apart
        for (j, first, weights) in self.left.iter().take_while(|l| l.0 < n) {
            let start = out.left_values.len();
            out.left_values.resize(start + width, SVector::zeros());
            apply_map(weights, *first, points, &mut out.left_values[start..]);
            out.left.push(*j);
        }
    }
}

/// The jets of the first `n` samples of the curve in piecewise form `pieces` under the uniform law,
/// evaluated from the pieces (`xi^(m)(t_j) = T^-m gamma^(m)(t_j / T)`), into `out` (shaped by the
/// caller); a sample within [`KNOT_SNAP`] of a knot lies on it, its left limit kept apart.
pub(super) fn write_direct<T: Real, const K: usize>(
    pieces: &Piecewise<T, K>,
    horizon: &Horizon,
    n: usize,
    out: &mut Jets<T, K>,
) {
    let width = out.order + 1;
    let inv_t = 1.0 / horizon.duration;
    let mut g = [SVector::<T, K>::zeros(); MAX_ORDER + 1];
    let scale = |g: &[SVector<T, K>], jet: &mut [SVector<T, K>]| {
        let mut factor = 1.0;
        for (o, gm) in jet.iter_mut().zip(g) {
            *o = gm.map(|x| x * factor);
            factor *= inv_t;
        }
    };
    for j in 0..n {
        let s = horizon.time(j) * inv_t;
        let knot = pieces.break_near(s, KNOT_SNAP);
        let s = knot.unwrap_or(s);
        pieces.evaluate(s, &mut g[..width]);
        scale(&g[..width], &mut out.values[j * width..(j + 1) * width]);
        out.s.push(T::cst(s));
        if knot.is_some() {
            pieces.evaluate_left(s, &mut g[..width]);
            let start = out.left_values.len();
            out.left_values.resize(start + width, SVector::zeros());
            scale(&g[..width], &mut out.left_values[start..]);
            out.left.push(j);
        }
    }
}

/// `sum_i weights[m * (degree + 1) + i] P_(first + i)` for `m = 0..out.len()`.
fn apply_map<T: Real, const K: usize>(
    weights: &[f64],
    first: usize,
    points: &[SVector<T, K>],
    out: &mut [SVector<T, K>],
) {
    let p1 = weights.len() / out.len();
    for (o, w) in out.iter_mut().zip(weights.chunks_exact(p1)) {
        *o = combine(points, first, w);
    }
}
