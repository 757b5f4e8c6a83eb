//! Clamped B-splines on `s in [0, 1]` (letter Sec. III-B): Cox–de Boor basis and derivatives of any
//! order.
//!
//! The curve `gamma(s) = sum_j P_j B_j^alpha(s)` has degree `alpha`, `L` control points in `R^k`
//! and the knot vector `(0,...,0, 1/(L-alpha), ..., (L-alpha-1)/(L-alpha), 1,...,1)` with
//! `alpha + 1` repeated end knots, so that `gamma(0) = P_1` and `gamma(1) = P_L`. Outside `[0, 1]`
//! the first or last polynomial piece is continued, which keeps the constant-speed timing law
//! smooth while the optimiser explores curves that are too short.

mod piecewise;

pub(crate) use piecewise::{Piecewise, combine};

use crate::Real;
use nalgebra::SVector;
use thiserror::Error;

/// Errors of the spline layer.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum SplineError {
    /// The degree must be at least one.
    #[error("spline.degree = {degree} must be at least 1")]
    ZeroDegree {
        /// the degree given
        degree: usize,
    },
    /// The number of control points must exceed the degree.
    #[error("spline.degree = {degree} must be smaller than spline.control_points = {count}")]
    TooFewControlPoints {
        /// the degree given
        degree: usize,
        /// the number of control points given
        count: usize,
    },
}

/// A clamped, uniform B-spline basis of a given degree and number of control points.
#[derive(Debug, Clone, PartialEq)]
pub struct BSpline {
    degree: usize,
    count: usize,
    knots: Vec<f64>,
    /// the piecewise form's map from control points to Taylor coefficients, per knot span of
    /// positive length ([`BSpline::piecewise`]): computed once, the knots being fixed
    spans: Vec<SpanBasis>,
}

/// One knot span `[a, b)` of the piecewise form: `c_m = (sum_j w[m][j] P_{first + j}) / m!` with
/// `w[m][j]` the `m`-th derivative at `a` of basis function `first + j`.
#[derive(Debug, Clone, PartialEq)]
struct SpanBasis {
    start: f64,
    first: usize,
    /// `weights[m * (degree + 1) + j]`
    weights: Vec<f64>,
}

/// Work memory of the basis evaluation, allocated once per evaluator (no allocation per sample).
#[derive(Debug, Clone)]
pub struct BasisWorkspace {
    degree: usize,
    max_order: usize,
    ndu: Vec<f64>,
    a: Vec<f64>,
    left: Vec<f64>,
    right: Vec<f64>,
    /// `ders[k * (degree + 1) + j]`: k-th derivative of basis function `first + j`.
    ders: Vec<f64>,
    first: usize,
    order: usize,
}

impl BSpline {
    /// A clamped uniform basis of `degree` with `count` control points.
    pub fn new(degree: usize, count: usize) -> Result<Self, SplineError> {
        if degree == 0 {
            return Err(SplineError::ZeroDegree { degree });
        }
        if degree >= count {
            return Err(SplineError::TooFewControlPoints { degree, count });
        }
        let interior = count - degree - 1;
        let mut knots = vec![0.0; degree + 1];
        for j in 1..=interior {
            knots.push(j as f64 / (interior + 1) as f64);
        }
        knots.extend(std::iter::repeat_n(1.0, degree + 1));
        let mut spline = Self { degree, count, knots, spans: Vec::new() };
        let mut ws = spline.workspace(degree);
        for span in degree..count {
            let start = spline.knots[span];
            if spline.knots[span + 1] > start {
                let first = spline.basis(start, degree, &mut ws);
                spline.spans.push(SpanBasis { start, first, weights: ws.ders.clone() });
            }
        }
        Ok(spline)
    }

    /// The degree `alpha`.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// The number of control points `L`.
    pub fn count(&self) -> usize {
        self.count
    }

    /// The knot vector (length `L + alpha + 1`).
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// The distinct knot values in `(0, 1)`, where derivatives of order `alpha` jump.
    pub fn interior_knots(&self) -> &[f64] {
        &self.knots[self.degree + 1..self.count]
    }

