//! A linear module's products on the host, in the order burn-ndarray's matmul takes them.
//!
//! A linear module's forward pass (h = φθᵀ, v̂ = φw) and its gradient (Σ_t φ_tᵀ c_t) are tiny
//! products: on the ndarray backend each costs a matrixmultiply call per lane (slicing, packing,
//! a masked 8×8 kernel), a large share of a batched per-step REINFORCE run. Done here instead,
//! they give the same f32s bit for bit, because matrixmultiply's sgemm forms every element of
//! C = AB the same way whatever the shapes: for each block of [`KC`] terms, one accumulator
//! starting at +0 takes a_i·b_i in order (one fused multiply-add each with FMA and AVX2, a product
//! then a sum with AVX alone), and the blocks are summed left to right. Tested against the
//! backend's own matmul on every shape the learners use.
//!
//! Other CPUs and backends (matrixmultiply's plain-Rust kernels, burn-flex) compute the products
//! otherwise, so there the tensor forward pass stays ([`ProductOrder::of`] gives `None`).

use crate::kernels::mirror::{cpu_kernel, fused_add_scaled, fused_chain, Order, KC};
use burn::prelude::Device;

/// How one element of a product is accumulated, as this CPU's matmul kernel does it. Only
/// [`ProductOrder::of`] makes one, after testing the CPU, so safe code cannot hold a fused order
/// on a CPU without FMA (whose instructions the fused path runs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ProductOrder(Order);

impl ProductOrder {
    /// The order of the matmul on `device`, when it is burn-ndarray's on a CPU whose kernel is
    /// mirrored here (the same feature tests as matrixmultiply's own dispatch).
    pub fn of(device: &Device) -> Option<ProductOrder> {
        if !super::ndarray_glue::is_ndarray(device) {
            return None;
        }
        cpu_kernel().map(ProductOrder)
    }

    /// Σ_i a[i·sa]·b[i·sb] for i < n, accumulated as sgemm does.
    pub fn sum_products(self, a: &[f32], sa: usize, b: &[f32], sb: usize, n: usize) -> f32 {
        let mut total = 0.0f32;
        let mut start = 0;
        while start < n {
            let end = (start + KC).min(n);
            let block = match self.0 {
                Order::Fused => fused_chain(a, sa, b, sb, start, end),
                Order::Unfused => {
                    let mut acc = 0.0f32;
                    for i in start..end {
                        acc += a[i * sa] * b[i * sb];
                    }
                    acc
                }
            };
            // The first block is stored (+0 + acc), later ones are added to it.
            total = if start == 0 { block + 0.0 } else { total + block };
            start = end;
        }
        total
    }

    /// out[t·m + j] = Σ_f x[t·d + f]·weights[j·d + f]: `rows` feature rows of dimension `d` times
    /// the transpose of an [m, d] weight matrix (h = φθᵀ with θ [m, d]; v̂ = φw with m = 1), for
    /// each of `lanes` lanes (x [lanes, rows, d], weights [lanes, m, d], out [lanes, rows, m]).
    pub fn rows_times(self, lanes: usize, x: &[f32], rows: usize, weights: &[f32], m: usize) -> Vec<f32> {
        let d = x.len() / (lanes * rows);
        let mut out = Vec::with_capacity(lanes * rows * m);
        for t in 0..lanes * rows {
            let w = &weights[(t / rows) * m * d..];
            for j in 0..m {
                out.push(self.sum_products(&x[t * d..], 1, &w[j * d..], 1, d));
            }
        }
        out
    }

    /// grad[j·d + f] = Σ_t x[t·d + f]·coef[t·m + j]: the gradient of Σ_t coef_tᵀ (x_t Wᵀ) with
    /// respect to an [m, d] matrix W, as the matmul's backward pass (xᵀ·coef) forms it, for each
    /// of `lanes` lanes (x [lanes, rows, d], coef [lanes, rows, m], grad [lanes, m, d]).
    pub fn weighted_rows(self, lanes: usize, x: &[f32], rows: usize, coef: &[f32], m: usize) -> Vec<f32> {
        let d = x.len() / (lanes * rows);
        let mut out = Vec::with_capacity(lanes * m * d);
        for k in 0..lanes {
            let (x, coef) = (
                &x[k * rows * d..(k + 1) * rows * d],
                &coef[k * rows * m..(k + 1) * rows * m],
            );
            out.extend(self.lane_weighted_rows(x, rows, d, coef, m));
        }
        out
    }

