//! Running normalisation of a vector of environments, as Stable-Baselines3's `VecNormalize` does
//! it (the zoo's `normalize: true`): each observation is standardised by the running mean and
//! variance of all observations seen so far, and each reward is divided by the running standard
//! deviation of the discounted return, both clipped at ±10. The learner sees only the normalised
//! quantities; episode returns stay the environment's.
//!
//! The statistics are kept in f64 (numpy reduces an f32 batch in f32), and a normalised
//! observation is rounded to f32 as `VecNormalize` casts it.

use serde::{Deserialize, Serialize};

/// Observations are clipped to ±this after standardising.
pub const CLIP_OBS: f64 = 10.0;
/// Normalised rewards are clipped to ±this.
pub const CLIP_REWARD: f64 = 10.0;
/// Added to the variances under the square root.
pub const EPSILON: f64 = 1e-8;
/// The count a fresh statistic starts at (Stable-Baselines3's `RunningMeanStd(epsilon=1e-4)`), so
/// the first batch is not divided by zero.
const PRIOR_COUNT: f64 = 1e-4;

/// The running mean and (population) variance of a stream of vectors, merged batch by batch by
/// Chan et al.'s parallel formula.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    pub mean: Vec<f64>,
    pub var: Vec<f64>,
    pub count: f64,
}

impl RunningMeanStd {
    /// Mean 0, variance 1, weighed as 10⁻⁴ of a sample.
    pub fn new(dim: usize) -> Self {
        RunningMeanStd {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: PRIOR_COUNT,
        }
    }

    /// Merge a batch of row-major vectors of this dimension.
    pub fn update(&mut self, rows: impl ExactSizeIterator<Item = f64> + Clone) {
        let dim = self.mean.len();
        let n = rows.len() / dim;
        let mut mean = vec![0.0; dim];
        for (j, x) in rows.clone().enumerate() {
            mean[j % dim] += x;
        }
        mean.iter_mut().for_each(|m| *m /= n as f64);
        let mut var = vec![0.0; dim];
        for (j, x) in rows.enumerate() {
            var[j % dim] += (x - mean[j % dim]).powi(2);
        }
        var.iter_mut().for_each(|v| *v /= n as f64);
        self.update_from_moments(&mean, &var, n as f64);
    }

    /// Merge the moments of a batch of `count` vectors.
    pub fn update_from_moments(&mut self, mean: &[f64], var: &[f64], count: f64) {
        let total = self.count + count;
        for j in 0..self.mean.len() {
            let delta = mean[j] - self.mean[j];
            let m2 = self.var[j] * self.count + var[j] * count + delta * delta * self.count * count / total;
            self.mean[j] += delta * count / total;
            self.var[j] = m2 / total;
        }
        self.count = total;
    }

    /// Merge another statistic's samples into this one.
    pub fn combine(&mut self, other: &RunningMeanStd) {
        self.update_from_moments(&other.mean, &other.var, other.count);
    }
}

/// What a normalised run's checkpoint keeps: the observation statistics (frozen when it is
/// evaluated) and the return statistics (to go on training).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Normalization {
    pub obs: RunningMeanStd,
    pub ret: RunningMeanStd,
}

impl Normalization {
    pub fn new(obs_dim: usize) -> Self {
        Normalization {
            obs: RunningMeanStd::new(obs_dim),
            ret: RunningMeanStd::new(1),
        }
    }

    /// `raw` standardised by the observation statistics as they stand (none are updated), into `out`.
    pub fn normalize_obs(&self, raw: &[f32], out: &mut [f32]) {
        let dim = self.obs.mean.len();
        for (j, (o, &x)) in out.iter_mut().zip(raw).enumerate() {
            let (mean, var) = (self.obs.mean[j % dim], self.obs.var[j % dim]);
            *o = ((x as f64 - mean) / (var + EPSILON).sqrt()).clamp(-CLIP_OBS, CLIP_OBS) as f32;
        }
    }

    /// A reward divided by the running standard deviation of the discounted return.
    pub fn normalize_reward(&self, reward: f64) -> f64 {
        (reward / (self.ret.var[0] + EPSILON).sqrt()).clamp(-CLIP_REWARD, CLIP_REWARD)
    }
}

/// `VecNormalize` while it trains: the statistics, and each environment's discounted return
/// of its episode in progress.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Normalizer {
    pub stats: Normalization,
    /// γ of the discounted returns whose spread scales the rewards.
    gamma: f64,
    returns: Vec<f64>,
}

impl Normalizer {
    /// Fresh statistics for `envs` environments of observations of `obs_dim`.
    pub fn new(obs_dim: usize, envs: usize, gamma: f64) -> Self {
        Normalizer {
            stats: Normalization::new(obs_dim),
            gamma,
            returns: vec![0.0; envs],
        }
    }

