//! The dense layer's products, C = A·B in f32, with matrixmultiply's bits, by register tiles read
//! in place from A and B.
//!
//! matrixmultiply's sgemm, which burn-ndarray's matmul and ndarray's `general_mat_mul` call,
//! forms each element of C the same way whatever the shapes and strides: for each block of
//! [`KC`] terms along k, one accumulator from +0 takes fma(a_ik, b_kj) for k in order (its
//! FMA/AVX2 kernel); the first block is stored, later ones are added to C. It first packs A and
//! B into panels of 8 rows and 8 columns, and computes whole 8 × 8 tiles: the dense layers' 2- and
//! 1-column heads fill a quarter and an eighth of them, and packing is a tenth of a PPO run.
//! Here the same chain of fused multiply-adds is taken for each element, by tiles of 6 rows × 2
//! registers of columns (8 rows × 1 register for narrower products, 2 × 4 for one or two rows),
//! A's elements broadcast from where they are and B's rows loaded in place; a product of fewer
//! than 8 columns is computed transposed. A register is 8 columns (AVX2) or 16 (AVX-512, where
//! the CPU has it: [`Width`]); only which elements share an instruction changes with it. So the
//! products are the same f32s bit for bit (tested against `general_mat_mul` on every shape and
//! layout the learners give it, in every width the CPU has), where matrixmultiply itself would
//! run its FMA kernel: elsewhere [`products`] calls `general_mat_mul`.
//!
//! Safety of the `unsafe fn`s here, all private: they walk raw pointers by strides, and every
//! one asks the same of its caller, said once here. The CPU has the registers the code is
//! compiled for (a [`Width`] was tested, or `S` is its register); `a` and `b` (with their
//! strides) address the m × k and k × n elements of live arrays; `c` (row stride ldc) addresses
//! m × n writable floats that nothing else touches meanwhile, and `scale`, where not null, m × n
//! readable ones in C's layout. Each function's own line adds what it asks beyond that.

use super::mirror::{fused_kernel, KC};
#[cfg(target_arch = "x86_64")]
use super::width::turn_8x8;
#[cfg(target_arch = "x86_64")]
use super::width::Lanes;
#[cfg(target_arch = "x86_64")]
use super::width::Registers;
use super::width::Width;
use ndarray::linalg::general_mat_mul;
#[cfg(test)]
use ndarray::Array2;
use ndarray::{Array3, ArrayView2, ArrayView3, Axis};

/// The run of terms each tile takes at a time within the first block.
const KB: usize = 64;

/// Where a tile's accumulators start, and where they go.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Start {
    /// From +0, stored: the first run of the first block.
    Zero,
    /// From C, stored: a later run of the first block, going on with its chains.
    Go,
    /// From +0, added to C: a later block of [`KC`] terms.
    Block,
}

/// C = A·B by `width`'s tiles, a fresh array in standard layout.
#[cfg(test)]
fn product(width: Width, a: ArrayView2<'_, f32>, b: ArrayView2<'_, f32>) -> Array2<f32> {
    let p = products_at(Some(width), a.insert_axis(Axis(0)), b.insert_axis(Axis(0)), None);
    p.index_axis_move(Axis(0), 0)
}

/// C_l = A_l·B_l for each lane l of A [K, m, k] and B [K, k, n], into one fresh [K, m, n]
/// array in standard layout.
pub(crate) fn products(a: ArrayView3<'_, f32>, b: ArrayView3<'_, f32>) -> Array3<f32> {
    products_at(Width::widest(), a, b, None)
}

/// [`products`] ⊙ S, S [K, m, n]: each element multiplied by S's as it is stored, one f32
/// product, the bits of a pass of its own after the products (a pass that cost more than the
/// products of a 64-wide layer's rows).
pub(crate) fn products_times(a: ArrayView3<'_, f32>, b: ArrayView3<'_, f32>, s: ArrayView3<'_, f32>) -> Array3<f32> {
    products_at(Width::widest(), a, b, Some(s))
}