    /// [`Self::weighted_rows`] of one lane. The m·d sums advance together, t by t (the same order
    /// per element as [`Self::sum_products`]).
    fn lane_weighted_rows(self, x: &[f32], rows: usize, d: usize, coef: &[f32], m: usize) -> Vec<f32> {
        let mut total = vec![0.0f32; m * d];
        let mut block = vec![0.0f32; m * d];
        let mut start = 0;
        while start < rows {
            let end = (start + KC).min(rows);
            block.fill(0.0);
            for t in start..end {
                for j in 0..m {
                    let acc = &mut block[j * d..(j + 1) * d];
                    self.add_scaled(acc, &x[t * d..(t + 1) * d], coef[t * m + j]);
                }
            }
            for (s, b) in total.iter_mut().zip(&block) {
                *s = if start == 0 { b + 0.0 } else { *s + b };
            }
            start = end;
        }
        total
    }

    /// acc[i] ← x[i]·c + acc[i], rounded as this order rounds.
    fn add_scaled(self, acc: &mut [f32], x: &[f32], c: f32) {
        match self.0 {
            Order::Fused => fused_add_scaled(acc, x, c),
            Order::Unfused => {
                for (a, &xi) in acc.iter_mut().zip(x) {
                    *a += xi * c;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::param::{host, rows_tensor, runs_tensor};
    use rand::{RngExt, SeedableRng};

    /// On a CPU whose matmul kernel is not mirrored the agents use the tensor path, and there is
    /// nothing to compare: say so in the test output (past the harness's capture of eprint!).
    fn unmirrored(test: &str) {
        use std::io::Write;
        let _ = writeln!(
            std::io::stderr(),
            "\n{test}: NOTHING CHECKED: this CPU's matmul kernel is not mirrored (linear products use the tensor path)"
        );
    }

    fn random(rng: &mut rand::rngs::StdRng, n: usize) -> Vec<f32> {
        (0..n)
            .map(|i| match i % 11 {
                // Zeros of both signs and exact ties, as padded rows and zero weights give them.
                0 => 0.0,
                1 => -0.0,
                _ => rng.random::<f32>() * 4.0 - 2.0,
            })
            .collect()
    }

    /// The host products equal the ndarray backend's matmul and its backward pass bit for bit,
    /// for the shapes of both learners (one row, [S; S'], whole episodes past one block of 256).
    #[test]
    #[allow(deprecated)]
    fn host_products_equal_the_ndarray_matmul_bit_for_bit() {
        let device = Device::ndarray();
        let Some(order) = ProductOrder::of(&device) else {
            return unmirrored("host_products_equal_the_ndarray_matmul_bit_for_bit");
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(9);
        for &(rows, d, m) in &[
            (1, 5, 2),
            (1, 121, 1),
            (2, 61, 1),
            (37, 5, 3),
            (300, 121, 1),
            (600, 5, 2),
            (1, 700, 1),
        ] {
            for _ in 0..5 {
                let x = random(&mut rng, rows * d);
                let w = random(&mut rng, m * d);
                let coef = random(&mut rng, rows * m);
                let xt = rows_tensor(&x, rows, d, &device);
                let forward = host(xt.clone().matmul(rows_tensor(&w, m, d, &device).transpose()));
                let backward = host(xt.transpose().matmul(rows_tensor(&coef, rows, m, &device)).transpose());
                let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(
                    bits(&order.rows_times(1, &x, rows, &w, m)),
                    bits(&forward),
                    "forward {rows}×{d}·{d}×{m}"
                );
                assert_eq!(
                    bits(&order.weighted_rows(1, &x, rows, &coef, m)),
                    bits(&backward),
                    "gradient {rows}×{d}, {m}"
                );
            }
        }
    }

    /// With a lane axis: each lane's rows meet only its own weights, as in a batched matmul.
    #[test]
    #[allow(deprecated)]
    fn lanes_equal_the_batched_matmul_bit_for_bit() {
        let device = Device::ndarray();
        let Some(order) = ProductOrder::of(&device) else {
            return unmirrored("lanes_equal_the_batched_matmul_bit_for_bit");
        };
        let mut rng = rand::rngs::StdRng::seed_from_u64(10);
        let (lanes, rows, d, m) = (3, 2, 61, 2);
        let x = random(&mut rng, lanes * rows * d);
        let w = random(&mut rng, lanes * m * d);
        let coef = random(&mut rng, lanes * rows * m);
        let xt = runs_tensor(&x, lanes, rows, d, &device);
        let forward = host(xt.clone().matmul(runs_tensor(&w, lanes, m, d, &device).swap_dims(1, 2)));
        let backward = host(
            xt.swap_dims(1, 2)
                .matmul(runs_tensor(&coef, lanes, rows, m, &device))
                .swap_dims(1, 2),
        );
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&order.rows_times(lanes, &x, rows, &w, m)), bits(&forward));
        assert_eq!(bits(&order.weighted_rows(lanes, &x, rows, &coef, m)), bits(&backward));
    }

    #[test]
    fn flex_is_left_to_its_own_matmul() {
        assert_eq!(ProductOrder::of(&Device::flex()), None);
        assert_eq!(ProductOrder::of(&Device::flex().autodiff()), None);
    }
}
