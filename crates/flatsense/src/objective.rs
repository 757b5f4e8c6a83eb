//! The information objective: the mu-norm `||G||_mu = (sum_i lambda_i^-mu)^(-1/mu)`, a smooth
//! lower bound of `lambda_min(G)` that tends to it as `mu` grows (\[11\]; docs/design.md section 5).

use crate::real::{Grad, derivative_of};
use nalgebra::{DMatrix, Dyn, SMatrix, SVector, SymmetricEigen};
use thiserror::Error;

/// Why the objective is undefined.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
pub enum ObjectiveError {
    /// The Gramian is not positive definite (the mu-norm needs positive eigenvalues).
    #[error("the Gramian is not positive definite (lambda_min = {lambda_min:.3e})")]
    NotPositiveDefinite {
        /// its smallest eigenvalue
        lambda_min: f64,
    },
    /// The Gramian holds NaN or infinity.
    #[error("the Gramian holds non-finite entries")]
    NonFinite,
}

/// Spectral summary of a Gramian.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spectrum {
    /// `||G||_mu`
    pub mu_norm: f64,
    /// `lambda_min(G)`
    pub lambda_min: f64,
}

fn eigen<const N: usize>(g: &SMatrix<f64, N, N>) -> Result<SymmetricEigen<f64, Dyn>, ObjectiveError> {
    if g.iter().any(|x| !x.is_finite()) {
        return Err(ObjectiveError::NonFinite);
    }
    let sym = DMatrix::from_fn(N, N, |i, j| 0.5 * (g[(i, j)] + g[(j, i)]));
    Ok(SymmetricEigen::new(sym))
}

/// `||G||_mu` from the eigenvalues, overflow-safe:
/// `lambda_min (sum_i (lambda_i / lambda_min)^-mu)^(-1/mu)`.
pub fn mu_norm_of_eigenvalues(eigenvalues: &[f64], mu: f64) -> Result<Spectrum, ObjectiveError> {
    let lambda_min = eigenvalues.iter().copied().fold(f64::INFINITY, f64::min);
    if !lambda_min.is_finite() {
        return Err(ObjectiveError::NonFinite);
    }
    if lambda_min <= 0.0 {
        return Err(ObjectiveError::NotPositiveDefinite { lambda_min });
    }
    let sum: f64 = eigenvalues.iter().map(|l| (lambda_min / l).powf(mu)).sum();
    Ok(Spectrum { mu_norm: lambda_min * sum.powf(-1.0 / mu), lambda_min })
}

/// `||G||_mu` and `lambda_min` of a symmetric matrix.
pub fn spectrum<const N: usize>(g: &SMatrix<f64, N, N>, mu: f64) -> Result<Spectrum, ObjectiveError> {
    let e = eigen(g)?;
    mu_norm_of_eigenvalues(e.eigenvalues.as_slice(), mu)
}

/// `||G||_mu`, `lambda_min` and the sensitivity `S = d ||G||_mu / d G` (symmetric,
/// `S = sum_i w_i v_i v_i^T` over the eigenpairs, `w_i = d ||G||_mu / d lambda_i`), so that a
/// perturbation `dG` changes the objective by `<S, dG> = sum_ab S_ab dG_ab`.
pub fn spectrum_sensitivity<const N: usize>(
    g: &SMatrix<f64, N, N>,
    mu: f64,
) -> Result<(Spectrum, SMatrix<f64, N, N>), ObjectiveError> {
    let e = eigen(g)?;
    let s = mu_norm_of_eigenvalues(e.eigenvalues.as_slice(), mu)?;
    let sum: f64 = e.eigenvalues.iter().map(|l| (s.lambda_min / l).powf(mu)).sum();
    let mut out = SMatrix::<f64, N, N>::zeros();
    for i in 0..N {
        let li = e.eigenvalues[i];
        let weight = s.mu_norm / (sum * li) * (s.lambda_min / li).powf(mu);
        let v = e.eigenvectors.column(i);
        for a in 0..N {
            for b in 0..N {
                out[(a, b)] += weight * v[a] * v[b];
            }
        }
    }
    Ok((s, out))
}

