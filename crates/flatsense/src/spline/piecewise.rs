//! The curve in piecewise-polynomial form (Taylor coefficients per knot span, built by a fixed
//! linear map of the control points per span): what the timing laws evaluate, without the basis
//! recursion.

use super::BSpline;
use crate::Real;
use nalgebra::SVector;

/// `sum_j weights[j] P_(first + j)`, skipping zero weights; products with plain numbers (a dual
/// constant would run the product rule's zero term).
pub(crate) fn combine<T: Real, const K: usize>(
    points: &[SVector<T, K>],
    first: usize,
    weights: &[f64],
) -> SVector<T, K> {
    let mut acc = SVector::<T, K>::zeros();
    for (point, &w) in points[first..first + weights.len()].iter().zip(weights) {
        if w != 0.0 {
            for d in 0..K {
                acc[d] += point[d] * w;
            }
        }
    }
    acc
}

/// The curve in piecewise-polynomial form: per knot span `[a_k, a_{k+1})` the Taylor coefficients
/// `c_m = gamma^(m)(a_k) / m!`, so that evaluation is a Taylor shift (no basis recursion). The end
/// pieces extend beyond `[0, 1]`.
#[derive(Debug, Clone)]
pub(crate) struct Piecewise<T, const K: usize> {
    degree: usize,
    breaks: Vec<f64>,
    coeffs: Vec<SVector<T, K>>,
}

impl<T: Real, const K: usize> Piecewise<T, K> {
    /// Empty buffers, filled by [`BSpline::piecewise`].
    pub fn new() -> Self {
        Self { degree: 0, breaks: Vec::new(), coeffs: Vec::new() }
    }

    /// The span starts and the final break (`0, ..., 1`).
    pub fn breaks(&self) -> &[f64] {
        &self.breaks
    }

    /// The piece whose span holds `s` (right-continuous; the first and last pieces extend
    /// beyond the ends).
    pub fn piece(&self, s: f64) -> usize {
        let spans = self.breaks.len() - 1;
        let k = self.breaks.partition_point(|&b| b <= s);
        k.clamp(1, spans) - 1
    }

    /// The coefficients `c_0..c_p` of piece `k`: `gamma(s) = sum_m c_m (s - breaks[k])^m` there.
    pub fn coefficients(&self, k: usize) -> &[SVector<T, K>] {
        let p1 = self.degree + 1;
        &self.coeffs[k * p1..(k + 1) * p1]
    }

    /// The interior break within `tolerance` of `s`, if any (where derivatives of order `degree`
    /// jump).
    pub fn break_near(&self, s: f64, tolerance: f64) -> Option<f64> {
        let inner = &self.breaks[1..self.breaks.len() - 1];
        inner.iter().copied().find(|b| (s - b).abs() <= tolerance)
    }

    /// `gamma^(j)(s)` for `j = 0..out.len()-1` (right limits at the breaks).
    pub fn evaluate(&self, s: f64, out: &mut [SVector<T, K>]) {
        self.evaluate_piece(self.piece(s), s, out);
    }

    /// Left limits `gamma^(j)(s-)`: at an interior break, the piece that ends there.
    pub fn evaluate_left(&self, s: f64, out: &mut [SVector<T, K>]) {
        let k = self.piece(s);
        let k = if k > 0 && s <= self.breaks[k] { k - 1 } else { k };
        self.evaluate_piece(k, s, out);
    }

    /// `gamma^(j)(s)` by the polynomial of piece `k` (whichever span holds `s`).
    pub(crate) fn evaluate_piece(&self, k: usize, s: f64, out: &mut [SVector<T, K>]) {
        let p1 = self.degree + 1;
        let c = &self.coeffs[k * p1..(k + 1) * p1];
        // `x` and the factorials are plain numbers: dual-times-f64 products skip the product
        // rule's zero term
        let x = s - self.breaks[k];
        if out.len() >= p1 {
            out[..p1].copy_from_slice(c);
            taylor_shift(&mut out[..p1], x);
            out[p1..].iter_mut().for_each(|o| *o = SVector::zeros());
        } else {
            let mut all = [SVector::<T, K>::zeros(); 16];
            all[..p1].copy_from_slice(c);
            taylor_shift(&mut all[..p1], x);
            out.copy_from_slice(&all[..out.len()]);
        }
        // gamma^(j) = j! b_j
        let mut factorial = 1.0;
        for (j, o) in out.iter_mut().enumerate().take(p1).skip(2) {
            factorial *= j as f64;
            for v in o.iter_mut() {
                *v *= factorial;
            }
        }
    }
}

/// Re-expands `sum_m b_m y^m` about `y = x` in place (repeated synthetic division, `p (p + 1) / 2`
/// multiply-adds for degree `p`): afterwards `b_m` is the `m`-th derivative at `x` over `m!`.
fn taylor_shift<T: Real, const K: usize>(b: &mut [SVector<T, K>], x: f64) {
    let p = b.len() - 1;
    for i in 0..p {
        for m in (i..p).rev() {
            let next = b[m + 1];
            for d in 0..K {
                b[m][d] += next[d] * x;
            }
        }
    }
}

impl<T: Real, const K: usize> Default for Piecewise<T, K> {
    fn default() -> Self {
        Self::new()
    }
}

impl BSpline {
    /// Converts the curve with control points `points` to piecewise-polynomial form.
    pub(crate) fn piecewise<T: Real, const K: usize>(&self, points: &[SVector<T, K>], out: &mut Piecewise<T, K>) {
        debug_assert_eq!(points.len(), self.count);
        let p1 = self.degree + 1;
        out.degree = self.degree;
        out.breaks.clear();
        out.coeffs.clear();
        for span in &self.spans {
            out.breaks.push(span.start);
            // the operations of `evaluate` at the break, then the division by m!
            let mut fact = 1.0;
            for m in 0..p1 {
                if m > 1 {
                    fact *= m as f64;
                }
                let acc = combine(points, span.first, &span.weights[m * p1..(m + 1) * p1]);
                out.coeffs.push(acc * T::cst(1.0 / fact));
            }
        }
        out.breaks.push(self.knots[self.count]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn piecewise_form_matches_the_basis() {
        let b = BSpline::new(3, 7).unwrap();
        let pts: Vec<Vector2<f64>> = (0..7).map(|i| Vector2::new(i as f64, ((i * i) % 5) as f64)).collect();
        let mut ws = b.workspace(4);
        let mut pp = Piecewise::new();
        b.piecewise(&pts, &mut pp);
        for s in [0.0, 0.1, 0.25, 0.3, 0.5, 0.77, 0.999, 1.0, 1.2, -0.1] {
            let mut a = [Vector2::zeros(); 5];
            let mut c = [Vector2::zeros(); 5];
            b.evaluate(&pts, s, &mut ws, &mut a);
            pp.evaluate(s, &mut c);
            for j in 0..5 {
                assert_relative_eq!(a[j], c[j], epsilon = 1e-9, max_relative = 1e-12);
            }
        }
    }
}
