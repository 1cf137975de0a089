//! The moment optimisers' steps against their formulas, on numbers, and the clipping of the
//! global gradient norm.

use super::{Grads, LaneAdam, LaneRates, Rule};
use crate::backend::Backend;
use crate::kernels::lane_step::LaneStep;
use crate::kernels::width::Width;
use crate::param::{host, FourierBasis, FourierValue};
use burn::prelude::*;

const W0: [f32; 3] = [0.5, -1.0, 2.0];

fn value(device: &Device) -> FourierValue {
    FourierValue::from_w(W0.to_vec(), FourierBasis::uncoupled(2, vec![-1.0], vec![1.0]), device)
}

/// Gradients whose value for w is exactly `g`: those of Σ g ⊙ w.
fn grads_of(module: &FourierValue, g: &[f32], device: &Device) -> burn::tensor::Gradients {
    let c = Tensor::<2>::from_data(TensorData::new(g.to_vec(), [g.len(), 1]), device);
    (module.w.val() * c).sum().backward()
}

/// Two RMSprop steps (α 0.99, ε 1e-5 outside the root) as PyTorch's formula gives them, in f64:
/// v ← α v + (1 − α) g², θ ← θ − lr g / (√v + ε).
#[test]
fn rmsprop_steps_as_pytorchs_formula() {
    let device = Backend::Ndarray.train_device();
    let rule = Rule::Rmsprop {
        alpha: 0.99,
        epsilon: 1e-5,
    };
    let mut opt = LaneAdam::with_rule(1, rule);
    let lr = 7e-4;
    let gs = [[0.3f32, -2.0, 0.0], [-0.1, 1.0, 4.0]];
    let mut module = value(&device);
    let (mut theta, mut v) = (W0.map(|x| x as f64).to_vec(), vec![0.0f64; 3]);
    for g in gs {
        let mut grads = grads_of(&module, &g, &device);
        module = opt.step(module, Grads::Tensors(&mut grads), &LaneRates(vec![lr]), &[true], None);
        opt.advance(&[true]);
        for j in 0..3 {
            let gj = g[j] as f64;
            v[j] = 0.99 * v[j] + 0.01 * gj * gj;
            theta[j] -= lr * gj / (v[j].sqrt() + 1e-5);
        }
        let got = host(module.w.val());
        for j in 0..3 {
            assert!(
                (got[j] as f64 - theta[j]).abs() < 1e-6,
                "w[{j}] = {} ≠ {}",
                got[j],
                theta[j]
            );
        }
    }
}

/// A gradient scale (the clipping factor) multiplies the gradient before the moments see it.
#[test]
fn a_scaled_gradient_steps_as_that_gradient() {
    let device = Backend::Ndarray.train_device();
    for rule in [
        Rule::Adam { epsilon: 1e-5 },
        Rule::Rmsprop {
            alpha: 0.99,
            epsilon: 1e-5,
        },
    ] {
        let g = [0.4f32, -0.8, 1.6];
        let half = g.map(|x| x * 0.5);
        let (mut a, mut b) = (LaneAdam::with_rule(1, rule), LaneAdam::with_rule(1, rule));
        let scaled = {
            let m = value(&device);
            let mut grads = grads_of(&m, &g, &device);
            a.step(
                m,
                Grads::Tensors(&mut grads),
                &LaneRates(vec![0.01]),
                &[true],
                Some(&[0.5]),
            )
        };
        let direct = {
            let m = value(&device);
            let mut grads = grads_of(&m, &half, &device);
            b.step(m, Grads::Tensors(&mut grads), &LaneRates(vec![0.01]), &[true], None)
        };
        assert_eq!(host(scaled.w.val()), host(direct.w.val()), "{rule:?}");
        assert_ne!(host(scaled.w.val()), W0.to_vec());
    }
}

/// PyTorch's factor: max / (‖g‖ + 1e-6), at most 1.
#[test]
fn the_clip_factor() {
    use crate::learn::agent::clip_factor;
    assert_eq!(clip_factor(0.25, 0.5), 1.0);
    assert_eq!(clip_factor(2.0, 0.5), (0.5 / (2.0 + 1e-6)) as f32);
    assert_eq!(clip_factor(0.0, 0.5), 1.0);
}

