//! K runs' parameterisations as one set of tensors: every parameter gets a leading run axis
//! `[K, …]`, and every product is a batch of K independent matrix products.
//!
//! Nothing reduces across the run axis, so run k's outputs and gradients are computed by the same
//! per-matrix kernels, with the same shapes, as the run alone: stacking K solo modules and
//! training them together changes no bit of any run (tested in `learn::batch`). Runs join by
//! [`BatchedPolicy::stack`] (their initial weights were drawn on the host from their own seeds) and
//! leave by [`retain`]; [`BatchedPolicy::lane`] copies one run back out as a solo module.

use super::{AnyPolicy, AnyValue, FourierBasis, FourierValue, HostPolicy, LinearSoftmaxPolicy, PolicyMlp, ValueMlp};
use burn::module::{Module, ModuleMapper, Param};
use burn::nn::Linear;
use burn::prelude::*;
use burn::tensor::activation::relu;

/// K dense layers: x [K, B, in] → x·W + b with W [K, in, out] and b [K, 1, out].
#[derive(Module, Debug)]
pub struct BatchedLinear {
    pub w: Param<Tensor<3>>,
    pub b: Param<Tensor<3>>,
}

impl BatchedLinear {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        x.matmul(self.w.val()) + self.b.val()
    }

    fn stack(layers: &[&Linear], device: &Device) -> Self {
        let [d_in, d_out] = layers[0].weight.dims();
        let mut w = Vec::with_capacity(layers.len() * d_in * d_out);
        let mut b = Vec::with_capacity(layers.len() * d_out);
        for l in layers {
            w.extend(floats(l.weight.val()));
            match &l.bias {
                Some(bias) => b.extend(floats(bias.val())),
                None => b.extend(std::iter::repeat_n(0.0, d_out)),
            }
        }
        let k = layers.len();
        BatchedLinear {
            w: Param::from_data(TensorData::new(w, [k, d_in, d_out]), device),
            b: Param::from_data(TensorData::new(b, [k, 1, d_out]), device),
        }
    }

    /// Run k's layer as a solo `Linear`; `finite` is cleared if any of its parameters is not.
    fn lane(&self, k: usize, finite: &mut bool, device: &Device) -> Linear {
        let [_, d_in, d_out] = self.w.dims();
        Linear {
            weight: Param::from_data(TensorData::new(lane_floats(&self.w, k, finite), [d_in, d_out]), device),
            bias: Some(Param::from_data(
                TensorData::new(lane_floats(&self.b, k, finite), [d_out]),
                device,
            )),
        }
    }
}

/// K one-hidden-layer ReLU networks.
#[derive(Module, Debug)]
pub struct BatchedMlp {
    pub l1: BatchedLinear,
    pub l2: BatchedLinear,
}

impl BatchedMlp {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.l2.forward(relu(self.l1.forward(x)))
    }

    fn stack(nets: &[(&Linear, &Linear)], device: &Device) -> Self {
        let l1: Vec<&Linear> = nets.iter().map(|n| n.0).collect();
        let l2: Vec<&Linear> = nets.iter().map(|n| n.1).collect();
        BatchedMlp {
            l1: BatchedLinear::stack(&l1, device),
            l2: BatchedLinear::stack(&l2, device),
        }
    }

    fn lane(&self, k: usize, finite: &mut bool, device: &Device) -> (Linear, Linear) {
        (self.l1.lane(k, finite, device), self.l2.lane(k, finite, device))
    }
}

/// K linear softmax policies: θ [K, n_actions, feature_dim].
#[derive(Module, Debug)]
pub struct BatchedLinearPolicy {
    pub theta: Param<Tensor<3>>,
    pub obs_dim: usize,
    pub bias: bool,
}

/// K Fourier values sharing one basis: w [K, feature_dim, 1].
#[derive(Module, Debug)]
pub struct BatchedFourierValue {
    pub w: Param<Tensor<3>>,
    #[module(skip)]
    pub basis: FourierBasis,
}

#[derive(Module, Debug)]
pub enum BatchedPolicy {
    Mlp(BatchedMlp),
    Linear(BatchedLinearPolicy),
}

