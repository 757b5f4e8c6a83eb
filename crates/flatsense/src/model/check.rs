//! The checks a [`crate::Problem`] makes of a model when it is built: its declaration (names,
//! units, pose and angle indices) against its dimensions, and its maps against each other at
//! generic points (`F_eta` and `F_eta^-1` inverse to each other, the extended dynamics
//! reproducing `f`), so that a user's model with a slip is rejected with what is wrong instead of
//! planning nonsense.

use super::FlatSystem;
use crate::linalg::wrap_angle;
use nalgebra::SVector;
use thiserror::Error;

/// A model whose declaration disagrees with its dimensions or its maps.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A list of names or units has the wrong length.
    #[error("model `{model}`: {what} has {found} entries, expected {expected}")]
    Length {
        /// the model's name
        model: &'static str,
        /// which list (`state_names`, `input_units`, ...)
        what: &'static str,
        /// its length
        found: usize,
        /// the dimension it must have
        expected: usize,
    },
    /// A declared component index is out of range or repeated.
    #[error("model `{model}`: {what} = {index} is not a distinct state component (n = {n})")]
    Index {
        /// the model's name
        model: &'static str,
        /// which declaration (`position_components`, `heading_component`, `angle_components`)
        what: &'static str,
        /// the index
        index: usize,
        /// the state dimension
        n: usize,
    },
    /// `NE` is not a multiple of `K`, or the extended state is smaller than the state.
    #[error(
        "model `{model}`: the extended state has {ne} components, not a multiple r K of the {k} flat outputs, or fewer than the {n} states"
    )]
    Dimensions {
        /// the model's name
        model: &'static str,
        /// `n`
        n: usize,
        /// `k`
        k: usize,
        /// `NE`
        ne: usize,
    },
    /// Two maps that must agree do not.
    #[error("model `{model}`: {what} (largest difference {difference:e} at a generic point)")]
    Maps {
        /// the model's name
        model: &'static str,
        /// which identity fails
        what: &'static str,
        /// the largest absolute difference found
        difference: f64,
    },
}

/// Relative tolerance of the map identities (they hold to rounding for a correct model).
const MAP_TOLERANCE: f64 = 1e-8;

/// Checks `model`'s declaration and maps (see the module doc).
pub fn check_model<M, const N: usize, const K: usize, const NE: usize>(model: &M) -> Result<(), ModelError>
where
    M: FlatSystem<N, K, NE>,
{
    let name = model.name();
    if K == 0 || !NE.is_multiple_of(K) || NE < N {
        return Err(ModelError::Dimensions { model: name, n: N, k: K, ne: NE });
    }
    let lengths = [
        ("state_names", model.state_names().len(), N),
        ("state_units", model.state_units().len(), N),
        ("input_names", model.input_names().len(), K),
        ("input_units", model.input_units().len(), K),
        ("extended_names", model.extended_names().len(), NE - N),
        ("extended_units", model.extended_units().len(), NE - N),
    ];
    for (what, found, expected) in lengths {
        if found != expected {
            return Err(ModelError::Length { model: name, what, found, expected });
        }
    }
    let index = |what, index| ModelError::Index { model: name, what, index, n: N };
    let [x, y] = model.position_components();
    for c in [x, y] {
        if c >= N || x == y {
            return Err(index("position_components", c));
        }
    }
    if let Some(h) = model.heading_component()
        && (h >= N || h == x || h == y)
    {
        return Err(index("heading_component", h));
    }
    for (i, &c) in model.angle_components().iter().enumerate() {
        if c >= N || model.angle_components()[..i].contains(&c) {
            return Err(index("angle_components", c));
        }
    }
    check_maps(model)
}

/// The map identities at two generic flat jets: `F_eta(F_eta^-1(eta)) = eta`, the declared
/// position equal to the position components of `F_eta^-1(eta)`, and the extended dynamics'
/// first `N` components equal to `f(q, u)` for the physical input `u` of `u_e`. A map that gives
/// NaN at the generic points fails its identity.
fn check_maps<M, const N: usize, const K: usize, const NE: usize>(model: &M) -> Result<(), ModelError>
where
    M: FlatSystem<N, K, NE>,
{
    let name = model.name();
    let mut worst = [0.0_f64; 3];
    for shift in [0.0, 0.3719] {
        let eta = SVector::<f64, NE>::from_fn(|i, _| 0.6113 + shift + 0.2791 * i as f64);
        let ue = SVector::<f64, K>::from_fn(|i, _| 0.4669 - shift + 0.5281 * i as f64);
        let qe = model.eta_to_extended(&eta);
        let back = model.extended_to_eta(&qe);
        worst[0] = worse(worst[0], relative(&back, &eta, &[]));
        let p = model.position_of_eta(&eta);
        let [x, y] = model.position_components();
        worst[1] = worse(worst[1], relative(&p, &SVector::from([qe[x], qe[y]]), &[]));
        let q = SVector::<f64, N>::from_fn(|i, _| qe[i]);
        let u = model.physical_input(&qe, &ue);
        let extended = model.extended_dynamics(&qe, &ue);
        let f = model.dynamics(&q, &u);
        worst[2] = worse(worst[2], relative(&SVector::<f64, N>::from_fn(|i, _| extended[i]), &f, &[]));
    }
    let checks = [
        "extended_to_eta(eta_to_extended(eta)) differs from eta",
        "position_of_eta differs from the position components of eta_to_extended",
        "the extended dynamics through the flatness maps differ from dynamics(q, physical_input)",
    ];
    for (what, difference) in checks.into_iter().zip(worst) {
        if difference.is_nan() || difference > MAP_TOLERANCE {
            return Err(ModelError::Maps { model: name, what, difference });
        }
    }
    Ok(())
}

/// The larger of `a` and `b`, NaN when either is (`f64::max` would drop the NaN).
fn worse(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() { f64::NAN } else { a.max(b) }
}

/// `max_i |a_i - b_i| / (1 + |b_i|)`, angle components wrapped; NaN stays NaN.
fn relative<const D: usize>(a: &SVector<f64, D>, b: &SVector<f64, D>, angles: &[usize]) -> f64 {
    (0..D)
        .map(|i| {
            let d = a[i] - b[i];
            let d = if angles.contains(&i) { wrap_angle(d) } else { d };
            d.abs() / (1.0 + b[i].abs())
        })
        .fold(0.0, |m, x| if x.is_nan() || m.is_nan() { f64::NAN } else { m.max(x) })
}
