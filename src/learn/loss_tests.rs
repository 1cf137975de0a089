//! Each learner's fast path against its loss written in Burn ([`super::loss`]): from random
//! parameters and a random batch, the gradient the learner seeds on the outputs (its weights,
//! the score's weights, the seeded node, the host products of a linear module) equals Burn's
//! autodiff gradient of the learner's loss, parameter by parameter, within float tolerance.
//! Softmax and Gaussian policies, MLPs (tanh and ReLU) and linear modules, with and without
//! entropy, PPO's clipped surrogate on both sides of the clip, and its value clipping.

use super::a2c::A2c;
use super::collect::Taken;
use super::dist;
use super::loss::{self, Batch};
use super::minibatch::LaneRows;
use super::ppo::{Ppo, PpoSettings, Samples};
use super::{Agent, LaneVectors, OptimizerKind, Out, PolicyForm, PolicyOutputs, Rollout, Schedule};
use crate::backend::Backend;
use crate::env::Action;
use crate::param::{
    Activation, AnyPolicy, AnyValue, Distribution, FourierBasis, FourierValue, Head, Hidden, Init, LinearPolicy,
    MlpSpec,
};
use burn::prelude::*;
use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};

/// Observation size of the batches (the linear modules' features are the observation's Fourier
/// basis for the value, the observation itself for the policy).
const OBS: usize = 3;

#[derive(Clone, Copy, Debug)]
enum Modules {
    Mlp(Activation),
    Linear,
}

const MODULES: [Modules; 3] = [
    Modules::Mlp(Activation::Tanh),
    Modules::Mlp(Activation::Relu),
    Modules::Linear,
];
const DISTRIBUTIONS: [Distribution; 2] = [Distribution::Softmax, Distribution::Gaussian];

/// A run alone with random parameters: its agent and the sizes of its two feature rows.
struct Setup {
    agent: Agent,
    dp: usize,
    dv: usize,
    distribution: Distribution,
}

fn setup(modules: Modules, distribution: Distribution, rng: &mut StdRng) -> Setup {
    let device = Backend::Ndarray.train_device();
    let outputs = match distribution {
        Distribution::Softmax => 3,
        Distribution::Gaussian => 2,
    };
    let form = match distribution {
        Distribution::Softmax => PolicyForm::SOFTMAX,
        Distribution::Gaussian => PolicyForm::GAUSSIAN,
    };
    let (policy, value, dp, dv) = match modules {
        Modules::Mlp(activation) => {
            let spec = MlpSpec {
                hidden: Hidden(vec![16, 8]),
                init: Init::Xavier,
                activation,
            };
            let policy = spec.build(OBS, outputs, Head::Policy, Some(rng), &device);
            let value = spec.build(OBS, 1, Head::Value, Some(rng), &device);
            (AnyPolicy::Mlp(policy), AnyValue::Mlp(value), OBS, OBS)
        }
        Modules::Linear => {
            let theta = (0..outputs * OBS).map(|_| rng.random_range(-0.5f32..0.5)).collect();
            let basis = FourierBasis::uncoupled(2, vec![-1.0; OBS], vec![1.0; OBS]);
            let dv = basis.dim();
            let w = (0..dv).map(|_| rng.random_range(-0.5f32..0.5)).collect();
            let policy = LinearPolicy::from_theta(theta, outputs, OBS, false, &device);
            (
                AnyPolicy::Linear(policy),
                AnyValue::Fourier(FourierValue::from_w(w, basis, &device)),
                OBS,
                dv,
            )
        }
    };
    let agent = Agent::one(policy, value, form, OptimizerKind::Sgd, 0.01, 0.01, &device);
    Setup {
        agent,
        dp,
        dv,
        distribution,
    }
}

/// `rows` random feature rows for the policy and the value, and random actions.
fn rows(s: &Setup, rows: usize, rng: &mut StdRng) -> (Vec<f32>, Vec<f32>, Vec<Action>) {
    let policy_phi = (0..rows * s.dp).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    let value_phi = (0..rows * s.dv).map(|_| rng.random_range(-1.0f32..1.0)).collect();
    let actions = (0..rows)
        .map(|_| match s.distribution {
            Distribution::Softmax => Action::Discrete(rng.random_range(0..3)),
            Distribution::Gaussian => Action::Continuous(rng.random_range(-1.5f32..1.5)),
        })
        .collect();
    (policy_phi, value_phi, actions)
}

fn tensor(x: &[f64]) -> Tensor<1> {
    let device = Backend::Ndarray.train_device();
    let x: Vec<f32> = x.iter().map(|&x| x as f32).collect();
    Tensor::from_data(TensorData::new(x.clone(), [x.len()]), &device)
}

