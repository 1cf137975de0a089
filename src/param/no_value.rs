//! No value function: REINFORCE without baseline (the book's box before Algorithm 1).
//!
//! A module with no parameters, so that a run without a value still has the one shape every
//! run has (a policy and a value, each stepped by its optimiser): stepping it moves nothing,
//! its checkpoint record is empty, and no learner ever asks it for v̂.

use burn::module::Module;

#[derive(Module, Copy, Debug, Default)]
pub struct NoValue {
    /// Observation entries it would read (kept so that a checkpoint says what it was for).
    pub obs_dim: usize,
}
