//! The lanes' policies and values with their optimisers: the one place parameters change.
//!
//! A batch of K lanes keeps its parameters as `[K, …]` tensors ([`BatchedPolicy`],
//! [`BatchedValue`]); a run alone (K = 1) keeps its own modules, whose dense layers are one fused
//! autodiff node each (a batched layer is a matmul plus a broadcast add, 5–10% slower per step
//! at K = 1). Both give the same bits for a lane, so the learners never see the difference: every
//! method here takes and returns lane-major rows.

use super::direction::{along, lane_gradients, LaneVectors, ParamVectors};
use super::optim::{LaneAdam, LaneRates, OptimizerKind, OptimizerState, SgdFromGrads};
use super::{neg_gaussian_weights, neg_logit_weights, neg_score_weights, Pi};
use crate::env::Action;
use crate::param::{
    host, host_param, retain, rows_tensor, runs_tensor, AnyPolicy, AnyValue, BatchedPolicy, BatchedValue, Distribution,
    HostPolicy, HostValue, Policy, ProductOrder, Value,
};
use burn::module::{Module, Param};
use burn::optim::{GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use std::time::{Duration, Instant};

/// The parameters of the lanes.
enum Params {
    /// K = 1: the run's own modules, on [rows, …] tensors.
    One { policy: AnyPolicy, value: AnyValue },
    /// K > 1: every parameter with a leading lane axis.
    Lanes { policy: BatchedPolicy, value: BatchedValue },
}

/// How parameters move after `backward()`.
enum Optim {
    /// Plain SGD through [`SgdFromGrads`], a step size per lane.
    Sgd,
    /// Adam with its state per lane.
    Adam(LaneAdam),
    /// Burn's optimisers, for K = 1. Its `Adam` stays for runs resumed from checkpoints written
    /// before Adam kept its state per lane (they must resume exactly); its `Sgd` only in tests,
    /// as the reference [`SgdFromGrads`] is checked against.
    Burn {
        policy: ModuleOptimizer,
        value: ModuleOptimizer,
    },
}

/// A forward pass on the autodiff device: [rows, n] alone, [K, rows, n] in a batch.
pub enum Out {
    One(Tensor<2>),
    Lanes(Tensor<3>),
    /// A linear module's forward pass, done on the host ([`ProductOrder`]): only its feature
    /// rows (lane-major) are kept, to form its gradient from.
    Host {
        phi: Vec<f32>,
        rows: usize,
    },
}

/// One term of the loss: a [1, 1] product, or a [1] sum (kept apart because every reshape is one
/// more graph node, and a per-step update is mostly the cost of its nodes).
enum Term {
    Product(Tensor<2>),
    Sum(Tensor<1>),
}

/// The whole loss: a [1, 1] product or a [1] sum, as its terms were.
enum Loss {
    Product(Tensor<2>),
    Sum(Tensor<1>),
}

/// A linear module's weights, alone or with a lane axis.
enum Weights<'a> {
    One(&'a Param<Tensor<2>>),
    Lanes(&'a Param<Tensor<3>>),
}

impl Weights<'_> {
    fn host(&self) -> Vec<f32> {
        match self {
            Weights::One(w) => host_param(w),
            Weights::Lanes(w) => host_param(w),
        }
    }

    /// Σ q ⊙ W (q in W's shape): a term of the loss whose gradient with respect to W is q, exactly.
    fn dot(&self, q: Vec<f32>) -> Tensor<1> {
        fn dot<const D: usize>(w: Tensor<D>, q: Vec<f32>) -> Tensor<1> {
            let (shape, device) = (w.shape(), w.device());
            (w * Tensor::from_data(TensorData::new(q, shape), &device)).sum()
        }
        match self {
            Weights::One(w) => dot(w.val(), q),
            Weights::Lanes(w) => dot(w.val(), q),
        }
    }
}

/// A policy forward pass and its host copy (lane-major rows of the policy's outputs).
pub struct Logits {
    pub z: Out,
    pub host: Vec<f32>,
    /// Outputs per row: one per action, or (μ, ln σ).
    pub width: usize,
    distribution: Distribution,
    /// The floor on π the agent acts with.
    pi_floor: Option<f64>,
}

impl Logits {
    /// π(·|S) of row `row` (lane-major), as the agent acts from it.
    pub fn pi(&self, row: usize) -> Pi {
        let n = self.width;
        Pi::of(self.distribution, &self.host[row * n..(row + 1) * n], self.pi_floor)
    }
}

/// One lane's parameters copied out after an episode.
#[derive(Clone)]
// Moved a few times per episode at most; a Box would buy nothing measurable.
#[allow(clippy::large_enum_variant)]
pub enum LaneParams {
    /// A run alone: its modules and its optimisers' state.
    Modules {
        policy: AnyPolicy,
        value: AnyValue,
        optimizers: OptimizerState,
    },
    /// A lane of a batch, made into modules only for a file.
    Host {
        policy: HostPolicy,
        value: HostValue,
        /// Adam's state of the lane (none for plain SGD).
        adam: Option<HostAdam>,
    },
}

/// One lane's Adam state on the host: its updates and its moments.
#[derive(Clone)]
pub struct HostAdam {
    pub steps: u64,
    pub m: (HostPolicy, HostValue),
    pub v: (HostPolicy, HostValue),
}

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

/// What the policy's outputs parameterise, and the floor on π it acts and scores with: given to
/// every agent when it is made, so that no call site can leave a Gaussian policy read as a softmax.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyForm {
    pub distribution: Distribution,
    /// Act from, and form the score with, π floored at this ε (the book's authors' code).
    pub pi_floor: Option<f64>,
}