/// Both paths give −∂L/∂p ([`Agent::gradient`]'s ∇J of the J = −L it ascends, and
/// [`Agent::gradient_of`]'s of the loss in Burn): equal within float tolerance.
fn assert_same(fast: &LaneVectors, reference: &LaneVectors, what: &str) {
    for (module, f, r) in [("θ", &fast.theta, &reference.theta), ("w", &fast.w, &reference.w)] {
        assert_eq!(f.0.len(), r.0.len(), "{what}: {module} parameter counts");
        for (p, (f, r)) in f.0.iter().zip(&r.0).enumerate() {
            assert_eq!(f.len(), r.len(), "{what}: {module} parameter {p}'s length");
            let scale = r.iter().fold(0.0f32, |m, x| m.max(x.abs()));
            for (i, (&f, &r)) in f.iter().zip(r).enumerate() {
                let tolerance = 1e-4 * r.abs() + 2e-5 * scale + 1e-7;
                assert!(
                    (f - r).abs() <= tolerance,
                    "{what}: {module} parameter {p}[{i}]: fast path {f}, Burn's autodiff of the loss {r}"
                );
            }
            assert!(
                r.iter().any(|&x| x != 0.0) || module == "w",
                "{what}: {module} parameter {p} has no gradient to compare"
            );
        }
    }
}

/// REINFORCE with and without baseline (Algorithm 1 and the box before it), on one episode's T
/// rows: c_θ = γ^t δ_t (or γ^t G_t), c_w = δ_t, as the learner forms them.
#[test]
fn reinforce_fast_path_is_the_gradient_of_its_loss() {
    let mut rng = StdRng::seed_from_u64(1);
    for modules in MODULES {
        for distribution in DISTRIBUTIONS {
            for baseline in [true, false] {
                let mut s = setup(modules, distribution, &mut rng);
                let t = 7;
                let (phi_p, phi_v, actions) = rows(&s, t, &mut rng);
                let g: Vec<f64> = (0..t).map(|_| rng.random_range(-3.0..3.0)).collect();
                let discount: Vec<f64> = (0..t).map(|t| 0.9f64.powi(t as i32)).collect();

                let outputs = s.agent.policy_outputs(&phi_p, t);
                let (v, v_host) = s.agent.values(&phi_v, t);
                let delta: Vec<f64> = (0..t)
                    .map(|i| if baseline { g[i] - v_host[i] as f64 } else { g[i] })
                    .collect();
                let c_theta: Vec<f32> = (0..t).map(|i| (discount[i] * delta[i]) as f32).collect();
                let c_w: Vec<f32> = delta.iter().map(|&d| d as f32).collect();
                let value = baseline.then_some((v, &c_w[..]));
                let fast = s
                    .agent
                    .gradient(outputs, &actions, &c_theta, None, value)
                    .swap_remove(0);

                let (z, v) = s.agent.tracked_outputs(&phi_p, &phi_v, t);
                let log_prob = dist::log_prob(z, &actions, distribution);
                let l = loss::reinforce(log_prob, baseline.then_some(v), tensor(&g), tensor(&discount));
                let reference = s.agent.gradient_of(l);
                let what = format!("REINFORCE {modules:?} {distribution:?} baseline {baseline}");
                assert_same(&fast, &reference, &what);
            }
        }
    }
}

/// One-step actor-critic (Algorithm 2) on a batch of transitions: c_θ = I δ, c_w = δ, with
/// δ = R + γ v̂(S') − v̂(S) and v̂(S') a constant.
#[test]
fn actor_critic_fast_path_is_the_gradient_of_its_loss() {
    let mut rng = StdRng::seed_from_u64(2);
    for modules in MODULES {
        for distribution in DISTRIBUTIONS {
            let mut s = setup(modules, distribution, &mut rng);
            let n = 5;
            let (phi_p, phi_v, actions) = rows(&s, n, &mut rng);
            let target: Vec<f64> = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
            let i_factor: Vec<f64> = (0..n).map(|_| rng.random_range(0.3..1.0)).collect();

            let outputs = s.agent.policy_outputs(&phi_p, n);
            let (v, v_host) = s.agent.values(&phi_v, n);
            let delta: Vec<f64> = (0..n).map(|i| target[i] - v_host[i] as f64).collect();
            let c_theta: Vec<f32> = (0..n).map(|i| (i_factor[i] * delta[i]) as f32).collect();
            let c_w: Vec<f32> = delta.iter().map(|&d| d as f32).collect();
            let fast = s
                .agent
                .gradient(outputs, &actions, &c_theta, None, Some((v, &c_w)))
                .swap_remove(0);

            let (z, v) = s.agent.tracked_outputs(&phi_p, &phi_v, n);
            let log_prob = dist::log_prob(z, &actions, distribution);
            let reference = s
                .agent
                .gradient_of(loss::actor_critic(log_prob, v, tensor(&target), tensor(&i_factor)));
            assert_same(&fast, &reference, &format!("actor-critic {modules:?} {distribution:?}"));
        }
    }
}

