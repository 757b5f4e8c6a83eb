//! The constant-speed law's guard: the curve's parametric speed `||gamma'(s)||` on each of its
//! polynomial pieces, at its least. Where it nearly vanishes the law races through `s` (`s' =
//! speed / ||gamma'||`) and turns the robot back within one step, between two samples; a floor on
//! it keeps the law well away from that.

use super::Jets;
use crate::Real;
use nalgebra::SVector;

/// Equally spaced points per piece at which the least squared speed is first looked for.
const GUARD_POINTS: usize = 8;

/// Newton steps on `d ||gamma'||^2 / ds = 0` from the best of those points.
const GUARD_STEPS: usize = 8;

impl<T: Real, const K: usize> Jets<T, K> {
    /// The number of polynomial pieces of the curve (the spline's knot spans).
    pub fn piece_count(&self) -> usize {
        self.pieces.breaks().len().saturating_sub(1)
    }

    /// The least squared parametric speed `||gamma'(s)||^2` on piece `k` (`s` in its span),
    /// located in `f64` (the best of a few points, then Newton steps on the derivative, within
    /// the span) and valued in `T` at the minimiser `s*`: its derivatives with respect to the
    /// control points are those of the minimum itself, which moves with them (Danskin's
    /// theorem; exact where the minimiser is unique).
    pub fn least_parametric_speed(&self, k: usize) -> T {
        let breaks = self.pieces.breaks();
        let (a, b) = (breaks[k], breaks[k + 1]);
        let mut d = [SVector::<T, K>::zeros(); 4];
        let value_at = |s: f64, d: &mut [SVector<T, K>; 4]| -> (f64, f64, f64) {
            self.pieces.evaluate_piece(k, s, &mut d[..]);
            let v = |m: usize| d[m].map(|x| x.value());
            let (g1, g2, g3) = (v(1), v(2), v(3));
            (g1.norm_squared(), 2.0 * g1.dot(&g2), 2.0 * (g2.norm_squared() + g1.dot(&g3)))
        };
        let mut best = (a, f64::INFINITY);
        for i in 0..=GUARD_POINTS {
            let s = a + (b - a) * i as f64 / GUARD_POINTS as f64;
            let (p, _, _) = value_at(s, &mut d);
            if p < best.1 {
                best = (s, p);
            }
        }
        let mut s = best.0;
        for _ in 0..GUARD_STEPS {
            let (_, slope, curvature) = value_at(s, &mut d);
            if curvature.is_nan() || curvature <= 0.0 {
                break;
            }
            let next = (s - slope / curvature).clamp(a, b);
            let done = (next - s).abs() <= 1e-14;
            if value_at(next, &mut d).0 <= value_at(s, &mut d).0 {
                s = next;
            }
            if done {
                break;
            }
        }
        self.pieces.evaluate_piece(k, s, &mut d[..2]);
        d[1].dot(&d[1])
    }
}
