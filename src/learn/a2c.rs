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
use super::minibatch::LaneRows;
use super::on_policy::Batch;
use super::{Agent, EpisodeStats, Lane, Learner, UpdateStats};
use super::{Rollout, Schedule};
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
    /// One lane's M rows, with Â as used and G: the weights of −L's gradient on each row's ln π,
    /// H and v̂ (on ln π Â/M, on H ent_coef/M, on v̂ 2·vf_coef·(G − v̂)/M, the gradient of the
    /// MSE), and the lane's row of `updates.csv`. J = −L is what the agent ascends; [`loss`] is
    /// the same L in Burn.
    pub(super) fn weights(&self, rows: LaneRows, used: &[f64], targets: &[f64], learning_rate: f64) -> UpdateStats {
        let mf = rows.actions.len() as f64;
        let (mut policy_loss, mut value_loss, mut entropy) = (0.0, 0.0, 0.0);
        for (row, &action) in rows.actions.iter().enumerate() {
            let (log_prob, h) = rows.outputs.log_prob_and_entropy(rows.first + row, action);
            let error = targets[row] - rows.v[row] as f64;
            policy_loss -= used[row] * log_prob;
            value_loss += error * error;
            entropy += h;
            rows.c_theta[row] = (used[row] / mf) as f32;
            rows.c_entropy[row] = (self.rollout.ent_coef / mf) as f32;
            rows.c_w[row] = (2.0 * self.rollout.vf_coef * error / mf) as f32;
        }
        let values: Vec<f64> = rows.v.iter().map(|&v| v as f64).collect();
        let (policy_loss, value_loss, entropy) = (policy_loss / mf, value_loss / mf, entropy / mf);
        UpdateStats {
            policy_loss,
            value_loss,
            entropy,
            explained_variance: explained_variance(&values, targets),
            grad_norm: None,
            learning_rate,
            diverged: ![policy_loss, value_loss, entropy].iter().all(|x| x.is_finite()),
            clipping: None,
        }
    }

    /// The multiple of its learning rate a lane takes now, after its steps so far.
    fn rate_scale(&self, lane: &Lane) -> f64 {
        let horizon = lane.timesteps.expect("a rollout lane has a budget");
        self.rollout.lr_schedule.scale(lane.steps, horizon)
    }
}

impl Learner for A2c {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let collected = collect(&self.rollout, self.cut_rows, agent, lanes);
        let m = collected.m;
        // Â and G of every step, from the value pass the update differentiates.
        let mut batch = collected.whole(agent);
        let v = batch.values().to_vec();
        let (adv, targets) = collected.advantages(agent, &v, lanes, self.rollout.gae_lambda);
        let used: Vec<f64> = if self.rollout.normalize_advantage && m > 1 {
            adv.chunks(m).flat_map(normalised).collect()
        } else {
            adv
        };

        let mut updates = Vec::with_capacity(lanes.len());
        for (l, lane) in lanes.iter().enumerate() {
            let at = l * m..(l + 1) * m;
            let learning_rate = agent.alpha_theta(l) * self.rate_scale(lane);
            let update = self.weights(batch.lane(l), &used[at.clone()], &targets[at], learning_rate);
            if update.diverged {
                // The run ends here, unchanged by this update.
                batch.stop(l);
            }
            updates.push(update);
        }
        if self.rollout.lr_schedule != Schedule::Constant {
            let scales = lanes.iter().map(|lane| self.rate_scale(lane)).collect();
            agent.scale_rates_once(scales);
        }
        let live = batch.live().to_vec();
        batch.ascend(agent);
        let norms = agent.grad_norms();
        for (l, update) in updates.iter_mut().enumerate() {
            update.grad_norm = live[l].then(|| norms.get(l).copied()).flatten();
        }
        self.updates = updates.into_iter().enumerate().collect();

        // The episodes of this rollout, each step with the advantage and error the update used.
        collected.finish(lanes, &used, &targets, &v)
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
