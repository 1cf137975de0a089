//! Vectorised seeds: K runs of one configuration in lock-step, as one batched model.
//!
//! Each run is a [`Lane`]: its own environment, its own per-episode random stream, its own
//! episode counter and tally. Only the parameters are shared storage (`[K, …]` tensors), and no
//! operation reduces across the run axis: the loss is the *sum* of the K runs' losses, so run k's
//! gradient is exactly its solo gradient. With plain SGD every run's parameters, actions and
//! records are bit-identical to the same seed trained alone (tested); a run that finishes or
//! diverges leaves the batch ([`BatchAgent::retain`]) without touching the others.
//!
//! Adam is not offered here: its step counter is per tensor, not per run.

mod actor_critic;
mod reinforce;

use super::agent::{sgd_step, Logits};
use super::{neg_score_weights, EpisodeStats, Tally, Timing};
use crate::env::Env;
use crate::param::{
    host, retain, runs_tensor, AnyPolicy, AnyValue, BatchedPolicy, BatchedValue, HostPolicy, HostValue,
};
use crate::rng::{self, Stream};
use burn::module::Module;
use burn::prelude::*;
use rand::rngs::StdRng;
use std::time::Instant;

/// One run inside a batch.
pub struct Lane {
    /// The caller's name for this run (e.g. its index in a sweep).
    pub id: usize,
    pub seed: u64,
    /// Episodes finished so far; the one in progress draws from stream (seed, Episode, episode).
    pub episode: usize,
    pub env: Box<dyn Env>,
    rng: StdRng,
    // Actor-critic's state between ticks.
    in_episode: bool,
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    /// Value features of `obs` and `next_obs`.
    s_phi: Vec<f32>,
    next_phi: Vec<f32>,
    tally: Tally,
    i_factor: f64,
}

impl Lane {
    pub fn new(id: usize, seed: u64, first_episode: usize, env: Box<dyn Env>) -> Self {
        Lane {
            id,
            seed,
            episode: first_episode,
            env,
            rng: rng::stream(seed, Stream::Episode, first_episode as u64),
            in_episode: false,
            obs: Vec::new(),
            next_obs: Vec::new(),
            s_phi: Vec::new(),
            next_phi: Vec::new(),
            tally: Tally::default(),
            i_factor: 1.0,
        }
    }

    fn next_episode(&mut self) {
        self.episode += 1;
        self.rng = rng::stream(self.seed, Stream::Episode, self.episode as u64);
        self.in_episode = false;
    }
}

/// A learner that advances every lane of a batch at once.
pub trait BatchLearner {
    /// Advance the batch (actor-critic: one step of every lane; REINFORCE: one episode of every
    /// lane and its update); the episodes that ended, as (lane position, stats).
    fn advance(&mut self, agent: &mut BatchAgent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)>;
}

pub use actor_critic::BatchActorCritic;
pub use reinforce::BatchReinforce;

/// What the caller wants of a lane after one of its episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    Continue,
    Leave,
}

/// The batch right after some episodes ended: the lanes' parameters, copied out on demand.
pub struct Snapshot<'a> {
    agent: &'a BatchAgent,
    /// Every lane's parameters, when most lanes ended at once (REINFORCE's rounds): one copy of
    /// each batched tensor is then cheaper than one slice per lane and tensor.
    all: Option<(Vec<HostPolicy>, Vec<HostValue>)>,
}

/// One lane's parameters, on the host.
pub struct LaneParams {
    pub policy: HostPolicy,
    pub value: HostValue,
    /// Every parameter is finite.
    pub finite: bool,
}

impl Snapshot<'_> {
    /// Where the whole batch's time has gone so far.
    pub fn timing(&self) -> Timing {
        self.agent.timing
    }

    /// The lane at `position`.
    pub fn lane(&self, position: usize) -> LaneParams {
        let (policy, value) = match &self.all {
            Some((policies, values)) => (policies[position].clone(), values[position].clone()),
            None => (
                self.agent.policy().lane_host(position),
                self.agent.value().lane_host(position),
            ),
        };
        let finite = policy.is_finite() && value.is_finite();
        LaneParams { policy, value, finite }
    }
}

/// Run the lanes until each has left: after every episode, `on_episode(lane, stats, snapshot,
/// position)` decides whether its lane goes on.
pub fn lockstep(
    learner: &mut dyn BatchLearner,
    agent: &mut BatchAgent,
    mut lanes: Vec<Lane>,
    mut on_episode: impl FnMut(&Lane, &EpisodeStats, &Snapshot, usize) -> Next,
) {
    while !lanes.is_empty() {
        let ended = learner.advance(agent, &mut lanes);
        if ended.is_empty() {
            continue;
        }
        let snapshot = agent.snapshot(ended.len());
        let mut leave = Vec::new();
        for (position, stats) in ended {
            let lane = &mut lanes[position];
            lane.next_episode();
            if on_episode(lane, &stats, &snapshot, position) == Next::Leave {
                leave.push(position);
            }
        }
        drop(snapshot);
        if !leave.is_empty() {
            let keep: Vec<usize> = (0..lanes.len()).filter(|p| !leave.contains(p)).collect();
            let mut p = 0;
            lanes.retain(|_| {
                p += 1;
                !leave.contains(&(p - 1))
            });
            if !keep.is_empty() {
                agent.retain(&keep);
            }
        }
    }
}

/// K policies and values, stepped together by plain SGD with one α_θ and one α_w.
pub struct BatchAgent {
    policy: Option<BatchedPolicy>,
    value: Option<BatchedValue>,
    /// Every run's θ on the host, to act from; copied lazily after each update.
    acting: Option<Vec<HostPolicy>>,
    pub alpha_theta: f64,
    pub alpha_w: f64,
    device: Device,
    pub timing: Timing,
}