#[derive(Module, Debug)]
pub enum BatchedValue {
    Mlp(BatchedMlp),
    Fourier(BatchedFourierValue),
}

impl BatchedPolicy {
    /// Stack K solo policies of one spec (run order = slice order).
    pub fn stack(policies: &[AnyPolicy], device: &Device) -> Self {
        match &policies[0] {
            AnyPolicy::Mlp(_) => {
                let nets: Vec<(&Linear, &Linear)> = policies
                    .iter()
                    .map(|p| match p {
                        AnyPolicy::Mlp(m) => (&m.l1, &m.l2),
                        AnyPolicy::Linear(_) => panic!("one batch holds one parameterisation"),
                    })
                    .collect();
                BatchedPolicy::Mlp(BatchedMlp::stack(&nets, device))
            }
            AnyPolicy::Linear(first) => {
                let [a, d] = first.theta.dims();
                let theta: Vec<f32> = policies
                    .iter()
                    .flat_map(|p| match p {
                        AnyPolicy::Linear(l) => floats(l.theta.val()),
                        AnyPolicy::Mlp(_) => panic!("one batch holds one parameterisation"),
                    })
                    .collect();
                BatchedPolicy::Linear(BatchedLinearPolicy {
                    theta: Param::from_data(TensorData::new(theta, [policies.len(), a, d]), device),
                    obs_dim: first.obs_dim,
                    bias: first.bias,
                })
            }
        }
    }

    pub fn runs(&self) -> usize {
        match self {
            BatchedPolicy::Mlp(m) => m.l1.w.dims()[0],
            BatchedPolicy::Linear(l) => l.theta.dims()[0],
        }
    }

    /// Append the features of one raw observation to `out` (the solo policy's features).
    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        if let BatchedPolicy::Linear(l) = self {
            if l.bias {
                out.push(1.0);
            }
        }
        out.extend_from_slice(obs);
    }

    pub fn feature_dim(&self) -> usize {
        match self {
            BatchedPolicy::Mlp(m) => m.l1.w.dims()[1],
            BatchedPolicy::Linear(l) => l.theta.dims()[2],
        }
    }

    /// Action preferences: [K, B, feature_dim] → [K, B, n_actions].
    pub fn logits(&self, phi: Tensor<3>) -> Tensor<3> {
        match self {
            BatchedPolicy::Mlp(m) => m.forward(phi),
            BatchedPolicy::Linear(l) => phi.matmul(l.theta.val().transpose()),
        }
    }

    /// Every run's θ on the host (run order), to act from until the next update: one copy per
    /// parameter tensor for the whole batch.
    pub fn to_host(&self) -> Vec<HostPolicy> {
        match self {
            BatchedPolicy::Mlp(m) => {
                let [k, d_in, hidden] = m.l1.w.dims();
                let n_actions = m.l2.w.dims()[2];
                let (w1, b1) = (floats(m.l1.w.val()), floats(m.l1.b.val()));
                let (w2, b2) = (floats(m.l2.w.val()), floats(m.l2.b.val()));
                (0..k)
                    .map(|r| HostPolicy::Mlp {
                        w1: w1[r * d_in * hidden..(r + 1) * d_in * hidden].to_vec(),
                        b1: b1[r * hidden..(r + 1) * hidden].to_vec(),
                        w2: w2[r * hidden * n_actions..(r + 1) * hidden * n_actions].to_vec(),
                        b2: b2[r * n_actions..(r + 1) * n_actions].to_vec(),
                        d_in,
                        hidden,
                        n_actions,
                    })
                    .collect()
            }
            BatchedPolicy::Linear(l) => {
                let [k, n_actions, d] = l.theta.dims();
                let theta = floats(l.theta.val());
                (0..k)
                    .map(|r| HostPolicy::Linear {
                        theta: theta[r * n_actions * d..(r + 1) * n_actions * d].to_vec(),
                        n_actions,
                        d,
                    })
                    .collect()
            }
        }
    }

    /// Run k's policy as a solo module, and whether all its parameters are finite.
    pub fn lane(&self, k: usize, device: &Device) -> (AnyPolicy, bool) {
        let mut finite = true;
        let policy = match self {
            BatchedPolicy::Mlp(m) => {
                let (l1, l2) = m.lane(k, &mut finite, device);
                let obs_dim = l1.weight.dims()[0];
                AnyPolicy::Mlp(PolicyMlp { l1, l2, obs_dim })
            }
            BatchedPolicy::Linear(l) => {
                let [_, a, _] = l.theta.dims();
                let theta = lane_floats(&l.theta, k, &mut finite);
                AnyPolicy::Linear(LinearSoftmaxPolicy::from_theta(theta, a, l.obs_dim, l.bias, device))
            }
        };
        (policy, finite)
    }
}

