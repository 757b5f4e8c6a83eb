//! The scalar abstraction shared by `f64` and num-dual's dual numbers.

use nalgebra::{Const, SVector};
use num_dual::{Derivative, DualNum, DualVec};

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

/// A dual number carrying `W` directional derivatives, the scalar of gradient passes.
pub type Grad<const W: usize> = DualVec<f64, Const<W>>;

/// Seeds a dual number `value + sum_j seed_j eps_j`.
pub fn seeded<const W: usize>(value: f64, seed: &SVector<f64, W>) -> Grad<W> {
    DualVec::new(value, Derivative::some(*seed))
}

/// The derivative part of a gradient dual (zeros when it carries none).
pub fn derivative_of<const W: usize>(x: &Grad<W>) -> SVector<f64, W> {
    x.eps.0.unwrap_or_else(SVector::zeros)
}

/// Seeds a dual number with the unit derivative in direction `index` (`index >= W`: none).
pub fn unit<const W: usize>(value: f64, index: usize) -> Grad<W> {
    if index < W {
        DualVec::new(value, Derivative::derivative_generic(Const::<W>, Const::<1>, index))
    } else {
        DualVec::from_re(value)
    }
}