/// [`products`] by tiles of `width`'s registers, times `scale` where given.
fn products_at(
    width: Option<Width>,
    a: ArrayView3<'_, f32>,
    b: ArrayView3<'_, f32>,
    scale: Option<ArrayView3<'_, f32>>,
) -> Array3<f32> {
    let (lanes, m, k) = a.dim();
    let n = b.dim().2;
    assert_eq!(
        (b.dim().0, b.dim().1),
        (lanes, k),
        "products of shapes that do not go together"
    );
    if let Some(s) = &scale {
        assert_eq!(s.dim(), (lanes, m, n), "a scale of the products' shape");
    }
    let width = match width {
        Some(width) if fused_kernel() && m > 0 && k > 0 && n > 0 => width,
        _ => {
            let mut c = Array3::<f32>::zeros((lanes, m, n));
            for (mut c, (a, b)) in c.outer_iter_mut().zip(a.outer_iter().zip(b.outer_iter())) {
                general_mat_mul(1.0, &a, &b, 0.0, &mut c);
            }
            if let Some(s) = scale {
                c *= &s;
            }
            return c;
        }
    };
    // The tiles read S in rows of n; another layout is multiplied in afterwards.
    let (in_tiles, after) = match scale {
        Some(s) if s.is_standard_layout() => (Some(s), None),
        s => (None, s),
    };
    let size = m * n;
    let mut c: Vec<f32> = Vec::with_capacity(lanes * size);
    let mut scratch = Scratch::default();
    for (l, (a, b)) in a.outer_iter().zip(b.outer_iter()).enumerate() {
        let scale = in_tiles
            .as_ref()
            .map_or(std::ptr::null(), |s| s.index_axis(Axis(0), l).as_ptr());
        // SAFETY: `width` is one the CPU has; lane l's m × n elements lie within the capacity,
        // and the tiles write each of them; the scale's lane is m × n floats in rows of n.
        unsafe {
            let c = c.as_mut_ptr().add(l * size);
            tiles_at(width, Operands { a, b, c, scale }, &mut scratch)
        };
    }
    // SAFETY: every lane wrote its m·n elements.
    unsafe { c.set_len(lanes * size) };
    let mut c = Array3::from_shape_vec((lanes, m, n), c).expect("lanes × m × n elements");
    if let Some(s) = after {
        c *= &s;
    }
    c
}

/// [`tiles`] in `width`'s registers. Safety: the operands as the module's (the width is the CPU's).
#[cfg(target_arch = "x86_64")]
unsafe fn tiles_at(width: Width, operands: Operands<'_>, scratch: &mut Scratch) {
    match width.registers() {
        Registers::Avx2 => tiles_avx2(operands, scratch),
        Registers::Avx512 => tiles_avx512(operands, scratch),
    }
}

/// One lane's A and B, where its C goes, and its scale S (null for none) in C's layout.
struct Operands<'a> {
    a: ArrayView2<'a, f32>,
    b: ArrayView2<'a, f32>,
    c: *mut f32,
    scale: *const f32,
}

/// [`tiles`] in AVX2's registers. Safety: the module's, with AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn tiles_avx2(o: Operands<'_>, scratch: &mut Scratch) {
    tiles::<__m256>(o.a, o.b, o.c, o.scale, scratch)
}

/// [`tiles`] in AVX-512's registers. Safety: the module's, with x86-64-v4's AVX-512.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx512dq,avx512bw,avx2,fma")]
unsafe fn tiles_avx512(o: Operands<'_>, scratch: &mut Scratch) {
    tiles::<__m512>(o.a, o.b, o.c, o.scale, scratch)
}

/// C = A·B into `c` (m × n, row-major, every element written): A's elements broadcast from any
/// strides, B's rows in place where their elements are contiguous, else from a contiguous copy.
/// A product of fewer than 8 columns is computed as Cᵀ = Bᵀ·Aᵀ, whose rows are A's columns (in
/// place where they are contiguous, else from A transposed): the same products of the same
/// pairs, summed in the same order. Safety: the module's, inlined into code compiled for `S`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn tiles<S: Lanes>(
    a: ArrayView2<'_, f32>,
    b: ArrayView2<'_, f32>,
    c: *mut f32,
    scale: *const f32,
    scratch: &mut Scratch,
) {
    let ((m, k), n) = (a.dim(), b.dim().1);
    let (a, b) = (Matrix::of(&a), Matrix::of(&b));
    if n < 8 && m >= 8 && (a.rs == 1 || a.cs == 1) {
        // Cᵀ [n × m] = Bᵀ·Aᵀ, whose rows are A's columns: in place where A's columns are
        // contiguous (a weight gradient xᵀ·∂z), else from A transposed (a narrow head's x·W,
        // where one broadcast a multiply-add would halve the rate).
        let mut a_t = std::mem::take(&mut scratch.a);
        let at = if a.rs == 1 {
            a.t()
        } else {
            let rs = transpose(a, m, k, &mut a_t);
            Matrix {
                ptr: a_t.as_ptr(),
                rs,
                cs: 1,
            }
        };
        let mut t = std::mem::take(&mut scratch.transposed);
        t.clear();
        t.reserve(n * m);
        gemm::<S>((n, k, m), b.t(), at, t.as_mut_ptr(), m, std::ptr::null(), scratch);
        t.set_len(n * m);
        for i in 0..m {
            for j in 0..n {
                let cij = t[j * m + i];
                *c.add(i * n + j) = if scale.is_null() {
                    cij
                } else {
                    cij * *scale.add(i * n + j)
                };
            }
        }
        scratch.transposed = t;
        scratch.a = a_t;
        return;
    }
    gemm::<S>((m, k, n), a, b, c, n, scale, scratch);
}