impl PolicyForm {
    /// A softmax over the actions, not floored.
    pub const SOFTMAX: PolicyForm = PolicyForm {
        distribution: Distribution::Softmax,
        pi_floor: None,
    };
    /// A Gaussian over one real action.
    pub const GAUSSIAN: PolicyForm = PolicyForm {
        distribution: Distribution::Gaussian,
        pi_floor: None,
    };
}

pub struct Agent {
    // An Option only so that the optimisers can take the modules by value; always Some.
    params: Option<Params>,
    /// Every lane's θ on the host, to act from (a tensor forward per step costs several µs of
    /// per-op overhead); a lane's copy is made when it is first needed after an update.
    acting: Vec<Option<HostPolicy>>,
    /// Every lane's w on the host, when a snapshot copied the whole batch.
    values_copy: Option<Vec<HostValue>>,
    optim: Optim,
    alpha_theta: LaneRates,
    alpha_w: LaneRates,
    device: Device,
    /// Ascend the taken action's logit instead of ln π (the study's linear policy).
    logit_ascent: bool,
    /// What the policy's outputs parameterise.
    distribution: Distribution,
    /// Act from, and form the score with, π floored at this ε.
    pi_floor: Option<f64>,
    /// Multiples of each lane's step sizes for the next update only (the study's cosine cycle).
    rate_scales: Option<Vec<f64>>,
    /// Linear modules' products on the host, where they equal the backend's bit for bit.
    products: Option<ProductOrder>,
    /// Where the time goes, for `pgrad bench` and `summary.json` (never affects results).
    pub timing: Timing,
}

