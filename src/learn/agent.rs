//! A policy and a value with their optimisers: the one place parameters change.

use super::neg_score_weights;
use crate::param::{host, rows_tensor, softmax, HostPolicy, Policy, Value};
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer, SgdConfig};
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum OptimizerKind {
    /// Plain stochastic gradient steps, as in the study's pseudo-code.
    #[default]
    Sgd,
    /// Adam with β = (0.9, 0.999) and ε = 1e-8 (PyTorch's defaults; Burn's own ε is 1e-5).
    Adam,
}

impl OptimizerKind {
    fn init(self) -> ModuleOptimizer {
        match self {
            OptimizerKind::Sgd => SgdConfig::new().init(),
            OptimizerKind::Adam => AdamConfig::new().with_epsilon(1e-8).init(),
        }
    }
}

pub struct Agent<P, V> {
    // Options only so that the optimisers can take the modules by value; both are always Some.
    policy: Option<P>,
    value: Option<V>,
    /// θ on the host, to act from (a tensor forward per step costs several µs of per-op
    /// overhead); copied lazily after each update.
    acting: Option<HostPolicy>,
    opt_policy: ModuleOptimizer,
    opt_value: ModuleOptimizer,
    /// Plain SGD through [`SgdFromGrads`] (one pass, no optimiser bookkeeping) instead of Burn's
    /// `Sgd`; the two give bit-identical parameters (tested).
    pub sgd_direct: bool,
    pub alpha_theta: f64,
    pub alpha_w: f64,
    device: Device,
    scratch: Vec<f32>,
    /// Where the time goes, for `pgrad bench` and `summary.json` (never affects results).
    pub timing: Timing,
}

/// A policy forward pass on the autodiff device and its host copy (row-major [rows, n_actions]).
pub struct Logits<const D: usize> {
    pub z: Tensor<D>,
    pub host: Vec<f32>,
}

impl<const D: usize> Logits<D> {
    /// π(·|S) of row `row`.
    pub fn probs(&self, row: usize) -> Vec<f32> {
        let n = self.z.dims()[D - 1];
        softmax(&self.host[row * n..(row + 1) * n])
    }
}

/// Accumulated wall time of the three kinds of work an agent does.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timing {
    /// π(·|s) for acting: copying θ to the host after an update, and the host forward
    /// (actor-critic acts from its update's policy forward, counted in `forward_backward`).
    pub act: Duration,
    /// Loss forward passes and `backward()`.
    pub forward_backward: Duration,
    /// Splitting the gradients per module and the optimiser steps.
    pub optimizer: Duration,
}

impl<P: Policy, V: Value> Agent<P, V> {
    /// `policy` and `value` must live on an autodiff device.
    pub fn new(policy: P, value: V, optimizer: OptimizerKind, alpha_theta: f64, alpha_w: f64, device: &Device) -> Self {
        Agent {
            policy: Some(policy),
            value: Some(value),
            acting: None,
            opt_policy: optimizer.init(),
            opt_value: optimizer.init(),
            sgd_direct: optimizer == OptimizerKind::Sgd,
            alpha_theta,
            alpha_w,
            device: device.clone(),
            scratch: Vec::new(),
            timing: Timing::default(),
        }
    }

    pub fn policy(&self) -> &P {
        self.policy.as_ref().expect("policy is present between updates")
    }

    pub fn value(&self) -> &V {
        self.value.as_ref().expect("value is present between updates")
    }

    pub fn device(&self) -> &Device {
        &self.device
    }

    /// The trained modules, moved out.
    pub fn into_modules(self) -> (P, V) {
        (self.policy.expect("policy"), self.value.expect("value"))
    }

    /// π(·|s) for the policy features `phi` of one state, from the host copy of θ.
    pub fn action_probs(&mut self, phi: &[f32]) -> Vec<f32> {
        let t0 = Instant::now();
        let probs = self.host_policy().probs(phi);
        self.timing.act += t0.elapsed();
        probs
    }

    fn host_policy(&mut self) -> &HostPolicy {
        if self.acting.is_none() {
            self.acting = Some(self.policy().to_host());
        }
        self.acting.as_ref().expect("just set")
    }