/// Buffers that outlive one product: A transposed, B's rows made contiguous (and its last
/// columns padded to a register), and a narrow product's Cᵀ.
#[derive(Default)]
struct Scratch {
    a: Vec<f32>,
    b: Vec<f32>,
    tail: Vec<f32>,
    transposed: Vec<f32>,
}

/// A matrix's first element and its row and column strides, in elements.
#[derive(Clone, Copy)]
struct Matrix {
    ptr: *const f32,
    rs: isize,
    cs: isize,
}

impl Matrix {
    fn of(v: &ArrayView2<'_, f32>) -> Matrix {
        let s = v.strides();
        Matrix {
            ptr: v.as_ptr(),
            rs: s[0],
            cs: s[1],
        }
    }

    /// The transposed view: rows and columns swapped.
    fn t(self) -> Matrix {
        Matrix {
            rs: self.cs,
            cs: self.rs,
            ..self
        }
    }

    /// Element (i, j). Safety: (i, j) is within the matrix.
    unsafe fn at(self, i: usize, j: usize) -> *const f32 {
        self.ptr.offset(i as isize * self.rs + j as isize * self.cs)
    }
}

/// Columns j0..j0 + w (w ≤ width) of B's k rows into `out`, `width` floats a row, zeros after w.
/// Safety: B has k rows and at least j0 + w columns.
unsafe fn pad(b: Matrix, k: usize, j0: usize, w: usize, width: usize, out: &mut Vec<f32>) {
    out.clear();
    out.reserve(k * width);
    let dst = out.as_mut_ptr();
    for kk in 0..k {
        for j in 0..width {
            *dst.add(kk * width + j) = if j < w { *b.at(kk, j0 + j) } else { 0.0 };
        }
    }
    out.set_len(k * width);
}

/// B's k × n elements into `out`, rows contiguous: read along B's smaller stride. Safety: B
/// has k × n elements.
unsafe fn contiguous(b: Matrix, k: usize, n: usize, out: &mut Vec<f32>) {
    out.clear();
    out.reserve(k * n);
    let dst = out.as_mut_ptr();
    if b.cs.unsigned_abs() <= b.rs.unsigned_abs() {
        for kk in 0..k {
            for j in 0..n {
                *dst.add(kk * n + j) = *b.at(kk, j);
            }
        }
    } else {
        for j in 0..n {
            for kk in 0..k {
                *dst.add(kk * n + j) = *b.at(kk, j);
            }
        }
    }
    out.set_len(k * n);
}

/// A [m × k, rows contiguous] transposed into `out`, k rows of m floats each, by 8 × 8 blocks of
/// AVX shuffles (the edges element by element); its row stride, returned, is m + 16, so that a
/// block's eight stores do not fall in the same few L1 sets (at a stride of 1 KB they did: half
/// the speed). Safety: A has m × k elements, its rows contiguous; the CPU has AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn transpose(a: Matrix, m: usize, k: usize, out: &mut Vec<f32>) -> isize {
    let ld = m + 16;
    out.clear();
    out.reserve(ld * k);
    let dst = out.as_mut_ptr();
    let (m8, k8) = (m / 8 * 8, k / 8 * 8);
    for i0 in (0..m8).step_by(8) {
        for k0 in (0..k8).step_by(8) {
            let mut r = [_mm256_setzero_ps(); 8];
            for (i, r) in r.iter_mut().enumerate() {
                *r = _mm256_loadu_ps(a.at(i0 + i, k0));
            }
            let columns = turn_8x8(r);
            for (j, column) in columns.into_iter().enumerate() {
                _mm256_storeu_ps(dst.add((k0 + j) * ld + i0), column);
            }
        }
    }
    for i in 0..m {
        let from = if i < m8 { k8 } else { 0 };
        for kk in from..k {
            *dst.add(kk * ld + i) = *a.at(i, kk);
        }
    }
    // The 16 floats after each row's m are never read, but zeros, so every float is written.
    for kk in 0..k {
        for p in m..ld {
            *dst.add(kk * ld + p) = 0.0;
        }
    }
    out.set_len(ld * k);
    ld as isize
}

