//! burn-ndarray's tanh, `(x as f64).tanh() as f32`, bit for bit at a fraction of its cost; and
//! the host form's tanh ([`host_tanh`], which acting uses), bit for bit, vectorised.
//!
//! libm's f64 tanh is within an ulp of tanh; rounded to f32, its result is the f32 nearest tanh
//! unless tanh lies within ~1e-16 (relative) of a midpoint between two floats. Here tanh is
//! computed in f64 by a branch-free polynomial exp that vectorises, within [`ERROR`] of it; where
//! that value is farther than [`ERROR`] from every f32 midpoint, libm's result and this one round
//! to the same float, so the rounded value is returned; elsewhere (about 3 elements in 10⁶, each
//! taking its chunk of 64 with it) libm itself is called. The result is libm's, rounded, for
//! every input: tested on millions of values and at constructed midpoints, on the plain path and
//! in every register width the CPU has ([`Width`]: the same code, compiled for AVX2 or AVX-512),
//! and compared on all 2³² floats (session 15; again in session 20 for today's [`expm1_of_2a`],
//! by the slice path and the plain path; and in session 22 in both widths, also for
//! [`host_tanh`]: equal everywhere, NaN to NaN).
//! [`host_tanh`]'s f64 value, one `exp` and a division, is also within [`ERROR`] of tanh (4e-15
//! at worst, where e^{2x} − 1 loses a factor 13 at x = 0.04), so the same check gives its bits.

use super::width::{Registers, Width};
use std::mem::MaybeUninit;

/// A bound on |t − tanh x|/|tanh x| for the fast value t, and on libm's and [`host_tanh`]'s own
/// errors, with a wide margin: they are below 2e-15, 2e-15 and 4e-15.
const ERROR: f64 = 1e-13;

/// burn-ndarray's tanh of one float.
pub fn libm_tanh(x: f32) -> f32 {
    let t = fast_tanh::<false>(x as f64);
    if near_midpoint(t) {
        libm(x)
    } else {
        t as f32
    }
}

/// y = tanh x as burn-ndarray computes it, and the slope 1 − y² formed as Burn forms it
/// (`add_scalar(neg(powi(y, 2)), 1)`, exact in f32 as 1 − y·y), element by element.
pub fn tanh_and_slope(x: &[f32], y: &mut [f32], slope: &mut [f32]) {
    debug_assert_eq!(y.len(), slope.len());
    tanh_into(x, y);
    for (slope, &y) in slope.iter_mut().zip(y.iter()) {
        *slope = 1.0 - y * y;
    }
}

/// A tanh layer's values in place, as the layer without a fused node forms them (z + b, then
/// `tanh_once`): each row of `z` (rows of `bias.len()` elements) gets the bias added, then with
/// t = tanh z (burn-ndarray's) the slope s = 1 − t² is written into `slope` (every element, so
/// it may start uninitialised: a zeroed buffer cost a pass over the layer) and z becomes
/// t + (z − z)·s. A row at a time, in chunks that stay in L1 from one step to the next (as
/// separate passes over the layer, the bias and the last step cost more than the tanh's first
/// pass).
pub fn biased_tanh_once(z: &mut [f32], bias: &[f32], slope: &mut [MaybeUninit<f32>]) {
    biased_at(Width::widest(), z, bias, slope)
}

/// [`biased_tanh_once`] in `width`'s registers (`None`: plain code, unfused).
fn biased_at(width: Option<Width>, z: &mut [f32], bias: &[f32], slope: &mut [MaybeUninit<f32>]) {
    debug_assert_eq!(z.len(), slope.len());
    if bias.is_empty() {
        return;
    }
    match width.map(Width::registers) {
        // SAFETY: a Width is made only on a CPU with its features.
        Some(Registers::Avx2) => unsafe { biased_avx2(z, bias, slope) },
        // SAFETY: as above.
        Some(Registers::Avx512) => unsafe { biased_avx512(z, bias, slope) },
        None => biased_plain::<false>(z, bias, slope),
    }
}

