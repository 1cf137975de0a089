//! A2C, advantage actor-critic on rollouts of N environments, as Stable-Baselines3 runs it
//! (Mnih et al. 2016, synchronous), for every lane.
//!
//! ```text
//! repeat until the budget of environment steps is spent:
//!     for t = 0 … n−1, in each environment i:   A ~ π(·|S_i, θ); take A, observe R, S'_i
//!                                               (a done resets env i; its last observation kept)
//!     Â_{t,i} ← GAE(γ, λ) over env i's n steps, a time-limit cut bootstrapped by γ v̂(S_cut, w)
//!     G_{t,i} ← Â_{t,i} + v̂(S_{t,i}, w)
//!     (with --normalize, S and R are VecNormalize's: standardised, and scaled by the spread of
//!     the discounted return; episode returns stay the environment's)
//!     Â ← (Â − mean Â) / (std Â + 1e-8)         (with --normalize-advantage)
//!     L ← −mean(Â ln π(A|S, θ)) + vf_coef · mean((G − v̂(S, w))²) − ent_coef · mean(H(π(·|S, θ)))
//!     one optimiser step on L over θ and w together, its global gradient norm clipped at
//!     max_grad_norm, at the learning rate of the schedule
//! ```
//!
//! One call of [`Learner::advance`] is one rollout and its update in every lane. Lane k's
//! environments, its action stream (seed, `Rollout`, rollout) and its parameters are its own,
//! and its loss is summed with the others', never averaged with them: a lane is its run alone.
//! The episodes that ended in a rollout are reported after its update, when their steps'
//! advantages are known.

use super::gae::{advantages, value_targets, RolloutStep, StepEnd};
use super::{Agent, EpisodeStats, Lane, Learner, Pi, UpdateStats};
use super::{Rollout, RolloutState, Schedule};
use crate::env::Action;
use crate::rng::{self, Stream};

#[derive(Clone, Debug)]
pub struct A2c {
    pub rollout: Rollout,
    /// Rows kept for the observations that time limits cut, per rollout: a fixed number (at
    /// most one cut per environment per `max_steps` steps), so a lane's forward pass has the
    /// same rows alone and in a batch.
    pub cut_rows: usize,
    updates: Vec<(usize, UpdateStats)>,
}

impl A2c {
    pub fn new(rollout: Rollout, max_steps: usize) -> Self {
        let cut_rows = rollout.envs * rollout.n_steps.div_ceil(max_steps.max(1));
        A2c {
            rollout,
            cut_rows,
            updates: Vec::new(),
        }
    }
}

/// One environment step of a rollout.
struct Taken {
    pi: Pi,
    action: Action,
    /// The environment's reward, and the one learnt from (normalised with `--normalize`).
    reward: f64,
    normalized_reward: f64,
    terminated: bool,
    truncated: bool,
}

impl A2c {
    /// The multiple of its learning rate a lane takes now, after its steps so far.
    fn rate_scale(&self, lane: &Lane) -> f64 {
        let horizon = lane.timesteps.expect("a rollout lane has a budget");
        self.rollout.lr_schedule.scale(lane.steps, horizon)
    }
}

impl Learner for A2c {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let (k, n, envs) = (lanes.len(), self.rollout.n_steps, self.rollout.envs);
        let m = n * envs;
        let states: Vec<RolloutState> = lanes
            .iter_mut()
            .map(|lane| lane.take_state().unwrap_or_else(|| RolloutState::new(envs)))
            .collect();
        let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
        // Lane-major rows: the policy's and the value's M = n·N (t-major, then env). The N
        // observations the next rollout starts from, and those time limits cut (rare, zero-padded
        // rows, evaluated only when there is one), are only bootstraps: evaluated untracked.
        let mut last_phi = vec![0.0f32; k * envs * dv];
        let mut policy_phi = vec![0.0f32; k * m * dp];
        let mut value_phi = vec![0.0f32; k * m * dv];
        let mut cut_phi = vec![0.0f32; k * self.cut_rows * dv];
        let mut taken: Vec<Vec<Taken>> = (0..k).map(|_| Vec::with_capacity(m)).collect();
        // Each lane's cut steps: (the step's row, its terminal observation's row among the cut rows).
        let mut cut_at: Vec<Vec<(usize, usize)>> = vec![Vec::new(); k];