#[cfg(not(target_arch = "x86_64"))]
unsafe fn tiles_at(_: Width, _: Operands<'_>, _: &mut Scratch) {
    unreachable!("fused_kernel is false off x86_64")
}

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::{__m256, __m512, _mm256_loadu_ps, _mm256_setzero_ps, _mm256_storeu_ps};

/// C [m × n, row stride ldc] = A·B, in blocks of [`KC`] along k as sgemm: the first stored, the
/// others added; times S (rows of stride ldc) as the last run stores it, where `scale` is not
/// null. B's rows are read in place where contiguous (else from a copy), its last columns short
/// of a register from a padded copy. Safety: the module's, inlined into code compiled for `S`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn gemm<S: Lanes>(
    (m, k, n): (usize, usize, usize),
    a: Matrix,
    b: Matrix,
    c: *mut f32,
    ldc: usize,
    scale: *const f32,
    scratch: &mut Scratch,
) {
    let mut copy = std::mem::take(&mut scratch.b);
    let b = if b.cs == 1 {
        b
    } else {
        contiguous(b, k, n, &mut copy);
        Matrix {
            ptr: copy.as_ptr(),
            rs: n as isize,
            cs: 1,
        }
    };
    let mut tail = std::mem::take(&mut scratch.tail);
    let (full, w_tail) = (n / S::W * S::W, n % S::W);
    let mask = S::first(w_tail);
    // Within the first block, in runs of KB terms: each element's chain goes on from the value
    // the run before stored in C (a store and a load change no bits), so that a run's B rows
    // and A columns stay in L1.
    let mut k0 = 0;
    while k0 < k {
        let block_end = if k0 < KC { KC.min(k) } else { (k0 + KC).min(k) };
        let kc = if k0 < KC {
            KB.min(block_end - k0)
        } else {
            block_end - k0
        };
        let start = if k0 == 0 {
            Start::Zero
        } else if k0 < KC {
            Start::Go
        } else {
            Start::Block
        };
        if w_tail != 0 {
            pad(Matrix { ptr: b.at(k0, 0), ..b }, kc, full, w_tail, S::W, &mut tail);
        }
        let last = k0 + kc == k;
        let panel = |b: *const f32, rsb: isize, j: usize| Panel::<S> {
            kc,
            a: Matrix { ptr: a.at(0, k0), ..a },
            b,
            rsb,
            c: c.add(j),
            ldc,
            scale: if last && !scale.is_null() {
                scale.add(j)
            } else {
                std::ptr::null()
            },
            start,
            mask,
        };
        let mut j = 0;
        // One or two rows (a bias gradient 1ᵀ·∂z): four vectors a tile, for 4 to 8 chains.
        while m <= 2 && j + 4 * S::W <= full {
            rows::<S, 4, false>(m, &panel(b.at(k0, j), b.rs, j));
            j += 4 * S::W;
        }
        while j + 2 * S::W <= full {
            rows::<S, 2, false>(m, &panel(b.at(k0, j), b.rs, j));
            j += 2 * S::W;
        }
        if j < full {
            rows::<S, 1, false>(m, &panel(b.at(k0, j), b.rs, j));
        }
        if w_tail != 0 {
            rows::<S, 1, true>(m, &panel(tail.as_ptr(), S::W as isize, full));
        }
        k0 += kc;
    }
    scratch.b = copy;
    scratch.tail = tail;
}

/// One column panel of C: 1, 2 or 4 registers of columns over kc terms, for all rows; a masked
/// panel stores only its first columns (its B is padded to a register).
#[cfg(target_arch = "x86_64")]
struct Panel<S: Lanes> {
    kc: usize,
    a: Matrix,
    b: *const f32,
    rsb: isize,
    c: *mut f32,
    ldc: usize,
    /// S's element for C's first, in rows of ldc: null but in the last run, with a scale.
    scale: *const f32,
    start: Start,
    mask: S::Mask,
}

