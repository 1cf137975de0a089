//! K runs' parameterisations as one set of tensors: every parameter gets a leading run axis
//! `[K, …]`, and every product is a batch of K independent matrix products.
//!
//! Nothing reduces across the run axis, so run k's outputs and gradients are computed by the same
//! per-matrix kernels, with the same shapes, as the run alone: stacking K solo modules and
//! training them together changes no bit of any run (tested in `train::tests`). Runs join by
//! [`BatchedPolicy::stack`] (their initial weights were drawn on the host from their own seeds) and
//! leave by [`retain`]; [`BatchedPolicy::lane_host`] and [`BatchedPolicy::to_host`] copy one run or
//! every run back out, as host parameters.

use super::{read_floats, Activation, AnyPolicy, AnyValue, FourierBasis, HostMlp, HostPolicy, HostValue, Mlp, NoValue};
use burn::module::{Module, ModuleMapper, Param};
use burn::nn::Linear;
use burn::prelude::*;

/// K dense layers: x [K, B, in] → x·W + b with W [K, in, out] and b [K, 1, out].
#[derive(Module, Debug)]
pub struct BatchedLinear {
    pub w: Param<Tensor<3>>,
    pub b: Param<Tensor<3>>,
}

impl BatchedLinear {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        let xw = x.matmul(self.w.val());
        if super::mlp::bias_by_product(xw.dims()[1], &self.b) {
            super::mlp::ones_product_bias(xw, self.b.val())
        } else {
            xw + self.b.val()
        }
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
}

/// K networks of one shape: each layer a [`BatchedLinear`], the activation between them.
#[derive(Module, Debug)]
pub struct BatchedMlp {
    pub layers: Vec<BatchedLinear>,
    #[module(skip)]
    pub activation: Activation,
}

impl BatchedMlp {
    fn forward(&self, x: Tensor<3>) -> Tensor<3> {
        self.forward_by(x, true)
    }

    /// The forward pass, each layer one fused node of the graph (`param/dense.rs`) where that
    /// applies if `fused`, else the tensor operations that node stands for.
    pub(super) fn forward_by(&self, x: Tensor<3>, fused: bool) -> Tensor<3> {
        let node = |l: &BatchedLinear, x: &Tensor<3>, tanh: bool| {
            fused
                .then(|| {
                    super::ndarray_glue::dense::forward(x, &l.w.val(), &l.b.val(), tanh, super::mlp::rows_by_product)
                })
                .flatten()
        };
        let stack = |layers: &[BatchedLinear], x: &Tensor<3>| {
            if !fused {
                return None;
            }
            let values: Vec<_> = layers.iter().map(|l| (l.w.val(), l.b.val())).collect();
            super::ndarray_glue::dense::forward_stack(x, &super::mlp::stacked(&values), super::mlp::rows_by_product)
        };
        super::mlp::forward_layers(&self.layers, self.activation, x, stack, node, |l, x| l.forward(x))
    }

    fn d_in(&self) -> usize {
        self.layers[0].w.dims()[1]
    }

    /// The networks of the runs `lanes` on the host, each parameter tensor's floats (for the
    /// whole batch) as `floats` hands them over: only those runs' slices are copied.
    fn to_host_by(&self, lanes: &[usize], floats: &mut Floats) -> Vec<HostMlp> {
        let mut layers: Vec<Vec<(Vec<f32>, Vec<f32>)>> = vec![Vec::with_capacity(self.layers.len()); lanes.len()];
        for l in &self.layers {
            let (w, b) = (runs_of(&l.w, lanes, floats), runs_of(&l.b, lanes, floats));
            for (run, wb) in layers.iter_mut().zip(w.into_iter().zip(b)) {
                run.push(wb);
            }
        }
        layers
            .into_iter()
            .map(|run| HostMlp::of(self.activation, run.into_iter()))
            .collect()
    }

