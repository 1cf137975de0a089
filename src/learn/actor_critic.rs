//! One-step actor-critic (the study's Algorithm 2; Sutton & Barto §13.5) and actor-critic with
//! eligibility traces (the box after it, episodic), for every lane.
//!
//! ```text
//! S ← first state; I ← 1;  z^θ ← 0; z^w ← 0
//! while S is not terminal (and the time limit has not cut the episode):
//!     A ~ π(·|S, θ);  take A, observe R, S'
//!     δ ← R + γ v̂(S', w) − v̂(S, w)          (v̂(S', w) = 0 only if S' is terminal)
//!     one-step (λ^θ = λ^w = 0):             with traces:
//!     w ← w + α_w δ ∇v̂(S, w)                z^w ← γ λ^w z^w + ∇v̂(S, w);    w ← w + α_w δ z^w
//!     θ ← θ + α_θ I δ ∇ln π(A|S, θ)         z^θ ← γ λ^θ z^θ + I ∇ln π(A|S, θ); θ ← θ + α_θ δ z^θ
//!     I ← γ I;  S ← S'
//! ```
//!
//! With λ^θ = λ^w = 0 a trace holds only its step's own gradient, and δ z is then the
//! one-step update: that case takes the one-step path (its bits: δ·(I ∇ln π) from a separate
//! gradient would round otherwise than ∇(I δ ln π)). With traces, each step takes one backward
//! pass for ∇(I ln π) and ∇v̂ ([`Agent::gradient`]), the traces live on the host with the
//! lane's episode, and the update δ z goes through the one optimiser path
//! ([`Agent::ascend_along`]).
//!
//! One call of [`Learner::advance`] is one pass of the loop in every lane: each lane takes one
//! step and makes its one update (one update on the sum of the lanes' terms; lane k's terms move
//! only θ_k and w_k), and a lane whose episode ended starts its next one on the following call.

use super::{Agent, EpisodeStats, Lane, LaneVectors, Learner, Pi, StudyCode, Tally};
use burn::prelude::*;

/// One-step actor-critic's update (λ^θ = λ^w = 0) as the gradient of a loss, in Burn: the
/// reference path, whose gradient the learner's own is tested equal to. With the target
/// U = R + γ v̂(S', w) held constant (a semi-gradient; v̂(S') = 0 at a terminal state) and
/// δ = U − v̂(S, w) held constant in the policy's term:
///
/// L(θ, w) = −I δ ln π(A|S, θ) + ½ (U − v̂(S, w))²,
///
/// so −∇_θ L = I δ ∇ln π and −∇_w L = δ ∇v̂. Each tensor holds one row per transition.
pub fn loss(log_prob: Tensor<1>, v: Tensor<1>, target: Tensor<1>, i_factor: Tensor<1>) -> Tensor<1> {
    let delta = target - v;
    -(i_factor * delta.clone().detach() * log_prob).sum() + (delta.square() * 0.5).sum()
}

#[derive(Clone, Copy, Debug, Default)]
pub struct ActorCritic {
    /// The study's code where it differs (its critic's sign).
    pub study: StudyCode,
    /// Trace decays λ^θ and λ^w, in [0, 1]; both 0: one-step actor-critic.
    pub lambda_theta: f64,
    pub lambda_w: f64,
}

/// One lane's episode in progress.
struct Episode {
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    /// Value features of S and S' (S' of one step is S of the next: a Fourier basis is dozens
    /// of cosines, computed once).
    s_phi: Vec<f32>,
    next_phi: Vec<f32>,
    tally: Tally,
    /// I = γ^t.
    i_factor: f64,
    /// z^θ and z^w (with traces); none before the episode's first step: z = 0.
    z: Option<LaneVectors>,
}

impl ActorCritic {
    fn traced(&self) -> bool {
        self.lambda_theta != 0.0 || self.lambda_w != 0.0
    }

    /// z^w ← γ λ^w z^w + ∇v̂(S, w);  z^θ ← γ λ^θ z^θ + I ∇ln π(A|S, θ), from each lane's
    /// gradients `e`; then each lane's direction δ z (the critic's −δ z^w with the study's
    /// flipped critic), zero for a lane that does not move.
    fn trace(
        &self,
        lanes: &[Lane],
        eps: &mut [Episode],
        e: Vec<LaneVectors>,
        deltas: &[f64],
        moves: &[bool],
    ) -> Vec<LaneVectors> {
        let mut directions = Vec::with_capacity(lanes.len());
        for (i, (ep, e)) in eps.iter_mut().zip(e).enumerate() {
            let z = match ep.z.take() {
                None => e,
                Some(mut z) => {
                    let gamma = lanes[i].gamma;
                    z.theta.decay_add((gamma * self.lambda_theta) as f32, &e.theta);
                    z.w.decay_add((gamma * self.lambda_w) as f32, &e.w);
                    z
                }
            };
            let (delta, delta_w) = if moves[i] {
                let d = deltas[i] as f32;
                (d, self.study.critic(d))
            } else {
                (0.0, 0.0)
            };
            directions.push(LaneVectors {
                theta: z.theta.scaled(delta),
                w: z.w.scaled(delta_w),
            });
            ep.z = Some(z);
        }
        directions
    }
}

