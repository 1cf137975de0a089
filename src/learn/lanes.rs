//! Runs as lanes: a run alone is a batch of one.
//!
//! Each run is a [`Lane`]: its own environment, its own per-episode random stream, its own
//! episode counter, discount and behaviour. Only the parameters are shared storage (the
//! [`Agent`]'s `[K, …]` tensors, each lane with its own step sizes), and no operation reduces
//! across lanes: the loss is the *sum* of the lanes' losses, so lane k's gradient is exactly its
//! own. Every lane's parameters, actions and records are therefore bit-identical to the same run
//! trained alone (tested); a lane that finishes or diverges leaves ([`lockstep`]) without
//! touching the others.

use super::{Agent, Behaviour, EpisodeStats, LaneParams, Learner, RolloutState, Timing, UpdateStats};
use crate::env::{Env, VecEnv};
use crate::rng::{self, Stream};
use rand::rngs::StdRng;
use std::any::Any;

/// One run inside a batch.
pub struct Lane {
    /// The caller's name for this run (e.g. its index in a sweep).
    pub id: usize,
    pub seed: u64,
    /// Episodes finished so far; the one in progress draws from stream (seed, Episode, episode).
    pub episode: usize,
    pub env: Box<dyn Env>,
    /// The run's N environments, for a learner shaped by rollouts (none for the episodic ones,
    /// which step `env` with the per-episode streams).
    pub vector: Option<VecEnv>,
    /// γ of this run.
    pub gamma: f64,
    /// How this run draws its actions from π.
    pub behaviour: Behaviour,
    /// Environment steps taken before the current one, over all episodes.
    pub steps: u64,
    /// The study's per-step cosine learning-rate cycle, T_max (`None`: the step sizes as given).
    pub cosine_period: Option<u64>,
    /// A rollout run's budget of environment steps, the horizon of its schedules.
    pub timesteps: Option<u64>,
    pub(crate) rng: StdRng,
    /// The learner's state between calls (its own type): an episodic learner's episode in
    /// progress (`None` between episodes), a rollout learner's episodes in its environments.
    pub(crate) state: Option<Box<dyn Any + Send>>,
}

impl Lane {
    pub fn new(
        id: usize,
        seed: u64,
        first_episode: usize,
        env: Box<dyn Env>,
        gamma: f64,
        behaviour: Behaviour,
    ) -> Self {
        Lane {
            id,
            seed,
            episode: first_episode,
            env,
            vector: None,
            gamma,
            behaviour,
            steps: 0,
            cosine_period: None,
            timesteps: None,
            rng: rng::stream(seed, Stream::Episode, first_episode as u64),
            state: None,
        }
    }

    /// A lane that has taken `steps` environment steps before (a resumed run), with the study's
    /// cosine cycle of period `cosine_period` if any.
    pub fn with_steps(mut self, steps: u64, cosine_period: Option<u64>) -> Self {
        self.steps = steps;
        self.cosine_period = cosine_period;
        self
    }

    /// The multiple of its step sizes this lane takes now: (1 + cos(π n / T_max)) / 2 after n
    /// steps with the study's cycle, else 1.
    pub fn rate_scale(&self) -> f64 {
        self.cosine_period.map_or(1.0, |t_max| cosine_scale(self.steps, t_max))
    }

    /// A lane that steps the N environments of `vector` (a learner shaped by rollouts) for a
    /// budget of `timesteps` steps.
    pub fn with_vector(mut self, vector: VecEnv, timesteps: u64) -> Self {
        self.vector = Some(vector);
        self.timesteps = Some(timesteps);
        self
    }

    /// The lane's next episode draws from `rng` instead of its keyed stream (for tests that
    /// script an episode).
    pub fn with_rng(mut self, rng: StdRng) -> Self {
        self.rng = rng;
        self
    }

