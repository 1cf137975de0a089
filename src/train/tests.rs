//! The contract of lanes: every lane's episode records equal, bit for bit, those of the same
//! config and seed trained alone (a batch of one) — for both learners, both parameterisations
//! and both backends, with lanes that differ in step sizes, γ, confidence threshold and seed,
//! also when another lane diverges, and on flex with episodes longer than 256 steps.

use super::*;
use crate::backend::{in_pool, Backend};
use crate::config::{Algo, Given, ParamKind};
use crate::env::EnvKind;
use crate::learn::{EpisodeStats, Event, OptimizerKind, UpdateMode};
use crate::rng::{self, Stream};
use burn::prelude::TensorData;

/// The initial modules of `seed`; `corrupt` makes the run diverge within its first episodes.
fn initial(cfg: &RunConfig, seed: u64, corrupt: bool, device: &Device) -> (AnyPolicy, AnyValue) {
    let spec = cfg.model_spec();
    let mut init = rng::stream(seed, Stream::Init, 0);
    let policy = spec.policy(Some(&mut init), device);
    let value = spec.value(Some(&mut init), device);
    if !corrupt {
        return (policy, value);
    }
    // MLP: a value off by 1e36, δ ≈ −1e36 drives the networks to overflow within a few episodes.
    // Linear (whose SGD would recover): an infinite weight, δ is NaN at once. Built from host
    // data, so these are fresh parameters, not a graph hanging off the old ones.
    // Adam's steps are bounded whatever the gradient: for it, an infinite bias (δ is NaN at once).
    let bias = if cfg.optimizer == OptimizerKind::Adam {
        f32::INFINITY
    } else {
        1e36
    };
    let value = match value {
        AnyValue::Mlp(mut m) => {
            m.layers[1].bias = Some(burn::module::Param::from_data(TensorData::new(vec![bias], [1]), device));
            AnyValue::Mlp(m)
        }
        AnyValue::Fourier(f) => {
            let mut w = vec![0.0f32; f.basis.dim()];
            w[0] = f32::INFINITY;
            AnyValue::Fourier(crate::param::FourierValue::from_w(w, f.basis.clone(), device))
        }
        // Without a value: an infinite θ, π is NaN at once.
        none @ AnyValue::None(_) => {
            let AnyPolicy::Linear(l) = policy else {
                panic!("runs without a value are tested with a linear policy")
            };
            let mut theta = crate::param::host(l.theta.val());
            theta[0] = f32::INFINITY;
            let [n_actions, _] = l.theta.dims();
            let policy = crate::param::LinearPolicy::from_theta(theta, n_actions, l.obs_dim, l.bias, device);
            return (AnyPolicy::Linear(policy), none);
        }
    };
    (policy, value)
}

/// What `pgrad train` records per episode (wall clock aside), as text so that NaN equals NaN.
fn record(stats: &EpisodeStats) -> String {
    format!("{stats:?}")
}

/// The lanes `cfgs` (lane i corrupted if `corrupt == Some(i)`) trained together until each
/// has run its episodes or diverged: each lane's records.
fn lanes(cfgs: &[RunConfig], corrupt: Option<usize>, burn_sgd: bool) -> Vec<Vec<String>> {
    let device = cfgs[0].backend.train_device();
    let (policies, values): (Vec<_>, Vec<_>) = cfgs
        .iter()
        .enumerate()
        .map(|(i, c)| initial(c, c.seed, corrupt == Some(i), &device))
        .unzip();
    let alpha_theta = cfgs.iter().map(|c| c.alpha_theta).collect();
    let alpha_w = cfgs.iter().map(|c| c.alpha_w().unwrap_or(0.0)).collect();
    let mut agent = Agent::new(
        policies,
        values,
        cfgs[0].policy_form(),
        cfgs[0].optimizer,
        alpha_theta,
        alpha_w,
        &device,
    );
    if burn_sgd {
        agent.use_burn_sgd();
    }
    let lanes = cfgs
        .iter()
        .enumerate()
        .map(|(i, c)| Lane::new(i, c.seed, 0, c.env.make(c.max_steps), c.gamma, c.behaviour()))
        .collect();
    let mut out = vec![Vec::new(); cfgs.len()];
    lockstep(
        cfgs[0].learner().as_mut(),
        &mut agent,
        lanes,
        |lane, event, snapshot, position| {
            let Event::Episode(stats) = event else {
                return Next::Continue;
            };
            out[lane.id].push(record(stats));
            let (_, finite) = snapshot.lane(position).expect("parameters copy out");
            if stats.diverged || !finite || Some(lane.episode) == cfgs[lane.id].episodes {
                Next::Leave
            } else {
                Next::Continue
            }
        },
    );
    out
}

