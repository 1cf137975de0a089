//! One rollout of n steps in each of N environments, for every lane: what the algorithms shaped
//! by rollouts collect before they learn (Stable-Baselines3's `collect_rollouts`), the
//! advantages of its steps by GAE(λ), and the episodes that ended in it.
//!
//! Rows are lane-major, and within a lane t-major, then environment: row t·N + i of lane k is
//! environment i's step t. The N observations the next rollout starts from, and those time
//! limits cut, are only bootstraps: they are evaluated untracked.

use super::gae::{advantages, value_targets, RolloutStep, StepEnd};
use super::{Agent, EpisodeStats, Lane, Pi, Rollout, RolloutState};
use crate::env::Action;
use crate::rng::{self, Stream};

/// One environment step of a rollout.
pub(crate) struct Taken {
    pub pi: Pi,
    pub action: Action,
    /// The environment's reward, and the one learnt from (normalised with `--normalize`).
    pub reward: f64,
    pub normalized_reward: f64,
    pub terminated: bool,
    pub truncated: bool,
}

/// Every lane's rollout.
pub(crate) struct Collected {
    /// Each lane's episodes in progress, as the rollout began.
    states: Vec<RolloutState>,
    /// Steps per environment, and environments per lane.
    n: usize,
    envs: usize,
    /// Rows per lane: n·N.
    pub m: usize,
    pub policy_phi: Vec<f32>,
    pub value_phi: Vec<f32>,
    /// The observations the next rollout starts from, N per lane.
    last_phi: Vec<f32>,
    /// The observations time limits cut, `cut_rows` per lane (zero-padded).
    cut_phi: Vec<f32>,
    cut_rows: usize,
    /// Each lane's cut steps: (the step's row, its terminal observation's row among the cut rows).
    cut_at: Vec<Vec<(usize, usize)>>,
    pub taken: Vec<Vec<Taken>>,
}

/// Collect n steps in every environment of every lane, acting from the host copies of θ; lane
/// k's actions draw from (seed, `Rollout`, its rollouts so far). `cut_rows` is the fixed number of
/// rows kept per lane for cut observations, so that a lane's passes have the same rows alone and
/// in a batch.
pub(crate) fn collect(rollout: &Rollout, cut_rows: usize, agent: &mut Agent, lanes: &mut [Lane]) -> Collected {
    let (k, n, envs) = (lanes.len(), rollout.n_steps, rollout.envs);
    let m = n * envs;
    let states: Vec<RolloutState> = lanes
        .iter_mut()
        .map(|lane| lane.take_state().unwrap_or_else(|| RolloutState::new(envs)))
        .collect();
    let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
    let mut c = Collected {
        n,
        envs,
        m,
        policy_phi: vec![0.0f32; k * m * dp],
        value_phi: vec![0.0f32; k * m * dv],
        last_phi: vec![0.0f32; k * envs * dv],
        cut_phi: vec![0.0f32; k * cut_rows * dv],
        cut_rows,
        cut_at: vec![Vec::new(); k],
        taken: (0..k).map(|_| Vec::with_capacity(m)).collect(),
        states: Vec::new(),
    };
    agent.copy_policies_out();
    let mut rngs: Vec<_> = lanes
        .iter()
        .zip(&states)
        .map(|(lane, st)| rng::stream(lane.seed, Stream::Rollout, st.rollouts))
        .collect();
    let mut phi = Vec::with_capacity(dp.max(dv));
    for t in 0..n {
        for (l, lane) in lanes.iter_mut().enumerate() {
            let vector = lane
                .vector
                .as_mut()
                .expect("a rollout lane steps a vector of environments");
            // This step's rows of the lane, one per environment, in order.
            let rows = l * m + t * envs..l * m + (t + 1) * envs;
            for (i, row) in rows.clone().enumerate() {
                let obs = vector.observation(i);
                phi.clear();
                agent.policy_features(obs, &mut phi);
                c.policy_phi[row * dp..(row + 1) * dp].copy_from_slice(&phi);
                phi.clear();
                agent.value_features(obs, &mut phi);
                c.value_phi[row * dv..(row + 1) * dv].copy_from_slice(&phi);
            }
            let pis = agent.lane_pis(l, &c.policy_phi[rows.start * dp..rows.end * dp], envs);
            let actions: Vec<Action> = pis.iter().map(|pi| pi.choose(&lane.behaviour, &mut rngs[l])).collect();
            for (i, (step, pi)) in vector.step(&actions).into_iter().zip(pis).enumerate() {
                if step.truncated && !step.terminated {
                    let cut = c.cut_at[l].len();
                    let obs = step.terminal_obs.as_deref().expect("a done keeps its observation");
                    let row = (l * cut_rows + cut) * dv;
                    phi.clear();
                    agent.value_features(obs, &mut phi);
                    c.cut_phi[row..row + dv].copy_from_slice(&phi);
                    c.cut_at[l].push((t * envs + i, cut));
                }
                c.taken[l].push(Taken {
                    pi,
                    action: actions[i],
                    reward: step.reward,
                    normalized_reward: step.normalized_reward,
                    terminated: step.terminated,
                    truncated: step.truncated,
                });
            }
            lane.steps += envs as u64;
        }
    }
    for (l, lane) in lanes.iter().enumerate() {
        let vector = lane
            .vector
            .as_ref()
            .expect("a rollout lane steps a vector of environments");
        for i in 0..envs {
            let row = (l * envs + i) * dv;
            phi.clear();
            agent.value_features(vector.observation(i), &mut phi);
            c.last_phi[row..row + dv].copy_from_slice(&phi);
        }
    }
    c.states = states;
    c
}

