//! Σ x² of each gradient chain, for the global norm that clipping divides by.
//!
//! Each sum is the f64 sum Rust's `chain.iter().map(|x| x·x).sum()` gives: from −0, one rounded
//! square and one rounded sum per term, in order. That order fixes every clipped step's bits, so
//! the sums cannot be reassociated; what can go faster is how many chains go at once. A chain is
//! a sequence of dependent additions, so the work is laid out across chains: eight chains of one
//! length side by side in vector registers (a batch's lanes give several of each parameter's
//! length), the rest four at a time in scalar registers, the longest together.

#[cfg(target_arch = "x86_64")]
use super::width::turn_8x8;

/// Fewer chains of one length than this go four at a time in scalar registers. A group of eight
/// takes the same instructions however many of its places are used; by their count (not
/// measured), from three chains on that is fewer than the scalar path's.
const VECTOR_GROUP_FROM: usize = 3;

/// Σ x² in f64 of each chain, in its order from the start of a Rust f64 sum (−0), bit for bit
/// `chain.iter().map(|x| x·x).sum()`.
pub(crate) fn sums_of_squares(chains: &[&[f32]]) -> Vec<f64> {
    sums_at(chains, vectors_available())
}

fn vectors_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// [`sums_of_squares`], in vectors where `vectors` says the CPU has them.
fn sums_at(chains: &[&[f32]], vectors: bool) -> Vec<f64> {
    let start = std::iter::empty::<f64>().sum::<f64>();
    let mut sums = vec![start; chains.len()];
    let mut order: Vec<usize> = (0..chains.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(chains[i].len()));
    if !vectors {
        four_at_once(chains, &order, &mut sums);
        return sums;
    }
    let mut scalar: Vec<usize> = Vec::new();
    for same in order.chunk_by(|&i, &j| chains[i].len() == chains[j].len()) {
        for group in same.chunks(8) {
            if group.len() < VECTOR_GROUP_FROM {
                scalar.extend_from_slice(group);
                continue;
            }
            // A short group fills its places with its first chain again, its sums dropped.
            let eight: [&[f32]; 8] = std::array::from_fn(|j| chains[group[j.min(group.len() - 1)]]);
            let mut acc = [start; 8];
            eight_at_once(&eight, &mut acc);
            for (&i, &a) in group.iter().zip(&acc) {
                sums[i] = a;
            }
        }
    }
    four_at_once(chains, &scalar, &mut sums);
    sums
}

/// The chains `which` (the longest first) four at a time, into their `sums`.
fn four_at_once(chains: &[&[f32]], which: &[usize], sums: &mut [f64]) {
    for group in which.chunks(4) {
        let mut four: [&[f32]; 4] = [&[]; 4];
        for (f, &i) in four.iter_mut().zip(group) {
            *f = chains[i];
        }
        let mut acc = [0.0f64; 4];
        for (a, &i) in acc.iter_mut().zip(group) {
            *a = sums[i];
        }
        // While `active` chains (the longest first) still have terms, they go on together.
        let mut at = 0;
        for active in (1..=4).rev() {
            let to = four[active - 1].len();
            match active {
                4 => run::<4>(&mut acc, &four, at, to),
                3 => run::<3>(&mut acc, &four, at, to),
                2 => run::<2>(&mut acc, &four, at, to),
                _ => run::<1>(&mut acc, &four, at, to),
            }
            at = at.max(to);
        }
        for (&a, &i) in acc.iter().zip(group) {
            sums[i] = a;
        }
    }
}

/// Terms from..to of the first `A` chains, each into its own sum (held in registers).
#[inline(always)]
fn run<const A: usize>(acc: &mut [f64; 4], chains: &[&[f32]; 4], from: usize, to: usize) {
    let mut a = [0.0f64; A];
    a.copy_from_slice(&acc[..A]);
    // i indexes A chains at once: term i of each, side by side.
    #[allow(clippy::needless_range_loop)]
    for i in from..to {
        for j in 0..A {
            let x = chains[j][i] as f64;
            a[j] += x * x;
        }
    }
    acc[..A].copy_from_slice(&a);
}

