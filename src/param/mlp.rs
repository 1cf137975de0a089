//! One-hidden-layer ReLU networks: the study's neural policy and value.

use super::init::torch_uniform;
use super::{host_param, xavier_uniform, HostMlp, HostPolicy, Init, Policy, Value};
use burn::module::{Module, Param};
use burn::nn::Linear;
use burn::prelude::*;
use burn::tensor::activation::relu;
use rand::rngs::StdRng;

/// A `Linear` layer with the given weights ([d_in, d_out], row-major) and bias.
fn linear(weights: Vec<f32>, bias: Vec<f32>, d_in: usize, d_out: usize, device: &Device) -> Linear {
    Linear {
        weight: Param::from_data(TensorData::new(weights, [d_in, d_out]), device),
        bias: Some(Param::from_data(TensorData::new(bias, [d_out]), device)),
    }
}

/// The two layers drawn from `rng` as `init` says (layer 1 first, weights row-major, then its
/// bias), or all zeros without an RNG (a shell to load a checkpoint into).
pub(crate) fn two_layers(
    d_in: usize,
    hidden: usize,
    d_out: usize,
    init: Init,
    rng: Option<&mut StdRng>,
    device: &Device,
) -> (Linear, Linear) {
    let ((w1, b1), (w2, b2)) = match (rng, init) {
        (Some(rng), Init::Xavier) => {
            let w1 = xavier_uniform(rng, d_in, hidden);
            (
                (w1, vec![0.0; hidden]),
                (xavier_uniform(rng, hidden, d_out), vec![0.0; d_out]),
            )
        }
        (Some(rng), Init::Torch) => {
            let w1 = torch_uniform(rng, d_in, d_in * hidden);
            let b1 = torch_uniform(rng, d_in, hidden);
            let w2 = torch_uniform(rng, hidden, hidden * d_out);
            ((w1, b1), (w2, torch_uniform(rng, hidden, d_out)))
        }
        (None, _) => (
            (vec![0.0; d_in * hidden], vec![0.0; hidden]),
            (vec![0.0; hidden * d_out], vec![0.0; d_out]),
        ),
    };
    (
        linear(w1, b1, d_in, hidden, device),
        linear(w2, b2, hidden, d_out, device),
    )
}

/// obs → Linear(hidden) → ReLU → Linear(n_actions); softmax is applied by the learner.
#[derive(Module, Debug)]
pub struct PolicyMlp {
    pub l1: Linear,
    pub l2: Linear,
    pub obs_dim: usize,
}

impl PolicyMlp {
    pub fn new(
        obs_dim: usize,
        hidden: usize,
        n_actions: usize,
        init: Init,
        rng: Option<&mut StdRng>,
        device: &Device,
    ) -> Self {
        let (l1, l2) = two_layers(obs_dim, hidden, n_actions, init, rng, device);
        PolicyMlp { l1, l2, obs_dim }
    }
}

impl Policy for PolicyMlp {
    fn feature_dim(&self) -> usize {
        self.obs_dim
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        out.extend_from_slice(obs);
    }
    fn outputs(&self, phi: Tensor<2>) -> Tensor<2> {
        self.l2.forward(relu(self.l1.forward(phi)))
    }
    fn to_host(&self) -> HostPolicy {
        let [d_in, hidden] = self.l1.weight.dims();
        let n_actions = self.l2.weight.dims()[1];
        let bias = |l: &Linear, n: usize| match &l.bias {
            Some(b) => host_param(b),
            None => vec![0.0; n],
        };
        HostPolicy::Mlp(HostMlp {
            w1: host_param(&self.l1.weight),
            b1: bias(&self.l1, hidden),
            w2: host_param(&self.l2.weight),
            b2: bias(&self.l2, n_actions),
            d_in,
            hidden,
            d_out: n_actions,
        })
    }
}

/// obs → Linear(hidden) → ReLU → Linear(1).
#[derive(Module, Debug)]
pub struct ValueMlp {
    pub l1: Linear,
    pub l2: Linear,
    pub obs_dim: usize,
}

impl ValueMlp {
    pub fn new(obs_dim: usize, hidden: usize, init: Init, rng: Option<&mut StdRng>, device: &Device) -> Self {
        let (l1, l2) = two_layers(obs_dim, hidden, 1, init, rng, device);
        ValueMlp { l1, l2, obs_dim }
    }
}

impl Value for ValueMlp {
    fn feature_dim(&self) -> usize {
        self.obs_dim
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        out.extend_from_slice(obs);
    }
    fn value(&self, phi: Tensor<2>) -> Tensor<2> {
        self.l2.forward(relu(self.l1.forward(phi)))
    }
}
