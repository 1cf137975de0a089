//! A network's nonlinearity, and tanh as one tracked operation with burn-ndarray's bits.

use super::ndarray_glue::is_ndarray;
use super::{host_tanh_into, tanh_and_slope, tanh_into};
use burn::prelude::*;
use burn::tensor::activation::{relu, tanh};
use serde::{Deserialize, Serialize};

/// The nonlinearity after every hidden layer (none after the output layer).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Activation {
    /// max(0, x): the study's and pgrad's networks.
    #[default]
    Relu,
    /// tanh x: Stable-Baselines3's policy and value networks.
    Tanh,
}

impl crate::choices::Choices for Activation {
    const ALL: &'static [Self] = &[Activation::Relu, Activation::Tanh];
}

impl Activation {
    pub fn is_relu(&self) -> bool {
        *self == Activation::Relu
    }

    /// Applied to a tensor of any rank (the module's and the batched form's forward pass).
    pub fn tensor<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Activation::Relu => relu(x),
            Activation::Tanh => tanh_once(x),
        }
    }

    /// Applied to a layer's pre-activations `x`, into `y` (the host form's forward pass, which
    /// keeps `y` from layer to layer). ReLU as Burn's: a NaN passes through.
    pub fn host_into(self, x: &[f32], y: &mut Vec<f32>) {
        match self {
            Activation::Relu => {
                y.clear();
                y.extend(x.iter().map(|&x| if x <= 0.0 { 0.0 } else { x }));
            }
            Activation::Tanh => {
                // Every place is written by the tanh; only a longer layer than before grows it.
                y.resize(x.len(), 0.0);
                host_tanh_into(x, y);
            }
        }
    }
}

/// tanh x whose backward reuses the forward's value. Burn's own tanh computes tanh(x) again in
/// its backward (libm's f64 tanh, the costliest operation of a tanh network's update), then
/// multiplies the gradient by 1 − y² formed as `add_scalar(neg(powi(y, 2)), 1)`. Here y and that
/// slope are formed once, by the same operations, and the result is y + (x − x̄)·slope with x̄
/// the detached x: the value is y (x − x̄ is exactly 0) and the gradient is the gradient times
/// the slope, Burn's bit for bit (tested), one tanh per element instead of two.
///
/// On burn-ndarray, y and the slope are computed on the host by [`tanh_and_slope`], which gives
/// burn-ndarray's tanh bit for bit at a fraction of libm's cost (the tensor is copied out once,
/// as a fresh array, so the copy is one `memcpy`).
pub fn tanh_once<const D: usize>(x: Tensor<D>) -> Tensor<D> {
    let device = x.device();
    if !x.is_tracked() {
        // No backward: only y, and on burn-ndarray from the host too (libm's tanh costs ~4× more).
        return if is_ndarray(&device) {
            let (y, _, dims) = host_tanh_and_slope(&x, false);
            Tensor::from_data(TensorData::new(y, dims), &device)
        } else {
            tanh(x)
        };
    }
    let (y, slope) = if is_ndarray(&device) {
        let (y, slope, dims) = host_tanh_and_slope(&x, true);
        let slope = slope.expect("the slope was asked for");
        (
            Tensor::from_data(TensorData::new(y, dims), &device),
            Tensor::from_data(TensorData::new(slope, dims), &device),
        )
    } else {
        let y = tanh(x.clone().detach());
        let slope = y.clone().powi_scalar(2).neg().add_scalar(1.0);
        (y, slope)
    };
    let zero = x.clone() - x.detach();
    y + zero * slope
}

/// burn-ndarray's tanh of `x`, and with `with_slope` its slope 1 − y², computed
/// on the host by [`tanh_and_slope`] (the tensor copied out once, as a fresh array, so the copy
/// is one `memcpy`), with `x`'s shape.
fn host_tanh_and_slope<const D: usize>(x: &Tensor<D>, with_slope: bool) -> (Vec<f32>, Option<Vec<f32>>, [usize; D]) {
    // `mul_scalar(1.0)` is exact and leaves a fresh array, whose copy out is one memcpy
    // (a shared one is copied element by element).
    let fresh = x.clone().detach().mul_scalar(1.0).into_data();
    let values = fresh.as_slice::<f32>().expect("an f32 tensor");
    let mut y = vec![0.0f32; values.len()];
    let slope = if with_slope {
        let mut slope = vec![0.0f32; values.len()];
        tanh_and_slope(values, &mut y, &mut slope);
        Some(slope)
    } else {
        tanh_into(values, &mut y);
        None
    };
    (y, slope, x.dims())
}