    /// h(S_t, ·, θ) on the autodiff device for `rows` states' policy features (flat), with a host
    /// copy: the forward pass of the policy-gradient term, whose softmax can also choose the action.
    pub fn policy_logits(&mut self, phi: &[f32], rows: usize) -> Logits<2> {
        let t0 = Instant::now();
        let z = self
            .policy()
            .logits(rows_tensor(phi, rows, phi.len() / rows, &self.device));
        let host = host(z.clone());
        self.timing.forward_backward += t0.elapsed();
        Logits { z, host }
    }

    /// v̂ on the autodiff device for `rows` observations' value features (flat), plus a host copy.
    pub fn values(&mut self, phi: &[f32], rows: usize) -> (Tensor<2>, Vec<f32>) {
        let t0 = Instant::now();
        let out = self.values_untimed(phi, rows);
        self.timing.forward_backward += t0.elapsed();
        out
    }

    fn values_untimed(&self, phi: &[f32], rows: usize) -> (Tensor<2>, Vec<f32>) {
        let v = self
            .value()
            .value(rows_tensor(phi, rows, phi.len() / rows, &self.device));
        let host_v = host(v.clone());
        (v, host_v)
    }

    /// v̂ of one observation, without building a graph.
    pub fn value_of(&mut self, obs: &[f32]) -> f64 {
        self.scratch.clear();
        let mut phi = std::mem::take(&mut self.scratch);
        self.value().features(obs, &mut phi);
        let device = self.device.clone().without_autodiff();
        let v = host(self.value().valid().value(rows_tensor(&phi, 1, phi.len(), &device)))[0];
        self.scratch = phi;
        v as f64
    }

    /// One gradient step on the semi-gradient policy-gradient objective
    ///
    /// J = Σ_t c_θ[t] · ln π(A_t|S_t, θ) + Σ_t c_w[t] · v̂(S_t, w),
    ///
    /// where `logits` and `v` hold h(S_t, ·, θ) and v̂(S_t, w) for their rows (from
    /// [`Agent::policy_logits`] and [`Agent::values`]; δ is a constant taken from the host copy,
    /// so ∇J = Σ c_θ ∇ln π + Σ c_w ∇v̂, the first term through [`neg_score_weights`]).
    /// θ ← θ + α_θ ∇_θ J and w ← w + α_w ∇_w J, done as descent on −J.
    pub fn ascend(&mut self, logits: Logits<2>, actions: &[usize], c_theta: &[f32], v: Tensor<2>, c_w: &[f32]) {
        let t0 = Instant::now();
        let [rows, n_actions] = logits.z.dims();
        debug_assert_eq!(actions.len(), rows);
        debug_assert_eq!(c_w.len(), v.dims()[0]);
        let g = neg_score_weights(&logits.host, n_actions, actions, c_theta);
        let neg_c_w: Vec<f32> = c_w.iter().map(|x| -x).collect();
        // Weighted sums as [1, n] · [n, 1] products: one graph node each instead of mul + sum
        // (Burn's cost is per node; a per-step update has few numbers and many nodes).
        let value_term = match neg_c_w[..] {
            // One row (REINFORCE per step): the same product, without a constant tensor.
            [c] => v.mul_scalar(c),
            _ => rows_tensor(&neg_c_w, 1, neg_c_w.len(), &self.device).matmul(v),
        };
        if rows == 1 {
            let policy_term = logits.z.matmul(rows_tensor(&g, n_actions, 1, &self.device));
            self.timing.forward_backward += t0.elapsed();
            self.descend(policy_term + value_term);
        } else {
            let policy_term = (logits.z * rows_tensor(&g, rows, n_actions, &self.device)).sum();
            self.timing.forward_backward += t0.elapsed();
            self.descend(policy_term + value_term.reshape([1]));
        }
    }

    /// loss → one backward → each module's gradients → each module's optimiser step.
    pub fn descend<const D: usize>(&mut self, loss: Tensor<D>) {
        let t0 = Instant::now();
        let mut grads = loss.backward();
        let t1 = Instant::now();
        self.timing.forward_backward += t1 - t0;
        let policy = self.policy.take().expect("policy");
        let value = self.value.take().expect("value");
        if self.sgd_direct {
            let (policy, value) = sgd_step(policy, value, &mut grads, self.alpha_theta, self.alpha_w);
            self.policy = Some(policy);
            self.value = Some(value);
        } else {
            let g_theta = GradientsParams::from_module(&mut grads, &policy);
            let g_w = GradientsParams::from_module(&mut grads, &value);
            self.policy = Some(self.opt_policy.step(self.alpha_theta, policy, g_theta));
            self.value = Some(self.opt_value.step(self.alpha_w, value, g_w));
        }
        self.acting = None;
        self.timing.optimizer += t1.elapsed();
    }

