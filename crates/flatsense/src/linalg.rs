//! Small dense linear algebra generic over [`Real`] (also nested dual numbers, which nalgebra's
//! decompositions do not accept).

use crate::Real;
use nalgebra::{SMatrix, SVector};

/// Solves `A x = b` by Gaussian elimination with partial pivoting on the real parts.
/// Returns `None` when a pivot's magnitude is below `1e-300` or not finite.
pub fn solve<T: Real, const K: usize>(a: &SMatrix<T, K, K>, b: &SVector<T, K>) -> Option<SVector<T, K>> {
    let mut m = *a;
    let mut x = *b;
    for col in 0..K {
        let mut pivot = col;
        for row in col + 1..K {
            if m[(row, col)].value().abs() > m[(pivot, col)].value().abs() {
                pivot = row;
            }
        }
        let p = m[(pivot, col)].value();
        if !p.is_finite() || p.abs() < 1e-300 {
            return None;
        }
        if pivot != col {
            m.swap_rows(pivot, col);
            x.swap_rows(pivot, col);
        }
        let inv = m[(col, col)].recip();
        for row in col + 1..K {
            let factor = m[(row, col)] * inv;
            for c in col..K {
                let v = m[(col, c)];
                m[(row, c)] -= factor * v;
            }
            let v = x[col];
            x[row] -= factor * v;
        }
    }
    for col in (0..K).rev() {
        let mut acc = x[col];
        for c in col + 1..K {
            acc -= m[(col, c)] * x[c];
        }
        x[col] = acc / m[(col, col)];
    }
    Some(x)
}

/// `B^T M B` for a symmetric `M` (result symmetrised exactly).
pub fn congruence<T: Real, const R: usize, const C: usize>(
    b: &SMatrix<T, R, C>,
    m: &SMatrix<T, R, R>,
) -> SMatrix<T, C, C> {
    let mb = m * b;
    let mut out = SMatrix::<T, C, C>::zeros();
    for i in 0..C {
        for j in i..C {
            let mut acc = T::zero();
            for k in 0..R {
                acc += b[(k, i)] * mb[(k, j)];
            }
            out[(i, j)] = acc;
            out[(j, i)] = acc;
        }
    }
    out
}

/// Squared Euclidean norm `v . v` (nalgebra's needs `ComplexField`, which nested duals lack).
pub fn norm_squared<T: Real, const K: usize>(v: &SVector<T, K>) -> T {
    v.iter().fold(T::zero(), |acc, x| acc + *x * *x)
}

/// Converts an `f64` matrix to any [`Real`] scalar.
pub fn lift<T: Real, const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> SMatrix<T, R, C> {
    m.map(T::cst)
}

/// `exp(A_b s)` of the Brunovsky chain with `r` blocks of size `k` (letter eq. 8-9): block `(i, j)`
/// is `I s^(j-i) / (j-i)!` for `j >= i`, zero below (`A_b` is nilpotent).
pub fn brunovsky_exp<const NE: usize>(k: usize, s: f64) -> SMatrix<f64, NE, NE> {
    let r = NE / k;
    let mut out = SMatrix::<f64, NE, NE>::zeros();
    for bi in 0..r {
        let mut coeff = 1.0;
        for bj in bi..r {
            if bj > bi {
                coeff *= s / (bj - bi) as f64;
            }
            for d in 0..k {
                out[(bi * k + d, bj * k + d)] = coeff;
            }
        }
    }
    out
}

/// `Y = (sum_j A_b^j s^(j+1) / (j+1)!) B_b` (letter eq. 15, with `A_b^* = B_b`): block row `i` is
/// `I s^(r-i) / (r-i)!`.
pub fn brunovsky_input_gain<const NE: usize, const K: usize>(s: f64) -> SMatrix<f64, NE, K> {
    let r = NE / K;
    let mut out = SMatrix::<f64, NE, K>::zeros();
    for bi in 0..r {
        let order = r - bi;
        let mut coeff = 1.0;
        for j in 1..=order {
            coeff *= s / j as f64;
        }
        for d in 0..K {
            out[(bi * K + d, d)] = coeff;
        }
    }
    out
}

/// Wraps an angle difference to `(-pi, pi]`.
pub fn wrap_angle(a: f64) -> f64 {
    let two_pi = 2.0 * std::f64::consts::PI;
    let w = a - two_pi * ((a + std::f64::consts::PI) / two_pi).floor();
    if w <= -std::f64::consts::PI { w + two_pi } else { w }
}

/// Inverts a symmetric positive definite matrix, symmetrised exactly (`None` otherwise).
pub fn spd_inverse<const D: usize>(m: &SMatrix<f64, D, D>) -> Option<SMatrix<f64, D, D>> {
    if m.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let inv = m.cholesky()?.inverse();
    Some((inv + inv.transpose()) * 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Matrix3, Vector3};

    #[test]
    fn solve_matches_lu() {
        let a = Matrix3::new(0.0, 2.0, 1.0, 1.0, -1.0, 3.0, 4.0, 0.5, -2.0);
        let b = Vector3::new(1.0, 2.0, 3.0);
        let x = solve(&a, &b).expect("regular");
        assert_relative_eq!(a * x, b, epsilon = 1e-12);
        assert!(solve(&Matrix3::<f64>::zeros(), &b).is_none());
    }

    #[test]
    fn brunovsky_exp_is_the_matrix_exponential() {
        // A_b for k = 2, r = 3
        let mut ab = SMatrix::<f64, 6, 6>::zeros();
        for i in 0..4 {
            ab[(i, i + 2)] = 1.0;
        }
        let s = -0.7;
        let expected = (ab * s).exp();
        assert_relative_eq!(brunovsky_exp::<6>(2, s), expected, epsilon = 1e-12);
        let mut bb = SMatrix::<f64, 6, 2>::zeros();
        bb[(4, 0)] = 1.0;
        bb[(5, 1)] = 1.0;
        // Y = int_0^s exp(A_b (s - tau)) d tau B_b, by fine Simpson quadrature
        let n = 2000;
        let h = s / n as f64;
        let mut y = SMatrix::<f64, 6, 2>::zeros();
        for i in 0..=n {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            y += (ab * (s - i as f64 * h)).exp() * bb * (w * h / 3.0);
        }
        assert_relative_eq!(brunovsky_input_gain::<6, 2>(s), y, epsilon = 1e-10);
    }
}