// The layers' tanh, the hottest body after the products, has wrappers of its own taking its
// slices as parameters: through `Width::compiled`'s closure it ran more instructions for the
// same bits (BENCHMARKS.md, session 28).
#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
fn biased_avx2(z: &mut [f32], bias: &[f32], slope: &mut [MaybeUninit<f32>]) {
    biased_plain::<true>(z, bias, slope)
}

#[cfg_attr(
    target_arch = "x86_64",
    target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")
)]
fn biased_avx512(z: &mut [f32], bias: &[f32], slope: &mut [MaybeUninit<f32>]) {
    biased_plain::<true>(z, bias, slope)
}

#[inline(always)]
fn biased_plain<const FMA: bool>(z: &mut [f32], bias: &[f32], slope: &mut [MaybeUninit<f32>]) {
    let mut t = [0.0f32; CHUNK];
    for (z, slope) in z.chunks_mut(bias.len()).zip(slope.chunks_mut(bias.len())) {
        let pieces = z.chunks_mut(CHUNK).zip(slope.chunks_mut(CHUNK)).zip(bias.chunks(CHUNK));
        for ((z, slope), bias) in pieces {
            // A whole chunk by loops of a known length (no remainders, no checks of overlap).
            match (
                <&mut [f32; CHUNK]>::try_from(&mut *z),
                <&mut [MaybeUninit<f32>; CHUNK]>::try_from(&mut *slope),
            ) {
                (Ok(z), Ok(slope)) => biased_piece::<FMA>(z, slope, &bias[..CHUNK], &mut t),
                _ => biased_piece::<FMA>(z, slope, bias, &mut t[..z.len()]),
            }
        }
    }
}

/// One chunk of a row: the bias added, the tanh and its slope (a whole chunk comes as arrays).
#[inline(always)]
fn biased_piece<const FMA: bool>(z: &mut [f32], slope: &mut [MaybeUninit<f32>], bias: &[f32], t: &mut [f32]) {
    for (z, &b) in z.iter_mut().zip(bias) {
        *z += b;
    }
    into_plain::<FMA, false>(z, t);
    // z − z is +0, or NaN where z is not finite, which then stays NaN.
    #[allow(clippy::eq_op)]
    for ((z, s), &t) in z.iter_mut().zip(slope.iter_mut()).zip(t.iter()) {
        let s = *s.write(1.0 - t * t);
        *z = t + (*z - *z) * s;
    }
}

/// y = tanh x as burn-ndarray computes it ([`libm_tanh`]), element by element.
pub fn tanh_into(x: &[f32], y: &mut [f32]) {
    into::<false>(x, y)
}

/// y = [`host_tanh`] of every element: the host form's tanh, bit for bit, vectorised.
pub fn host_tanh_into(x: &[f32], y: &mut [f32]) {
    into::<true>(x, y)
}

/// tanh of an f32 through f64: x − x³/3 + 2x⁵/15 below 0.04, else (e − 1)/(e + 1)
/// with e = e^{2x}: the host form's tanh, which acting uses. glibc's `tanhf`, through `expm1f`,
/// cost a sixth of an A2C run's acting; one f64 `exp` costs less than half. Within one ulp of
/// libm's tanh rounded (burn-ndarray's, tested), and equal to it on every float but 9,100 of the
/// 2³², all with 0.0087 < |x| < 0.04, where the series' missing x⁷ term (relative 2e-10 at 0.04)
/// tips the rounding (an exhaustive comparison, session 14). Acting needs the module's function,
/// not its bits (its products are summed in another order than matrixmultiply's too); changing
/// this tanh would change the records of every tanh network.
pub fn host_tanh(x: f32) -> f32 {
    let x = x as f64;
    if x.abs() < SERIES_BELOW {
        return series(x) as f32;
    }
    if x.abs() > 20.0 {
        return x.signum() as f32;
    }
    host_value(x) as f32
}

