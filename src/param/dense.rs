//! A dense layer, x·W + b and its activation, as one node of Burn's autodiff graph on
//! burn-ndarray, with the bits of the operations it stands for.
//!
//! A tanh layer of an update is otherwise eight tracked operations (the product, the bias by
//! `ones_product_bias` or Burn's `linear`, and [`tanh_once`](super::tanh_once)'s four), each with its own node,
//! output array and backward step. Their backward also copies the layer's input, transposed,
//! into a fresh array before the weight gradient's product (burn-ndarray's matmul reshapes every
//! operand to a standard layout): 6 % of PPO's run. Here the same arithmetic is done in one
//! node, and the products read the transposed input in place (matrixmultiply packs its operands
//! from any strides into the same panels, so the bits do not depend on the layout).
//!
//! Operation for operation, as the layer without this node computes it:
//!
//! ```text
//! z = x·W + b'     b' = b + 0 for 64..=256 rows (the product 1·b), else b (Burn's linear)
//! y = t + (z − z)·s      t = tanh z (burn-ndarray's), s = 1 − t²     (tanh_once; no activation: y = z)
//! backward, from ∂y:
//! ∂z = ∂y ⊙ s (or ∂y)     ∂W = xᵀ·∂z     ∂x = ∂z·Wᵀ
//! ∂b = 1ᵀ·∂z for 64..=256 rows, else ndarray's sum over rows (Burn's linear)
//! ```
//!
//! The products and the sums are ndarray's `general_mat_mul` and `sum_axis`, the functions
//! burn-ndarray calls, so every bit is Burn's (tested against the unfused layer, values and
//! gradients, for every row count's case).

// burn-ndarray, pgrad's default backend, is deprecated in Burn 0.22 and still its CPU reference.
#![allow(deprecated)]

use super::tanh_and_slope;
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::ndarray::NdArrayTensor;
use burn::backend::{Autodiff, NdArray};
use burn::nn::Linear;
use burn::prelude::*;
use ndarray::linalg::general_mat_mul;
use ndarray::{Array1, Array2, ArrayView1, ArrayView2, Axis, CowArray, Ix1, Ix2};

type Tracked = Autodiff<NdArray>;

/// `activation(x·W + b)` (tanh, or none) as one node, where that node applies: burn-ndarray's
/// tensors in f32, a bias, and a weight whose gradient is asked for. `None` elsewhere, and the
/// caller computes the layer as before. `by_product(rows)`: whether the layer without this node
/// enters its bias as the product 1·b for that many rows.
pub(crate) fn forward(
    layer: &Linear,
    x: &Tensor<2>,
    tanh: bool,
    by_product: impl Fn(usize) -> bool,
) -> Option<Tensor<2>> {
    let bias = layer.bias.as_ref()?;
    let weight = layer.weight.val();
    if !weight.is_tracked() {
        return None;
    }
    let x = x.clone().try_into_primitive::<Tracked>().ok()?;
    let w = weight.try_into_primitive::<Tracked>().ok()?;
    let b = bias.val().try_into_primitive::<Tracked>().ok()?;
    let (xv, wv, bv) = (view2(x.primitive())?, view2(w.primitive())?, view1(b.primitive())?);
    let rows = xv.nrows();
    let by_product = by_product(rows);

    let mut z = Array2::<f32>::zeros((rows, wv.ncols()));
    general_mat_mul(1.0, &xv, &wv, 0.0, &mut z);
    // 1·b is b + 0 (a −0 becomes +0); Burn's linear adds b itself.
    let b_added: Array1<f32> = if by_product {
        bv.mapv(|b| b + 0.0)
    } else {
        bv.to_owned()
    };
    z += &b_added;
    let (y, slope) = if tanh {
        let zs = z.as_slice().expect("a fresh array is contiguous");
        let (mut t, mut s) = (vec![0.0f32; zs.len()], vec![0.0f32; zs.len()]);
        tanh_and_slope(zs, &mut t, &mut s);
        // tanh_once's value: z − z is +0, or NaN where z is not finite, which then stays NaN.
        #[allow(clippy::eq_op)]
        for ((t, &s), &z) in t.iter_mut().zip(&s).zip(zs) {
            *t += (z - z) * s;
        }
        let shape = z.raw_dim();
        let array = |v: Vec<f32>| Array2::from_shape_vec(shape, v).expect("the layer's shape");
        (array(t), Some(array(s)))
    } else {
        (z, None)
    };

    let (x_tracked, w_tracked) = (x.is_tracked(), w.is_tracked());
    let output = primitive(y);
    let kind = Dense
        .prepare::<NoCheckpointing>([x.node(), w.node(), b.node()])
        .compute_bound()
        .stateful();
    let out = match kind {
        OpsKind::Tracked(prep) => {
            let state = DenseState {
                x: w_tracked.then(|| x.primitive().clone()),
                w: x_tracked.then(|| w.primitive().clone()),
                slope: slope.map(primitive),
                by_product,
            };
            prep.finish(state, output)
        }
        OpsKind::UnTracked(prep) => prep.finish(output),
    };
    Some(Tensor::from_primitive::<Tracked>(out))
}

