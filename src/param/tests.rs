//! Autodiff gradients against their analytic forms and against finite differences.

use super::*;
use crate::backend::Backend;
use burn::tensor::activation::log_softmax;
use rand::SeedableRng;

fn dev() -> Device {
    Backend::Ndarray.train_device()
}

fn softmax_f64(h: &[f64]) -> Vec<f64> {
    let m = h.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let e: Vec<f64> = h.iter().map(|x| (x - m).exp()).collect();
    let z: f64 = e.iter().sum();
    e.iter().map(|x| x / z).collect()
}

#[test]
fn linear_softmax_grad_log_pi_is_phi_minus_expected_phi() {
    let (na, d) = (3, 3);
    let theta = vec![0.3f32, -0.2, 0.5, 0.1, -0.4, 0.2, 0.0, 0.7, -0.1];
    let s = [0.5f32, -1.0, 2.0];
    let h: Vec<f64> = (0..na)
        .map(|b| (0..d).map(|j| theta[b * d + j] as f64 * s[j] as f64).sum())
        .collect();
    let pi = softmax_f64(&h);
    for a in 0..na {
        let pol = LinearPolicy::from_theta(theta.clone(), na, d, false, &dev());
        let log_pi_a = log_softmax(pol.outputs(rows_tensor(&s, 1, d, &dev())), 1)
            .slice([0..1, a..a + 1])
            .sum();
        let grads = log_pi_a.backward();
        let g = host(pol.theta.grad(&grads).expect("θ has a gradient"));
        for b in 0..na {
            for j in 0..d {
                // φ(s,a) − Σ_b π(b|s) φ(s,b), entry (b, j) of the one-hot block layout
                let expected = ((a == b) as u8 as f64 - pi[b]) * s[j] as f64;
                let got = g[b * d + j] as f64;
                assert!((got - expected).abs() < 1e-6, "a={a} b={b} j={j}: {got} vs {expected}");
            }
        }
    }
}

#[test]
fn linear_policy_bias_feature_is_a_leading_one() {
    let pol = LinearPolicy::zeros(2, 2, true, &dev());
    let mut phi = Vec::new();
    pol.features(&[0.25, -4.0], &mut phi);
    assert_eq!(phi, vec![1.0, 0.25, -4.0]);
    assert_eq!(pol.feature_dim(), 3);
}

/// `--policy-features fourier`: x(s) is the basis's φ(s), the same vector the value reads, θ is
/// [n_actions, dim], and a host copy acts from the same features; the basis survives a spec round trip.
#[test]
fn linear_policy_on_fourier_features_reads_the_basis() {
    let basis = FourierBasis::uncoupled(3, vec![-1.0, -1.0], vec![1.0, 1.0]);
    let pol = LinearPolicy::over(None, 3, 2, false, Some(basis.clone()), &dev());
    let (mut phi, mut want) = (Vec::new(), Vec::new());
    pol.features(&[0.5, -0.25], &mut phi);
    basis.features(&[0.5, -0.25], &mut want);
    assert_eq!(phi, want);
    assert_eq!(pol.feature_dim(), basis.dim());
    assert_eq!(pol.theta.dims(), [3, basis.dim()]);
    let host = pol.to_host();
    assert_eq!(host.probs(&phi), vec![1.0 / 3.0; 3]);
    let back = host.to_module(&dev());
    let mut again = Vec::new();
    back.features(&[0.5, -0.25], &mut again);
    assert_eq!(again, want, "a checkpoint's policy keeps its basis");
    let spec = PolicySpec::Linear {
        bias: false,
        theta0: None,
        basis: Some(basis),
    };
    let json = serde_json::to_string(&spec).expect("json");
    assert_eq!(serde_json::from_str::<PolicySpec>(&json).expect("reads"), spec);
}

fn cartpole_like_basis(order: usize) -> FourierBasis {
    FourierBasis::uncoupled(order, vec![-2.4, -3.0, -0.2, -3.5], vec![2.4, 3.0, 0.2, 3.5])
}

