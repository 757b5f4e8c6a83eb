//! Execution of a plan on the true system and state estimation (DESIGN.md section 7, the
//! letter's Sec. IV): the open-loop truth and noisy ranges ([`execution`]), the `ekf` on the
//! original model ([`ekf`]) and the `flat_ekf` on the Brunovsky state with the covariance of `q`
//! by letter eq. (11) ([`flat_ekf`]).

pub mod ekf;
pub mod execution;
pub mod flat_ekf;

pub use ekf::{Ekf, EstimateError, Estimator, EstimatorKind, UnknownEstimator, state_error, step_jacobian};
pub use execution::{FilterRun, execute, measurements, rk4_step, run_ekf, run_estimator, run_flat_ekf, summarize};
pub use flat_ekf::FlatEkf;
