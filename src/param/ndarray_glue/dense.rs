//! Dense layers, x·W + b and its activation, as one node of Burn's autodiff graph on
//! burn-ndarray, with the bits of the operations they stand for: one layer a node, or a tanh
//! network's layers together ([`forward_stack`]), whose backward multiplies each hidden layer's
//! slope into the products of ∂x as they are stored (`products_times`), saving a pass over ∂y.
//!
//! A tanh layer of an update is otherwise eight tracked operations (the product, the bias by
//! `ones_product_bias` or Burn's `linear`, and [`tanh_once`](crate::param::tanh_once)'s four), each with its own node,
//! output array and backward step. Their backward also copies the layer's input, transposed,
//! into a fresh array before the weight gradient's product (burn-ndarray's matmul reshapes every
//! operand to a standard layout). Here the same arithmetic is done in one
//! node, and the products read the transposed input in place (each element of a product is
//! formed the same way from any strides, so the bits do not depend on the layout).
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
//! The products are matrixmultiply's, which burn-ndarray calls, by [`products`]' own tiles (its
//! bits, tested on every shape and layout), and the sums over rows ndarray's `sum_axis`'s, in
//! its order ([`sum_rows`]), so every bit is Burn's (tested against the unfused layer, values and
//! gradients, for every row count's case). A batch of K lanes, x [K, B, in], W [K, in, out] and
//! b [K, 1, out], is K such layers: burn-ndarray's batched product is a 2-d product per lane too.

// burn-ndarray, pgrad's default backend, is deprecated in Burn 0.22 and still its CPU reference.
#![allow(deprecated)]

use crate::kernels::gemm::{products, products_times};
use crate::param::{biased_tanh_once, tanh_into};
use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::NoCheckpointing;
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::ndarray::NdArrayTensor;
use burn::backend::{Autodiff, NdArray};
use burn::prelude::*;
use ndarray::{Array2, Array3, ArrayD, ArrayView2, ArrayView3, ArrayViewD, Axis, CowArray, Ix2, Ix3, IxDyn};

type Tracked = Autodiff<NdArray>;

/// `activation(x·W + b)` (tanh, or none) as one node, where that node applies: burn-ndarray's
/// tensors in f32, and a weight whose gradient is asked for. Without autodiff at all (a module's
/// `valid()` form: v̂ of a rollout, evaluation) the same values with no node. `None` elsewhere,
/// and the caller computes the layer as before. Rank 2: x [B, in], W [in, out], b [out] (a run alone's
/// `Linear`); rank 3: x [K, B, in], W [K, in, out], b [K, 1, out] (K lanes). `by_product(rows)`:
/// whether the layer without this node enters its bias as the product 1·b for that many rows.
pub(crate) fn forward<const D: usize, const DB: usize>(
    x: &Tensor<D>,
    weight: &Tensor<D>,
    bias: &Tensor<DB>,
    tanh: bool,
    by_product: impl Fn(usize) -> bool,
) -> Option<Tensor<D>> {
    forward_stack(x, &[(weight, bias, tanh)], by_product)
}

/// Layers one after another, each (W, b, whether tanh follows), as one node: [`forward`]'s
/// arithmetic layer by layer, with the values between layers kept inside the node, so that its
/// backward forms each hidden layer's ∂z = (∂z·Wᵀ) ⊙ s of the layer above in the products'
/// stores (fewer nodes, and no pass of its own for the slope). Up to
/// [`STACKED`] layers, every weight tracked or none; `None` elsewhere, and the caller takes the
/// layers one at a time.
pub(crate) fn forward_stack<const D: usize, const DB: usize>(
    x: &Tensor<D>,
    layers: &[(&Tensor<D>, &Tensor<DB>, bool)],
    by_product: impl Fn(usize) -> bool,
) -> Option<Tensor<D>> {
    let tracked = layers.iter().filter(|(w, ..)| w.is_tracked()).count();
    if tracked == 0 {
        return layers
            .iter()
            .try_fold(x.clone(), |x, &(w, b, tanh)| untracked(&x, w, b, tanh));
    }
    if tracked < layers.len() {
        return None;
    }
    match layers.len() {
        1 => stack::<D, DB, 1, 3>(x, layers, by_product),
        2 => stack::<D, DB, 2, 5>(x, layers, by_product),
        3 => stack::<D, DB, 3, 7>(x, layers, by_product),
        STACKED => stack::<D, DB, STACKED, { 2 * STACKED + 1 }>(x, layers, by_product),
        _ => None,
    }
}

