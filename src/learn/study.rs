//! The study's code where it differs from the book's boxes, in one value for the learners
//! ([`StudyCode`]): each learner asks it at the one point where the study's code did otherwise, so
//! that the learners' own files read as the boxes. (The study's other choices live in their own
//! layers: its cosine step-size cycle in the lanes, its initialisation and Fourier basis in the
//! model spec, its non-greedy fraction in the records.)

use super::reinforce::returns;

/// The study's choices that change what a learner computes (all off: the book).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StudyCode {
    /// REINFORCE: the study's return ([`shifted_returns`]) instead of G_t.
    pub shifted_return: bool,
    /// Actor-critic: the critic descends +δ·v̂(S), w ← w − α_w δ ∇v̂(S, w).
    pub flipped_critic: bool,
    /// A linear softmax policy: ascend c·h(S, A, θ), the taken action's logit, instead of
    /// c·ln π(A|S, θ).
    pub logit_ascent: bool,
}

impl StudyCode {
    /// G_t for t = 0 … T−1 of an episode's `rewards`: the book's (with `bootstrap` at the end),
    /// or the study's shifted return.
    pub fn returns(self, rewards: &[f64], gamma: f64, bootstrap: f64) -> Vec<f64> {
        if self.shifted_return {
            shifted_returns(rewards, gamma)
        } else {
            returns(rewards, gamma, bootstrap)
        }
    }

    /// The critic's coefficient on ∇v̂(S) for a TD error δ: δ, or the study's −δ.
    pub fn critic<T: std::ops::Neg<Output = T>>(self, delta: T) -> T {
        if self.flipped_critic {
            -delta
        } else {
            delta
        }
    }
}

/// The study's return: G_t = Σ_{k=0}^{T−t−2} γ^{k−t−1} r_{t+1+k} for t = 0 … T−1, with r_j the
/// reward of step j (0-based). G_{T−1} is an empty sum.
pub fn shifted_returns(rewards: &[f64], gamma: f64) -> Vec<f64> {
    let big_t = rewards.len();
    (0..big_t)
        .map(|t| {
            (0..(big_t - t).saturating_sub(1))
                .map(|k| gamma.powi(k as i32 - t as i32 - 1) * rewards[t + 1 + k])
                .sum()
        })
        .collect()
}