impl Collected {
    /// Lane `l`'s rollouts before this one (this one's index in its streams).
    pub(crate) fn rollout_index(&self, l: usize) -> u64 {
        self.states[l].rollouts
    }

    /// Â and G = Â + v̂ of every row, environment by environment, from `v_host`, the value of
    /// every row as the learner evaluated it; the bootstraps (the next rollout's first
    /// observations, the cut ones) are evaluated here, untracked.
    pub(crate) fn advantages(
        &self,
        agent: &Agent,
        v_host: &[f32],
        lanes: &[Lane],
        gae_lambda: f64,
    ) -> (Vec<f64>, Vec<f64>) {
        let (k, m, n, envs) = (lanes.len(), self.m, self.n, self.envs);
        let last_values = agent.values_untracked_rows(&self.last_phi, envs);
        let cut_values = if self.cut_at.iter().any(|c| !c.is_empty()) {
            agent.values_untracked_rows(&self.cut_phi, self.cut_rows)
        } else {
            Vec::new()
        };
        let mut adv = vec![0.0f64; k * m];
        let mut targets = vec![0.0f64; k * m];
        for l in 0..k {
            let v_lane = &v_host[l * m..(l + 1) * m];
            let cut_value = |row: usize| {
                let &(_, cut) = self.cut_at[l]
                    .iter()
                    .find(|(r, _)| *r == row)
                    .expect("a cut step has its row");
                cut_values[l * self.cut_rows + cut] as f64
            };
            for i in 0..envs {
                let steps: Vec<RolloutStep> = (0..n)
                    .map(|t| {
                        let row = t * envs + i;
                        let s = &self.taken[l][row];
                        RolloutStep {
                            reward: s.normalized_reward,
                            value: v_lane[row] as f64,
                            end: if s.terminated {
                                StepEnd::Terminated
                            } else if s.truncated {
                                StepEnd::Truncated {
                                    terminal_value: cut_value(row),
                                }
                            } else {
                                StepEnd::Continues
                            },
                        }
                    })
                    .collect();
                let last = last_values[l * envs + i] as f64;
                let a = advantages(&steps, last, lanes[l].gamma, gae_lambda);
                let g = value_targets(&steps, &a);
                for t in 0..n {
                    adv[l * m + t * envs + i] = a[t];
                    targets[l * m + t * envs + i] = g[t];
                }
            }
        }
        (adv, targets)
    }

    /// The episodes that ended in this rollout, each step tallied with the advantage its update
    /// used (`used`) and its value error G − v̂ (`targets`, `v_host`); the lanes keep their
    /// episodes in progress for the next rollout.
    pub(crate) fn finish(
        self,
        lanes: &mut [Lane],
        used: &[f64],
        targets: &[f64],
        v_host: &[f32],
    ) -> Vec<(usize, EpisodeStats)> {
        let (m, n, envs) = (self.m, self.n, self.envs);
        let mut ended = Vec::new();
        for (l, (lane, mut st)) in lanes.iter_mut().zip(self.states).enumerate() {
            let before = lane.steps - m as u64;
            for t in 0..n {
                for i in 0..envs {
                    let (row, at) = (t * envs + i, l * m + t * envs + i);
                    let s = &self.taken[l][row];
                    let tally = &mut st.tallies[i];
                    tally.act(&s.pi, s.action, s.reward);
                    let error = targets[at] - v_host[at] as f64;
                    tally.update(used[at], s.pi.log_prob(s.action), Some(error));
                    if s.terminated || s.truncated {
                        let mut episode = std::mem::take(tally).finish(s.terminated, s.truncated);
                        episode.env = Some(i);
                        episode.ended_at_step = Some(before + ((t + 1) * envs) as u64);
                        ended.push((l, episode));
                    }
                }
            }
            st.rollouts += 1;
            lane.keep_state(st);
        }
        ended
    }
}
