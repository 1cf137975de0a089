//! The loss an update descends: −J, from weights on each module's outputs, and the three ways an
//! update is asked for (ascend J; ∇J alone, for a trace; move along given directions).

use super::super::direction::{LaneVectors, ParamVectors};
use super::forward::PolicyOutputs;
use super::store::{Out, Which};
use super::Agent;
use crate::env::Action;
use crate::learn::{neg_gaussian_weights, neg_logit_weights};
use crate::param::seeded;
use crate::param::{rows_tensor, runs_tensor, Distribution};
use burn::prelude::*;
use std::time::Instant;

/// A term of the loss, or the whole loss: a [1, 1] product or a [1] sum (kept apart because every
/// reshape is one more graph node, and a per-step update is mostly the cost of its nodes).
pub(super) enum Loss {
    Product(Tensor<2>),
    Sum(Tensor<1>),
}

impl Loss {
    /// self + other, reshaped only where a product meets a sum.
    fn plus(self, other: Loss) -> Loss {
        match (self, other) {
            (Loss::Product(a), Loss::Product(b)) => Loss::Product(a + b),
            (Loss::Sum(a), Loss::Sum(b)) => Loss::Sum(a + b),
            (Loss::Product(a), Loss::Sum(b)) | (Loss::Sum(b), Loss::Product(a)) => Loss::Sum(a.reshape([1]) + b),
        }
    }

    pub(super) fn backward(self) -> burn::tensor::Gradients {
        match self {
            Loss::Product(loss) => loss.backward(),
            Loss::Sum(loss) => loss.backward(),
        }
    }
}

impl Agent {
    /// Each lane's step on the semi-gradient policy-gradient objective
    ///
    /// J = Σ_t c_θ\[t\] · ln π(A_t|S_t, θ) + Σ_t c_w\[t\] · v̂(S_t, w),
    ///
    /// where `outputs` and `value`'s forward pass hold h(S_t, ·, θ) and v̂(S_t, w) for each lane's
    /// rows (from [`Agent::policy_outputs`] and [`Agent::values`]; δ is a constant taken from the
    /// host copy, so ∇J = Σ c_θ ∇ln π + Σ c_w ∇v̂, the first term through [`neg_score_weights`]).
    /// Without a value term (`None`: REINFORCE without baseline) J is its first sum alone.
    /// θ ← θ + α_θ ∇_θ J and w ← w + α_w ∇_w J, done as descent on −J. The lanes' losses are
    /// summed, never averaged: lane k's gradient is its own loss's. Only the lanes with
    /// `live[k]` move (the others' coefficients must be 0); a waiting lane's optimiser state
    /// stays as it was.
    pub fn ascend(
        &mut self,
        outputs: PolicyOutputs,
        actions: &[Action],
        c_theta: &[f32],
        value: Option<(Out, &[f32])>,
        live: &[bool],
    ) {
        let loss = self.loss(outputs, actions, c_theta, None, value);
        self.descend(loss, live);
    }

    /// [`Agent::ascend`] with an entropy bonus in J: + Σ_t c_H\[t\] · H(π(·|S_t)), rows as
    /// `c_theta`'s.
    pub fn ascend_with_entropy(
        &mut self,
        outputs: PolicyOutputs,
        actions: &[Action],
        c_theta: &[f32],
        c_entropy: &[f32],
        value: Option<(Out, &[f32])>,
        live: &[bool],
    ) {
        let loss = self.loss(outputs, actions, c_theta, Some(c_entropy), value);
        self.descend(loss, live);
    }

    /// ∇J per parameter, per lane, for the J of [`Agent::ascend`] (the same loss, its backward
    /// pass and no step), with [`Agent::ascend_with_entropy`]'s bonus where `c_entropy` is given:
    /// what an eligibility trace accumulates. Nothing moves.
    pub fn gradient(
        &mut self,
        outputs: PolicyOutputs,
        actions: &[Action],
        c_theta: &[f32],
        c_entropy: Option<&[f32]>,
        value: Option<(Out, &[f32])>,
    ) -> Vec<LaneVectors> {
        let loss = self.loss(outputs, actions, c_theta, c_entropy, value);
        let t0 = Instant::now();
        let grads = loss.backward();
        let lanes = self.lane_vectors(&grads);
        self.timing.forward_backward += t0.elapsed();
        lanes
    }

    /// The reference path's forward passes for a run alone: the policy's outputs ([rows,
    /// outputs]) and v̂ ([rows]) as Burn tensors on the autodiff device, without the fast path's
    /// host products or seeded node, so that a loss written on them (each learner's `loss`) is
    /// differentiated by Burn alone.
    pub fn tracked_outputs(&self, policy_phi: &[f32], value_phi: &[f32], rows: usize) -> (Tensor<2>, Tensor<1>) {
        let pass = |which, phi| match self.params().forward(which, phi, rows, &self.device) {
            Out::One(t) => t,
            _ => panic!("the reference path runs one lane"),
        };
        let z = pass(Which::Policy, policy_phi);
        let v = pass(Which::Value, value_phi).reshape([rows]);
        (z, v)
    }

    /// −∇L per parameter of a loss `loss` on [`Agent::tracked_outputs`] (the direction of
    /// ascent, as [`Agent::gradient`] gives ∇J of its J = −L), by Burn's autodiff. Nothing moves.
    pub fn gradient_of(&self, loss: Tensor<1>) -> LaneVectors {
        let mut lanes = self.lane_vectors(&loss.backward());
        lanes.swap_remove(0)
    }