#[test]
fn fourier_features_are_cosines_of_min_max_scaled_inputs() {
    let basis = cartpole_like_basis(3);
    let mut phi = Vec::new();
    // x̃ = (0.5, 1.0 (clamped from 9), 0.0, 0.75)
    basis.features(&[0.0, 9.0, -0.2, 1.75], &mut phi);
    assert_eq!(phi.len(), 1 + 3 * 4);
    let pi = std::f64::consts::PI;
    let mut expected = vec![1.0f64];
    for z in [0.5, 1.0, 0.0, 0.75] {
        for k in 1..=3 {
            expected.push((k as f64 * pi * z).cos());
        }
    }
    for (g, e) in phi.iter().zip(&expected) {
        assert!((*g as f64 - e).abs() < 1e-6, "{phi:?} vs {expected:?}");
    }
}

#[test]
fn fourier_features_of_a_mid_range_observation_are_not_constant() {
    // The study's printed scaling (x − min)/(min − max) plus the clamp maps every input to 0 and
    // every feature to 1: a constant baseline. The correct scaling must not.
    let basis = cartpole_like_basis(15);
    let mut phi = Vec::new();
    basis.features(&[0.3, -0.5, 0.05, 0.8], &mut phi);
    assert!(
        phi.iter().any(|&f| (f - 1.0).abs() > 0.1),
        "features collapsed to a constant: {phi:?}"
    );
    let slip: Vec<f64> = [0.3f64, -0.5, 0.05, 0.8]
        .iter()
        .zip(basis.lower.iter().zip(&basis.upper))
        .map(|(x, (lo, hi))| ((x - *lo as f64) / (*lo as f64 - *hi as f64)).clamp(0.0, 1.0))
        .collect();
    assert!(
        slip.iter().all(|&z| z == 0.0),
        "the slip really does collapse: {slip:?}"
    );
}

#[test]
fn fourier_value_gradient_is_phi() {
    let basis = cartpole_like_basis(5);
    let w: Vec<f32> = (0..basis.dim()).map(|i| (i as f32 * 0.37).sin()).collect();
    let v = FourierValue::from_w(w.clone(), basis.clone(), &dev());
    let obs = [0.4f32, -1.2, 0.1, 2.0];
    let mut phi = Vec::new();
    v.features(&obs, &mut phi);
    let out = v.value(rows_tensor(&phi, 1, phi.len(), &dev()));
    let expected_v: f64 = w.iter().zip(&phi).map(|(a, b)| *a as f64 * *b as f64).sum();
    assert!((host(out.clone())[0] as f64 - expected_v).abs() < 1e-5);
    let grads = out.sum().backward();
    let g = host(v.w.grad(&grads).expect("w has a gradient"));
    assert_eq!(g, phi);
}

/// ln π(a|s) or v̂(s) of a one-hidden-layer ReLU net, in f64 on the host.
fn mlp_f64(p: &[Vec<f64>; 4], d_in: usize, h: usize, d_out: usize, s: &[f64]) -> Vec<f64> {
    let (w1, b1, w2, b2) = (&p[0], &p[1], &p[2], &p[3]);
    let hidden: Vec<f64> = (0..h)
        .map(|k| (b1[k] + (0..d_in).map(|i| s[i] * w1[i * h + k]).sum::<f64>()).max(0.0))
        .collect();
    (0..d_out)
        .map(|o| b2[o] + (0..h).map(|k| hidden[k] * w2[k * d_out + o]).sum::<f64>())
        .collect()
}

fn linear_params(l: &burn::nn::Linear) -> [Vec<f64>; 2] {
    let f = |t: Tensor<1>| t.into_data().iter::<f32>().map(|x| x as f64).collect::<Vec<_>>();
    let w = host(l.weight.val()).into_iter().map(|x| x as f64).collect();
    let b = f(l.bias.as_ref().expect("bias").val());
    [w, b]
}

