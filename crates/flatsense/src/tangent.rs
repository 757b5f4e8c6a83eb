//! [`Tangent`]: a first-order forward-mode dual number `re + sum_j eps_j e_j` whose derivative
//! part is always stored, the scalar of flatsense's gradient passes ([`crate::real::Grad`]).
//!
//! num-dual's own vector dual ([`num_dual::DualVec`]) keeps its derivatives in an optional
//! [`num_dual::Derivative`], which lets a constant skip the derivative arithmetic but checks and
//! copies the option at every operation. In the gradient passes nearly every number carries
//! derivatives, and the plain vector is cheaper: the whole dual-number arithmetic of num-dual
//! (every function, the comparisons on the real part, the `num-traits` impls) is instantiated
//! for `Tangent` by num-dual's exported implementation macros, so only the storage, the product
//! and quotient rules and the chain rule are written here. The results are the same to the last
//! bit as with `DualVec` (same formulas, same order of operations).
//!
//! Only static widths (`Const<W>`) are supported: [`Tangent::from_re`] needs the width from the
//! type.

use nalgebra::allocator::Allocator;
use nalgebra::{Const, DefaultAllocator, Dim, OVector, SVector, Scalar, U1};
use num_dual::{
    DualNum, DualNumFloat, DualStruct, chain_rule, first, forward_binop, impl_add_sub_rem, impl_assign_ops,
    impl_comparisons, impl_derivatives, impl_dual, impl_dual_struct, impl_first_derivatives, impl_float_const,
    impl_from_f, impl_from_primitive, impl_inv, impl_iterator, impl_neg, impl_num, impl_scalar_op, impl_signed,
    impl_zero_one, second, third, zeroth,
};
use num_traits::{FloatConst, FromPrimitive, Inv, Num, One, Signed, Zero};
use std::fmt;
use std::iter::{Product, Sum};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Rem, RemAssign, Sub, SubAssign};

/// A dual number with a derivative part of width `D` that is always present.
#[derive(Clone, Debug)]
pub struct Tangent<T: Scalar, D: Dim>
where
    DefaultAllocator: Allocator<D>,
{
    /// Real part (the value).
    pub re: T,
    /// Derivative part: the directional derivatives of the value.
    pub eps: Derivatives<T, D>,
}

impl<T: Scalar + Copy, const W: usize> Copy for Tangent<T, Const<W>> {}

/// The derivative part of a [`Tangent`]: a column vector with the few vector operations the
/// dual-number rules use.
#[derive(Clone, Debug)]
pub struct Derivatives<T: Scalar, D: Dim>(pub OVector<T, D>)
where
    DefaultAllocator: Allocator<D>;

impl<T: Scalar + Copy, const W: usize> Copy for Derivatives<T, Const<W>> {}

impl<T: DualNum, D: Dim> Tangent<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    /// A dual number from its value and its derivatives.
    #[inline]
    pub fn new(re: T, eps: Derivatives<T, D>) -> Self {
        Self { re, eps }
    }

    /// A constant: value `re`, zero derivatives.
    ///
    /// # Panics
    /// For a dynamic width (`nalgebra::Dyn`), which flatsense never uses: the width must come
    /// from the type.
    #[inline]
    pub fn from_re(re: T) -> Self {
        let width = D::try_to_usize().expect("Tangent needs a static width (Const<W>)");
        Self::new(re, Derivatives(OVector::zeros_generic(D::from_usize(width), U1)))
    }

    /// `f(self)` from `f0 = f(re)` and `f1 = f'(re)`.
    #[inline]
    fn chain_rule(&self, f0: T, f1: T) -> Self {
        Self::new(f0, Derivatives(&self.eps.0 * f1))
    }
}

impl<const W: usize> Tangent<f64, Const<W>> {
    /// A dual number from its value and its derivative vector.
    #[inline]
    pub fn from_parts(re: f64, eps: SVector<f64, W>) -> Self {
        Self::new(re, Derivatives(eps))
    }
}

/// Product rule.
impl<T: DualNum, D: Dim> Mul<&Tangent<T, D>> for &Tangent<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = Tangent<T, D>;
    #[inline]
    fn mul(self, other: &Tangent<T, D>) -> Tangent<T, D> {
        Tangent::new(
            self.re.clone() * other.re.clone(),
            Derivatives(&self.eps.0 * other.re.clone() + &other.eps.0 * self.re.clone()),
        )
    }
}

/// Quotient rule.
impl<T: DualNum, D: Dim> Div<&Tangent<T, D>> for &Tangent<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = Tangent<T, D>;
    #[inline]
    fn div(self, other: &Tangent<T, D>) -> Tangent<T, D> {
        let inv = other.re.recip();
        Tangent::new(
            self.re.clone() * inv.clone(),
            Derivatives((&self.eps.0 * other.re.clone() - &other.eps.0 * self.re.clone()) * inv.clone() * inv),
        )
    }
}

