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
use crate::kernels::tail::{sum_group, turn_rows, TAIL_ROWS};
use crate::kernels::width::{avx_compiled, Width};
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
    /// Into `y` (what it held dropped), for each of the `rows` rows of `a` (row-major, `d_in`
    /// wide): b + Σ_i a_i·W_i, each output summed in the order of i, one rounded product and one
    /// rounded sum at a time; with `skip_zeros`, an a_i of 0 adds nothing. Outputs go in blocks
    /// of [`BLOCK`] whose sums stay in registers over the whole of a pair of rows, a tail of at
    /// most 8 outputs of 4 rows or more in registers of [`TAIL_ROWS`] rows, any other tail one
    /// row of W at a time: the same operations on each output every way.
    #[inline(always)]
    fn affine(&self, a: &[f32], rows: usize, skip_zeros: bool, y: &mut Vec<f32>) {
        debug_assert_eq!(a.len(), rows * self.d_in);
        let whole = self.d_out / BLOCK * BLOCK;
        y.clear();
        for _ in 0..rows {
            y.extend_from_slice(&self.b);
        }
        let y = &mut y[..];
        // Two rows at a time share each load of W and overlap their chains of sums.
        let mut pairs = a.chunks_exact(2 * self.d_in).zip(y.chunks_exact_mut(2 * self.d_out));
        for (a, y) in &mut pairs {
            let (a0, a1) = a.split_at(self.d_in);
            let (y0, y1) = y.split_at_mut(self.d_out);
            self.blocks([a0, a1], [&mut y0[..whole], &mut y1[..whole]], skip_zeros);
        }
        if rows % 2 == 1 {
            let (a, y) = (&a[(rows - 1) * self.d_in..], &mut y[(rows - 1) * self.d_out..]);
            self.blocks([a], [&mut y[..whole]], skip_zeros);
        }
        match self.d_out - whole {
            0 => {}
            // A group pays for its copies from a few rows on (one row alone, as acting in an
            // episode, would sum 7 rows for nothing).
            1..=8 if rows >= TAIL_ROWS / 2 => self.narrow_tail(a, rows, y, skip_zeros),
            _ => {
                for (a, y) in a.chunks_exact(self.d_in).zip(y.chunks_exact_mut(self.d_out)) {
                    self.wide_tail(a, &mut y[whole..], skip_zeros);
                }
            }
        }
    }

    /// The whole blocks of `R` rows' outputs, `y` holding their biases: each output's sum goes
    /// on in the order of i whatever the rows beside it.
    #[inline(always)]
    fn blocks<const R: usize>(&self, a: [&[f32]; R], mut y: [&mut [f32]; R], skip_zeros: bool) {
        let d_in = self.d_in;
        let blocks = y[0].len() / BLOCK;
        assert!(a.iter().all(|a| a.len() == d_in) && y.iter().all(|y| y.len() == blocks * BLOCK));
        assert!(blocks * BLOCK <= self.d_out && d_in * self.d_out <= self.w.len());
        for o in 0..blocks {
            let mut sums = [[0.0f32; BLOCK]; R];
            for (s, y) in sums.iter_mut().zip(y.iter()) {
                s.copy_from_slice(&y[o * BLOCK..(o + 1) * BLOCK]);
            }
            for (i, row) in self.w.chunks_exact(self.d_out).take(d_in).enumerate() {
                let w: &[f32; BLOCK] = row[o * BLOCK..(o + 1) * BLOCK].try_into().expect("a whole block");
                for (s, a) in sums.iter_mut().zip(a.iter()) {
                    let ai = a[i];
                    if skip_zeros && ai == 0.0 {
                        continue;
                    }
                    for (s, &w) in s.iter_mut().zip(w) {
                        *s += ai * w;
                    }
                }
            }
            for (s, y) in sums.iter().zip(y.iter_mut()) {
                y[o * BLOCK..(o + 1) * BLOCK].copy_from_slice(s);
            }
        }
    }

    /// One row's outputs after the whole blocks, one row of W at a time.
    #[inline(always)]
    fn wide_tail(&self, a: &[f32], y: &mut [f32], skip_zeros: bool) {
        let whole = self.d_out - y.len();
        for (i, &ai) in a.iter().enumerate() {
            if skip_zeros && ai == 0.0 {
                continue;
            }
            let row = &self.w[i * self.d_out + whole..(i + 1) * self.d_out];
            for (y, &w) in y.iter_mut().zip(row) {
                *y += ai * w;
            }
        }
    }

    /// The last 1–8 outputs of every row (`y` all rows, holding the biases), [`TAIL_ROWS`] rows
    /// at a time: a register holds one output of the group's 8 rows, so each output's sum over
    /// i is one chain per register and the group's chains overlap. Places past the last row or
    /// output sum numbers nobody reads.
    #[inline(always)]
    fn narrow_tail(&self, a: &[f32], rows: usize, y: &mut [f32], skip_zeros: bool) {
        let width = self.d_out % BLOCK;
        let whole = self.d_out - width;
        // Eight floats at a time where W has them (the next row's first, past the tail, sum in
        // places nobody reads): a copy of `width` floats is a call of memmove per row of W.
        let mut w_tail = vec![[0.0f32; 8]; self.d_in];
        for (i, w) in w_tail.iter_mut().enumerate() {
            let from = &self.w[i * self.d_out + whole..];
            match from.get(..8) {
                Some(eight) => w.copy_from_slice(eight),
                None => w[..width].copy_from_slice(&from[..width]),
            }
        }
        let mut a_t = vec![[0.0f32; TAIL_ROWS]; self.d_in];
        for first in (0..rows).step_by(TAIL_ROWS) {
            let group = (rows - first).min(TAIL_ROWS);
            // sums[j][r]: output whole + j of row first + r.
            let mut sums = [[0.0f32; TAIL_ROWS]; 8];
            for r in 0..group {
                let at = (first + r) * self.d_out + whole;
                for (j, s) in sums.iter_mut().enumerate().take(width) {
                    s[r] = y[at + j];
                }
            }
            turn_rows(&a[first * self.d_in..(first + group) * self.d_in], self.d_in, &mut a_t);
            sum_group(&a_t, &w_tail, &mut sums, width, skip_zeros);
            for r in 0..group {
                let at = (first + r) * self.d_out + whole;
                for (j, s) in sums.iter().enumerate().take(width) {
                    y[at + j] = s[r];
                }
            }
        }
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
        self.forward_rows(x, 1)
    }

    /// The outputs of `rows` inputs (row-major), row after row: each row's are
    /// [`HostMlp::forward`]'s of it, bit for bit.
    pub fn forward_rows(&self, x: &[f32], rows: usize) -> Vec<f32> {
        // Compiled for wider registers, the same loops take 8 or 16 outputs an instruction
        // instead of SSE's 4. Each output is still bias + Σ_i x_i·w_i in the order of i, one
        // rounded product and one rounded sum at a time, so the results are the same bits.
        match Width::widest() {
            Some(width) => width.compiled(
                #[inline(always)]
                || self.forward_scalar(x, rows),
            ),
            None => avx_compiled(
                #[inline(always)]
                || self.forward_scalar(x, rows),
            )
            .unwrap_or_else(|| self.forward_scalar(x, rows)),
        }
    }

    #[inline(always)]
    fn forward_scalar(&self, x: &[f32], rows: usize) -> Vec<f32> {
        debug_assert_eq!(x.len(), rows * self.layers[0].d_in);
        if rows == 0 {
            return Vec::new();
        }
        let (first, rest) = self.layers.split_first().expect("a network has layers");
        // Two buffers for every layer: a layer's sums, and their activation (the next's input).
        let (mut y, mut a) = (Vec::new(), Vec::new());
        first.affine(x, rows, false, &mut y);
        for layer in rest {
            self.activation.host_into(&y, &mut a);
            // An inactive unit adds nothing (ReLU's zeros, most of a hidden layer).
            layer.affine(&a, rows, true, &mut y);
        }
        y
    }

    fn is_finite(&self) -> bool {
        self.layers
            .iter()
            .all(|l| super::all_finite(&l.w) && super::all_finite(&l.b))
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

    /// h(s, ·, θ) of `rows` states' features (row after row), each row's [`Self::outputs`]
    /// bit for bit.
    pub fn outputs_rows(&self, phi: &[f32], rows: usize) -> Vec<f32> {
        match self {
            HostPolicy::Mlp(mlp) => mlp.forward_rows(phi, rows),
            HostPolicy::Linear { .. } => {
                let d = phi.len() / rows.max(1);
                phi.chunks(d.max(1))
                    .take(rows)
                    .flat_map(|phi| self.outputs(phi))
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
            HostPolicy::Linear { theta, .. } => super::all_finite(theta),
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
            HostValue::Fourier { w, .. } => super::all_finite(w),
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

/// e^d for d = z − max z of a softmax: the maximum's own term, d = ±0, is 1 without a call
/// (libm's e^±0 is exactly 1), which halves the calls of a two-action softmax.
#[inline]
pub fn exp_below_max(d: f64) -> f64 {
    if d == 0.0 {
        1.0
    } else {
        d.exp()
    }
}

/// softmax(h) = exp(h − max h) / Σ exp(h − max h), in f64 and rounded once to f32.
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let mut probs = vec![0.0; logits.len()];
    softmax_into(logits, &mut probs);
    probs
}

/// [`softmax`] into `probs` (as many as the logits).
fn softmax_into(logits: &[f32], probs: &mut [f32]) {
    debug_assert_eq!(logits.len(), probs.len());
    // A few actions' e^z on the stack: this runs for every sample of every minibatch.
    let (mut few, mut many) = ([0.0f64; FEW_ACTIONS], Vec::new());
    let e: &mut [f64] = if logits.len() <= few.len() {
        &mut few[..logits.len()]
    } else {
        many.resize(logits.len(), 0.0);
        &mut many
    };
    let sum = softmax_exps(logits, e);
    softmax_of_exps(e, sum, probs);
}

/// [`softmax`]'s terms: e^{z − max z} of each logit into `e`, and their sum.
pub fn softmax_exps(logits: &[f32], e: &mut [f64]) -> f64 {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
    for (e, &z) in e.iter_mut().zip(logits) {
        *e = exp_below_max(z as f64 - max);
    }
    e.iter().sum()
}

/// [`softmax`] from its terms ([`softmax_exps`]): each e / Σ, rounded once to f32.
pub fn softmax_of_exps(e: &[f64], sum: f64, probs: &mut [f32]) {
    for (p, x) in probs.iter_mut().zip(e) {
        *p = (x / sum) as f32;
    }
}

/// Up to this many actions, a softmax's working values stay on the stack.
pub const FEW_ACTIONS: usize = 8;

/// A seeded stream of floats spread evenly over ±`scale`/2, for the tests' layers and inputs.
#[cfg(test)]
fn draws(seed: u64, scale: f32) -> impl FnMut() -> f32 {
    let mut s = seed;
    move || {
        s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((s >> 40) as f32 / (1u64 << 24) as f32 - 0.5) * scale
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod avx_tests {
    use super::*;
    use crate::kernels::tail::sum_group_plain;

    /// The registers' sums of a group of rows are the plain loop's bit for bit, for every
    /// width they are compiled for, with zeros (skipped or not) among the inputs.
    #[test]
    fn a_groups_registers_sum_as_the_plain_loop() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut draw = draws(4242, 4.0);
        let d_in = 37;
        let a_t: Vec<[f32; 8]> = (0..d_in)
            .map(|i| std::array::from_fn(|r| if (i + r) % 4 == 0 { [0.0, -0.0][r % 2] } else { draw() }))
            .collect();
        let w_tail: Vec<[f32; 8]> = (0..d_in).map(|_| std::array::from_fn(|_| draw())).collect();
        // An infinite last weight: 0·∞ is NaN, so a zero skipped or not shows.
        let mut w_infinite = w_tail.clone();
        w_infinite[d_in - 1] = [f32::INFINITY; 8];
        let start: [[f32; 8]; 8] = std::array::from_fn(|_| std::array::from_fn(|_| draw()));
        for width in [1, 2, 3, 4, 5, 8] {
            for (w_tail, skip_zeros) in [
                (&w_tail, false),
                (&w_tail, true),
                (&w_infinite, false),
                (&w_infinite, true),
            ] {
                let (mut plain, mut avx) = (start, start);
                sum_group_plain(&a_t, w_tail, &mut plain, width, skip_zeros);
                sum_group(&a_t, w_tail, &mut avx, width, skip_zeros);
                let bits = |s: &[[f32; 8]; 8]| s[..width].iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&avx), bits(&plain), "width {width}, skip {skip_zeros}");
            }
        }
    }

    /// The forward pass compiled for AVX alone and for each width the CPU has is the scalar one bit for bit,
    /// through ReLU and tanh layers whose widths are not multiples of 8 or 16.
    #[test]
    fn the_avx_forward_is_the_scalar_one() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let mut draw = draws(12345, 3.0);
        for activation in [Activation::Relu, Activation::Tanh] {
            let dims = [(5, 67), (67, 64), (64, 3)];
            let layers: Vec<(Vec<f32>, Vec<f32>)> = dims
                .iter()
                .map(|&(i, o)| ((0..i * o).map(|_| draw()).collect(), (0..o).map(|_| draw()).collect()))
                .collect();
            let net = HostMlp::of(activation, layers.into_iter());
            let bits = |v: &[f32]| v.iter().map(|y| y.to_bits()).collect::<Vec<_>>();
            // AVX alone, then every width of the CPU's.
            let pass = |path: Option<Width>, x: &[f32], rows: usize| match path {
                None => avx_compiled(
                    #[inline(always)]
                    || net.forward_scalar(x, rows),
                )
                .expect("AVX (tested above)"),
                Some(width) => width.compiled(
                    #[inline(always)]
                    || net.forward_scalar(x, rows),
                ),
            };
            for path in Width::paths() {
                let name = format!("{path:?}");
                for _ in 0..50 {
                    let x: Vec<f32> = (0..5).map(|_| draw()).collect();
                    let fast = pass(path, &x, 1);
                    assert_eq!(bits(&fast), bits(&net.forward_scalar(&x, 1)), "{name} {activation:?}");
                }
                // Rows at once: each row's outputs are its own pass's, across the tail's groups.
                for rows in [1, 2, 7, 8, 9, 17] {
                    let x: Vec<f32> = (0..5 * rows).map(|_| draw()).collect();
                    let together = pass(path, &x, rows);
                    let alone: Vec<f32> = x.chunks(5).flat_map(|x| net.forward_scalar(x, 1)).collect();
                    assert_eq!(bits(&together), bits(&alone), "{name} {activation:?}, {rows} rows");
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// e^d without the call at d = ±0 is libm's e^d, bit for bit, there and around it.
    #[test]
    fn exp_below_max_is_libms() {
        for d in [
            0.0,
            -0.0,
            -f64::MIN_POSITIVE,
            -1e-300,
            -0.5,
            -745.2,
            f64::NEG_INFINITY,
            f64::NAN,
        ] {
            assert_eq!(exp_below_max(d).to_bits(), d.exp().to_bits(), "{d}");
        }
    }

    /// Each output of a layer is b + Σ_i a_i·w_io summed in the order of i, one rounded product
    /// and one rounded sum at a time, zeros skipped where asked: bit for bit, for widths below,
    /// at and across the register blocks, with zeros and negative zeros among the inputs.
    #[test]
    fn a_layer_sums_each_output_in_input_order() {
        let mut draw = draws(99, 4.0);
        for d_out in [1, 2, 8, 9, 63, 64, 65, 72, 100, 128, 130] {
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
                    // Into a buffer holding another layer's numbers, as the forward pass reuses it.
                    let mut y = vec![f32::NAN; 3 * d_out + 5];
                    layer.affine(&a, 1, skip_zeros, &mut y);
                    let got: Vec<u32> = y.iter().map(|y| y.to_bits()).collect();
                    assert_eq!(got, want, "{d_in} → {d_out}, skip {skip_zeros}");
                    // The same row among others, first, inside and last in a group of rows, and alone in a
                    // group of its own.
                    for (rows, at) in [(3, 1), (8, 7), (9, 8), (17, 12)] {
                        let mut many: Vec<f32> = (0..rows * d_in).map(|_| draw()).collect();
                        many[at * d_in..(at + 1) * d_in].copy_from_slice(&a);
                        layer.affine(&many, rows, skip_zeros, &mut y);
                        let got: Vec<u32> = y[at * d_out..(at + 1) * d_out].iter().map(|y| y.to_bits()).collect();
                        assert_eq!(got, want, "{d_in} → {d_out}, skip {skip_zeros}, row {at} of {rows}");
                    }
                }
            }
        }
    }
}
