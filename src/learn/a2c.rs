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
//! The rollout, its advantages and its episodes are [`super::collect`]'s, which PPO shares. One
//! call of [`Learner::advance`] is one rollout and its update in every lane. Lane k's
//! environments, its action stream (seed, `Rollout`, rollout) and its parameters are its own,
//! and its loss is summed with the others', never averaged with them: a lane is its run alone.
//! The episodes that ended in a rollout are reported after its update, when their steps'
//! advantages are known.

use super::collect::collect;
use super::dist::{entropy, log_prob};
use super::on_policy::Batch;
use super::{Agent, EpisodeStats, Lane, Learner, PolicyOutputs, UpdateStats};
use super::{Rollout, Schedule};
use crate::env::Action;
use burn::prelude::*;

/// A2C's loss on one rollout, as Burn expressions (SB3's `A2C.train()`): the reference path.
/// The learner seeds the same gradient on the outputs (its weights below), tested equal.
pub fn loss(rollout: &Rollout, batch: Batch) -> Tensor<1> {
    let advantages = batch.advantages_used(rollout.normalize_advantage);
    let policy_loss = -(advantages * log_prob(batch.z.clone(), &batch.actions, batch.distribution)).mean();
    let value_loss = (batch.returns - batch.v).square().mean();
    let entropy = entropy(batch.z, batch.distribution).mean();
    policy_loss + value_loss * rollout.vf_coef - entropy * rollout.ent_coef
}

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

impl A2c {
    /// One lane's M rows (its policy outputs from row `first` of `outputs`), with Â as used, G and
    /// v̂: the weights of −L's gradient on ln π, H and v̂ for each row (into `c_theta`,
    /// `c_entropy` and `c_w`: on ln π Â/M, on H ent_coef/M, on v̂ 2·vf_coef·(G − v̂)/M, the
    /// gradient of the MSE), and L's three sums Σ −Â ln π, Σ (G − v̂)² and Σ H. J = −L is what the
    /// agent ascends; [`loss`] is the same L in Burn.
    pub(super) fn weights(
        &self,
        (outputs, first): (&PolicyOutputs, usize),
        actions: &[Action],
        (used, targets, v): (&[f64], &[f64], &[f32]),
        (c_theta, c_entropy, c_w): (&mut [f32], &mut [f32], &mut [f32]),
    ) -> (f64, f64, f64) {
        let mf = actions.len() as f64;
        let (mut policy_loss, mut value_loss, mut entropy) = (0.0, 0.0, 0.0);
        for (row, &action) in actions.iter().enumerate() {
            let (log_prob, h) = outputs.log_prob_and_entropy(first + row, action);
            let error = targets[row] - v[row] as f64;
            policy_loss -= used[row] * log_prob;
            value_loss += error * error;
            entropy += h;
            c_theta[row] = (used[row] / mf) as f32;
            c_entropy[row] = (self.rollout.ent_coef / mf) as f32;
            c_w[row] = (2.0 * self.rollout.vf_coef * error / mf) as f32;
        }
        (policy_loss, value_loss, entropy)
    }

    /// The multiple of its learning rate a lane takes now, after its steps so far.
    fn rate_scale(&self, lane: &Lane) -> f64 {
        let horizon = lane.timesteps.expect("a rollout lane has a budget");
        self.rollout.lr_schedule.scale(lane.steps, horizon)
    }
}

impl Learner for A2c {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        let collected = collect(&self.rollout, self.cut_rows, agent, lanes);
        let (m, taken) = (collected.m, &collected.taken);

        // Â and G of every step, from the value pass the update differentiates.
        let (v, v_host) = agent.values(&collected.value_phi, m);
        let (adv, targets) = collected.advantages(agent, &v_host, lanes, self.rollout.gae_lambda);
        let used: Vec<f64> = if self.rollout.normalize_advantage && m > 1 {
            (0..k).flat_map(|l| normalised(&adv[l * m..(l + 1) * m])).collect()
        } else {
            adv.clone()
        };

        let outputs = agent.policy_outputs(&collected.policy_phi, m);
        let mf = m as f64;
        let mut c_theta = vec![0.0f32; k * m];
        let mut c_entropy = vec![0.0f32; k * m];
        let mut c_w = vec![0.0f32; k * m];
        let mut actions = Vec::with_capacity(k * m);
        let mut stats = Vec::with_capacity(k);
        let mut live = vec![true; k];
        for l in 0..k {
            let lane = l * m..(l + 1) * m;
            actions.extend(taken[l].iter().map(|s| s.action));
            let weights = (
                &mut c_theta[lane.clone()],
                &mut c_entropy[lane.clone()],
                &mut c_w[lane.clone()],
            );
            let (policy_loss, value_loss, entropy) = self.weights(
                (&outputs, l * m),
                &actions[lane.clone()],
                (&used[lane.clone()], &targets[lane.clone()], &v_host[lane.clone()]),
                weights,
            );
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
                clipping: None,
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
        collected.finish(lanes, &used, &targets, &v_host)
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
