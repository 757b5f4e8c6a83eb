//! Differentially flat robot models (docs/design.md section 3) and the trait a user implements to add
//! one.

mod car;
mod check;
mod declaration;
mod flat_system;
mod integrate;
mod planar_quadrotor;
mod unicycle;

pub use car::Car;
pub use check::{ModelError, check_model};
pub(crate) use declaration::Declaration;
pub use flat_system::FlatSystem;
pub use integrate::rk4_step;
pub use planar_quadrotor::PlanarQuadrotor;
pub use unicycle::Unicycle;
