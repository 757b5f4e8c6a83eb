//! Truncated Taylor series in time, used to differentiate the timing law to any order
//! (Faà di Bruno by series arithmetic, no symbolic formulas).

use crate::Real;

/// Highest series order supported (so flat jets up to order 7: relative degree up to 7).
pub const MAX_ORDER: usize = 7;

/// A truncated Taylor series `sum_k c_k tau^k`, `k = 0..=MAX_ORDER` (coefficients, not
/// derivatives: the k-th time derivative is `k! c_k`).
#[derive(Debug, Clone, Copy)]
pub struct Series<T> {
    /// coefficients `c_0..c_MAX_ORDER`
    pub c: [T; MAX_ORDER + 1],
}

impl<T: Real> Series<T> {
    /// The zero series.
    pub fn zero() -> Self {
        Self { c: [T::zero(); MAX_ORDER + 1] }
    }

    /// A constant.
    pub fn constant(value: T) -> Self {
        let mut s = Self::zero();
        s.c[0] = value;
        s
    }

    /// Product truncated at `order`.
    pub fn mul(&self, other: &Self, order: usize) -> Self {
        let mut out = Self::zero();
        for k in 0..=order {
            let mut acc = T::zero();
            for j in 0..=k {
                acc += self.c[j] * other.c[k - j];
            }
            out.c[k] = acc;
        }
        out
    }

    /// `self^p` for a real exponent, truncated at `order` (requires `c_0 > 0`;
    /// J.C.P. Miller's recurrence).
    pub fn powf(&self, p: f64, order: usize) -> Self {
        let mut out = Self::zero();
        out.c[0] = self.c[0].powf(p);
        let inv0 = self.c[0].recip();
        for k in 1..=order {
            let mut acc = T::zero();
            for j in 1..=k {
                let w = p * j as f64 - (k - j) as f64;
                acc += self.c[j] * out.c[k - j] * w;
            }
            out.c[k] = acc * inv0 * (1.0 / k as f64);
        }
        out
    }

    /// The k-th time derivative `k! c_k`.
    pub fn derivative(&self, k: usize) -> T {
        let mut f = 1.0;
        for j in 2..=k {
            f *= j as f64;
        }
        self.c[k] * f
    }
}

/// Evaluates the polynomial `sum_j g_j sigma^j / j!` composed with a series `sigma` that has no
/// constant term, truncated at `order`. `g_j` are the derivatives of the outer function at the
/// expansion point.
pub fn compose<T: Real>(g: &[T], sigma: &Series<T>, order: usize) -> Series<T> {
    let mut out = Series::constant(g[0]);
    let mut power = Series::constant(T::one());
    let mut fact = 1.0;
    for (j, gj) in g.iter().enumerate().skip(1).take(order) {
        power = power.mul(sigma, order);
        fact *= j as f64;
        let w = *gj * (1.0 / fact);
        for k in 0..=order {
            out.c[k] += power.c[k] * w;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn powf_matches_binomial_series() {
        // (1 + 2 tau)^(-1/2) = 1 - tau + 3/2 tau^2 - 5/2 tau^3 + ...
        let mut s = Series::<f64>::constant(1.0);
        s.c[1] = 2.0;
        let p = s.powf(-0.5, 3);
        assert_relative_eq!(p.c[1], -1.0, epsilon = 1e-14);
        assert_relative_eq!(p.c[2], 1.5, epsilon = 1e-14);
        assert_relative_eq!(p.c[3], -2.5, epsilon = 1e-14);
    }

    #[test]
    fn compose_exp_with_sin() {
        // exp(sin(tau)) = 1 + tau + tau^2/2 + 0 tau^3 - tau^4/8
        let mut sigma = Series::<f64>::zero();
        sigma.c[1] = 1.0;
        sigma.c[3] = -1.0 / 6.0;
        let g = [1.0; 5];
        let e = compose(&g, &sigma, 4);
        assert_relative_eq!(e.c[2], 0.5, epsilon = 1e-14);
        assert_relative_eq!(e.c[3], 0.0, epsilon = 1e-14);
        assert_relative_eq!(e.c[4], -1.0 / 8.0, epsilon = 1e-14);
        assert_relative_eq!(e.derivative(4), -3.0, epsilon = 1e-13);
    }
}