/// The panel's rows in tiles of `R` rows (8 for one vector, 6 for two, 2 for four: enough
/// independent chains to keep both FMA units busy), and the remainder in one smaller tile.
/// Safety: the module's for the panel's m rows, inlined into code compiled for `S`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn rows<S: Lanes, const V: usize, const MASKED: bool>(m: usize, p: &Panel<S>) {
    const fn tile_rows(v: usize) -> usize {
        match v {
            1 => 8,
            2 => 6,
            _ => 2,
        }
    }
    let r_max = tile_rows(V);
    let mut i = 0;
    while i < m {
        let r = r_max.min(m - i);
        let a = p.a.at(i, 0);
        let c = p.c.add(i * p.ldc);
        match r {
            1 => tile::<S, 1, V, MASKED>(p, a, c),
            2 => tile::<S, 2, V, MASKED>(p, a, c),
            3 => tile::<S, 3, V, MASKED>(p, a, c),
            4 => tile::<S, 4, V, MASKED>(p, a, c),
            5 => tile::<S, 5, V, MASKED>(p, a, c),
            6 => tile::<S, 6, V, MASKED>(p, a, c),
            7 => tile::<S, 7, V, MASKED>(p, a, c),
            _ => tile::<S, 8, V, MASKED>(p, a, c),
        }
        i += r;
    }
}

