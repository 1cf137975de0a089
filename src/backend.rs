//! The one place a Burn device is chosen.
//!
//! Learners take a `Device` and never name a backend, so another Burn CPU backend is one enum
//! variant here.

use burn::prelude::Device;
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Backend {
    /// burn-ndarray (the default), run inside a one-thread rayon pool.
    #[default]
    Ndarray,
    /// burn-flex, Burn's pure-Rust CPU backend.
    Flex,
}

impl crate::choices::Choices for Backend {
    const ALL: &'static [Self] = &[Backend::Ndarray, Backend::Flex];
}

impl Backend {
    /// The plain (inference) device.
    #[allow(deprecated)] // Device::ndarray is deprecated in Burn 0.22 (flex is its successor).
    pub fn device(self) -> Device {
        match self {
            Backend::Ndarray => Device::ndarray(),
            Backend::Flex => Device::flex(),
        }
    }

    /// The autodiff device learners train on.
    pub fn train_device(self) -> Device {
        self.device().autodiff()
    }

    pub fn name(self) -> &'static str {
        match self {
            Backend::Ndarray => "ndarray",
            Backend::Flex => "flex",
        }
    }
}

/// Run `f` on a one-thread rayon pool.
///
/// burn-ndarray wraps every matmul in `rayon::scope`; called from a thread outside a pool, each tiny
/// op hands off to the global pool (measured ~15 µs for a 1×4·4×128 matmul against ~1.2 µs inside a
/// pool). Each run gets its own pool, so runs in a parallel sweep never share one.
pub fn in_pool<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    match rayon::ThreadPoolBuilder::new().num_threads(1).build() {
        Ok(pool) => pool.install(f),
        // No thread could be spawned: run here, slower but the same numbers.
        Err(_) => f(),
    }
}

/// The name of the matmul kernels this binary runs on this CPU, which a run's bits depend on: the
/// golden records are kept per kernel (`tests/golden/<kernel>/`).
///
/// It names only what the dispatch reads. matrixmultiply (ndarray) picks its FMA/AVX2 sgemm
/// kernel by `fma` and `avx2` and its AVX kernel by `avx`; gemm (flex) its FMA kernel by `fma`.
/// Neither looks at AVX-512 here: matrixmultiply's AVX-512 kernel needs its `avx512` feature and
/// gemm's needs `x86-v4` (Burn's `x86-v4`), and pgrad enables neither. pgrad's own kernels give
/// the same bits at every register width (`kernels::width`), and burn-ndarray's SIMD element-wise
/// operations (macerator) round each element alone. So a CPU with AVX-512 runs the same
/// arithmetic as one with AVX2 and FMA alone, and shares its key.
///
/// matrixmultiply's test switch `MMTEST_FEATURE`, read when it is compiled, narrows its dispatch
/// to the features it lists; a build made with it has a key of its own.
pub fn cpu_kernel() -> String {
    let mut key = std::env::consts::ARCH.to_string();
    #[cfg(target_arch = "x86_64")]
    for (name, present) in [
        ("avx2", std::is_x86_feature_detected!("avx2")),
        ("fma", std::is_x86_feature_detected!("fma")),
        ("avx", std::is_x86_feature_detected!("avx")),
    ] {
        if present {
            key.push('-');
            key.push_str(name);
        }
    }
    if let Some(forced) = option_env!("MMTEST_FEATURE").filter(|f| !f.is_empty()) {
        key.push_str("-mmtest-");
        key.push_str(forced);
    }
    key
}
