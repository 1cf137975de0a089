//! PPO, proximal policy optimisation with the clipped surrogate (Schulman et al. 2017), on
//! rollouts of N environments, as Stable-Baselines3 runs it, for every lane.
//!
//! ```text
//! repeat until the budget of environment steps is spent:
//!     collect n steps in each of N environments, as A2C does, keeping ln π_old(A|S) and v̂_old(S)
//!     Â ← GAE(γ, λ), G ← Â + v̂_old                     (a time-limit cut bootstrapped)
//!     ε, α ← their schedules at the budget's progress
//!     for epoch = 1 … n_epochs:
//!         shuffle the n·N samples; for each minibatch B of batch_size, in order (the last may be short):
//!             Â_B ← (Â_B − mean) / (std + 1e-8)          (if normalize_advantage and |B| > 1)
//!             r ← π(A|S, θ) / π_old(A|S)
//!             stop this rollout's training if mean((r − 1) − ln r) > 1.5 · target_kl
//!             L ← −mean(min(r Â, clip(r, 1 − ε, 1 + ε) Â)) + vf_coef · mean((G − v̂(S, w))²)
//!                 − ent_coef · mean(H(π(·|S, θ)))
//!             (with clip_range_vf, v̂ ← v̂_old + clip(v̂ − v̂_old, ±ε_vf) in the value term)
//!             one Adam step on L over θ and w together, its global norm clipped at max_grad_norm
//! ```
//!
//! As in [`super::a2c`], ln π's weight is the surrogate's derivative, so the one optimiser path
//! serves: ∂/∂ln π of min(r Â, clip(r) Â) is r Â where the unclipped term is the smaller one or r
//! lies in [1 − ε, 1 + ε], and 0 where the clip holds (PyTorch's `min` and `clamp` give the same).
//! Lane k shuffles from (seed, `Minibatch`, its rollout), so a lane is its run alone; a lane that
//! stops early takes no further step in this rollout while the others go on.

use super::a2c::{explained_variance, normalised};
use super::collect::{collect, Taken};
use super::dist::{entropy, log_prob};
use super::minibatch::LaneRows;
use super::on_policy::Batch;
use super::{Agent, EpisodeStats, Lane, Learner, Rollout, Schedule, UpdateStats};
use crate::rng::{self, Stream};
use burn::prelude::*;
use rand::rngs::StdRng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

/// PPO's settings beyond the rollout's, with Stable-Baselines3's names.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PpoSettings {
    pub rollout: Rollout,
    /// Samples per gradient step (the last minibatch of an epoch may be short).
    pub batch_size: usize,
    /// Passes over each rollout.
    pub n_epochs: usize,
    /// ε of the clipped surrogate, at the start of the run.
    pub clip_range: f64,
    /// How ε moves over the run: constant, or linear to 0 over the budget.
    pub clip_schedule: Schedule,
    /// Clip each value prediction to ±this around the rollout's (none: no value clipping).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub clip_range_vf: Option<f64>,
    /// Stop a rollout's training when a minibatch's approx_kl exceeds 1.5 × this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub target_kl: Option<f64>,
}

/// PPO's loss on one minibatch at clip range ε, as Burn expressions (CleanRL's `ppo.py`, SB3's
/// `PPO.train()`): the reference path. The learner seeds the same gradient on the outputs
/// ([`surrogate`]'s weights, `Ppo::minibatch`), tested equal.
pub fn loss(settings: &PpoSettings, epsilon: f64, batch: Batch) -> Tensor<1> {
    let rollout = &settings.rollout;
    let advantages = batch.advantages_used(rollout.normalize_advantage);
    let ratio = (log_prob(batch.z.clone(), &batch.actions, batch.distribution) - batch.old_log_prob).exp();
    let unclipped = advantages.clone() * ratio.clone();
    let clipped = advantages * ratio.clamp(1.0 - epsilon, 1.0 + epsilon);
    let policy_loss = -unclipped.min_pair(clipped).mean();
    let v_pred = match settings.clip_range_vf {
        None => batch.v,
        Some(eps_vf) => batch.v_old.clone() + (batch.v - batch.v_old).clamp(-eps_vf, eps_vf),
    };
    let value_loss = (batch.returns - v_pred).square().mean();
    let entropy = entropy(batch.z, batch.distribution).mean();
    policy_loss + value_loss * rollout.vf_coef - entropy * rollout.ent_coef
}

