//! Multi-layer perceptrons: the study's one-hidden-layer ReLU policy and value, and any stack of
//! dense layers with one activation between them.
//!
//! This file is the one description of a network: its shape ([`MlpSpec`]), how each layer starts
//! ([`Init`]), and its activation. The batched and host forms (`batched.rs`, `host.rs`) walk the
//! same layer list and call the same [`Activation`], so a new option is written here once.

use super::init::{orthogonal, torch_uniform};
use super::ndarray_glue::is_ndarray;
use super::{host_param, xavier_uniform, Activation, Hidden, HostMlp, HostPolicy, Init, Policy, Value};
use burn::module::{Content, Devices, Module, ModuleDisplay, ModuleDisplayDefault, ModuleMapper, ModuleVisitor, Param};
use burn::nn::Linear;
use burn::prelude::*;
use rand::rngs::StdRng;
use serde::{Deserialize, Serialize};

/// A network's shape and start, as saved in the model spec.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlpSpec {
    pub hidden: Hidden,
    /// Xavier-uniform weights and zero biases unless told otherwise (left out of the file then).
    #[serde(default, skip_serializing_if = "Init::is_xavier")]
    pub init: Init,
    /// ReLU unless told otherwise (left out of the file then).
    #[serde(default, skip_serializing_if = "Activation::is_relu")]
    pub activation: Activation,
}

impl MlpSpec {
    /// One hidden ReLU layer: the study's networks.
    pub fn one_layer(hidden: usize, init: Init) -> Self {
        MlpSpec {
            hidden: Hidden::one(hidden),
            init,
            activation: Activation::Relu,
        }
    }

    /// (d_in, d_out) of every dense layer, input first.
    pub fn layer_dims(&self, d_in: usize, d_out: usize) -> Vec<(usize, usize)> {
        let widths: Vec<usize> = std::iter::once(d_in)
            .chain(self.hidden.0.iter().copied())
            .chain(std::iter::once(d_out))
            .collect();
        widths.windows(2).map(|w| (w[0], w[1])).collect()
    }

    /// The network drawn from `rng` as `init` says (layer by layer, input first: weights
    /// row-major, then the bias), or all zeros without an RNG (a shell to load a checkpoint into).
    /// `head` says whose output layer it is (the orthogonal init's gain).
    pub fn build(&self, d_in: usize, d_out: usize, head: Head, mut rng: Option<&mut StdRng>, device: &Device) -> Mlp {
        let dims = self.layer_dims(d_in, d_out);
        let last = dims.len() - 1;
        let layers = dims
            .into_iter()
            .enumerate()
            .map(|(l, (n_in, n_out))| {
                let (w, b) = match (rng.as_deref_mut(), self.init) {
                    (Some(rng), Init::Xavier) => (xavier_uniform(rng, n_in, n_out), vec![0.0; n_out]),
                    (Some(rng), Init::Torch) => {
                        let w = torch_uniform(rng, n_in, n_in * n_out);
                        (w, torch_uniform(rng, n_in, n_out))
                    }
                    (Some(rng), Init::Orthogonal) => {
                        let gain = if l == last {
                            head.gain()
                        } else {
                            std::f64::consts::SQRT_2
                        };
                        (orthogonal(rng, n_in, n_out, gain), vec![0.0; n_out])
                    }
                    (None, _) => (vec![0.0; n_in * n_out], vec![0.0; n_out]),
                };
                dense(w, b, n_in, n_out, device)
            })
            .collect();
        Mlp {
            layers,
            activation: self.activation,
        }
    }
}

/// Whose output layer a network's last layer is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Head {
    Policy,
    Value,
}

impl Head {
    /// The orthogonal init's gain of the output layer: Stable-Baselines3's 0.01 for a policy (its
    /// first actions nearly uniform), 1 for a value.
    pub fn gain(self) -> f64 {
        match self {
            Head::Policy => 0.01,
            Head::Value => 1.0,
        }
    }
}

