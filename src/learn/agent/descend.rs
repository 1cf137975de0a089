//! The one optimiser path: loss → one `backward()` → each module's gradients → each module's
//! optimiser step, every lane at its own step size; and the optimisers' state, to resume a run.

use super::loss::Loss;
use super::store::Params;
use super::Agent;
use crate::kernels::squares::sums_of_squares;
use crate::learn::optim::{Grads, LaneAdam, LaneRates, OptimizerKind, OptimizerState, Rule, SgdFromGrads};
use crate::param::{ReadFloats, LN_SIGMA_OUTPUT};
use burn::module::Module;
use burn::module::ParamId;
use burn::optim::{GradientsParams, ModuleOptimizer};
use std::time::Instant;

/// How parameters move after `backward()`.
pub(super) enum Optim {
    /// Plain SGD through [`SgdFromGrads`], a step size per lane.
    Sgd,
    /// Adam or RMSprop with its state per lane.
    Moments(LaneAdam),
    /// Burn's optimisers, for K = 1. Its `Adam` stays for runs resumed from checkpoints written
    /// before Adam kept its state per lane (they must resume exactly); its `Sgd` only in tests,
    /// as the reference [`SgdFromGrads`] is checked against.
    Burn {
        policy: ModuleOptimizer,
        value: ModuleOptimizer,
    },
}

impl Optim {
    pub(super) fn new(kind: OptimizerKind, adam_epsilon: f32, lanes: usize) -> Self {
        match kind.rule(adam_epsilon) {
            None => Optim::Sgd,
            Some(rule) => Optim::Moments(LaneAdam::with_rule(lanes, rule)),
        }
    }
}

/// PyTorch's `clip_grad_norm_` (with its 1e-6): the factor that brings a gradient of global norm
/// `norm` down to `max`, or 1.
pub fn clip_factor(norm: f64, max: f64) -> f32 {
    (max / (norm + 1e-6)).min(1.0) as f32
}

impl Agent {
    /// Step by Burn's own `Sgd` instead of [`SgdFromGrads`] (to test that they agree).
    #[cfg(test)]
    pub fn use_burn_sgd(&mut self) {
        self.optim = Optim::Burn {
            policy: burn::optim::SgdConfig::new().init(),
            value: burn::optim::SgdConfig::new().init(),
        };
    }

    /// Adam's or RMSprop's state, if the lanes step by one per lane.
    pub(super) fn adam(&self) -> Option<&LaneAdam> {
        match &self.optim {
            Optim::Moments(adam) => Some(adam),
            _ => None,
        }
    }

    /// Each lane's global gradient norm (over the policy's and the value's parameters together)
    /// before clipping, and the factor its gradient is multiplied by. A moment optimiser's
    /// gradients are taken to the host here (into `copies`), once, for its step.
    fn clip(
        &self,
        grads: &mut burn::tensor::Gradients,
        max: f64,
        copies: &mut Vec<(ParamId, ReadFloats)>,
    ) -> (Vec<f64>, Vec<f32>) {
        let lanes = self.lanes();
        let mut squares = vec![0.0f64; lanes];
        if matches!(self.optim, Optim::Sgd) {
            let (theta, w) = self.params().lane_gradients(grads);
            for (k, (t, w)) in theta.iter().zip(&w).enumerate() {
                squares[k] = t.0.iter().chain(&w.0).flatten().map(|&x| (x as f64) * (x as f64)).sum();
            }
        } else {
            self.params().host_gradients(grads, copies);
            // Each parameter's lane summed on its own, then added in the modules' order, so
            // that the sum's rounding is the same in every run.
            let chains: Vec<&[f32]> = copies.iter().flat_map(|(_, g)| g.chunks(g.len() / lanes)).collect();
            for (i, sum) in sums_of_squares(&chains).into_iter().enumerate() {
                squares[i % lanes] += sum;
            }
        }
        let norms: Vec<f64> = squares.into_iter().map(f64::sqrt).collect();
        let factors = norms.iter().map(|&n| clip_factor(n, max)).collect();
        (norms, factors)
    }