fn rollout(ent_coef: f64, normalize_advantage: bool) -> Rollout {
    Rollout {
        envs: 1,
        n_steps: 8,
        gae_lambda: 0.95,
        ent_coef,
        vf_coef: 0.5,
        max_grad_norm: 0.5,
        normalize_advantage,
        normalize: false,
        lr_schedule: Schedule::Constant,
    }
}

/// The fast path's gradient of a rollout learner: its weights, filled by `fill` for the rows of
/// one lane, seeded through [`Agent::gradient`].
fn fast_gradient(
    agent: &mut Agent,
    (outputs, v, v_host): (PolicyOutputs, Out, &[f32]),
    actions: &[Action],
    fill: impl FnOnce(LaneRows),
) -> LaneVectors {
    let n = actions.len();
    let (mut c_theta, mut c_entropy, mut c_w) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    fill(LaneRows {
        outputs: &outputs,
        first: 0,
        actions,
        v: v_host,
        c_theta: &mut c_theta,
        c_entropy: &mut c_entropy,
        c_w: &mut c_w,
    });
    let value = Some((v, &c_w[..]));
    agent
        .gradient(outputs, actions, &c_theta, Some(&c_entropy), value)
        .swap_remove(0)
}

fn ppo_settings(rollout: Rollout, batch_size: usize, clip_range: f64, clip_range_vf: Option<f64>) -> PpoSettings {
    PpoSettings {
        rollout,
        batch_size,
        n_epochs: 1,
        clip_range,
        clip_schedule: Schedule::Constant,
        clip_range_vf,
        target_kl: None,
    }
}

/// A2C on one rollout of M rows, with and without the entropy bonus and advantage
/// normalisation, through the learner's own weights ([`A2c::weights`]).
#[test]
fn a2c_fast_path_is_the_gradient_of_its_loss() {
    let mut rng = StdRng::seed_from_u64(3);
    for modules in MODULES {
        for distribution in DISTRIBUTIONS {
            for (ent_coef, normalize_advantage) in [(0.0, false), (0.01, true)] {
                let mut s = setup(modules, distribution, &mut rng);
                let m = 8;
                let r = rollout(ent_coef, normalize_advantage);
                let a2c = A2c::new(r.clone(), 500);
                let (phi_p, phi_v, actions) = rows(&s, m, &mut rng);
                let advantages: Vec<f64> = (0..m).map(|_| rng.random_range(-2.0..2.0)).collect();
                let returns: Vec<f64> = (0..m).map(|_| rng.random_range(-2.0..2.0)).collect();
                let used = if normalize_advantage {
                    super::a2c::normalised(&advantages)
                } else {
                    advantages.clone()
                };

                let outputs = s.agent.policy_outputs(&phi_p, m);
                let (v, v_host) = s.agent.values(&phi_v, m);
                let fast = fast_gradient(&mut s.agent, (outputs, v, &v_host), &actions, |rows| {
                    a2c.weights(rows, &used, &returns, 0.0);
                });

                let (z, v) = s.agent.tracked_outputs(&phi_p, &phi_v, m);
                let batch = Batch {
                    z,
                    distribution,
                    actions: actions.clone(),
                    v,
                    advantages: tensor(&advantages),
                    returns: tensor(&returns),
                    old_log_prob: tensor(&[0.0; 8]),
                    v_old: tensor(&[0.0; 8]),
                };
                let reference = s.agent.gradient_of(loss::a2c(&r, batch));
                let what = format!("A2C {modules:?} {distribution:?} ent_coef {ent_coef}");
                assert_same(&fast, &reference, &what);
            }
        }
    }
}

