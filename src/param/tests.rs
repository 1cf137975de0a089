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

/// The shapes the network tests run on: the study's one hidden ReLU layer, and two hidden layers
/// with each activation (SB3's 64×64 tanh networks, smaller).
fn network_shapes() -> [MlpSpec; 3] {
    let deep = |activation| MlpSpec {
        hidden: Hidden(vec![8, 6]),
        init: Init::Xavier,
        activation,
    };
    [
        MlpSpec::one_layer(16, Init::Xavier),
        deep(Activation::Tanh),
        deep(Activation::Relu),
    ]
}

/// A network of `spec` drawn from `seed`, with non-zero biases so that their gradients are
/// tested away from the initial point and ReLU units sit on both sides of 0.
fn network(spec: &MlpSpec, d_in: usize, d_out: usize, seed: u64, device: &Device) -> Mlp {
    let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
    let mut mlp = spec.build(d_in, d_out, Head::Policy, Some(&mut rng), device);
    for (l, layer) in mlp.layers.iter_mut().enumerate() {
        let n = layer.weight.dims()[1];
        let b: Vec<f32> = (0..n).map(|i| 0.3 * ((i + 7 * l) as f32).sin()).collect();
        layer.bias = Some(burn::module::Param::from_data(TensorData::new(b, [n]), device));
    }
    mlp
}

/// Every layer's weight and bias, in f64, row-major as the module holds them.
fn network_params(mlp: &Mlp) -> Vec<Vec<f64>> {
    let f64s = |v: Vec<f32>| v.into_iter().map(|x| x as f64).collect::<Vec<_>>();
    mlp.layers
        .iter()
        .flat_map(|l| {
            [
                f64s(host(l.weight.val())),
                f64s(host(l.bias.as_ref().expect("bias").val())),
            ]
        })
        .collect()
}

/// The network's outputs in f64 on the host, from parameters laid out as [`network_params`].
fn network_f64(p: &[Vec<f64>], dims: &[(usize, usize)], activation: Activation, s: &[f64]) -> Vec<f64> {
    let act = |x: f64| match activation {
        Activation::Relu => x.max(0.0),
        Activation::Tanh => x.tanh(),
    };
    dims.iter().enumerate().fold(s.to_vec(), |x, (l, &(d_in, d_out))| {
        let (w, b) = (&p[2 * l], &p[2 * l + 1]);
        let y: Vec<f64> = (0..d_out)
            .map(|o| b[o] + (0..d_in).map(|i| x[i] * w[i * d_out + o]).sum::<f64>())
            .collect();
        if l + 1 < dims.len() {
            y.into_iter().map(act).collect()
        } else {
            y
        }
    })
}

/// Burn's gradients of every layer's weight and bias, laid out as [`network_params`].
fn network_grads(mlp: &Mlp, grads: &burn::tensor::Gradients) -> Vec<Vec<f32>> {
    mlp.layers
        .iter()
        .flat_map(|l| {
            let bias = l.bias.as_ref().expect("bias").grad(grads).expect("grad");
            [host(l.weight.grad(grads).expect("grad")), host(bias)]
        })
        .collect()
}

