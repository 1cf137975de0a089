//! N copies of an environment stepped in lock-step, each reset automatically when its episode
//! ends, as Stable-Baselines3's `DummyVecEnv` does (Gymnasium's same-step autoreset): the
//! observation after a done is the reset one, and the terminal observation is handed back beside
//! it, so that a truncated episode can still be bootstrapped from where it was cut.
//!
//! Copy i's j-th episode starts from the stream (seed, `Reset`, i·2³² + j): its own, whatever the
//! other copies do, and a function of the seed alone. A copy's state is its reset and the actions
//! it has taken since (the dynamics are deterministic), which is how a checkpoint keeps it.
//!
//! With a [`Normalizer`] (`--normalize`), the observations and rewards the vector hands out are
//! `VecNormalize`'s, and each step's `reward` stays the environment's.

use super::normalize::{Normalization, Normalizer};
use super::{Action, Env};
use crate::rng::{self, Stream};
use serde::{Deserialize, Serialize};

/// What one copy's step returned.
#[derive(Clone, Debug, PartialEq)]
pub struct VecStep {
    /// The environment's reward (what the episode's return sums).
    pub reward: f64,
    /// The reward a learner trains on: `reward` scaled by the normalizer if there is one.
    pub normalized_reward: f64,
    pub terminated: bool,
    pub truncated: bool,
    /// The observation the episode ended at (`Some` exactly when it ended): the copy has been
    /// reset since, and shows its next episode's first observation.
    pub terminal_obs: Option<Vec<f32>>,
}

impl VecStep {
    pub fn done(&self) -> bool {
        self.terminated || self.truncated
    }
}

/// A vector of environments as a checkpoint keeps it ([`VecEnv::state`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct VecEnvState {
    begun: Vec<u64>,
    taken: Vec<Vec<Action>>,
    normalizer: Option<Normalizer>,
}

pub struct VecEnv {
    envs: Vec<Box<dyn Env>>,
    seed: u64,
    /// Episodes each copy has begun.
    begun: Vec<u64>,
    /// The actions each copy has taken in its episode in progress.
    taken: Vec<Vec<Action>>,
    dim: usize,
    /// The copies' current observations, copy-major.
    obs: Vec<f32>,
    /// `VecNormalize`, and the current observations as it standardised them.
    normalizer: Option<(Normalizer, Vec<f32>)>,
}

impl VecEnv {
    /// Reset every copy in `envs` (at least one, all of one environment) into its first episode.
    pub fn new(envs: Vec<Box<dyn Env>>, seed: u64) -> Self {
        let mut vec_env = VecEnv::unstarted(envs, seed);
        for i in 0..vec_env.len() {
            vec_env.reset(i);
        }
        vec_env
    }

    /// The copies in `envs` before any has begun an episode.
    fn unstarted(envs: Vec<Box<dyn Env>>, seed: u64) -> Self {
        assert!(!envs.is_empty(), "a vector of environments has at least one");
        let dim = envs[0].observation_dim();
        let n = envs.len();
        VecEnv {
            envs,
            seed,
            begun: vec![0; n],
            taken: vec![Vec::new(); n],
            dim,
            obs: vec![0.0; n * dim],
            normalizer: None,
        }
    }

    /// Normalise the observations and rewards as `VecNormalize` does, the returns discounted by
    /// `gamma`; the first observations are the first the statistics merge.
    pub fn normalized(mut self, gamma: f64) -> Self {
        let mut normalizer = Normalizer::new(self.dim, self.envs.len(), gamma);
        let mut seen = vec![0.0; self.obs.len()];
        normalizer.observe(&self.obs, &mut seen);
        self.normalizer = Some((normalizer, seen));
        self
    }

    /// The normalisation's statistics as they stand, if the vector normalises.
    pub fn normalization(&self) -> Option<&Normalization> {
        self.normalizer.as_ref().map(|(n, _)| &n.stats)
    }

    /// Copy i's next episode, from its own stream.
    fn reset(&mut self, i: usize) {
        let key = ((i as u64) << 32) | self.begun[i];
        let mut rng = rng::stream(self.seed, Stream::Reset, key);
        self.envs[i].reset(&mut rng);
        self.begun[i] += 1;
        self.taken[i].clear();
        self.write_obs(i);
    }

    fn write_obs(&mut self, i: usize) {
        let mut one = Vec::with_capacity(self.dim);
        self.envs[i].observe(&mut one);
        self.obs[i * self.dim..(i + 1) * self.dim].copy_from_slice(&one);
    }