/// [`forward_stack`] of `L` tracked layers, a node of `N` = 1 + 2L parents (x, then each
/// layer's W and b), in arrays: a per-step update's layers are small enough for a Vec's
/// allocation to show.
fn stack<const D: usize, const DB: usize, const L: usize, const N: usize>(
    x: &Tensor<D>,
    layers: &[(&Tensor<D>, &Tensor<DB>, bool)],
    by_product: impl Fn(usize) -> bool,
) -> Option<Tensor<D>> {
    let x = x.clone().try_into_primitive::<Tracked>().ok()?;
    let params = std::array::from_fn::<_, L, _>(|l| {
        let (w, b, _) = layers[l];
        let w = w.clone().try_into_primitive::<Tracked>().ok()?;
        Some((w, b.clone().try_into_primitive::<Tracked>().ok()?))
    });
    if params.iter().any(Option::is_none) {
        return None;
    }
    let params = params.map(|p| p.expect("every layer's parameters, checked above"));
    // Whether anything before layer l asks for a gradient, so that ∂x_l is needed.
    let mut before = x.is_tracked();
    let mut input = x.primitive().clone();
    let mut by = None;
    let mut kept = Vec::with_capacity(L);
    for ((w, b), &(_, _, tanh)) in params.iter().zip(layers) {
        let (xv, wv, bv) = layer_views(&input, w.primitive(), b.primitive())?;
        let by_product = *by.get_or_insert_with(|| by_product(xv.dim().1));
        let (y, slope) = layer(xv, wv, bv, tanh, by_product);
        let output = primitive(y, D);
        kept.push(Kept {
            x: w.is_tracked().then_some(input),
            w: before.then(|| w.primitive().clone()),
            slope: slope.map(|s| primitive(s, D)),
        });
        before |= w.is_tracked() || b.is_tracked();
        input = output;
    }
    let state = DenseState {
        layers: kept,
        by_product: by.unwrap_or(false),
    };
    let nodes = std::array::from_fn::<_, N, _>(|i| match i {
        0 => x.node(),
        i if i % 2 == 1 => params[i / 2].0.node(),
        i => params[i / 2 - 1].1.node(),
    });
    let out = match Dense.prepare::<NoCheckpointing>(nodes).compute_bound().stateful() {
        OpsKind::Tracked(prep) => prep.finish(state, input),
        OpsKind::UnTracked(prep) => prep.finish(input),
    };
    Some(Tensor::from_primitive::<Tracked>(out))
}

/// Layers up to which [`forward_stack`] makes one node (x and each layer's W and b its parents).
pub(crate) const STACKED: usize = 4;

/// One layer's values: z = x·W + b' and, with `tanh`, y = t + (z − z)·s written over z, with its
/// slope s.
fn layer(
    xv: ArrayView3<'_, f32>,
    wv: ArrayView3<'_, f32>,
    bv: ArrayView2<'_, f32>,
    tanh: bool,
    by_product: bool,
) -> (Array3<f32>, Option<Array3<f32>>) {
    let (rows, d_out) = (xv.dim().1, wv.dim().2);
    let mut z = products(xv, wv);
    let n = z.len();
    let mut slope = tanh.then(|| Vec::<f32>::with_capacity(n));
    let size = rows * d_out;
    let zs = z.as_slice_mut().expect("a fresh array is contiguous");
    for (l, b) in bv.outer_iter().enumerate() {
        // 1·b is b + 0 (a −0 becomes +0); Burn's linear and the broadcast add b itself.
        let b: Vec<f32> = if by_product {
            b.iter().map(|b| b + 0.0).collect()
        } else {
            b.to_vec()
        };
        let z = &mut zs[l * size..(l + 1) * size];
        match &mut slope {
            Some(s) => biased_tanh_once(z, &b, &mut s.spare_capacity_mut()[l * size..(l + 1) * size]),
            None => add_to_rows(z, &b),
        }
    }
    let shape = z.raw_dim();
    let slope = slope.map(|mut s| {
        // SAFETY: each lane's pass wrote its rows × d_out slopes: all n.
        unsafe { s.set_len(n) };
        Array3::from_shape_vec(shape, s).expect("the layer's shape")
    });
    (z, slope)
}