/// PPO on one minibatch through the learner's own weights ([`Ppo::minibatch`]): ratios spread
/// over [0.5, 1.6] with advantages of both signs, so that the clip holds on both sides (and lets
/// the gradient through where the unclipped term is the smaller), with and without value
/// clipping and the entropy bonus.
#[test]
fn ppo_fast_path_is_the_gradient_of_its_loss() {
    let mut rng = StdRng::seed_from_u64(4);
    let epsilon = 0.2;
    for modules in MODULES {
        for distribution in DISTRIBUTIONS {
            for (clip_range_vf, ent_coef) in [(None, 0.0), (Some(0.1), 0.01)] {
                let mut s = setup(modules, distribution, &mut rng);
                let b = 24;
                let settings = ppo_settings(rollout(ent_coef, true), b, epsilon, clip_range_vf);
                let ppo = Ppo::new(settings.clone(), 500);
                let (phi_p, phi_v, actions) = rows(&s, b, &mut rng);
                let advantages: Vec<f64> = (0..b).map(|_| rng.random_range(-2.0..2.0)).collect();
                let returns: Vec<f64> = (0..b).map(|_| rng.random_range(-2.0..2.0)).collect();

                let outputs = s.agent.policy_outputs(&phi_p, b);
                let (v, v_host) = s.agent.values(&phi_v, b);
                // ln π_old = ln π − ln r for a chosen r; v̂_old within ±2ε_vf of v̂.
                let ratio: Vec<f64> = (0..b).map(|i| 0.5 + 1.1 * i as f64 / (b - 1) as f64).collect();
                let old_log_prob: Vec<f64> = (0..b)
                    .map(|i| outputs.log_prob_and_entropy(i, actions[i]).0 - ratio[i].ln())
                    .collect();
                let v_old: Vec<f32> = v_host.iter().map(|&v| v + rng.random_range(-0.2f32..0.2)).collect();
                let held = (0..b)
                    .filter(|&i| {
                        (ratio[i] > 1.0 + epsilon && advantages[i] > 0.0)
                            || (ratio[i] < 1.0 - epsilon && advantages[i] < 0.0)
                    })
                    .count();
                let flowing_outside = (0..b)
                    .filter(|&i| {
                        (ratio[i] > 1.0 + epsilon && advantages[i] < 0.0)
                            || (ratio[i] < 1.0 - epsilon && advantages[i] > 0.0)
                    })
                    .count();
                assert!(
                    held > 0 && flowing_outside > 0,
                    "the batch covers both sides of the clip"
                );

                let taken: Vec<Taken> = (0..b)
                    .map(|i| Taken {
                        pi: outputs.pi(i),
                        action: actions[i],
                        reward: 0.0,
                        normalized_reward: 0.0,
                        terminated: false,
                        truncated: false,
                    })
                    .collect();
                let samples = Samples {
                    advantages: &advantages,
                    targets: &returns,
                    v_old: &v_old,
                    old_log_prob: &old_log_prob,
                    taken: &taken,
                };
                let all: Vec<usize> = (0..b).collect();
                let fast = fast_gradient(&mut s.agent, (outputs, v, &v_host), &actions, |rows| {
                    ppo.minibatch(&samples, &all, rows, epsilon);
                });

                let (z, v) = s.agent.tracked_outputs(&phi_p, &phi_v, b);
                let v_old: Vec<f64> = v_old.iter().map(|&v| v as f64).collect();
                let batch = Batch {
                    z,
                    distribution,
                    actions: actions.clone(),
                    v,
                    advantages: tensor(&advantages),
                    returns: tensor(&returns),
                    old_log_prob: tensor(&old_log_prob),
                    v_old: tensor(&v_old),
                };
                let reference = s.agent.gradient_of(loss::ppo(&settings, epsilon, batch));
                let what = format!("PPO {modules:?} {distribution:?} clip_range_vf {clip_range_vf:?}");
                assert_same(&fast, &reference, &what);
            }
        }
    }
}

/// The test above would pass if the clip did nothing: PPO's reference gradient must differ from
/// the unclipped surrogate's on the same batch (so the comparison sees the clip).
#[test]
fn ppo_loss_clips() {
    let mut rng = StdRng::seed_from_u64(5);
    let s = setup(Modules::Mlp(Activation::Tanh), Distribution::Softmax, &mut rng);
    let b = 16;
    let (phi_p, phi_v, actions) = rows(&s, b, &mut rng);
    let advantages: Vec<f64> = (0..b).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
    let gradient = |epsilon: f64| {
        let (z, v) = s.agent.tracked_outputs(&phi_p, &phi_v, b);
        let lp = dist::log_prob(z.clone(), &actions, Distribution::Softmax).detach();
        let mut old: Vec<f32> = lp.into_data().try_to_vec().expect("f32");
        old.iter_mut()
            .enumerate()
            .for_each(|(i, l)| *l -= (0.5 + i as f32 / b as f32).ln());
        let old: Vec<f64> = old.iter().map(|&x| x as f64).collect();
        let settings = ppo_settings(rollout(0.0, false), b, epsilon, None);
        let batch = Batch {
            z,
            distribution: Distribution::Softmax,
            actions: actions.clone(),
            v,
            advantages: tensor(&advantages),
            returns: tensor(&[0.0; 16]),
            old_log_prob: tensor(&old),
            v_old: tensor(&[0.0; 16]),
        };
        s.agent.gradient_of(loss::ppo(&settings, epsilon, batch)).theta
    };
    assert_ne!(gradient(0.2), gradient(10.0), "a clip at ε = 0.2 changes the gradient");
}
