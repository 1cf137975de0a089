//! A lane's parameters copied out after an episode: for a checkpoint, a best-so-far copy, and the
//! divergence check.

use super::store::Params;
use super::Agent;
use crate::learn::optim::LaneAdam;
use crate::learn::OptimizerState;
use crate::param::{AnyPolicy, AnyValue, BatchedPolicy, BatchedValue, HostPolicy, HostValue};
use burn::module::Module;
use burn::prelude::*;
use std::sync::Arc;

/// One lane's parameters copied out after an episode.
#[derive(Clone)]
// Moved a few times per episode at most; a Box would buy nothing measurable.
#[allow(clippy::large_enum_variant)]
pub enum LaneParams {
    /// A run alone: its modules and its optimisers' state.
    Modules {
        policy: AnyPolicy,
        value: AnyValue,
        optimizers: OptimizerState,
    },
    /// A lane of a batch, made into modules only for a file (shared with the batch's host
    /// copies until the next update: a snapshot copies nothing).
    Host {
        policy: Arc<HostPolicy>,
        value: Arc<HostValue>,
        /// Adam's state of the lane (none for plain SGD).
        adam: Option<HostAdam>,
    },
}

/// One lane's Adam state on the host: its updates and its moments.
#[derive(Clone)]
pub struct HostAdam {
    pub steps: u64,
    pub m: (Arc<HostPolicy>, Arc<HostValue>),
    pub v: (Arc<HostPolicy>, Arc<HostValue>),
}

impl Agent {
    /// Every parameter of a run alone is finite (the policy's host copy serves the next
    /// episode's acting too).
    fn one_is_finite(&mut self) -> bool {
        let params = self.params.as_ref().expect("parameters are present between updates");
        if !self.cache.policy(params, 0).is_finite() {
            return false;
        }
        let mut check = FiniteCheck(true);
        if let Some((_, value)) = self.modules() {
            value.visit(&mut check);
        }
        check.0
    }

    /// The parameters of the lane at `position`, and whether every one is finite.
    pub fn lane_params(&mut self, position: usize) -> std::io::Result<(LaneParams, bool)> {
        if self.modules().is_some() {
            if let Some(snapshot) = &self.cache.snapshot {
                return Ok(snapshot.clone());
            }
            let finite = self.one_is_finite();
            let optimizers = self.optimizer_state()?;
            let (policy, value) = self.modules().expect("one");
            let params = LaneParams::Modules {
                policy: policy.clone(),
                value: value.clone(),
                optimizers,
            };
            self.cache.snapshot = Some((params.clone(), finite));
            return Ok((params, finite));
        }
        let adam = self.lane_adam(position);
        let params = self.params.as_ref().expect("parameters are present between updates");
        let policy = self.cache.policy(params, position).clone();
        let value = self.cache.value(params, position).expect("a lane of a batch");
        let finite = *self.cache.finite[position].get_or_insert_with(|| policy.is_finite() && value.is_finite());
        Ok((LaneParams::Host { policy, value, adam }, finite))
    }

    /// Lane `k`'s Adam or RMSprop state on the host, from a batch (`None` for plain SGD).
    fn lane_adam(&mut self, k: usize) -> Option<HostAdam> {
        let params = self.params.as_ref().expect("parameters are present between updates");
        let (Params::Lanes { policy: p, value: v }, super::descend::Optim::Moments(adam)) = (params, &self.optim)
        else {
            return None;
        };
        let ((m_p, v_p), (m_v, v_v)) = self.cache.moments[k]
            .get_or_insert_with(|| lane_moments(adam, p, v, k))
            .clone();
        let steps = adam.steps[k];
        Some(HostAdam {
            steps,
            m: (m_p, m_v),
            v: (v_p, v_v),
        })
    }
}

/// One lane's moments on the host: (m, v) of its policy, (m, v) of its value.
pub(super) type LaneMoments = ((Arc<HostPolicy>, Arc<HostPolicy>), (Arc<HostValue>, Arc<HostValue>));

/// Lane `k`'s moments on the host, its slices of the optimiser's own host copies of them.
fn lane_moments(adam: &LaneAdam, policy: &BatchedPolicy, value: &BatchedValue, k: usize) -> LaneMoments {
    let policy_moment = |second: bool| {
        let mut host = policy.to_host_by(&[k], &mut |p, read| adam.read_moment(p, second, read));
        Arc::new(host.remove(0))
    };
    let value_moment = |second: bool| {
        let mut host = value.to_host_by(&[k], &mut |p, read| adam.read_moment(p, second, read));
        Arc::new(host.remove(0))
    };
    (
        (policy_moment(false), policy_moment(true)),
        (value_moment(false), value_moment(true)),
    )
}

struct FiniteCheck(bool);

impl burn::module::ModuleVisitor for FiniteCheck {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
        if self.0 {
            self.0 = crate::param::all_finite(&crate::param::read_floats(param.val()));
        }
    }
}
