//! The linear policy: a softmax on one-hot state-action features, or a Gaussian whose μ and ln σ
//! are linear in the same features.
//!
//! φ(s, a) places the feature vector x(s) in the block of action a, so θᵀφ(s, a) = θ_a · x(s) with θ
//! stored as an [n_actions, feature_dim] matrix, and ∇ ln π(a|s) = φ(s, a) − Σ_b π(b|s) φ(s, b).
//! x(s) is the observation ([1, obs] with `bias`), or a Fourier basis of it, the value's machinery.

use super::{host_param, FourierBasis, HostPolicy, Policy};
use burn::module::{Module, Param};
use burn::prelude::*;

#[derive(Module, Debug)]
pub struct LinearPolicy {
    /// θ: [n_actions, feature_dim].
    pub theta: Param<Tensor<2>>,
    pub obs_dim: usize,
    /// Features are [1, obs] instead of obs (`--policy-features obs+bias`).
    pub bias: bool,
    /// Features are this basis's φ(obs) (`--policy-features fourier`).
    #[module(skip)]
    pub basis: Option<FourierBasis>,
}

impl LinearPolicy {
    /// θ = 0: every action equally likely.
    pub fn zeros(obs_dim: usize, n_actions: usize, bias: bool, device: &Device) -> Self {
        Self::over(None, n_actions, obs_dim, bias, None, device)
    }

    pub fn from_theta(theta: Vec<f32>, n_actions: usize, obs_dim: usize, bias: bool, device: &Device) -> Self {
        Self::over(Some(theta), n_actions, obs_dim, bias, None, device)
    }

    /// The length of x(s): the basis's size, or the observation's (+1 with `bias`).
    pub fn feature_count(obs_dim: usize, bias: bool, basis: Option<&FourierBasis>) -> usize {
        basis.map_or(obs_dim + bias as usize, FourierBasis::dim)
    }

    /// θ (0 when none) over the features the observation, `bias` and `basis` give.
    pub fn over(
        theta: Option<Vec<f32>>,
        n_actions: usize,
        obs_dim: usize,
        bias: bool,
        basis: Option<FourierBasis>,
        device: &Device,
    ) -> Self {
        let d = Self::feature_count(obs_dim, bias, basis.as_ref());
        let theta = theta.unwrap_or_else(|| vec![0.0f32; n_actions * d]);
        LinearPolicy {
            theta: Param::from_data(TensorData::new(theta, [n_actions, d]), device),
            obs_dim,
            bias,
            basis,
        }
    }
}

impl Policy for LinearPolicy {
    fn feature_dim(&self) -> usize {
        self.theta.dims()[1]
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        linear_features(obs, self.bias, self.basis.as_ref(), out);
    }
    fn outputs(&self, phi: Tensor<2>) -> Tensor<2> {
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
            basis: self.basis.clone(),
        }
    }
}

/// x(s) of a linear policy: φ(obs) of the basis, or the observation ([1, obs] with `bias`).
pub fn linear_features(obs: &[f32], bias: bool, basis: Option<&FourierBasis>, out: &mut Vec<f32>) {
    match basis {
        Some(basis) => basis.features(obs, out),
        None => {
            if bias {
                out.push(1.0);
            }
            out.extend_from_slice(obs);
        }
    }
}