fn alone(cfg: &RunConfig, corrupt: bool) -> Vec<String> {
    lanes(std::slice::from_ref(cfg), corrupt.then_some(0), false).remove(0)
}

/// Four lanes of one shape: lane 1 diverges, lane 2 has its own step sizes and γ, lane 3 its
/// own confidence threshold and episode count. Every lane equals its run alone, and the others
/// run to the end.
fn check(cfg: Given) {
    let cfg = cfg.resolve().expect("a valid config");
    for backend in [Backend::Ndarray, Backend::Flex] {
        let base = RunConfig { backend, ..cfg.clone() };
        let cfgs = [
            RunConfig {
                seed: 11,
                ..base.clone()
            },
            RunConfig {
                seed: 12,
                ..base.clone()
            },
            RunConfig {
                seed: 13,
                alpha_theta: base.alpha_theta * 2.0,
                gamma: 0.9,
                ..base.clone()
            }
            .with_alpha_w(base.alpha_w().unwrap_or(0.0) / 2.0),
            RunConfig {
                seed: 14,
                confidence_threshold: Some(0.6),
                episodes: base.episodes.map(|e| e - 3),
                ..base.clone()
            },
        ];
        let (together, apart) = in_pool(|| {
            let together = lanes(&cfgs, Some(1), false);
            let apart: Vec<Vec<String>> = cfgs.iter().enumerate().map(|(i, c)| alone(c, i == 1)).collect();
            (together, apart)
        });
        for (i, c) in cfgs.iter().enumerate() {
            assert_eq!(
                together[i], apart[i],
                "{backend:?} lane {i}: the lane differs from the run alone"
            );
            if i == 1 {
                assert!(
                    together[i].len() < c.episodes.expect("episodic"),
                    "lane {i} must diverge: {:?}",
                    together[i]
                );
            } else {
                assert_eq!(Some(together[i].len()), c.episodes, "lane {i} must run every episode");
            }
        }
        assert_ne!(together[0], together[3], "different seeds must differ");
        let same_seed = RunConfig {
            seed: 11,
            ..cfgs[2].clone()
        };
        assert_ne!(alone(&same_seed, false), together[0], "step sizes and γ must matter");
    }
}

fn config(algo: Algo, param: ParamKind) -> Given {
    Given {
        algo,
        policy: param,
        value: Some(param),
        hidden: Some(crate::param::Hidden::one(32)),
        alpha_theta: 2f64.powi(-8),
        alpha_w: Some(2f64.powi(-8)),
        episodes: Some(12),
        ..crate::config::test_given(ParamKind::Linear, ParamKind::Linear)
    }
}

#[test]
fn lanes_of_actor_critic_mlp_equals_solo_runs() {
    check(config(Algo::ActorCritic, ParamKind::Mlp));
}

#[test]
fn lanes_of_actor_critic_linear_equals_solo_runs() {
    check(Given {
        confidence_threshold: Some(0.9),
        alpha_theta: 0.05,
        alpha_w: Some(0.01),
        ..config(Algo::ActorCritic, ParamKind::Linear)
    });
}

#[test]
fn lanes_of_reinforce_mlp_episode_updates_equal_runs_alone() {
    check(Given {
        update: Some(UpdateMode::Episode),
        truncation: Some(crate::learn::Truncation::Bootstrap),
        max_steps: 40,
        ..config(Algo::Reinforce, ParamKind::Mlp)
    });
}

#[test]
fn lanes_of_reinforce_linear_step_updates_equal_runs_alone() {
    check(Given {
        alpha_theta: 0.05,
        alpha_w: Some(0.01),
        ..config(Algo::Reinforce, ParamKind::Linear)
    });
}

/// Adam keeps its moments and step count per lane: lanes whose episodes end early wait for the
/// longest (per-step REINFORCE) without moving, and each equals its run alone.
#[test]
fn lanes_of_reinforce_linear_step_updates_with_adam_equal_runs_alone() {
    check(Given {
        optimizer: OptimizerKind::Adam,
        alpha_theta: 2f64.powi(-7),
        alpha_w: Some(2f64.powi(-6)),
        ..config(Algo::Reinforce, ParamKind::Linear)
    });
}

