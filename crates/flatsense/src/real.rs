//! The scalar abstraction shared by `f64` and num-dual's dual numbers.

use crate::tangent::{Derivatives, Tangent};
use nalgebra::{Const, SMatrix, SVector};
use num_dual::DualNum;

/// A real scalar: `f64` or a (possibly nested) forward-mode dual number of num-dual.
///
/// Model maps are written once for any `T: Real`; evaluating them with
/// [`num_dual::DualSVec64`] gives exact first derivatives.
pub trait Real: DualNum<Primitive = f64> + Copy + nalgebra::Scalar + Send + Sync {
    /// A constant of this type.
    #[inline]
    fn cst(value: f64) -> Self {
        Self::from(value)
    }
    /// The `f64` value (real part) of the number.
    #[inline]
    fn value(&self) -> f64 {
        self.re()
    }
}

impl<T: DualNum<Primitive = f64> + Copy + nalgebra::Scalar + Send + Sync> Real for T {}

/// A dual number carrying `W` directional derivatives, the scalar of gradient passes
/// (`Tangent`: always-present derivative storage, cheaper than num-dual's `DualVec` here).
pub type Grad<const W: usize> = Tangent<f64, Const<W>>;

/// The derivative part of a gradient dual.
pub fn derivative_of<const W: usize>(x: &Grad<W>) -> SVector<f64, W> {
    x.eps.0
}

/// Seeds a dual number with the unit derivative in direction `index` (`index >= W`: none).
pub fn unit<const W: usize>(value: f64, index: usize) -> Grad<W> {
    let mut eps = SVector::<f64, W>::zeros();
    if index < W {
        eps[index] = 1.0;
    }
    Tangent::from_parts(value, eps)
}

/// The Jacobian `df/dx` (`M x N`) of `f` at `x` by forward-mode automatic differentiation: one
/// pass of `N`-wide dual numbers (`Tangent`) over any [`Real`] `T` (so nesting it in a gradient
/// pass gives second derivatives).
///
/// One pass shares the values (and every `sin`, `cos`, `atan2` of them) among the columns: with
/// num-dual's vector duals, whose optional derivative storage is checked and copied at every
/// operation, one pass per column of scalar duals was the faster choice; with `Tangent` it is not. Each entry is computed by the same formulas as a scalar-dual column pass.
pub fn jacobian<T: Real, const M: usize, const N: usize>(
    f: impl Fn(&SVector<Tangent<T, Const<N>>, N>) -> SVector<Tangent<T, Const<N>>, M>,
    x: &SVector<T, N>,
) -> SMatrix<T, M, N> {
    let seeded = SVector::<Tangent<T, Const<N>>, N>::from_fn(|i, _| {
        let mut eps = SVector::<T, N>::zeros();
        eps[i] = T::one();
        Tangent::new(x[i], Derivatives(eps))
    });
    let y = f(&seeded);
    SMatrix::from_fn(|k, i| y[k].eps.0[i])
}
