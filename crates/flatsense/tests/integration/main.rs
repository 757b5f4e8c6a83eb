//! The library's behaviour end to end, one module per behaviour, built as one test binary (one
//! link instead of one per file: the release profile's fat LTO makes each link cost minutes).

mod common;

mod adjoint_gradients;
mod ekf_consistency;
mod flat_roundtrip;
mod fuzz_inputs;
mod gramian_identities;
mod jacobians;
mod planner;
mod reproducibility;
mod scenario_errors;
mod spline_derivatives;
