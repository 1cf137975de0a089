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

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FourierKind {
    /// [1, cos(kπx̃ᵢ) for k = 1..M, each input i]: 1 + M·n features (the study's).
    #[default]
    Uncoupled,
    /// cos(π c·x̃) for every c ∈ {0..M}ⁿ, with step size α/‖c‖: (M + 1)ⁿ features.
    Coupled,
}

impl crate::choices::Choices for FourierKind {
    const ALL: &'static [Self] = &[FourierKind::Uncoupled, FourierKind::Coupled];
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
    /// The study's basis: frequencies 0 … M−1 per input (its constant feature per input, no
    /// separate one), the inputs min-max scaled in f32 as its NumPy arrays were (a bound of
    /// ±f32::MAX overflows the range to infinity and scales its input to 0).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub from_zero: bool,
}

impl FourierBasis {
    pub fn uncoupled(order: usize, lower: Vec<f32>, upper: Vec<f32>) -> Self {
        FourierBasis {
            order,
            lower,
            upper,
            coupling: FourierKind::Uncoupled,
            angle_pairs: Vec::new(),
            from_zero: false,
        }
    }

    /// Number of basis inputs n: those whose bounds differ. An input with equal bounds is a
    /// constant (the short corridor's aliased observation); its cosines would be constants too,
    /// each one more copy of the constant feature, so it has none.
    pub fn inputs(&self) -> usize {
        self.lower.iter().zip(&self.upper).filter(|(lo, hi)| lo != hi).count()
    }

    pub fn dim(&self) -> usize {
        match self.coupling {
            FourierKind::Uncoupled if self.from_zero => self.order * self.inputs(),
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
            .filter(|(_, (lo, hi))| lo != hi)
            .map(|(x, (&lo, &hi))| ((x - lo as f64) / (hi as f64 - lo as f64)).clamp(0.0, 1.0))
            .collect()
    }

    pub fn features(&self, obs: &[f32], out: &mut Vec<f32>) {
        if self.from_zero {
            for (i, &x) in obs.iter().enumerate() {
                let (lo, hi) = (self.lower[i], self.upper[i]);
                if lo == hi {
                    continue;
                }
                let z = ((x - lo) / (hi - lo)).clamp(0.0, 1.0) as f64;
                out.push(1.0);
                cosines(z, self.order.saturating_sub(1), out);
            }
            return;
        }
        let z = self.scale(obs);
        debug_assert_eq!(z.len(), self.inputs());
        let pi = std::f64::consts::PI;
        match self.coupling {
            FourierKind::Uncoupled => {
                out.push(1.0);
                for zi in z {
                    cosines(zi, self.order, out);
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

/// A bound on |ĉ_k − cos(k·π·z)| for the rotation below, k ≤ 128 (with a wide margin: each
/// rotation adds a few units in the last place of 1, about 1e-15, and the rounded arguments of
/// the direct formula differ from k·π·z by at most 128·π·2⁻⁵², about 1e-13).
const ROTATION_ERROR: f64 = 1e-12;

/// cos(k·π·z) for k = 1 … `order`, each exactly as `(k as f64 * PI * z).cos() as f32` gives it,
/// appended to `out`. The cosine is the cost of a Fourier feature (~20 ns), so ĉ_k comes from
/// rotating (cos, sin)(π·z) k times (a few multiplications); when ĉ_k ± [`ROTATION_ERROR`] does
/// not round to one f32, the direct formula decides. Its f32 rounding is then the one the direct
/// formula gives, bit for bit (tested on millions of arguments).
fn cosines(z: f64, order: usize, out: &mut Vec<f32>) {
    let pi = std::f64::consts::PI;
    let (s1, c1) = (pi * z).sin_cos();
    let (mut c, mut s) = (c1, s1);
    for k in 1..=order {
        if k > 1 {
            (c, s) = (c * c1 - s * s1, s * c1 + c * s1);
        }
        out.push(match rounds_alone(c, ROTATION_ERROR) {
            Some(r) => r,
            None => (k as f64 * pi * z).cos() as f32,
        });
    }
}

/// The f32 that every number within `err` of `x` rounds to, if they all round to one.
fn rounds_alone(x: f64, err: f64) -> Option<f32> {
    let r = x as f32;
    if r == 0.0 || !r.is_finite() {
        return None;
    }
    let bits = r.to_bits();
    let (a, b) = (f32::from_bits(bits + 1) as f64, f32::from_bits(bits - 1) as f64);
    let rd = r as f64;
    // Half-way points to the neighbours: exact in f64.
    let (m1, m2) = ((rd + a) / 2.0, (rd + b) / 2.0);
    let (lo, hi) = (m1.min(m2), m1.max(m2));
    (x - err > lo && x + err < hi).then_some(r)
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

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// The rotated cosines are the direct formula's f32s, bit for bit, for every order up to
    /// the largest accepted, on random scaled inputs and on the edges of [0, 1].
    #[test]
    fn rotated_cosines_equal_the_direct_formula_bit_for_bit() {
        let pi = std::f64::consts::PI;
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let order = crate::config::MAX_FOURIER_ORDER;
        let mut zs: Vec<f64> = vec![0.0, 1.0, 0.5, 0.25, 1.0 / 3.0, 1e-9, 1.0 - 1e-9];
        zs.extend((0..100_000).map(|_| rng.random::<f64>()));
        // Scaled f32 observations, as features see them.
        zs.extend((0..100_000).map(|_| ((rng.random::<f32>() * 4.8 - 2.4) as f64 + 2.4) / 4.8));
        let mut out = Vec::new();
        for &z in &zs {
            out.clear();
            cosines(z, order, &mut out);
            for (k, got) in (1..=order).zip(&out) {
                let direct = (k as f64 * pi * z).cos() as f32;
                assert_eq!(got.to_bits(), direct.to_bits(), "k = {k}, z = {z:e}");
            }
        }
    }

    #[test]
    fn an_f32_rounding_boundary_within_the_error_is_left_to_the_direct_formula() {
        let r = 0.75f32;
        let half_way = (r as f64 + f32::from_bits(r.to_bits() + 1) as f64) / 2.0;
        assert_eq!(rounds_alone(0.75, 1e-12), Some(0.75));
        assert_eq!(rounds_alone(half_way - 1e-13, 1e-12), None);
        assert_eq!(rounds_alone(half_way - 1e-11, 1e-12), Some(0.75));
        assert_eq!(rounds_alone(0.0, 1e-12), None);
    }
}