impl BatchAgent {
    /// Stack the runs' initial modules (all of one spec); `device` must be an autodiff device.
    pub fn new(policies: &[AnyPolicy], values: &[AnyValue], alpha_theta: f64, alpha_w: f64, device: &Device) -> Self {
        BatchAgent {
            policy: Some(BatchedPolicy::stack(policies, device)),
            value: Some(BatchedValue::stack(values, device)),
            acting: None,
            alpha_theta,
            alpha_w,
            device: device.clone(),
            timing: Timing::default(),
        }
    }

    pub fn runs(&self) -> usize {
        self.policy().runs()
    }

    pub fn policy(&self) -> &BatchedPolicy {
        self.policy.as_ref().expect("policy is present between updates")
    }

    pub fn value(&self) -> &BatchedValue {
        self.value.as_ref().expect("value is present between updates")
    }

    /// The parameters after `ended` of the lanes' episodes ended; a whole-batch copy of the
    /// policies also serves the next acting.
    fn snapshot(&mut self, ended: usize) -> Snapshot<'_> {
        let all = if 2 * ended >= self.runs() {
            if self.acting.is_none() {
                self.acting = Some(self.policy().to_host());
            }
            Some((self.acting.clone().expect("just set"), self.value().to_host()))
        } else {
            None
        };
        Snapshot { agent: self, all }
    }

    /// π(·|s) of every run for one state each (`phi`: K feature rows), from the host copies of
    /// θ, run-major.
    pub fn action_probs(&mut self, phi: &[f32]) -> Vec<f32> {
        let t0 = Instant::now();
        if self.acting.is_none() {
            self.acting = Some(self.policy().to_host());
        }
        let acting = self.acting.as_ref().expect("just set");
        let d = phi.len() / acting.len();
        let probs = acting
            .iter()
            .enumerate()
            .flat_map(|(k, pi)| pi.probs(&phi[k * d..(k + 1) * d]))
            .collect();
        self.timing.act += t0.elapsed();
        probs
    }

    /// h(S, ·, θ_k) on the autodiff device for `rows` policy-feature rows per run, with a host
    /// copy (run-major).
    pub fn policy_logits(&mut self, phi: &[f32], rows: usize) -> Logits<3> {
        let t0 = Instant::now();
        let k = self.runs();
        let x = runs_tensor(phi, k, rows, phi.len() / (k * rows), &self.device);
        let z = self.policy().logits(x);
        let host = host(z.clone());
        self.timing.forward_backward += t0.elapsed();
        Logits { z, host }
    }

    /// v̂ on the autodiff device for `rows` value-feature rows per run, plus a host copy.
    pub fn values(&mut self, phi: &[f32], rows: usize) -> (Tensor<3>, Vec<f32>) {
        let t0 = Instant::now();
        let k = self.runs();
        let v = self
            .value()
            .value(runs_tensor(phi, k, rows, phi.len() / (k * rows), &self.device));
        let host_v = host(v.clone());
        self.timing.forward_backward += t0.elapsed();
        (v, host_v)
    }

    /// v̂ of one value-feature row per run, without building a graph.
    pub fn values_untracked(&mut self, phi: &[f32]) -> Vec<f32> {
        let k = self.runs();
        let plain = self.device.clone().without_autodiff();
        host(
            self.value()
                .valid()
                .value(runs_tensor(phi, k, 1, phi.len() / k, &plain)),
        )
    }

    /// Each run's step on J = Σ_t c_θ[t] ln π(A_t|S_t) + Σ_t c_w[t] v̂(S_t) (see
    /// [`super::Agent::ascend`]); `logits` and `v` hold each run's rows, `c_w` one coefficient per
    /// row of `v`. A run whose coefficients are all 0 is left unchanged.
    pub fn ascend(&mut self, logits: Logits<3>, actions: &[usize], c_theta: &[f32], v: Tensor<3>, c_w: &[f32]) {
        let t0 = Instant::now();
        let [k, rows, n_actions] = logits.z.dims();
        debug_assert_eq!(actions.len(), k * rows);
        let g = neg_score_weights(&logits.host, n_actions, actions, c_theta);
        let neg_c_w: Vec<f32> = c_w.iter().map(|x| -x).collect();
        // As alone: weighted sums as [1, n] · [n, 1] products per run. Summed over runs, never
        // averaged: run k's gradient is its own loss's gradient.
        let value_rows = v.dims()[1];
        let value_term = runs_tensor(&neg_c_w, k, 1, value_rows, &self.device).matmul(v);
        let loss = if rows == 1 {
            let policy_term = logits.z.matmul(runs_tensor(&g, k, n_actions, 1, &self.device));
            (policy_term + value_term).sum()
        } else {
            (logits.z * runs_tensor(&g, k, rows, n_actions, &self.device)).sum() + value_term.sum()
        };
        let mut grads = loss.backward();
        let t1 = Instant::now();
        self.timing.forward_backward += t1 - t0;
        let policy = self.policy.take().expect("policy");
        let value = self.value.take().expect("value");
        let (policy, value) = sgd_step(policy, value, &mut grads, self.alpha_theta, self.alpha_w);
        self.policy = Some(policy);
        self.value = Some(value);
        self.acting = None;
        self.timing.optimizer += t1.elapsed();
    }

    /// Keep only the runs at positions `keep`.
    pub fn retain(&mut self, keep: &[usize]) {
        let policy = self.policy.take().expect("policy");
        let value = self.value.take().expect("value");
        self.policy = Some(retain(policy, keep, &self.device));
        self.value = Some(retain(value, keep, &self.device));
        self.acting = None;
    }
}

#[cfg(test)]
mod tests;