/// The layer on burn-ndarray's tensors without autodiff: the products, the bias added to each
/// row and burn-ndarray's tanh, as its matmul, add and tanh give them (the layer without this
/// path adds the bias by a product only where b's gradient is asked for, never here).
fn untracked<const D: usize, const DB: usize>(
    x: &Tensor<D>,
    weight: &Tensor<D>,
    bias: &Tensor<DB>,
    tanh: bool,
) -> Option<Tensor<D>> {
    let x = x.clone().try_into_primitive::<NdArray>().ok()?;
    let w = weight.clone().try_into_primitive::<NdArray>().ok()?;
    let b = bias.clone().try_into_primitive::<NdArray>().ok()?;
    let (xv, wv, bv) = layer_views(&x, &w, &b)?;
    let (rows, d_out) = (xv.dim().1, wv.dim().2);
    let mut z = products(xv, wv);
    let zs = z.as_slice_mut().expect("a fresh array is contiguous");
    for (z, b) in zs.chunks_mut(rows * d_out).zip(bv.outer_iter()) {
        add_to_rows(z, &b.to_vec());
    }
    if tanh {
        let pre = zs.to_vec();
        tanh_into(&pre, zs);
    }
    Some(Tensor::from_primitive::<NdArray>(primitive(z, D)))
}

/// x, W and b as lanes: [K, B, in], [K, in, out] and [K, out], where they are f32 and their
/// shapes go together (where they do not, Burn's own operations say so).
type LayerViews<'a> = (ArrayView3<'a, f32>, ArrayView3<'a, f32>, ArrayView2<'a, f32>);

fn layer_views<'a>(x: &'a NdArrayTensor, w: &'a NdArrayTensor, b: &'a NdArrayTensor) -> Option<LayerViews<'a>> {
    let (xv, wv) = (lanes(x)?, lanes(w)?);
    let k = xv.dim().0;
    if wv.dim().0 != k || wv.dim().1 != xv.dim().2 {
        return None;
    }
    let bv = f32_view(b)?.into_shape_with_order((k, wv.dim().2)).ok()?;
    Some((xv, wv, bv))
}

#[derive(Debug)]
struct Dense;

/// What the backward needs of each layer, and which sum gives ∂b.
#[derive(Clone, Debug)]
struct DenseState {
    layers: Vec<Kept>,
    by_product: bool,
}

/// Of one layer: x for ∂W (if W is tracked), W for ∂x (if anything before asks for a
/// gradient), and the slope of a tanh layer.
#[derive(Clone, Debug)]
struct Kept {
    x: Option<NdArrayTensor>,
    w: Option<NdArrayTensor>,
    slope: Option<NdArrayTensor>,
}

impl<const N: usize> Backward<NdArray, N> for Dense {
    type State = DenseState;