    /// Merge the observations the environments show now (all of them, copy-major), then write
    /// them standardised by the merged statistics into `out`.
    pub fn observe(&mut self, raw: &[f32], out: &mut [f32]) {
        self.stats.obs.update(raw.iter().map(|&x| x as f64));
        self.stats.normalize_obs(raw, out);
    }

    /// One reward per environment, and which episodes ended with it: the rewards scaled by the
    /// return statistics after merging these steps' discounted returns.
    pub fn rewards(&mut self, rewards: &[f64], dones: &[bool]) -> Vec<f64> {
        for (g, &r) in self.returns.iter_mut().zip(rewards) {
            *g = *g * self.gamma + r;
        }
        self.stats.ret.update(self.returns.iter().copied());
        for (g, &done) in self.returns.iter_mut().zip(dones) {
            if done {
                *g = 0.0;
            }
        }
        rewards.iter().map(|&r| self.stats.normalize_reward(r)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    /// Merging batches gives the moments of all their samples together (with the prior's 10⁻⁴
    /// weight of mean 0 and variance 1), whatever the split; and `combine` merges two statistics
    /// as if one had seen the other's samples.
    #[test]
    fn merged_batches_give_the_moments_of_the_whole() {
        let xs: Vec<f64> = (0..12).map(|i| ((i * 7) % 5) as f64 - 1.5 + 0.1 * i as f64).collect();
        let (n, prior) = (xs.len() as f64, PRIOR_COUNT);
        // The whole, with the prior as a weighted sample of mean 0 and variance 1.
        let total = n + prior;
        let mean = xs.iter().sum::<f64>() / total;
        let m2 = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() + prior * (1.0 + mean * mean);
        let var = m2 / total;

        let mut one = RunningMeanStd::new(1);
        one.update(xs.iter().copied());
        let mut split = RunningMeanStd::new(1);
        for chunk in [&xs[..3], &xs[3..4], &xs[4..]] {
            split.update(chunk.iter().copied());
        }
        for r in [&one, &split] {
            assert!(
                close(r.mean[0], mean) && close(r.var[0], var) && close(r.count, total),
                "{r:?}"
            );
        }

        let (mut a, mut b) = (RunningMeanStd::new(1), RunningMeanStd::new(1));
        a.update(xs[..5].iter().copied());
        b.update(xs[5..].iter().copied());
        a.combine(&b);
        // Two priors now: the whole plus a second 10⁻⁴ of (0, 1).
        let mut whole = one.clone();
        whole.update_from_moments(&[0.0], &[1.0], prior);
        assert!(close(a.mean[0], whole.mean[0]) && close(a.var[0], whole.var[0]) && close(a.count, whole.count));
    }

    /// Each coordinate of a row-major batch has its own moments.
    #[test]
    fn coordinates_are_kept_apart() {
        let mut r = RunningMeanStd::new(2);
        r.update([1.0, 10.0, 3.0, 30.0].into_iter());
        let total = 2.0 + PRIOR_COUNT;
        assert!(close(r.mean[0], 4.0 / total) && close(r.mean[1], 40.0 / total));
        assert!(r.var[1] > 50.0 * r.var[0]);
    }

    /// Observations are standardised and clipped at ±10; rewards are divided by the spread of the
    /// discounted returns, whose sums restart after a done.
    #[test]
    fn observations_and_rewards_on_numbers() {
        let mut n = Normalizer::new(1, 2, 0.5);
        let mut out = [0.0f32; 2];
        n.observe(&[1.0, 3.0], &mut out);
        let s = &n.stats.obs;
        let want = |x: f64| ((x - s.mean[0]) / (s.var[0] + EPSILON).sqrt()) as f32;
        assert_eq!(out, [want(1.0), want(3.0)]);
        let mut far = [0.0f32; 1];
        n.stats.normalize_obs(&[1e6], &mut far);
        assert_eq!(far, [10.0]);

        // Returns (1, 2): merged; the first env's episode ends, so its return restarts.
        let r = n.rewards(&[1.0, 2.0], &[true, false]);
        let sd = (n.stats.ret.var[0] + EPSILON).sqrt();
        assert_eq!(r, vec![1.0 / sd, 2.0 / sd]);
        let mut expect = RunningMeanStd::new(1);
        expect.update([1.0, 2.0].into_iter());
        // Next returns: 0·0.5 + 4 and 2·0.5 + 4.
        n.rewards(&[4.0, 4.0], &[false, false]);
        expect.update([4.0, 5.0].into_iter());
        assert_eq!(n.stats.ret, expect);
        assert_eq!(n.stats.normalize_reward(1e9), CLIP_REWARD);
    }
}
