//! matrixmultiply's sgemm as this CPU runs it, mirrored: its block length along k, which of its
//! kernels the CPU dispatches to, and that kernel's chain of fused multiply-adds for one element.
//! The dense layer's products (`gemm.rs`) and a linear module's host products
//! (`param::ProductOrder`) take their bits from here.

/// matrixmultiply's sgemm block length along the summed axis (its `S_KC`).
pub(crate) const KC: usize = 256;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Order {
    /// acc ← fma(a, b, acc): matrixmultiply's FMA/AVX2 kernel.
    Fused,
    /// acc ← a·b + acc: its AVX kernel.
    Unfused,
}

/// The order of matrixmultiply's sgemm kernel on this CPU, where it is one mirrored here (the
/// same feature tests as its own dispatch; its test switch `MMTEST_FEATURE`, which narrows its
/// dispatch and is read when it is compiled, as here, leaves the products to it). Tested once per
/// process.
pub(crate) fn cpu_kernel() -> Option<Order> {
    static KERNEL: std::sync::OnceLock<Option<Order>> = std::sync::OnceLock::new();
    *KERNEL.get_or_init(|| {
        if option_env!("MMTEST_FEATURE").is_some_and(|f| !f.is_empty()) {
            return None;
        }
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2") {
                return Some(Order::Fused);
            }
            if std::is_x86_feature_detected!("avx") {
                return Some(Order::Unfused);
            }
        }
        None
    })
}

/// Whether matrixmultiply runs its FMA/AVX2 kernel on this CPU: each element one chain of
/// fused multiply-adds per [`KC`] terms, which the dense layer's own tiles give bit for bit.
pub(crate) fn fused_kernel() -> bool {
    cpu_kernel() == Some(Order::Fused)
}

pub(crate) fn fused_add_scaled(acc: &mut [f32], x: &[f32], c: f32) {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: called only where `cpu_kernel()` is `Order::Fused` (a fused `ProductOrder`, or
        // the fused products), which it is only after `is_x86_feature_detected!("fma")`: the CPU
        // runs the FMA instructions.
        unsafe { fused_add_scaled_fma(acc, x, c) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        for (a, &xi) in acc.iter_mut().zip(x) {
            *a = xi.mul_add(c, *a);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn fused_add_scaled_fma(acc: &mut [f32], x: &[f32], c: f32) {
    for (a, &xi) in acc.iter_mut().zip(x) {
        *a = xi.mul_add(c, *a);
    }
}

pub(crate) fn fused_chain(a: &[f32], sa: usize, b: &[f32], sb: usize, start: usize, end: usize) -> f32 {
    #[cfg(target_arch = "x86_64")]
    {
        // SAFETY: as in `fused_add_scaled`: only a fused order gets here, made after detecting FMA.
        unsafe { fused_chain_fma(a, sa, b, sb, start, end) }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let mut acc = 0.0f32;
        for i in start..end {
            acc = a[i * sa].mul_add(b[i * sb], acc);
        }
        acc
    }
}

/// With the `fma` target feature, `mul_add` is one instruction (without it, a libm call).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma")]
fn fused_chain_fma(a: &[f32], sa: usize, b: &[f32], sb: usize, start: usize, end: usize) -> f32 {
    let mut acc = 0.0f32;
    for i in start..end {
        acc = a[i * sa].mul_add(b[i * sb], acc);
    }
    acc
}
