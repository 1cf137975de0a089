//! A policy's parameters copied to the host, to act between updates without building tensors.
//!
//! Acting asks for π(·|s) of one state at a time while θ stays fixed until the next update.
//! Burn's cost is per op (a few µs for each of the half-dozen ops of a tiny forward pass), the
//! arithmetic well under one: so a learner copies θ out once per update and evaluates the same
//! function here. Training never reads this copy; gradients come from the Burn module.
//! A vectorised batch also keeps each run's last finite parameters as host copies, made into
//! modules only when a file needs them.

use super::{AnyPolicy, AnyValue, FourierBasis, FourierValue, LinearPolicy, NoValue, PolicyMlp, ValueMlp};
use burn::module::Param;
use burn::nn::Linear;
use burn::prelude::*;

/// A one-hidden-layer ReLU network: y = W₂ᵀ relu(W₁ᵀ x + b₁) + b₂, weights row-major
/// [d_in, hidden] and [hidden, d_out] as in `burn::nn::Linear`.
#[derive(Clone, Debug)]
pub struct HostMlp {
    pub w1: Vec<f32>,
    pub b1: Vec<f32>,
    pub w2: Vec<f32>,
    pub b2: Vec<f32>,
    pub d_in: usize,
    pub hidden: usize,
    pub d_out: usize,
}

impl HostMlp {
    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        debug_assert_eq!(x.len(), self.d_in);
        let (hidden, d_out) = (self.hidden, self.d_out);
        let mut h = self.b1.clone();
        for (i, &xi) in x.iter().enumerate() {
            for (hj, &w) in h.iter_mut().zip(&self.w1[i * hidden..(i + 1) * hidden]) {
                *hj += xi * w;
            }
        }
        let mut y = self.b2.clone();
        for (j, &hj) in h.iter().enumerate() {
            // ReLU as Burn's: a NaN passes through.
            if hj <= 0.0 {
                continue;
            }
            for (yo, &w) in y.iter_mut().zip(&self.w2[j * d_out..(j + 1) * d_out]) {
                *yo += hj * w;
            }
        }
        y
    }

    fn is_finite(&self) -> bool {
        [&self.w1, &self.b1, &self.w2, &self.b2]
            .iter()
            .all(|v| v.iter().all(|x| x.is_finite()))
    }

    fn layers(&self, device: &Device) -> (Linear, Linear) {
        let dense = |w: &[f32], b: &[f32], d_in: usize, d_out: usize| Linear {
            weight: Param::from_data(TensorData::new(w.to_vec(), [d_in, d_out]), device),
            bias: Some(Param::from_data(TensorData::new(b.to_vec(), [d_out]), device)),
        };
        (
            dense(&self.w1, &self.b1, self.d_in, self.hidden),
            dense(&self.w2, &self.b2, self.hidden, self.d_out),
        )
    }
}

/// The host copy of one policy: the function of the module's `outputs` (π is formed from them
/// by `Pi`).
#[derive(Clone, Debug)]
pub enum HostPolicy {
    Mlp(HostMlp),
    /// h_a = θ_a · x, θ row-major [n_actions, d]; `obs_dim` and `bias` as in the module.
    Linear {
        theta: Vec<f32>,
        n_actions: usize,
        d: usize,
        obs_dim: usize,
        bias: bool,
        basis: Option<FourierBasis>,
    },
}

impl HostPolicy {
    /// Action preferences h(s, ·, θ) for the features `phi` of one state.
    pub fn outputs(&self, phi: &[f32]) -> Vec<f32> {
        match self {
            HostPolicy::Mlp(mlp) => mlp.forward(phi),
            HostPolicy::Linear {
                theta, n_actions, d, ..
            } => {
                debug_assert_eq!(phi.len(), *d);
                (0..*n_actions)
                    .map(|a| theta[a * d..(a + 1) * d].iter().zip(phi).map(|(t, x)| t * x).sum())
                    .collect()
            }
        }
    }

    /// π(·|s, θ) for the features `phi` of one state.
    pub fn probs(&self, phi: &[f32]) -> Vec<f32> {
        softmax(&self.outputs(phi))
    }

    /// Every parameter is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            HostPolicy::Mlp(mlp) => mlp.is_finite(),
            HostPolicy::Linear { theta, .. } => theta.iter().all(|x| x.is_finite()),
        }
    }

    /// The module these parameters came from, on `device`.
    pub fn to_module(&self, device: &Device) -> AnyPolicy {
        match self {
            HostPolicy::Mlp(mlp) => {
                let (l1, l2) = mlp.layers(device);
                AnyPolicy::Mlp(PolicyMlp {
                    l1,
                    l2,
                    obs_dim: mlp.d_in,
                })
            }
            HostPolicy::Linear {
                theta,
                n_actions,
                obs_dim,
                bias,
                basis,
                ..
            } => AnyPolicy::Linear(LinearPolicy::over(
                Some(theta.clone()),
                *n_actions,
                *obs_dim,
                *bias,
                basis.clone(),
                device,
            )),
        }
    }
}

/// The host copy of one value function.
#[derive(Clone, Debug)]
pub enum HostValue {
    Mlp(HostMlp),
    Fourier { w: Vec<f32>, basis: FourierBasis },
    None(NoValue),
}

impl HostValue {
    pub fn is_finite(&self) -> bool {
        match self {
            HostValue::Mlp(mlp) => mlp.is_finite(),
            HostValue::Fourier { w, .. } => w.iter().all(|x| x.is_finite()),
            HostValue::None(_) => true,
        }
    }

    /// The module these parameters came from, on `device`.
    pub fn to_module(&self, device: &Device) -> AnyValue {
        match self {
            HostValue::Mlp(mlp) => {
                let (l1, l2) = mlp.layers(device);
                AnyValue::Mlp(ValueMlp {
                    l1,
                    l2,
                    obs_dim: mlp.d_in,
                })
            }
            HostValue::Fourier { w, basis } => {
                AnyValue::Fourier(FourierValue::from_w(w.clone(), basis.clone(), device))
            }
            HostValue::None(none) => AnyValue::None(*none),
        }
    }
}

/// softmax(h) = exp(h − max h) / Σ exp(h − max h), in f64 and rounded once to f32.
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
    let e: Vec<f64> = logits.iter().map(|&z| (z as f64 - max).exp()).collect();
    let sum: f64 = e.iter().sum();
    e.iter().map(|x| (x / sum) as f32).collect()
}