/// Eight chains of one length into `acc`, one place of a register each.
fn eight_at_once(chains: &[&[f32]; 8], acc: &mut [f64; 8]) {
    let n = chains[0].len();
    assert!(chains.iter().all(|c| c.len() == n), "a group's chains have one length");
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: groups of eight are made only where the CPU has AVX (`vectors_available`).
        unsafe { eight_avx(chains, n, acc) };
    }
    #[cfg(not(target_arch = "x86_64"))]
    for (a, c) in acc.iter_mut().zip(chains) {
        for &x in c.iter() {
            *a += (x as f64) * (x as f64);
        }
    }
}

/// [`eight_at_once`] in AVX registers: eight terms of each chain loaded, turned so that a
/// register holds one term of every chain, then widened to f64, squared and added, one rounded
/// product and one rounded sum per place as the scalar code (no fused multiply-add). The
/// last n mod 8 terms go one at a time.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn eight_avx(chains: &[&[f32]; 8], n: usize, acc: &mut [f64; 8]) {
    use std::arch::x86_64::*;
    assert!(chains.iter().all(|c| c.len() >= n));
    // SAFETY: `acc` holds 8 f64s, these loads 4 of them each.
    let (mut low, mut high) = unsafe { (_mm256_loadu_pd(acc.as_ptr()), _mm256_loadu_pd(acc.as_ptr().add(4))) };
    let whole = n / 8 * 8;
    for at in (0..whole).step_by(8) {
        let mut rows = [_mm256_setzero_ps(); 8];
        for (r, c) in rows.iter_mut().zip(chains) {
            // SAFETY: at + 8 ≤ n ≤ the chain's length (asserted above).
            *r = unsafe { _mm256_loadu_ps(c.as_ptr().add(at)) };
        }
        // SAFETY: this function's code is compiled for AVX, which `turn_8x8` needs.
        for term in unsafe { turn_8x8(rows) } {
            let x_low = _mm256_cvtps_pd(_mm256_castps256_ps128(term));
            let x_high = _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(term));
            low = _mm256_add_pd(low, _mm256_mul_pd(x_low, x_low));
            high = _mm256_add_pd(high, _mm256_mul_pd(x_high, x_high));
        }
    }
    // SAFETY: as the loads.
    unsafe {
        _mm256_storeu_pd(acc.as_mut_ptr(), low);
        _mm256_storeu_pd(acc.as_mut_ptr().add(4), high);
    }
    for (a, c) in acc.iter_mut().zip(chains) {
        for &x in &c[whole..] {
            *a += (x as f64) * (x as f64);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};

    /// Each chain's sum is `iter().map(x²).sum()`'s bit for bit, for chains of every length and
    /// order (empty ones, ties, one alone, more than four, groups of eight of one length and the
    /// short groups after them), with magnitudes whose sums round, in vectors and without.
    #[test]
    fn sums_of_squares_are_the_sequential_sums() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(3);
        let value =
            |rng: &mut rand::rngs::StdRng| rng.random_range(-1.0f32..1.0) * 2f32.powi(rng.random_range(-20..20));
        let batch: Vec<usize> = [4096, 256, 64, 4096, 64, 128, 64, 2, 64, 256, 64, 64, 1]
            .iter()
            .flat_map(|&n| [n; 5])
            .collect();
        for lens in [
            vec![4096, 4096, 256, 256, 128, 64, 64, 64, 64, 64, 2, 1],
            batch,
            vec![0, 3, 0],
            vec![0; 9],
            vec![7],
            vec![5, 9, 1, 9, 300, 2],
            vec![13; 11],
            vec![17, 17, 17, 8, 8, 8, 8],
        ] {
            let chains: Vec<Vec<f32>> = lens
                .iter()
                .map(|&n| (0..n).map(|_| value(&mut rng)).collect())
                .collect();
            let views: Vec<&[f32]> = chains.iter().map(|c| &c[..]).collect();
            for vectors in [false, vectors_available()] {
                let got = sums_at(&views, vectors);
                for (c, g) in chains.iter().zip(&got) {
                    let want = c.iter().map(|&x| (x as f64) * (x as f64)).sum::<f64>();
                    assert_eq!(
                        g.to_bits(),
                        want.to_bits(),
                        "a chain of {} (vectors {vectors})",
                        c.len()
                    );
                }
            }
        }
    }
}
