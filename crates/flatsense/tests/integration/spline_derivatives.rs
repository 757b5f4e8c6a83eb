//! The clamped B-spline (docs/design.md section 4 and 8): partition of unity, clamped end
//! interpolation, derivatives of every order against finite differences of the order below,
//! vanishing derivatives above the degree, and polynomial continuation outside `[0, 1]`.

use crate::common::{rng, uniform};
use flatsense::spline::BSpline;
use nalgebra::SVector;
use rand_chacha::ChaCha8Rng;

/// Every `(degree, count)` pair tested: degrees 1..=6, from Bezier curves to many spans.
fn shapes() -> Vec<(usize, usize)> {
    (1..=6).flat_map(|p| [p + 1, p + 2, p + 4, p + 9].map(|l| (p, l))).collect()
}

fn random_points(r: &mut ChaCha8Rng, count: usize) -> Vec<SVector<f64, 3>> {
    (0..count).map(|_| SVector::from_fn(|_, _| uniform(r, -5.0, 5.0))).collect()
}

/// `gamma^(m)(s)`, `m = 0..=order`.
fn derivatives(b: &BSpline, pts: &[SVector<f64, 3>], s: f64, order: usize) -> Vec<SVector<f64, 3>> {
    let mut ws = b.workspace(order);
    let mut out = vec![SVector::zeros(); order + 1];
    b.evaluate(pts, s, &mut ws, &mut out);
    out
}

#[test]
fn basis_is_a_nonnegative_partition_of_unity() {
    let mut r = rng(31);
    for (p, l) in shapes() {
        let b = BSpline::new(p, l).expect("valid shape");
        let mut ws = b.workspace(p + 1);
        let grid = (0..=200).map(|i| i as f64 / 200.0);
        for s in grid.chain((0..200).map(|_| uniform(&mut r, 0.0, 1.0))) {
            let first = b.basis(s, p + 1, &mut ws);
            assert!(first + p < l, "degree {p}, {l} points: first non-zero function {first}");
            for k in 0..=p + 1 {
                let sum: f64 = (0..l).map(|j| ws.derivative(k, j)).sum();
                let expected = if k == 0 { 1.0 } else { 0.0 };
                // the sum of k-th derivatives is the k-th derivative of 1
                let scale = (0..l).map(|j| ws.derivative(k, j).abs()).fold(1.0, f64::max);
                assert!(
                    (sum - expected).abs() < 1e-12 * scale,
                    "degree {p}, {l} points, s = {s}: sum of order-{k} basis derivatives = {sum}"
                );
            }
            for j in 0..l {
                let value = ws.derivative(0, j);
                assert!((0.0..=1.0 + 1e-15).contains(&value), "B_{j}({s}) = {value}");
                // local support: only functions first..=first+p are non-zero
                if j < first || j > first + p {
                    assert_eq!(value, 0.0);
                }
            }
        }
    }
}

#[test]
fn clamped_ends_interpolate_and_are_tangent_to_the_control_polygon() {
    let mut r = rng(32);
    for (p, l) in shapes() {
        let b = BSpline::new(p, l).expect("valid shape");
        let pts = random_points(&mut r, l);
        let start = derivatives(&b, &pts, 0.0, 1);
        let end = derivatives(&b, &pts, 1.0, 1);
        assert!((start[0] - pts[0]).amax() < 1e-13, "degree {p}: gamma(0) = {} != P1 = {}", start[0], pts[0]);
        assert!((end[0] - pts[l - 1]).amax() < 1e-13, "degree {p}: gamma(1) = {} != PL", end[0]);
        // gamma'(0) = p / u_{p+1} (P2 - P1) with u_{p+1} = 1 / (L - p): parallel, same sense
        let factor = (p * (l - p)) as f64;
        let d0 = (pts[1] - pts[0]) * factor;
        let d1 = (pts[l - 1] - pts[l - 2]) * factor;
        assert!((start[1] - d0).amax() < 1e-11 * d0.amax(), "degree {p}, {l} points: gamma'(0) = {}", start[1]);
        assert!((end[1] - d1).amax() < 1e-11 * d1.amax(), "degree {p}, {l} points: gamma'(1) = {}", end[1]);
        assert!(start[1].cross(&(pts[1] - pts[0])).amax() < 1e-10 * d0.norm_squared());
    }
}

