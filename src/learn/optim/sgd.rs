//! Plain SGD, each lane at its own step size.

use super::LaneRates;
use burn::module::{ModuleMapper, Param};
use burn::prelude::*;

/// θ ← θ − lr·∇θ for every parameter with a gradient: Burn's `Sgd` step (no momentum or decay)
/// without `GradientsParams` and the optimiser's per-parameter state (bit-identical, tested).
/// Lane k's slice (the leading axis of a batched parameter) moves by its own rate; `lr·g` is
/// then a product with a [K, 1, …] tensor, the same f32 product per element as `mul_scalar`.
pub(crate) struct SgdFromGrads<'a> {
    pub(crate) grads: &'a mut burn::tensor::Gradients,
    pub(crate) lr: &'a LaneRates,
}

impl ModuleMapper for SgdFromGrads<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let tensor = match tensor.grad_remove(self.grads) {
            Some(g) => {
                let step = match self.lr.uniform() {
                    Some(lr) => g.mul_scalar(lr),
                    None => {
                        let mut shape = [1usize; D];
                        shape[0] = self.lr.0.len();
                        let rates: Vec<f32> = self.lr.0.iter().map(|&a| a as f32).collect();
                        let device = g.device();
                        g.mul(Tensor::from_data(TensorData::new(rates, shape), &device))
                    }
                };
                (tensor.inner() - step).autodiff().require_grad()
            }
            None => tensor,
        };
        Param::from_mapped_value(id, tensor, mapper)
    }
}
