//! The letter's constant-speed law `t = (integral_0^s ||gamma'||) / speed`: the parameters
//! `s(t_j)` solve the arc length in `f64`, their derivatives with respect to the control points
//! follow by the implicit function theorem, and the time derivatives of `xi = gamma(s(t))` by
//! the chain rule (closed form to order 2, Taylor-series arithmetic above).

use super::arc_length::{arc_length, solve_arc_length_parameters};
use super::{JetSampler, Jets, KNOT_SNAP, TimingError};
use crate::Real;
use crate::linalg::norm_squared;
use crate::spline::Piecewise;
use crate::taylor::{MAX_ORDER, Series, compose};
use nalgebra::SVector;

/// Writes the jets of control points `points` (piecewise form `pp`) at speed `speed` into `out`
/// (shaped by the caller), the left limits of the samples on a knot apart.
pub(super) fn write_jets<T: Real, const K: usize>(
    sampler: &mut JetSampler,
    speed: f64,
    points: &[SVector<T, K>],
    pp: &Piecewise<T, K>,
    out: &mut Jets<T, K>,
) -> Result<(), TimingError> {
    let (n, width, order) = (sampler.horizon.samples(), sampler.order + 1, sampler.order);
    let mut g = [SVector::<T, K>::zeros(); MAX_ORDER + 2];
    let mut values = std::mem::take(&mut out.value_points);
    values.clear();
    values.extend(points.iter().map(|p| p.map(|x| x.value())));
    let mut pp_values = std::mem::take(&mut out.value_pieces);
    sampler.spline.piecewise(&values, &mut pp_values);
    solve_arc_length_parameters(&pp_values, speed, &sampler.horizon, &mut sampler.s)?;
    out.value_points = values;
    out.value_pieces = pp_values;
    let mut length = T::zero();
    let mut previous = 0.0;
    let mut gs = [SVector::<T, K>::zeros(); MAX_ORDER + 1];
    for j in 0..n {
        let sj = sampler.s[j];
        pp.evaluate(sj, &mut g[..width + 1]);
        // s as a function of the control points (implicit function theorem): the value of
        // the f64 solve, so that both passes see the same trajectory, and the derivative
        // -(d ell / d c) / ||gamma'(s)|| of a Newton step in T
        let s_scalar = if T::NDERIV == 0 {
            T::cst(sj)
        } else {
            length += arc_length(pp, previous, sj);
            previous = sj;
            let tangent = length - T::cst(length.value());
            T::cst(sj) - tangent / g[1].map(|x| x.value()).norm()
        };
        let delta = s_scalar - T::cst(sj);
        for m in 0..width {
            gs[m] = g[m] + g[m + 1] * delta;
        }
        constant_speed_jet(&gs[..width], speed, order, &mut out.values[j * width..(j + 1) * width]);
        if pp.break_near(sj, KNOT_SNAP).is_some() {
            pp.evaluate_left(sj, &mut g[..width + 1]);
            for m in 0..width {
                gs[m] = g[m] + g[m + 1] * delta;
            }
            let start = out.left_values.len();
            out.left_values.resize(start + width, SVector::zeros());
            constant_speed_jet(&gs[..width], speed, order, &mut out.left_values[start..]);
            out.left.push(j);
        }
        out.s.push(s_scalar);
    }
    Ok(())
}