/// A `Linear` layer with the given weights ([d_in, d_out], row-major) and bias.
pub(crate) fn dense(weights: Vec<f32>, bias: Vec<f32>, d_in: usize, d_out: usize, device: &Device) -> Linear {
    Linear {
        weight: Param::from_data(TensorData::new(weights, [d_in, d_out]), device),
        bias: Some(Param::from_data(TensorData::new(bias, [d_out]), device)),
    }
}

/// `layer.forward(x)`, or the same through [`ones_product_bias`] where that pays.
fn dense_forward(layer: &Linear, x: Tensor<2>) -> Tensor<2> {
    match &layer.bias {
        Some(b) if bias_by_product(x.dims()[0], b) => {
            let d_out = b.dims()[0];
            ones_product_bias(x.matmul(layer.weight.val()), b.val().reshape([1, d_out]))
        }
        _ => layer.forward(x),
    }
}

/// x through `layers` with `activation` after each but the last: each layer by `node` (the fused
/// node of `param/dense.rs`, told whether to take the tanh too) where it gives one, else by
/// `plain` and the activation. The one walk over layers of [`Mlp`] and the batched form.
pub(super) fn forward_layers<L, const D: usize>(
    layers: &[L],
    activation: Activation,
    x: Tensor<D>,
    stack: impl Fn(&[L], &Tensor<D>) -> Option<Tensor<D>>,
    node: impl Fn(&L, &Tensor<D>, bool) -> Option<Tensor<D>>,
    plain: impl Fn(&L, Tensor<D>) -> Tensor<D>,
) -> Tensor<D> {
    let (last, hidden) = layers.split_last().expect("a network has layers");
    let tanh = activation == Activation::Tanh;
    // A tanh network's layers as one node where that applies (`dense::forward_stack`).
    if let Some(y) = tanh.then(|| stack(layers, &x)).flatten() {
        return y;
    }
    let h = hidden.iter().fold(x, |x, l| match node(l, &x, tanh) {
        Some(h) if tanh => h,
        Some(z) => activation.tensor(z),
        None => activation.tensor(plain(l, x)),
    });
    node(last, &h, false).unwrap_or_else(|| plain(last, h))
}

/// Each layer's (W, b) with whether tanh follows it: every layer's but the last.
pub(super) fn stacked<const D: usize, const DB: usize>(
    values: &[(Tensor<D>, Tensor<DB>)],
) -> Vec<(&Tensor<D>, &Tensor<DB>, bool)> {
    let hidden = values.len().saturating_sub(1);
    values
        .iter()
        .enumerate()
        .map(|(i, (w, b))| (w, b, i < hidden))
        .collect()
}

/// Rows up to which Σ over rows of a gradient equals the product 1ᵀ·g bit for bit: matrixmultiply's
/// depth block (`S_KC` of its f32 kernels), within which each output is one chain of
/// multiply-adds in row order starting from +0, as ndarray's row-by-row `sum_axis` is (adding ×1
/// is exact, so fused or not, each step rounds g + acc once).
pub(crate) const ONES_PRODUCT_ROWS: usize = 256;

/// Rows from which the product pays: below, its fixed cost (two more products and their graph
/// nodes) is more than the sum's (measured by row count: BENCHMARKS.md, "Figures behind the
/// code").
pub(crate) const ONES_PRODUCT_MIN_ROWS: usize = 64;

/// Whether `rows` rows are few enough and many enough for a tracked bias on burn-ndarray to go
/// in by [`ones_product_bias`] ([`bias_by_product`]'s count of rows alone, which the fused layer
/// asks too).
pub(crate) fn rows_by_product(rows: usize) -> bool {
    (ONES_PRODUCT_MIN_ROWS..=ONES_PRODUCT_ROWS).contains(&rows)
}

