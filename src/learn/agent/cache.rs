//! Host copies of the parameters, for acting and for snapshots. A tensor forward per step costs
//! several µs of per-op overhead, so lanes act from a host copy of θ, made when it is first needed
//! after an update and dropped by the next one.

use super::snapshot::LaneParams;
use super::store::Params;
use crate::param::{BatchedPolicy, BatchedValue, HostPolicy, HostValue};

#[derive(Default)]
pub(super) struct HostCache {
    /// Every lane's θ on the host, to act from; a lane's copy is made when it is first needed.
    acting: Vec<Option<HostPolicy>>,
    /// Every lane's w on the host, when a snapshot copied the whole batch.
    values: Option<Vec<HostValue>>,
    /// A run alone's snapshot (its modules, optimiser state and finiteness), made once between
    /// updates however many of its episodes end (a rollout learner's end several at once).
    pub(super) snapshot: Option<(LaneParams, bool)>,
    /// A batch's Adam or RMSprop moments as modules, (m, v) of the policy and of the value, made
    /// once between updates for every lane that ends an episode.
    pub(super) moments: Option<((BatchedPolicy, BatchedPolicy), (BatchedValue, BatchedValue))>,
}

impl HostCache {
    pub(super) fn new(lanes: usize) -> Self {
        HostCache {
            acting: vec![None; lanes],
            values: None,
            snapshot: None,
            moments: None,
        }
    }

    /// The host copy of lane `k`'s θ (only its slices are copied).
    pub(super) fn policy(&mut self, params: &Params, k: usize) -> &HostPolicy {
        if self.acting[k].is_none() {
            self.acting[k] = Some(params.policy_to_host(k));
        }
        self.acting[k].as_ref().expect("just set")
    }

    /// Every lane's host copy of θ: one copy of each batched tensor when none is there yet.
    pub(super) fn policies(&mut self, params: &Params) -> &[Option<HostPolicy>] {
        if self.acting.iter().all(Option::is_none) {
            self.acting = params.policies_to_host().into_iter().map(Some).collect();
        }
        for k in 0..self.acting.len() {
            self.policy(params, k);
        }
        &self.acting
    }

    /// Copy every lane's w out at once (a batch only).
    pub(super) fn copy_values(&mut self, params: &Params) {
        self.values = params.values_to_host();
    }

    /// Lane `k`'s w on the host, from the whole-batch copy if there is one (a batch only).
    pub(super) fn value(&self, params: &Params, k: usize) -> Option<HostValue> {
        match &self.values {
            Some(values) => Some(values[k].clone()),
            None => params.value_to_host(k),
        }
    }

    /// The parameters moved: every copy is stale.
    pub(super) fn clear(&mut self) {
        self.acting.iter_mut().for_each(|a| *a = None);
        self.values = None;
        self.snapshot = None;
        self.moments = None;
    }

    /// Keep only the lanes at positions `keep`.
    pub(super) fn retain(&mut self, keep: &[usize]) {
        self.acting = keep.iter().map(|&k| self.acting[k].take()).collect();
        self.values = None;
        self.snapshot = None;
        self.moments = None;
    }
}