    fn backward(self, ops: Ops<Self::State, N>, grads: &mut Gradients, _: &mut Checkpointer) {
        let parents = ops.parents;
        let mut grad = grads.consume::<NdArray>(&ops.node);
        let state = ops.state;
        let top = state.layers.len() - 1;
        for (l, kept) in state.layers.iter().enumerate().rev() {
            let (node_w, node_b) = (&parents[1 + 2 * l], &parents[2 + 2 * l]);
            // ∂y ⊙ s: the product of tanh_once's backward, element by element. Below the top
            // layer the products that formed ∂y multiplied it in; at the top it is written over
            // ∂y where nothing else holds it (a fresh array's pass costs more than the products).
            // Without an activation, ∂y itself, in its own layout: the sum over rows follows it.
            if let (Some(s), true) = (&kept.slope, l == top) {
                grad = times_slope(grad, s);
            }
            let g = f32_view(&grad).expect("the gradient of an f32 layer");
            let rank = g.ndim();
            let dz3: CowArray<f32, Ix3> = as_lanes(g).expect("a layer's gradient").into();
            let (k, rows, d_out) = dz3.dim();
            if let Some(node) = node_w {
                let x = lanes(kept.x.as_ref().expect("kept for a tracked weight")).expect("f32");
                let dw = products(x.permuted_axes([0, 2, 1]), dz3.view());
                grads.register::<NdArray>(node.id, primitive(dw, rank));
            }
            if let Some(node) = node_b {
                let db = if state.by_product {
                    let ones = Array3::<f32>::ones((1, 1, rows));
                    let ones = ones.broadcast((k, 1, rows)).expect("one row of ones per lane");
                    products(ones, dz3.view()).into_dyn()
                } else {
                    sum_rows(dz3.view(), rank)
                };
                // b is [out] alone, [K, 1, out] in lanes.
                let shape: Vec<usize> = if rank == 2 { vec![d_out] } else { vec![k, 1, d_out] };
                let db = db.into_shape_with_order(IxDyn(&shape)).expect("the bias's shape");
                grads.register::<NdArray>(node.id, NdArrayTensor::from(db.into_shared()));
            }
            let Some(w) = &kept.w else { break };
            let (dz, wt) = (dz3.view(), lanes(w).expect("f32").permuted_axes([0, 2, 1]));
            // The layer below's ∂z = (∂z·Wᵀ) ⊙ s as the products store it, where it has a slope.
            let below = l.checked_sub(1).and_then(|b| state.layers[b].slope.as_ref());
            let dx = match below {
                Some(s) => products_times(dz, wt, lanes(s).expect("an f32 slope")),
                None => products(dz, wt),
            };
            let dx = primitive(dx, rank);
            match (l, &parents[0]) {
                (0, Some(node)) => grads.register::<NdArray>(node.id, dx),
                (0, None) => {}
                _ => grad = dx,
            }
        }
    }
}

/// ∂b as Burn sums the rows of ∂z (its reduction of a broadcast, in the gradient's rank):
/// ndarray's `sum_axis`, whose order follows the strides. Where the rows are not the axis of
/// least stride, that sum is +0 plus each row in turn, element by element, and here each lane's
/// rows are added to it as slices: ndarray adds a batch's [K, out] views of a row (strided
/// across lanes) through its general iterator, one element at a time. Elsewhere
/// (one output with its rows contiguous) ndarray's own sum, in eight partial sums.
fn sum_rows(dz3: ArrayView3<'_, f32>, rank: usize) -> ArrayD<f32> {
    let strides = dz3.strides();
    // ndarray's `min_stride_axis`: for rank 2, the rows' axis if its stride is strictly less;
    // for rank 3, the first least stride from the last axis back.
    let rows_least = if rank == 2 {
        strides[1].abs() < strides[2].abs()
    } else {
        let least = (0..3).rev().min_by_key(|&a| strides[a].abs()).expect("three axes");
        least == 1
    };
    match (rows_least, rank) {
        (true, 2) => dz3.index_axis(Axis(0), 0).sum_axis(Axis(0)).into_dyn(),
        (true, _) => dz3.sum_axis(Axis(1)).into_dyn(),
        (false, _) => {
            let (k, _, d_out) = dz3.dim();
            let mut sums = Array2::<f32>::zeros((k, d_out));
            let sums_rows = sums.as_slice_mut().expect("a fresh array is contiguous");
            for (sum, lane) in sums_rows.chunks_exact_mut(d_out.max(1)).zip(dz3.outer_iter()) {
                match lane.as_slice() {
                    Some(rows) => add_rows(sum, rows),
                    None => {
                        for row in lane.outer_iter() {
                            for (s, &x) in sum.iter_mut().zip(row.iter()) {
                                *s += x;
                            }
                        }
                    }
                }
            }
            if rank == 2 {
                sums.index_axis_move(Axis(0), 0).into_dyn()
            } else {
                sums.into_dyn()
            }
        }
    }
}