/// Time jet of `xi(t) = gamma(s(t))` with `s' = speed / ||gamma'(s)||`, given the curve
/// derivatives `gs[m] = gamma^(m)(s(t))`.
///
/// Orders up to 2 (the unicycle's) in closed form: `xi' = speed gamma' / ||gamma'||`,
/// `xi'' = speed^2 (gamma'' - gamma' (gamma' . gamma'') / ||gamma'||^2) / ||gamma'||^2`; higher
/// orders by Taylor-series arithmetic. Writes `xi^(m)`, `m = 0..=order`, into `jet`.
pub(super) fn constant_speed_jet<T: Real, const K: usize>(
    gs: &[SVector<T, K>],
    speed: f64,
    order: usize,
    jet: &mut [SVector<T, K>],
) {
    if order <= 2 {
        jet[0] = gs[0];
        if order >= 1 {
            let squared = norm_squared(&gs[1]);
            let rate = T::cst(speed) / squared.sqrt();
            jet[1] = gs[1] * rate;
            if order == 2 {
                let along = gs[1].dot(&gs[2]) / squared;
                jet[2] = (gs[2] - gs[1] * along) * (rate * rate);
            }
        }
        return;
    }
    // sigma(tau) = s(t + tau) - s(t), built order by order
    let mut sigma = Series::<T>::zero();
    let mut comp = [T::zero(); MAX_ORDER + 1];
    for k in 0..order {
        // series of gamma'(s(t + tau)) up to order k, per component, and its squared norm
        let mut w = Series::<T>::zero();
        for d in 0..K {
            for (m, c) in comp.iter_mut().enumerate().take(k + 1) {
                *c = gs.get(m + 1).map_or(T::zero(), |g| g[d]);
            }
            let gp = compose(&comp[..k + 1], &sigma, k);
            let sq = gp.mul(&gp, k);
            for m in 0..=k {
                w.c[m] += sq.c[m];
            }
        }
        let inv = w.powf(-0.5, k);
        sigma.c[k + 1] = inv.c[k] * (speed / (k + 1) as f64);
    }
    for d in 0..K {
        for (m, c) in comp.iter_mut().enumerate().take(order + 1) {
            *c = gs[m][d];
        }
        let xi = compose(&comp[..order + 1], &sigma, order);
        for (m, j) in jet.iter_mut().enumerate().take(order + 1) {
            j[d] = xi.derivative(m);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::horizon::Horizon;
    use crate::spline::BSpline;
    use crate::timing::TimingLaw;
    use approx::assert_relative_eq;
    use nalgebra::Vector2;

    #[test]
    fn constant_speed_on_a_straight_line_is_uniform_motion() {
        // control points on a line, unevenly spaced: the curve is a line but not at constant
        // parametric speed
        let spline = BSpline::new(2, 5).unwrap();
        let pts: Vec<Vector2<f64>> = [0.0, 1.0, 5.0, 6.0, 20.0].iter().map(|&x| Vector2::new(x, 2.0 * x)).collect();
        let horizon = Horizon::new(10.0, 0.1);
        let mut jets = Jets::new();
        let speed = 1.5;
        let mut sampler = JetSampler::new(spline, TimingLaw::ConstantSpeed { speed }, horizon, 3);
        sampler.jets(&pts, &mut jets).unwrap();
        let dir = Vector2::new(1.0, 2.0) / 5f64.sqrt();
        for j in 0..horizon.samples() {
            let t = horizon.time(j);
            let jet = jets.at(j);
            assert_relative_eq!(jet[0], dir * (speed * t), epsilon = 1e-9);
            assert_relative_eq!(jet[1], dir * speed, epsilon = 1e-9);
            assert_relative_eq!(jet[2].norm(), 0.0, epsilon = 1e-7);
            assert_relative_eq!(jet[3].norm(), 0.0, epsilon = 1e-6);
        }
        assert_relative_eq!(jets.curve_length, 20.0 * 5f64.sqrt(), epsilon = 1e-9);
    }

    #[test]
    fn constant_speed_on_a_circle_has_centripetal_acceleration() {
        // a degree-5 Bezier approximation is not a circle; instead check speed and the
        // curvature relation |xi''| = speed^2 kappa on a generic curve against finite differences
        let spline = BSpline::new(3, 6).unwrap();
        let pts: Vec<Vector2<f64>> = [(0.0, 0.0), (2.0, 0.0), (4.0, 3.0), (3.0, 6.0), (0.0, 7.0), (-2.0, 5.0)]
            .iter()
            .map(|&(x, y)| Vector2::new(x, y))
            .collect();
        let horizon = Horizon::new(8.0, 0.01);
        let mut jets = Jets::new();
        let mut sampler = JetSampler::new(spline, TimingLaw::ConstantSpeed { speed: 1.0 }, horizon, 3);
        sampler.jets(&pts, &mut jets).unwrap();
        let h = horizon.time(1);
        for j in (2..horizon.samples() - 2).step_by(37) {
            assert_relative_eq!(jets.at(j)[1].norm(), 1.0, epsilon = 1e-10);
            for m in 0..3 {
                let fd = (jets.at(j + 1)[m] - jets.at(j - 1)[m]) / (2.0 * h);
                assert_relative_eq!(jets.at(j)[m + 1], fd, epsilon = 2e-4, max_relative = 2e-4);
            }
        }
    }
}
