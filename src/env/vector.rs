//! N copies of an environment stepped in lock-step, each reset automatically when its episode
//! ends, as Stable-Baselines3's `DummyVecEnv` does (Gymnasium's same-step autoreset): the
//! observation after a done is the reset one, and the terminal observation is handed back beside
//! it, so that a truncated episode can still be bootstrapped from where it was cut.
//!
//! Copy i's j-th episode starts from the stream (seed, `Reset`, i·2³² + j): its own, whatever the
//! other copies do, and a function of the seed alone (nothing but counters needs saving).

use super::{Action, Env};
use crate::rng::{self, Stream};

/// What one copy's step returned.
#[derive(Clone, Debug, PartialEq)]
pub struct VecStep {
    pub reward: f64,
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

pub struct VecEnv {
    envs: Vec<Box<dyn Env>>,
    seed: u64,
    /// Episodes each copy has begun.
    begun: Vec<u64>,
    dim: usize,
    /// The copies' current observations, copy-major.
    obs: Vec<f32>,
}

impl VecEnv {
    /// Reset every copy in `envs` (at least one, all of one environment) into its first episode.
    pub fn new(envs: Vec<Box<dyn Env>>, seed: u64) -> Self {
        assert!(!envs.is_empty(), "a vector of environments has at least one");
        let dim = envs[0].observation_dim();
        let n = envs.len();
        let mut vec_env = VecEnv {
            envs,
            seed,
            begun: vec![0; n],
            dim,
            obs: vec![0.0; n * dim],
        };
        for i in 0..n {
            vec_env.reset(i);
        }
        vec_env
    }

    /// Copy i's next episode, from its own stream.
    fn reset(&mut self, i: usize) {
        let key = ((i as u64) << 32) | self.begun[i];
        let mut rng = rng::stream(self.seed, Stream::Reset, key);
        self.envs[i].reset(&mut rng);
        self.begun[i] += 1;
        self.write_obs(i);
    }

    fn write_obs(&mut self, i: usize) {
        let mut one = Vec::with_capacity(self.dim);
        self.envs[i].observe(&mut one);
        self.obs[i * self.dim..(i + 1) * self.dim].copy_from_slice(&one);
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

    /// Every copy's current observation, copy-major.
    pub fn observations(&self) -> &[f32] {
        &self.obs
    }

    /// Copy i's current observation.
    pub fn observation(&self, i: usize) -> &[f32] {
        &self.obs[i * self.dim..(i + 1) * self.dim]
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
                terminated: step.terminated,
                truncated: step.truncated,
                terminal_obs,
            });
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
}