impl<T: DualNum, D: Dim> fmt::Display for Tangent<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(f, "{}", self.re)?;
        for (j, e) in self.eps.0.iter().enumerate() {
            write!(f, " + {e}ε{j}")?;
        }
        Ok(())
    }
}

impl<T: DualNum, D: Dim> Mul<&T> for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = Self;
    #[inline]
    fn mul(self, factor: &T) -> Self {
        Self(self.0 * factor.clone())
    }
}

impl<T: DualNum, D: Dim> Add<&Derivatives<T, D>> for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = Self;
    #[inline]
    fn add(self, other: &Self) -> Self {
        Self(self.0 + &other.0)
    }
}

impl<T: DualNum, D: Dim> Sub<&Derivatives<T, D>> for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = Self;
    #[inline]
    fn sub(self, other: &Self) -> Self {
        Self(self.0 - &other.0)
    }
}

impl<T: DualNum, D: Dim> Neg for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Self(-self.0)
    }
}

impl<T: DualNum, D: Dim> AddAssign for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline]
    fn add_assign(&mut self, other: Self) {
        self.0 += other.0;
    }
}

impl<T: DualNum, D: Dim> SubAssign for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline]
    fn sub_assign(&mut self, other: Self) {
        self.0 -= other.0;
    }
}

impl<T: DualNum, D: Dim> MulAssign<T> for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline]
    fn mul_assign(&mut self, factor: T) {
        self.0 *= factor;
    }
}

impl<T: DualNum, D: Dim> DivAssign<T> for Derivatives<T, D>
where
    DefaultAllocator: Allocator<D>,
{
    #[inline]
    fn div_assign(&mut self, factor: T) {
        self.0 /= factor;
    }
}

impl_first_derivatives!(Tangent, [eps], [D], [D]);
impl_dual!(Tangent, [eps], [D], [D]);

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::{Derivative, DualVec};

    type Lean = Tangent<f64, Const<3>>;
    type Reference = DualVec<f64, Const<3>>;

    fn pair(value: f64, eps: [f64; 3]) -> (Lean, Reference) {
        let e = SVector::<f64, 3>::from(eps);
        (Lean::from_parts(value, e), Reference::new(value, Derivative::some(e)))
    }

    /// The expressions compared: the operations and functions the model maps use.
    fn expressions<X: DualNum<Primitive = f64> + Copy>(a: X, b: X, c: X) -> [X; 13] {
        [
            a * b,
            a / b,
            a + b * 2.0 - c / 3.0,
            -a,
            (a * a + b * b).sqrt(),
            b.atan2(a),
            a.sin() * c.cos(),
            a.tan(),
            c.ln() + c.exp(),
            c.powi(3) + c.powf(1.5) + c.recip(),
            a.abs() + b.abs(),
            a.asin() + a.acos() + b.atan(),
            b.sinh() + b.cosh() + b.tanh(),
        ]
    }

    /// Every rule the model maps use gives num-dual's `DualVec` result to the last bit.
    #[test]
    fn matches_num_dual_vector_duals_bit_for_bit() {
        let (a, ra) = pair(0.7, [1.0, -0.5, 0.25]);
        let (b, rb) = pair(-1.3, [0.2, 2.0, -1.0]);
        let (c, rc) = pair(2.1, [0.0, 0.3, 0.9]);
        let lean = expressions(a, b, c);
        let reference = expressions(ra, rb, rc);
        for (k, (l, r)) in lean.iter().zip(&reference).enumerate() {
            assert_eq!(l.re.to_bits(), r.re.to_bits(), "value of case {k}");
            let e = r.eps.0.expect("derivatives");
            for j in 0..3 {
                assert_eq!(l.eps.0[j].to_bits(), e[j].to_bits(), "derivative {j} of case {k}");
            }
        }
    }

    #[test]
    fn constants_compare_and_accumulate_on_the_real_part() {
        let (a, _) = pair(0.7, [1.0, 2.0, 3.0]);
        let zero = Lean::zero();
        assert!(zero.eps.0.iter().all(|&e| e == 0.0));
        assert!(a > zero && a > 0.5 && a < 0.8);
        let mut s = Lean::from(1.0);
        s += a;
        s *= a;
        assert_eq!(s.re, 1.7 * 0.7);
        assert_eq!(s.eps.0, SVector::<f64, 3>::new(1.0, 2.0, 3.0) * 0.7 + SVector::<f64, 3>::new(1.0, 2.0, 3.0) * 1.7);
        let total: Lean = [a, a, a].into_iter().sum();
        assert_eq!(total.eps.0, SVector::<f64, 3>::new(3.0, 6.0, 9.0));
    }
}