    /// A workspace able to evaluate derivatives up to `max_order`.
    pub fn workspace(&self, max_order: usize) -> BasisWorkspace {
        let p1 = self.degree + 1;
        BasisWorkspace {
            degree: self.degree,
            max_order,
            ndu: vec![0.0; p1 * p1],
            a: vec![0.0; 2 * p1],
            left: vec![0.0; p1],
            right: vec![0.0; p1],
            ders: vec![0.0; (max_order + 1) * p1],
            first: 0,
            order: 0,
        }
    }

    /// Index `i` of the knot span `[u_i, u_{i+1})` holding `s`, clamped to the first and last
    /// non-empty spans (so that values outside `[0, 1]` extrapolate the end pieces).
    pub fn span(&self, s: f64) -> usize {
        let p = self.degree;
        let last = self.count - 1;
        if s >= self.knots[last + 1] {
            return last;
        }
        if s <= self.knots[p] {
            return p;
        }
        // binary search in [p, last]
        let (mut lo, mut hi) = (p, last + 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if s < self.knots[mid] {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }

    /// Evaluates the non-zero basis functions at `s` and their derivatives up to `order`
    /// (The NURBS Book, algorithm A2.3). Returns the index of the first non-zero function.
    ///
    /// # Panics
    /// If `order` exceeds the workspace's `max_order` or the workspace belongs to another degree
    /// (a programming error, not an input error).
    pub fn basis(&self, s: f64, order: usize, ws: &mut BasisWorkspace) -> usize {
        self.basis_in_span(s, self.span(s), order, ws)
    }

    /// [`BSpline::basis`] with the polynomials of knot span `i` (`degree <= i < L`, a span of
    /// positive length): at a knot, span `i - 1` gives the left limits. Returns `i - degree`.
    ///
    /// # Panics
    /// As [`BSpline::basis`], and for a span index out of range.
    pub fn basis_in_span(&self, s: f64, i: usize, order: usize, ws: &mut BasisWorkspace) -> usize {
        assert!(order <= ws.max_order && ws.degree == self.degree, "workspace too small");
        assert!(i >= self.degree && i < self.count, "span {i} out of range");
        let p = self.degree;
        let p1 = p + 1;
        let u = &self.knots;
        ws.ndu[0] = 1.0;
        for j in 1..=p {
            ws.left[j] = s - u[i + 1 - j];
            ws.right[j] = u[i + j] - s;
            let mut saved = 0.0;
            for r in 0..j {
                // lower triangle: knot differences
                ws.ndu[j * p1 + r] = ws.right[r + 1] + ws.left[j - r];
                let temp = ws.ndu[r * p1 + j - 1] / ws.ndu[j * p1 + r];
                // upper triangle: basis functions
                ws.ndu[r * p1 + j] = saved + ws.right[r + 1] * temp;
                saved = ws.left[j - r] * temp;
            }
            ws.ndu[j * p1 + j] = saved;
        }
        for j in 0..=p {
            ws.ders[j] = ws.ndu[j * p1 + p];
        }
        for k in 1..=order {
            for j in 0..=p {
                ws.ders[k * p1 + j] = 0.0;
            }
        }
        let top = order.min(p);
        for r in 0..=p {
            let (mut s1, mut s2) = (0usize, 1usize);
            ws.a[0] = 1.0;
            for k in 1..=top {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if r >= k {
                    let rk = rk as usize;
                    ws.a[s2 * p1] = ws.a[s1 * p1] / ws.ndu[(pk + 1) * p1 + rk];
                    d = ws.a[s2 * p1] * ws.ndu[rk * p1 + pk];
                }
                let j1 = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2 = if r as isize - 1 <= pk as isize { k - 1 } else { p - r };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    ws.a[s2 * p1 + j] = (ws.a[s1 * p1 + j] - ws.a[s1 * p1 + j - 1]) / ws.ndu[(pk + 1) * p1 + idx];
                    d += ws.a[s2 * p1 + j] * ws.ndu[idx * p1 + pk];
                }
                if r <= pk {
                    ws.a[s2 * p1 + k] = -ws.a[s1 * p1 + k - 1] / ws.ndu[(pk + 1) * p1 + r];
                    d += ws.a[s2 * p1 + k] * ws.ndu[r * p1 + pk];
                }
                ws.ders[k * p1 + r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut factor = p as f64;
        for k in 1..=top {
            for j in 0..=p {
                ws.ders[k * p1 + j] *= factor;
            }
            factor *= (p - k) as f64;
        }
        ws.first = i - p;
        ws.order = order;
        i - p
    }

    /// Curve derivatives `gamma^(j)(s)`, `j = 0..out.len()-1`, with control points `points`
    /// (length `L`).
    pub fn evaluate<T: Real, const K: usize>(
        &self,
        points: &[SVector<T, K>],
        s: f64,
        ws: &mut BasisWorkspace,
        out: &mut [SVector<T, K>],
    ) {
        debug_assert_eq!(points.len(), self.count);
        let order = out.len() - 1;
        let first = self.basis(s, order, ws);
        let p1 = self.degree + 1;
        for (k, o) in out.iter_mut().enumerate() {
            *o = combine(points, first, &ws.ders[k * p1..(k + 1) * p1]);
        }
    }
}

impl BasisWorkspace {
    /// The `k`-th derivative of basis function `index` from the last [`BSpline::basis`] call
    /// (zero for functions that vanish at that point).
    pub fn derivative(&self, k: usize, index: usize) -> f64 {
        let p1 = self.degree + 1;
        if k > self.order || index < self.first || index >= self.first + p1 {
            return 0.0;
        }
        self.ders[k * p1 + index - self.first]
    }

    /// The `k`-th derivatives of the `degree + 1` basis functions that do not vanish at the point
    /// of the last [`BSpline::basis`] call (from its returned index on); `k` at most its order.
    pub fn derivatives(&self, k: usize) -> &[f64] {
        assert!(k <= self.order, "derivative order {k} above the evaluated {}", self.order);
        let p1 = self.degree + 1;
        &self.ders[k * p1..(k + 1) * p1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn rejects_bad_shapes() {
        assert_eq!(BSpline::new(0, 4), Err(SplineError::ZeroDegree { degree: 0 }));
        let err = BSpline::new(7, 6).unwrap_err();
        assert_eq!(err.to_string(), "spline.degree = 7 must be smaller than spline.control_points = 6");
    }

    #[test]
    fn knots_are_clamped_and_uniform() {
        let b = BSpline::new(2, 6).unwrap();
        assert_eq!(b.knots(), &[0.0, 0.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.0, 1.0]);
        assert_eq!(b.interior_knots(), &[0.25, 0.5, 0.75]);
        assert_eq!(b.span(0.0), 2);
        assert_eq!(b.span(0.3), 3);
        assert_eq!(b.span(1.0), 5);
        assert_eq!(b.span(1.7), 5);
    }

    #[test]
    fn evaluates_a_bezier_curve_exactly() {
        // degree 3 with 4 points is a cubic Bezier curve
        let b = BSpline::new(3, 4).unwrap();
        let pts: Vec<Vector2<f64>> =
            vec![Vector2::new(0.0, 0.0), Vector2::new(1.0, 2.0), Vector2::new(3.0, 3.0), Vector2::new(4.0, 0.0)];
        let mut ws = b.workspace(3);
        let mut out = [Vector2::zeros(); 4];
        let s = 0.3;
        b.evaluate(&pts, s, &mut ws, &mut out);
        let m = 1.0 - s;
        let bez = pts[0] * m.powi(3) + pts[1] * (3.0 * m * m * s) + pts[2] * (3.0 * m * s * s) + pts[3] * s.powi(3);
        assert_relative_eq!(out[0], bez, epsilon = 1e-14);
        let d1 =
            (pts[1] - pts[0]) * (3.0 * m * m) + (pts[2] - pts[1]) * (6.0 * m * s) + (pts[3] - pts[2]) * (3.0 * s * s);
        assert_relative_eq!(out[1], d1, epsilon = 1e-13);
        let d3 = (pts[3] - pts[2] * 3.0 + pts[1] * 3.0 - pts[0]) * 6.0;
        assert_relative_eq!(out[3], d3, epsilon = 1e-12);
    }
}
