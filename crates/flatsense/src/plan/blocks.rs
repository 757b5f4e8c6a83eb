//! `solver.constraint_rows = "blocks"`: an [`Nlp`] whose constraints are the maxima of blocks of
//! another's. `max_i g_i <= 0` holds exactly when every `g_i <= 0` does, so the feasible set is
//! unchanged; each row is piecewise smooth (its gradient is that of the block's largest entry).
//! The solver sees every block at every iteration, a few hundred rows instead of ~1800, and runs
//! once (no screening rounds).

use super::nlp::{Nlp, Refinement};

/// `inner` with one constraint per block: the block's largest entry.
pub struct BlockMaxima<'a> {
    inner: &'a mut dyn Nlp,
    /// indices of `inner`'s constraints, a partition of them
    blocks: Vec<Vec<usize>>,
    values: Vec<f64>,
    /// the largest entry of each block at the last evaluation
    chosen: Vec<usize>,
}

impl<'a> BlockMaxima<'a> {
    /// `inner`'s constraints grouped by `blocks` (each a non-empty list of constraint indices).
    pub fn new(inner: &'a mut dyn Nlp, blocks: Vec<Vec<usize>>) -> Self {
        let m = inner.constraint_count();
        Self { inner, blocks, values: vec![0.0; m], chosen: Vec::new() }
    }
}

/// The entry of `block` with the largest value (a NaN one if any, so that it is not hidden).
fn largest(values: &[f64], block: &[usize]) -> usize {
    let mut best = block[0];
    for &i in block {
        if values[i].is_nan() {
            return i;
        }
        if values[i] > values[best] {
            best = i;
        }
    }
    best
}

impl Nlp for BlockMaxima<'_> {
    fn dimension(&self) -> usize {
        self.inner.dimension()
    }
    fn constraint_count(&self) -> usize {
        self.blocks.len()
    }
    fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
        self.inner.bounds()
    }
    /// The name of the block's largest entry at the last evaluation (the block's first entry
    /// before any).
    fn constraint_name(&self, i: usize) -> Option<String> {
        let entry = self.chosen.get(i).or_else(|| self.blocks.get(i).and_then(|b| b.first()))?;
        self.inner.constraint_name(*entry)
    }
    /// The values alone come from the inner values alone, the derivatives from its selected rows.
    fn values_match_derivatives(&self) -> bool {
        self.inner.values_match_selected()
    }
    /// The inner problem writes the Jacobian rows of the blocks' largest entries only
    /// ([`Nlp::evaluate_selected`]): one row in ~10 of the ~1800.
    fn evaluate(
        &mut self,
        x: &[f64],
        constraints: &mut [f64],
        derivatives: Option<(&mut [f64], &mut [f64])>,
    ) -> Result<f64, String> {
        let blocks = &self.blocks;
        let chosen = &mut self.chosen;
        let f = match derivatives {
            Some((gradient, jacobian)) => {
                let mut select = |values: &[f64], rows: &mut Vec<usize>| {
                    rows.clear();
                    rows.extend(blocks.iter().map(|block| largest(values, block)));
                    chosen.clear();
                    chosen.extend_from_slice(rows);
                };
                self.inner.evaluate_selected(x, &mut self.values, gradient, &mut select, jacobian)?
            }
            None => {
                let f = self.inner.evaluate(x, &mut self.values, None)?;
                chosen.clear();
                chosen.extend(blocks.iter().map(|block| largest(&self.values, block)));
                f
            }
        };
        if chosen.len() != blocks.len() {
            // an `evaluate_selected` that did not call `select`
            chosen.clear();
            chosen.extend(blocks.iter().map(|block| largest(&self.values, block)));
        }
        for (c, &i) in constraints.iter_mut().zip(chosen.iter()) {
            *c = self.values[i];
        }
        Ok(f)
    }
    /// The inner problem's refinement; each row it adds is a block of its own.
    fn refine(&mut self, x: &[f64]) -> Refinement {
        let found = self.inner.refine(x);
        let m = self.values.len();
        self.blocks.extend((m..m + found.added).map(|i| vec![i]));
        self.values.resize(m + found.added, 0.0);
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `f = x0`, `g = (x0 - 1, 2 x0 - 3, -x1, x1 - 5)`.
    struct Toy;

    impl Nlp for Toy {
        fn dimension(&self) -> usize {
            2
        }
        fn constraint_count(&self) -> usize {
            4
        }
        fn bounds(&self) -> (Vec<f64>, Vec<f64>) {
            (vec![-10.0; 2], vec![10.0; 2])
        }
        fn evaluate(&mut self, x: &[f64], g: &mut [f64], d: Option<(&mut [f64], &mut [f64])>) -> Result<f64, String> {
            g.copy_from_slice(&[x[0] - 1.0, 2.0 * x[0] - 3.0, -x[1], x[1] - 5.0]);
            if let Some((gradient, jacobian)) = d {
                gradient.copy_from_slice(&[1.0, 0.0]);
                jacobian.copy_from_slice(&[1.0, 0.0, 2.0, 0.0, 0.0, -1.0, 0.0, 1.0]);
            }
            Ok(x[0])
        }
    }

    #[test]
    fn each_row_is_the_largest_entry_of_its_block_with_that_entrys_gradient() {
        let mut toy = Toy;
        let mut blocked = BlockMaxima::new(&mut toy, vec![vec![0, 1], vec![2, 3]]);
        assert_eq!(blocked.constraint_count(), 2);
        let (mut g, mut gradient, mut jacobian) = ([0.0; 2], [0.0; 2], [0.0; 4]);
        // x0 = 0: entry 0 (-1) above entry 1 (-3); x1 = 4: entry 3 (-1) above entry 2 (-4)
        let f = blocked.evaluate(&[0.0, 4.0], &mut g, Some((&mut gradient, &mut jacobian))).unwrap();
        assert_eq!((f, g), (0.0, [-1.0, -1.0]));
        assert_eq!(jacobian, [1.0, 0.0, 0.0, 1.0]);
        // x0 = 3: entry 1 (3) above entry 0 (2); x1 = 1: entry 2 (-1) above entry 3 (-4)
        blocked.evaluate(&[3.0, 1.0], &mut g, Some((&mut gradient, &mut jacobian))).unwrap();
        assert_eq!(g, [3.0, -1.0]);
        assert_eq!(jacobian, [2.0, 0.0, 0.0, -1.0]);
        // values alone agree with the values of a gradient call
        let mut plain = [0.0; 2];
        blocked.evaluate(&[3.0, 1.0], &mut plain, None).unwrap();
        assert_eq!(plain, g);
    }
}