/// One sample's clipped surrogate at ratio r = π/π_old and advantage Â.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Surrogate {
    /// −min(r Â, clip(r, 1 ± ε) Â): the sample's term of the policy loss.
    pub loss: f64,
    /// ∂min(r Â, clip(r) Â)/∂ln π: the weight of ∇ln π in the ascent.
    pub weight: f64,
    /// |r − 1| > ε: counted in the clip fraction.
    pub clipped: bool,
}

/// The clipped surrogate of one sample (see the module's note on its derivative).
pub fn surrogate(ratio: f64, advantage: f64, epsilon: f64) -> Surrogate {
    let unclipped = ratio * advantage;
    let clamped = ratio.clamp(1.0 - epsilon, 1.0 + epsilon) * advantage;
    let inside = (1.0 - epsilon..=1.0 + epsilon).contains(&ratio);
    Surrogate {
        loss: -unclipped.min(clamped),
        weight: if inside || unclipped < clamped { unclipped } else { 0.0 },
        clipped: (ratio - 1.0).abs() > epsilon,
    }
}

/// Schulman's low-variance estimator of KL(π_old ‖ π) from ln r = ln π − ln π_old: (r − 1) − ln r,
/// averaged.
pub fn approx_kl(log_ratios: &[f64]) -> f64 {
    let ratios: Vec<f64> = log_ratios.iter().map(|l| l.exp()).collect();
    approx_kl_of(log_ratios, &ratios)
}

/// [`approx_kl`] from ln r and r = e^{ln r} both (the surrogate has r already).
fn approx_kl_of(log_ratios: &[f64], ratios: &[f64]) -> f64 {
    log_ratios.iter().zip(ratios).map(|(&l, &r)| (r - 1.0) - l).sum::<f64>() / log_ratios.len() as f64
}

/// One epoch's minibatches of `m` samples: a fresh permutation from `rng`, sliced in order into
/// runs of `batch_size`, the last one short if `batch_size` does not divide `m`.
pub fn minibatches(m: usize, batch_size: usize, rng: &mut StdRng) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..m).collect();
    order.shuffle(rng);
    order.chunks(batch_size.max(1)).map(<[usize]>::to_vec).collect()
}

#[derive(Clone, Debug)]
pub struct Ppo {
    pub settings: PpoSettings,
    /// Rows kept for the observations that time limits cut, per rollout (as A2C's).
    pub cut_rows: usize,
    updates: Vec<(usize, UpdateStats)>,
}

impl Ppo {
    pub fn new(settings: PpoSettings, max_steps: usize) -> Self {
        let rollout = &settings.rollout;
        let cut_rows = rollout.envs * rollout.n_steps.div_ceil(max_steps.max(1));
        Ppo {
            settings,
            cut_rows,
            updates: Vec::new(),
        }
    }
}

/// A lane's sums over one rollout's training, for its row of `updates.csv`.
#[derive(Clone, Debug, Default)]
struct Sums {
    /// Minibatches evaluated (the one that stopped training included, as SB3 logs it).
    minibatches: usize,
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    clip_fraction: f64,
    /// approx_kl of each minibatch of the last epoch evaluated.
    last_epoch_kl: Vec<f64>,
    grad_norms: Vec<f64>,
    diverged: bool,
}

/// One lane's samples of a rollout, row by row.
pub(super) struct Samples<'a> {
    pub advantages: &'a [f64],
    pub targets: &'a [f64],
    pub v_old: &'a [f32],
    pub old_log_prob: &'a [f64],
    pub taken: &'a [Taken],
}

/// What one lane's minibatch adds to its update's row: means over the minibatch.
pub(super) struct Terms {
    policy_loss: f64,
    value_loss: f64,
    entropy: f64,
    clip_fraction: f64,
    approx_kl: f64,
}