    /// What a checkpoint keeps of the copies (and the normalisation) to go on exactly.
    pub fn state(&self) -> VecEnvState {
        VecEnvState {
            begun: self.begun.clone(),
            taken: self.taken.clone(),
            normalizer: self.normalizer.as_ref().map(|(n, _)| n.clone()),
        }
    }

    /// The copies in `envs` (fresh, as many as the state's) brought to a saved state: each reset
    /// into its episode in progress and stepped by the actions it had taken.
    pub fn restore(envs: Vec<Box<dyn Env>>, seed: u64, state: VecEnvState) -> Result<Self, String> {
        if envs.len() != state.begun.len() || envs.len() != state.taken.len() || state.begun.contains(&0) {
            return Err(format!(
                "the saved environments do not fit: {} copies here, {} saved",
                envs.len(),
                state.begun.len()
            ));
        }
        let mut vec_env = VecEnv::unstarted(envs, seed);
        // Each copy's episode in progress is the one before the count it saved.
        vec_env.begun = state.begun.iter().map(|b| b - 1).collect();
        for (i, actions) in state.taken.into_iter().enumerate() {
            vec_env.reset(i);
            for &action in &actions {
                let step = vec_env.envs[i].step(action);
                if step.terminated || step.truncated {
                    return Err(format!("environment {i}'s saved episode ends before its last action"));
                }
            }
            vec_env.taken[i] = actions;
            vec_env.write_obs(i);
        }
        if let Some(normalizer) = state.normalizer {
            if normalizer.stats.obs.mean.len() != vec_env.dim {
                return Err("the saved normalisation is for another observation".into());
            }
            let mut seen = vec![0.0; vec_env.obs.len()];
            normalizer.stats.normalize_obs(&vec_env.obs, &mut seen);
            vec_env.normalizer = Some((normalizer, seen));
        }
        Ok(vec_env)
    }

