//! The host pass's narrow tail (a layer's last 1–8 outputs of up to eight rows): its rows
//! turned by AVX registers and its sums formed eight rows to a register, each output a rounded
//! product and a rounded sum per term in order, as the scalar code forms it.

/// Rows whose narrow tails `HostLayer::affine` sums side by side, one register of 8 outputs
/// each: a network's head (one output per action, or one value) is a single chain of dependent
/// sums per row, so rows are what can overlap.
pub(crate) const TAIL_ROWS: usize = 8;

/// a_t[i][r] = a[r·d_in + i] for the (at most [`TAIL_ROWS`]) rows of `a`: eight whole rows
/// eight columns at a time by a turn of AVX registers (a loop of single floats compiles to
/// scatters), anything else float by float.
#[inline(always)]
pub(crate) fn turn_rows(a: &[f32], d_in: usize, a_t: &mut [[f32; TAIL_ROWS]]) {
    let rows = a.len() / d_in.max(1);
    debug_assert!(rows <= TAIL_ROWS && a_t.len() == d_in);
    let mut from = 0;
    #[cfg(target_arch = "x86_64")]
    if rows == TAIL_ROWS && std::arch::is_x86_feature_detected!("avx") {
        from = d_in / 8 * 8;
        for i0 in (0..from).step_by(8) {
            // SAFETY: the CPU has AVX (checked above); each load is 8 floats of a row of `a`
            // (i0 + 8 ≤ d_in), each store one whole [f32; 8] of `a_t`.
            unsafe {
                use std::arch::x86_64::*;
                let mut r = [_mm256_setzero_ps(); TAIL_ROWS];
                for (row, r) in r.iter_mut().enumerate() {
                    *r = _mm256_loadu_ps(a[row * d_in + i0..][..8].as_ptr());
                }
                for (k, column) in crate::kernels::width::turn_8x8(r).into_iter().enumerate() {
                    _mm256_storeu_ps(a_t[i0 + k].as_mut_ptr(), column);
                }
            }
        }
    }
    for r in 0..rows {
        for (i, a_i) in a_t.iter_mut().enumerate().skip(from) {
            a_i[r] = a[r * d_in + i];
        }
    }
}

/// sums[j][r] += a_t[i][r]·w_tail[i][j] over i in order, for the first `width` outputs j; with
/// `skip_zeros`, an a of 0 adds nothing.
#[inline(always)]
pub(crate) fn sum_group(
    a_t: &[[f32; 8]],
    w_tail: &[[f32; 8]],
    sums: &mut [[f32; 8]; 8],
    width: usize,
    skip_zeros: bool,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above).
        unsafe {
            match width {
                1 => sum_group_avx::<1>(a_t, w_tail, sums, skip_zeros),
                2 => sum_group_avx::<2>(a_t, w_tail, sums, skip_zeros),
                3 => sum_group_avx::<3>(a_t, w_tail, sums, skip_zeros),
                4 => sum_group_avx::<4>(a_t, w_tail, sums, skip_zeros),
                _ => sum_group_avx::<8>(a_t, w_tail, sums, skip_zeros),
            }
        }
        return;
    }
    sum_group_plain(a_t, w_tail, sums, width, skip_zeros);
}

/// [`sum_group`] one place at a time.
#[inline(always)]
pub(crate) fn sum_group_plain(
    a_t: &[[f32; 8]],
    w_tail: &[[f32; 8]],
    sums: &mut [[f32; 8]; 8],
    width: usize,
    skip_zeros: bool,
) {
    for (a_i, w_i) in a_t.iter().zip(w_tail) {
        for (s, &w) in sums.iter_mut().zip(w_i).take(width) {
            for (s, &ai) in s.iter_mut().zip(a_i) {
                if !(skip_zeros && ai == 0.0) {
                    *s += ai * w;
                }
            }
        }
    }
}

/// [`sum_group`] for `W` outputs, each a register of the group's 8 rows: a rounded product and
/// a rounded sum per place (no fused multiply-add), a blend keeping the old sum where a is 0.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn sum_group_avx<const W: usize>(a_t: &[[f32; 8]], w_tail: &[[f32; 8]], sums: &mut [[f32; 8]; 8], skip_zeros: bool) {
    use std::arch::x86_64::*;
    let load = |p: &[f32; 8]| {
        // SAFETY: the pointer is to one whole [f32; 8], 8 floats.
        unsafe { _mm256_loadu_ps(p.as_ptr()) }
    };
    let mut acc = [_mm256_setzero_ps(); W];
    for (acc, s) in acc.iter_mut().zip(sums.iter()) {
        *acc = load(s);
    }
    let zero = _mm256_setzero_ps();
    for (a_i, w_i) in a_t.iter().zip(w_tail) {
        let a = load(a_i);
        let zeros = if skip_zeros {
            _mm256_cmp_ps::<_CMP_EQ_OQ>(a, zero)
        } else {
            zero
        };
        for (acc, w) in acc.iter_mut().zip(w_i) {
            let sum = _mm256_add_ps(*acc, _mm256_mul_ps(a, _mm256_broadcast_ss(w)));
            *acc = _mm256_blendv_ps(sum, *acc, zeros);
        }
    }
    for (acc, s) in acc.iter().zip(sums.iter_mut()) {
        // SAFETY: as the loads'.
        unsafe { _mm256_storeu_ps(s.as_mut_ptr(), *acc) };
    }
}