impl Ppo {
    /// One lane's minibatch of its samples `rows`, with its policy's outputs and v̂ on them
    /// (`out`): the weights of −L's gradient on ln π, H and v̂ for each row (into `out`), and its
    /// terms. [`loss`] is the same L in Burn.
    pub(super) fn minibatch(&self, lane: &Samples, rows: &[usize], out: LaneRows, epsilon: f64) -> Terms {
        let LaneRows {
            outputs,
            first,
            v: values,
            c_theta,
            c_entropy,
            c_w,
            ..
        } = out;
        let rollout = &self.settings.rollout;
        let b = rows.len() as f64;
        let raw: Vec<f64> = rows.iter().map(|&row| lane.advantages[row]).collect();
        // SB3 skips a minibatch of one sample, whose std is 0/0.
        let a_hat = if rollout.normalize_advantage && rows.len() > 1 {
            normalised(&raw)
        } else {
            raw
        };
        let (log_ratio, entropies): (Vec<f64>, Vec<f64>) = rows
            .iter()
            .enumerate()
            .map(|(i, &row)| {
                let (log_prob, entropy) = outputs.log_prob_and_entropy(first + i, lane.taken[row].action);
                (log_prob - lane.old_log_prob[row], entropy)
            })
            .unzip();
        let ratio: Vec<f64> = log_ratio.iter().map(|l| l.exp()).collect();
        let (mut policy_loss, mut value_loss, mut entropy, mut clipped) = (0.0, 0.0, 0.0, 0usize);
        for (i, &row) in rows.iter().enumerate() {
            let term = surrogate(ratio[i], a_hat[i], epsilon);
            policy_loss += term.loss;
            clipped += term.clipped as usize;
            let v = values[i] as f64;
            // v̂_old + clip(v̂ − v̂_old, ±ε_vf), whose gradient is 0 where the clip holds.
            let (v_pred, moves) = match self.settings.clip_range_vf {
                None => (v, true),
                Some(eps_vf) => {
                    let (old, d) = (lane.v_old[row] as f64, v - lane.v_old[row] as f64);
                    (old + d.clamp(-eps_vf, eps_vf), d.abs() <= eps_vf)
                }
            };
            let error = lane.targets[row] - v_pred;
            value_loss += error * error;
            entropy += entropies[i];
            c_theta[i] = (term.weight / b) as f32;
            c_entropy[i] = (rollout.ent_coef / b) as f32;
            c_w[i] = if moves {
                (2.0 * rollout.vf_coef * error / b) as f32
            } else {
                0.0
            };
        }
        Terms {
            policy_loss: policy_loss / b,
            value_loss: value_loss / b,
            entropy: entropy / b,
            clip_fraction: clipped as f64 / b,
            approx_kl: approx_kl_of(&log_ratio, &ratio),
        }
    }
}

impl Sums {
    /// A lane's minibatch `t` added; whether the lane stops training on this rollout (its terms
    /// are not finite, or its approx_kl passed 1.5 × target_kl).
    fn add(&mut self, t: &Terms, target_kl: Option<f64>) -> bool {
        self.minibatches += 1;
        self.policy_loss += t.policy_loss;
        self.value_loss += t.value_loss;
        self.entropy += t.entropy;
        self.clip_fraction += t.clip_fraction;
        self.last_epoch_kl.push(t.approx_kl);
        let finite = [t.policy_loss, t.value_loss, t.entropy, t.approx_kl]
            .iter()
            .all(|x| x.is_finite());
        self.diverged |= !finite;
        !finite || target_kl.is_some_and(|target| t.approx_kl > 1.5 * target)
    }

    /// The lane's row of `updates.csv`: means over its minibatches.
    fn update(self, v_old: &[f32], targets: &[f64], learning_rate: f64, clip_range: f64) -> UpdateStats {
        let n = self.minibatches.max(1) as f64;
        let values: Vec<f64> = v_old.iter().map(|&v| v as f64).collect();
        let mean = |x: &[f64]| (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64);
        UpdateStats {
            policy_loss: self.policy_loss / n,
            value_loss: self.value_loss / n,
            entropy: self.entropy / n,
            explained_variance: explained_variance(&values, targets),
            grad_norm: mean(&self.grad_norms),
            learning_rate,
            diverged: self.diverged,
            clipping: Some(super::Clipping {
                clip_range,
                approx_kl: self.last_epoch_kl.iter().sum::<f64>() / self.last_epoch_kl.len().max(1) as f64,
                clip_fraction: self.clip_fraction / n,
            }),
        }
    }
}

