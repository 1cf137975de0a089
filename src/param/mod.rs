//! Parameterisations: differentiable policies π(a|s, θ) and state values v̂(s, w), all Burn modules.
//!
//! A parameterisation knows nothing of environments: it sees observations as rows of f32 and is
//! told their dimension (and, for the Fourier basis, their bounds) by its spec. Each module first
//! maps a raw observation to its input features on the host (the identity for MLPs; no gradient
//! flows through features), then applies its trainable part as Burn tensor ops.

mod activation;
mod batched;
mod fourier;
mod hidden;
mod host;
mod init;
mod linear;
mod mlp;
mod ndarray_glue;
mod no_value;
mod product;
mod spec;

pub use crate::kernels::finite::all_finite;
pub use crate::kernels::tanh::{biased_tanh_once, host_tanh, host_tanh_into, libm_tanh, tanh_and_slope, tanh_into};
pub use activation::{tanh_once, Activation};
pub use batched::{retain, BatchedPolicy, BatchedValue};
pub use fourier::{FourierBasis, FourierKind, FourierValue};
pub use hidden::{serialize_written, Hidden};
pub use host::{
    exp_below_max, softmax, softmax_exps, softmax_of_exps, HostLayer, HostMlp, HostPolicy, HostValue, FEW_ACTIONS,
};
pub use init::{orthogonal, xavier_uniform, Init};
pub use linear::LinearPolicy;
pub use mlp::{Head, Mlp, MlpSpec};
pub(crate) use ndarray_glue::seeded;
pub use ndarray_glue::{read_floats, Floats, ReadFloats};
pub use no_value::NoValue;
pub use product::ProductOrder;
pub use spec::{AnyPolicy, AnyValue, Distribution, LogStd, ModelSpec, PolicySpec, ValueSpec, LN_SIGMA_OUTPUT};

use burn::module::{Module, Param};
use burn::prelude::*;

/// A differentiable policy: its outputs parameterise π(·|s, θ), as action preferences h(s, ·, θ)
/// for a softmax, or (μ, ln σ) for a Gaussian (the distribution is the model spec's).
pub trait Policy: Module {
    /// Dimension of the features the trainable part reads.
    fn feature_dim(&self) -> usize;
    /// Append the features of one raw observation to `out`.
    fn features(&self, obs: &[f32], out: &mut Vec<f32>);
    /// The outputs for a batch of feature rows: [B, feature_dim] → [B, n_actions] preferences
    /// h(s, ·, θ), or [B, 2] (μ, ln σ).
    fn outputs(&self, phi: Tensor<2>) -> Tensor<2>;
    /// θ copied to the host, to act from until the next update.
    fn to_host(&self) -> HostPolicy;
}

/// A differentiable state-value estimate v̂(s, w).
pub trait Value: Module {
    fn feature_dim(&self) -> usize;
    fn features(&self, obs: &[f32], out: &mut Vec<f32>);
    /// v̂ for a batch of feature rows: [B, feature_dim] → [B, 1].
    fn value(&self, phi: Tensor<2>) -> Tensor<2>;
}

/// A host matrix of `rows` feature rows as a [rows, cols] tensor.
pub fn rows_tensor(data: &[f32], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    debug_assert_eq!(data.len(), rows * cols);
    Tensor::from_data(TensorData::new(data.to_vec(), [rows, cols]), device)
}

/// A host array of K runs × `rows` feature rows as a [K, rows, cols] tensor.
pub fn runs_tensor(data: &[f32], runs: usize, rows: usize, cols: usize, device: &Device) -> Tensor<3> {
    debug_assert_eq!(data.len(), runs * rows * cols);
    Tensor::from_data(TensorData::new(data.to_vec(), [runs, rows, cols]), device)
}

/// Every float of a tensor, copied to the host.
pub fn host<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_into_vec::<f32>().expect("pgrad's tensors are f32")
}

/// Every float of a tensor that shares its array (a parameter's value, a slice of one), copied
/// to the host: on burn-ndarray straight from its array where that is a standard layout, one
/// plain copy. Elsewhere burn-ndarray would copy a shared array out element by element through
/// a dynamic-rank iterator (~30 ns a float); ×1 first makes an array of its own (the same bits),
/// which leaves by a plain copy.
pub fn host_shared<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    read_floats(t).into_vec()
}

/// Every float of a parameter, copied to the host.
pub fn host_param<const D: usize>(p: &Param<Tensor<D>>) -> Vec<f32> {
    host_shared(p.val())
}

#[cfg(test)]
mod tests;
