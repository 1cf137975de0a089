//! The lanes' policies and values with their optimisers: the one place parameters change.
//!
//! A batch of K lanes keeps its parameters as `[K, …]` tensors, a run alone (K = 1) its own
//! modules ([`store`]); both give the same bits for a lane, so the learners never see the
//! difference: every method here takes and returns lane-major rows. The concerns are apart:
//! [`forward`] (acting and the update's forward passes), [`loss`] (−J and the ways an update is
//! asked for), [`descend`] (the one optimiser path and its state), [`snapshot`] (a lane copied
//! out), [`cache`] (host copies) and [`timing`].

mod cache;
mod descend;
mod forward;
mod loss;
mod snapshot;
mod store;
mod timing;

#[cfg(test)]
pub(crate) use descend::clip_factor;
pub use forward::PolicyOutputs;
pub use snapshot::{HostAdam, LaneParams};
pub use store::Out;
pub use timing::Timing;

use super::optim::{LaneRates, OptimizerKind};
use super::StudyCode;
use crate::param::{AnyPolicy, AnyValue, Distribution, LogStd, ProductOrder};
use burn::prelude::*;
use cache::HostCache;
use descend::Optim;
use store::{Params, Which};

/// What the policy's outputs parameterise, and the floor on π it acts and scores with: given to
/// every agent when it is made, so that no call site can leave a Gaussian policy read as a softmax.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyForm {
    pub distribution: Distribution,
    /// Act from, and form the score with, π floored at this ε (the book's authors' code).
    pub pi_floor: Option<f64>,
    /// A Gaussian network's ln σ: its output, or a parameter (the output's weights held at 0).
    pub log_std: LogStd,
}

impl PolicyForm {
    /// A softmax over the actions, not floored.
    pub const SOFTMAX: PolicyForm = PolicyForm {
        distribution: Distribution::Softmax,
        pi_floor: None,
        log_std: LogStd::Output,
    };
    /// A Gaussian over one real action.
    pub const GAUSSIAN: PolicyForm = PolicyForm {
        distribution: Distribution::Gaussian,
        pi_floor: None,
        log_std: LogStd::Output,
    };
}

pub struct Agent {
    // An Option only so that the optimisers can take the modules by value; always Some.
    params: Option<Params>,
    /// Host copies of θ (to act from) and of w (for snapshots).
    cache: HostCache,
    optim: Optim,
    alpha_theta: LaneRates,
    alpha_w: LaneRates,
    device: Device,
    /// The study's code where it differs (its linear policy's logit ascent).
    study: StudyCode,
    /// What the policy's outputs parameterise, and the floor on π.
    form: PolicyForm,
    /// Multiples of each lane's step sizes for the next update only (the study's cosine cycle).
    rate_scales: Option<Vec<f64>>,
    /// Linear modules' products on the host, where they equal the backend's bit for bit.
    products: Option<ProductOrder>,
    /// Clip each lane's global gradient norm at this (none: no clipping).
    max_grad_norm: Option<f64>,
    /// Each lane's global gradient norm before clipping, at the last clipped update.
    grad_norms: Vec<f64>,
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
        let lanes = alpha_theta.len();
        Agent {
            params: Some(Params::new(policies, values, device)),
            cache: HostCache::new(lanes),
            optim: Optim::new(optimizer, super::optim::ADAM_EPSILON, lanes),
            alpha_theta: LaneRates(alpha_theta),
            alpha_w: LaneRates(alpha_w),
            device: device.clone(),
            study: StudyCode::default(),
            form,
            rate_scales: None,
            products: ProductOrder::of(device),
            max_grad_norm: None,
            grad_norms: Vec::new(),
            timing: Timing::default(),
        }
    }

    /// Optimise as Stable-Baselines3 does: Adam with ε = `adam_epsilon` (for `optimizer` Adam),
    /// and each lane's global gradient norm clipped at `max_grad_norm` if given. Before any step.
    pub fn with_rollout_optimizer(
        mut self,
        optimizer: OptimizerKind,
        adam_epsilon: f32,
        max_grad_norm: Option<f64>,
    ) -> Self {
        self.optim = Optim::new(optimizer, adam_epsilon, self.lanes());
        self.max_grad_norm = max_grad_norm;
        self
    }

    /// Each lane's global gradient norm before clipping, at the last update (empty without
    /// clipping).
    pub fn grad_norms(&self) -> &[f64] {
        &self.grad_norms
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

    /// Update as the study's code did where it differs from the book ([`StudyCode`]).
    pub fn with_study(mut self, study: StudyCode) -> Self {
        self.study = study;
        self
    }

    /// Lane k's step sizes are multiplied by `scales[k]` in the next update only.
    pub fn scale_rates_once(&mut self, scales: Vec<f64>) {
        self.rate_scales = Some(scales);
    }

    fn params(&self) -> &Params {
        self.params.as_ref().expect("parameters are present between updates")
    }

    /// Lane k's policy step size α_θ, as given.
    pub fn alpha_theta(&self, k: usize) -> f64 {
        self.alpha_theta.0[k]
    }

    /// Lanes in the batch.
    pub fn lanes(&self) -> usize {
        self.params().lanes()
    }

    /// The modules of a run alone.
    pub fn modules(&self) -> Option<(&AnyPolicy, &AnyValue)> {
        self.params().modules()
    }

    /// Append the policy features of one observation to `out`.
    pub fn policy_features(&self, obs: &[f32], out: &mut Vec<f32>) {
        self.params().features(Which::Policy, obs, out)
    }

    /// Append the value features of one observation to `out`.
    pub fn value_features(&self, obs: &[f32], out: &mut Vec<f32>) {
        self.params().features(Which::Value, obs, out)
    }

    pub fn policy_feature_dim(&self) -> usize {
        self.params().feature_dim(Which::Policy)
    }

    pub fn value_feature_dim(&self) -> usize {
        self.params().feature_dim(Which::Value)
    }

    /// Keep only the lanes at positions `keep` (a batch stays a batch, even of one).
    pub fn retain(&mut self, keep: &[usize]) {
        let params = self.params.take().expect("params");
        self.params = Some(params.retain(keep, &self.device));
        self.alpha_theta.retain(keep);
        self.alpha_w.retain(keep);
        self.cache.retain(keep);
        if let Optim::Moments(adam) = &mut self.optim {
            adam.retain(keep);
        }
        if !self.grad_norms.is_empty() {
            self.grad_norms = keep.iter().map(|&k| self.grad_norms[k]).collect();
        }
    }
}
