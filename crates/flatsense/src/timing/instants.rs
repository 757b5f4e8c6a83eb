//! The flat jets at curve parameters between the half-step samples (the bounds of Problem 1 hold
//! on the whole horizon, not only at the samples), by the operations of the sampled jets: under
//! the uniform law `xi^(m) = gamma^(m)(s) / T^m`; under the constant-speed law the jet at a
//! point of the curve depends on the point alone (`s' = speed / ||gamma'(s)||`), not on when it
//! is reached.

use super::arc_length::arc_length;
use super::constant_speed::constant_speed_jet;
use super::{JetSampler, TimingError, TimingLaw};
use crate::Real;
use crate::spline::Piecewise;
use crate::taylor::MAX_ORDER;
use nalgebra::SVector;

impl JetSampler {
    /// The jet `xi^(m)`, `m = 0..=order`, at each curve parameter of `parameters` of the curve
    /// with control points `points`, one jet after the other into `out` (cleared): right limits
    /// on a knot, as the samples' jets.
    pub fn jets_at<T: Real, const K: usize>(
        &self,
        points: &[SVector<T, K>],
        parameters: &[f64],
        out: &mut Vec<SVector<T, K>>,
    ) -> Result<(), TimingError> {
        let order = self.order;
        if order >= MAX_ORDER {
            return Err(TimingError::OrderTooHigh { order, max: MAX_ORDER - 1 });
        }
        let width = order + 1;
        out.clear();
        let mut pp = Piecewise::new();
        self.spline.piecewise(points, &mut pp);
        let mut g = [SVector::<T, K>::zeros(); MAX_ORDER + 1];
        for &s in parameters {
            pp.evaluate(s, &mut g[..width]);
            match self.law {
                TimingLaw::Uniform => {
                    let inv_t = 1.0 / self.horizon.duration;
                    let mut factor = 1.0;
                    for gm in g.iter().take(width) {
                        out.push(gm.map(|x| x * factor));
                        factor *= inv_t;
                    }
                }
                TimingLaw::ConstantSpeed { speed } => {
                    let start = out.len();
                    out.resize(start + width, SVector::zeros());
                    constant_speed_jet(&g[..width], speed, order, &mut out[start..]);
                }
            }
        }
        Ok(())
    }

    /// The time at which the curve with control points `points` reaches curve parameter `s`: `s
    /// T` under the uniform law, `ell(s) / speed` under the constant-speed law (`NaN` where the
    /// curve cannot be evaluated).
    pub fn time_at<const K: usize>(&self, points: &[SVector<f64, K>], s: f64) -> f64 {
        match self.law {
            TimingLaw::Uniform => s * self.horizon.duration,
            TimingLaw::ConstantSpeed { speed } => {
                let mut pp = Piecewise::new();
                self.spline.piecewise(points, &mut pp);
                arc_length(&pp, 0.0, s) / speed
            }
        }
    }
}
