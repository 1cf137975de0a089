//! Everything that names burn-ndarray's own types, in one place: the fused dense layer's node
//! ([`dense`]), the node that seeds −J's weights on a module's outputs ([`seed`]), and a
//! tensor's floats taken from its array in place ([`floats`]). Each hands over to plain Burn
//! when a tensor is another backend's (`None`, or a host copy), so the rest of pgrad names only
//! Burn's `Tensor`; moving the fast path to burn-flex, burn-ndarray's successor in Burn 0.22, is
//! a change here alone.

pub(super) mod dense;
mod floats;
mod seed;

pub use floats::{read_floats, Floats, ReadFloats};
pub(crate) use seed::seeded;

use burn::prelude::Device;

/// Whether `device` (autodiff or not) is burn-ndarray's: where the nodes and hand-offs here, and
/// the products mirroring its matmul's order, apply.
#[allow(deprecated)] // Device::ndarray: deprecated in Burn 0.22, still the default backend.
pub(crate) fn is_ndarray(device: &Device) -> bool {
    device.clone().without_autodiff() == Device::ndarray()
}
