//! The library's behaviour end to end, one module per behaviour, built as one test binary (one
//! link instead of one per file: the release profile's fat LTO makes each link cost minutes).

mod common;

mod adjoint_gradients;
mod between_samples;
mod closed_loop;
mod constraint_rows;
mod ekf_consistency;
mod flat_roundtrip;
mod fuzz_inputs;
mod fuzz_plans;
mod gradients;
mod gramian_identities;
mod jacobians;
mod online;
mod online_experiment;
mod planner;
mod reproducibility;
mod robots_and_sensors;
mod scenario_errors;
mod scenario_format;
mod solve_limits;
mod spline_derivatives;
