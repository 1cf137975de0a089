//! A policy's parameters copied to the host, to act between updates without building tensors.
//!
//! Acting asks for π(·|s) of one state at a time while θ stays fixed until the next update.
//! Burn's cost is per op (a few µs for each of the half-dozen ops of a tiny forward pass), the
//! arithmetic well under one: so a learner copies θ out once per update and evaluates the same
//! function here. Training never reads this copy; gradients come from the Burn module.
//! A vectorised batch also keeps each run's last finite parameters as host copies, made into
//! modules only when a file needs them.

use super::mlp::dense;
use super::{Activation, AnyPolicy, AnyValue, FourierBasis, FourierValue, LinearPolicy, Mlp, NoValue};
use burn::prelude::*;

/// One dense layer: y = Wᵀx + b, W row-major [d_in, d_out] as in `burn::nn::Linear`.
#[derive(Clone, Debug)]
pub struct HostLayer {
    pub w: Vec<f32>,
    pub b: Vec<f32>,
    pub d_in: usize,
    pub d_out: usize,
}

/// Outputs per block of [`HostLayer::affine`]: 8 AVX registers of sums.
const BLOCK: usize = 64;

impl HostLayer {
    /// b + Σ_i a_i·W_i, each output summed in the order of i, one rounded product and one
    /// rounded sum at a time; with `skip_zeros`, an a_i of 0 adds nothing. Outputs go in blocks
    /// of [`BLOCK`] whose sums stay in registers over the whole of `a`, the rest one row of W at
    /// a time: the same operations on each output either way.
    #[inline(always)]
    fn affine(&self, a: &[f32], skip_zeros: bool) -> Vec<f32> {
        let mut y = self.b.clone();
        let whole = self.d_out / BLOCK * BLOCK;
        for (o, block) in y[..whole].chunks_exact_mut(BLOCK).enumerate() {
            let mut sums: [f32; BLOCK] = (&*block).try_into().expect("a whole block");
            for (i, &ai) in a.iter().enumerate() {
                if skip_zeros && ai == 0.0 {
                    continue;
                }
                let at = i * self.d_out + o * BLOCK;
                let w: &[f32; BLOCK] = self.w[at..at + BLOCK].try_into().expect("a whole block");
                for (s, &w) in sums.iter_mut().zip(w) {
                    *s += ai * w;
                }
            }
            block.copy_from_slice(&sums);
        }
        if whole < self.d_out {
            for (i, &ai) in a.iter().enumerate() {
                if skip_zeros && ai == 0.0 {
                    continue;
                }
                let row = &self.w[i * self.d_out + whole..(i + 1) * self.d_out];
                for (y, &w) in y[whole..].iter_mut().zip(row) {
                    *y += ai * w;
                }
            }
        }
        y
    }
}

/// A network as [`super::Mlp`] computes it: dense layers with the activation between them.
#[derive(Clone, Debug)]
pub struct HostMlp {
    pub layers: Vec<HostLayer>,
    pub activation: Activation,
}

impl HostMlp {
    /// The network of these (weights, bias) pairs, input layer first.
    pub fn of(activation: Activation, layers: impl Iterator<Item = (Vec<f32>, Vec<f32>)>) -> Self {
        let layers = layers
            .map(|(w, b)| HostLayer {
                d_in: w.len() / b.len(),
                d_out: b.len(),
                w,
                b,
            })
            .collect();
        HostMlp { layers, activation }
    }

    pub fn forward(&self, x: &[f32]) -> Vec<f32> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX (checked just above).
            return unsafe { self.forward_avx(x) };
        }
        self.forward_scalar(x)
    }

    /// The same loops compiled for AVX: 8 outputs per instruction instead of SSE's 4. Each
    /// output is still bias + Σ_i x_i·w_i in the order of i, one rounded product and one rounded
    /// sum at a time (no fused multiply-add), so the results are the scalar code's bit for bit.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn forward_avx(&self, x: &[f32]) -> Vec<f32> {
        self.forward_scalar(x)
    }

    #[inline(always)]
    fn forward_scalar(&self, x: &[f32]) -> Vec<f32> {
        debug_assert_eq!(x.len(), self.layers[0].d_in);
        let (first, rest) = self.layers.split_first().expect("a network has layers");
        let mut y = first.affine(x, false);
        for layer in rest {
            // An inactive unit adds nothing (ReLU's zeros, most of a hidden layer).
            y = layer.affine(&self.activation.host(&y), true);
        }
        y
    }

    fn is_finite(&self) -> bool {
        self.layers
            .iter()
            .all(|l| l.w.iter().chain(&l.b).all(|x| x.is_finite()))
    }

    fn to_module(&self, device: &Device) -> Mlp {
        Mlp {
            layers: self
                .layers
                .iter()
                .map(|l| dense(l.w.clone(), l.b.clone(), l.d_in, l.d_out, device))
                .collect(),
            activation: self.activation,
        }
    }
}

/// The host copy of one policy: the function of the module's `outputs` (π is formed from them
/// by `Pi`).
#[derive(Clone, Debug)]
pub enum HostPolicy {
    Mlp(HostMlp),
    /// h_a = θ_a · x, θ row-major [n_actions, d]; `obs_dim` and `bias` as in the module.
    Linear {
        theta: Vec<f32>,
        n_actions: usize,
        d: usize,
        obs_dim: usize,
        bias: bool,
        basis: Option<FourierBasis>,
    },
}