    /// Stack K networks of one shape (run order = slice order).
    pub(super) fn stack(nets: &[&Mlp], device: &Device) -> Self {
        let layers = (0..nets[0].layers.len())
            .map(|i| {
                let layer: Vec<&Linear> = nets.iter().map(|n| &n.layers[i]).collect();
                BatchedLinear::stack(&layer, device)
            })
            .collect();
        BatchedMlp {
            layers,
            activation: nets[0].activation,
        }
    }
}

/// K linear softmax policies: θ [K, n_actions, feature_dim].
#[derive(Module, Debug)]
pub struct BatchedLinearPolicy {
    pub theta: Param<Tensor<3>>,
    pub obs_dim: usize,
    pub bias: bool,
    #[module(skip)]
    pub basis: Option<FourierBasis>,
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
    /// No lane has a value (nothing to stack: its lanes are counted by the policy).
    None(NoValue),
}

impl BatchedPolicy {
    /// Zero every lane's gradient of the output layer's weights into `output` (networks only).
    pub fn hold_output_weights(&self, grads: &mut burn::tensor::Gradients, output: usize) {
        if let BatchedPolicy::Mlp(net) = self {
            let weight = net.layers.last().expect("a network has layers").w.val();
            if let Some(g) = weight.grad(grads) {
                let d_out = g.dims()[2];
                let mask = super::mlp::output_mask(d_out, output, [1, 1, d_out], &g.device());
                weight.grad_replace(grads, g * mask);
            }
        }
    }

    /// Stack K solo policies of one spec (run order = slice order).
    pub fn stack(policies: &[AnyPolicy], device: &Device) -> Self {
        match &policies[0] {
            AnyPolicy::Mlp(_) => {
                let nets: Vec<&Mlp> = policies
                    .iter()
                    .map(|p| match p {
                        AnyPolicy::Mlp(m) => m,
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
                    basis: first.basis.clone(),
                })
            }
        }
    }

    pub fn runs(&self) -> usize {
        match self {
            BatchedPolicy::Mlp(m) => m.layers[0].w.dims()[0],
            BatchedPolicy::Linear(l) => l.theta.dims()[0],
        }
    }

    /// Append the features of one raw observation to `out` (the solo policy's features).
    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self {
            BatchedPolicy::Linear(l) => super::linear::linear_features(obs, l.bias, l.basis.as_ref(), out),
            BatchedPolicy::Mlp(_) => out.extend_from_slice(obs),
        }
    }

    pub fn feature_dim(&self) -> usize {
        match self {
            BatchedPolicy::Mlp(m) => m.d_in(),
            BatchedPolicy::Linear(l) => l.theta.dims()[2],
        }
    }

    /// Action preferences: [K, B, feature_dim] → [K, B, n_actions].
    pub fn outputs(&self, phi: Tensor<3>) -> Tensor<3> {
        match self {
            BatchedPolicy::Mlp(m) => m.forward(phi),
            BatchedPolicy::Linear(l) => phi.matmul(l.theta.val().transpose()),
        }
    }

    /// Run k's θ on the host (only its slices are copied).
    pub fn lane_host(&self, k: usize) -> HostPolicy {
        self.to_host_by(&[k], &mut in_place).remove(0)
    }

    /// Every run's θ on the host (run order), to act from until the next update.
    pub fn to_host(&self) -> Vec<HostPolicy> {
        let lanes: Vec<usize> = (0..self.runs()).collect();
        self.to_host_by(&lanes, &mut in_place)
    }

    /// The policies of the runs `lanes` on the host, made of the floats that `floats` hands over
    /// for each parameter tensor of the batch (its values, or an optimiser's moments of it).
    pub fn to_host_by(&self, lanes: &[usize], floats: &mut Floats) -> Vec<HostPolicy> {
        match self {
            BatchedPolicy::Mlp(m) => m.to_host_by(lanes, floats).into_iter().map(HostPolicy::Mlp).collect(),
            BatchedPolicy::Linear(l) => {
                let [_, n_actions, d] = l.theta.dims();
                runs_of(&l.theta, lanes, floats)
                    .into_iter()
                    .map(|theta| HostPolicy::Linear {
                        theta,
                        n_actions,
                        d,
                        obs_dim: l.obs_dim,
                        bias: l.bias,
                        basis: l.basis.clone(),
                    })
                    .collect()
            }
        }
    }
}