/// Central differences of `f` in every coordinate of every parameter, against Burn's gradient.
fn check_fd(params: &[Vec<f64>], burn_grads: &[Vec<f32>], f: impl Fn(&[Vec<f64>]) -> f64) {
    let eps = 1e-6;
    assert_eq!(params.len(), burn_grads.len());
    for which in 0..params.len() {
        for i in 0..params[which].len() {
            let mut plus = params.to_vec();
            plus[which][i] += eps;
            let mut minus = params.to_vec();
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
    let (d_in, na) = (4, 2);
    let s = [0.03f32, -0.4, 0.1, 0.7];
    let s64: Vec<f64> = s.iter().map(|&x| x as f64).collect();
    for spec in network_shapes() {
        let pol = network(&spec, d_in, na, 3, &dev());
        let params = network_params(&pol);
        for a in 0..na {
            let lp = log_softmax(Policy::outputs(&pol, rows_tensor(&s, 1, d_in, &dev())), 1)
                .slice([0..1, a..a + 1])
                .sum();
            let g = network_grads(&pol, &lp.backward());
            check_fd(&params, &g, |p| {
                let logits = network_f64(p, &spec.layer_dims(d_in, na), spec.activation, &s64);
                softmax_f64(&logits)[a].ln()
            });
        }
    }
}

#[test]
fn mlp_value_autodiff_agrees_with_finite_differences() {
    let d_in = 6;
    let s = [0.9f32, 0.1, -0.3, 0.95, 2.0, -5.0];
    let s64: Vec<f64> = s.iter().map(|&x| x as f64).collect();
    for spec in network_shapes() {
        let v = network(&spec, d_in, 1, 5, &dev());
        let params = network_params(&v);
        let out = v.value(rows_tensor(&s, 1, d_in, &dev())).sum();
        let g = network_grads(&v, &out.backward());
        check_fd(&params, &g, |p| {
            network_f64(p, &spec.layer_dims(d_in, 1), spec.activation, &s64)[0]
        });
    }
}

/// The study's REINFORCE networks: weights and biases U(±1/√fan_in), reproducible by seed.
#[test]
fn torch_init_draws_weights_and_biases_within_one_over_root_fan_in() {
    let make = |seed| {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        MlpSpec::one_layer(128, Init::Torch).build(4, 2, Head::Policy, Some(&mut rng), &dev())
    };
    let (a, b) = (make(1), make(1));
    let all = |m: &Mlp| network_params(m);
    assert_eq!(all(&a), all(&b));
    for (values, fan_in) in all(&a).iter().zip([4.0f64, 4.0, 128.0, 128.0]) {
        let bound = 1.0 / fan_in.sqrt();
        assert!(values.iter().all(|x| x.abs() <= bound));
        assert!(values.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 0.5 * bound);
    }
    // Unlike Xavier's, the biases are not zero.
    assert!(all(&a)[1].iter().all(|&x| x != 0.0));
}

#[test]
fn mlp_init_is_xavier_uniform_with_zero_biases_and_reproducible() {
    let make = |seed| {
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let deep = MlpSpec {
            hidden: Hidden(vec![128, 32]),
            init: Init::Xavier,
            activation: Activation::Tanh,
        };
        deep.build(4, 2, Head::Policy, Some(&mut rng), &dev())
    };
    let (a, b, c) = (make(1), make(1), make(2));
    let (pa, pc) = (network_params(&a), network_params(&c));
    assert_eq!(pa, network_params(&b));
    assert_ne!(pa[0], pc[0]);
    for (l, (d_in, d_out)) in [(4, 128), (128, 32), (32, 2)].into_iter().enumerate() {
        let (w, bias) = (&pa[2 * l], &pa[2 * l + 1]);
        assert_eq!((w.len(), bias.len()), (d_in * d_out, d_out));
        let bound = (6.0f64 / (d_in + d_out) as f64).sqrt() as f32 as f64;
        assert!(w.iter().all(|x| x.abs() <= bound), "layer {l}");
        // A uniform draw fills the interval: the largest |w| is close to the bound.
        assert!(w.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 0.9 * bound, "layer {l}");
        assert!(bias.iter().all(|&x| x == 0.0));
    }
}

/// A network's layers are saved as `l1`, `l2`, … whatever their number, the names of the
/// one-hidden-layer networks every checkpoint so far holds; a record of another depth is refused.
#[test]
fn mlp_records_name_layers_l1_l2_and_round_trip() {
    let spec = MlpSpec {
        hidden: Hidden(vec![5, 3]),
        init: Init::Torch,
        activation: Activation::Tanh,
    };
    let mlp = network(&spec, 4, 2, 9, &dev());
    struct Paths(Vec<String>, Vec<String>);
    impl burn::module::ModuleVisitor for Paths {
        fn enter_module(&mut self, name: &str, _: &str) {
            self.1.push(name.to_string());
        }
        fn exit_module(&mut self, _: &str, _: &str) {
            self.1.pop();
        }
        fn visit_float<const D: usize>(&mut self, _: &burn::module::Param<Tensor<D>>) {
            self.0.push(self.1.join("."));
        }
    }
    let mut paths = Paths(vec![], vec![]);
    AnyPolicy::Mlp(mlp.clone()).visit(&mut paths);
    let expected = ["l1", "l2", "l3"].map(|l| [format!("Mlp.{l}.weight"), format!("Mlp.{l}.bias")]);
    assert_eq!(paths.0, expected.concat());
    let bytes = mlp.clone().into_record().into_bytes().expect("record");
    let record = || burn::store::ModuleRecord::from_bytes(bytes.clone()).expect("record");
    let loaded = spec
        .build(4, 2, Head::Policy, None, &dev())
        .try_load_record(record())
        .expect("same shape");
    assert_eq!(network_params(&loaded), network_params(&mlp));
    assert_eq!(loaded.activation, Activation::Tanh);
    let shallower = MlpSpec::one_layer(5, Init::Xavier).build(4, 2, Head::Policy, None, &dev());
    assert!(shallower.try_load_record(record()).is_err());
}

/// One hidden layer is written as a bare number (as before deeper networks), several as a list,
/// and the defaults (Xavier, ReLU) are left out.
#[test]
fn mlp_spec_writes_one_hidden_layer_as_a_number() {
    let one = PolicySpec::Mlp(MlpSpec::one_layer(128, Init::Xavier));
    assert_eq!(
        serde_json::to_string(&one).expect("json"),
        r#"{"kind":"mlp","hidden":128}"#
    );
    let deep = ValueSpec::Mlp(MlpSpec {
        hidden: Hidden(vec![64, 64]),
        init: Init::Torch,
        activation: Activation::Tanh,
    });
    let text = serde_json::to_string(&deep).expect("json");
    assert_eq!(
        text,
        r#"{"kind":"mlp","hidden":[64,64],"init":"torch","activation":"tanh"}"#
    );
    assert_eq!(serde_json::from_str::<ValueSpec>(&text).expect("reads"), deep);
    let old = r#"{"kind":"mlp","hidden":64,"init":"torch"}"#;
    assert_eq!(
        serde_json::from_str::<ValueSpec>(old).expect("reads"),
        ValueSpec::Mlp(MlpSpec::one_layer(64, Init::Torch))
    );
    assert!(serde_json::from_str::<ValueSpec>(r#"{"kind":"mlp","hidden":[]}"#).is_err());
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
        let deep = MlpSpec {
            hidden: Hidden(vec![32, 16]),
            init: Init::Torch,
            activation: Activation::Tanh,
        };
        let (mlp, deep) = (
            network(&network_shapes()[0], 4, 2, 5, &dev),
            network(&deep, 4, 2, 6, &dev),
        );
        let linear = LinearPolicy::from_theta(
            vec![0.3, -0.2, 0.5, 0.1, -0.4, 0.2, 0.0, 0.7, -0.1, 0.9],
            2,
            4,
            true,
            &dev,
        );
        let policies = [AnyPolicy::Mlp(mlp), AnyPolicy::Mlp(deep), AnyPolicy::Linear(linear)];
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

/// The orthogonal init's gains by layer: √2 on hidden layers, the head's on the output layer
/// (0.01 for a policy, 1 for a value), zero biases.
#[test]
fn orthogonal_networks_take_sb3s_gains_by_layer() {
    let spec = MlpSpec {
        hidden: Hidden(vec![8, 6]),
        init: Init::Orthogonal,
        activation: Activation::Tanh,
    };
    for (head, gain) in [(Head::Policy, 0.01), (Head::Value, 1.0)] {
        let mut rng = rand::rngs::StdRng::seed_from_u64(2);
        let d_out = if head == Head::Policy { 2 } else { 1 };
        let net = spec.build(4, d_out, head, Some(&mut rng), &dev());
        let p = network_params(&net);
        // Layer 1 is [4, 8]: its 4 rows are orthonormal × √2; the last is [6, d_out]: its
        // columns are orthonormal × the head's gain.
        let row = |w: &[f64], i: usize, n: usize| w[i * n..(i + 1) * n].iter().map(|x| x * x).sum::<f64>();
        for i in 0..4 {
            assert!((row(&p[0], i, 8) - 2.0).abs() < 1e-5, "{head:?} row {i}");
        }
        for o in 0..d_out {
            let norm: f64 = (0..6).map(|i| p[4][i * d_out + o].powi(2)).sum();
            assert!(
                (norm - gain * gain).abs() < 1e-6 * gain.max(1e-2),
                "{head:?} column {o}: {norm}"
            );
        }
        assert!(
            p.iter().skip(1).step_by(2).all(|b| b.iter().all(|&x| x == 0.0)),
            "zero biases"
        );
    }
}

/// The host's tanh is tanh rounded to f32 (within one ulp of the f64 tanh, rounded), across its
/// range and near 0; NaN stays NaN and ±∞ gives ±1.
#[test]
fn the_host_tanh_is_tanh_rounded() {
    let ulps = |a: f32, b: f32| (a.to_bits() as i64 - b.to_bits() as i64).abs();
    let mut worst = 0;
    for i in -300_000..=300_000 {
        for scale in [1e-4f32, 1e-7, 1e-12, 3e-2] {
            let x = i as f32 * scale;
            worst = worst.max(ulps(crate::param::host_tanh(x), (x as f64).tanh() as f32));
        }
    }
    assert!(worst <= 1, "{worst} ulps");
    assert_eq!(crate::param::host_tanh(f32::INFINITY), 1.0);
    assert_eq!(crate::param::host_tanh(-f32::INFINITY), -1.0);
    assert!(crate::param::host_tanh(f32::NAN).is_nan());
}

/// `tanh_once` gives Burn's tanh bit for bit, its values and the gradients through it (a weighted
/// sum downstream, so the upstream gradient varies), on both backends; untracked, it is tanh.
#[test]
fn tanh_once_equals_burns_tanh_bit_for_bit() {
    use burn::module::Param;
    use burn::tensor::activation::tanh;
    let xs: Vec<f32> = (0..64)
        .map(|i| (i as f32 - 31.5) * 0.173 + 0.011 * (i * i) as f32 % 0.7)
        .collect();
    let weights: Vec<f32> = (0..64).map(|i| ((i * 37) % 11) as f32 * 0.3 - 1.4).collect();
    for backend in [Backend::Ndarray, Backend::Flex] {
        let device = backend.train_device();
        let run = |f: fn(Tensor<2>) -> Tensor<2>| {
            let x = Param::from_data(TensorData::new(xs.clone(), [8, 8]), &device);
            let w = Tensor::<2>::from_data(TensorData::new(weights.clone(), [8, 8]), &device);
            assert!(x.val().is_tracked(), "the gradient path is the one tested");
            let y = f(x.val());
            let value: Vec<u32> = y.clone().into_data().iter::<f32>().map(f32::to_bits).collect();
            let grads = (y * w).sum().backward();
            let grad: Vec<u32> = x
                .grad(&grads)
                .expect("grad")
                .into_data()
                .iter::<f32>()
                .map(f32::to_bits)
                .collect();
            (value, grad)
        };
        assert_eq!(run(tanh_once), run(tanh), "{backend:?}");
        let plain = Tensor::<2>::from_data(TensorData::new(xs.clone(), [8, 8]), &device);
        assert_eq!(
            tanh_once(plain.clone())
                .into_data()
                .iter::<f32>()
                .map(f32::to_bits)
                .collect::<Vec<_>>(),
            tanh(plain)
                .into_data()
                .iter::<f32>()
                .map(f32::to_bits)
                .collect::<Vec<_>>()
        );
    }
}

/// n floats in (−½, ½), one in 7 of them times `big`: mixed magnitudes and signs, so that the
/// order of a sum shows in its rounding.
fn noise(n: usize, salt: usize, big: f32) -> Vec<f32> {
    (0..n)
        .map(|i| {
            let h = (i * 2654435761 + salt * 40503) % 1000003;
            (h as f32 / 1000003.0 - 0.5) * if h.is_multiple_of(7) { big } else { 1.0 }
        })
        .collect()
}

/// A bias entered as the product 1·b gives the broadcast's bits, its output and every gradient
/// (x, W, b), for one lane and for three (a run alone's 2-d layers: the golden records), up to
/// matrixmultiply's depth block of 256 rows; beyond it the two sums round differently on these
/// numbers, so the equality is not a coincidence of the data.
#[test]
fn a_bias_by_the_ones_product_is_the_broadcasts_bits() {
    use crate::param::mlp::{bias_by_product, ones_product_bias, ONES_PRODUCT_ROWS};
    use burn::module::Param;
    let device = dev();
    let noise = |n: usize, salt: usize| noise(n, salt, 1e3);
    let bits = |t: Tensor<3>| -> Vec<u32> { t.into_data().iter::<f32>().map(f32::to_bits).collect() };
    let run = |lanes: usize, rows: usize, by_product: bool| {
        let (d_in, d_out) = (5, 64);
        let x = Param::from_data(
            TensorData::new(noise(lanes * rows * d_in, 1), [lanes, rows, d_in]),
            &device,
        );
        let w = Param::from_data(
            TensorData::new(noise(lanes * d_in * d_out, 2), [lanes, d_in, d_out]),
            &device,
        );
        let b = Param::from_data(TensorData::new(noise(lanes * d_out, 3), [lanes, 1, d_out]), &device);
        let up = Tensor::<3>::from_data(
            TensorData::new(noise(lanes * rows * d_out, 4), [lanes, rows, d_out]),
            &device,
        );
        let xw = x.val().matmul(w.val());
        let y = if by_product {
            ones_product_bias(xw, b.val())
        } else {
            xw + b.val()
        };
        let grads = (y.clone() * up).sum().backward();
        let grad = |p: &Param<Tensor<3>>| bits(p.grad(&grads).expect("a gradient"));
        (bits(y), grad(&x), grad(&w), grad(&b))
    };
    for (lanes, rows) in [(1, 64), (1, 173), (1, ONES_PRODUCT_ROWS), (3, 100)] {
        assert_eq!(
            run(lanes, rows, true),
            run(lanes, rows, false),
            "{lanes} lanes × {rows} rows"
        );
    }
    let (beyond, broadcast) = (run(1, 300, true), run(1, 300, false));
    assert_eq!(beyond.0, broadcast.0, "the forward is the same at any size");
    assert_ne!(beyond.3, broadcast.3, "beyond 256 rows the product sums in two blocks");

    let tracked: Param<Tensor<2>> = Param::from_data(TensorData::new(vec![0.0f32; 4], [1, 4]), &device);
    assert!(bias_by_product(64, &tracked) && bias_by_product(256, &tracked));
    assert!(!bias_by_product(63, &tracked) && !bias_by_product(257, &tracked) && !bias_by_product(1, &tracked));
    let plain: Param<Tensor<2>> =
        Param::from_data(TensorData::new(vec![0.0f32; 4], [1, 4]), &device.without_autodiff());
    assert!(
        !bias_by_product(64, &plain),
        "untracked (a module's `valid()`): no gradient to form"
    );
    let flex: Param<Tensor<2>> =
        Param::from_data(TensorData::new(vec![0.0f32; 4], [1, 4]), &Backend::Flex.train_device());
    assert!(!bias_by_product(64, &flex), "flex keeps its own sums");
}

/// Two hidden layers of 16, tanh and ReLU; and tanh networks of one, three and four hidden
/// layers (the last beyond `dense::STACKED` layers, which go one node a layer).
fn layers_of_16() -> Vec<MlpSpec> {
    let spec = |hidden: Vec<usize>, activation| MlpSpec {
        hidden: Hidden(hidden),
        init: Init::Xavier,
        activation,
    };
    let mut specs = vec![
        spec(vec![16, 16], Activation::Tanh),
        spec(vec![16, 16], Activation::Relu),
    ];
    specs.extend([1, 3, 4].map(|n| spec(vec![16; n], Activation::Tanh)));
    assert_eq!(
        super::ndarray_glue::dense::STACKED,
        4,
        "the deepest network is one layer beyond a stack"
    );
    specs
}

/// A network whose dense layers are fused nodes (`param/dense.rs`: a tanh network's layers one
/// node, a ReLU network's one node a layer) gives the bits of the tensor operations they stand
/// for: outputs, and the gradients of every weight, bias and of the input, for tanh and ReLU,
/// one to four hidden layers, one output and several, a tracked input and an untracked one,
/// and row counts on each side of the bias's two sums (the product 1ᵀ·g for 64..=256 rows,
/// ndarray's sum over rows elsewhere, whose order differs for one output); and on flex, where
/// no node is fused, the same path.
#[test]
fn fused_dense_layers_give_the_bits_of_the_unfused_ones() {
    use burn::module::Param;
    let noise = |n: usize, salt: usize| noise(n, salt, 30.0);
    let bits = |t: Tensor<2>| -> Vec<u32> { t.into_data().iter::<f32>().map(f32::to_bits).collect() };
    let mut fused_somewhere = false;
    for backend in [Backend::Ndarray, Backend::Flex] {
        let device = backend.train_device();
        for spec in layers_of_16() {
            let activation = spec.activation;
            for d_out in [1, 3] {
                let mlp = network(&spec, 5, d_out, 7, &device);
                for rows in [1, 40, 64, 256, 300] {
                    for x_tracked in [false, true] {
                        let run = |fused: bool| {
                            let data = TensorData::new(noise(rows * 5, rows), [rows, 5]);
                            let x: Param<Tensor<2>> = Param::from_data(data.clone(), &device);
                            let input = if x_tracked {
                                x.val()
                            } else {
                                Tensor::from_data(data, &device)
                            };
                            let up =
                                Tensor::<2>::from_data(TensorData::new(noise(rows * d_out, 9), [rows, d_out]), &device);
                            let y = mlp.forward_by(input, fused);
                            let grads = (y.clone() * up).sum().backward();
                            let input_grad = x.grad(&grads).map(bits);
                            let params: Vec<Vec<u32>> = network_grads(&mlp, &grads)
                                .into_iter()
                                .map(|g| g.iter().map(|x| x.to_bits()).collect())
                                .collect();
                            (bits(y), params, input_grad)
                        };
                        let (fused, unfused) = (run(true), run(false));
                        assert_eq!(
                            x_tracked,
                            fused.2.is_some(),
                            "the input's gradient exactly when tracked"
                        );
                        assert_eq!(
                            fused, unfused,
                            "{backend:?} {activation:?} {d_out} outputs, {rows} rows, input tracked {x_tracked}"
                        );
                    }
                }
                fused_somewhere |= backend == Backend::Ndarray && {
                    let l = &mlp.layers[0];
                    let b = l.bias.as_ref().expect("a bias").val();
                    crate::param::ndarray_glue::dense::forward(
                        &Tensor::zeros([2, 5], &device),
                        &l.weight.val(),
                        &b,
                        true,
                        |_| false,
                    )
                    .is_some()
                };
            }
        }
    }
    assert!(fused_somewhere, "the fused node is the path tested on ndarray");
}

/// Lanes too: K networks as one batch with fused layers give the unfused batch's bits, outputs
/// and the gradients of every lane's weights, biases and inputs (tanh and ReLU, 1 and 3
/// outputs, rows on each side of the bias's two sums).
#[test]
fn fused_dense_lanes_give_the_bits_of_the_unfused_ones() {
    use super::batched::BatchedMlp;
    use burn::module::Param;
    let device = dev();
    let bits = |t: Tensor<3>| -> Vec<u32> { t.into_data().iter::<f32>().map(f32::to_bits).collect() };
    for spec in layers_of_16() {
        let activation = spec.activation;
        for d_out in [1, 3] {
            let nets: Vec<Mlp> = (0..3).map(|seed| network(&spec, 5, d_out, seed, &device)).collect();
            let batch = BatchedMlp::stack(&nets.iter().collect::<Vec<_>>(), &device);
            let l = &batch.layers[0];
            let zeros = Tensor::<3>::zeros([3, 2, 5], &device);
            assert!(
                super::ndarray_glue::dense::forward(&zeros, &l.w.val(), &l.b.val(), true, |_| false).is_some(),
                "the fused node is the path tested"
            );
            for rows in [1, 40, 64, 300] {
                let run = |fused: bool| {
                    let x: Param<Tensor<3>> =
                        Param::from_data(TensorData::new(noise(3 * rows * 5, rows, 30.0), [3, rows, 5]), &device);
                    let up = Tensor::<3>::from_data(
                        TensorData::new(noise(3 * rows * d_out, 9, 30.0), [3, rows, d_out]),
                        &device,
                    );
                    let y = batch.forward_by(x.val(), fused);
                    let grads = (y.clone() * up).sum().backward();
                    let grad = |p: &Param<Tensor<3>>| bits(p.grad(&grads).expect("a gradient"));
                    let params: Vec<(Vec<u32>, Vec<u32>)> =
                        batch.layers.iter().map(|l| (grad(&l.w), grad(&l.b))).collect();
                    (bits(y), params, grad(&x))
                };
                assert_eq!(run(true), run(false), "{activation:?} {d_out} outputs, {rows} rows");
            }
        }
    }
}

/// A parameter's floats moved in place come back as the tensor with those floats, on both
/// backends; a tensor that another holder shares is copied before it is written, so the other
/// holder keeps its values.
#[test]
fn floats_moved_in_place_leave_a_shared_tensor_alone() {
    for backend in [Backend::Ndarray, Backend::Flex] {
        let device = backend.train_device().without_autodiff();
        let t = Tensor::<2>::from_data(TensorData::new(vec![1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0], [2, 3]), &device);
        let kept = t.clone();
        let mut floats = Floats::of(t);
        for x in floats.as_mut_slice() {
            *x *= 10.0;
        }
        let moved = floats.into_tensor();
        assert_eq!(moved.dims(), [2, 3], "{backend:?}");
        assert_eq!(host(moved), vec![10.0, 20.0, 30.0, 40.0, 50.0, 60.0], "{backend:?}");
        assert_eq!(host(kept), vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0], "{backend:?}");
    }
}

/// Without autodiff (a module's `valid()` form), the dense layers by pgrad's own products and
/// tanh give the bits of Burn's operations: a run alone and lanes, tanh and ReLU, 1 and 3
/// outputs, row counts on each side of the products' blocks, and that path is the one taken.
#[test]
fn untracked_dense_layers_give_the_bits_of_burns_operations() {
    use super::batched::BatchedMlp;
    use burn::module::Module;
    let plain = dev().without_autodiff();
    let bits2 = |t: Tensor<2>| -> Vec<u32> { t.into_data().iter::<f32>().map(f32::to_bits).collect() };
    let bits3 = |t: Tensor<3>| -> Vec<u32> { t.into_data().iter::<f32>().map(f32::to_bits).collect() };
    for spec in layers_of_16() {
        for d_out in [1, 3] {
            let nets: Vec<Mlp> = (0..3).map(|seed| network(&spec, 5, d_out, seed, &dev())).collect();
            let batch = BatchedMlp::stack(&nets.iter().collect::<Vec<_>>(), &dev()).valid();
            let mlp = nets[0].valid();
            let l = &mlp.layers[0];
            let b = l.bias.as_ref().expect("a bias").val();
            assert!(
                super::ndarray_glue::dense::forward(&Tensor::zeros([2, 5], &plain), &l.weight.val(), &b, true, |_| {
                    false
                })
                .is_some(),
                "the untracked path is the one tested"
            );
            for rows in [1, 40, 257, 300] {
                let x = Tensor::<2>::from_data(TensorData::new(noise(rows * 5, rows, 30.0), [rows, 5]), &plain);
                let what = format!("{:?} {d_out} outputs, {rows} rows", spec.activation);
                assert_eq!(
                    bits2(mlp.forward_by(x.clone(), true)),
                    bits2(mlp.forward_by(x, false)),
                    "{what}"
                );
                let x = Tensor::<3>::from_data(TensorData::new(noise(3 * rows * 5, rows, 30.0), [3, rows, 5]), &plain);
                assert_eq!(
                    bits3(batch.forward_by(x.clone(), true)),
                    bits3(batch.forward_by(x, false)),
                    "lanes, {what}"
                );
            }
        }
    }
}
