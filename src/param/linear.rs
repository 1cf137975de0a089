//! The linear softmax policy on one-hot state-action features.
//!
//! φ(s, a) places the feature vector x(s) in the block of action a, so θᵀφ(s, a) = θ_a · x(s) with θ
//! stored as an [n_actions, feature_dim] matrix, and ∇ ln π(a|s) = φ(s, a) − Σ_b π(b|s) φ(s, b).

use super::{host_param, HostPolicy, Policy};
use burn::module::{Module, Param};
use burn::prelude::*;

#[derive(Module, Debug)]
pub struct LinearSoftmaxPolicy {
    /// θ: [n_actions, feature_dim].
    pub theta: Param<Tensor<2>>,
    pub obs_dim: usize,
    /// Features are [1, obs] instead of obs (`--policy-features obs+bias`).
    pub bias: bool,
}

impl LinearSoftmaxPolicy {
    /// θ = 0: every action equally likely.
    pub fn zeros(obs_dim: usize, n_actions: usize, bias: bool, device: &Device) -> Self {
        let d = obs_dim + bias as usize;
        LinearSoftmaxPolicy {
            theta: Param::from_data(TensorData::new(vec![0.0f32; n_actions * d], [n_actions, d]), device),
            obs_dim,
            bias,
        }
    }

    pub fn from_theta(theta: Vec<f32>, n_actions: usize, obs_dim: usize, bias: bool, device: &Device) -> Self {
        let d = obs_dim + bias as usize;
        LinearSoftmaxPolicy {
            theta: Param::from_data(TensorData::new(theta, [n_actions, d]), device),
            obs_dim,
            bias,
        }
    }
}

impl Policy for LinearSoftmaxPolicy {
    fn feature_dim(&self) -> usize {
        self.obs_dim + self.bias as usize
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        if self.bias {
            out.push(1.0);
        }
        out.extend_from_slice(obs);
    }
    fn logits(&self, phi: Tensor<2>) -> Tensor<2> {
        phi.matmul(self.theta.val().transpose())
    }
    fn to_host(&self) -> HostPolicy {
        let [n_actions, d] = self.theta.dims();
        HostPolicy::Linear {
            theta: host_param(&self.theta),
            n_actions,
            d,
            obs_dim: self.obs_dim,
            bias: self.bias,
        }
    }
}