impl BatchedValue {
    pub fn stack(values: &[AnyValue], device: &Device) -> Self {
        match &values[0] {
            AnyValue::Mlp(_) => {
                let nets: Vec<&Mlp> = values
                    .iter()
                    .map(|v| match v {
                        AnyValue::Mlp(m) => m,
                        _ => panic!("one batch holds one parameterisation"),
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
                        _ => panic!("one batch holds one parameterisation"),
                    })
                    .collect();
                BatchedValue::Fourier(BatchedFourierValue {
                    w: Param::from_data(TensorData::new(w, [values.len(), d, 1]), device),
                    basis: first.basis.clone(),
                })
            }
            AnyValue::None(none) => BatchedValue::None(*none),
        }
    }

    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        match self {
            BatchedValue::Mlp(_) => out.extend_from_slice(obs),
            BatchedValue::Fourier(f) => f.basis.features(obs, out),
            BatchedValue::None(_) => {}
        }
    }

    pub fn feature_dim(&self) -> usize {
        match self {
            BatchedValue::Mlp(m) => m.d_in(),
            BatchedValue::Fourier(f) => f.basis.dim(),
            BatchedValue::None(_) => 0,
        }
    }

    /// v̂: [K, B, feature_dim] → [K, B, 1].
    pub fn value(&self, phi: Tensor<3>) -> Tensor<3> {
        match self {
            BatchedValue::Mlp(m) => m.forward(phi),
            BatchedValue::Fourier(f) => phi.matmul(f.w.val()),
            // Never asked for: a learner without a value reads no v̂.
            BatchedValue::None(_) => {
                let [k, b, _] = phi.dims();
                Tensor::zeros([k, b, 1], &phi.device())
            }
        }
    }

    /// Run k's w on the host (only its slices are copied).
    pub fn lane_host(&self, k: usize) -> HostValue {
        self.to_host_by(&[k], &mut in_place).remove(0)
    }

    /// The values of the runs `lanes` on the host, made of the floats that `floats` hands over
    /// for each parameter tensor of the batch.
    pub fn to_host_by(&self, lanes: &[usize], floats: &mut Floats) -> Vec<HostValue> {
        match self {
            BatchedValue::None(none) => vec![HostValue::None(*none); lanes.len()],
            BatchedValue::Mlp(m) => m.to_host_by(lanes, floats).into_iter().map(HostValue::Mlp).collect(),
            BatchedValue::Fourier(f) => runs_of(&f.w, lanes, floats)
                .into_iter()
                .map(|w| HostValue::Fourier {
                    w,
                    basis: f.basis.clone(),
                })
                .collect(),
        }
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

/// Hands `read` the floats of one batched parameter tensor, for the whole batch, row-major in its
/// shape, without a copy where they can be read in place.
pub type Floats<'a> = dyn FnMut(&Param<Tensor<3>>, &mut dyn FnMut(&[f32])) + 'a;

/// A parameter's own values, read in place where burn-ndarray holds them (`Floats`).
fn in_place(p: &Param<Tensor<3>>, read: &mut dyn FnMut(&[f32])) {
    read(&read_floats(p.val()))
}

/// The slices of the runs `lanes` of a batched parameter's floats, copied.
fn runs_of(p: &Param<Tensor<3>>, lanes: &[usize], floats: &mut Floats) -> Vec<Vec<f32>> {
    let runs = p.dims()[0];
    let mut out = Vec::with_capacity(lanes.len());
    floats(p, &mut |all| {
        let per = all.len() / runs;
        out.extend(lanes.iter().map(|&r| all[r * per..(r + 1) * per].to_vec()));
    });
    out
}

fn floats<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    super::host_shared(t)
}