#[test]
fn lanes_of_actor_critic_mlp_with_adam_equal_runs_alone() {
    check(Given {
        optimizer: OptimizerKind::Adam,
        alpha_theta: 2f64.powi(-10),
        alpha_w: Some(2f64.powi(-9)),
        ..config(Algo::ActorCritic, ParamKind::Mlp)
    });
}

/// Actor-critic with eligibility traces: each lane's traces live with its episode, and its
/// update is its own direction (linear with SGD, networks with SGD and with Adam).
#[test]
fn lanes_of_actor_critic_with_traces_equal_runs_alone() {
    let traced = |cfg: Given| Given {
        lambda_theta: Some(0.5),
        lambda_w: Some(0.9),
        ..cfg
    };
    check(traced(Given {
        alpha_theta: 0.05,
        alpha_w: Some(0.01),
        ..config(Algo::ActorCritic, ParamKind::Linear)
    }));
    check(traced(config(Algo::ActorCritic, ParamKind::Mlp)));
    check(traced(Given {
        optimizer: OptimizerKind::Adam,
        alpha_theta: 2f64.powi(-10),
        alpha_w: Some(2f64.powi(-9)),
        ..config(Algo::ActorCritic, ParamKind::Mlp)
    }));
}

/// REINFORCE without baseline (no value module) in lanes, per step and per episode.
#[test]
fn lanes_of_reinforce_without_baseline_equal_runs_alone() {
    for update in [UpdateMode::Step, UpdateMode::Episode] {
        check(Given {
            value: None,
            alpha_w: None,
            alpha_theta: 0.05,
            update: Some(update),
            ..config(Algo::Reinforce, ParamKind::Linear)
        });
    }
}

#[test]
fn lanes_of_reinforce_on_flex_equals_solo_runs_past_256_steps() {
    // Acrobot's early episodes run to the 500-step cap: batches pad to 500 rows, and so must the
    // solo run, or flex's kernel for [rows, 128]·[128, 1] differs between the two.
    let cfg = Given {
        env: EnvKind::Acrobot,
        max_steps: 500,
        update: Some(UpdateMode::Episode),
        episodes: Some(3),
        backend: Backend::Flex,
        ..config(Algo::Reinforce, ParamKind::Mlp)
    }
    .resolve()
    .expect("valid");
    assert_eq!(cfg.reinforce().expect("REINFORCE").pad_to, Some(500));
    let cfgs: Vec<RunConfig> = [1u64, 2, 3]
        .iter()
        .map(|&seed| RunConfig { seed, ..cfg.clone() })
        .collect();
    let together = lanes(&cfgs, None, false);
    for (i, c) in cfgs.iter().enumerate() {
        assert_eq!(together[i], alone(c, false), "seed {}", c.seed);
    }
    assert!(
        together.iter().flatten().any(|r| r.contains("length: 500")),
        "an episode must pass 256 steps"
    );
}

/// Every parameter's bits, policy then value, of a run alone.
fn param_bits(agent: &Agent) -> Vec<u32> {
    struct Bits(Vec<u32>);
    impl burn::module::ModuleVisitor for Bits {
        fn visit_float<const D: usize>(&mut self, p: &burn::module::Param<burn::prelude::Tensor<D>>) {
            self.0.extend(p.val().into_data().iter::<f32>().map(f32::to_bits));
        }
    }
    let mut b = Bits(Vec::new());
    let (policy, value) = agent.modules().expect("a run alone");
    policy.visit(&mut b);
    value.visit(&mut b);
    b.0
}