/// An agent with clipping: each lane's norm over policy and value together is reported, and its
/// SGD step is the unclipped gradient times the factor (checked against a twin that only takes
/// the gradient).
#[test]
fn clipping_scales_the_step_by_the_global_norm() {
    use crate::env::Action;
    use crate::learn::{Agent, OptimizerKind, PolicyForm};
    use crate::param::{AnyPolicy, AnyValue, LinearPolicy};
    let device = Backend::Ndarray.train_device();
    let make = |max: Option<f64>| {
        let policy = LinearPolicy::from_theta(vec![0.4, -0.3, -0.2, 0.5], 2, 2, false, &device);
        Agent::one(
            AnyPolicy::Linear(policy),
            AnyValue::Fourier(value(&device)),
            PolicyForm::SOFTMAX,
            OptimizerKind::Sgd,
            0.1,
            0.1,
            &device,
        )
        .with_rollout_optimizer(OptimizerKind::Sgd, 1e-5, max)
    };
    let obs = [0.6f32, -0.9];
    let update = |agent: &mut Agent, step: bool| {
        let mut policy_phi = Vec::new();
        agent.policy_features(&obs, &mut policy_phi);
        let mut value_phi = Vec::new();
        agent.value_features(&obs[..1], &mut value_phi);
        let outputs = agent.policy_outputs(&policy_phi, 1);
        let v = agent.values(&value_phi, 1).0;
        let (c_theta, c_w) = ([3.0f32], [5.0f32]);
        if step {
            agent.ascend(outputs, &[Action::Discrete(1)], &c_theta, Some((v, &c_w[..])), &[true]);
            None
        } else {
            Some(agent.gradient(outputs, &[Action::Discrete(1)], &c_theta, None, Some((v, &c_w[..]))))
        }
    };
    let mut twin = make(None);
    let e = update(&mut twin, false).expect("a gradient").remove(0);
    let flat: Vec<f64> = e.theta.0.iter().chain(&e.w.0).flatten().map(|&x| x as f64).collect();
    let norm = flat.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(norm > 1.0, "the test needs a gradient to clip: {norm}");
    let mut clipped = make(Some(0.5));
    update(&mut clipped, true);
    assert!((clipped.grad_norms()[0] - norm).abs() < 1e-6 * norm);
    let factor = 0.5 / (norm + 1e-6);
    let Some((AnyPolicy::Linear(p), AnyValue::Fourier(v))) = clipped.modules() else {
        panic!("a linear agent alone");
    };
    let moved: Vec<f64> = host(p.theta.val())
        .into_iter()
        .zip([0.4f32, -0.3, -0.2, 0.5])
        .chain(host(v.w.val()).into_iter().zip(W0))
        .map(|(new, old)| (new - old) as f64)
        .collect();
    let step_norm = moved.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(
        (step_norm - 0.1 * 0.5).abs() < 1e-5,
        "the clipped step is lr·max: {step_norm}"
    );
    for (m, g) in moved.iter().zip(&flat) {
        assert!((m - 0.1 * factor * g).abs() < 1e-6, "{m} vs {}", 0.1 * factor * g);
    }
}

/// A lane's step by every code path the CPU has (AVX2 and AVX-512 where it has them, whole
/// vectors and a tail) gives each element the bits of that element stepped alone, for Adam's
/// first and later steps and RMSprop, with and without a clip factor.
#[test]
fn a_lane_step_is_each_element_stepped_alone() {
    use rand::{RngExt, SeedableRng};
    let mut rng = rand::rngs::StdRng::seed_from_u64(11);
    let n = 1003; // whole vectors of 16, 8 and 4, and a tail
    let mut draw = |scale: f32| -> Vec<f32> {
        (0..n)
            .map(|i| {
                if i % 17 == 0 {
                    0.0
                } else {
                    scale * (rng.random::<f32>() * 2.0 - 1.0)
                }
            })
            .collect()
    };
    let (theta, m, g) = (draw(1.0), draw(0.1), draw(3.0));
    let v: Vec<f32> = draw(0.01).iter().map(|x| x * x).collect();
    let steps = [
        LaneStep::Adam {
            factor: 0.3162,
            eps: 3.16e-10,
            rate: 1e-3,
            first: true,
        },
        LaneStep::Adam {
            factor: 1.0541,
            eps: 1e-8,
            rate: 3e-4,
            first: false,
        },
        LaneStep::Rmsprop {
            alpha: 0.99,
            epsilon: 1e-5,
            rate: 7e-4,
        },
    ];
    let widths = Width::paths();
    for (step, width) in steps.iter().flat_map(|&s| widths.iter().map(move |&w| (s, w))) {
        for scale in [None, Some(0.37f32)] {
            let (mut t1, mut m1, mut v1) = (theta.clone(), m.clone(), v.clone());
            step.apply_in(width, &mut t1, &mut m1, &mut v1, &g, scale);
            for i in 0..n {
                let (mut t0, mut m0, mut v0) = ([theta[i]], [m[i]], [v[i]]);
                step.apply_plain(&mut t0, &mut m0, &mut v0, &g[i..=i], scale);
                let bits = |x: [f32; 1]| x[0].to_bits();
                let want = (bits(t0), bits(m0), bits(v0));
                assert_eq!(
                    (t1[i].to_bits(), m1[i].to_bits(), v1[i].to_bits()),
                    want,
                    "{step:?} {width:?} {scale:?} at {i}"
                );
            }
            assert_ne!(t1, theta, "{step:?} {width:?} moved nothing");
        }
    }
}