/// R rows × V vectors of C: each element's chain of fused multiply-adds in k order over the
/// panel's terms, from +0 or going on from C, stored or added to C ([`Start`]). Safety: the
/// module's for the tile's R rows at `a` and `c`, inlined into code compiled for `S`.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
unsafe fn tile<S: Lanes, const R: usize, const V: usize, const MASKED: bool>(p: &Panel<S>, a: *const f32, c: *mut f32) {
    let mut acc = [[S::zero(); V]; R];
    if p.start == Start::Go {
        for (r, acc) in acc.iter_mut().enumerate() {
            for (v, acc) in acc.iter_mut().enumerate() {
                let ptr = c.add(r * p.ldc + S::W * v);
                *acc = if MASKED && v == V - 1 {
                    S::load_first(ptr, p.mask)
                } else {
                    S::load(ptr)
                };
            }
        }
    }
    let (mut a, mut b) = (a, p.b);
    for _ in 0..p.kc {
        let mut bv = [S::zero(); V];
        for (v, bv) in bv.iter_mut().enumerate() {
            *bv = S::load(b.add(S::W * v));
        }
        for (r, acc) in acc.iter_mut().enumerate() {
            let av = S::splat(a.offset(r as isize * p.a.rs));
            for (acc, &bv) in acc.iter_mut().zip(&bv) {
                *acc = S::mul_add(av, bv, *acc);
            }
        }
        a = a.offset(p.a.cs);
        b = b.offset(p.rsb);
    }
    for (r, acc) in acc.iter().enumerate() {
        for (v, &acc) in acc.iter().enumerate() {
            let ptr = c.add(r * p.ldc + S::W * v);
            let masked = MASKED && v == V - 1;
            let value = if p.start != Start::Block {
                acc
            } else if masked {
                S::load_first(ptr, p.mask).add(acc)
            } else {
                S::load(ptr).add(acc)
            };
            let value = if p.scale.is_null() {
                value
            } else {
                // The tile's rows begin where its C does, counted from the panel's first.
                let at = p.scale.offset(c.offset_from(p.c)).add(r * p.ldc + S::W * v);
                value.mul(if masked { S::load_first(at, p.mask) } else { S::load(at) })
            };
            if masked {
                value.store_first(ptr, p.mask);
            } else {
                value.store(ptr);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ndarray::{s, Array};
    use rand::{RngExt, SeedableRng};

    fn random(rng: &mut rand::rngs::StdRng, shape: (usize, usize)) -> Array2<f32> {
        Array::from_shape_fn(shape, |_| {
            // Mixed magnitudes and signs, exact zeros among them: sums that round differently
            // in any other order.
            let x: f32 = rng.random_range(-1.0..1.0);
            if rng.random_range(0..10) == 0 {
                0.0
            } else {
                x * 2f32.powi(rng.random_range(-6..6))
            }
        })
    }

    fn reference(a: ArrayView2<'_, f32>, b: ArrayView2<'_, f32>) -> Array2<f32> {
        let mut c = Array2::zeros((a.dim().0, b.dim().1));
        general_mat_mul(1.0, &a, &b, 0.0, &mut c);
        c
    }

    fn assert_bits(got: &Array2<f32>, want: &Array2<f32>, what: &str) {
        assert_eq!(got.dim(), want.dim(), "{what}");
        for (g, w) in got.iter().zip(want) {
            assert_eq!(g.to_bits(), w.to_bits(), "{what}: {g:e} against {w:e}");
        }
    }

    /// Every shape a layer gives (1 to 300 rows, 1 to 64 columns, sums of 1 to 600 terms,
    /// across matrixmultiply's 256-term blocks) and every layout (A and B as stored or as
    /// transposed views, B with stride-2 rows), by every register width the CPU has, bit for
    /// bit against `general_mat_mul`.
    #[test]
    fn products_equal_general_mat_mul_bit_for_bit() {
        let widths = Width::available();
        if !fused_kernel() {
            return; // `products` is `general_mat_mul` itself here
        }
        let mut rng = rand::rngs::StdRng::seed_from_u64(11);
        let sizes = [1, 2, 3, 4, 5, 7, 8, 9, 15, 16, 17, 24, 31, 33, 40, 48, 64];
        let sums = [1, 2, 4, 5, 64, 255, 256, 257, 600];
        for &m in sizes.iter().chain(&[256, 300]) {
            for &n in &sizes {
                for &k in &sums {
                    if m * n * k > 3_000_000 {
                        continue;
                    }
                    let (a, at) = (random(&mut rng, (m, k)), random(&mut rng, (k, m)));
                    let (b, bt) = (random(&mut rng, (k, n)), random(&mut rng, (n, k)));
                    let wide = random(&mut rng, (k, 2 * n));
                    let b_strided = wide.slice(s![.., ..;2]);
                    for (a, an) in [(a.view(), "A"), (at.t(), "Aᵀ")] {
                        for (b, bn) in [(b.view(), "B"), (bt.t(), "Bᵀ"), (b_strided, "B strided")] {
                            let want = reference(a, b);
                            for &width in &widths {
                                let what = format!("{m} × {k} · {k} × {n}, {an}, {bn}, {width:?}");
                                assert_bits(&product(width, a, b), &want, &what);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The products times S as they are stored are the products, then multiplied by S, bit for
    /// bit: every width, narrow products (computed transposed), masked tails, sums across the
    /// first block's runs and later blocks, lanes, and S in another layout.
    #[test]
    fn products_times_a_scale_are_the_products_then_multiplied() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(13);
        let widths = Width::paths();
        for &(m, k, n) in &[
            (256, 64, 64),
            (40, 2, 64),
            (9, 300, 17),
            (256, 70, 5),
            (3, 600, 33),
            (1, 1, 1),
        ] {
            let lanes = 2;
            let a = Array3::from_shape_fn((lanes, m, k), |_| rng.random_range(-1.0f32..1.0));
            let b = Array3::from_shape_fn((lanes, k, n), |_| {
                rng.random_range(-1.0f32..1.0) * 2f32.powi(rng.random_range(-6..6))
            });
            let s = Array3::from_shape_fn((lanes, m, n), |_| rng.random_range(-1.0f32..1.0));
            let s_t = s
                .clone()
                .reversed_axes()
                .as_standard_layout()
                .to_owned()
                .reversed_axes();
            for width in &widths {
                let want = products_at(*width, a.view(), b.view(), None) * &s;
                for (scale, layout) in [(s.view(), "S"), (s_t.view(), "S transposed")] {
                    let got = products_at(*width, a.view(), b.view(), Some(scale));
                    let what = format!("{m} × {k} · {k} × {n}, {width:?}, {layout}");
                    for (g, w) in got.iter().zip(&want) {
                        assert_eq!(g.to_bits(), w.to_bits(), "{what}: {g:e} against {w:e}");
                    }
                }
            }
        }
    }

    /// Lanes are each their own product, whatever their layout.
    #[test]
    fn lanes_are_each_their_own_product() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(12);
        let (lanes, m, k, n) = (3, 40, 64, 2);
        let a = Array3::from_shape_fn((lanes, k, m), |_| rng.random_range(-1.0f32..1.0));
        let b = Array3::from_shape_fn((lanes, k, n), |_| rng.random_range(-1.0f32..1.0));
        let a = a.permuted_axes([0, 2, 1]);
        let c = products(a.view(), b.view());
        for l in 0..lanes {
            let want = reference(a.index_axis(Axis(0), l), b.index_axis(Axis(0), l));
            assert_bits(&c.index_axis(Axis(0), l).to_owned(), &want, &format!("lane {l}"));
        }
    }
}