#[derive(Debug)]
struct Dense;

/// What the backward needs: x for ∂W, W for ∂x (each only if the other is tracked), the slope
/// of a tanh layer, and which sum gives ∂b.
#[derive(Clone, Debug)]
struct DenseState {
    x: Option<NdArrayTensor>,
    w: Option<NdArrayTensor>,
    slope: Option<NdArrayTensor>,
    by_product: bool,
}

impl Backward<NdArray, 3> for Dense {
    type State = DenseState;

    fn backward(self, ops: Ops<Self::State, 3>, grads: &mut Gradients, _: &mut Checkpointer) {
        let [node_x, node_w, node_b] = ops.parents;
        let grad = grads.consume::<NdArray>(&ops.node);
        let state = ops.state;
        let g = view2(&grad).expect("the gradient of an f32 layer");
        // ∂y ⊙ s: the product of tanh_once's backward, element by element. Without an
        // activation, ∂y itself, in its own layout: the sum over rows follows the layout.
        let dz: CowArray<f32, Ix2> = match &state.slope {
            Some(s) => (&g * &view2(s).expect("an f32 slope")).into(),
            None => g.into(),
        };
        if let Some(node) = node_w {
            let x = view2(state.x.as_ref().expect("kept for a tracked weight")).expect("f32");
            let mut dw = Array2::<f32>::zeros((x.ncols(), dz.ncols()));
            general_mat_mul(1.0, &x.t(), &dz, 0.0, &mut dw);
            grads.register::<NdArray>(node.id, primitive(dw));
        }
        if let Some(node) = node_b {
            let db: Array1<f32> = if state.by_product {
                let ones = Array2::<f32>::ones((1, dz.nrows()));
                let mut db = Array2::<f32>::zeros((1, dz.ncols()));
                general_mat_mul(1.0, &ones, &dz, 0.0, &mut db);
                db.index_axis_move(Axis(0), 0)
            } else {
                dz.sum_axis(Axis(0))
            };
            grads.register::<NdArray>(node.id, NdArrayTensor::from(db.into_dyn().into_shared()));
        }
        if let Some(node) = node_x {
            let w = view2(state.w.as_ref().expect("kept for a tracked input")).expect("f32");
            let mut dx = Array2::<f32>::zeros((dz.nrows(), w.nrows()));
            general_mat_mul(1.0, &dz, &w.t(), 0.0, &mut dx);
            grads.register::<NdArray>(node.id, primitive(dx));
        }
    }
}

fn primitive(a: Array2<f32>) -> NdArrayTensor {
    NdArrayTensor::from(a.into_dyn().into_shared())
}

fn view2(t: &NdArrayTensor) -> Option<ArrayView2<'_, f32>> {
    match t {
        NdArrayTensor::F32(s) => s.view().into_dimensionality::<Ix2>().ok(),
        _ => None,
    }
}

fn view1(t: &NdArrayTensor) -> Option<ArrayView1<'_, f32>> {
    match t {
        NdArrayTensor::F32(s) => s.view().into_dimensionality::<Ix1>().ok(),
        _ => None,
    }
}
