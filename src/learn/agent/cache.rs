//! Host copies of the parameters, for acting and for snapshots. A tensor forward per step costs
//! several µs of per-op overhead, so lanes act from a host copy of θ, made when it is first needed
//! after an update and dropped by the next one.

use super::snapshot::{LaneMoments, LaneParams};
use super::store::Params;
use crate::param::{HostPolicy, HostValue};
use std::sync::Arc;

#[derive(Default)]
pub(super) struct HostCache {
    /// Every lane's θ on the host, to act from; a lane's copy is made when it is first needed.
    /// Shared (`Arc`) with the snapshots taken before the next update, which copy nothing.
    acting: Vec<Option<Arc<HostPolicy>>>,
    /// Each lane's w on the host, once a snapshot of that lane has asked for it since the last
    /// update (only its slices are copied: late in a run most updates end no lane's episode).
    values: Vec<Option<Arc<HostValue>>>,
    /// A run alone's snapshot (its modules, optimiser state and finiteness), made once between
    /// updates however many of its episodes end (a rollout learner's end several at once).
    pub(super) snapshot: Option<(LaneParams, bool)>,
    /// A batch's Adam or RMSprop moments on the host, each lane's (m, v) of the policy and of
    /// the value, copied from the optimiser's own once between updates for a lane that ends an
    /// episode (its slices alone).
    pub(super) moments: Vec<Option<LaneMoments>>,
    /// Whether each lane's θ and w are all finite, once a snapshot has checked since the last
    /// update.
    pub(super) finite: Vec<Option<bool>>,
}

impl HostCache {
    pub(super) fn new(lanes: usize) -> Self {
        HostCache {
            acting: vec![None; lanes],
            values: vec![None; lanes],
            snapshot: None,
            moments: vec![None; lanes],
            finite: vec![None; lanes],
        }
    }

    /// The host copy of lane `k`'s θ. When no lane has one (after an update), every lane's is
    /// made in one pass over each batched tensor: every lane acts from it next.
    pub(super) fn policy(&mut self, params: &Params, k: usize) -> &Arc<HostPolicy> {
        if self.acting.iter().all(Option::is_none) {
            self.acting = params
                .policies_to_host()
                .into_iter()
                .map(|p| Some(Arc::new(p)))
                .collect();
        }
        if self.acting[k].is_none() {
            self.acting[k] = Some(Arc::new(params.policy_to_host(k)));
        }
        self.acting[k].as_ref().expect("just set")
    }

    /// Every lane's host copy of θ.
    pub(super) fn policies(&mut self, params: &Params) {
        for k in 0..self.acting.len() {
            self.policy(params, k);
        }
    }

    /// Lane `k`'s w on the host (a batch only), copied when it is first asked for after an
    /// update.
    pub(super) fn value(&mut self, params: &Params, k: usize) -> Option<Arc<HostValue>> {
        if self.values[k].is_none() {
            self.values[k] = params.value_to_host(k).map(Arc::new);
        }
        self.values[k].clone()
    }

    /// The parameters moved: every copy is stale.
    pub(super) fn clear(&mut self) {
        self.acting.iter_mut().for_each(|a| *a = None);
        self.values.iter_mut().for_each(|v| *v = None);
        self.snapshot = None;
        self.moments.iter_mut().for_each(|m| *m = None);
        self.finite.iter_mut().for_each(|f| *f = None);
    }

    /// Keep only the lanes at positions `keep` (the parameters have not moved: their copies
    /// stay).
    pub(super) fn retain(&mut self, keep: &[usize]) {
        self.acting = keep.iter().map(|&k| self.acting[k].take()).collect();
        self.values = keep.iter().map(|&k| self.values[k].take()).collect();
        self.moments = keep.iter().map(|&k| self.moments[k].take()).collect();
        self.finite = keep.iter().map(|&k| self.finite[k]).collect();
        self.snapshot = None;
    }
}
