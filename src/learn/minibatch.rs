//! One update's rows of every lane, as Stable-Baselines3's `RolloutBuffer.get` yields them: the
//! lanes' rows gathered lane-major, the policy's and the value's forward passes on them, and the
//! weights of −L's gradient that each lane fills for its own rows. A lane that takes no step
//! (stopped, diverged, or done training this rollout) is stopped here: its weights are 0 and it
//! is not live, so it moves nothing while the others go on. The algorithms see only a lane's
//! [`LaneRows`], never a row index of the batch.

use super::collect::Collected;
use super::{Agent, Out, PolicyOutputs};
use crate::env::Action;

pub(crate) struct Minibatch {
    /// Rows per lane.
    rows: usize,
    outputs: PolicyOutputs,
    v: Out,
    v_host: Vec<f32>,
    actions: Vec<Action>,
    c_theta: Vec<f32>,
    c_entropy: Vec<f32>,
    c_w: Vec<f32>,
    live: Vec<bool>,
}

/// One lane's rows of a minibatch: its policy outputs (rows `first…` of `outputs`), actions and
/// v̂, and its weights on ln π, H and v̂ to fill.
pub(crate) struct LaneRows<'a> {
    pub outputs: &'a PolicyOutputs,
    pub first: usize,
    pub actions: &'a [Action],
    pub v: &'a [f32],
    pub c_theta: &'a mut [f32],
    pub c_entropy: &'a mut [f32],
    pub c_w: &'a mut [f32],
}

impl Collected {
    /// The minibatch of rows `rows[l]` of each lane l (the same count in every lane), in order.
    pub(crate) fn minibatch(&self, agent: &mut Agent, rows: &[&[usize]]) -> Minibatch {
        let (dp, dv) = (agent.policy_feature_dim(), agent.value_feature_dim());
        let b = rows.first().map_or(0, |r| r.len());
        let mut phi_p = Vec::with_capacity(rows.len() * b * dp);
        let mut phi_v = Vec::with_capacity(rows.len() * b * dv);
        let mut actions = Vec::with_capacity(rows.len() * b);
        for (l, lane) in rows.iter().enumerate() {
            for &row in lane.iter() {
                let at = l * self.m + row;
                phi_p.extend_from_slice(&self.policy_phi[at * dp..(at + 1) * dp]);
                phi_v.extend_from_slice(&self.value_phi[at * dv..(at + 1) * dv]);
                actions.push(self.taken[l][row].action);
            }
        }
        Minibatch::new(agent, &phi_p, &phi_v, actions, b, rows.len())
    }

    /// Every row of every lane, in order: the whole rollout as one minibatch (A2C's update).
    pub(crate) fn whole(&self, agent: &mut Agent) -> Minibatch {
        let actions = self.taken.iter().flatten().map(|t| t.action).collect();
        Minibatch::new(
            agent,
            &self.policy_phi,
            &self.value_phi,
            actions,
            self.m,
            self.taken.len(),
        )
    }
}

impl Minibatch {
    fn new(agent: &mut Agent, phi_p: &[f32], phi_v: &[f32], actions: Vec<Action>, rows: usize, lanes: usize) -> Self {
        let outputs = agent.policy_outputs(phi_p, rows);
        let (v, v_host) = agent.values(phi_v, rows);
        let n = lanes * rows;
        Minibatch {
            rows,
            outputs,
            v,
            v_host,
            actions,
            c_theta: vec![0.0; n],
            c_entropy: vec![0.0; n],
            c_w: vec![0.0; n],
            live: vec![true; lanes],
        }
    }

    /// v̂ of every row, lane-major, as the update's value pass computed it.
    pub(crate) fn values(&self) -> &[f32] {
        &self.v_host
    }

    /// Lane `l`'s rows.
    pub(crate) fn lane(&mut self, l: usize) -> LaneRows<'_> {
        let at = l * self.rows..(l + 1) * self.rows;
        LaneRows {
            outputs: &self.outputs,
            first: at.start,
            actions: &self.actions[at.clone()],
            v: &self.v_host[at.clone()],
            c_theta: &mut self.c_theta[at.clone()],
            c_entropy: &mut self.c_entropy[at.clone()],
            c_w: &mut self.c_w[at],
        }
    }

    /// Lane `l` takes no step on this minibatch.
    pub(crate) fn stop(&mut self, l: usize) {
        let at = l * self.rows..(l + 1) * self.rows;
        self.c_theta[at.clone()].fill(0.0);
        self.c_entropy[at.clone()].fill(0.0);
        self.c_w[at].fill(0.0);
        self.live[l] = false;
    }

    /// The lanes that take a step.
    pub(crate) fn live(&self) -> &[bool] {
        &self.live
    }

    /// One step of every live lane on J = Σ c_θ ln π + Σ c_H H + Σ c_w v̂ (the minibatch's −L);
    /// nothing when no lane is live.
    pub(crate) fn ascend(self, agent: &mut Agent) {
        if self.live.iter().any(|&l| l) {
            let value = Some((self.v, &self.c_w[..]));
            agent.ascend_with_entropy(
                self.outputs,
                &self.actions,
                &self.c_theta,
                &self.c_entropy,
                value,
                &self.live,
            );
        }
    }
}
