//! Whether every float of a slice is finite, by integer bits in vector registers.

use super::width::Width;

/// No NaN and no ±∞ among `x`: an exponent of all ones in none of them. The test is one of
/// integer bits, OR-ed over the slice, so it runs in vector registers (an `all` over
/// `f32::is_finite` stops at the first failure and goes one float at a time).
pub fn all_finite(x: &[f32]) -> bool {
    match Width::widest() {
        Some(width) => width.compiled(
            #[inline(always)]
            || all_finite_plain(x),
        ),
        None => all_finite_plain(x),
    }
}

#[inline(always)]
pub(crate) fn all_finite_plain(x: &[f32]) -> bool {
    const EXPONENT: u32 = 0x7f80_0000;
    let not_finite = |v: &f32| ((v.to_bits() & EXPONENT) == EXPONENT) as u32;
    let mut any = [0u32; 16];
    let chunks = x.chunks_exact(16);
    let tail = chunks.remainder().iter().fold(0, |any, v| any | not_finite(v));
    for chunk in chunks {
        for (a, v) in any.iter_mut().zip(chunk) {
            *a |= not_finite(v);
        }
    }
    any.iter().fold(tail, |a, &b| a | b) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `all_finite` is `all(f32::is_finite)`, in vectors and without: true for every finite float (±0,
    /// subnormals, ±MAX), false when one NaN or ±∞ is anywhere in the slice, in a whole chunk or the
    /// tail.
    #[test]
    fn all_finite_is_all_is_finite() {
        let finite = [
            0.0f32,
            -0.0,
            1.0,
            -2.5,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            1e-45,
            -1e-45,
        ];
        let mut x: Vec<f32> = (0..37).map(|i| finite[i % finite.len()]).collect();
        let checks: [fn(&[f32]) -> bool; 2] = [all_finite, all_finite_plain];
        for check in checks {
            assert!(check(&x));
            assert!(check(&[]));
            for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, -f32::NAN] {
                for at in [0, 15, 16, 31, 32, 36] {
                    let keep = x[at];
                    x[at] = bad;
                    assert!(!check(&x), "{bad} at {at}");
                    x[at] = keep;
                }
            }
        }
    }
}
