//! The planning horizon `[t0, t0 + T]`, `t0 = 0`, sampled every `dT` (docs/design.md section 4).
//!
//! Samples lie on the half-step grid `t = j dT / 2`, `j = 0..2N`: the even ones are the
//! measurement times `t_i = i dT`, the odd ones the RK4 and Simpson midpoints, so that every
//! input the robot receives is a sample.

/// The planning horizon: `T`, `dT` and `N = T / dT`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Horizon {
    /// duration `T`, s
    pub duration: f64,
    /// sampling time `dT`, s
    pub step: f64,
    /// number of steps `N`
    pub steps: usize,
}

impl Horizon {
    /// `N = round(T / dT)` steps of `dT` (the scenario checks that `dT` divides `T`).
    pub fn new(duration: f64, step: f64) -> Self {
        Self { duration, step, steps: (duration / step).round() as usize }
    }

    /// Number of half-step samples `2N + 1`.
    pub fn samples(&self) -> usize {
        2 * self.steps + 1
    }

    /// Time of half-step sample `j`, s.
    pub fn time(&self, j: usize) -> f64 {
        0.5 * self.step * j as f64
    }

    /// The same horizon cut after its first `steps` steps (`T` and `dT` unchanged, at most the full
    /// horizon): its samples are the full horizon's at `t <= steps dT`.
    pub fn prefix(&self, steps: usize) -> Self {
        Self { steps: steps.min(self.steps), ..*self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_lie_on_the_half_step_grid() {
        let h = Horizon::new(10.0, 0.1);
        assert_eq!((h.steps, h.samples()), (100, 201));
        assert_eq!(h.time(200), 10.0);
        assert_eq!(h.time(3), 0.15000000000000002);
        assert_eq!(h.prefix(33).samples(), 67);
        assert_eq!(h.prefix(1000).steps, 100);
    }
}
