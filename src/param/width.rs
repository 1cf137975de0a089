//! The vector registers the dense layer's hot loops (and Adam's lane step and the host forward
//! pass) are compiled for: 8 f32s (AVX2 with FMA) or 16 (AVX-512). Every operation of those loops
//! is element by element (the products' chains of fused multiply-adds run along k within one
//! element of C; the tanh is a function of one input; Adam's step is one element's arithmetic;
//! the host pass's rounded products and sums run along i within one output), so the width
//! decides how many elements share an instruction, never a bit of a result. The tests compare
//! every width the CPU has.

/// A register width of the CPU's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Width {
    /// 256-bit registers: AVX2 and FMA.
    Avx2,
    /// 512-bit registers: AVX-512 F, VL, DQ and BW (x86-64-v4), with AVX2 and FMA.
    Avx512,
}

impl Width {
    /// The widest this CPU has, tested once per process; `None` without AVX2 and FMA.
    pub(crate) fn widest() -> Option<Width> {
        static WIDEST: std::sync::OnceLock<Option<Width>> = std::sync::OnceLock::new();
        *WIDEST.get_or_init(|| Width::available().last().copied())
    }

    /// Every width this CPU has, narrowest first.
    pub(crate) fn available() -> Vec<Width> {
        let mut widths = Vec::new();
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            if has!("avx2") && has!("fma") {
                widths.push(Width::Avx2);
                if has!("avx512f") && has!("avx512vl") && has!("avx512dq") && has!("avx512bw") {
                    widths.push(Width::Avx512);
                }
            }
        }
        widths
    }

    /// Plain code (`None`) and every width this CPU has: the code paths a test compares.
    #[cfg(test)]
    pub(crate) fn paths() -> Vec<Option<Width>> {
        std::iter::once(None)
            .chain(Width::available().into_iter().map(Some))
            .collect()
    }
}

/// One register of f32s and the operations the products' tiles take on it. Each method is
/// inlined into a function compiled for its width, where its intrinsic is then inlined too.
#[cfg(target_arch = "x86_64")]
pub(super) trait Lanes: Copy {
    /// f32s a register.
    const W: usize;
    /// Which of the first lanes a partial load or store touches.
    type Mask: Copy;
    unsafe fn zero() -> Self;
    unsafe fn load(p: *const f32) -> Self;
    unsafe fn store(self, p: *mut f32);
    /// The first lanes of `mask` from `p` (the others 0, never read).
    unsafe fn load_first(p: *const f32, mask: Self::Mask) -> Self;
    /// The first lanes of `mask` to `p` (the others never written).
    unsafe fn store_first(self, p: *mut f32, mask: Self::Mask);
    /// *p in every lane.
    unsafe fn splat(p: *const f32) -> Self;
    /// a·b + c, rounded once.
    unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self;
    unsafe fn add(self, other: Self) -> Self;
    unsafe fn mul(self, other: Self) -> Self;
    /// The first `w` lanes, w in 0..W.
    unsafe fn first(w: usize) -> Self::Mask;
}

#[cfg(target_arch = "x86_64")]
mod x86 {
    use super::Lanes;
    use std::arch::x86_64::*;

    impl Lanes for __m256 {
        const W: usize = 8;
        type Mask = __m256i;
        #[inline(always)]
        unsafe fn zero() -> Self {
            _mm256_setzero_ps()
        }
        #[inline(always)]
        unsafe fn load(p: *const f32) -> Self {
            _mm256_loadu_ps(p)
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f32) {
            _mm256_storeu_ps(p, self)
        }
        #[inline(always)]
        unsafe fn load_first(p: *const f32, mask: __m256i) -> Self {
            _mm256_maskload_ps(p, mask)
        }
        #[inline(always)]
        unsafe fn store_first(self, p: *mut f32, mask: __m256i) {
            _mm256_maskstore_ps(p, mask, self)
        }
        #[inline(always)]
        unsafe fn splat(p: *const f32) -> Self {
            _mm256_broadcast_ss(&*p)
        }
        #[inline(always)]
        unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self {
            _mm256_fmadd_ps(a, b, c)
        }
        #[inline(always)]
        unsafe fn add(self, other: Self) -> Self {
            _mm256_add_ps(self, other)
        }
        #[inline(always)]
        unsafe fn mul(self, other: Self) -> Self {
            _mm256_mul_ps(self, other)
        }
        #[inline(always)]
        unsafe fn first(w: usize) -> __m256i {
            _mm256_cmpgt_epi32(_mm256_set1_epi32(w as i32), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7))
        }
    }

    impl Lanes for __m512 {
        const W: usize = 16;
        type Mask = __mmask16;
        #[inline(always)]
        unsafe fn zero() -> Self {
            _mm512_setzero_ps()
        }
        #[inline(always)]
        unsafe fn load(p: *const f32) -> Self {
            _mm512_loadu_ps(p)
        }
        #[inline(always)]
        unsafe fn store(self, p: *mut f32) {
            _mm512_storeu_ps(p, self)
        }
        #[inline(always)]
        unsafe fn load_first(p: *const f32, mask: __mmask16) -> Self {
            _mm512_maskz_loadu_ps(mask, p)
        }
        #[inline(always)]
        unsafe fn store_first(self, p: *mut f32, mask: __mmask16) {
            _mm512_mask_storeu_ps(p, mask, self)
        }
        #[inline(always)]
        unsafe fn splat(p: *const f32) -> Self {
            _mm512_set1_ps(*p)
        }
        #[inline(always)]
        unsafe fn mul_add(a: Self, b: Self, c: Self) -> Self {
            _mm512_fmadd_ps(a, b, c)
        }
        #[inline(always)]
        unsafe fn add(self, other: Self) -> Self {
            _mm512_add_ps(self, other)
        }
        #[inline(always)]
        unsafe fn mul(self, other: Self) -> Self {
            _mm512_mul_ps(self, other)
        }
        #[inline(always)]
        unsafe fn first(w: usize) -> __mmask16 {
            ((1u32 << w) - 1) as __mmask16
        }
    }
}
