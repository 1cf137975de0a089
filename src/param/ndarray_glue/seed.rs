//! −J as one node of Burn's graph on burn-ndarray: its backward gives each module's outputs z
//! their weights ∂(−J)/∂z = neg_c as they are.
//!
//! The weighted sums it stands for ([`super::Agent`]'s terms: Σ z ⊙ c, or c·z as a product)
//! give z the same floats: 1·c, or a product of one term from +0, which differs from c only in
//! the sign of a zero gradient, and every consumer of ∂z (a layer's products and sums) adds it
//! to an accumulator that starts at +0, where that sign is lost. What it saves is their nodes:
//! the weights' tensors, the products or the elementwise products and sums, the reshape and
//! the sum of the two terms, and the backward of each (BENCHMARKS.md, "Figures behind the
//! code").

#![allow(deprecated)] // NdArray, Autodiff<NdArray>: deprecated in Burn 0.22, still the default backend.

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::ndarray::NdArrayTensor;
use burn::backend::{Autodiff, NdArray};
use burn::prelude::*;
use ndarray::{ArcArray, IxDyn};

type Tracked = Autodiff<NdArray>;

#[derive(Debug)]
struct Seed;

impl<const N: usize> Backward<NdArray, N> for Seed {
    /// Each output's gradient, in its shape.
    type State = [NdArrayTensor; N];

    fn backward(self, ops: Ops<Self::State, N>, grads: &mut Gradients, _: &mut Checkpointer) {
        // The root's own gradient (ones) is never needed: J is linear in z with these weights.
        let _ = grads.consume::<NdArray>(&ops.node);
        for (parent, grad) in ops.parents.into_iter().zip(ops.state) {
            if let Some(node) = parent {
                grads.register::<NdArray>(node.id, grad);
            }
        }
    }
}

/// A [1] tensor (its value 0, never read) whose backward gives each tensor of `outputs` its
/// weights (row-major in its shape); `None` where a tensor is not burn-ndarray's with autodiff.
pub(crate) fn seeded<const D: usize, const N: usize>(outputs: [(&Tensor<D>, &[f32]); N]) -> Option<Tensor<1>> {
    let mut parents = Vec::with_capacity(N);
    let mut state = Vec::with_capacity(N);
    for (z, c) in outputs {
        let shape = z.dims();
        let z = z.clone().try_into_primitive::<Tracked>().ok()?;
        let grad = ArcArray::from_shape_vec(IxDyn(&shape), c.to_vec()).ok()?;
        state.push(NdArrayTensor::from(grad));
        parents.push(z);
    }
    let nodes = parents.iter().map(|z| z.node()).collect::<Vec<_>>().try_into().ok()?;
    let state: [NdArrayTensor; N] = state.try_into().ok()?;
    let output = NdArrayTensor::from(ArcArray::from_shape_vec(IxDyn(&[1]), vec![0.0f32]).ok()?);
    let out = match Seed.prepare::<NoCheckpointing>(nodes).compute_bound().stateful() {
        OpsKind::Tracked(prep) => prep.finish(state, output),
        OpsKind::UnTracked(prep) => prep.finish(output),
    };
    Some(Tensor::from_primitive::<Tracked>(out))
}

#[cfg(test)]
mod tests {
    use super::seeded;
    use crate::backend::Backend;
    use crate::param::{Activation, Head, Hidden, Init, Mlp, MlpSpec};
    use burn::module::Module;
    use burn::prelude::*;
    use rand::{RngExt, SeedableRng};

    /// Every parameter's gradient, by its id's place in the module.
    fn gradients(mlp: &Mlp, grads: &burn::tensor::Gradients) -> Vec<Vec<u32>> {
        struct Grads<'a>(&'a burn::tensor::Gradients, Vec<Vec<u32>>);
        impl burn::module::ModuleVisitor for Grads<'_> {
            fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<Tensor<D>>) {
                let g = p
                    .val()
                    .grad(self.0)
                    .map(|g| g.into_data().to_vec::<f32>().expect("f32"));
                self.1.push(g.unwrap_or_default().iter().map(|x| x.to_bits()).collect());
            }
        }
        let mut v = Grads(grads, Vec::new());
        mlp.visit(&mut v);
        v.1
    }

    /// The seeded node gives a policy's and a value's parameters the gradients of the weighted
    /// sums it stands for ((z ⊙ c).sum() and c·v), bit for bit: for tanh and ReLU networks, 1 and
    /// 300 rows (the fused layers and Burn's own operations), with weights of both signs, zeros
    /// of both signs among them.
    #[test]
    fn the_seed_gives_the_weighted_sums_gradients() {
        let device = Backend::Ndarray.train_device();
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        for activation in [Activation::Tanh, Activation::Relu] {
            for rows in [1, 300] {
                let spec = MlpSpec {
                    hidden: Hidden(vec![16, 8]),
                    init: Init::Xavier,
                    activation,
                };
                let policy = spec.build(4, 2, Head::Policy, Some(&mut rng), &device);
                let value = spec.build(4, 1, Head::Value, Some(&mut rng), &device);
                let x: Vec<f32> = (0..rows * 4).map(|_| rng.random_range(-2.0f32..2.0)).collect();
                let mut weights = |n: usize| -> Vec<f32> {
                    (0..n)
                        .map(|i| match i % 7 {
                            0 => 0.0,
                            1 => -0.0,
                            _ => rng.random_range(-1.0f32..1.0),
                        })
                        .collect()
                };
                let (c_z, c_v) = (weights(rows * 2), weights(rows));
                let x = Tensor::<2>::from_data(TensorData::new(x, [rows, 4]), &device);
                let (z, v) = (policy.forward(x.clone()), value.forward(x.clone()));
                let by_seed = seeded([(&z, &c_z[..]), (&v, &c_v[..])])
                    .expect("burn-ndarray")
                    .backward();
                let (z, v) = (policy.forward(x.clone()), value.forward(x));
                let c_z = Tensor::<2>::from_data(TensorData::new(c_z, [rows, 2]), &device);
                let c_v = Tensor::<2>::from_data(TensorData::new(c_v, [1, rows]), &device);
                let by_sums = ((z * c_z).sum() + c_v.matmul(v).reshape([1])).backward();
                let what = format!("{activation:?}, {rows} rows");
                assert_eq!(
                    gradients(&policy, &by_seed),
                    gradients(&policy, &by_sums),
                    "policy, {what}"
                );
                assert_eq!(
                    gradients(&value, &by_seed),
                    gradients(&value, &by_sums),
                    "value, {what}"
                );
            }
        }
    }
}
