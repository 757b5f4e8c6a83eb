//! Gradient passes under the uniform law reuse the jets' derivative parts ([`JetTangents`]), and
//! partial passes assemble only the dual jets they need ([`PartialJets`]).
//!
//! Under [`TimingLaw::Uniform`] the curve parameter `s = t / T` does not depend on the control
//! points, so every jet entry is a fixed linear combination of the control points (the sample
//! maps and the powers of `1 / T` are linear with `f64` coefficients): its derivative part is
//! the same combination of theirs, whatever their values. The planner seeds the free control
//! points with unit vectors, and the quadrotor's pinned points are affine in the free thrust and
//! thrust rate, so every gradient pass of a solve seeds the same derivative parts and only the
//! first needs the dual-number jets.

use super::arc_length::arc_length;
use super::{JetSampler, Jets, TimingError, TimingLaw};
use crate::Real;
use crate::real::Grad;
use nalgebra::SVector;

/// The derivative parts of uniform-law jets, kept between gradient passes
/// ([`JetSampler::jets_reusing`]).
#[derive(Debug, Clone, Default)]
pub struct JetTangents<const W: usize, const K: usize> {
    /// derivative parts of the control points the kept jets came from (empty: nothing kept)
    points: Vec<[SVector<f64, W>; K]>,
    /// `(samples, order)` of the kept jets
    shape: (usize, usize),
    /// derivative parts of [`Jets::values`]
    values: Vec<[SVector<f64, W>; K]>,
    /// derivative parts of [`Jets::left_values`]
    left_values: Vec<[SVector<f64, W>; K]>,
    /// work memory of the `f64` jets
    value_points: Vec<SVector<f64, K>>,
    value_jets: Jets<f64, K>,
}

impl<const W: usize, const K: usize> JetTangents<W, K> {
    /// Whether the next [`JetSampler::jets_reusing`] of `sampler` with control points `points`
    /// reuses the kept derivative parts.
    pub(crate) fn reusable(&self, sampler: &JetSampler, points: &[SVector<Grad<W>, K>]) -> bool {
        matches!(sampler.law, TimingLaw::Uniform)
            && self.shape == (sampler.horizon.samples(), sampler.order)
            && self.points.len() == points.len()
            && self.points.iter().zip(points).all(|(kept, p)| *kept == derivative_parts(p))
    }
}

fn derivative_parts<const W: usize, const K: usize>(x: &SVector<Grad<W>, K>) -> [SVector<f64, W>; K] {
    std::array::from_fn(|d| x[d].eps.0)
}

/// The dual jets of a partial gradient pass ([`JetSampler::jets_partial`]).
#[derive(Debug, Clone)]
pub struct PartialJets<T, const K: usize> {
    /// the order-0 entries `xi(t_j)` at every sample
    pub zeroth: Vec<SVector<T, K>>,
    /// the whole jets (`order + 1` entries each) at the samples wanted
    pub jets: Vec<SVector<T, K>>,
    /// the curve length, when the pass computed it (not when the kept derivative parts served)
    pub curve_length: Option<T>,
    /// work memory: all jets, when they had to be evaluated in dual numbers
    scratch: Jets<T, K>,
}

impl<T: Real, const K: usize> Default for PartialJets<T, K> {
    fn default() -> Self {
        Self { zeroth: Vec::new(), jets: Vec::new(), curve_length: None, scratch: Jets::new() }
    }
}