impl Ppo {
    /// Each lane's multiple of its learning rate and its ε, at its budget's progress.
    fn schedules(&self, lanes: &[Lane]) -> (Vec<f64>, Vec<f64>) {
        let s = &self.settings;
        let horizon = |lane: &Lane| lane.timesteps.expect("a rollout lane has a budget");
        lanes
            .iter()
            .map(|lane| {
                let lr = s.rollout.lr_schedule.scale(lane.steps, horizon(lane));
                (lr, s.clip_range * s.clip_schedule.scale(lane.steps, horizon(lane)))
            })
            .unzip()
    }
}

impl Learner for Ppo {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let s = &self.settings;
        let rollout = &s.rollout;
        let k = lanes.len();
        let collected = collect(rollout, self.cut_rows, agent, lanes);
        let m = collected.m;

        // v̂_old and ln π_old of every sample: θ and w as they collected the rollout.
        let v_old = agent.values_untracked_rows(&collected.value_phi, m);
        let (adv, targets) = collected.advantages(agent, &v_old, lanes, rollout.gae_lambda);
        let old_log_prob: Vec<f64> = collected
            .taken
            .iter()
            .flatten()
            .map(|t| t.pi.log_prob(t.action))
            .collect();
        let samples = |l: usize| Samples {
            advantages: &adv[l * m..(l + 1) * m],
            targets: &targets[l * m..(l + 1) * m],
            v_old: &v_old[l * m..(l + 1) * m],
            old_log_prob: &old_log_prob[l * m..(l + 1) * m],
            taken: &collected.taken[l],
        };

        let (lr_scales, epsilon) = self.schedules(lanes);
        let mut rngs: Vec<StdRng> = (0..k)
            .map(|l| rng::stream(lanes[l].seed, Stream::Minibatch, collected.rollout_index(l)))
            .collect();

