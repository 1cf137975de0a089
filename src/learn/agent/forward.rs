//! Forward passes: π(·|s) to act from (on the host copy of θ), and the policy's and the value's
//! forward passes of an update (on the autodiff device, or on the host for a linear module where
//! that gives the backend's bits).

use super::store::{Out, Which};
use super::Agent;
use crate::env::Action;
use crate::learn::pi::log_prob_and_entropy_of_exps;
use crate::learn::score::{neg_entropy_weights, neg_entropy_weights_by, neg_score_weights_by};
use crate::learn::Pi;
use crate::param::{host_shared, softmax_exps, Distribution, HostPolicy, FEW_ACTIONS};
use std::cell::OnceCell;
use std::time::Instant;

/// A policy forward pass and its host copy (lane-major rows of the policy's outputs).
pub struct PolicyOutputs {
    pub z: Out,
    pub host: Vec<f32>,
    /// Outputs per row: one per action, or (μ, ln σ).
    pub width: usize,
    distribution: Distribution,
    /// The floor on π the agent acts with.
    pi_floor: Option<f64>,
    /// A softmax's terms e^{z − max z} of every row and their sums, once asked for: the
    /// update's ln π and its weights on the outputs both start from them.
    exps: OnceCell<(Vec<f64>, Vec<f64>)>,
}

impl PolicyOutputs {
    /// π(·|S) of row `row` (lane-major), as the agent acts from it.
    pub fn pi(&self, row: usize) -> Pi {
        let n = self.width;
        Pi::of(self.distribution, &self.host[row * n..(row + 1) * n], self.pi_floor)
    }

    /// ln π(A|S) and H(π(·|S)) of row `row`, as [`PolicyOutputs::pi`]'s π gives them: a few
    /// actions' unfloored softmax from the terms kept, with π on the stack.
    pub fn log_prob_and_entropy(&self, row: usize, action: Action) -> (f64, f64) {
        let n = self.width;
        if self.distribution == Distribution::Softmax && self.pi_floor.is_none() && n <= FEW_ACTIONS {
            let (e, sums) = self.exps();
            return log_prob_and_entropy_of_exps(&e[row * n..(row + 1) * n], sums[row], action);
        }
        self.pi(row).log_prob_and_entropy(action)
    }

    /// −g_t of a softmax's rows ([`neg_score_weights`]), from the terms kept.
    pub fn neg_score_weights(&self, actions: &[usize], c: &[f32]) -> Vec<f32> {
        let n = self.width;
        let (e, sums) = self.exps();
        neg_score_weights_by(n, actions, c, self.pi_floor, |t, pi| {
            pi.copy_from_slice(&e[t * n..(t + 1) * n]);
            sums[t]
        })
    }

    /// The entropy bonus's weights on the outputs ([`neg_entropy_weights`]), a softmax's from
    /// the terms kept.
    pub fn neg_entropy_weights(&self, c: &[f32]) -> Vec<f32> {
        let n = self.width;
        if self.distribution == Distribution::Gaussian {
            return neg_entropy_weights(&self.host, n, true, c);
        }
        let (e, sums) = self.exps();
        neg_entropy_weights_by(&self.host, n, false, c, |t, into| {
            into.copy_from_slice(&e[t * n..(t + 1) * n]);
            sums[t]
        })
    }

    /// Every row's softmax terms and their sums ([`softmax_exps`]), computed at the first call.
    fn exps(&self) -> &(Vec<f64>, Vec<f64>) {
        self.exps.get_or_init(|| {
            let n = self.width;
            let mut e = vec![0.0; self.host.len()];
            let sums = self
                .host
                .chunks(n.max(1))
                .zip(e.chunks_mut(n.max(1)))
                .map(|(z, e)| softmax_exps(z, e))
                .collect();
            (e, sums)
        })
    }
}

impl Agent {
    /// Copy every lane's θ to the host now (every lane is about to act).
    pub fn copy_policies_out(&mut self) {
        let t0 = Instant::now();
        let params = self.params.as_ref().expect("parameters are present between updates");
        self.cache.policies(params);
        self.timing.act += t0.elapsed();
    }