/// Burn's gradients of a two-layer net's weight, bias, weight, bias, on the host.
fn two_layer_grads(l1: &burn::nn::Linear, l2: &burn::nn::Linear, grads: &burn::tensor::Gradients) -> [Vec<f32>; 4] {
    let bias = |l: &burn::nn::Linear| -> Vec<f32> {
        l.bias
            .as_ref()
            .expect("bias")
            .grad(grads)
            .expect("grad")
            .into_data()
            .iter::<f32>()
            .collect()
    };
    [
        host(l1.weight.grad(grads).expect("grad")),
        bias(l1),
        host(l2.weight.grad(grads).expect("grad")),
        bias(l2),
    ]
}

/// Central differences of `f` in every coordinate of `params[which]`, against Burn's gradient.
fn check_fd(params: &[Vec<f64>; 4], burn_grads: &[Vec<f32>; 4], f: impl Fn(&[Vec<f64>; 4]) -> f64) {
    let eps = 1e-6;
    for which in 0..4 {
        for i in 0..params[which].len() {
            let mut plus = params.clone();
            plus[which][i] += eps;
            let mut minus = params.clone();
            minus[which][i] -= eps;
            let fd = (f(&plus) - f(&minus)) / (2.0 * eps);
            let g = burn_grads[which][i] as f64;
            assert!(
                (g - fd).abs() <= 1e-4 * fd.abs().max(1.0),
                "tensor {which} index {i}: autodiff {g} vs finite difference {fd}"
            );
        }
    }
}

#[test]
fn mlp_policy_autodiff_agrees_with_finite_differences() {
    let (d_in, h, na) = (4, 16, 2);
    let mut rng = rand::rngs::StdRng::seed_from_u64(3);
    let pol = PolicyMlp::new(d_in, h, na, Init::Xavier, Some(&mut rng), &dev());
    let s = [0.03f32, -0.4, 0.1, 0.7];
    let [w1, b1] = linear_params(&pol.l1);
    let [w2, b2] = linear_params(&pol.l2);
    // Non-zero biases so that their gradients are tested away from the initial point too.
    let b1: Vec<f64> = b1.iter().enumerate().map(|(i, _)| 0.05 * (i as f64).cos()).collect();
    let pol = PolicyMlp {
        l1: burn::nn::Linear {
            weight: pol.l1.weight.clone(),
            bias: Some(burn::module::Param::from_data(
                TensorData::new(b1.iter().map(|&x| x as f32).collect::<Vec<_>>(), [h]),
                &dev(),
            )),
        },
        ..pol
    };
    let params = [w1, b1, w2, b2];
    for a in 0..na {
        let lp = log_softmax(pol.outputs(rows_tensor(&s, 1, d_in, &dev())), 1)
            .slice([0..1, a..a + 1])
            .sum();
        let grads = lp.backward();
        let g = two_layer_grads(&pol.l1, &pol.l2, &grads);
        let s64: Vec<f64> = s.iter().map(|&x| x as f64).collect();
        check_fd(&params, &g, |p| {
            let logits = mlp_f64(p, d_in, h, na, &s64);
            softmax_f64(&logits)[a].ln()
        });
    }
}

#[test]
fn mlp_value_autodiff_agrees_with_finite_differences() {
    let (d_in, h) = (6, 12);
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let v = ValueMlp::new(d_in, h, Init::Xavier, Some(&mut rng), &dev());
    let s = [0.9f32, 0.1, -0.3, 0.95, 2.0, -5.0];
    let [w1, b1] = linear_params(&v.l1);
    let [w2, b2] = linear_params(&v.l2);
    let out = v.value(rows_tensor(&s, 1, d_in, &dev())).sum();
    let grads = out.backward();
    let g = two_layer_grads(&v.l1, &v.l2, &grads);
    let s64: Vec<f64> = s.iter().map(|&x| x as f64).collect();
    check_fd(&[w1, b1, w2, b2], &g, |p| mlp_f64(p, d_in, h, 1, &s64)[0]);
}