        let mut sums = vec![Sums::default(); k];
        let mut training = vec![true; k];
        'epochs: for _ in 0..s.n_epochs {
            let epochs: Vec<Vec<Vec<usize>>> = rngs.iter_mut().map(|rng| minibatches(m, s.batch_size, rng)).collect();
            // SB3 logs the approx_kl of the last epoch a lane began.
            for (sum, _) in sums.iter_mut().zip(&training).filter(|(_, &t)| t) {
                sum.last_epoch_kl.clear();
            }
            for j in 0..epochs[0].len() {
                let rows: Vec<&[usize]> = epochs.iter().map(|epoch| &epoch[j][..]).collect();
                let mut batch = collected.minibatch(agent, &rows);
                for l in 0..k {
                    if !training[l] {
                        batch.stop(l);
                        continue;
                    }
                    let terms = self.minibatch(&samples(l), rows[l], batch.lane(l), epsilon[l]);
                    if sums[l].add(&terms, s.target_kl) {
                        training[l] = false;
                        batch.stop(l);
                    }
                }
                let live = batch.live().to_vec();
                if !live.contains(&true) {
                    break 'epochs;
                }
                if rollout.lr_schedule != Schedule::Constant {
                    agent.scale_rates_once(lr_scales.clone());
                }
                batch.ascend(agent);
                let norms = agent.grad_norms();
                for l in (0..k).filter(|&l| live[l]) {
                    if let Some(&norm) = norms.get(l) {
                        sums[l].grad_norms.push(norm);
                    }
                }
            }
        }

        self.updates = sums
            .into_iter()
            .enumerate()
            .map(|(l, sum)| {
                let at = l * m..(l + 1) * m;
                let learning_rate = agent.alpha_theta(l) * lr_scales[l];
                (
                    l,
                    sum.update(&v_old[at.clone()], &targets[at], learning_rate, epsilon[l]),
                )
            })
            .collect();

        // The episodes of this rollout, each step tallied with its GAE advantage and v̂_old's error.
        collected.finish(lanes, &adv, &targets, &v_old)
    }

    fn take_updates(&mut self) -> Vec<(usize, UpdateStats)> {
        std::mem::take(&mut self.updates)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// Inside the clip range the weight is r Â; outside, it is r Â where the unclipped term is the
    /// smaller (r above 1 + ε with Â < 0, r below 1 − ε with Â > 0) and 0 where the clip holds.
    #[test]
    fn the_surrogates_weight_by_hand() {
        let eps = 0.2;
        let cases = [
            // (r, Â, loss, weight, clipped)
            (1.1, 2.0, -2.2, 2.2, false),
            (0.9, -2.0, 1.8, -1.8, false),
            (1.5, 2.0, -2.4, 0.0, true),  // min is clip(r) Â = 1.2 · 2: held
            (1.5, -2.0, 3.0, -3.0, true), // min is r Â = −3: the gradient flows
            (0.5, 2.0, -1.0, 1.0, true),  // min is r Â = 1: flows
            (0.5, -2.0, 1.6, 0.0, true),  // min is clip(r) Â = −1.6: held
            (1.2, 1.0, -1.2, 1.2, false), // on the edge: clamp passes the gradient
        ];
        for (r, a, loss, weight, clipped) in cases {
            let s = surrogate(r, a, eps);
            assert!((s.loss - loss).abs() < 1e-12, "r {r} Â {a}: loss {}", s.loss);
            assert!((s.weight - weight).abs() < 1e-12, "r {r} Â {a}: weight {}", s.weight);
            assert_eq!(s.clipped, clipped, "r {r} Â {a}");
        }
    }

    /// The weight is the derivative of −loss in ln π, by central differences (r = e^{ln π − ln π_old}).
    #[test]
    fn the_surrogates_weight_is_its_derivative() {
        for (r, a) in [
            (1.05, 1.3),
            (0.7, 0.8),
            (0.7, -0.8),
            (1.4, 0.8),
            (1.4, -0.8),
            (0.95, -2.0),
        ] {
            let f = |l: f64| -surrogate(l.exp(), a, 0.2).loss;
            let h = 1e-6;
            let numeric = (f(f64::ln(r) + h) - f(f64::ln(r) - h)) / (2.0 * h);
            let w = surrogate(r, a, 0.2).weight;
            assert!((numeric - w).abs() < 1e-6, "r {r} Â {a}: {numeric} vs {w}");
        }
    }

    /// approx_kl = mean((r − 1) − ln r): ln r = ln 2 and 0 give ((1 − ln 2) + 0)/2.
    #[test]
    fn approx_kl_on_numbers() {
        let got = approx_kl(&[2f64.ln(), 0.0]);
        assert!((got - (1.0 - 2f64.ln()) / 2.0).abs() < 1e-15, "{got}");
        assert_eq!(approx_kl(&[0.0, 0.0, 0.0]), 0.0);
        assert!(approx_kl(&[-0.3, 0.4]) > 0.0);
    }

    /// Every sample once per epoch, the last minibatch short, the order the seed's and fresh each
    /// epoch.
    #[test]
    fn minibatches_cover_every_sample_once_in_the_seeds_order() {
        let mut rng = rng::stream(3, Stream::Minibatch, 0);
        let first = minibatches(10, 4, &mut rng);
        assert_eq!(first.iter().map(Vec::len).collect::<Vec<_>>(), vec![4, 4, 2]);
        let mut seen: Vec<usize> = first.concat();
        seen.sort_unstable();
        assert_eq!(seen, (0..10).collect::<Vec<_>>());
        let second = minibatches(10, 4, &mut rng);
        assert_ne!(first, second, "each epoch shuffles afresh");
        let mut again = rng::stream(3, Stream::Minibatch, 0);
        assert_eq!(minibatches(10, 4, &mut again), first);
        let other = minibatches(10, 4, &mut StdRng::seed_from_u64(4));
        assert_ne!(other, first);
        assert_eq!(
            minibatches(3, 64, &mut rng).len(),
            1,
            "a batch larger than the rollout is one minibatch"
        );
    }
}