    fn lane_vectors(&self, grads: &burn::tensor::Gradients) -> Vec<LaneVectors> {
        let (theta, w) = self.params().lane_gradients(grads);
        theta
            .into_iter()
            .zip(w)
            .map(|(theta, w)| LaneVectors { theta, w })
            .collect()
    }

    /// Each lane's step along its own directions: θ ← θ + α_θ q^θ and w ← w + α_w q^w with
    /// plain SGD (Adam takes q as its gradient), through the one optimiser path. Only the lanes
    /// with `live[k]` move.
    pub fn ascend_along(&mut self, directions: &[LaneVectors], live: &[bool]) {
        let t0 = Instant::now();
        let theta: Vec<&ParamVectors> = directions.iter().map(|d| &d.theta).collect();
        let w: Vec<&ParamVectors> = directions.iter().map(|d| &d.w).collect();
        let (policy_term, value_term) = self.params().along(&theta, &w);
        self.timing.forward_backward += t0.elapsed();
        let loss = match (policy_term, value_term) {
            (Some(a), Some(b)) => a + b,
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => return,
        };
        self.descend(Loss::Sum(loss), live);
    }

    /// −J of [`Agent::ascend`] as one graph: the policy term, plus the value term if any.
    fn loss(
        &mut self,
        outputs: PolicyOutputs,
        actions: &[Action],
        c_theta: &[f32],
        c_entropy: Option<&[f32]>,
        value: Option<(Out, &[f32])>,
    ) -> Loss {
        let t0 = Instant::now();
        let width = outputs.width;
        let mut g = match self.form.distribution {
            Distribution::Gaussian => {
                let a: Vec<f32> = actions.iter().map(|a| a.value()).collect();
                neg_gaussian_weights(&outputs.host, &a, c_theta)
            }
            Distribution::Softmax => {
                let a: Vec<usize> = actions.iter().map(|a| a.index()).collect();
                if self.study.logit_ascent {
                    neg_logit_weights(width, &a, c_theta)
                } else {
                    outputs.neg_score_weights(&a, c_theta)
                }
            }
        };
        if let Some(c_h) = c_entropy {
            let h = outputs.neg_entropy_weights(c_h);
            g.iter_mut().zip(h).for_each(|(g, h)| *g += h);
        }
        let neg_c_w: Option<Vec<f32>> = value.as_ref().map(|(_, c_w)| c_w.iter().map(|x| -x).collect());
        let seed = match (&outputs.z, &value, &neg_c_w) {
            (Out::One(z), None, _) => seeded([(z, &g[..])]),
            (Out::One(z), Some((Out::One(v), _)), Some(c)) => seeded([(z, &g[..]), (v, &c[..])]),
            (Out::Lanes(z), None, _) => seeded([(z, &g[..])]),
            (Out::Lanes(z), Some((Out::Lanes(v), _)), Some(c)) => seeded([(z, &g[..]), (v, &c[..])]),
            _ => None,
        };
        if let Some(seed) = seed {
            self.timing.forward_backward += t0.elapsed();
            return Loss::Sum(seed);
        }
        let policy_term = self.term(outputs.z, &g, width, Which::Policy);
        let value_term = value
            .zip(neg_c_w)
            .map(|((v, _), neg_c_w)| self.term(v, &neg_c_w, 1, Which::Value));
        self.timing.forward_backward += t0.elapsed();
        match value_term {
            None => policy_term,
            Some(value_term) => policy_term.plus(value_term),
        }
    }

    /// The term of −J for one module's forward pass `out` with the weights `neg_c` (lane-major
    /// rows of `m`) on its outputs: its gradient with respect to the outputs is `neg_c`.
    fn term(&self, out: Out, neg_c: &[f32], m: usize, which: Which) -> Loss {
        let device = &self.device;
        match out {
            Out::One(z) => {
                let rows = z.dims()[0];
                // Weighted sums as [1, n] · [n, 1] products: one graph node each instead of
                // mul + sum (Burn's cost is per node; a per-step update has few numbers and many
                // nodes).
                match (rows, m, neg_c) {
                    // One value row (REINFORCE per step): the same product, without a constant.
                    (1, 1, &[c]) => Loss::Product(z.mul_scalar(c)),
                    (1, _, _) => Loss::Product(z.matmul(rows_tensor(neg_c, m, 1, device))),
                    (_, 1, _) => Loss::Product(rows_tensor(neg_c, 1, rows, device).matmul(z)),
                    _ => Loss::Sum((z * rows_tensor(neg_c, rows, m, device)).sum()),
                }
            }
            // Elementwise products, not K tiny matrix products per term: only the loss's
            // gradients matter, and ∂/∂z is exactly `neg_c` either way.
            Out::Lanes(z) => {
                let [k, rows, _] = z.dims();
                Loss::Sum((z * runs_tensor(neg_c, k, rows, m, device)).sum())
            }
            // ∇_W Σ_t neg_c_tᵀ (φ_t Wᵀ) = Σ_t φ_tᵀ neg_c_t, summed as the matmul's backward would.
            Out::Host { phi, rows } => {
                let order = self.products.expect("a host forward pass has an order");
                let q = order.weighted_rows(self.lanes(), &phi, rows, neg_c, m);
                let (weights, _) = self
                    .params()
                    .linear_weights(which)
                    .expect("a host forward pass is a linear module's");
                Loss::Sum(weights.dot(q))
            }
        }
    }
}