/// Each row of `rows` (row-major, `sum.len()` wide) added to `sum` in turn, one rounded sum per
/// place and row: 16 places at a time, whose sums stay in registers over the rows.
fn add_rows(sum: &mut [f32], rows: &[f32]) {
    const PLACES: usize = 16;
    let d = sum.len();
    let whole = d / PLACES * PLACES;
    for (c, chunk) in sum[..whole].chunks_exact_mut(PLACES).enumerate() {
        let mut acc: [f32; PLACES] = (&*chunk).try_into().expect("a whole chunk");
        for row in rows.chunks_exact(d) {
            let x: &[f32; PLACES] = row[c * PLACES..(c + 1) * PLACES].try_into().expect("a whole chunk");
            for (s, &x) in acc.iter_mut().zip(x) {
                *s += x;
            }
        }
        chunk.copy_from_slice(&acc);
    }
    for row in rows.chunks_exact(d) {
        for (s, &x) in sum[whole..].iter_mut().zip(&row[whole..]) {
            *s += x;
        }
    }
}

/// ∂y ⊙ s, in ∂y's array where it is a standard layout of s's shape (copied first if shared,
/// as copy-on-write does), else a fresh array: f32 products either way, the same bits.
fn times_slope(grad: NdArrayTensor, slope: &NdArrayTensor) -> NdArrayTensor {
    let s = f32_view(slope).expect("an f32 slope");
    match grad {
        NdArrayTensor::F32(storage)
            if storage.view().is_standard_layout() && s.is_standard_layout() && storage.shape() == s.shape() =>
        {
            let mut g = storage.into_owned();
            let (g_floats, s_floats) = (
                g.as_slice_mut().expect("a standard layout"),
                s.as_slice().expect("a standard layout"),
            );
            for (g, &s) in g_floats.iter_mut().zip(s_floats) {
                *g *= s;
            }
            NdArrayTensor::from(g)
        }
        grad => {
            let g = f32_view(&grad).expect("the gradient of an f32 layer");
            NdArrayTensor::from((&g * &s).into_shared())
        }
    }
}

/// `b` added to each row of `z` (rows of `b.len()` elements).
fn add_to_rows(z: &mut [f32], b: &[f32]) {
    if b.is_empty() {
        return;
    }
    for row in z.chunks_mut(b.len()) {
        for (z, &b) in row.iter_mut().zip(b) {
            *z += b;
        }
    }
}

/// A [K, ·, ·] array as a tensor of `rank` 3, or of rank 2 when K is a run alone's 1.
fn primitive(a: Array3<f32>, rank: usize) -> NdArrayTensor {
    let a = a.into_dyn();
    let a = if rank == 2 { a.index_axis_move(Axis(0), 0) } else { a };
    NdArrayTensor::from(a.into_shared())
}

fn f32_view(t: &NdArrayTensor) -> Option<ArrayViewD<'_, f32>> {
    match t {
        NdArrayTensor::F32(s) => Some(s.view()),
        _ => None,
    }
}

/// A rank-2 or rank-3 tensor as lanes [K, ·, ·] (K = 1 for rank 2).
fn lanes(t: &NdArrayTensor) -> Option<ArrayView3<'_, f32>> {
    as_lanes(f32_view(t)?)
}

fn as_lanes(v: ArrayViewD<'_, f32>) -> Option<ArrayView3<'_, f32>> {
    match v.ndim() {
        2 => Some(v.into_dimensionality::<Ix2>().ok()?.insert_axis(Axis(0))),
        3 => v.into_dimensionality::<Ix3>().ok(),
        _ => None,
    }
}