impl JetSampler {
    /// [`Self::jets`] for a gradient pass: under the uniform law, when the control points carry
    /// the derivative parts of the last call ([`JetTangents`]), the jets are evaluated in `f64`
    /// and given the kept derivative parts (the same numbers as the dual-number evaluation: the
    /// value parts are computed by the same operations, the derivative parts do not depend on the
    /// values; tested); otherwise the dual-number jets, whose derivative parts are kept for next
    /// time. The curve length, which is not linear in the control points, is always computed in
    /// dual numbers. `values`, when given, are the `f64` jets of the control points' values (from
    /// a value pass of the same sampler), which spares evaluating them again.
    pub(crate) fn jets_reusing<const W: usize, const K: usize>(
        &mut self,
        points: &[SVector<Grad<W>, K>],
        kept: &mut JetTangents<W, K>,
        values: Option<&Jets<f64, K>>,
        out: &mut Jets<Grad<W>, K>,
    ) -> Result<(), TimingError> {
        let order = self.order;
        if !kept.reusable(self, points) {
            kept.points.clear();
            self.jets(points, out)?;
            if matches!(self.law, TimingLaw::Uniform) {
                kept.shape = (self.horizon.samples(), order);
                kept.points.extend(points.iter().map(derivative_parts));
                kept.values.clear();
                kept.values.extend(out.values.iter().map(derivative_parts));
                kept.left_values.clear();
                kept.left_values.extend(out.left_values.iter().map(derivative_parts));
            }
            return Ok(());
        }
        let values = match values {
            Some(values) if values.order == order && values.values.len() == self.horizon.samples() * (order + 1) => {
                values
            }
            _ => {
                kept.value_points.clear();
                kept.value_points.extend(points.iter().map(|p| p.map(|x| x.re)));
                self.jets(&kept.value_points, &mut kept.value_jets)?;
                &kept.value_jets
            }
        };
        let attach = |x: &SVector<f64, K>, eps: &[SVector<f64, W>; K]| -> SVector<Grad<W>, K> {
            SVector::from_fn(|d, _| Grad::from_parts(x[d], eps[d]))
        };
        out.order = values.order;
        out.values.clear();
        out.values.extend(values.values.iter().zip(&kept.values).map(|(x, eps)| attach(x, eps)));
        out.s.clear();
        out.s.extend(values.s.iter().map(|&s| Grad::from_re(s)));
        out.left.clone_from(&values.left);
        out.left_values.clear();
        out.left_values.extend(values.left_values.iter().zip(&kept.left_values).map(|(x, eps)| attach(x, eps)));
        let mut pieces = std::mem::take(&mut out.pieces);
        self.spline.piecewise(points, &mut pieces);
        out.curve_length = arc_length(&pieces, 0.0, 1.0);
        out.pieces = pieces;
        Ok(())
    }