/// `||G||_mu`, `lambda_min` and the gradient of `||G||_mu` along the `W` directions carried by
/// the dual entries of `G`: `<S, dG>` with the sensitivity `S` of [`spectrum_sensitivity`].
///
/// `S = sum_i (d||G||_mu / d lambda_i) v_i v_i^T` is valid also for repeated eigenvalues because
/// the mu-norm is a smooth spectral function (`(tr G^-mu)^(-1/mu)`).
pub fn spectrum_with_gradient<const N: usize, const W: usize>(
    g: &SMatrix<Grad<W>, N, N>,
    mu: f64,
) -> Result<(Spectrum, SVector<f64, W>), ObjectiveError> {
    let (s, sensitivity) = spectrum_sensitivity(&g.map(|x| x.re), mu)?;
    let mut grad = SVector::<f64, W>::zeros();
    for a in 0..N {
        for b in 0..N {
            grad += derivative_of(&g[(a, b)]) * sensitivity[(a, b)];
        }
    }
    Ok((s, grad))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::Matrix3;

    #[test]
    fn mu_norm_bounds_lambda_min_and_converges() {
        let g = Matrix3::new(4.0, 1.0, 0.0, 1.0, 3.0, 0.5, 0.0, 0.5, 2.0);
        let lmin = SymmetricEigen::new(g).eigenvalues.min();
        let mut previous = 0.0;
        for mu in [1.0, 2.0, 5.0, 10.0, 50.0, 200.0] {
            let s = spectrum(&g, mu).unwrap();
            assert!(s.mu_norm <= s.lambda_min * (1.0 + 1e-14));
            assert!(s.mu_norm > previous);
            previous = s.mu_norm;
            assert_relative_eq!(s.lambda_min, lmin, epsilon = 1e-12);
        }
        let s = spectrum(&g, 1000.0).unwrap();
        assert_relative_eq!(s.mu_norm, lmin, max_relative = 2e-3);
    }

    #[test]
    fn mu_norm_is_overflow_safe() {
        let g = Matrix3::from_diagonal(&nalgebra::Vector3::new(1e-200, 1e-100, 1.0));
        let s = spectrum(&g, 10.0).unwrap();
        assert_relative_eq!(s.mu_norm, 1e-200, max_relative = 1e-12);
        let bad = Matrix3::from_diagonal(&nalgebra::Vector3::new(-1.0, 1.0, 1.0));
        assert!(matches!(spectrum(&bad, 10.0), Err(ObjectiveError::NotPositiveDefinite { .. })));
    }

    #[test]
    fn gradient_matches_finite_differences_with_repeated_eigenvalues() {
        use crate::real::unit;
        // G(x) = diag(2, 2, 3) + x0 * A + x1 * B
        let a = Matrix3::new(1.0, 0.3, 0.0, 0.3, -1.0, 0.2, 0.0, 0.2, 0.5);
        let b = Matrix3::new(0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0);
        let base = Matrix3::from_diagonal(&nalgebra::Vector3::new(2.0, 2.0, 3.0));
        let x0 = unit::<2>(0.0, 0);
        let x1 = unit::<2>(0.0, 1);
        let g = base.map(Grad::<2>::from) + a.map(|v| x0 * v) + b.map(|v| x1 * v);
        let (_, grad) = spectrum_with_gradient(&g, 10.0).unwrap();
        let f = |d0: f64, d1: f64| spectrum(&(base + a * d0 + b * d1), 10.0).unwrap().mu_norm;
        let h = 1e-6;
        assert_relative_eq!(grad[0], (f(h, 0.0) - f(-h, 0.0)) / (2.0 * h), epsilon = 1e-6);
        assert_relative_eq!(grad[1], (f(0.0, h) - f(0.0, -h)) / (2.0 * h), epsilon = 1e-6);
    }
}