    /// An episode ended. The learner's state stays: an episodic learner keeps none past an
    /// episode's end, and a rollout learner's goes on across its environments' episodes.
    fn next_episode(&mut self) {
        self.episode += 1;
        self.rng = rng::stream(self.seed, Stream::Episode, self.episode as u64);
    }

    /// A rollout learner's state between rollouts (what an interrupted run's checkpoint keeps).
    pub fn rollout_state(&self) -> Option<&RolloutState> {
        self.state.as_ref().and_then(|s| s.downcast_ref::<RolloutState>())
    }

    /// A resumed rollout run's lane: its learner's state as it was saved.
    pub fn with_rollout_state(mut self, state: RolloutState) -> Self {
        self.keep_state(state);
        self
    }

    /// The learner's state of the episode in progress, taken out for one tick.
    pub(crate) fn take_state<T: Any + Send>(&mut self) -> Option<T> {
        self.state.take().and_then(|s| s.downcast::<T>().ok()).map(|s| *s)
    }

    /// Keep the learner's state until the next tick.
    pub(crate) fn keep_state<T: Any + Send>(&mut self, state: T) {
        self.state = Some(Box::new(state));
    }
}

/// The study's learning-rate cycle, lr(n) = lr₀ (1 + cos(π n / T_max)) / 2 after n steps: 1 at
/// n = 0, 0 at T_max, 1 again at 2·T_max (PyTorch's `CosineAnnealingLR` stepped past its period).
pub fn cosine_scale(n: u64, t_max: u64) -> f64 {
    (1.0 + (std::f64::consts::PI * n as f64 / t_max.max(1) as f64).cos()) / 2.0
}

/// What the caller wants of a lane after one of its episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Next {
    Continue,
    Leave,
}

/// The batch right after some episodes ended: the lanes' parameters, copied out on demand.
pub struct Snapshot<'a> {
    agent: &'a mut Agent,
}

impl Snapshot<'_> {
    /// Where the whole batch's time has gone so far.
    pub fn timing(&self) -> Timing {
        self.agent.timing
    }

    /// The parameters of the lane at `position`, and whether every one is finite.
    pub fn lane(&mut self, position: usize) -> std::io::Result<(LaneParams, bool)> {
        self.agent.lane_params(position)
    }
}

/// What a lane did that its caller records.
pub enum Event<'a> {
    /// An episode ended (the lane's `episode` counts it already).
    Episode(&'a EpisodeStats),
    /// A rollout learner made an update (after the episodes that ended in its rollout).
    Update(&'a UpdateStats),
}

/// Run the lanes until each has left: after every episode and every rollout update,
/// `on_event(lane, event, snapshot, position)` decides whether its lane goes on.
pub fn lockstep(
    learner: &mut dyn Learner,
    agent: &mut Agent,
    mut lanes: Vec<Lane>,
    mut on_event: impl FnMut(&Lane, Event, &mut Snapshot, usize) -> Next,
) {
    while !lanes.is_empty() {
        let ended = learner.advance(agent, &mut lanes);
        let updates = learner.take_updates();
        if ended.is_empty() && updates.is_empty() {
            continue;
        }
        let mut snapshot = Snapshot { agent };
        let mut leave = Vec::new();
        for (position, stats) in ended {
            let lane = &mut lanes[position];
            lane.next_episode();
            if !leave.contains(&position)
                && on_event(lane, Event::Episode(&stats), &mut snapshot, position) == Next::Leave
            {
                leave.push(position);
            }
        }
        for (position, update) in updates {
            if !leave.contains(&position)
                && on_event(&lanes[position], Event::Update(&update), &mut snapshot, position) == Next::Leave
            {
                leave.push(position);
            }
        }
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

/// One episode of a single lane (tests and small tools): `advance` until it ends.
pub fn episode(learner: &mut dyn Learner, agent: &mut Agent, lane: &mut Lane) -> EpisodeStats {
    loop {
        if let Some((_, stats)) = learner.advance(agent, std::slice::from_mut(lane)).pop() {
            return stats;
        }
    }
}
