//! [`Declaration`]: what a model says of itself that an input is checked against (names and
//! relative degree), without its maps.

use super::FlatSystem;

/// A model's self-description: its name, the names of its state, input and extra extended
/// components, and its relative degree.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Declaration {
    /// the model's short name (`unicycle`)
    pub name: &'static str,
    /// names of the state components, in order
    pub state_names: &'static [&'static str],
    /// names of the input components, in order
    pub input_names: &'static [&'static str],
    /// names of the extended states absent from `q`
    pub extended_names: &'static [&'static str],
    /// common relative degree of the flat outputs after extension
    pub relative_degree: usize,
}

impl Declaration {
    /// The declaration of `model`.
    pub fn of<M: FlatSystem<N, K, NE>, const N: usize, const K: usize, const NE: usize>(model: &M) -> Self {
        Self {
            name: model.name(),
            state_names: model.state_names(),
            input_names: model.input_names(),
            extended_names: model.extended_names(),
            relative_degree: model.relative_degree(),
        }
    }
}