/// (e − 1)/(e + 1) with e = e^{2x}: [`host_tanh`] away from 0.
fn host_value(x: f64) -> f64 {
    let e = (2.0 * x).exp();
    (e - 1.0) / (e + 1.0)
}

/// Where [`host_tanh`] takes its series.
const SERIES_BELOW: f64 = 0.04;

/// x − x³/3 + 2x⁵/15, the same operations in [`host_tanh`] and its vectorised form.
#[inline(always)]
fn series(x: f64) -> f64 {
    let x2 = x * x;
    x * (1.0 - x2 * (1.0 / 3.0 - x2 * (2.0 / 15.0)))
}

/// Elements per check of doubt (a doubtful chunk is computed again by the reference).
const CHUNK: usize = 64;

fn libm(x: f32) -> f32 {
    (x as f64).tanh() as f32
}

/// The fast tanh of every element, rounded into `y`, by the widest code path this CPU has; a
/// chunk with an element near a midpoint is computed again by the reference: libm, or with
/// `HOST` [`host_tanh`].
fn into<const HOST: bool>(x: &[f32], y: &mut [f32]) {
    into_at::<HOST>(Width::widest(), x, y)
}

/// [`into`] in `width`'s registers (`None`: plain code, unfused).
fn into_at<const HOST: bool>(width: Option<Width>, x: &[f32], y: &mut [f32]) {
    debug_assert_eq!(x.len(), y.len());
    match width.map(Width::registers) {
        // SAFETY: a Width is made only on a CPU with its features.
        Some(Registers::Avx2) => unsafe { into_avx2::<HOST>(x, y) },
        // SAFETY: as above.
        Some(Registers::Avx512) => unsafe { into_avx512::<HOST>(x, y) },
        None => into_plain::<false, HOST>(x, y),
    }
}

#[cfg_attr(target_arch = "x86_64", target_feature(enable = "avx2,fma"))]
fn into_avx2<const HOST: bool>(x: &[f32], y: &mut [f32]) {
    into_plain::<true, HOST>(x, y)
}

#[cfg_attr(
    target_arch = "x86_64",
    target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")
)]
fn into_avx512<const HOST: bool>(x: &[f32], y: &mut [f32]) {
    into_plain::<true, HOST>(x, y)
}

#[inline(always)]
fn into_plain<const FMA: bool, const HOST: bool>(x: &[f32], y: &mut [f32]) {
    for (x, y) in x.chunks(CHUNK).zip(y.chunks_mut(CHUNK)) {
        // A whole chunk by loops of a known length (no remainders, no checks of overlap).
        let doubt = match (<&[f32; CHUNK]>::try_from(x), <&mut [f32; CHUNK]>::try_from(&mut *y)) {
            (Ok(x), Ok(y)) => fill::<FMA, HOST>(x, y),
            _ => fill::<FMA, HOST>(x, y),
        };
        // Rare (about 3 elements in 10⁶): re-deciding element by element would need the very
        // value the chunk's loop computed, so the whole chunk goes to the reference.
        if doubt {
            for (y, &x) in y.iter_mut().zip(x) {
                *y = if HOST { host_tanh(x) } else { libm(x) };
            }
        }
    }
}