impl BatchedValue {
    pub fn stack(values: &[AnyValue], device: &Device) -> Self {
        match &values[0] {
            AnyValue::Mlp(_) => {
                let nets: Vec<(&Linear, &Linear)> = values
                    .iter()
                    .map(|v| match v {
                        AnyValue::Mlp(m) => (&m.l1, &m.l2),
                        AnyValue::Fourier(_) => panic!("one batch holds one parameterisation"),
                    })
                    .collect();
                BatchedValue::Mlp(BatchedMlp::stack(&nets, device))
            }
            AnyValue::Fourier(first) => {
                let d = first.basis.dim();
                let w: Vec<f32> = values
                    .iter()
                    .flat_map(|v| match v {
                        AnyValue::Fourier(f) => floats(f.w.val()),
                        AnyValue::Mlp(_) => panic!("one batch holds one parameterisation"),
                    })
                    .collect();
                BatchedValue::Fourier(BatchedFourierValue {
                    w: Param::from_data(TensorData::new(w, [values.len(), d, 1]), device),
                    basis: first.basis.clone(),
                })
            }
        }
    }

    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self {
            BatchedValue::Mlp(_) => out.extend_from_slice(obs),
            BatchedValue::Fourier(f) => f.basis.features(obs, out),
        }
    }

    pub fn feature_dim(&self) -> usize {
        match self {
            BatchedValue::Mlp(m) => m.l1.w.dims()[1],
            BatchedValue::Fourier(f) => f.basis.dim(),
        }
    }

    /// v̂: [K, B, feature_dim] → [K, B, 1].
    pub fn value(&self, phi: Tensor<3>) -> Tensor<3> {
        match self {
            BatchedValue::Mlp(m) => m.forward(phi),
            BatchedValue::Fourier(f) => phi.matmul(f.w.val()),
        }
    }

    /// Run k's value as a solo module, and whether all its parameters are finite.
    pub fn lane(&self, k: usize, device: &Device) -> (AnyValue, bool) {
        let mut finite = true;
        let value = match self {
            BatchedValue::Mlp(m) => {
                let (l1, l2) = m.lane(k, &mut finite, device);
                let obs_dim = l1.weight.dims()[0];
                AnyValue::Mlp(ValueMlp { l1, l2, obs_dim })
            }
            BatchedValue::Fourier(f) => {
                let w = lane_floats(&f.w, k, &mut finite);
                AnyValue::Fourier(FourierValue::from_w(w, f.basis.clone(), device))
            }
        };
        (value, finite)
    }
}

/// Keep only the runs `keep` (indices into the run axis, in order) of a batched module.
pub fn retain<M: Module>(module: M, keep: &[usize], device: &Device) -> M {
    let plain = device.clone().without_autodiff();
    let idx: Vec<i64> = keep.iter().map(|&k| k as i64).collect();
    let n = idx.len();
    module.map(&mut Select {
        idx: Tensor::from_data(TensorData::new(idx, [n]), &plain),
    })
}

struct Select {
    idx: Tensor<1, Int>,
}

impl ModuleMapper for Select {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let autodiff = tensor.is_autodiff();
        let kept = tensor.inner().select(0, self.idx.clone());
        let kept = if autodiff { kept.autodiff().require_grad() } else { kept };
        Param::from_mapped_value(id, kept, mapper)
    }
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    super::host(t)
}

/// Run k's slice of a batched parameter, on the host (only that slice is copied).
fn lane_floats(p: &Param<Tensor<3>>, k: usize, finite: &mut bool) -> Vec<f32> {
    let v = floats(p.val().slice([k..k + 1]));
    *finite &= v.iter().all(|x| x.is_finite());
    v
}
