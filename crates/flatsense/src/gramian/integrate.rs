//! RK4 integration of the information ODE `G' = -A^T G - G A + Q` (letter eq. 3-4 in information
//! form; `G(t0)` = prior information, `G(t_f) = G_c(-inf, t_f)`).

use crate::Real;
use nalgebra::SMatrix;

/// `-A^T G - G A + Q`, skipping the structurally zero entries of `A` listed in `pattern`
/// (`(row, col)` of every entry that may be non-zero).
fn rate<T: Real, const D: usize>(
    a: &SMatrix<T, D, D>,
    pattern: &[(usize, usize)],
    g: &SMatrix<T, D, D>,
    q: &SMatrix<T, D, D>,
) -> SMatrix<T, D, D> {
    // M = A^T G: row i of M accumulates A[k, i] * row k of G
    let mut m = SMatrix::<T, D, D>::zeros();
    for &(k, i) in pattern {
        let aki = a[(k, i)];
        for j in 0..D {
            m[(i, j)] += aki * g[(k, j)];
        }
    }
    let mut out = *q;
    for i in 0..D {
        for j in i..D {
            let v = out[(i, j)] - m[(i, j)] - m[(j, i)];
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// Integrates the information ODE over `steps` RK4 steps of `h` from `prior`.
///
/// `coefficients(j, left)` returns `(A, Q)` at half-step sample `j` (`t = j h / 2`), as the end
/// of a step when `left` (the left limit where the inputs jump); it is called once per sample in
/// increasing order, twice (left, then right) at the samples listed in `jumps`. `pattern` lists
/// the entries of `A` that may be non-zero (use [`dense_pattern`] when unknown).
pub fn integrate_information<T: Real, const D: usize>(
    prior: SMatrix<T, D, D>,
    steps: usize,
    h: f64,
    pattern: &[(usize, usize)],
    jumps: &[usize],
    mut coefficients: impl FnMut(usize, bool) -> (SMatrix<T, D, D>, SMatrix<T, D, D>),
) -> SMatrix<T, D, D> {
    let mut g = prior;
    let (mut a0, mut q0) = coefficients(0, false);
    let half = T::cst(0.5 * h);
    let full = T::cst(h);
    let sixth = T::cst(h / 6.0);
    let third = T::cst(h / 3.0);
    for i in 0..steps {
        let (a1, q1) = coefficients(2 * i + 1, false);
        let (a2, q2) = coefficients(2 * i + 2, true);
        let k1 = rate(&a0, pattern, &g, &q0);
        let k2 = rate(&a1, pattern, &symmetric_axpy(&g, &k1, half), &q1);
        let k3 = rate(&a1, pattern, &symmetric_axpy(&g, &k2, half), &q1);
        let k4 = rate(&a2, pattern, &symmetric_axpy(&g, &k3, full), &q2);
        // g += h/6 (k1 + 2 k2 + 2 k3 + k4), on the upper triangle then mirrored
        for r in 0..D {
            for c in r..D {
                let v = g[(r, c)] + (k1[(r, c)] + k4[(r, c)]) * sixth + (k2[(r, c)] + k3[(r, c)]) * third;
                g[(r, c)] = v;
                g[(c, r)] = v;
            }
        }
        (a0, q0) = if jumps.contains(&(2 * i + 2)) { coefficients(2 * i + 2, false) } else { (a2, q2) };
    }
    g
}

/// `g + alpha k` for symmetric `g`, `k` (upper triangle computed, then mirrored).
fn symmetric_axpy<T: Real, const D: usize>(g: &SMatrix<T, D, D>, k: &SMatrix<T, D, D>, alpha: T) -> SMatrix<T, D, D> {
    let mut out = *g;
    for r in 0..D {
        for c in r..D {
            let v = g[(r, c)] + k[(r, c)] * alpha;
            out[(r, c)] = v;
            out[(c, r)] = v;
        }
    }
    out
}

/// Every entry of a `D x D` matrix.
pub fn dense_pattern(d: usize) -> Vec<(usize, usize)> {
    (0..d).flat_map(|i| (0..d).map(move |j| (i, j))).collect()
}
