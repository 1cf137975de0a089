//! The linear Fourier value v̂(s, w) = wᵀφ(s), with the uncoupled basis of the study:
//! φ(s) = [1, cos(1πx̃₁) … cos(Mπx̃₁), …, cos(1πx̃ₙ) … cos(Mπx̃ₙ)],
//! x̃ᵢ = clamp((xᵢ − minᵢ) / (maxᵢ − minᵢ), 0, 1).
//!
//! The study prints the scaling as (x − min)/(min − max), which is −x̃: combined with the clamp it
//! sends every input to 0 and every feature to 1, a constant baseline. pgrad divides by max − min.
//!
//! The coupled basis of Konidaris, Osentoski & Thomas (2011) uses every integer vector
//! c ∈ {0..M}ⁿ: φ_c(s) = cos(π c·x̃). Its per-feature step size α/‖c‖ (α for c = 0) is built into
//! the features: φ_c is scaled by 1/√‖c‖, so that plain SGD on w moves the effective weight of φ_c
//! by exactly α δ φ_c / ‖c‖ while the one optimiser path stays unchanged.

use super::Value;
use burn::module::{Module, Param};
use burn::prelude::*;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum FourierKind {
    /// [1, cos(kπx̃ᵢ) for k = 1..M, each input i]: 1 + M·n features (the study's).
    #[default]
    Uncoupled,
    /// cos(π c·x̃) for every c ∈ {0..M}ⁿ, with step size α/‖c‖: (M + 1)ⁿ features.
    Coupled,
}

/// The feature map; it travels with the module (and in the checkpoint's spec) so that a
/// checkpoint alone can be evaluated.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FourierBasis {
    /// The study's M: frequencies 1..=M per input.
    pub order: usize,
    /// Bounds of the basis inputs (after `angle_pairs`).
    pub lower: Vec<f32>,
    pub upper: Vec<f32>,
    #[serde(default)]
    pub coupling: FourierKind,
    /// Input transform: each `[i, j]` replaces the observation entries (cos a, sin a) at i and j by
    /// the angle a = atan2(sin, cos), placed where the cosine was. Empty: the observation itself.
    #[serde(default)]
    pub angle_pairs: Vec<[usize; 2]>,
}

impl FourierBasis {
    pub fn uncoupled(order: usize, lower: Vec<f32>, upper: Vec<f32>) -> Self {
        FourierBasis {
            order,
            lower,
            upper,
            coupling: FourierKind::Uncoupled,
            angle_pairs: Vec::new(),
        }
    }

    /// Number of basis inputs n.
    pub fn inputs(&self) -> usize {
        self.lower.len()
    }

    pub fn dim(&self) -> usize {
        match self.coupling {
            FourierKind::Uncoupled => 1 + self.order * self.inputs(),
            FourierKind::Coupled => (self.order + 1).saturating_pow(self.inputs() as u32),
        }
    }

    /// The basis inputs of an observation: the observation with `angle_pairs` applied.
    fn input(&self, obs: &[f32]) -> Vec<f64> {
        if self.angle_pairs.is_empty() {
            return obs.iter().map(|&x| x as f64).collect();
        }
        let sines: Vec<usize> = self.angle_pairs.iter().map(|p| p[1]).collect();
        (0..obs.len())
            .filter(|i| !sines.contains(i))
            .map(|i| match self.angle_pairs.iter().find(|p| p[0] == i) {
                Some(&[c, s]) => (obs[s] as f64).atan2(obs[c] as f64),
                None => obs[i] as f64,
            })
            .collect()
    }

    /// x̃ = clamp((x − min) / (max − min), 0, 1), in f64.
    pub fn scale(&self, obs: &[f32]) -> Vec<f64> {
        self.input(obs)
            .into_iter()
            .zip(self.lower.iter().zip(&self.upper))
            .map(|(x, (&lo, &hi))| ((x - lo as f64) / (hi as f64 - lo as f64)).clamp(0.0, 1.0))
            .collect()
    }

    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        let z = self.scale(obs);
        debug_assert_eq!(z.len(), self.inputs());
        let pi = std::f64::consts::PI;
        match self.coupling {
            FourierKind::Uncoupled => {
                out.push(1.0);
                for zi in z {
                    for k in 1..=self.order {
                        out.push((k as f64 * pi * zi).cos() as f32);
                    }
                }
            }
            FourierKind::Coupled => {
                // c runs over {0..M}ⁿ in lexicographic order, the last input fastest.
                let n = z.len();
                let mut c = vec![0usize; n];
                loop {
                    let dot: f64 = c.iter().zip(&z).map(|(&ci, zi)| ci as f64 * zi).sum();
                    let norm = c.iter().map(|&ci| (ci * ci) as f64).sum::<f64>().sqrt();
                    let scale = if norm == 0.0 { 1.0 } else { 1.0 / norm.sqrt() };
                    out.push(((pi * dot).cos() * scale) as f32);
                    let Some(i) = (0..n).rev().find(|&i| c[i] < self.order) else {
                        break;
                    };
                    c[i] += 1;
                    c[i + 1..].iter_mut().for_each(|x| *x = 0);
                }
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