#[test]
fn derivatives_match_finite_differences_of_the_order_below() {
    let mut r = rng(33);
    let h = 1e-6;
    for (p, l) in shapes() {
        let b = BSpline::new(p, l).expect("valid shape");
        let knots = b.interior_knots().to_vec();
        let pts = random_points(&mut r, l);
        // a derivative's scale: the largest value of its control polygon's differences
        let scales: Vec<f64> = (0..=p)
            .map(|k| (0..=100).map(|i| derivatives(&b, &pts, i as f64 / 100.0, p)[k].amax()).fold(1.0, f64::max))
            .collect();
        let mut checked = 0;
        while checked < 40 {
            let s = uniform(&mut r, 0.0, 1.0);
            // central differences need one polynomial piece on [s - h, s + h]
            if s < h || s > 1.0 - h || knots.iter().any(|k| (k - s).abs() < 2.0 * h) {
                continue;
            }
            checked += 1;
            let at = derivatives(&b, &pts, s, p);
            let plus = derivatives(&b, &pts, s + h, p);
            let minus = derivatives(&b, &pts, s - h, p);
            for k in 1..=p {
                let fd = (plus[k - 1] - minus[k - 1]) / (2.0 * h);
                let tol = 1e-6 * scales[k] + 1e-14 * scales[k - 1] / h;
                assert!(
                    (at[k] - fd).amax() < tol,
                    "degree {p}, {l} points, s = {s}: order-{k} derivative {} vs central difference {}",
                    at[k],
                    fd
                );
            }
        }
    }
}

#[test]
fn derivatives_above_the_degree_vanish() {
    let mut r = rng(34);
    for (p, l) in shapes() {
        let b = BSpline::new(p, l).expect("valid shape");
        let pts = random_points(&mut r, l);
        for _ in 0..20 {
            let s = uniform(&mut r, -0.2, 1.2);
            let d = derivatives(&b, &pts, s, p + 2);
            assert!(d[p].amax() > 0.0, "degree {p}: the order-{p} derivative is not identically zero");
            assert_eq!(d[p + 1].amax(), 0.0, "degree {p}, s = {s}");
            assert_eq!(d[p + 2].amax(), 0.0, "degree {p}, s = {s}");
        }
    }
}

/// `sum_k d[k] delta^k / k!` and the largest term's magnitude (the scale of its rounding error).
fn taylor(d: &[SVector<f64, 3>], delta: f64) -> (SVector<f64, 3>, f64) {
    let mut term = 1.0;
    let mut out = SVector::zeros();
    let mut scale: f64 = 1.0;
    for (k, dk) in d.iter().enumerate() {
        if k > 0 {
            term *= delta / k as f64;
        }
        out += dk * term;
        scale = scale.max(dk.amax() * term.abs());
    }
    (out, scale)
}

#[test]
fn extrapolation_continues_the_end_pieces() {
    let mut r = rng(35);
    for (p, l) in shapes() {
        let b = BSpline::new(p, l).expect("valid shape");
        let pts = random_points(&mut r, l);
        let span = 1.0 / (l - p) as f64;
        // expand the first and last pieces about a point inside them
        for (inside, outside) in [(0.5 * span, [-0.3, -0.05, -1e-9]), (1.0 - 0.5 * span, [1e-9 + 1.0, 1.05, 1.3])] {
            let d = derivatives(&b, &pts, inside, p);
            for s in outside {
                let got = derivatives(&b, &pts, s, p);
                // value and every derivative: the Taylor polynomial of the piece, exact at degree p
                for k in 0..=p {
                    let (expected, scale) = taylor(&d[k..], s - inside);
                    assert!(
                        (got[k] - expected).amax() < 1e-12 * scale,
                        "degree {p}, {l} points: order-{k} derivative at s = {s} is {}, the end piece gives {}",
                        got[k],
                        expected
                    );
                }
            }
        }
        // continuity at the ends: values and derivatives just inside and just outside agree
        for s in [0.0, 1.0] {
            let a = derivatives(&b, &pts, s - 1e-12, p);
            let c = derivatives(&b, &pts, s + 1e-12, p);
            for k in 0..=p {
                let scale = a[k].amax().max(1.0);
                assert!((a[k] - c[k]).amax() < 1e-8 * scale, "degree {p}: order-{k} derivative jumps at s = {s}");
            }
        }
    }
}
