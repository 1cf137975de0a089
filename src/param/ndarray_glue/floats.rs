//! A tensor's floats handed over in place: burn-ndarray's own array where the tensor is one.

use crate::param::host;
use burn::prelude::*;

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
