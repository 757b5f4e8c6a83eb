//! Differentially flat robot models (DESIGN.md section 3) and the trait a user implements to add
//! one.

mod flat_system;
mod planar_quadrotor;
mod unicycle;

pub use flat_system::FlatSystem;
pub use planar_quadrotor::PlanarQuadrotor;
pub use unicycle::Unicycle;

/// A robot chosen at run time (the scenario's `[robot]` table).
#[derive(Debug, Clone, PartialEq)]
pub enum Robot {
    /// Letter Case A.
    Unicycle(Unicycle),
    /// Letter Case B.
    PlanarQuadrotor(PlanarQuadrotor),
}

/// Runs `$body` with `$m` bound to the concrete model and the const dimensions `N`, `K`, `NE`
/// in scope as `$n`, `$k`, `$ne` (so generic code is monomorphised per robot).
#[macro_export]
macro_rules! with_robot {
    ($robot:expr, |$m:ident| $body:expr) => {
        match $robot {
            $crate::model::Robot::Unicycle($m) => $body,
            $crate::model::Robot::PlanarQuadrotor($m) => $body,
        }
    };
}

impl Robot {
    /// Short name (`unicycle`, `planar_quadrotor`).
    pub fn name(&self) -> &'static str {
        with_robot!(self, |m| m.name())
    }
    /// State dimension `n`.
    pub fn state_dim(&self) -> usize {
        with_robot!(self, |m| state_dim_of(m))
    }
    /// Extended state dimension `n_e = k r`.
    pub fn extended_dim(&self) -> usize {
        with_robot!(self, |m| extended_dim_of(m))
    }
    /// The common relative degree `r` after extension.
    pub fn relative_degree(&self) -> usize {
        self.extended_dim() / 2
    }
    /// Which state components are angles (wrapped in error metrics).
    pub fn angle_components(&self) -> &'static [usize] {
        with_robot!(self, |m| m.angle_components())
    }
}

fn state_dim_of<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(_: &M) -> usize {
    N
}

fn extended_dim_of<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(_: &M) -> usize {
    NE
}
