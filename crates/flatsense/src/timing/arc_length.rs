//! Arc length of the curve (the constant-speed law and the curve-length constraint) by 5-point
//! Gauss–Legendre quadrature per polynomial piece, and the solve of `ell(s_j) = speed t_j`.

use super::TimingError;
use crate::Real;
use crate::horizon::Horizon;
use crate::spline::{BSpline, Piecewise};
use nalgebra::SVector;

/// Largest spline degree of the piecewise form.
const MAX_DEGREE: usize = 15;

/// Gauss–Legendre nodes and weights on `[-1, 1]` (5 points, exact to degree 9).
const GAUSS: [(f64, f64); 5] = [
    (0.0, 0.568_888_888_888_888_9),
    (-0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (0.538_469_310_105_683_1, 0.478_628_670_499_366_5),
    (-0.906_179_845_938_664, 0.236_926_885_056_189_1),
    (0.906_179_845_938_664, 0.236_926_885_056_189_1),
];

/// `integral_a^b ||gamma'(sigma)|| d sigma` (`a <= b`), split at the breaks of the piecewise form
/// (where `gamma'` has kinks).
pub(super) fn arc_length<T: Real, const K: usize>(pp: &Piecewise<T, K>, a: f64, b: f64) -> T {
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

/// Finds `s_j` with `ell(s_j) = speed t_j` in `f64`.
///
/// From `s_{j-1}`, a second-order predictor of `s(ell)`, then steps of the inverse series to second
/// order (`s* = s - n - ell'' n^2 / (2 ell')` with the Newton step `n = r / ell'` of the residual
/// `r`: cubic convergence), each with one Gauss–Legendre arc length. The predictor's error is
/// `O(d ell^3)`, so one step usually meets the `1e-16` relative error estimate; what is left is the
/// quadrature's own error (the root is that of the Gauss arc length, whose slope differs slightly
/// from `||gamma'||`: ~1e-13 in `s` on sharply bending starts).
pub(super) fn solve_arc_length_parameters<const K: usize>(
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
