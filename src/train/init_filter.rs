//! The study's Acrobot initialisation filter, made visible: re-draw initial parameters whose
//! evaluation episodes all score the environment's minimum (every episode cut by the time limit
//! without reaching the goal), and report how many draws it took.

use crate::config::{InitFilter, RunConfig};
use crate::learn::rollout::{rollout, Actor};
use crate::learn::Behaviour;
use crate::param::{AnyPolicy, AnyValue, ModelSpec};
use crate::rng::{self, Stream};
use crate::run::record::InitReport;
use anyhow::{bail, Result};
use burn::prelude::Device;

/// The initial policy and value of a run: draw 0 without a filter, else the first draw whose
/// `k` stochastic evaluation episodes do not all return the minimum.
pub fn initial_modules(
    cfg: &RunConfig,
    spec: &ModelSpec,
    device: &Device,
) -> Result<(AnyPolicy, AnyValue, Option<InitReport>)> {
    let draw = |d: usize| {
        let mut init_rng = rng::stream(cfg.seed, Stream::Init, d as u64);
        let policy = spec.policy(Some(&mut init_rng), device);
        let value = spec.value(Some(&mut init_rng), device);
        (policy, value)
    };
    let Some(InitFilter { episodes: k, tries }) = cfg.init_filter else {
        let (policy, value) = draw(0);
        return Ok((policy, value, None));
    };
    let minimum = cfg.env.minimum_return(cfg.max_steps);
    let mut env = cfg.env.make(cfg.max_steps);
    let behaviour = Behaviour::default();
    let mut report = InitReport::default();
    for d in 0..tries {
        let (policy, value) = draw(d);
        report.draws = d + 1;
        let mut actor = Actor::new(&policy, spec.distribution);
        let mut all_minimal = true;
        for e in 0..k {
            let mut ep_rng = rng::stream(cfg.seed, Stream::InitFilter, (d * k + e) as u64);
            env.reset(&mut ep_rng);
            let ret = rollout(env.as_mut(), &mut actor, behaviour, &mut ep_rng, |_, _, _, _| {});
            report.steps += env.elapsed_steps() as u64;
            all_minimal &= ret <= minimum;
        }
        if !all_minimal {
            drop(actor);
            return Ok((policy, value, Some(report)));
        }
    }
    bail!(
        "init filter: none of {} parameter draws reached better than the minimum return {minimum} in {k} evaluation episodes (raise --init-filter-tries)",
        tries
    )
}
