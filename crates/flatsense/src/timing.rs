//! Timing laws `s(t)` along the spline and the flat jets `xi^(j)(t)` they produce
//! (DESIGN.md section 4).
//!
//! Samples lie on the half-step grid `t = j dT / 2`, `j = 0..2N`: the even ones are the
//! measurement times `t_i`, the odd ones the RK4 and Simpson midpoints.

use crate::Real;
use crate::linalg::norm_squared;
use crate::real::Grad;
use crate::spline::{BSpline, Piecewise, combine};
use crate::taylor::{MAX_ORDER, Series, compose};

/// Largest spline degree of the piecewise form.
const MAX_DEGREE: usize = 15;
use nalgebra::SVector;
use thiserror::Error;

/// How the curve parameter advances with time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimingLaw {
    /// The letter's arc-length law: `t = (integral_0^s ||gamma'(sigma)|| d sigma) / speed`.
    ConstantSpeed {
        /// speed along the curve, m/s
        speed: f64,
    },
    /// `s = (t - t0) / T`.
    Uniform,
}

/// The planning horizon: `T`, `dT` and `N = T / dT`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Horizon {
    /// duration `T`, s
    pub duration: f64,
    /// sampling time `dT`, s
    pub step: f64,
    /// number of steps `N`
    pub steps: usize,
}

impl Horizon {
    /// `N = round(T / dT)` steps of `dT` (the scenario checks that `dT` divides `T`).
    pub fn new(duration: f64, step: f64) -> Self {
        Self { duration, step, steps: (duration / step).round() as usize }
    }
    /// Number of half-step samples `2N + 1`.
    pub fn samples(&self) -> usize {
        2 * self.steps + 1
    }
    /// Time of half-step sample `j`, s.
    pub fn time(&self, j: usize) -> f64 {
        0.5 * self.step * j as f64
    }
}

/// Samples closer than this (in `s`) to a knot are taken to lie on it, so that the jump of the
/// highest derivative is attributed to the right step.
pub const KNOT_SNAP: f64 = 1e-12;

/// Why flat jets could not be computed.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum TimingError {
    /// The curve's parametric speed vanished: the constant-speed law is undefined there.
    #[error("the curve has zero parametric speed at t = {time:.3} s (s = {s:.4}): the constant-speed law is undefined")]
    ZeroParametricSpeed {
        /// time, s
        time: f64,
        /// curve parameter
        s: f64,
    },
    /// The curve's derivatives overflow (control points far beyond any plausible size).
    #[error("the curve's derivatives are not finite at t = {time:.3} s (control points too large?)")]
    NonFinite {
        /// time, s
        time: f64,
    },
    /// The requested jet order exceeds what is supported.
    #[error("jet order {order} exceeds the supported maximum {max}")]
    OrderTooHigh {
        /// the order asked for
        order: usize,
        /// the maximum
        max: usize,
    },
}

/// Work memory for [`flat_jets`] (the arc-length parameters, the uniform law's sample maps),
/// allocated once per evaluator.
#[derive(Debug, Clone, Default)]
pub struct JetWorkspace {
    s: Vec<f64>,
    uniform: UniformMaps,
}