    /// π(·|s) of lane `k` for the features `phi` of one state, from its host copy of θ.
    pub fn lane_pi(&mut self, k: usize, phi: &[f32]) -> Pi {
        let (distribution, floor) = (self.form.distribution, self.form.pi_floor);
        self.acting(k, |policy| Pi::of(distribution, &policy.outputs(phi), floor))
    }

    /// π(·|s) of lane `k` for `count` states' features `phis` (row after row), from its host
    /// copy of θ, in one pass over the rows.
    pub fn lane_pis(&mut self, k: usize, phis: &[f32], count: usize) -> Vec<Pi> {
        let (distribution, floor) = (self.form.distribution, self.form.pi_floor);
        self.acting(k, |policy| {
            let outputs = policy.outputs_rows(phis, count);
            let width = outputs.len() / count.max(1);
            outputs
                .chunks(width.max(1))
                .take(count)
                .map(|h| Pi::of(distribution, h, floor))
                .collect()
        })
    }

    /// `act` given lane `k`'s host copy of θ, timed as acting.
    fn acting<R>(&mut self, k: usize, act: impl FnOnce(&HostPolicy) -> R) -> R {
        let t0 = Instant::now();
        let params = self.params.as_ref().expect("parameters are present between updates");
        let out = act(self.cache.policy(params, k));
        self.timing.act += t0.elapsed();
        out
    }

    /// The forward pass of `which` module on the autodiff device for `rows` feature rows per lane
    /// (lane-major), and its host copy. A linear module's is done on the host where that gives
    /// the backend's bits ([`crate::param::ProductOrder`]).
    fn forward(&self, phi: &[f32], rows: usize, which: Which) -> (Out, Vec<f32>) {
        if let (Some(order), Some((weights, m))) = (self.products, self.params().linear_weights(which)) {
            let out = order.rows_times(self.lanes(), phi, rows, &weights.host(), m);
            return (
                Out::Host {
                    phi: phi.to_vec(),
                    rows,
                },
                out,
            );
        }
        let out = self.params().forward(which, phi, rows, &self.device);
        // The graph keeps the output, so it leaves through a fresh array (one memcpy), not
        // element by element.
        let host = match &out {
            Out::One(t) => host_shared(t.clone()),
            Out::Lanes(t) => host_shared(t.clone()),
            Out::Host { .. } => unreachable!("a tensor forward pass"),
        };
        (out, host)
    }

    /// h(S_t, ·, θ) on the autodiff device for `rows` policy-feature rows per lane (lane-major),
    /// with a host copy: the forward pass of the policy-gradient term, whose π can also choose
    /// the action.
    pub fn policy_outputs(&mut self, phi: &[f32], rows: usize) -> PolicyOutputs {
        let t0 = Instant::now();
        let (z, host) = self.forward(phi, rows, Which::Policy);
        let width = host.len() / (self.lanes() * rows);
        self.timing.forward_backward += t0.elapsed();
        PolicyOutputs {
            z,
            host,
            width,
            distribution: self.form.distribution,
            pi_floor: self.form.pi_floor,
            exps: OnceCell::new(),
        }
    }

    /// v̂ on the autodiff device for `rows` value-feature rows per lane, plus a host copy.
    pub fn values(&mut self, phi: &[f32], rows: usize) -> (Out, Vec<f32>) {
        let t0 = Instant::now();
        let out = self.forward(phi, rows, Which::Value);
        self.timing.forward_backward += t0.elapsed();
        out
    }

    /// v̂ of one value-feature row per lane, without building a graph.
    pub fn values_untracked(&self, phi: &[f32]) -> Vec<f32> {
        self.values_untracked_rows(phi, 1)
    }

    /// v̂ of `rows` value-feature rows per lane (lane-major), without building a graph.
    pub fn values_untracked_rows(&self, phi: &[f32], rows: usize) -> Vec<f32> {
        self.params()
            .values_untracked(phi, rows, &self.device.clone().without_autodiff())
    }
}
