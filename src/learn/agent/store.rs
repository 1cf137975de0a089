//! Where the lanes' parameters live. A run alone (K = 1) keeps its own modules, whose dense
//! layers are one fused autodiff node each (a batched layer is a matmul plus a broadcast add,
//! slower at K = 1); a batch keeps every parameter with a leading lane axis
//! `[K, …]`. Both give the same bits for a lane. Every question that depends on which is answered
//! here, so the rest of the agent never asks.

use super::super::direction::{along, lane_gradients, ParamVectors};
use crate::param::{
    host, host_param, retain, rows_tensor, runs_tensor, AnyPolicy, AnyValue, BatchedPolicy, BatchedValue, HostPolicy,
    HostValue, Policy, Value,
};
use burn::module::{Module, Param};
use burn::prelude::*;

/// The parameters of the lanes.
pub(super) enum Params {
    /// K = 1: the run's own modules, on [rows, …] tensors.
    One { policy: AnyPolicy, value: AnyValue },
    /// K > 1: every parameter with a leading lane axis.
    Lanes { policy: BatchedPolicy, value: BatchedValue },
}

/// One of the two modules of the lanes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Which {
    Policy,
    Value,
}

/// A linear module's weights, alone or with a lane axis.
pub(super) enum Weights<'a> {
    One(&'a Param<Tensor<2>>),
    Lanes(&'a Param<Tensor<3>>),
}

impl Weights<'_> {
    pub(super) fn host(&self) -> Vec<f32> {
        match self {
            Weights::One(w) => host_param(w),
            Weights::Lanes(w) => host_param(w),
        }
    }

    /// Σ q ⊙ W (q in W's shape): a term of the loss whose gradient with respect to W is q, exactly.
    pub(super) fn dot(&self, q: Vec<f32>) -> Tensor<1> {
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

/// A forward pass on the autodiff device: [rows, n] alone, [K, rows, n] in a batch.
pub enum Out {
    One(Tensor<2>),
    Lanes(Tensor<3>),
    /// A linear module's forward pass, done on the host ([`crate::param::ProductOrder`]): only
    /// its feature rows (lane-major) are kept, to form its gradient from.
    Host {
        phi: Vec<f32>,
        rows: usize,
    },
}

impl Params {
    /// The lanes' initial modules, all of one spec: kept as they are for one lane, stacked for more.
    pub(super) fn new(policies: Vec<AnyPolicy>, values: Vec<AnyValue>, device: &Device) -> Self {
        if policies.len() == 1 {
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
        }
    }

    pub(super) fn lanes(&self) -> usize {
        match self {
            Params::One { .. } => 1,
            Params::Lanes { policy, .. } => policy.runs(),
        }
    }

    /// The modules of a run alone.
    pub(super) fn modules(&self) -> Option<(&AnyPolicy, &AnyValue)> {
        match self {
            Params::One { policy, value } => Some((policy, value)),
            Params::Lanes { .. } => None,
        }
    }

    /// Append the features `which` module reads of one observation to `out`.
    pub(super) fn features(&self, which: Which, obs: &[f32], out: &mut Vec<f32>) {
        match (self, which) {
            (Params::One { policy, .. }, Which::Policy) => policy.features(obs, out),
            (Params::Lanes { policy, .. }, Which::Policy) => policy.features(obs, out),
            (Params::One { value, .. }, Which::Value) => value.features(obs, out),
            (Params::Lanes { value, .. }, Which::Value) => value.features(obs, out),
        }
    }

    pub(super) fn feature_dim(&self, which: Which) -> usize {
        match (self, which) {
            (Params::One { policy, .. }, Which::Policy) => policy.feature_dim(),
            (Params::Lanes { policy, .. }, Which::Policy) => policy.feature_dim(),
            (Params::One { value, .. }, Which::Value) => value.feature_dim(),
            (Params::Lanes { value, .. }, Which::Value) => value.feature_dim(),
        }
    }

    /// Every lane's θ on the host: one copy of each batched tensor.
    pub(super) fn policies_to_host(&self) -> Vec<HostPolicy> {
        match self {
            Params::One { policy, .. } => vec![policy.to_host()],
            Params::Lanes { policy, .. } => policy.to_host(),
        }
    }

    /// Lane `k`'s θ on the host (only its slices are copied).
    pub(super) fn policy_to_host(&self, k: usize) -> HostPolicy {
        match self {
            Params::One { policy, .. } => policy.to_host(),
            Params::Lanes { policy, .. } => policy.lane_host(k),
        }
    }

    /// Lane `k`'s w on the host, only its slices copied (`None` for a run alone, which keeps its
    /// modules whole).
    pub(super) fn value_to_host(&self, k: usize) -> Option<HostValue> {
        match self {
            Params::One { .. } => None,
            Params::Lanes { value, .. } => Some(value.lane_host(k)),
        }
    }

    /// The forward pass of `which` module on the autodiff device for `rows` feature rows per lane
    /// (lane-major), as tensors.
    pub(super) fn forward(&self, which: Which, phi: &[f32], rows: usize, device: &Device) -> Out {
        match self {
            Params::One { policy, value } => {
                let x = rows_tensor(phi, rows, phi.len() / rows, device);
                Out::One(match which {
                    Which::Policy => policy.outputs(x),
                    Which::Value => value.value(x),
                })
            }
            Params::Lanes { policy, value } => {
                let k = policy.runs();
                let x = runs_tensor(phi, k, rows, phi.len() / (k * rows), device);
                Out::Lanes(match which {
                    Which::Policy => policy.outputs(x),
                    Which::Value => value.value(x),
                })
            }
        }
    }

    /// v̂ of one value-feature row per lane on the plain `device`, without building a graph.
    pub(super) fn values_untracked(&self, phi: &[f32], rows: usize, plain: &Device) -> Vec<f32> {
        match self {
            Params::One { value, .. } => host(value.valid().value(rows_tensor(phi, rows, phi.len() / rows, plain))),
            Params::Lanes { value, .. } => {
                let k = self.lanes();
                host(
                    value
                        .valid()
                        .value(runs_tensor(phi, k, rows, phi.len() / (k * rows), plain)),
                )
            }
        }
    }

    /// A linear module's weights (θ [·, n_actions, d] or w [·, d, 1]) and their rows m
    /// (n_actions, or 1); `None` for a network.
    pub(super) fn linear_weights(&self, which: Which) -> Option<(Weights<'_>, usize)> {
        match (self, which) {
            (
                Params::One {
                    policy: AnyPolicy::Linear(l),
                    ..
                },
                Which::Policy,
            ) => Some((Weights::One(&l.theta), l.theta.dims()[0])),
            (
                Params::Lanes {
                    policy: BatchedPolicy::Linear(l),
                    ..
                },
                Which::Policy,
            ) => Some((Weights::Lanes(&l.theta), l.theta.dims()[1])),
            (
                Params::One {
                    value: AnyValue::Fourier(f),
                    ..
                },
                Which::Value,
            ) => Some((Weights::One(&f.w), 1)),
            (
                Params::Lanes {
                    value: BatchedValue::Fourier(f),
                    ..
                },
                Which::Value,
            ) => Some((Weights::Lanes(&f.w), 1)),
            _ => None,
        }
    }

    /// ∇J of the policy's and the value's parameters, per lane, from `grads`.
    pub(super) fn lane_gradients(&self, grads: &burn::tensor::Gradients) -> (Vec<ParamVectors>, Vec<ParamVectors>) {
        let k = self.lanes();
        match self {
            Params::One { policy, value } => (lane_gradients(policy, grads, 1), lane_gradients(value, grads, 1)),
            Params::Lanes { policy, value } => (lane_gradients(policy, grads, k), lane_gradients(value, grads, k)),
        }
    }

    /// Every gradient of both modules taken out of `grads` to the host, by parameter.
    pub(super) fn host_gradients(
        &self,
        grads: &mut burn::tensor::Gradients,
        into: &mut Vec<(burn::module::ParamId, crate::param::ReadFloats)>,
    ) {
        use crate::learn::optim::host_gradients;
        match self {
            Params::One { policy, value } => {
                host_gradients(policy, grads, into);
                host_gradients(value, grads, into);
            }
            Params::Lanes { policy, value } => {
                host_gradients(policy, grads, into);
                host_gradients(value, grads, into);
            }
        }
    }

    /// The loss terms whose descent moves θ along `theta` and w along `w` (per lane).
    pub(super) fn along(&self, theta: &[&ParamVectors], w: &[&ParamVectors]) -> (Option<Tensor<1>>, Option<Tensor<1>>) {
        match self {
            Params::One { policy, value } => (along(policy, theta), along(value, w)),
            Params::Lanes { policy, value } => (along(policy, theta), along(value, w)),
        }
    }

    /// Only the lanes at positions `keep` (a batch stays a batch, even of one).
    pub(super) fn retain(self, keep: &[usize], device: &Device) -> Self {
        match self {
            Params::Lanes { policy, value } => Params::Lanes {
                policy: retain(policy, keep, device),
                value: retain(value, keep, device),
            },
            one => one,
        }
    }
}
