//! The hand-written SIMD, in one place: every `#[target_feature]` body beside its portable twin,
//! each tested bit for bit against it at every width the CPU has.
//!
//! - `width`: the CPU's register widths (AVX2 with FMA, AVX-512) and one register's operations;
//! - `mirror`: matrixmultiply's sgemm as this CPU runs it (its block length, its kernel, the
//!   kernel's chain of fused multiply-adds);
//! - `gemm`: the dense layer's products with matrixmultiply's bits;
//! - `tanh`: burn-ndarray's tanh bit for bit, with its slope;
//! - `finite`: the divergence check;
//! - `squares`: Σ x² of each gradient chain for the clipping norm, eight chains in a register;
//! - `lane_step`: Adam's and RMSprop's step of one lane's parameter;
//! - `tail`: the host pass's narrow tail, its rows turned and summed in AVX registers.
//!
//! Not here yet: the host forward pass's two width-compiled methods (`param/host.rs`), which
//! compile a generic method of its network for each width.

pub(crate) mod finite;
pub(crate) mod gemm;
pub(crate) mod lane_step;
pub(crate) mod mirror;
pub(crate) mod squares;
pub(crate) mod tail;
pub(crate) mod tanh;
pub(crate) mod width;