/// One chunk's fast values, rounded into `y` (in loops that vectorise); whether one
/// of them may round otherwise than the reference's. With `HOST`, below [`SERIES_BELOW`] the
/// value is [`host_tanh`]'s own series, exact by construction (a doubt there only costs the
/// chunk a call of the reference).
#[inline(always)]
fn fill<const FMA: bool, const HOST: bool>(x: &[f32], y: &mut [f32]) -> bool {
    // In passes: one long chain of dependent operations per element would leave the CPU's
    // schedulers too few independent elements to overlap (one pass took 1.3× as long).
    let mut e = [0.0f64; CHUNK];
    for (e, &x) in e.iter_mut().zip(x) {
        *e = expm1_of_2a::<FMA>(x as f64);
    }
    // This pass is [`tanh_of_expm1`] and [`near_midpoint`] without their selects, which cost
    // four f64s an operation: |x| ≥ 10 needs none (E is e^20 − 1 there, and E/(E + 2) rounds to
    // 1 as tanh does), the sign goes on in f32 (tanh is odd, and rounding to nearest
    // symmetric), and NaN and the inputs whose tanh lies in f32's subnormal range send the chunk
    // to the reference, decided on the f32 inputs, eight an operation.
    let mut any = false;
    for ((y, &x), &e) in y.iter_mut().zip(x).zip(&e) {
        let t = e / (e + 2.0);
        *y = (t as f32).copysign(x);
        any |= near_midpoint_of_normal(t);
    }
    for &x in x {
        any |= outside_normal_range(x);
    }
    if HOST {
        for (y, &x) in y.iter_mut().zip(x) {
            let x = x as f64;
            if x.abs() < SERIES_BELOW {
                *y = series(x) as f32;
            }
        }
    }
    any
}

/// Whether `t` may round to another f32 than tanh does: within [`ERROR`] of a midpoint between
/// two floats (its low 29 mantissa bits, below f32's 23, within 2·ERROR·2⁵² of 2²⁸), or in
/// f32's subnormal range, or no number. Branch-free, so that the loop above vectorises.
#[inline(always)]
fn near_midpoint(t: f64) -> bool {
    let a = t.abs();
    let tiny = a < 2.0 * f32::MIN_POSITIVE as f64 && a != 0.0;
    near_midpoint_of_normal(t) | tiny | t.is_nan()
}

/// [`near_midpoint`]'s window: f64's low 29 bits (those below f32's 23), the value there of a
/// midpoint between two floats, and [`ERROR`] in their units.
const MIDPOINT_LOW: i64 = (1 << 29) - 1;
const MIDPOINT_HALF: i64 = 1 << 28;
const MIDPOINT_SLACK: i64 = (2.0 * ERROR * 4_503_599_627_370_496.0) as i64 + 1;

/// Whether tanh x is NaN, or in f32's subnormal range or near it: x is NaN, or 0 < |x| < 2⁻¹²⁴
/// (|tanh x| ≥ |x|(1 − x²/3) reaches 2·[`f32::MIN_POSITIVE`] = 2⁻¹²⁵ before |x| is above it;
/// tanh ±0 = ±0 is exact on the fast path). [`near_midpoint`]'s other two tests, on the input.
#[inline(always)]
fn outside_normal_range(x: f32) -> bool {
    const BELOW: u32 = 0x0180_0000; // the bits of 2⁻¹²⁴
    let bits = x.to_bits() & 0x7fff_ffff;
    bits.wrapping_sub(1) < BELOW - 1 || bits > f32::INFINITY.to_bits()
}

/// [`near_midpoint`] for a t (of either sign) that is neither NaN nor below
/// 2·[`f32::MIN_POSITIVE`]: its test of the low bits alone.
#[inline(always)]
fn near_midpoint_of_normal(t: f64) -> bool {
    // |low − HALF| < SLACK as one window of the low bits moved down by HALF − SLACK + 1: no
    // 64-bit abs, which AVX2 lacks (the same answer on all 2²⁹ low bits; the mask drops the sign).
    (t.to_bits() as i64).wrapping_sub(MIDPOINT_HALF - MIDPOINT_SLACK + 1) & MIDPOINT_LOW < 2 * MIDPOINT_SLACK - 1
}