/// Under [`TimingLaw::Uniform`] the samples sit at fixed curve parameters `s_j = t_j / T`, so
/// the jet at sample `j` is a fixed linear map of the `degree + 1` control points whose basis
/// functions do not vanish there: `xi^(m)(t_j) = T^-m sum_i N_(first + i)^(m)(s_j) P_(first + i)`.
/// The weights are computed once per spline, horizon and order (the Cox-de Boor recursion),
/// and each evaluation is `(order + 1)(degree + 1)` multiply-adds per coordinate and sample.
#[derive(Debug, Clone, Default)]
struct UniformMaps {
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
    fn prepare(&mut self, spline: &BSpline, horizon: &Horizon, order: usize, samples: usize) {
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

impl JetWorkspace {
    /// Empty work memory.
    pub fn new() -> Self {
        Self::default()
    }
}

/// Gauss–Legendre nodes and weights on `[-1, 1]` (5 points, exact to degree 9).
const GAUSS: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// The output of [`flat_jets`].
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
    pieces: Piecewise<T, K>,
    value_pieces: Piecewise<f64, K>,
    value_points: Vec<SVector<f64, K>>,
}

impl<T: Real, const K: usize> Jets<T, K> {
    /// Empty buffers, to be filled by [`flat_jets`].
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

/// `integral_a^b ||gamma'(sigma)|| d sigma` (`a <= b`), split at the breaks of the piecewise form
/// (where `gamma'` has kinks).
fn arc_length<T: Real, const K: usize>(pp: &Piecewise<T, K>, a: f64, b: f64) -> T {
    if !(a.is_finite() && b.is_finite()) {
        return T::cst(f64::NAN);
    }
    let breaks = pp.breaks();
    let last = breaks.len() - 2;
    let mut total = T::zero();
    let (mut lo, mut k) = (a, pp.piece(a));
    loop {
        let hi = if k < last && breaks[k + 1] < b { breaks[k + 1] } else { b };
        total += piece_arc_length(pp, k, lo, hi);
        if hi >= b {
            return total;
        }
        lo = hi;
        k += 1;
    }
}

/// The arc length over `[lo, hi]` inside piece `k`, by 5-point Gauss–Legendre quadrature.
///
/// The quadrature is written as the linear form `sum_m c_m . mu_m` in the piece's coefficients,
/// with `mu_m = sum_g w_g m x_g^(m-1) tau(x_g)` (`tau = gamma' / ||gamma'||`, in `f64`): its value is
/// `sum_g w_g ||gamma'(x_g)||`, and for a dual scalar its derivative is exactly the derivative of
/// that quadrature (`d ||gamma'|| = tau . d gamma'`), at the cost of `(p + 1) K` dual operations
/// instead of five dual square roots.
fn piece_arc_length<T: Real, const K: usize>(pp: &Piecewise<T, K>, k: usize, lo: f64, hi: f64) -> T {
    let c = pp.coefficients(k);
    let p = c.len() - 1;
    let origin = pp.breaks()[k];
    let (mid, half) = (0.5 * (lo + hi) - origin, 0.5 * (hi - lo));
    // the derivative's coefficients m c_m in f64
    let mut dc = [SVector::<f64, K>::zeros(); MAX_DEGREE + 1];
    for m in 1..=p {
        dc[m - 1] = c[m].map(|v| v.value()) * m as f64;
    }
    let derivative = |x: f64| {
        let mut d = dc[p - 1];
        for m in (0..p - 1).rev() {
            d = d * x + dc[m];
        }
        d
    };
    if T::NDERIV == 0 {
        let mut total = 0.0;
        for (node, weight) in GAUSS {
            total += weight * derivative(mid + half * node).norm();
        }
        return T::cst(total * half);
    }
    let mut mu = [SVector::<f64, K>::zeros(); MAX_DEGREE + 1];
    for (node, weight) in GAUSS {
        let x = mid + half * node;
        let d = derivative(x);
        let speed = d.norm();
        if !speed.is_finite() {
            return T::cst(f64::NAN);
        }
        if speed == 0.0 {
            continue;
        }
        let mut scale = weight * half / speed;
        for (m, mu) in mu.iter_mut().enumerate().take(p + 1).skip(1) {
            *mu += d * (scale * m as f64);
            scale *= x;
        }
    }
    let mut total = T::zero();
    for m in 1..=p {
        for j in 0..K {
            total += c[m][j] * mu[m][j];
        }
    }
    total
}

/// Total length `integral_0^1 ||gamma'(s)|| ds` of the curve with control points `points` (m),
/// by Gauss–Legendre quadrature split at the knots.
pub fn curve_length<T: Real, const K: usize>(spline: &BSpline, points: &[SVector<T, K>]) -> T {
    let mut pp = Piecewise::new();
    spline.piecewise(points, &mut pp);
    arc_length(&pp, 0.0, 1.0)
}

/// Computes the flat jets `xi^(m)(t_j)`, `m = 0..=order`, on the half-step grid of `horizon`.
///
/// For [`TimingLaw::ConstantSpeed`], `s(t_j)` solves `ell(s) = speed t_j` in `f64` (a predictor and
/// second-order inverse-series steps on a Gauss–Legendre arc length, ~1e-16 estimated error); its
/// derivatives with respect to the control points follow by the implicit function theorem,
/// `ds = -(d ell) / ||gamma'(s)||` (the value stays the `f64` one, so that `f64` and dual passes
/// see the same trajectory), and the time derivatives of `s` in closed form (order <= 2) or by
/// Taylor-series arithmetic on `s' = speed / ||gamma'(s)||`.
pub fn flat_jets<T: Real, const K: usize>(
    spline: &BSpline,
    points: &[SVector<T, K>],
    law: &TimingLaw,
    horizon: &Horizon,
    order: usize,
    ws: &mut JetWorkspace,
    out: &mut Jets<T, K>,
) -> Result<(), TimingError> {
    if order >= MAX_ORDER {
        return Err(TimingError::OrderTooHigh { order, max: MAX_ORDER - 1 });
    }
    let n = horizon.samples();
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
    // the buffers are taken out of `out` while its other fields are written (an early return
    // only costs their reallocation next time)
    let mut pieces = std::mem::take(&mut out.pieces);
    spline.piecewise(points, &mut pieces);
    let pp = &pieces;
    let mut g = [SVector::<T, K>::zeros(); MAX_ORDER + 2];
    out.curve_length = arc_length(pp, 0.0, 1.0);
    match *law {
        TimingLaw::Uniform => {
            let maps = &mut ws.uniform;
            maps.prepare(spline, horizon, order, n);
            let block = width * (spline.degree() + 1);
            for j in 0..n {
                let jet = &mut out.values[j * width..(j + 1) * width];
                apply_map(&maps.weights[j * block..(j + 1) * block], maps.first[j], points, jet);
                out.s.push(T::cst(maps.s[j]));
            }
            // a sample on a knot: right limit as the value, left limit kept apart
            for (j, first, weights) in maps.left.iter().take_while(|l| l.0 < n) {
                let start = out.left_values.len();
                out.left_values.resize(start + width, SVector::zeros());
                apply_map(weights, *first, points, &mut out.left_values[start..]);
                out.left.push(*j);
            }
        }
        TimingLaw::ConstantSpeed { speed } => {
            let mut values = std::mem::take(&mut out.value_points);
            values.clear();
            values.extend(points.iter().map(|p| p.map(|x| x.value())));
            let mut pp_values = std::mem::take(&mut out.value_pieces);
            spline.piecewise(&values, &mut pp_values);
            solve_arc_length_parameters(&pp_values, speed, horizon, &mut ws.s)?;
            out.value_points = values;
            out.value_pieces = pp_values;
            let mut length = T::zero();
            let mut previous = 0.0;
            let mut gs = [SVector::<T, K>::zeros(); MAX_ORDER + 1];
            for j in 0..n {
                let sj = ws.s[j];
                pp.evaluate(sj, &mut g[..width + 1]);
                // s as a function of the control points (implicit function theorem): the value of
                // the f64 solve, so that both passes see the same trajectory, and the derivative
                // -(d ell / d c) / ||gamma'(s)|| of a Newton step in T
                let s_scalar = if T::NDERIV == 0 {
                    T::cst(sj)
                } else {
                    length += arc_length(pp, previous, sj);
                    previous = sj;
                    let tangent = length - T::cst(length.value());
                    T::cst(sj) - tangent / g[1].map(|x| x.value()).norm()
                };
                let delta = s_scalar - T::cst(sj);
                for m in 0..width {
                    gs[m] = g[m] + g[m + 1] * delta;
                }
                constant_speed_jet(&gs[..width], speed, order, &mut out.values[j * width..(j + 1) * width]);
                if pp.break_near(sj, KNOT_SNAP).is_some() {
                    pp.evaluate_left(sj, &mut g[..width + 1]);
                    for m in 0..width {
                        gs[m] = g[m] + g[m + 1] * delta;
                    }
                    let start = out.left_values.len();
                    out.left_values.resize(start + width, SVector::zeros());
                    constant_speed_jet(&gs[..width], speed, order, &mut out.left_values[start..]);
                    out.left.push(j);
                }
                out.s.push(s_scalar);
            }
        }
    }
    out.pieces = pieces;
    Ok(())
}

/// The derivative parts of uniform-law jets, kept between gradient passes
/// ([`flat_jets_reusing`]).
///
/// Under [`TimingLaw::Uniform`] the curve parameter `s = t / T` does not depend on the control
/// points, so every jet entry is a fixed linear combination of the control points (the piecewise
/// form, the Taylor shift to the sample and the powers of `1 / T` are all linear with `f64`
/// coefficients): its derivative part is the same combination of theirs, whatever their values.
/// The planner seeds the free control points with unit vectors, and the quadrotor's pinned points
/// are affine in the free thrust and thrust rate, so every gradient pass of a solve seeds the
/// same derivative parts and only the first needs the dual-number jets.
#[derive(Debug, Clone, Default)]
pub struct JetTangents<const W: usize, const K: usize> {
    /// derivative parts of the control points the kept jets came from (empty: nothing kept)
    points: Vec<[SVector<f64, W>; K]>,
    /// `(samples, order)` of the kept jets
    shape: (usize, usize),
    /// derivative parts of [`Jets::values`]
    values: Vec<[SVector<f64, W>; K]>,
    /// derivative parts of [`Jets::left_values`]
    left_values: Vec<[SVector<f64, W>; K]>,
    /// work memory of the `f64` jets
    value_points: Vec<SVector<f64, K>>,
    value_jets: Jets<f64, K>,
}

impl<const W: usize, const K: usize> JetTangents<W, K> {
    /// Whether the next [`flat_jets_reusing`] with control points `points` (jets up to `order`
    /// on the samples of `horizon`) reuses the kept derivative parts.
    pub fn reusable(&self, law: &TimingLaw, horizon: &Horizon, order: usize, points: &[SVector<Grad<W>, K>]) -> bool {
        matches!(law, TimingLaw::Uniform)
            && self.shape == (horizon.samples(), order)
            && self.points.len() == points.len()
            && self.points.iter().zip(points).all(|(kept, p)| *kept == derivative_parts(p))
    }
}

fn derivative_parts<const W: usize, const K: usize>(x: &SVector<Grad<W>, K>) -> [SVector<f64, W>; K] {
    std::array::from_fn(|d| x[d].eps.0)
}

/// [`flat_jets`] for a gradient pass: under the uniform law, when the control points carry the
/// derivative parts of the last call ([`JetTangents`]), the jets are evaluated in `f64` and
/// given the kept derivative parts (the same numbers as the dual-number evaluation: the value
/// parts are computed by the same operations, the derivative parts do not depend on the values;
/// tested); otherwise the dual-number jets, whose derivative parts are kept for next time. The
/// curve length, which is not linear in the control points, is always computed in dual numbers.
/// `values`, when given, are the `f64` jets of the control points' values (from a value pass of
/// the same sampler), which spares evaluating them again.
#[allow(clippy::too_many_arguments)]
pub fn flat_jets_reusing<const W: usize, const K: usize>(
    spline: &BSpline,
    points: &[SVector<Grad<W>, K>],
    law: &TimingLaw,
    horizon: &Horizon,
    order: usize,
    ws: &mut JetWorkspace,
    kept: &mut JetTangents<W, K>,
    values: Option<&Jets<f64, K>>,
    out: &mut Jets<Grad<W>, K>,
) -> Result<(), TimingError> {
    if !kept.reusable(law, horizon, order, points) {
        kept.points.clear();
        flat_jets(spline, points, law, horizon, order, ws, out)?;
        if matches!(law, TimingLaw::Uniform) {
            kept.shape = (horizon.samples(), order);
            kept.points.extend(points.iter().map(derivative_parts));
            kept.values.clear();
            kept.values.extend(out.values.iter().map(derivative_parts));
            kept.left_values.clear();
            kept.left_values.extend(out.left_values.iter().map(derivative_parts));
        }
        return Ok(());
    }
    let values = match values {
        Some(values) if values.order == order && values.values.len() == horizon.samples() * (order + 1) => values,
        _ => {
            kept.value_points.clear();
            kept.value_points.extend(points.iter().map(|p| p.map(|x| x.re)));
            flat_jets(spline, &kept.value_points, law, horizon, order, ws, &mut kept.value_jets)?;
            &kept.value_jets
        }
    };
    let attach = |x: &SVector<f64, K>, eps: &[SVector<f64, W>; K]| -> SVector<Grad<W>, K> {
        SVector::from_fn(|d, _| Grad::from_parts(x[d], eps[d]))
    };
    out.order = values.order;
    out.values.clear();
    out.values.extend(values.values.iter().zip(&kept.values).map(|(x, eps)| attach(x, eps)));
    out.s.clear();
    out.s.extend(values.s.iter().map(|&s| Grad::from_re(s)));
    out.left.clone_from(&values.left);
    out.left_values.clear();
    out.left_values.extend(values.left_values.iter().zip(&kept.left_values).map(|(x, eps)| attach(x, eps)));
    let mut pieces = std::mem::take(&mut out.pieces);
    spline.piecewise(points, &mut pieces);
    out.curve_length = arc_length(&pieces, 0.0, 1.0);
    out.pieces = pieces;
    Ok(())
}

/// The dual jets a partial gradient pass needs ([`crate::trajectory::Sampler::sample_partial`]):
/// the order-0 entries `xi(t_j)` at every sample (into `zeroth`) and the whole jets at the samples
/// `wanted` (into `jets`, `order + 1` entries per sample), the same numbers as [`flat_jets_reusing`]
/// gives at those entries. `values` are the `f64` jets of the control points' values. When the
/// kept derivative parts serve, only those entries are assembled and the curve length is not
/// computed (`None`); otherwise all jets are evaluated in dual numbers into `scratch` (their
/// derivative parts kept) and the curve length is returned.
#[allow(clippy::too_many_arguments)]
pub fn flat_jets_partial<const W: usize, const K: usize>(
    spline: &BSpline,
    points: &[SVector<Grad<W>, K>],
    law: &TimingLaw,
    horizon: &Horizon,
    order: usize,
    ws: &mut JetWorkspace,
    kept: &mut JetTangents<W, K>,
    values: &Jets<f64, K>,
    wanted: &[usize],
    zeroth: &mut Vec<SVector<Grad<W>, K>>,
    jets: &mut Vec<SVector<Grad<W>, K>>,
    scratch: &mut Jets<Grad<W>, K>,
) -> Result<Option<Grad<W>>, TimingError> {
    let (n, width) = (horizon.samples(), order + 1);
    zeroth.clear();
    jets.clear();
    let wanted = || wanted.iter().copied().filter(|&j| j < n);
    let shaped = values.order == order && values.values.len() == n * width;
    if shaped && kept.reusable(law, horizon, order, points) && kept.values.len() == n * width {
        let attach = |k: usize| -> SVector<Grad<W>, K> {
            let (x, eps) = (&values.values[k], &kept.values[k]);
            SVector::from_fn(|d, _| Grad::from_parts(x[d], eps[d]))
        };
        zeroth.extend((0..n).map(|j| attach(j * width)));
        for j in wanted() {
            jets.extend((0..width).map(|m| attach(j * width + m)));
        }
        return Ok(None);
    }
    flat_jets_reusing(spline, points, law, horizon, order, ws, kept, shaped.then_some(values), scratch)?;
    zeroth.extend((0..n).map(|j| scratch.values[j * width]));
    for j in wanted() {
        jets.extend_from_slice(scratch.at(j));
    }
    Ok(Some(scratch.curve_length))
}

/// Finds `s_j` with `ell(s_j) = speed t_j` in `f64`.
///
/// From `s_{j-1}`, a second-order predictor of `s(ell)`, then steps of the inverse series to second
/// order (`s* = s - n - ell'' n^2 / (2 ell')` with the Newton step `n = r / ell'` of the residual
/// `r`: cubic convergence), each with one Gauss–Legendre arc length. The predictor's error is
/// `O(d ell^3)`, so one step usually meets the `1e-16` relative error estimate; what is left is the
/// quadrature's own error (the root is that of the Gauss arc length, whose slope differs slightly
/// from `||gamma'||`: ~1e-13 in `s` on sharply bending starts).
fn solve_arc_length_parameters<const K: usize>(
    pp: &Piecewise<f64, K>,
    speed: f64,
    horizon: &Horizon,
    s_out: &mut Vec<f64>,
) -> Result<(), TimingError> {
    s_out.clear();
    s_out.push(0.0);
    let mut d = [SVector::<f64, K>::zeros(); 4];
    let (mut s, mut length) = (0.0, 0.0);
    pp.evaluate(s, &mut d);
    for j in 1..horizon.samples() {
        let target = speed * horizon.time(j);
        let time = horizon.time(j);
        // `d` holds the derivatives at `s` or within one (tiny) correction step of it
        let speed_s = d[1].norm();
        if !speed_s.is_finite() {
            return Err(TimingError::NonFinite { time });
        }
        if speed_s <= 1e-12 {
            return Err(TimingError::ZeroParametricSpeed { time, s });
        }
        // second-order predictor of s(ell): ds/dell = 1 / |g'|, d2s/dell2 = -(g'.g'') / |g'|^4
        let dc = target - length;
        let start = s;
        let mut next = s + dc / speed_s - 0.5 * dc * dc * d[1].dot(&d[2]) / speed_s.powi(4);
        if next <= start {
            next = s + dc / speed_s;
        }
        let mut piece = 0.0;
        for _ in 0..50 {
            if !next.is_finite() {
                return Err(TimingError::NonFinite { time });
            }
            piece = arc_length(pp, start, next);
            let residual = length + piece - target;
            pp.evaluate(next, &mut d);
            let slope = d[1].norm();
            if !slope.is_finite() || !piece.is_finite() {
                return Err(TimingError::NonFinite { time });
            }
            if slope <= 1e-12 || next < start {
                return Err(TimingError::ZeroParametricSpeed { time, s: next });
            }
            // ell' = |g'|, ell'' = g'.g'' / |g'|, ell''' = (|g''|^2 + g'.g''' - ell''^2) / |g'|
            let second = d[1].dot(&d[2]) / slope;
            let third = (d[2].norm_squared() + d[1].dot(&d[3]) - second * second) / slope;
            let (a2, a3) = (second / slope, third / slope);
            let newton = residual / slope;
            let step = newton + 0.5 * a2 * newton * newton;
            let piece_used = pp.piece(next);
            next -= step;
            // the series' next term, |a2^2 / 2 - a3 / 6| n^3, estimates the error left, provided
            // the step stays in the piece whose derivatives it used (g'' jumps at the breaks)
            let error = (0.5 * a2 * a2 - a3 / 6.0).abs() * newton.abs().powi(3);
            let same_piece = pp.piece(next) == piece_used;
            if (same_piece && error < 1e-16 * (1.0 + next.abs())) || step.abs() < 1e-15 * (1.0 + next.abs()) {
                // the piece to the corrected `next`, to the same order
                piece -= residual;
                break;
            }
        }
        length += piece;
        s = next;
        s_out.push(s);
    }
    Ok(())
}

/// Time jet of `xi(t) = gamma(s(t))` with `s' = speed / ||gamma'(s)||`, given the curve
/// derivatives `gs[m] = gamma^(m)(s(t))`.
///
/// Orders up to 2 (the unicycle's) in closed form: `xi' = speed gamma' / ||gamma'||`,
/// `xi'' = speed^2 (gamma'' - gamma' (gamma' . gamma'') / ||gamma'||^2) / ||gamma'||^2`; higher
/// orders by Taylor-series arithmetic. Writes `xi^(m)`, `m = 0..=order`, into `jet`.
fn constant_speed_jet<T: Real, const K: usize>(
    gs: &[SVector<T, K>],
    speed: f64,
    order: usize,
    jet: &mut [SVector<T, K>],
) {
    if order <= 2 {
        jet[0] = gs[0];
        if order >= 1 {
            let squared = norm_squared(&gs[1]);
            let rate = T::cst(speed) / squared.sqrt();
            jet[1] = gs[1] * rate;
            if order == 2 {
                let along = gs[1].dot(&gs[2]) / squared;
                jet[2] = (gs[2] - gs[1] * along) * (rate * rate);
            }
        }
        return;
    }
    // sigma(tau) = s(t + tau) - s(t), built order by order
    let mut sigma = Series::<T>::zero();
    let mut comp = [T::zero(); MAX_ORDER + 1];
    for k in 0..order {
        // series of gamma'(s(t + tau)) up to order k, per component, and its squared norm
        let mut w = Series::<T>::zero();
        for d in 0..K {
            for (m, c) in comp.iter_mut().enumerate().take(k + 1) {
                *c = gs.get(m + 1).map_or(T::zero(), |g| g[d]);
            }
            let gp = compose(&comp[..k + 1], &sigma, k);
            let sq = gp.mul(&gp, k);
            for m in 0..=k {
                w.c[m] += sq.c[m];
            }
        }
        let inv = w.powf(-0.5, k);
        sigma.c[k + 1] = inv.c[k] * (speed / (k + 1) as f64);
    }
    for d in 0..K {
        for (m, c) in comp.iter_mut().enumerate().take(order + 1) {
            *c = gs[m][d];
        }
        let xi = compose(&comp[..order + 1], &sigma, order);
        for (m, j) in jet.iter_mut().enumerate().take(order + 1) {
            j[d] = xi.derivative(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn constant_speed_on_a_straight_line_is_uniform_motion() {
        // control points on a line, unevenly spaced: the curve is a line but not at constant
        // parametric speed
        let spline = BSpline::new(2, 5).unwrap();
        let pts: Vec<Vector2<f64>> = [0.0, 1.0, 5.0, 6.0, 20.0].iter().map(|&x| Vector2::new(x, 2.0 * x)).collect();
        let horizon = Horizon::new(10.0, 0.1);
        let mut ws = JetWorkspace::new();
        let mut jets = Jets::new();
        let speed = 1.5;
        flat_jets(&spline, &pts, &TimingLaw::ConstantSpeed { speed }, &horizon, 3, &mut ws, &mut jets).unwrap();
        let dir = Vector2::new(1.0, 2.0) / 5f64.sqrt();
        for j in 0..horizon.samples() {
            let t = horizon.time(j);
            let jet = jets.at(j);
            assert_relative_eq!(jet[0], dir * (speed * t), epsilon = 1e-9);
            assert_relative_eq!(jet[1], dir * speed, epsilon = 1e-9);
            assert_relative_eq!(jet[2].norm(), 0.0, epsilon = 1e-7);
            assert_relative_eq!(jet[3].norm(), 0.0, epsilon = 1e-6);
        }
        assert_relative_eq!(jets.curve_length, 20.0 * 5f64.sqrt(), epsilon = 1e-9);
    }

    #[test]
    fn constant_speed_on_a_circle_has_centripetal_acceleration() {
        // a degree-5 Bezier approximation is not a circle; instead check speed and the
        // curvature relation |xi''| = speed^2 kappa on a generic curve against finite differences
        let spline = BSpline::new(3, 6).unwrap();
        let pts: Vec<Vector2<f64>> = [(0.0, 0.0), (2.0, 0.0), (4.0, 3.0), (3.0, 6.0), (0.0, 7.0), (-2.0, 5.0)]
            .iter()
            .map(|&(x, y)| Vector2::new(x, y))
            .collect();
        let horizon = Horizon::new(8.0, 0.01);
        let mut ws = JetWorkspace::new();
        let mut jets = Jets::new();
        flat_jets(&spline, &pts, &TimingLaw::ConstantSpeed { speed: 1.0 }, &horizon, 3, &mut ws, &mut jets).unwrap();
        let h = horizon.time(1);
        for j in (2..horizon.samples() - 2).step_by(37) {
            assert_relative_eq!(jets.at(j)[1].norm(), 1.0, epsilon = 1e-10);
            for m in 0..3 {
                let fd = (jets.at(j + 1)[m] - jets.at(j - 1)[m]) / (2.0 * h);
                assert_relative_eq!(jets.at(j)[m + 1], fd, epsilon = 2e-4, max_relative = 2e-4);
            }
        }
    }
    /// Dual control points with values `values(i, d)` and derivative parts `tangent(i, d)`.
    fn dual_points(
        count: usize,
        values: impl Fn(usize, usize) -> f64,
        tangent: impl Fn(usize, usize) -> SVector<f64, 6>,
    ) -> Vec<SVector<Grad<6>, 2>> {
        (0..count).map(|i| SVector::from_fn(|d, _| Grad::from_parts(values(i, d), tangent(i, d)))).collect()
    }

    fn assert_same_jets(a: &Jets<Grad<6>, 2>, b: &Jets<Grad<6>, 2>) {
        let same = |x: &Grad<6>, y: &Grad<6>| x.re == y.re && x.eps.0 == y.eps.0;
        assert_eq!(a.order, b.order);
        assert_eq!(a.values.len(), b.values.len());
        assert!(a.values.iter().zip(&b.values).all(|(x, y)| (0..2).all(|d| same(&x[d], &y[d]))));
        assert_eq!(a.left, b.left);
        assert_eq!(a.left_values.len(), b.left_values.len());
        assert!(a.left_values.iter().zip(&b.left_values).all(|(x, y)| (0..2).all(|d| same(&x[d], &y[d]))));
        assert!(a.s.iter().zip(&b.s).all(|(x, y)| same(x, y)) && a.s.len() == b.s.len());
        assert!(same(&a.curve_length, &b.curve_length));
    }

    #[test]
    fn reused_uniform_law_tangents_are_those_of_the_dual_jets() {
        // degree 4, 8 points, the quadrotor's jets up to order 4; knots on samples (T = 10 s,
        // dT = 0.1 s, knots at s = 1/4, 1/2, 3/4)
        let spline = BSpline::new(4, 8).unwrap();
        let horizon = Horizon::new(10.0, 0.1);
        let law = TimingLaw::Uniform;
        let tangent = |i: usize, d: usize| SVector::<f64, 6>::from_fn(|k, _| ((i * 7 + d * 3 + k) % 5) as f64 - 1.5);
        let first = dual_points(8, |i, d| (i as f64).sin() * 3.0 + d as f64, tangent);
        let second = dual_points(8, |i, d| (i as f64 * 1.3).cos() * 5.0 - d as f64, tangent);
        let mut ws = JetWorkspace::new();
        let mut kept = JetTangents::<6, 2>::default();
        let (mut reused, mut fresh) = (Jets::new(), Jets::new());
        assert!(!kept.reusable(&law, &horizon, 4, &first));
        flat_jets_reusing(&spline, &first, &law, &horizon, 4, &mut ws, &mut kept, None, &mut reused).unwrap();
        flat_jets(&spline, &first, &law, &horizon, 4, &mut ws, &mut fresh).unwrap();
        assert_same_jets(&reused, &fresh);
        // same derivative parts, other values: the f64 jets with the kept derivative parts
        assert!(kept.reusable(&law, &horizon, 4, &second));
        // another horizon or order: computed afresh
        assert!(!kept.reusable(&law, &Horizon::new(5.0, 0.1), 4, &second));
        assert!(!kept.reusable(&law, &horizon, 3, &second));
        flat_jets_reusing(&spline, &second, &law, &horizon, 4, &mut ws, &mut kept, None, &mut reused).unwrap();
        flat_jets(&spline, &second, &law, &horizon, 4, &mut ws, &mut fresh).unwrap();
        assert!(!reused.left.is_empty(), "the knots must fall on samples for this test");
        assert_same_jets(&reused, &fresh);
        // the caller's f64 jets of the same values: the same jets again
        let values: Vec<SVector<f64, 2>> = second.iter().map(|p| p.map(|x| x.re)).collect();
        let mut value_jets = Jets::new();
        flat_jets(&spline, &values, &law, &horizon, 4, &mut ws, &mut value_jets).unwrap();
        let mut given = Jets::new();
        flat_jets_reusing(&spline, &second, &law, &horizon, 4, &mut ws, &mut kept, Some(&value_jets), &mut given)
            .unwrap();
        assert_same_jets(&given, &fresh);
        // other derivative parts: computed afresh
        let third = dual_points(8, |i, d| (i + d) as f64, |i, d| tangent(i, d) * 2.0);
        assert!(!kept.reusable(&law, &horizon, 4, &third));
        flat_jets_reusing(&spline, &third, &law, &horizon, 4, &mut ws, &mut kept, None, &mut reused).unwrap();
        flat_jets(&spline, &third, &law, &horizon, 4, &mut ws, &mut fresh).unwrap();
        assert_same_jets(&reused, &fresh);
        // the constant-speed law's jets depend on the values: never reused
        let speed = TimingLaw::ConstantSpeed { speed: 1.0 };
        assert!(!kept.reusable(&speed, &horizon, 4, &third));
    }
}