    /// loss → one backward → each module's gradients → each module's optimiser step.
    pub(super) fn descend(&mut self, loss: Loss, live: &[bool]) {
        let t0 = Instant::now();
        let mut grads = loss.backward();
        if self.form.log_std.holds_weights(self.form.distribution) {
            // ln σ is the bias alone: its weights never move.
            match self.params.as_ref().expect("params") {
                Params::One { policy, .. } => policy.hold_output_weights(&mut grads, LN_SIGMA_OUTPUT),
                Params::Lanes { policy, .. } => policy.hold_output_weights(&mut grads, LN_SIGMA_OUTPUT),
            }
        }
        let t1 = Instant::now();
        self.timing.forward_backward += t1 - t0;
        let scaled = self.rate_scales.take().map(|scales| {
            let by = |rates: &LaneRates| LaneRates(rates.0.iter().zip(&scales).map(|(a, s)| a * s).collect());
            (by(&self.alpha_theta), by(&self.alpha_w))
        });
        let (alpha_theta, alpha_w) = match &scaled {
            Some((t, w)) => (t, w),
            None => (&self.alpha_theta, &self.alpha_w),
        };
        let mut copies = Vec::new();
        let clip = self.max_grad_norm.map(|max| self.clip(&mut grads, max, &mut copies));
        let (alpha_theta, alpha_w, factors) = match (&clip, &self.optim) {
            // SGD has no gradient of its own to scale: the rate takes the factor.
            (Some((_, factors)), Optim::Sgd) => {
                let by =
                    |rates: &LaneRates| LaneRates(rates.0.iter().zip(factors).map(|(a, &f)| a * f as f64).collect());
                (&by(alpha_theta), &by(alpha_w), None)
            }
            (Some((_, factors)), _) => (alpha_theta, alpha_w, Some(&factors[..])),
            (None, _) => (alpha_theta, alpha_w, None),
        };
        let optim = &mut self.optim;
        self.params = Some(match self.params.take().expect("params") {
            Params::One { policy, value } => match optim {
                Optim::Burn {
                    policy: o_p,
                    value: o_v,
                } => {
                    let g_theta = GradientsParams::from_module(&mut grads, &policy);
                    let g_w = GradientsParams::from_module(&mut grads, &value);
                    Params::One {
                        policy: o_p.step(alpha_theta.0[0], policy, g_theta),
                        value: o_v.step(alpha_w.0[0], value, g_w),
                    }
                }
                _ => Params::One {
                    policy: step(optim, policy, &mut grads, &mut copies, alpha_theta, live, factors),
                    value: step(optim, value, &mut grads, &mut copies, alpha_w, live, factors),
                },
            },
            Params::Lanes { policy, value } => Params::Lanes {
                policy: step(optim, policy, &mut grads, &mut copies, alpha_theta, live, factors),
                value: step(optim, value, &mut grads, &mut copies, alpha_w, live, factors),
            },
        });
        if let Optim::Moments(adam) = &mut self.optim {
            adam.advance(live);
        }
        if let Some((norms, _)) = clip {
            self.grad_norms = norms;
        }
        self.cache.clear();
        self.timing.optimizer += t1.elapsed();
    }

    /// The optimisers' state (Adam's moments and step counts; nothing for SGD), to resume training.
    pub fn optimizer_state(&self) -> std::io::Result<OptimizerState> {
        match &self.optim {
            // The direct mapper keeps no state: a fresh Sgd's.
            Optim::Sgd => OptimizerState::sgd(),
            Optim::Moments(adam) => {
                let Some((policy, value)) = self.modules() else {
                    return Err(std::io::Error::other("a batch's Adam state is saved per lane"));
                };
                let ((m_policy, v_policy), (m_value, v_value)) = (adam.moments_of(policy), adam.moments_of(value));
                Ok(OptimizerState::Adam {
                    steps: adam.steps[0],
                    m: (m_policy, m_value),
                    v: (v_policy, v_value),
                })
            }
            Optim::Burn { policy, value } => {
                let bytes = |o: &ModuleOptimizer| {
                    o.into_bytes()
                        .map(|b| b.to_vec())
                        .map_err(|e| std::io::Error::other(format!("optimizer state: {e:?}")))
                };
                Ok(OptimizerState::Burn {
                    policy: bytes(policy)?,
                    value: bytes(value)?,
                })
            }
        }
    }

    /// Restore what [`Agent::optimizer_state`] saved into a run alone of the same `kind`; the
    /// modules must be the ones it was saved with.
    pub fn restore_optimizers(&mut self, kind: OptimizerKind, state: OptimizerState) -> anyhow::Result<()> {
        let Some((policy, value)) = self.modules() else {
            anyhow::bail!("optimiser state is restored into a run alone");
        };
        let rule = self.adam().map(LaneAdam::rule);
        match (kind, state) {
            (OptimizerKind::Sgd, _) => Ok(()),
            (OptimizerKind::Adam | OptimizerKind::Rmsprop, OptimizerState::Adam { steps, m, v }) => {
                let rule: Rule = rule.expect("a moment optimiser's agent keeps its rule");
                let mut adam = LaneAdam::with_rule(1, rule);
                adam.steps[0] = steps;
                adam.restore(policy, &m.0, &v.0);
                adam.restore(value, &m.1, &v.1);
                self.optim = Optim::Moments(adam);
                Ok(())
            }
            (OptimizerKind::Rmsprop, OptimizerState::Burn { .. }) => {
                anyhow::bail!("this checkpoint holds no RMSprop state")
            }
            // A checkpoint written before Adam kept its state per lane: Burn's own Adam goes on.
            (OptimizerKind::Adam, OptimizerState::Burn { policy, value }) => {
                let restore = |bytes: Vec<u8>| -> anyhow::Result<ModuleOptimizer> {
                    kind.init()
                        .from_bytes(burn::tensor::Bytes::from_bytes_vec(bytes))
                        .map_err(|e| anyhow::anyhow!("cannot restore the optimizer state: {e:?}"))
                };
                self.optim = Optim::Burn {
                    policy: restore(policy)?,
                    value: restore(value)?,
                };
                Ok(())
            }
        }
    }
}

/// One module's step by plain SGD, by Adam or by RMSprop, each lane at its own rate (and, for a
/// moment optimiser, its gradient scaled by `factors`), from the host `copies` of its
/// gradients where clipping took them.
fn step<M: Module>(
    optim: &mut Optim,
    module: M,
    grads: &mut burn::tensor::Gradients,
    copies: &mut Vec<(ParamId, ReadFloats)>,
    lr: &LaneRates,
    live: &[bool],
    factors: Option<&[f32]>,
) -> M {
    match optim {
        Optim::Sgd => module.map(&mut SgdFromGrads { grads, lr }),
        Optim::Moments(adam) if !copies.is_empty() => adam.step(module, Grads::Host(copies), lr, live, factors),
        Optim::Moments(adam) => adam.step(module, Grads::Tensors(grads), lr, live, factors),
        Optim::Burn { .. } => unreachable!("Burn's optimisers step a run alone's modules whole"),
    }
}
