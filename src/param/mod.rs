//! Parameterisations: differentiable policies π(a|s, θ) and state values v̂(s, w), all Burn modules.
//!
//! A parameterisation knows nothing of environments: it sees observations as rows of f32 and is
//! told their dimension (and, for the Fourier basis, their bounds) by its spec. Each module first
//! maps a raw observation to its input features on the host (the identity for MLPs; no gradient
//! flows through features), then applies its trainable part as Burn tensor ops.

mod batched;
mod dense;
mod fourier;
mod host;
mod init;
mod linear;
mod mlp;
mod no_value;
mod product;
mod spec;

pub use crate::kernels::finite::all_finite;
pub use crate::kernels::tanh::{biased_tanh_once, host_tanh, host_tanh_into, libm_tanh, tanh_and_slope, tanh_into};
pub use batched::{retain, BatchedPolicy, BatchedValue};
pub use fourier::{FourierBasis, FourierKind, FourierValue};
pub use host::{
    exp_below_max, softmax, softmax_exps, softmax_of_exps, HostLayer, HostMlp, HostPolicy, HostValue, FEW_ACTIONS,
};
pub use init::{orthogonal, xavier_uniform, Init};
pub use linear::LinearPolicy;
pub use mlp::{serialize_written, tanh_once, Activation, Head, Hidden, Mlp, MlpSpec};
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

/// A tensor's floats to read, with no copy where they are burn-ndarray's standard-layout array
/// (a parameter's value while its module holds it too), else copied.
pub fn read_floats<const D: usize>(t: Tensor<D>) -> ReadFloats {
    match in_place(t.inner()) {
        Ok(a) => ReadFloats::Array(a),
        Err(t) => ReadFloats::Copy(host(t.mul_scalar(1.0))),
    }
}

/// The array of `t` (a tensor of the inner backend) where it is burn-ndarray's, f32 and a
/// standard layout (shared with whatever else holds it), else `t` itself.
// Device::ndarray, NdArray: deprecated in Burn 0.22, still the default backend. The tensor goes
// back by value once, beside a read of thousands of floats: no Box is worth it.
#[allow(deprecated, clippy::result_large_err)]
fn in_place<const D: usize>(t: Tensor<D>) -> Result<ndarray::ArcArray<f32, ndarray::IxDyn>, Tensor<D>> {
    use burn::backend::ndarray::NdArrayTensor;
    if t.device() != Device::ndarray() {
        return Err(t);
    }
    match t.try_into_primitive::<burn::backend::NdArray>() {
        Ok(NdArrayTensor::F32(storage)) if storage.view().is_standard_layout() => Ok(storage.into_owned()),
        Ok(other) => Err(Tensor::<D>::from_primitive::<burn::backend::NdArray>(other)),
        Err(e) => unreachable!("a tensor on the ndarray device is burn-ndarray's: {e:?}"),
    }
}

/// A parameter's floats taken to be moved in place, and put back as a tensor: on burn-ndarray
/// its own array, written where it lies when nothing else holds it (else copied first, as
/// copy-on-write does); on another backend a host copy. The same floats either way.
pub enum Floats<const D: usize> {
    InPlace(ndarray::ArcArray<f32, ndarray::IxDyn>),
    Host(Vec<f32>, [usize; D], Device),
}

impl<const D: usize> Floats<D> {
    /// The floats of `t` (a tensor of the inner backend), in row-major order.
    pub fn of(t: Tensor<D>) -> Floats<D> {
        let (dims, device) = (t.dims(), t.device());
        match in_place(t) {
            Ok(a) => Floats::InPlace(a),
            Err(t) => Floats::Host(host(t.mul_scalar(1.0)), dims, device),
        }
    }

    /// The floats alone, for reading: the array itself where it is burn-ndarray's, no copy.
    pub fn into_read(self) -> ReadFloats {
        match self {
            Floats::InPlace(a) => ReadFloats::Array(a),
            Floats::Host(v, ..) => ReadFloats::Copy(v),
        }
    }

    pub fn as_mut_slice(&mut self) -> &mut [f32] {
        match self {
            Floats::InPlace(a) => a.as_slice_mut().expect("a standard-layout array"),
            Floats::Host(v, ..) => v,
        }
    }

    /// The floats as a tensor of the inner backend again.
    #[allow(deprecated)] // NdArray: deprecated in Burn 0.22, still the default backend.
    pub fn into_tensor(self) -> Tensor<D> {
        match self {
            Floats::InPlace(a) => {
                Tensor::from_primitive::<burn::backend::NdArray>(burn::backend::ndarray::NdArrayTensor::from(a))
            }
            Floats::Host(v, dims, device) => Tensor::from_data(TensorData::new(v, dims), &device),
        }
    }
}

/// A tensor's floats to read, in row-major order, of any rank ([`Floats::into_read`]).
pub enum ReadFloats {
    Array(ndarray::ArcArray<f32, ndarray::IxDyn>),
    Copy(Vec<f32>),
}

impl ReadFloats {
    /// The floats as a vector of their own (a copy of an array, a copy as it is).
    pub fn into_vec(self) -> Vec<f32> {
        match self {
            ReadFloats::Array(a) => a.as_slice().expect("a standard-layout array").to_vec(),
            ReadFloats::Copy(v) => v,
        }
    }
}

impl std::ops::Deref for ReadFloats {
    type Target = [f32];

    fn deref(&self) -> &[f32] {
        match self {
            ReadFloats::Array(a) => a.as_slice().expect("a standard-layout array"),
            ReadFloats::Copy(v) => v,
        }
    }
}

/// Every float of a parameter, copied to the host.
pub fn host_param<const D: usize>(p: &Param<Tensor<D>>) -> Vec<f32> {
    host_shared(p.val())
}

#[cfg(test)]
mod tests;
