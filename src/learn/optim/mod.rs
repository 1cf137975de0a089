//! Optimisers: which one a run uses, its state in a checkpoint, and each lane's step size. The
//! steps themselves are the children: [`sgd`] (plain SGD) and [`adam`] (Adam per lane).

mod adam;
mod sgd;

pub use adam::SB3_ADAM_EPSILON;
pub(crate) use adam::{host_gradients, Grads, LaneAdam, Rule, ADAM_EPSILON};
pub(crate) use sgd::SgdFromGrads;

use crate::param::{AnyPolicy, AnyValue};
use burn::optim::{AdamConfig, ModuleOptimizer, SgdConfig};
use serde::{Deserialize, Serialize};

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum OptimizerKind {
    /// Plain stochastic gradient steps, as in the study's pseudo-code.
    #[default]
    Sgd,
    /// Adam with β = (0.9, 0.999) and ε = 1e-8 (PyTorch's defaults; Burn's own ε is 1e-5), or
    /// 1e-5 for the rollout algorithms (Stable-Baselines3's).
    Adam,
    /// RMSprop in PyTorch's form, α = 0.99, ε = 1e-5 outside the root (Stable-Baselines3's A2C).
    Rmsprop,
}

impl crate::choices::Choices for OptimizerKind {
    const ALL: &'static [Self] = &[OptimizerKind::Sgd, OptimizerKind::Adam, OptimizerKind::Rmsprop];
}

impl OptimizerKind {
    /// Burn's optimiser of this kind (RMSprop has only pgrad's own, per lane: Burn's plain SGD
    /// stands in where its state bytes are asked for, as for SGD).
    pub(crate) fn init(self) -> ModuleOptimizer {
        match self {
            OptimizerKind::Sgd | OptimizerKind::Rmsprop => SgdConfig::new().init(),
            OptimizerKind::Adam => AdamConfig::new().with_epsilon(ADAM_EPSILON).init(),
        }
    }

    /// The update rule of a moment optimiser, Adam with ε `adam_epsilon`; none for SGD.
    pub(crate) fn rule(self, adam_epsilon: f32) -> Option<Rule> {
        match self {
            OptimizerKind::Sgd => None,
            OptimizerKind::Adam => Some(Rule::Adam { epsilon: adam_epsilon }),
            OptimizerKind::Rmsprop => Some(Rule::Rmsprop {
                alpha: 0.99,
                epsilon: 1e-5,
            }),
        }
    }
}

/// What an optimiser keeps between updates, to resume a run exactly.
#[derive(Clone, Debug)]
// Moved a few times per episode at most; a Box would buy nothing measurable.
#[allow(clippy::large_enum_variant)]
pub enum OptimizerState {
    /// Burn's optimiser records in burnpack bytes: a fresh `Sgd`'s for plain SGD (which keeps
    /// nothing), or Burn's `Adam` in checkpoints written before Adam kept its state per lane.
    Burn { policy: Vec<u8>, value: Vec<u8> },
    /// Adam: the updates made, and the first and second moments shaped as the modules.
    Adam {
        steps: u64,
        m: (AnyPolicy, AnyValue),
        v: (AnyPolicy, AnyValue),
    },
}

impl OptimizerState {
    /// The state of an optimiser that has made no step yet, shaped as `policy` and `value`.
    pub fn fresh(kind: OptimizerKind, policy: &AnyPolicy, value: &AnyValue) -> std::io::Result<Self> {
        match kind {
            OptimizerKind::Sgd => Self::sgd(),
            OptimizerKind::Adam | OptimizerKind::Rmsprop => {
                let adam = LaneAdam::new(1);
                Ok(OptimizerState::Adam {
                    steps: 0,
                    m: (adam.moments_of(policy).0, adam.moments_of(value).0),
                    v: (adam.moments_of(policy).1, adam.moments_of(value).1),
                })
            }
        }
    }

    /// What plain SGD (which keeps no state) saves: the bytes of a fresh `Sgd`, so that a run
    /// trained in a batch resumes alone.
    pub fn sgd() -> std::io::Result<Self> {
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
        Ok(OptimizerState::Burn {
            policy: bytes.clone(),
            value: bytes,
        })
    }
}

/// The step size of each lane, in lane order.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LaneRates(pub(crate) Vec<f64>);

impl LaneRates {
    /// One number when every lane has the same step size.
    fn uniform(&self) -> Option<f64> {
        let first = *self.0.first()?;
        self.0.iter().all(|&a| a.to_bits() == first.to_bits()).then_some(first)
    }

    pub(crate) fn retain(&mut self, keep: &[usize]) {
        self.0 = keep.iter().map(|&k| self.0[k]).collect();
    }
}

#[cfg(test)]
mod tests;