/// Whether a bias b added to `rows` rows goes in by [`ones_product_bias`]: only where b's
/// gradient is computed, on burn-ndarray (other backends' sums and products may round
/// differently), and between [`ONES_PRODUCT_MIN_ROWS`] and [`ONES_PRODUCT_ROWS`].
/// The rows are asked first: they are free, and `val()` on every layer is not.
pub(crate) fn bias_by_product<const D: usize>(rows: usize, b: &Param<Tensor<D>>) -> bool {
    rows_by_product(rows) && {
        let b = b.val();
        b.is_tracked() && is_ndarray(&b.device())
    }
}

/// xw + b, b broadcast over the rows (of each lane), entered as the product 1·b. Burn's backward
/// of a broadcast sums the gradient over rows with ndarray's `sum_axis` on dynamic-rank views, a
/// tenth of PPO's update (`BENCHMARKS.md`); as a product, b's gradient is the product 1ᵀ·g, the
/// same sums ([`ONES_PRODUCT_ROWS`]). The forward is the same bits too: 1·b is b (a −0 would
/// become +0, and no bias is ever −0: each starts at +0 or a uniform draw and moves by
/// subtraction).
pub(crate) fn ones_product_bias<const D: usize>(xw: Tensor<D>, b: Tensor<D>) -> Tensor<D> {
    let mut shape = b.dims();
    shape[D - 2] = xw.dims()[D - 2];
    shape[D - 1] = 1;
    let ones = Tensor::ones(shape, &b.device());
    xw + ones.matmul(b)
}

/// obs → Linear → activation → … → Linear. As a policy its outputs are the action preferences
/// (softmax applied by the learner) or (μ, ln σ); as a value, v̂.
///
/// Its layers are saved as `l1`, `l2`, …, the names of the two-layer networks before deeper ones,
/// so every checkpoint written since reads unchanged: hence the hand-written [`Module`].
#[derive(Clone, Debug)]
pub struct Mlp {
    pub layers: Vec<Linear>,
    pub activation: Activation,
}

impl Mlp {
    /// Zero the output layer's weights into `output`, leaving its bias: that output is then the
    /// bias alone, whatever the input.
    pub fn zero_output_weights(&mut self, output: usize) {
        let last = self.layers.last_mut().expect("a network has layers");
        let [d_in, d_out] = last.weight.dims();
        let mut w: Vec<f32> = last.weight.val().into_data().iter::<f32>().collect();
        for row in w.chunks_mut(d_out) {
            row[output] = 0.0;
        }
        let b = last
            .bias
            .as_ref()
            .map_or(vec![0.0; d_out], |b| b.val().into_data().iter::<f32>().collect());
        *last = dense(w, b, d_in, d_out, &last.weight.device());
    }

    /// Zero the gradient of the output layer's weights into `output`, so that no optimiser moves
    /// them.
    pub fn hold_output_weights(&self, grads: &mut burn::tensor::Gradients, output: usize) {
        let weight = self.layers.last().expect("a network has layers").weight.val();
        if let Some(g) = weight.grad(grads) {
            let [_, d_out] = g.dims();
            let mask = output_mask(d_out, output, [1, d_out], &g.device());
            weight.grad_replace(grads, g * mask);
        }
    }
}

/// Ones with a zero at `output`, of `shape` (the output axis last), to multiply a gradient by.
pub(crate) fn output_mask<const D: usize>(
    d_out: usize,
    output: usize,
    shape: [usize; D],
    device: &Device,
) -> Tensor<D> {
    let mask: Vec<f32> = (0..d_out).map(|j| if j == output { 0.0 } else { 1.0 }).collect();
    Tensor::from_data(TensorData::new(mask, shape), device)
}