/// tanh x in f64 within 2e-15 relative for |x| < 10, branch-free: E/(E + 2) with E = e^{2a} − 1
/// ([`expm1_of_2a`]), no cancellation anywhere; ±1 beyond 10, where tanh rounds to ±1 in f32
/// with a margin of 7 ulp. NaN stays NaN.
#[inline(always)]
fn fast_tanh<const FMA: bool>(x: f64) -> f64 {
    tanh_of_expm1(x, expm1_of_2a::<FMA>(x))
}

/// E = e^{2a} − 1 for a = min(|x|, 10), the first half of [`fast_tanh`].
/// 2a = k ln 2 + r with |r| ≤ ln 2 / 2, reduced from a itself, a = k (ln 2)/2 + s with r = 2s,
/// by one multiply-add: ln 2's rounding (2.3e-17) times k moves r by at most 7e-16 at k = 28,
/// where E is 2⁴⁰ and tanh's error a factor 2/E of E's. e^r − 1 = r·P(r) by its Taylor series
/// to r¹² (the next term below 5e-16 of it), P in s with the coefficients scaled by 2^j (exact).
/// Then E = 2^k (e^r − 1) + (2^k − 1) as one multiply-add from 2^{k+1}·s (exact) and P, its
/// terms never cancelling by more than a factor 3.4, 2^k built from its bits.
/// Its chain of dependent operations is what this costs, and three changes shorten it: the
/// reduction from a (not 2a), one constant for ln 2 (not two), and r·P folded into the last
/// multiply-add. Together they cut the pass 4.1 → 3.5 ns an element (session 20, in process),
/// and tanh's worst error stays 1.1e-15 (a grid of 4·10⁷ points on (0, 10)). Unfused, the
/// product k·(ln 2)/2 also rounds: within 2e-15 of r where E is 2⁴⁰, and 1e-16 at k = 1.
#[inline(always)]
fn expm1_of_2a<const FMA: bool>(x: f64) -> f64 {
    // a·b + c, fused where the CPU has FMA (either way within the bound).
    let mla = |a: f64, b: f64, c: f64| if FMA { a.mul_add(b, c) } else { a * b + c };
    // Rounds 2a/ln 2 to an integer in the low bits of the sum (1.5·2⁵²: the round-to-nearest trick).
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    const HALF_LN2: f64 = std::f64::consts::LN_2 / 2.0;
    let a = x.abs().min(10.0);
    let z = mla(a, 2.0 * std::f64::consts::LOG2_E, SHIFT);
    let k = z - SHIFT;
    let s = mla(-k, HALF_LN2, a);
    // P(2s) = Σ_{j=0..11} 2^j s^j/(j+1)!, by Estrin's scheme (short dependency chains).
    let s2 = s * s;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let p01 = s + 1.0;
    let p23 = mla(s, 8.0 / 24.0, 4.0 / 6.0);
    let p45 = mla(s, 32.0 / 720.0, 16.0 / 120.0);
    let p67 = mla(s, 128.0 / 40_320.0, 64.0 / 5_040.0);
    let p89 = mla(s, 512.0 / 3_628_800.0, 256.0 / 362_880.0);
    let p1011 = mla(s, 2_048.0 / 479_001_600.0, 1_024.0 / 39_916_800.0);
    let p0_3 = mla(s2, p23, p01);
    let p4_7 = mla(s2, p67, p45);
    let p8_11 = mla(s2, p1011, p89);
    let p = mla(s8, p8_11, mla(s4, p4_7, p0_3));
    let k_bits = (z.to_bits() as i64).wrapping_sub(SHIFT.to_bits() as i64);
    let scale = f64::from_bits(((k_bits + 1023) as u64) << 52);
    mla((2.0 * scale) * s, p, scale - 1.0)
}