impl Agent {
    /// The lanes' initial modules (all of one spec and `form`, on an autodiff `device`) and step
    /// sizes.
    pub fn new(
        policies: Vec<AnyPolicy>,
        values: Vec<AnyValue>,
        form: PolicyForm,
        optimizer: OptimizerKind,
        alpha_theta: Vec<f64>,
        alpha_w: Vec<f64>,
        device: &Device,
    ) -> Self {
        assert!(!policies.is_empty() && policies.len() == values.len() && values.len() == alpha_theta.len());
        assert_eq!(alpha_theta.len(), alpha_w.len());
        let params = if policies.len() == 1 {
            let (policy, value) = (policies.into_iter().next(), values.into_iter().next());
            Params::One {
                policy: policy.expect("one"),
                value: value.expect("one"),
            }
        } else {
            Params::Lanes {
                policy: BatchedPolicy::stack(&policies, device),
                value: BatchedValue::stack(&values, device),
            }
        };
        let optim = match optimizer {
            OptimizerKind::Sgd => Optim::Sgd,
            OptimizerKind::Adam => Optim::Adam(LaneAdam::new(alpha_theta.len())),
        };
        Agent {
            params: Some(params),
            acting: vec![None; alpha_theta.len()],
            values_copy: None,
            optim,
            alpha_theta: LaneRates(alpha_theta),
            alpha_w: LaneRates(alpha_w),
            device: device.clone(),
            logit_ascent: false,
            distribution: form.distribution,
            pi_floor: form.pi_floor,
            rate_scales: None,
            products: ProductOrder::of(device),
            timing: Timing::default(),
        }
    }

    /// A run alone with one policy and value.
    pub fn one(
        policy: AnyPolicy,
        value: AnyValue,
        form: PolicyForm,
        optimizer: OptimizerKind,
        alpha_theta: f64,
        alpha_w: f64,
        device: &Device,
    ) -> Self {
        Agent::new(
            vec![policy],
            vec![value],
            form,
            optimizer,
            vec![alpha_theta],
            vec![alpha_w],
            device,
        )
    }

    /// The study's linear-policy update: ascend c·h(S, A, θ), the taken action's logit, instead of
    /// c·ln π(A|S, θ).
    pub fn with_logit_ascent(mut self, on: bool) -> Self {
        self.logit_ascent = on;
        self
    }

    /// Lane k's step sizes are multiplied by `scales[k]` in the next update only.
    pub fn scale_rates_once(&mut self, scales: Vec<f64>) {
        self.rate_scales = Some(scales);
    }

    /// Step by Burn's own `Sgd` instead of [`SgdFromGrads`] (to test that they agree).
    #[cfg(test)]
    pub fn use_burn_sgd(&mut self) {
        self.optim = Optim::Burn {
            policy: burn::optim::SgdConfig::new().init(),
            value: burn::optim::SgdConfig::new().init(),
        };
    }

    fn params(&self) -> &Params {
        self.params.as_ref().expect("parameters are present between updates")
    }

    /// Lanes in the batch.
    pub fn lanes(&self) -> usize {
        match self.params() {
            Params::One { .. } => 1,
            Params::Lanes { policy, .. } => policy.runs(),
        }
    }

    /// The modules of a run alone.
    pub fn modules(&self) -> Option<(&AnyPolicy, &AnyValue)> {
        match self.params() {
            Params::One { policy, value } => Some((policy, value)),
            Params::Lanes { .. } => None,
        }
    }

