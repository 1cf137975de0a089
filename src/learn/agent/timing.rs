//! Where an agent's time goes, for `pgrad bench` and `summary.json` (it never affects results).

use std::time::Duration;

/// Accumulated wall time of the three kinds of work an agent does.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// π(·|s) for acting: copying θ to the host after an update, and the host forward
    /// (actor-critic acts from its update's policy forward, counted in `forward_backward`).
    pub act: Duration,
    /// Loss forward passes and `backward()`.
    pub forward_backward: Duration,
    /// Splitting the gradients per module and the optimiser steps.
    pub optimizer: Duration,
}