#[test]
fn direct_sgd_is_bit_identical_to_burns_sgd() {
    let cfg = crate::config::test_given(ParamKind::Mlp, ParamKind::Mlp);
    let spec = cfg.clone().resolve().expect("valid").model_spec();
    for backend in [Backend::Ndarray, Backend::Flex] {
        for (algo, update) in [
            (Algo::ActorCritic, UpdateMode::Step),
            (Algo::Reinforce, UpdateMode::Episode),
        ] {
            let cfg = Given {
                algo,
                update: Some(update),
                backend,
                ..cfg.clone()
            }
            .resolve()
            .expect("valid");
            let mut bits = Vec::new();
            for burn_sgd in [false, true] {
                let dev = backend.train_device();
                let mut rng = rng::stream(1, Stream::Init, 0);
                let (p, v) = (spec.policy(Some(&mut rng), &dev), spec.value(Some(&mut rng), &dev));
                let mut agent = Agent::one(p, v, cfg.policy_form(), OptimizerKind::Sgd, 0.01, 0.02, &dev);
                if burn_sgd {
                    agent.use_burn_sgd();
                }
                let mut lane = Lane::new(0, 1, 0, cfg.env.make(200), cfg.gamma, cfg.behaviour());
                let mut learner = cfg.learner();
                for e in 0..3 {
                    lane = lane.with_rng(rng::stream(1, Stream::Episode, e));
                    crate::learn::lanes::episode(learner.as_mut(), &mut agent, &mut lane);
                }
                bits.push(param_bits(&agent));
            }
            assert!(!bits[0].is_empty());
            assert_eq!(bits[0], bits[1], "{backend:?} {algo:?}");
        }
    }
}

/// The study's Fourier basis on CartPole: M features per observation entry starting with the
/// constant, and the velocities (bounds at float32's maximum) leave every feature unchanged.
#[test]
fn the_studys_fourier_features_are_constant_in_cartpoles_velocities() {
    let cfg = Given {
        fourier_order: Some(5),
        study: crate::config::Study {
            study_fourier: true,
            ..Default::default()
        },
        ..crate::config::test_given(ParamKind::Linear, ParamKind::Linear)
    }
    .resolve()
    .expect("valid");
    let crate::param::ValueSpec::Fourier(basis) = cfg.model_spec().value else {
        panic!("a linear value");
    };
    assert_eq!(basis.dim(), 5 * 4);
    let features = |obs: [f32; 4]| {
        let mut out = Vec::new();
        basis.features(&obs, &mut out);
        out
    };
    let a = features([0.3, -1.7, 0.05, 2.4]);
    assert_eq!(a.len(), 20);
    assert_eq!(a, features([0.3, 0.9, 0.05, -0.6]), "the velocities must not matter");
    assert_ne!(a, features([-0.3, -1.7, 0.05, 2.4]), "the position must");
    for block in a.chunks(5) {
        assert_eq!(block[0], 1.0, "frequency 0 first");
    }
    // x̃ = (0.3 + 4.8) / 9.6 in f32, then cos(m π x̃) for m = 1: the study's bounds, not pgrad's.
    let z = ((0.3f32 + 4.8) / 9.6) as f64;
    assert_eq!(a[1], (std::f64::consts::PI * z).cos() as f32);
    // The velocity blocks are those of x̃ = 0: all ones.
    assert!(a[5..10].iter().chain(&a[15..20]).all(|&f| f == 1.0));
}

/// Gaussian policies over a real action (Pendulum) in lanes: REINFORCE per step and per
/// episode, one-step and traced actor-critic, linear and networks. Each lane draws its actions
/// from its own stream (two uniforms a step), so each equals its run alone.
#[test]
fn lanes_with_a_gaussian_policy_equal_runs_alone() {
    let gaussian = |cfg: Given| Given {
        env: EnvKind::Pendulum,
        distribution: crate::param::Distribution::Gaussian,
        max_steps: 30,
        gamma: 0.95,
        policy_features: Some(crate::config::PolicyFeatures::ObsBias),
        ..cfg
    };
    // Pendulum's rewards are all negative, so until v̂ has learned every δ says "less likely":
    // σ widens, and a step much larger than these widens it to overflow within a few episodes.
    let small = |cfg: Given| Given {
        alpha_theta: 1e-6,
        alpha_w: Some(1e-4),
        ..cfg
    };
    for update in [UpdateMode::Step, UpdateMode::Episode] {
        check(gaussian(small(Given {
            update: Some(update),
            ..config(Algo::Reinforce, ParamKind::Linear)
        })));
    }
    check(gaussian(small(config(Algo::ActorCritic, ParamKind::Linear))));
    check(gaussian(small(Given {
        lambda_theta: Some(0.8),
        lambda_w: Some(0.8),
        ..config(Algo::ActorCritic, ParamKind::Linear)
    })));
    check(gaussian(small(config(Algo::ActorCritic, ParamKind::Mlp))));
}