/// The study's REINFORCE networks: weights and biases U(±1/√fan_in), reproducible by seed.
#[test]
fn torch_init_draws_weights_and_biases_within_one_over_root_fan_in() {
    let make = |seed| {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        PolicyMlp::new(4, 128, 2, Init::Torch, Some(&mut rng), &dev())
    };
    let (a, b) = (make(1), make(1));
    let all = |m: &PolicyMlp| {
        let bias = |l: &burn::nn::Linear| host(l.bias.as_ref().expect("bias").val());
        [
            host(m.l1.weight.val()),
            bias(&m.l1),
            host(m.l2.weight.val()),
            bias(&m.l2),
        ]
    };
    assert_eq!(all(&a), all(&b));
    for (values, fan_in) in all(&a).iter().zip([4.0f32, 4.0, 128.0, 128.0]) {
        let bound = 1.0 / fan_in.sqrt();
        assert!(values.iter().all(|x| x.abs() <= bound));
        assert!(values.iter().fold(0.0f32, |m, x| m.max(x.abs())) > 0.5 * bound);
    }
    // Unlike Xavier's, the biases are not zero.
    assert!(all(&a)[1].iter().all(|&x| x != 0.0));
}

#[test]
fn mlp_init_is_xavier_uniform_with_zero_biases_and_reproducible() {
    let make = |seed| {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        PolicyMlp::new(4, 128, 2, Init::Xavier, Some(&mut rng), &dev())
    };
    let (a, b, c) = (make(1), make(1), make(2));
    let wa = host(a.l1.weight.val());
    assert_eq!(wa, host(b.l1.weight.val()));
    assert_ne!(wa, host(c.l1.weight.val()));
    let bound = (6.0f32 / (4.0 + 128.0)).sqrt();
    assert!(wa.iter().all(|w| w.abs() <= bound));
    // A uniform draw fills the interval: the largest |w| is close to the bound.
    assert!(wa.iter().fold(0.0f32, |m, w| m.max(w.abs())) > 0.95 * bound);
    let bound2 = (6.0f32 / (128.0 + 2.0)).sqrt();
    assert!(host(a.l2.weight.val()).iter().all(|w| w.abs() <= bound2));
    let bias: Vec<f32> =
        a.l1.bias
            .as_ref()
            .expect("bias")
            .val()
            .into_data()
            .iter::<f32>()
            .collect();
    assert!(bias.iter().all(|&x| x == 0.0));
}

#[test]
fn coupled_basis_is_every_integer_vector_scaled_for_alpha_over_norm() {
    let basis = FourierBasis {
        order: 2,
        lower: vec![0.0, 0.0],
        upper: vec![1.0, 1.0],
        coupling: FourierKind::Coupled,
        angle_pairs: vec![],
        from_zero: false,
    };
    assert_eq!(basis.dim(), 9);
    let mut phi = Vec::new();
    basis.features(&[0.3f32, 0.8], &mut phi);
    assert_eq!(phi.len(), 9);
    let pi = std::f64::consts::PI;
    let mut k = 0;
    for c0 in 0..=2 {
        for c1 in 0..=2 {
            let norm = ((c0 * c0 + c1 * c1) as f64).sqrt();
            let scale = if norm == 0.0 { 1.0 } else { 1.0 / norm.sqrt() };
            let expected = (pi * (c0 as f64 * 0.3f32 as f64 + c1 as f64 * 0.8f32 as f64)).cos() * scale;
            assert!(
                (phi[k] as f64 - expected).abs() < 1e-6,
                "c=({c0},{c1}): {} vs {expected}",
                phi[k]
            );
            k += 1;
        }
    }
}