impl HostPolicy {
    /// Action preferences h(s, ·, θ) for the features `phi` of one state.
    pub fn outputs(&self, phi: &[f32]) -> Vec<f32> {
        match self {
            HostPolicy::Mlp(mlp) => mlp.forward(phi),
            HostPolicy::Linear {
                theta, n_actions, d, ..
            } => {
                debug_assert_eq!(phi.len(), *d);
                (0..*n_actions)
                    .map(|a| theta[a * d..(a + 1) * d].iter().zip(phi).map(|(t, x)| t * x).sum())
                    .collect()
            }
        }
    }

    /// π(·|s, θ) for the features `phi` of one state.
    pub fn probs(&self, phi: &[f32]) -> Vec<f32> {
        softmax(&self.outputs(phi))
    }

    /// Every parameter is finite.
    pub fn is_finite(&self) -> bool {
        match self {
            HostPolicy::Mlp(mlp) => mlp.is_finite(),
            HostPolicy::Linear { theta, .. } => theta.iter().all(|x| x.is_finite()),
        }
    }

    /// The module these parameters came from, on `device`.
    pub fn to_module(&self, device: &Device) -> AnyPolicy {
        match self {
            HostPolicy::Mlp(mlp) => AnyPolicy::Mlp(mlp.to_module(device)),
            HostPolicy::Linear {
                theta,
                n_actions,
                obs_dim,
                bias,
                basis,
                ..
            } => AnyPolicy::Linear(LinearPolicy::over(
                Some(theta.clone()),
                *n_actions,
                *obs_dim,
                *bias,
                basis.clone(),
                device,
            )),
        }
    }
}

/// The host copy of one value function.
#[derive(Clone, Debug)]
pub enum HostValue {
    Mlp(HostMlp),
    Fourier { w: Vec<f32>, basis: FourierBasis },
    None(NoValue),
}

impl HostValue {
    pub fn is_finite(&self) -> bool {
        match self {
            HostValue::Mlp(mlp) => mlp.is_finite(),
            HostValue::Fourier { w, .. } => w.iter().all(|x| x.is_finite()),
            HostValue::None(_) => true,
        }
    }

    /// The module these parameters came from, on `device`.
    pub fn to_module(&self, device: &Device) -> AnyValue {
        match self {
            HostValue::Mlp(mlp) => AnyValue::Mlp(mlp.to_module(device)),
            HostValue::Fourier { w, basis } => {
                AnyValue::Fourier(FourierValue::from_w(w.clone(), basis.clone(), device))
            }
            HostValue::None(none) => AnyValue::None(*none),
        }
    }
}

/// softmax(h) = exp(h − max h) / Σ exp(h − max h), in f64 and rounded once to f32.
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
    let e: Vec<f64> = logits.iter().map(|&z| (z as f64 - max).exp()).collect();
    let sum: f64 = e.iter().sum();
    e.iter().map(|x| (x / sum) as f32).collect()
}

#[cfg(all(test, target_arch = "x86_64"))]
mod avx_tests {
    use super::*;

    /// The AVX forward pass is the scalar one bit for bit, through ReLU and tanh layers whose
    /// widths are not multiples of 8.
    #[test]
    fn the_avx_forward_is_the_scalar_one() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut s = 12345u64;
        let mut draw = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 3.0
        };
        for activation in [Activation::Relu, Activation::Tanh] {
            let dims = [(5, 67), (67, 64), (64, 3)];
            let layers: Vec<(Vec<f32>, Vec<f32>)> = dims
                .iter()
                .map(|&(i, o)| ((0..i * o).map(|_| draw()).collect(), (0..o).map(|_| draw()).collect()))
                .collect();
            let net = HostMlp::of(activation, layers.into_iter());
            for _ in 0..50 {
                let x: Vec<f32> = (0..5).map(|_| draw()).collect();
                // SAFETY: AVX is present (checked above).
                let avx = unsafe { net.forward_avx(&x) };
                let bits = |v: Vec<f32>| v.into_iter().map(f32::to_bits).collect::<Vec<_>>();
                assert_eq!(bits(avx), bits(net.forward_scalar(&x)), "{activation:?}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each output of a layer is b + Σ_i a_i·w_io summed in the order of i, one rounded product
    /// and one rounded sum at a time, zeros skipped where asked: bit for bit, for widths below,
    /// at and across the register blocks, with zeros and negative zeros among the inputs.
    #[test]
    fn a_layer_sums_each_output_in_input_order() {
        let mut s = 99u64;
        let mut draw = move || {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * 4.0
        };
        for d_out in [1, 2, 63, 64, 65, 100, 128, 130] {
            for d_in in [1, 4, 37] {
                let layer = HostLayer {
                    w: (0..d_in * d_out).map(|_| draw()).collect(),
                    b: (0..d_out).map(|_| draw()).collect(),
                    d_in,
                    d_out,
                };
                let a: Vec<f32> = (0..d_in)
                    .map(|i| match i % 5 {
                        0 => 0.0,
                        1 => -0.0,
                        _ => draw(),
                    })
                    .collect();
                for skip_zeros in [false, true] {
                    let want: Vec<u32> = (0..d_out)
                        .map(|o| {
                            let mut y = layer.b[o];
                            for (i, &ai) in a.iter().enumerate() {
                                if !(skip_zeros && ai == 0.0) {
                                    y += ai * layer.w[i * d_out + o];
                                }
                            }
                            y.to_bits()
                        })
                        .collect();
                    let got: Vec<u32> = layer.affine(&a, skip_zeros).iter().map(|y| y.to_bits()).collect();
                    assert_eq!(got, want, "{d_in} → {d_out}, skip {skip_zeros}");
                }
            }
        }
    }
}
