//! Per-parameter vectors on the host: a lane's gradient, its eligibility trace, or the direction
//! an update takes. An update that is not a coefficient on the score (the traces of §13.5: θ
//! moves along α_θ δ z^θ) still goes through the one optimiser path: the loss Σ_p sum(p ⊙ −q_p)
//! has the gradient −q_p with respect to p exactly (the sum's backward is 1, the product's is
//! −q_p), so one descent step on it is θ ← θ + α q for SGD, and Adam sees q as its gradient.

use crate::param::host;
use burn::module::{Module, ModuleVisitor, Param};
use burn::prelude::*;

/// One lane's share of every parameter of one module, in the module's visiting order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ParamVectors(pub Vec<Vec<f32>>);

impl ParamVectors {
    /// self ← decay · self + e, element by element in f32.
    pub fn decay_add(&mut self, decay: f32, e: &ParamVectors) {
        for (z, e) in self.0.iter_mut().zip(&e.0) {
            z.iter_mut().zip(e).for_each(|(z, &e)| *z = decay * *z + e);
        }
    }

    /// c · self.
    pub fn scaled(&self, c: f32) -> ParamVectors {
        ParamVectors(self.0.iter().map(|p| p.iter().map(|&x| c * x).collect()).collect())
    }

    /// Zeros of the same shapes.
    pub fn zeros_like(&self) -> ParamVectors {
        ParamVectors(self.0.iter().map(|p| vec![0.0; p.len()]).collect())
    }
}

/// One lane's vectors for the policy (θ) and the value (w).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LaneVectors {
    pub theta: ParamVectors,
    pub w: ParamVectors,
}

/// −∂loss/∂p of every parameter of `module` (∇J, the loss being −J), cut into the lanes' slices
/// (a batched parameter's leading axis is the lane), in the module's visiting order.
pub(crate) fn lane_gradients<M: Module>(
    module: &M,
    grads: &burn::tensor::Gradients,
    lanes: usize,
) -> Vec<ParamVectors> {
    let mut collect = Collect { grads, out: Vec::new() };
    module.visit(&mut collect);
    (0..lanes)
        .map(|k| {
            ParamVectors(
                collect
                    .out
                    .iter()
                    .map(|g| {
                        let per = g.len() / lanes;
                        g[k * per..(k + 1) * per].iter().map(|x| -x).collect()
                    })
                    .collect(),
            )
        })
        .collect()
}

struct Collect<'a> {
    grads: &'a burn::tensor::Gradients,
    out: Vec<Vec<f32>>,
}

impl ModuleVisitor for Collect<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        self.out.push(match param.grad(self.grads) {
            Some(g) => host(g),
            None => vec![0.0; param.shape().num_elements()],
        });
    }
}

/// Σ_p sum(p ⊙ −q_p), q_p the lanes' vectors of parameter p laid end to end: the loss whose
/// descent moves every parameter along q. `None` for a module without parameters.
pub(crate) fn along<M: Module>(module: &M, lanes: &[&ParamVectors]) -> Option<Tensor<1>> {
    let mut terms = Terms {
        lanes,
        index: 0,
        sum: None,
    };
    module.visit(&mut terms);
    terms.sum
}

struct Terms<'a> {
    lanes: &'a [&'a ParamVectors],
    index: usize,
    sum: Option<Tensor<1>>,
}

impl ModuleVisitor for Terms<'_> {
    fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
        let neg_q: Vec<f32> = self
            .lanes
            .iter()
            .flat_map(|v| v.0[self.index].iter().map(|x| -x))
            .collect();
        self.index += 1;
        let p = param.val();
        let (shape, device) = (p.shape(), p.device());
        let term = (p * Tensor::from_data(TensorData::new(neg_q, shape), &device)).sum();
        self.sum = Some(match self.sum.take() {
            Some(s) => s + term,
            None => term,
        });
    }
}