#[test]
fn coupled_features_give_sgd_the_per_feature_step_alpha_over_norm() {
    // An SGD step w' += α δ φ'(s) with φ'_c = φ_c/√‖c‖ changes v̂(s') by α δ Σ_c φ_c(s) φ_c(s') / ‖c‖
    // (‖c‖ read as 1 for c = 0): the per-feature step size α/‖c‖ on the unscaled basis.
    let basis = FourierBasis {
        order: 1,
        lower: vec![-1.0, -1.0],
        upper: vec![1.0, 1.0],
        coupling: FourierKind::Coupled,
        angle_pairs: vec![],
        from_zero: false,
    };
    let (s, s2) = ([0.2f32, -0.4], [0.5f32, 0.1]);
    let pi = std::f64::consts::PI;
    let raw = |x: &[f32; 2]| -> Vec<f64> {
        let z: Vec<f64> = x.iter().map(|&v| (v as f64 + 1.0) / 2.0).collect();
        vec![1.0, (pi * z[1]).cos(), (pi * z[0]).cos(), (pi * (z[0] + z[1])).cos()]
    };
    let norms = [1.0f64, 1.0, 1.0, 2f64.sqrt()];
    let (alpha, delta) = (0.1, 2.0);
    let expected: f64 = (0..4)
        .map(|c| alpha * delta * raw(&s)[c] * raw(&s2)[c] / norms[c])
        .sum();
    let (mut p, mut p2) = (Vec::new(), Vec::new());
    basis.features(&s, &mut p);
    basis.features(&s2, &mut p2);
    let got: f64 = p
        .iter()
        .zip(&p2)
        .map(|(a, b)| alpha * delta * *a as f64 * *b as f64)
        .sum();
    assert!((got - expected).abs() < 1e-6, "{got} vs {expected}");
}

#[test]
fn angle_pairs_turn_cos_sin_observations_into_angles() {
    let basis = FourierBasis {
        order: 1,
        lower: vec![-3.2, -3.2, -10.0],
        upper: vec![3.2, 3.2, 10.0],
        coupling: FourierKind::Uncoupled,
        angle_pairs: vec![[0, 1], [2, 3]],
        from_zero: false,
    };
    let (a, b) = (2.5f64, -1.0f64);
    let obs = [a.cos() as f32, a.sin() as f32, b.cos() as f32, b.sin() as f32, 4.0];
    let z = basis.scale(&obs);
    assert_eq!(z.len(), 3);
    assert!((z[0] - (a + 3.2) / 6.4).abs() < 1e-6, "{z:?}");
    assert!((z[1] - (b + 3.2) / 6.4).abs() < 1e-6, "{z:?}");
    assert!((z[2] - 0.7).abs() < 1e-9, "{z:?}");
}

/// The host copy acts with the module's own function (not its bits): logits within 1e-6, on
/// both backends, for the MLP (non-zero biases, ReLU units on both sides of 0) and the linear policy.
#[test]
fn host_policy_computes_the_modules_logits() {
    for backend in [Backend::Ndarray, Backend::Flex] {
        let dev = backend.train_device();
        let mut rng = rand::rngs::StdRng::seed_from_u64(5);
        let mlp = PolicyMlp::new(4, 128, 2, Init::Xavier, Some(&mut rng), &dev);
        let mlp = PolicyMlp {
            l1: burn::nn::Linear {
                weight: mlp.l1.weight.clone(),
                bias: Some(burn::module::Param::from_data(
                    TensorData::new((0..128).map(|i| 0.1 * (i as f32).sin()).collect::<Vec<_>>(), [128]),
                    &dev,
                )),
            },
            ..mlp
        };
        let linear = LinearPolicy::from_theta(
            vec![0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.0, 0.7, -0.1, 0.9],
            2,
            4,
            true,
            &dev,
        );
        let policies = [AnyPolicy::Mlp(mlp), AnyPolicy::Linear(linear)];
        for pol in &policies {
            let on_host = pol.to_host();
            for s in [[0.03f32, -0.4, 0.1, 0.7], [1.5, 2.0, -0.2, -3.0], [0.0; 4]] {
                let mut phi = Vec::new();
                pol.features(&s, &mut phi);
                let burn = host(pol.outputs(rows_tensor(&phi, 1, phi.len(), &dev)));
                let ours = on_host.outputs(&phi);
                assert_eq!(ours.len(), burn.len());
                for (a, b) in ours.iter().zip(&burn) {
                    assert!((a - b).abs() <= 1e-6 * b.abs().max(1.0), "{backend:?}: {a} vs {b}");
                }
                let p = on_host.probs(&phi);
                assert!((p.iter().sum::<f32>() - 1.0).abs() < 1e-6);
            }
        }
        assert!(policies.iter().all(|p| p.to_host().is_finite()));
    }
}
