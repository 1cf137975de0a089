//! The linear Fourier value v̂(s, w) = wᵀφ(s), with the uncoupled basis of the study:
//! φ(s) = [1, cos(1πx̃₁) … cos(Mπx̃₁), …, cos(1πx̃ₙ) … cos(Mπx̃ₙ)],
//! x̃ᵢ = clamp((xᵢ − minᵢ) / (maxᵢ − minᵢ), 0, 1).
//!
//! The study prints the scaling as (x − min)/(min − max), which is −x̃: combined with the clamp it
//! sends every input to 0 and every feature to 1, a constant baseline. pgrad divides by max − min.

use super::Value;
use burn::module::{Module, Param};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

/// The feature map; it travels with the module (and in the checkpoint's spec) so that a
/// checkpoint alone can be evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FourierBasis {
    /// The study's M: frequencies 1..=M per input.
    pub order: usize,
    pub lower: Vec<f32>,
    pub upper: Vec<f32>,
}

impl FourierBasis {
    pub fn dim(&self) -> usize {
        1 + self.order * self.lower.len()
    }

    /// x̃ = clamp((x − min) / (max − min), 0, 1), in f64.
    pub fn scale<'a>(&'a self, obs: &'a [f32]) -> impl Iterator<Item = f64> + 'a {
        obs.iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(&x, (&lo, &hi))| {
                ((x as f64 - lo as f64) / (hi as f64 - lo as f64)).clamp(0.0, 1.0)
            })
    }

    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        debug_assert_eq!(obs.len(), self.lower.len());
        out.push(1.0);
        for z in self.scale(obs) {
            for k in 1..=self.order {
                out.push((k as f64 * std::f64::consts::PI * z).cos() as f32);
            }
        }
    }
}

#[derive(Module, Debug)]
pub struct FourierValue {
    /// w: [feature_dim, 1].
    pub w: Param<Tensor<2>>,
    #[module(skip)]
    pub basis: FourierBasis,
}

impl FourierValue {
    /// w = 0.
    pub fn zeros(basis: FourierBasis, device: &Device) -> Self {
        let d = basis.dim();
        FourierValue {
            w: Param::from_data(TensorData::new(vec![0.0f32; d], [d, 1]), device),
            basis,
        }
    }

    pub fn from_w(w: Vec<f32>, basis: FourierBasis, device: &Device) -> Self {
        let d = basis.dim();
        FourierValue {
            w: Param::from_data(TensorData::new(w, [d, 1]), device),
            basis,
        }
    }
}

impl Value for FourierValue {
    fn feature_dim(&self) -> usize {
        self.basis.dim()
    }
    fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        self.basis.features(obs, out);
    }
    fn value(&self, phi: Tensor<2>) -> Tensor<2> {
        phi.matmul(self.w.val())
    }
}