impl Learner for ActorCritic {
    fn advance(&mut self, agent: &mut Agent, lanes: &mut [Lane]) -> Vec<(usize, EpisodeStats)> {
        let k = lanes.len();
        let mut policy_phi = Vec::new();
        let mut eps: Vec<Episode> = Vec::with_capacity(k);
        for lane in lanes.iter_mut() {
            let ep = lane.take_state().unwrap_or_else(|| {
                // S ← first state; I ← 1
                let mut ep = Episode {
                    obs: Vec::new(),
                    next_obs: Vec::new(),
                    s_phi: Vec::new(),
                    next_phi: Vec::new(),
                    tally: Tally::default(),
                    i_factor: 1.0,
                    z: None,
                };
                lane.env.reset(&mut lane.rng);
                lane.env.observe(&mut ep.obs);
                agent.value_features(&ep.obs, &mut ep.s_phi);
                ep
            });
            agent.policy_features(&ep.obs, &mut policy_phi);
            eps.push(ep);
        }
        // The update's policy forward pass, taken before the step: its softmax acts.
        let outputs = agent.policy_outputs(&policy_phi, 1);
        let pis: Vec<Pi> = (0..k).map(|i| outputs.pi(i)).collect();

        // A ~ π(·|S, θ); take A, observe R, S'
        let mut actions = Vec::with_capacity(k);
        let mut steps = Vec::with_capacity(k);
        // Value features of [S; S'] for every lane: one forward for all of them.
        let mut value_phi = Vec::new();
        for (i, (lane, ep)) in lanes.iter_mut().zip(eps.iter_mut()).enumerate() {
            let action = pis[i].choose(&lane.behaviour, &mut lane.rng);
            let step = lane.env.step(action);
            lane.env.observe(&mut ep.next_obs);
            ep.tally.act(&pis[i], action, step.reward);
            ep.next_phi.clear();
            agent.value_features(&ep.next_obs, &mut ep.next_phi);
            value_phi.extend_from_slice(&ep.s_phi);
            value_phi.extend_from_slice(&ep.next_phi);
            actions.push(action);
            steps.push(step);
        }
        let (v, v_host) = agent.values(&value_phi, 2);

        // δ ← R + γ v̂(S', w) − v̂(S, w)
        let mut deltas = vec![0.0f64; k];
        let mut c_theta = Vec::with_capacity(k);
        let mut c_w = Vec::with_capacity(2 * k);
        let mut moves = vec![false; k];
        let traced = self.traced();
        for (i, (lane, ep)) in lanes.iter().zip(eps.iter_mut()).enumerate() {
            let step = &steps[i];
            let v_next = if step.terminated { 0.0 } else { v_host[2 * i + 1] as f64 };
            let delta = step.reward + lane.gamma * v_next - v_host[2 * i] as f64;
            let c = ep.i_factor * delta;
            ep.tally.update(c, pis[i].log_prob(actions[i]), Some(delta));
            if ep.tally.stats.diverged {
                // The run ends here, unchanged by this step.
                c_theta.push(0.0);
                c_w.extend([0.0, 0.0]);
            } else if traced {
                // The gradients of I ln π(A|S) and v̂(S): each trace's new term.
                deltas[i] = delta;
                c_theta.push(ep.i_factor as f32);
                c_w.extend([1.0, 0.0]);
                moves[i] = true;
            } else {
                let c_v = self.study.critic(delta);
                c_theta.push(c as f32);
                c_w.extend([c_v as f32, 0.0]);
                moves[i] = true;
            }
        }
        // w ← w + α_w δ ∇v̂(S, w);  θ ← θ + α_θ I δ ∇ln π(A|S, θ).
        // S' gets no gradient (coefficient 0): semi-gradient TD.
        if moves.iter().any(|&m| m) {
            if lanes.iter().any(|l| l.cosine_period.is_some()) {
                agent.scale_rates_once(lanes.iter().map(Lane::rate_scale).collect());
            }
            if traced {
                let e = agent.gradient(outputs, &actions, &c_theta, None, Some((v, &c_w)));
                let directions = self.trace(lanes, &mut eps, e, &deltas, &moves);
                agent.ascend_along(&directions, &moves);
            } else {
                agent.ascend(outputs, &actions, &c_theta, Some((v, &c_w)), &moves);
            }
        }
        for lane in lanes.iter_mut() {
            lane.steps += 1;
        }

        // I ← γ I;  S ← S'
        let mut ended = Vec::new();
        for (i, (lane, mut ep)) in lanes.iter_mut().zip(eps).enumerate() {
            let step = &steps[i];
            ep.i_factor *= lane.gamma;
            if step.terminated || step.truncated || ep.tally.stats.diverged {
                ended.push((i, ep.tally.finish(step.terminated, step.truncated)));
            } else {
                std::mem::swap(&mut ep.obs, &mut ep.next_obs);
                std::mem::swap(&mut ep.s_phi, &mut ep.next_phi);
                lane.keep_state(ep);
            }
        }
        ended
    }
}

/// The traces z^θ, z^w of the lane's episode in progress (none between episodes or before its
/// first step), for tests.
#[cfg(test)]
pub(crate) fn traces_of(lane: &mut Lane) -> Option<LaneVectors> {
    let ep = lane.take_state::<Episode>()?;
    let z = ep.z.clone();
    lane.keep_state(ep);
    z
}