    /// Append the policy features of one observation to `out`.
    pub fn policy_features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self.params() {
            Params::One { policy, .. } => policy.features(obs, out),
            Params::Lanes { policy, .. } => policy.features(obs, out),
        }
    }

    /// Append the value features of one observation to `out`.
    pub fn value_features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self.params() {
            Params::One { value, .. } => value.features(obs, out),
            Params::Lanes { value, .. } => value.features(obs, out),
        }
    }

    pub fn policy_feature_dim(&self) -> usize {
        match self.params() {
            Params::One { policy, .. } => policy.feature_dim(),
            Params::Lanes { policy, .. } => policy.feature_dim(),
        }
    }

    pub fn value_feature_dim(&self) -> usize {
        match self.params() {
            Params::One { value, .. } => value.feature_dim(),
            Params::Lanes { value, .. } => value.feature_dim(),
        }
    }

    /// Every lane's host copy of θ: one copy of each batched tensor when none is there yet.
    fn host_policies(&mut self) -> &[Option<HostPolicy>] {
        if self.acting.iter().all(Option::is_none) {
            let all = match self.params() {
                Params::One { policy, .. } => vec![policy.to_host()],
                Params::Lanes { policy, .. } => policy.to_host(),
            };
            self.acting = all.into_iter().map(Some).collect();
        }
        for k in 0..self.acting.len() {
            self.host_policy(k);
        }
        &self.acting
    }

    /// Copy every lane's θ to the host now (every lane is about to act).
    pub fn copy_policies_out(&mut self) {
        let t0 = Instant::now();
        self.host_policies();
        self.timing.act += t0.elapsed();
    }

    /// The host copy of lane `k`'s θ (only its slices are copied).
    fn host_policy(&mut self, k: usize) -> &HostPolicy {
        if self.acting[k].is_none() {
            self.acting[k] = Some(match self.params() {
                Params::One { policy, .. } => policy.to_host(),
                Params::Lanes { policy, .. } => policy.lane_host(k),
            });
        }
        self.acting[k].as_ref().expect("just set")
    }

    /// π(·|s) of lane `k` for the features `phi` of one state, from its host copy of θ.
    pub fn lane_pi(&mut self, k: usize, phi: &[f32]) -> Pi {
        let t0 = Instant::now();
        let (distribution, floor) = (self.distribution, self.pi_floor);
        let pi = Pi::of(distribution, &self.host_policy(k).logits(phi), floor);
        self.timing.act += t0.elapsed();
        pi
    }

    /// The policy's (`policy`) or the value's forward pass on the autodiff device for `rows`
    /// feature rows per lane (lane-major), and its host copy. A linear module's is done on the
    /// host where that gives the backend's bits ([`ProductOrder`]).
    fn forward(&self, phi: &[f32], rows: usize, policy: bool) -> (Out, Vec<f32>) {
        if let (Some(order), Some((weights, m))) = (self.products, self.linear_weights(policy)) {
            let out = order.rows_times(self.lanes(), phi, rows, &weights.host(), m);
            return (
                Out::Host {
                    phi: phi.to_vec(),
                    rows,
                },
                out,
            );
        }
        let out = match self.params() {
            Params::One { policy: p, value: v } => {
                let x = rows_tensor(phi, rows, phi.len() / rows, &self.device);
                Out::One(if policy { p.logits(x) } else { v.value(x) })
            }
            Params::Lanes { policy: p, value: v } => {
                let k = p.runs();
                let x = runs_tensor(phi, k, rows, phi.len() / (k * rows), &self.device);
                Out::Lanes(if policy { p.logits(x) } else { v.value(x) })
            }
        };
        let host = match &out {
            Out::One(t) => host(t.clone()),
            Out::Lanes(t) => host(t.clone()),
            Out::Host { .. } => unreachable!("made above"),
        };
        (out, host)
    }

    /// A linear module's weights (θ [·, n_actions, d] or w [·, d, 1]) and their rows m
    /// (n_actions, or 1); `None` for a network.
    fn linear_weights(&self, policy: bool) -> Option<(Weights<'_>, usize)> {
        match (self.params(), policy) {
            (
                Params::One {
                    policy: AnyPolicy::Linear(l),
                    ..
                },
                true,
            ) => Some((Weights::One(&l.theta), l.theta.dims()[0])),
            (
                Params::Lanes {
                    policy: BatchedPolicy::Linear(l),
                    ..
                },
                true,
            ) => Some((Weights::Lanes(&l.theta), l.theta.dims()[1])),
            (
                Params::One {
                    value: AnyValue::Fourier(f),
                    ..
                },
                false,
            ) => Some((Weights::One(&f.w), 1)),
            (
                Params::Lanes {
                    value: BatchedValue::Fourier(f),
                    ..
                },
                false,
            ) => Some((Weights::Lanes(&f.w), 1)),
            _ => None,
        }
    }

    /// The term of −J for one module's forward pass `out` with the weights `neg_c` (lane-major
    /// rows of `m`) on its outputs: its gradient with respect to the outputs is `neg_c`.
    fn term(&self, out: Out, neg_c: &[f32], m: usize, policy: bool) -> Term {
        let device = &self.device;
        match out {
            Out::One(z) => {
                let rows = z.dims()[0];
                // Weighted sums as [1, n] · [n, 1] products: one graph node each instead of
                // mul + sum (Burn's cost is per node; a per-step update has few numbers and many
                // nodes).
                match (rows, m, neg_c) {
                    // One value row (REINFORCE per step): the same product, without a constant.
                    (1, 1, &[c]) => Term::Product(z.mul_scalar(c)),
                    (1, _, _) => Term::Product(z.matmul(rows_tensor(neg_c, m, 1, device))),
                    (_, 1, _) => Term::Product(rows_tensor(neg_c, 1, rows, device).matmul(z)),
                    _ => Term::Sum((z * rows_tensor(neg_c, rows, m, device)).sum()),
                }
            }
            // Elementwise products, not K tiny matrix products per term: only the loss's
            // gradients matter, and ∂/∂z is exactly `neg_c` either way.
            Out::Lanes(z) => {
                let [k, rows, _] = z.dims();
                Term::Sum((z * runs_tensor(neg_c, k, rows, m, device)).sum())
            }
            // ∇_W Σ_t neg_c_tᵀ (φ_t Wᵀ) = Σ_t φ_tᵀ neg_c_t, summed as the matmul's backward would.
            Out::Host { phi, rows } => {
                let order = self.products.expect("a host forward pass has an order");
                let q = order.weighted_rows(self.lanes(), &phi, rows, neg_c, m);
                let (weights, _) = self
                    .linear_weights(policy)
                    .expect("a host forward pass is a linear module's");
                Term::Sum(weights.dot(q))
            }
        }
    }

    /// h(S_t, ·, θ) on the autodiff device for `rows` policy-feature rows per lane (lane-major),
    /// with a host copy: the forward pass of the policy-gradient term, whose softmax can also
    /// choose the action.
    pub fn policy_logits(&mut self, phi: &[f32], rows: usize) -> Logits {
        let t0 = Instant::now();
        let (z, host) = self.forward(phi, rows, true);
        let width = host.len() / (self.lanes() * rows);
        self.timing.forward_backward += t0.elapsed();
        Logits {
            z,
            host,
            width,
            distribution: self.distribution,
            pi_floor: self.pi_floor,
        }
    }

    /// v̂ on the autodiff device for `rows` value-feature rows per lane, plus a host copy.
    pub fn values(&mut self, phi: &[f32], rows: usize) -> (Out, Vec<f32>) {
        let t0 = Instant::now();
        let out = self.forward(phi, rows, false);
        self.timing.forward_backward += t0.elapsed();
        out
    }

    /// v̂ of one value-feature row per lane, without building a graph.
    pub fn values_untracked(&self, phi: &[f32]) -> Vec<f32> {
        let plain = self.device.clone().without_autodiff();
        match self.params() {
            Params::One { value, .. } => host(value.valid().value(rows_tensor(phi, 1, phi.len(), &plain))),
            Params::Lanes { value, .. } => {
                let k = self.lanes();
                host(value.valid().value(runs_tensor(phi, k, 1, phi.len() / k, &plain)))
            }
        }
    }

    /// Each lane's step on the semi-gradient policy-gradient objective
    ///
    /// J = Σ_t c_θ\[t\] · ln π(A_t|S_t, θ) + Σ_t c_w\[t\] · v̂(S_t, w),
    ///
    /// where `logits` and `value`'s forward pass hold h(S_t, ·, θ) and v̂(S_t, w) for each lane's
    /// rows (from [`Agent::policy_logits`] and [`Agent::values`]; δ is a constant taken from the
    /// host copy, so ∇J = Σ c_θ ∇ln π + Σ c_w ∇v̂, the first term through [`neg_score_weights`]).
    /// Without a value term (`None`: REINFORCE without baseline) J is its first sum alone.
    /// θ ← θ + α_θ ∇_θ J and w ← w + α_w ∇_w J, done as descent on −J. The lanes' losses are
    /// summed, never averaged: lane k's gradient is its own loss's. Only the lanes with
    /// `live[k]` move (the others' coefficients must be 0); a waiting lane's optimiser state
    /// stays as it was.
    pub fn ascend(
        &mut self,
        logits: Logits,
        actions: &[Action],
        c_theta: &[f32],
        value: Option<(Out, &[f32])>,
        live: &[bool],
    ) {
        match self.loss(logits, actions, c_theta, value) {
            Loss::Product(loss) => self.descend(loss, live),
            Loss::Sum(loss) => self.descend(loss, live),
        }
    }

    /// ∇J per parameter, per lane, for the J of [`Agent::ascend`] (the same loss, its backward
    /// pass and no step): what an eligibility trace accumulates. Nothing moves.
    pub fn gradient(
        &mut self,
        logits: Logits,
        actions: &[Action],
        c_theta: &[f32],
        value: Option<(Out, &[f32])>,
    ) -> Vec<LaneVectors> {
        let loss = self.loss(logits, actions, c_theta, value);
        let t0 = Instant::now();
        let grads = match loss {
            Loss::Product(loss) => loss.backward(),
            Loss::Sum(loss) => loss.backward(),
        };
        let k = self.lanes();
        let (theta, w) = match self.params() {
            Params::One { policy, value } => (lane_gradients(policy, &grads, 1), lane_gradients(value, &grads, 1)),
            Params::Lanes { policy, value } => (lane_gradients(policy, &grads, k), lane_gradients(value, &grads, k)),
        };
        self.timing.forward_backward += t0.elapsed();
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
        let (policy_term, value_term) = match self.params() {
            Params::One { policy, value } => (along(policy, &theta), along(value, &w)),
            Params::Lanes { policy, value } => (along(policy, &theta), along(value, &w)),
        };
        self.timing.forward_backward += t0.elapsed();
        let loss = match (policy_term, value_term) {
            (Some(a), Some(b)) => a + b,
            (Some(a), None) | (None, Some(a)) => a,
            (None, None) => return,
        };
        self.descend(loss, live);
    }

    /// −J of [`Agent::ascend`] as one graph: the policy term, plus the value term if any.
    fn loss(&mut self, logits: Logits, actions: &[Action], c_theta: &[f32], value: Option<(Out, &[f32])>) -> Loss {
        let t0 = Instant::now();
        let width = logits.width;
        let g = match self.distribution {
            Distribution::Gaussian => {
                let a: Vec<f32> = actions.iter().map(|a| a.value()).collect();
                neg_gaussian_weights(&logits.host, &a, c_theta)
            }
            Distribution::Softmax => {
                let a: Vec<usize> = actions.iter().map(|a| a.index()).collect();
                if self.logit_ascent {
                    neg_logit_weights(width, &a, c_theta)
                } else {
                    neg_score_weights(&logits.host, width, &a, c_theta, self.pi_floor)
                }
            }
        };
        let policy_term = self.term(logits.z, &g, width, true);
        let value_term = value.map(|(v, c_w)| {
            let neg_c_w: Vec<f32> = c_w.iter().map(|x| -x).collect();
            self.term(v, &neg_c_w, 1, false)
        });
        self.timing.forward_backward += t0.elapsed();
        match (policy_term, value_term) {
            (Term::Product(a), None) => Loss::Product(a),
            (Term::Sum(a), None) => Loss::Sum(a),
            (Term::Product(a), Some(Term::Product(b))) => Loss::Product(a + b),
            (Term::Sum(a), Some(Term::Sum(b))) => Loss::Sum(a + b),
            (Term::Product(a), Some(Term::Sum(b))) | (Term::Sum(b), Some(Term::Product(a))) => {
                Loss::Sum(a.reshape([1]) + b)
            }
        }
    }

    /// loss → one backward → each module's gradients → each module's optimiser step.
    fn descend<const D: usize>(&mut self, loss: Tensor<D>, live: &[bool]) {
        let t0 = Instant::now();
        let mut grads = loss.backward();
        let t1 = Instant::now();
        self.timing.forward_backward += t1 - t0;
        let scaled = self.rate_scales.take().map(|scales| {
            let by = |rates: &LaneRates| LaneRates(rates.0.iter().zip(&scales).map(|(a, s)| a * s).collect());
            (by(&self.alpha_theta), by(&self.alpha_w))
        });
        let (alpha_theta, alpha_w) = match &scaled {
            Some((t, w)) => (t, w),
            None => (&self.alpha_theta, &self.alpha_w),
        };
        let optim = &mut self.optim;
        self.params = Some(match self.params.take().expect("params") {
            Params::One { policy, value } => match optim {
                Optim::Burn {
                    policy: o_p,
                    value: o_v,
                } => {
                    let g_theta = GradientsParams::from_module(&mut grads, &policy);
                    let g_w = GradientsParams::from_module(&mut grads, &value);
                    Params::One {
                        policy: o_p.step(alpha_theta.0[0], policy, g_theta),
                        value: o_v.step(alpha_w.0[0], value, g_w),
                    }
                }
                _ => Params::One {
                    policy: step(optim, policy, &mut grads, alpha_theta, live),
                    value: step(optim, value, &mut grads, alpha_w, live),
                },
            },
            Params::Lanes { policy, value } => Params::Lanes {
                policy: step(optim, policy, &mut grads, alpha_theta, live),
                value: step(optim, value, &mut grads, alpha_w, live),
            },
        });
        if let Optim::Adam(adam) = &mut self.optim {
            adam.advance(live);
        }
        self.acting.iter_mut().for_each(|a| *a = None);
        self.values_copy = None;
        self.timing.optimizer += t1.elapsed();
    }

    /// The optimisers' state (Adam's moments and step counts; nothing for SGD), to resume training.
    pub fn optimizer_state(&self) -> std::io::Result<OptimizerState> {
        match &self.optim {
            // The direct mapper keeps no state: a fresh Sgd's.
            Optim::Sgd => OptimizerState::sgd(),
            Optim::Adam(adam) => {
                let Params::One { policy, value } = self.params() else {
                    return Err(std::io::Error::other("a batch's Adam state is saved per lane"));
                };
                let ((m_policy, v_policy), (m_value, v_value)) = (adam.moments_of(policy), adam.moments_of(value));
                Ok(OptimizerState::Adam {
                    steps: adam.steps[0],
                    m: (m_policy, m_value),
                    v: (v_policy, v_value),
                })
            }
            Optim::Burn { policy, value } => {
                let bytes = |o: &ModuleOptimizer| {
                    o.into_bytes()
                        .map(|b| b.to_vec())
                        .map_err(|e| std::io::Error::other(format!("optimizer state: {e:?}")))
                };
                Ok(OptimizerState::Burn {
                    policy: bytes(policy)?,
                    value: bytes(value)?,
                })
            }
        }
    }

    /// Restore what [`Agent::optimizer_state`] saved into a run alone of the same `kind`; the
    /// modules must be the ones it was saved with.
    pub fn restore_optimizers(&mut self, kind: OptimizerKind, state: OptimizerState) -> anyhow::Result<()> {
        let Params::One { policy, value } = self.params() else {
            anyhow::bail!("optimiser state is restored into a run alone");
        };
        match (kind, state) {
            (OptimizerKind::Sgd, _) => Ok(()),
            (OptimizerKind::Adam, OptimizerState::Adam { steps, m, v }) => {
                let mut adam = LaneAdam::new(1);
                adam.steps[0] = steps;
                adam.restore(policy, &m.0, &v.0);
                adam.restore(value, &m.1, &v.1);
                self.optim = Optim::Adam(adam);
                Ok(())
            }
            // A checkpoint written before Adam kept its state per lane: Burn's own Adam goes on.
            (OptimizerKind::Adam, OptimizerState::Burn { policy, value }) => {
                let restore = |bytes: Vec<u8>| -> anyhow::Result<ModuleOptimizer> {
                    kind.init()
                        .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
                        .map_err(|e| anyhow::anyhow!("cannot restore the optimizer state: {e:?}"))
                };
                self.optim = Optim::Burn {
                    policy: restore(policy)?,
                    value: restore(value)?,
                };
                Ok(())
            }
        }
    }

    /// Every parameter of a run alone is finite (the policy's host copy serves the next
    /// episode's acting too).
    fn one_is_finite(&mut self) -> bool {
        if !self.host_policy(0).is_finite() {
            return false;
        }
        let mut check = FiniteCheck(true);
        if let Params::One { value, .. } = self.params() {
            value.visit(&mut check);
        }
        check.0
    }

    /// Before the lanes that ended an episode are copied out: when most of a batch ended at once
    /// (REINFORCE's rounds), one copy of each batched tensor is cheaper than a slice per lane.
    pub(crate) fn prepare_snapshot(&mut self, ended: usize) {
        if let Params::Lanes { policy, value } = self.params() {
            if 2 * ended >= policy.runs() {
                let values = value.to_host(policy.runs());
                self.host_policies();
                self.values_copy = Some(values);
            }
        }
    }

    /// The parameters of the lane at `position`, and whether every one is finite.
    pub fn lane_params(&mut self, position: usize) -> std::io::Result<(LaneParams, bool)> {
        if let Params::One { .. } = self.params() {
            let finite = self.one_is_finite();
            let optimizers = self.optimizer_state()?;
            let (policy, value) = self.modules().expect("one");
            let params = LaneParams::Modules {
                policy: policy.clone(),
                value: value.clone(),
                optimizers,
            };
            return Ok((params, finite));
        }
        let policy = self.host_policy(position).clone();
        let value = match (&self.values_copy, self.params()) {
            (Some(values), _) => values[position].clone(),
            (None, Params::Lanes { value, .. }) => value.lane_host(position),
            (None, Params::One { .. }) => unreachable!("handled above"),
        };
        let finite = policy.is_finite() && value.is_finite();
        let adam = match (&self.optim, self.params()) {
            (Optim::Adam(adam), Params::Lanes { policy: p, value: v }) => {
                let ((m_p, v_p), (m_v, v_v)) = (adam.moments_of(p), adam.moments_of(v));
                Some(HostAdam {
                    steps: adam.steps[position],
                    m: (m_p.lane_host(position), m_v.lane_host(position)),
                    v: (v_p.lane_host(position), v_v.lane_host(position)),
                })
            }
            _ => None,
        };
        Ok((LaneParams::Host { policy, value, adam }, finite))
    }

    /// Keep only the lanes at positions `keep` (a batch stays a batch, even of one).
    pub fn retain(&mut self, keep: &[usize]) {
        self.params = Some(match self.params.take().expect("params") {
            Params::Lanes { policy, value } => Params::Lanes {
                policy: retain(policy, keep, &self.device),
                value: retain(value, keep, &self.device),
            },
            one => one,
        });
        self.alpha_theta.retain(keep);
        self.alpha_w.retain(keep);
        self.acting = keep.iter().map(|&k| self.acting[k].take()).collect();
        if let Optim::Adam(adam) = &mut self.optim {
            adam.retain(keep);
        }
        self.values_copy = None;
    }
}

/// One module's step by plain SGD or by Adam, each lane at its own rate.
fn step<M: Module>(
    optim: &mut Optim,
    module: M,
    grads: &mut burn::tensor::Gradients,
    lr: &LaneRates,
    live: &[bool],
) -> M {
    match optim {
        Optim::Sgd => module.map(&mut SgdFromGrads { grads, lr }),
        Optim::Adam(adam) => adam.step(module, grads, lr, live),
        Optim::Burn { .. } => unreachable!("Burn's optimisers step a run alone's modules whole"),
    }
}

struct FiniteCheck(bool);

impl burn::module::ModuleVisitor for FiniteCheck {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
        if self.0 {
            let data = param.val().into_data();
            self.0 = data.iter::<f32>().all(f32::is_finite);
        }
    }
}