/// tanh x from E = [`expm1_of_2a`] of x, the second half of [`fast_tanh`].
#[inline(always)]
fn tanh_of_expm1(x: f64, e: f64) -> f64 {
    let a = x.abs();
    let t = e / (e + 2.0);
    let t = if a < 10.0 { t } else { 1.0 };
    // NaN fails the comparison above: keep it NaN.
    let t = if a.is_nan() { f64::NAN } else { t };
    t.copysign(x)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// A fine grid of [−12, 12] and of [10, 25], millions of random floats of every magnitude,
    /// and the special values.
    fn inputs() -> Vec<f32> {
        let mut xs: Vec<f32> = (-1_200_000..=1_200_000).map(|i| i as f32 * 1e-5).collect();
        xs.extend((10_000..=25_000).map(|i| i as f32 * 1e-3));
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        for _ in 0..2_000_000 {
            let exponent = rng.random_range(-40.0f32..4.0);
            let sign = if rng.random::<bool>() { 1.0 } else { -1.0 };
            xs.push(sign * rng.random::<f32>() * 2f32.powf(exponent));
        }
        xs.extend([
            0.0,
            -0.0,
            f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
            0.04,
            -0.04,
            0.04f32.next_down(),
            9.99,
            10.0,
            10.01,
            20.0,
            20.0f32.next_up(),
        ]);
        xs.extend([f32::INFINITY, f32::NEG_INFINITY, f32::MAX, f32::MIN, 88.7, -88.7]);
        // Where the slice path's check of the inputs sends a chunk to the reference.
        let below = 2f32.powi(-124);
        xs.extend([
            below,
            below.next_down(),
            below.next_up(),
            -below,
            2f32.powi(-125),
            -2f32.powi(-126),
        ]);
        xs
    }

    /// Bit for bit libm's, rounded, on [`inputs`]: by the scalar path and the slice path (AVX2
    /// where the CPU has it), and by the plain path; the slope is 1 − y·y of it.
    #[test]
    fn equals_libm_rounded_everywhere() {
        let mut xs = inputs();
        xs.extend([f32::NAN, -f32::NAN]);
        let (mut y, mut slope) = (vec![0.0; xs.len()], vec![0.0; xs.len()]);
        tanh_and_slope(&xs, &mut y, &mut slope);
        let mut doubtful = 0;
        for (i, &x) in xs.iter().enumerate() {
            let want = libm(x);
            assert_eq!(libm_tanh(x).to_bits(), want.to_bits(), "scalar, x = {x:e}");
            assert_eq!(y[i].to_bits(), want.to_bits(), "slice, x = {x:e}");
            assert_eq!(slope[i].to_bits(), (1.0 - want * want).to_bits(), "slope, x = {x:e}");
            doubtful += near_midpoint(fast_tanh::<false>(x as f64)) as usize;
        }
        for width in Width::paths() {
            let mut y = vec![0.0; xs.len()];
            into_at::<false>(width, &xs, &mut y);
            for (&x, &y) in xs.iter().zip(&y) {
                assert_eq!(y.to_bits(), libm(x).to_bits(), "{width:?}, x = {x:e}");
            }
        }
        assert!(doubtful < xs.len() / 10_000, "{doubtful} of {} sent to libm", xs.len());
        assert!(libm_tanh(f32::NAN).is_nan());
    }

    /// A tanh layer in place, row by row and chunk by chunk, equals its steps one pass each
    /// (the bias added, burn-ndarray's tanh and its slope, t + (z − z)·s), for rows shorter and
    /// longer than a chunk, with ±0, ±∞ and NaN among the values and the biases.
    #[test]
    fn the_biased_tanh_in_place_equals_its_steps() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(6);
        for width in [1, 5, 16, 63, 64, 65, 100, 130] {
            for rows in [1, 3, 40] {
                let mut z: Vec<f32> = (0..rows * width).map(|_| rng.random_range(-12.0f32..12.0)).collect();
                let mut bias: Vec<f32> = (0..width).map(|_| rng.random_range(-1.0f32..1.0)).collect();
                let specials = [0.0, -0.0, f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 1e-40];
                for (i, &v) in specials.iter().enumerate() {
                    let at = (i * 7) % z.len();
                    z[at] = v;
                }
                bias[0] = if width % 2 == 0 { -0.0 } else { f32::NAN };
                let mut biased: Vec<f32> = z.iter().enumerate().map(|(i, &z)| z + bias[i % width]).collect();
                let (mut t, mut want_slope) = (vec![0.0; z.len()], vec![0.0; z.len()]);
                tanh_and_slope(&biased, &mut t, &mut want_slope);
                #[allow(clippy::eq_op)]
                for ((b, &t), &s) in biased.iter_mut().zip(&t).zip(&want_slope) {
                    *b = t + (*b - *b) * s;
                }
                let n = z.len();
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                for path in Width::paths() {
                    let (mut z, mut slope) = (z.clone(), Vec::with_capacity(n));
                    biased_at(path, &mut z, &bias, &mut slope.spare_capacity_mut()[..n]);
                    // SAFETY: the pass writes every element of the slope.
                    unsafe { slope.set_len(n) };
                    assert_eq!(bits(&z), bits(&biased), "values, {rows} rows of {width}, {path:?}");
                    assert_eq!(
                        bits(&slope),
                        bits(&want_slope),
                        "slopes, {rows} rows of {width}, {path:?}"
                    );
                }
            }
        }
    }

    /// The vectorised host tanh is [`host_tanh`] bit for bit on [`inputs`], by the slice path
    /// and the plain path; NaN stays NaN, ±∞ gives ±1. (Session 15 also compared all 2³²
    /// floats: equal everywhere.)
    #[test]
    fn the_host_tanh_slice_is_host_tanh() {
        let mut xs = inputs();
        xs.push(f32::NAN);
        let mut y = vec![0.0; xs.len()];
        host_tanh_into(&xs, &mut y);
        for (&x, &y) in xs.iter().zip(&y) {
            assert_eq!(y.to_bits(), host_tanh(x).to_bits(), "slice, x = {x:e}");
        }
        for width in Width::paths() {
            let mut y = vec![0.0; xs.len()];
            into_at::<true>(width, &xs, &mut y);
            for (&x, &y) in xs.iter().zip(&y) {
                assert_eq!(y.to_bits(), host_tanh(x).to_bits(), "{width:?}, x = {x:e}");
            }
        }
        assert_eq!((host_tanh(f32::INFINITY), host_tanh(f32::NEG_INFINITY)), (1.0, -1.0));
        assert!(host_tanh(f32::NAN).is_nan());
    }

    /// The fast value and [`host_tanh`]'s f64 value are within their bounds, and the check finds
    /// midpoints.
    #[test]
    fn the_fast_value_is_within_its_bound_and_midpoints_fall_back() {
        let (mut worst, mut worst_host) = (0.0f64, 0.0f64);
        for i in 1..400_000 {
            let x = i as f64 * 2.5e-5;
            let (fast, exact) = (fast_tanh::<false>(x), x.tanh());
            let fused = fast_tanh::<true>(x);
            worst = worst.max((fused - exact).abs() / exact);
            worst = worst.max((fast - exact).abs() / exact);
            if x >= SERIES_BELOW {
                worst_host = worst_host.max((host_value(x) - exact).abs() / exact);
            }
        }
        assert!(worst < 2e-15, "relative error {worst:e}");
        assert!(worst_host < 4e-15, "host's relative error {worst_host:e}");
        // A midpoint between two floats, and values just off it, by the check.
        let r = 0.5f32;
        let midpoint = 0.5 * (r as f64 + f32::from_bits(r.to_bits() + 1) as f64);
        assert!(near_midpoint(midpoint) && near_midpoint(midpoint * (1.0 + 1e-14)));
        assert!(!near_midpoint(midpoint * (1.0 + 1e-12)) && !near_midpoint(r as f64));
        assert!(near_midpoint(1e-40) && !near_midpoint(0.0) && near_midpoint(f64::NAN));
    }
}