impl Mlp {
    pub fn d_in(&self) -> usize {
        self.layers[0].weight.dims()[0]
    }

    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        self.forward_by(x, true)
    }

    /// The forward pass, each layer (where it applies) one fused node of the graph
    /// (`param/dense.rs`) if `fused`, else the tensor operations that node stands for.
    pub(super) fn forward_by(&self, x: Tensor<2>, fused: bool) -> Tensor<2> {
        let node = |layer: &Linear, x: &Tensor<2>, tanh: bool| match &layer.bias {
            Some(b) if fused => {
                super::ndarray_glue::dense::forward(x, &layer.weight.val(), &b.val(), tanh, rows_by_product)
            }
            _ => None,
        };
        let stack = |layers: &[Linear], x: &Tensor<2>| {
            if !fused {
                return None;
            }
            let values = layers
                .iter()
                .map(|l| Some((l.weight.val(), l.bias.as_ref()?.val())))
                .collect::<Option<Vec<_>>>()?;
            super::ndarray_glue::dense::forward_stack(x, &stacked(&values), rows_by_product)
        };
        forward_layers(&self.layers, self.activation, x, stack, node, dense_forward)
    }

    /// The same function on the host.
    pub fn to_host_mlp(&self) -> HostMlp {
        let bias = |l: &Linear| {
            l.bias
                .as_ref()
                .map_or_else(|| vec![0.0; l.weight.dims()[1]], host_param)
        };
        HostMlp::of(
            self.activation,
            self.layers.iter().map(|l| (host_param(&l.weight), bias(l))),
        )
    }

    fn layer_name(i: usize) -> String {
        format!("l{}", i + 1)
    }
}

impl Policy for Mlp {
    fn feature_dim(&self) -> usize {
        self.d_in()
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        out.extend_from_slice(obs);
    }
    fn outputs(&self, phi: Tensor<2>) -> Tensor<2> {
        self.forward(phi)
    }
    fn to_host(&self) -> HostPolicy {
        HostPolicy::Mlp(self.to_host_mlp())
    }
}

impl Value for Mlp {
    fn feature_dim(&self) -> usize {
        self.d_in()
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        out.extend_from_slice(obs);
    }
    fn value(&self, phi: Tensor<2>) -> Tensor<2> {
        self.forward(phi)
    }
}

impl Module for Mlp {
    fn collect_devices(&self, devices: Devices) -> Devices {
        self.layers.iter().fold(devices, |d, l| l.collect_devices(d))
    }
    fn fork(self, device: &Device) -> Self {
        self.each(|l| l.fork(device))
    }
    fn to_device(self, device: &Device) -> Self {
        self.each(|l| l.to_device(device))
    }
    fn train(self) -> Self {
        self.each(Module::train)
    }
    fn valid(&self) -> Self {
        Mlp {
            layers: self.layers.iter().map(Module::valid).collect(),
            activation: self.activation,
        }
    }
    fn materialize(self) -> Self {
        self.each(Module::materialize)
    }
    fn visit<V: ModuleVisitor>(&self, visitor: &mut V) {
        for (i, layer) in self.layers.iter().enumerate() {
            let name = Self::layer_name(i);
            visitor.enter_module(&name, "Struct:Mlp");
            layer.visit(visitor);
            visitor.exit_module(&name, "Struct:Mlp");
        }
    }
    fn map<M: ModuleMapper>(self, mapper: &mut M) -> Self {
        let mut i = 0;
        self.each(|layer| {
            let name = Self::layer_name(i);
            i += 1;
            mapper.enter_module(&name, "Struct:Mlp");
            let layer = layer.map(mapper);
            mapper.exit_module(&name, "Struct:Mlp");
            layer
        })
    }
}

impl Mlp {
    fn each(self, f: impl FnMut(Linear) -> Linear) -> Self {
        Mlp {
            layers: self.layers.into_iter().map(f).collect(),
            activation: self.activation,
        }
    }
}

impl ModuleDisplayDefault for Mlp {
    fn content(&self, content: Content) -> Option<Content> {
        content
            .set_top_level_type("Mlp")
            .add("layers", &self.layers)
            .add_debug_attribute("activation", &self.activation)
            .optional()
    }
    fn num_params(&self) -> usize {
        Module::num_params(self)
    }
}

impl ModuleDisplay for Mlp {}