        // Collect n steps in every environment of every lane.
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
                let mut actions = Vec::with_capacity(envs);
                let mut pis = Vec::with_capacity(envs);
                for i in 0..envs {
                    let obs = vector.observation(i);
                    phi.clear();
                    agent.policy_features(obs, &mut phi);
                    let row = (l * m + t * envs + i) * dp;
                    policy_phi[row..row + dp].copy_from_slice(&phi);
                    let pi = agent.lane_pi(l, &phi);
                    actions.push(pi.choose(&lane.behaviour, &mut rngs[l]));
                    pis.push(pi);
                    let row = (l * m + t * envs + i) * dv;
                    phi.clear();
                    agent.value_features(obs, &mut phi);
                    value_phi[row..row + dv].copy_from_slice(&phi);
                }
                for (i, (step, pi)) in vector.step(&actions).into_iter().zip(pis).enumerate() {
                    if step.truncated && !step.terminated {
                        let cut = cut_at[l].len();
                        let obs = step.terminal_obs.as_deref().expect("a done keeps its observation");
                        let row = (l * self.cut_rows + cut) * dv;
                        phi.clear();
                        agent.value_features(obs, &mut phi);
                        cut_phi[row..row + dv].copy_from_slice(&phi);
                        cut_at[l].push((t * envs + i, cut));
                    }
                    taken[l].push(Taken {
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
                last_phi[row..row + dv].copy_from_slice(&phi);
            }
        }

        // Â and G of every step, environment by environment.
        let (v, v_host) = agent.values(&value_phi, m);
        let last_values = agent.values_untracked_rows(&last_phi, envs);
        let cut_values = if cut_at.iter().any(|c| !c.is_empty()) {
            agent.values_untracked_rows(&cut_phi, self.cut_rows)
        } else {
            Vec::new()
        };
        let mut adv = vec![0.0f64; k * m];
        let mut targets = vec![0.0f64; k * m];
        for l in 0..k {
            let v_lane = &v_host[l * m..(l + 1) * m];
            let cut_value = |row: usize| {
                let &(_, cut) = cut_at[l]
                    .iter()
                    .find(|(r, _)| *r == row)
                    .expect("a cut step has its row");
                cut_values[l * self.cut_rows + cut] as f64
            };
            for i in 0..envs {
                let steps: Vec<RolloutStep> = (0..n)
                    .map(|t| {
                        let row = t * envs + i;
                        let s = &taken[l][row];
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
                let a = advantages(&steps, last, lanes[l].gamma, self.rollout.gae_lambda);
                let g = value_targets(&steps, &a);
                for t in 0..n {
                    adv[l * m + t * envs + i] = a[t];
                    targets[l * m + t * envs + i] = g[t];
                }
            }
        }
        let used: Vec<f64> = if self.rollout.normalize_advantage && m > 1 {
            (0..k).flat_map(|l| normalised(&adv[l * m..(l + 1) * m])).collect()
        } else {
            adv.clone()
        };

        // L's weights: on ln π, Â/M; on v̂(S), 2·vf_coef·(G − v̂)/M (the gradient of the MSE);
        // on H, ent_coef/M. J = −L is what the agent ascends.
        let outputs = agent.policy_outputs(&policy_phi, m);
        let mf = m as f64;
        let mut c_theta = vec![0.0f32; k * m];
        let mut c_entropy = vec![0.0f32; k * m];
        let mut c_w = vec![0.0f32; k * m];
        let mut actions = Vec::with_capacity(k * m);
        let mut stats = Vec::with_capacity(k);
        let mut live = vec![true; k];
        for l in 0..k {
            let (mut policy_loss, mut value_loss, mut entropy) = (0.0, 0.0, 0.0);
            for row in 0..m {
                let at = l * m + row;
                let s = &taken[l][row];
                let pi = outputs.pi(at);
                let error = targets[at] - v_host[l * m + row] as f64;
                policy_loss -= used[at] * pi.log_prob(s.action);
                value_loss += error * error;
                entropy += pi.entropy();
                c_theta[at] = (used[at] / mf) as f32;
                c_entropy[at] = (self.rollout.ent_coef / mf) as f32;
                c_w[l * m + row] = (2.0 * self.rollout.vf_coef * error / mf) as f32;
                actions.push(s.action);
            }
            let values: Vec<f64> = (0..m).map(|row| v_host[l * m + row] as f64).collect();
            let scale = self.rate_scale(&lanes[l]);
            let update = UpdateStats {
                policy_loss: policy_loss / mf,
                value_loss: value_loss / mf,
                entropy: entropy / mf,
                explained_variance: explained_variance(&values, &targets[l * m..(l + 1) * m]),
                grad_norm: None,
                learning_rate: agent.alpha_theta(l) * scale,
                diverged: false,
            };
            let finite = [update.policy_loss, update.value_loss, update.entropy]
                .iter()
                .all(|x| x.is_finite());
            if !finite {
                // The run ends here, unchanged by this update.
                live[l] = false;
                c_theta[l * m..(l + 1) * m].fill(0.0);
                c_entropy[l * m..(l + 1) * m].fill(0.0);
                c_w[l * m..(l + 1) * m].fill(0.0);
            }
            stats.push(UpdateStats {
                diverged: !finite,
                ..update
            });
        }
        if self.rollout.lr_schedule != Schedule::Constant {
            let scales = lanes.iter().map(|lane| self.rate_scale(lane)).collect();
            agent.scale_rates_once(scales);
        }
        if live.iter().any(|&l| l) {
            agent.ascend_with_entropy(outputs, &actions, &c_theta, &c_entropy, Some((v, &c_w)), &live);
        }
        let norms = agent.grad_norms().to_vec();
        self.updates = stats
            .into_iter()
            .enumerate()
            .map(|(l, mut update)| {
                update.grad_norm = live[l].then(|| norms.get(l).copied()).flatten();
                (l, update)
            })
            .collect();

        // The episodes of this rollout, each step with the advantage and error the update used.
        let mut ended = Vec::new();
        for (l, (lane, mut st)) in lanes.iter_mut().zip(states).enumerate() {
            let before = lane.steps - m as u64;
            for t in 0..n {
                for i in 0..envs {
                    let (row, at) = (t * envs + i, l * m + t * envs + i);
                    let s = &taken[l][row];
                    let tally = &mut st.tallies[i];
                    tally.act(&s.pi, s.action, s.reward);
                    let error = targets[at] - v_host[l * m + row] as f64;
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

    fn take_updates(&mut self) -> Vec<(usize, UpdateStats)> {
        std::mem::take(&mut self.updates)
    }
}

/// (x − mean) / (std + 1e-8), the standard deviation with n − 1 as PyTorch's `std` takes it.
pub fn normalised(x: &[f64]) -> Vec<f64> {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / (n - 1.0);
    x.iter().map(|a| (a - mean) / (var.sqrt() + 1e-8)).collect()
}

/// 1 − Var(G − v̂)/Var(G) (population variances, as Stable-Baselines3's `explained_variance`);
/// NaN when the targets do not vary.
pub fn explained_variance(values: &[f64], targets: &[f64]) -> f64 {
    let var = |x: &mut dyn Iterator<Item = f64>, n: usize| {
        let v: Vec<f64> = x.collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        v.iter().map(|a| (a - mean).powi(2)).sum::<f64>() / n as f64
    };
    let n = targets.len();
    let var_g = var(&mut targets.iter().copied(), n);
    if var_g == 0.0 {
        return f64::NAN;
    }
    1.0 - var(&mut targets.iter().zip(values).map(|(g, v)| g - v), n) / var_g
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn advantage_normalisation_uses_the_sample_std() {
        let z = normalised(&[1.0, 2.0, 3.0]);
        // mean 2, sample std 1.
        for (got, want) in z.iter().zip([-1.0, 0.0, 1.0]) {
            assert!((got - want / (1.0 + 1e-8)).abs() < 1e-12);
        }
    }

    #[test]
    fn explained_variance_on_numbers() {
        assert_eq!(explained_variance(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0]), 1.0);
        // Residuals (0.5, −0.5, 0): variance 1/6 over the targets' 2/3.
        let ev = explained_variance(&[0.5, 2.5, 3.0], &[1.0, 2.0, 3.0]);
        assert!((ev - (1.0 - (1.0 / 6.0) / (2.0 / 3.0))).abs() < 1e-12, "{ev}");
        assert!(explained_variance(&[0.0, 1.0], &[2.0, 2.0]).is_nan());
    }
}
