//! The one optimiser path: loss → one `backward()` → each module's gradients → each module's
//! optimiser step, every lane at its own step size; and the optimisers' state, to resume a run.

use super::loss::Loss;
use super::store::Params;
use super::Agent;
use crate::learn::optim::{LaneAdam, LaneRates, OptimizerKind, OptimizerState, SgdFromGrads};
use burn::module::Module;
use burn::optim::{GradientsParams, ModuleOptimizer};
use std::time::Instant;

/// How parameters move after `backward()`.
pub(super) enum Optim {
    /// Plain SGD through [`SgdFromGrads`], a step size per lane.
    Sgd,
    /// Adam with its state per lane.
    Adam(LaneAdam),
    /// Burn's optimisers, for K = 1. Its `Adam` stays for runs resumed from checkpoints written
    /// before Adam kept its state per lane (they must resume exactly); its `Sgd` only in tests,
    /// as the reference [`SgdFromGrads`] is checked against.
    Burn {
        policy: ModuleOptimizer,
        value: ModuleOptimizer,
    },
}

impl Optim {
    pub(super) fn new(kind: OptimizerKind, lanes: usize) -> Self {
        match kind {
            OptimizerKind::Sgd => Optim::Sgd,
            OptimizerKind::Adam => Optim::Adam(LaneAdam::new(lanes)),
        }
    }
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

    /// Adam's state, if the lanes step by Adam per lane.
    pub(super) fn adam(&self) -> Option<&LaneAdam> {
        match &self.optim {
            Optim::Adam(adam) => Some(adam),
            _ => None,
        }
    }

    /// loss → one backward → each module's gradients → each module's optimiser step.
    pub(super) fn descend(&mut self, loss: Loss, live: &[bool]) {
        let t0 = Instant::now();
        let mut grads = loss.backward();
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
                    policy: step(optim, policy, &mut grads, alpha_theta, live),
                    value: step(optim, value, &mut grads, alpha_w, live),
                },
            },
            Params::Lanes { policy, value } => Params::Lanes {
                policy: step(optim, policy, &mut grads, alpha_theta, live),
                value: step(optim, value, &mut grads, alpha_w, live),
            },
        });
        if let Optim::Adam(adam) = &mut self.optim {
            adam.advance(live);
        }
        self.cache.clear();
        self.timing.optimizer += t1.elapsed();
    }

    /// The optimisers' state (Adam's moments and step counts; nothing for SGD), to resume training.
    pub fn optimizer_state(&self) -> std::io::Result<OptimizerState> {
        match &self.optim {
            // The direct mapper keeps no state: a fresh Sgd's.
            Optim::Sgd => OptimizerState::sgd(),
            Optim::Adam(adam) => {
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
        match (kind, state) {
            (OptimizerKind::Sgd, _) => Ok(()),
            (OptimizerKind::Adam, OptimizerState::Adam { steps, m, v }) => {
                let mut adam = LaneAdam::new(1);
                adam.steps[0] = steps;
                adam.restore(policy, &m.0, &v.0);
                adam.restore(value, &m.1, &v.1);
                self.optim = Optim::Adam(adam);
                Ok(())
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

/// One module's step by plain SGD or by Adam, each lane at its own rate.
fn step<M: Module>(
    optim: &mut Optim,
    module: M,
    grads: &mut burn::tensor::Gradients,
    lr: &LaneRates,
    live: &[bool],
) -> M {
    match optim {
        Optim::Sgd => module.map(&mut SgdFromGrads { grads, lr }),
        Optim::Adam(adam) => adam.step(module, grads, lr, live),
        Optim::Burn { .. } => unreachable!("Burn's optimisers step a run alone's modules whole"),
    }
}
