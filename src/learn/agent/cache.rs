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
    /// Every lane's w on the host, once a snapshot has asked for one since the last update.
    values: Option<Vec<Arc<HostValue>>>,
    /// A run alone's snapshot (its modules, optimiser state and finiteness), made once between
    /// updates however many of its episodes end (a rollout learner's end several at once).
    pub(super) snapshot: Option<(LaneParams, bool)>,
    /// A batch's Adam or RMSprop moments on the host, each lane's (m, v) of the policy and of
    /// the value, copied once between updates (one copy per batched tensor: a lane's slice of one
    /// leaves burn-ndarray element by element, ~80 instructions a float) for every lane that
    /// ends an episode.
    pub(super) moments: Option<Vec<LaneMoments>>,
    /// Whether each lane's θ and w are all finite, once a snapshot has checked since the last
    /// update.
    pub(super) finite: Vec<Option<bool>>,
}

impl HostCache {
    pub(super) fn new(lanes: usize) -> Self {
        HostCache {
            acting: vec![None; lanes],
            values: None,
            snapshot: None,
            moments: None,
            finite: vec![None; lanes],
        }
    }

    /// The host copy of lane `k`'s θ. When no lane has one (after an update), every lane's is
    /// made, one copy of each batched tensor: every lane acts from it next, and a lane's slice
    /// of a tensor leaves burn-ndarray element by element (~80 instructions a float).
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

    /// Lane `k`'s w on the host (a batch only), from a copy of every lane's made when the
    /// first is asked for after an update: one copy of each batched tensor costs less than one
    /// lane's slice of it.
    pub(super) fn value(&mut self, params: &Params, k: usize) -> Option<Arc<HostValue>> {
        if self.values.is_none() {
            self.values = params.values_to_host().map(|v| v.into_iter().map(Arc::new).collect());
        }
        self.values.as_ref().map(|values| values[k].clone())
    }

    /// The parameters moved: every copy is stale.
    pub(super) fn clear(&mut self) {
        self.acting.iter_mut().for_each(|a| *a = None);
        self.values = None;
        self.snapshot = None;
        self.moments = None;
        self.finite.iter_mut().for_each(|f| *f = None);
    }

    /// Keep only the lanes at positions `keep`.
    pub(super) fn retain(&mut self, keep: &[usize]) {
        self.acting = keep.iter().map(|&k| self.acting[k].take()).collect();
        self.finite = keep.iter().map(|&k| self.finite[k]).collect();
        self.values = None;
        self.snapshot = None;
        self.moments = None;
    }
}