    /// The optimisers' state (Adam's moments and step counts; nothing for SGD), to resume training.
    pub fn optimizer_state(&self) -> std::io::Result<crate::run::checkpoint::OptimizerState> {
        if self.sgd_direct {
            // The direct mapper never touches the optimisers: their state is a fresh Sgd's.
            return Self::sgd_state();
        }
        let bytes = |o: &ModuleOptimizer| {
            o.into_bytes()
                .map(|b| b.to_vec())
                .map_err(|e| std::io::Error::other(format!("optimizer state: {e:?}")))
        };
        Ok(crate::run::checkpoint::OptimizerState {
            policy: bytes(&self.opt_policy)?,
            value: bytes(&self.opt_value)?,
        })
    }

    /// What [`Agent::optimizer_state`] saves for plain SGD (which keeps no state): the bytes of
    /// a fresh `Sgd`, so a run trained elsewhere (in a vectorised batch) resumes alone.
    pub fn sgd_state() -> std::io::Result<crate::run::checkpoint::OptimizerState> {
        static STATE: std::sync::OnceLock<Result<Vec<u8>, String>> = std::sync::OnceLock::new();
        let bytes = STATE
            .get_or_init(|| {
                OptimizerKind::Sgd
                    .init()
                    .into_bytes()
                    .map(|b| b.to_vec())
                    .map_err(|e| format!("optimizer state: {e:?}"))
            })
            .clone()
            .map_err(std::io::Error::other)?;
        Ok(crate::run::checkpoint::OptimizerState {
            policy: bytes.clone(),
            value: bytes,
        })
    }

    /// Restore what [`Agent::optimizer_state`] saved; the modules must be the ones it was saved
    /// with (loading a checkpoint keeps their parameter ids).
    pub fn restore_optimizers(&mut self, state: crate::run::checkpoint::OptimizerState) -> anyhow::Result<()> {
        let restore = |slot: &mut ModuleOptimizer, bytes: Vec<u8>| -> anyhow::Result<()> {
            let old = std::mem::replace(slot, SgdConfig::new().init());
            *slot = old
                .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
                .map_err(|e| anyhow::anyhow!("cannot restore the optimizer state: {e:?}"))?;
            Ok(())
        };
        restore(&mut self.opt_policy, state.policy)?;
        restore(&mut self.opt_value, state.value)
    }

    /// Every parameter is finite (the policy's host copy serves the next episode's acting too).
    pub fn is_finite(&mut self) -> bool {
        if !self.host_policy().is_finite() {
            return false;
        }
        let mut check = FiniteCheck(true);
        self.value().visit(&mut check);
        check.0
    }
}

/// θ ← θ − α_θ∇θ and w ← w − α_w∇w through [`SgdFromGrads`].
pub(crate) fn sgd_step<P: Module, V: Module>(
    policy: P,
    value: V,
    grads: &mut burn::tensor::Gradients,
    alpha_theta: f64,
    alpha_w: f64,
) -> (P, V) {
    let policy = policy.map(&mut SgdFromGrads { grads, lr: alpha_theta });
    let value = value.map(&mut SgdFromGrads { grads, lr: alpha_w });
    (policy, value)
}

/// θ ← θ − lr·∇θ for every parameter with a gradient: Burn's `Sgd` step (no momentum or decay)
/// without `GradientsParams` and the optimiser's per-parameter state.
struct SgdFromGrads<'a> {
    grads: &'a mut burn::tensor::Gradients,
    lr: f64,
}

impl burn::module::ModuleMapper for SgdFromGrads<'_> {
    fn map_float<const D: usize>(&mut self, param: burn::module::Param<Tensor<D>>) -> burn::module::Param<Tensor<D>> {
        let (id, tensor, mapper) = param.consume();
        let tensor = match tensor.grad_remove(self.grads) {
            Some(g) => (tensor.inner() - g.mul_scalar(self.lr)).autodiff().require_grad(),
            None => tensor,
        };
        burn::module::Param::from_mapped_value(id, tensor, mapper)
    }
}

struct FiniteCheck(bool);

impl burn::module::ModuleVisitor for FiniteCheck {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
        if self.0 {
            let data = param.val().into_data();
            self.0 = data.iter::<f32>().all(f32::is_finite);
        }
    }
}
