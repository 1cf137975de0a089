//! The vector registers the dense layer's hot loops (and Adam's lane step and the host forward
//! pass) are compiled for: 8 f32s (AVX2 with FMA) or 16 (AVX-512). Every operation of those loops
//! is element by element (the products' chains of fused multiply-adds run along k within one
//! element of C; the tanh is a function of one input; Adam's step is one element's arithmetic;
//! the host pass's rounded products and sums run along i within one output), so the width
//! decides how many elements share an instruction, never a bit of a result. The tests compare
//! every width the CPU has.

/// A register width this CPU has. Only [`Width::available`] makes one, after testing the CPU, so
/// safe code cannot hold a width its CPU lacks: holding one is what lets [`Width::compiled`] run
/// code compiled for it, safely.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Width(Registers);

/// The registers a [`Width`] stands for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Registers {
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
                widths.push(Width(Registers::Avx2));
                if has!("avx512f") && has!("avx512vl") && has!("avx512dq") && has!("avx512bw") {
                    widths.push(Width(Registers::Avx512));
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

    pub(crate) fn registers(self) -> Registers {
        self.0
    }

    /// `body`, compiled for these registers: it is inlined into a function whose code may use
    /// them and their instructions (a portable loop then vectorises to the width). Nothing is
    /// fused that the body does not ask for (Rust never contracts a product and a sum into a
    /// fused multiply-add), so an element-by-element body gives the same bits at every width.
    ///
    /// Pass the body as `#[inline(always)] || …`: a closure left to LLVM's choice may stay a
    /// function of its own, compiled without the width's features (its `mul_add`s then libm
    /// calls), and the same bits come several times slower (BENCHMARKS.md, session 28).
    #[inline(always)]
    pub(crate) fn compiled<R>(self, body: impl FnOnce() -> R) -> R {
        #[cfg(target_arch = "x86_64")]
        match self.0 {
            // SAFETY: a Width is made only by `available`, on a CPU with these features.
            Registers::Avx2 => unsafe { in_avx2(body) },
            // SAFETY: as above.
            Registers::Avx512 => unsafe { in_avx512(body) },
        }
        #[cfg(not(target_arch = "x86_64"))]
        body()
    }
}

/// `body` compiled for AVX alone (no AVX2, no FMA), where the CPU has AVX; `None`, `body` not
/// run, where it has not. The body is passed as to [`Width::compiled`]. Code with no fused multiply-add (the host pass) runs so on CPUs with
/// AVX but no [`Width`] (Sandy Bridge, Ivy Bridge).
#[inline(always)]
pub(crate) fn avx_compiled<R>(body: impl FnOnce() -> R) -> Option<R> {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (tested just above).
        return Some(unsafe { in_avx(body) });
    }
    let _ = body;
    None
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn in_avx<R>(body: impl FnOnce() -> R) -> R {
    body()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn in_avx2<R>(body: impl FnOnce() -> R) -> R {
    body()
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
fn in_avx512<R>(body: impl FnOnce() -> R) -> R {
    body()
}

/// One register of f32s and the operations the products' tiles take on it. Each method is
/// inlined into a function compiled for its width, where its intrinsic is then inlined too.
///
/// Safety, of every method: the code it is inlined into is compiled for the register's width,
/// on a CPU that has it (a [`Width`] of those registers). A load or store also needs its floats
/// to exist: `W` from `p` (`load`, `store`), the mask's first lanes (`load_first`,
/// `store_first`), one (`splat`).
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

/// out[k][j] = r[j][k]: 8 × 8 f32s in AVX registers turned about their diagonal, by shuffles.
/// Safety: its caller is compiled for AVX or wider, on a CPU that has it. It is inlined into
/// that code (`#[inline(always)]`, which a `#[target_feature]` function may not be): as a
/// function of its own, LLVM left it a call from the host pass, its registers passed through
/// memory.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
pub(crate) unsafe fn turn_8x8(r: [std::arch::x86_64::__m256; 8]) -> [std::arch::x86_64::__m256; 8] {
    use std::arch::x86_64::*;
    let t0 = _mm256_unpacklo_ps(r[0], r[1]);
    let t1 = _mm256_unpackhi_ps(r[0], r[1]);
    let t2 = _mm256_unpacklo_ps(r[2], r[3]);
    let t3 = _mm256_unpackhi_ps(r[2], r[3]);
    let t4 = _mm256_unpacklo_ps(r[4], r[5]);
    let t5 = _mm256_unpackhi_ps(r[4], r[5]);
    let t6 = _mm256_unpacklo_ps(r[6], r[7]);
    let t7 = _mm256_unpackhi_ps(r[6], r[7]);
    let u0 = _mm256_shuffle_ps::<0x44>(t0, t2);
    let u1 = _mm256_shuffle_ps::<0xEE>(t0, t2);
    let u2 = _mm256_shuffle_ps::<0x44>(t1, t3);
    let u3 = _mm256_shuffle_ps::<0xEE>(t1, t3);
    let u4 = _mm256_shuffle_ps::<0x44>(t4, t6);
    let u5 = _mm256_shuffle_ps::<0xEE>(t4, t6);
    let u6 = _mm256_shuffle_ps::<0x44>(t5, t7);
    let u7 = _mm256_shuffle_ps::<0xEE>(t5, t7);
    [
        _mm256_permute2f128_ps::<0x20>(u0, u4),
        _mm256_permute2f128_ps::<0x20>(u1, u5),
        _mm256_permute2f128_ps::<0x20>(u2, u6),
        _mm256_permute2f128_ps::<0x20>(u3, u7),
        _mm256_permute2f128_ps::<0x31>(u0, u4),
        _mm256_permute2f128_ps::<0x31>(u1, u5),
        _mm256_permute2f128_ps::<0x31>(u2, u6),
        _mm256_permute2f128_ps::<0x31>(u3, u7),
    ]
}

#[cfg(all(test, target_arch = "x86_64"))]
mod turn_tests {
    use super::turn_8x8;
    use std::arch::x86_64::*;

    /// The turn puts place k of register j at place j of register k.
    #[test]
    fn turn_8x8_turns_about_the_diagonal() {
        if !std::arch::is_x86_feature_detected!("avx") {
            return;
        }
        let m: Vec<f32> = (0..64).map(|x| x as f32).collect();
        let mut turned = [0.0f32; 64];
        // SAFETY: the CPU has AVX (checked above); every load and store is 8 of the 64 floats.
        unsafe {
            let mut rows = [_mm256_setzero_ps(); 8];
            for (j, r) in rows.iter_mut().enumerate() {
                *r = _mm256_loadu_ps(m.as_ptr().add(8 * j));
            }
            for (k, r) in turn_8x8(rows).iter().enumerate() {
                _mm256_storeu_ps(turned.as_mut_ptr().add(8 * k), *r);
            }
        }
        for k in 0..8 {
            for j in 0..8 {
                assert_eq!(turned[8 * k + j], m[8 * j + k]);
            }
        }
    }
}
