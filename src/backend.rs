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