    /// How many copies.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    pub fn observation_dim(&self) -> usize {
        self.dim
    }

    /// Every copy's current observation as a learner sees it (normalised, if the vector
    /// normalises), copy-major.
    pub fn observations(&self) -> &[f32] {
        match &self.normalizer {
            Some((_, seen)) => seen,
            None => &self.obs,
        }
    }

    /// Copy i's current observation as a learner sees it.
    pub fn observation(&self, i: usize) -> &[f32] {
        &self.observations()[i * self.dim..(i + 1) * self.dim]
    }

    /// One copy of the environment (its spec and dynamics are every copy's).
    pub fn first(&self) -> &dyn Env {
        &*self.envs[0]
    }

    /// Step copy i by `actions[i]`; a copy whose episode ended is reset at once.
    pub fn step(&mut self, actions: &[Action]) -> Vec<VecStep> {
        assert_eq!(actions.len(), self.envs.len(), "one action per copy");
        let mut steps = Vec::with_capacity(actions.len());
        for (i, &action) in actions.iter().enumerate() {
            let step = self.envs[i].step(action);
            self.taken[i].push(action);
            let done = step.terminated || step.truncated;
            let terminal_obs = done.then(|| {
                let mut last = Vec::with_capacity(self.dim);
                self.envs[i].observe(&mut last);
                last
            });
            if done {
                self.reset(i);
            } else {
                self.write_obs(i);
            }
            steps.push(VecStep {
                reward: step.reward,
                normalized_reward: step.reward,
                terminated: step.terminated,
                truncated: step.truncated,
                terminal_obs,
            });
        }
        if let Some((normalizer, seen)) = &mut self.normalizer {
            // As VecNormalize: merge the observations shown now (the reset ones after a done),
            // then standardise them and the terminal ones by the merged statistics.
            normalizer.observe(&self.obs, seen);
            let rewards: Vec<f64> = steps.iter().map(|s| s.reward).collect();
            let dones: Vec<bool> = steps.iter().map(VecStep::done).collect();
            for (step, r) in steps.iter_mut().zip(normalizer.rewards(&rewards, &dones)) {
                step.normalized_reward = r;
                if let Some(last) = &mut step.terminal_obs {
                    let raw = last.clone();
                    normalizer.stats.normalize_obs(&raw, last);
                }
            }
        }
        steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::EnvKind;

    fn copies(n: usize, max_steps: usize) -> Vec<Box<dyn Env>> {
        (0..n).map(|_| EnvKind::Cartpole.make(max_steps)).collect()
    }

    fn obs_of(env: &dyn Env) -> Vec<f32> {
        let mut out = Vec::new();
        env.observe(&mut out);
        out
    }

    /// A copy truncated by its cap hands back the observation it was cut at, and shows the first
    /// observation of its next episode, drawn from its own stream; the other copy goes on.
    #[test]
    fn a_done_keeps_the_terminal_observation_and_shows_the_reset_one() {
        let mut vec_env = VecEnv::new(copies(2, 3), 11);
        // Copy 1 alone, as it should go: its first episode from (11, Reset, 1·2³² + 0).
        let mut alone = EnvKind::Cartpole.make(3);
        alone.reset(&mut rng::stream(11, Stream::Reset, 1 << 32));
        assert_eq!(vec_env.observation(1), &obs_of(&*alone)[..]);
        let push = [Action::Discrete(1), Action::Discrete(0)];
        for t in 0..3 {
            let steps = vec_env.step(&push);
            let step = alone.step(push[1]);
            assert_eq!((steps[1].reward, steps[1].terminated), (step.reward, step.terminated));
            if t < 2 {
                assert!(steps.iter().all(|s| !s.done() && s.terminal_obs.is_none()));
                assert_eq!(vec_env.observation(1), &obs_of(&*alone)[..]);
            } else {
                assert!(steps[1].truncated && !steps[1].terminated);
                assert_eq!(steps[1].terminal_obs.as_deref(), Some(&obs_of(&*alone)[..]));
                let mut next = EnvKind::Cartpole.make(3);
                next.reset(&mut rng::stream(11, Stream::Reset, (1 << 32) | 1));
                assert_eq!(vec_env.observation(1), &obs_of(&*next)[..]);
                assert_ne!(steps[1].terminal_obs.as_deref(), Some(vec_env.observation(1)));
            }
        }
    }

    /// A termination is handed back as one, with the state it ended in.
    #[test]
    fn a_termination_is_reported_with_its_observation() {
        let mut vec_env = VecEnv::new(copies(1, 500), 3);
        let mut steps = Vec::new();
        // Pushing one way always topples the pole well before the cap.
        for _ in 0..500 {
            steps = vec_env.step(&[Action::Discrete(1)]);
            if steps[0].done() {
                break;
            }
        }
        assert!(steps[0].terminated && !steps[0].truncated);
        let last = steps[0].terminal_obs.clone().expect("kept");
        let (x, theta) = (last[0].abs() as f64, last[2].abs() as f64);
        assert!(x > crate::env::CARTPOLE_X_THRESHOLD || theta > crate::env::CARTPOLE_THETA_THRESHOLD);
        assert!(vec_env.observation(0).iter().all(|o| o.abs() <= 0.05));
    }

    /// A normalised vector steps as the plain one does; it shows each observation standardised by
    /// the statistics of every observation shown so far (the first ones included), its terminal
    /// observations by the same, and its rewards scaled, while `reward` stays the environment's.
    #[test]
    fn a_normalized_vector_shows_standardised_observations_of_the_same_run() {
        use crate::env::normalize::{Normalizer, RunningMeanStd};
        let (n, cap) = (3, 4);
        let mut plain = VecEnv::new(copies(n, cap), 5);
        let mut normal = VecEnv::new(copies(n, cap), 5).normalized(0.9);
        let mut stats = RunningMeanStd::new(4);
        stats.update(plain.observations().iter().map(|&x| x as f64));
        let mut returns = Normalizer::new(1, n, 0.9);
        let actions = [Action::Discrete(0), Action::Discrete(1), Action::Discrete(1)];
        for t in 0..6 {
            let (a, b) = (plain.step(&actions), normal.step(&actions));
            stats.update(plain.observations().iter().map(|&x| x as f64));
            assert_eq!(&normal.normalization().expect("normalises").obs, &stats);
            let frozen = normal.normalization().expect("normalises").clone();
            let mut want = vec![0.0; plain.observations().len()];
            frozen.normalize_obs(plain.observations(), &mut want);
            assert_eq!(normal.observations(), &want[..]);
            let rewards: Vec<f64> = a.iter().map(|s| s.reward).collect();
            let dones: Vec<bool> = a.iter().map(VecStep::done).collect();
            let scaled = returns.rewards(&rewards, &dones);
            for i in 0..n {
                assert_eq!(b[i].reward, a[i].reward);
                assert_eq!((b[i].terminated, b[i].truncated), (a[i].terminated, a[i].truncated));
                assert_eq!(b[i].normalized_reward, scaled[i]);
                assert_eq!(a[i].normalized_reward, a[i].reward);
                if let Some(raw) = &a[i].terminal_obs {
                    let mut last = vec![0.0; 4];
                    frozen.normalize_obs(raw, &mut last);
                    assert_eq!(b[i].terminal_obs.as_deref(), Some(&last[..]), "step {t}");
                }
            }
        }
        // The cap of 4 ended episodes within the 6 steps, so terminal observations were checked.
        assert!(normal.begun.iter().all(|&b| b >= 2));
    }
}