    /// The dual jets a partial gradient pass needs ([`crate::trajectory::Sampler::sample_partial`]):
    /// the order-0 entries at every sample and the whole jets at the samples `wanted`, into `out`,
    /// the same numbers as [`Self::jets_reusing`] gives at those entries. `values` are the `f64`
    /// jets of the control points' values. When the kept derivative parts serve, only those
    /// entries are assembled and the curve length is not computed; otherwise all jets are
    /// evaluated in dual numbers (their derivative parts kept) and the curve length is given.
    pub(crate) fn jets_partial<const W: usize, const K: usize>(
        &mut self,
        points: &[SVector<Grad<W>, K>],
        kept: &mut JetTangents<W, K>,
        values: &Jets<f64, K>,
        wanted: &[usize],
        out: &mut PartialJets<Grad<W>, K>,
    ) -> Result<(), TimingError> {
        let (n, width) = (self.horizon.samples(), self.order + 1);
        out.zeroth.clear();
        out.jets.clear();
        let wanted = || wanted.iter().copied().filter(|&j| j < n);
        let shaped = values.order == self.order && values.values.len() == n * width;
        if shaped && kept.reusable(self, points) && kept.values.len() == n * width {
            let attach = |k: usize| -> SVector<Grad<W>, K> {
                let (x, eps) = (&values.values[k], &kept.values[k]);
                SVector::from_fn(|d, _| Grad::from_parts(x[d], eps[d]))
            };
            out.zeroth.extend((0..n).map(|j| attach(j * width)));
            for j in wanted() {
                out.jets.extend((0..width).map(|m| attach(j * width + m)));
            }
            out.curve_length = None;
            return Ok(());
        }
        let scratch = &mut out.scratch;
        self.jets_reusing(points, kept, shaped.then_some(values), scratch)?;
        out.zeroth.extend((0..n).map(|j| scratch.values[j * width]));
        for j in wanted() {
            out.jets.extend_from_slice(scratch.at(j));
        }
        out.curve_length = Some(scratch.curve_length);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::horizon::Horizon;
    use crate::spline::BSpline;

    /// Dual control points with values `values(i, d)` and derivative parts `tangent(i, d)`.
    fn dual_points(
        count: usize,
        values: impl Fn(usize, usize) -> f64,
        tangent: impl Fn(usize, usize) -> SVector<f64, 6>,
    ) -> Vec<SVector<Grad<6>, 2>> {
        (0..count).map(|i| SVector::from_fn(|d, _| Grad::from_parts(values(i, d), tangent(i, d)))).collect()
    }

    fn assert_same_jets(a: &Jets<Grad<6>, 2>, b: &Jets<Grad<6>, 2>) {
        let same = |x: &Grad<6>, y: &Grad<6>| x.re == y.re && x.eps.0 == y.eps.0;
        assert_eq!(a.order, b.order);
        assert_eq!(a.values.len(), b.values.len());
        assert!(a.values.iter().zip(&b.values).all(|(x, y)| (0..2).all(|d| same(&x[d], &y[d]))));
        assert_eq!(a.left, b.left);
        assert_eq!(a.left_values.len(), b.left_values.len());
        assert!(a.left_values.iter().zip(&b.left_values).all(|(x, y)| (0..2).all(|d| same(&x[d], &y[d]))));
        assert!(a.s.iter().zip(&b.s).all(|(x, y)| same(x, y)) && a.s.len() == b.s.len());
        assert!(same(&a.curve_length, &b.curve_length));
    }

    #[test]
    fn reused_uniform_law_tangents_are_those_of_the_dual_jets() {
        // degree 4, 8 points, the quadrotor's jets up to order 4; knots on samples (T = 10 s,
        // dT = 0.1 s, knots at s = 1/4, 1/2, 3/4)
        let spline = BSpline::new(4, 8).unwrap();
        let horizon = Horizon::new(10.0, 0.1);
        let mut sampler = JetSampler::new(spline.clone(), TimingLaw::Uniform, horizon, 4);
        let tangent = |i: usize, d: usize| SVector::<f64, 6>::from_fn(|k, _| ((i * 7 + d * 3 + k) % 5) as f64 - 1.5);
        let first = dual_points(8, |i, d| (i as f64).sin() * 3.0 + d as f64, tangent);
        let second = dual_points(8, |i, d| (i as f64 * 1.3).cos() * 5.0 - d as f64, tangent);
        let mut kept = JetTangents::<6, 2>::default();
        let (mut reused, mut fresh) = (Jets::new(), Jets::new());
        assert!(!kept.reusable(&sampler, &first));
        sampler.jets_reusing(&first, &mut kept, None, &mut reused).unwrap();
        sampler.jets(&first, &mut fresh).unwrap();
        assert_same_jets(&reused, &fresh);
        // same derivative parts, other values: the f64 jets with the kept derivative parts
        assert!(kept.reusable(&sampler, &second));
        // another horizon or order: computed afresh
        let shorter = JetSampler::new(spline.clone(), TimingLaw::Uniform, Horizon::new(5.0, 0.1), 4);
        assert!(!kept.reusable(&shorter, &second));
        let lower = JetSampler::new(spline.clone(), TimingLaw::Uniform, horizon, 3);
        assert!(!kept.reusable(&lower, &second));
        sampler.jets_reusing(&second, &mut kept, None, &mut reused).unwrap();
        sampler.jets(&second, &mut fresh).unwrap();
        assert!(!reused.left.is_empty(), "the knots must fall on samples for this test");
        assert_same_jets(&reused, &fresh);
        // the caller's f64 jets of the same values: the same jets again
        let values: Vec<SVector<f64, 2>> = second.iter().map(|p| p.map(|x| x.re)).collect();
        let mut value_jets = Jets::new();
        sampler.jets(&values, &mut value_jets).unwrap();
        let mut given = Jets::new();
        sampler.jets_reusing(&second, &mut kept, Some(&value_jets), &mut given).unwrap();
        assert_same_jets(&given, &fresh);
        // other derivative parts: computed afresh
        let third = dual_points(8, |i, d| (i + d) as f64, |i, d| tangent(i, d) * 2.0);
        assert!(!kept.reusable(&sampler, &third));
        sampler.jets_reusing(&third, &mut kept, None, &mut reused).unwrap();
        sampler.jets(&third, &mut fresh).unwrap();
        assert_same_jets(&reused, &fresh);
        // the constant-speed law's jets depend on the values: never reused
        let speed = JetSampler::new(spline, TimingLaw::ConstantSpeed { speed: 1.0 }, horizon, 4);
        assert!(!kept.reusable(&speed, &third));
    }
}
