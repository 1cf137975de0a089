//! The policy-gradient term as a weighted sum of the logits.
//!
//! For a softmax policy π(·|s) = softmax h(s, ·, θ), the score is
//! ∇_θ ln π(a|s, θ) = (∂h/∂θ)ᵀ (e_a − π(·|s)). So Σ_t c_t ∇ln π(A_t|S_t, θ) is the gradient of
//! Σ_t g_tᵀ h(S_t, ·, θ) with g_t = c_t (e_{A_t} − π(·|S_t)) held constant. Autodiff then
//! differentiates only the forward pass of the logits: no log-softmax and no gather in the graph,
//! the same gradient (tested against the analytic score and against Burn's `log_softmax`).

use crate::param::softmax_exps;

/// −g_t for every row (the loss is −J), row-major [rows, n_actions], from the logits of the
/// forward pass. π is computed in f64, and 1 − π(a|s) as Σ_{b≠a} π(b|s), so a near-greedy
/// policy keeps its small gradient. A row with c_t = 0 (padding, a run that stopped) is zero.
///
/// With a `floor` ε, π is first floored (`floor`) and the weights use the floored π, as the
/// book's authors' short-corridor code does.
pub fn neg_score_weights(
    logits: &[f32],
    n_actions: usize,
    actions: &[usize],
    c: &[f32],
    floor_at: Option<f64>,
) -> Vec<f32> {
    debug_assert_eq!(logits.len(), actions.len() * n_actions);
    let exps = |t: usize, e: &mut [f64]| softmax_exps(&logits[t * n_actions..(t + 1) * n_actions], e);
    neg_score_weights_by(n_actions, actions, c, floor_at, exps)
}

/// [`neg_score_weights`] with row t's softmax terms e^{z − max z} written into the slice given
/// and their sum returned by `exps(t, ·)`: computed again, or kept from an earlier use.
pub fn neg_score_weights_by(
    n_actions: usize,
    actions: &[usize],
    c: &[f32],
    floor_at: Option<f64>,
    mut exps: impl FnMut(usize, &mut [f64]) -> f64,
) -> Vec<f32> {
    debug_assert_eq!(c.len(), actions.len());
    let mut out = vec![0.0f32; actions.len() * n_actions];
    let mut pi = vec![0.0f64; n_actions];
    for (t, (&a, &c_t)) in actions.iter().zip(c).enumerate() {
        if c_t == 0.0 {
            continue;
        }
        let sum = exps(t, &mut pi);
        if let Some(eps) = floor_at {
            pi.iter_mut().for_each(|p| *p /= sum);
            floor(&mut pi, eps);
        }
        let sum = if floor_at.is_some() { 1.0 } else { sum };
        let c_t = c_t as f64;
        let mut others = 0.0;
        for (j, p) in pi.iter().enumerate() {
            if j != a {
                let p = p / sum;
                others += p;
                out[t * n_actions + j] = (c_t * p) as f32;
            }
        }
        out[t * n_actions + a] = (-c_t * others) as f32;
    }
    out
}

/// −g_t for a Gaussian policy over one real action (S&B §13.7): each row of the policy's outputs
/// is (μ, ln σ), and ∂ln π(a|s)/∂μ = (a − μ)/σ², ∂ln π(a|s)/∂ln σ = (a − μ)²/σ² − 1, so
/// Σ_t c_t ∇ln π(A_t|S_t, θ) is the gradient of Σ_t g_tᵀ (μ, ln σ)(S_t) with
/// g_t = c_t ((a − μ)/σ², (a − μ)²/σ² − 1) held constant: the same weighted sum of the forward
/// pass as the softmax's. In f64, rounded once. (The learners do not use it yet: #18.)
pub fn neg_gaussian_weights(outputs: &[f32], actions: &[f32], c: &[f32]) -> Vec<f32> {
    debug_assert_eq!(outputs.len(), 2 * actions.len());
    debug_assert_eq!(c.len(), actions.len());
    let mut out = vec![0.0f32; outputs.len()];
    for (t, (&a, &c_t)) in actions.iter().zip(c).enumerate() {
        if c_t == 0.0 {
            continue;
        }
        let (mu, ln_sigma) = (outputs[2 * t] as f64, outputs[2 * t + 1] as f64);
        let z = (a as f64 - mu) / ln_sigma.exp();
        let c_t = c_t as f64;
        out[2 * t] = (-c_t * z / ln_sigma.exp()) as f32;
        out[2 * t + 1] = (-c_t * (z * z - 1.0)) as f32;
    }
    out
}

/// −∂(Σ_t c_t H(π(·|S_t)))/∂outputs: the entropy bonus's weights on the policy's outputs, row
/// by row, in f64 and rounded once. A softmax's H = −Σ_j p_j ln p_j has ∂H/∂z_j =
/// −p_j (ln p_j + H); a Gaussian's H = ½ ln(2πe) + ln σ has ∂H/∂ln σ = 1 and nothing on μ.
pub fn neg_entropy_weights(outputs: &[f32], width: usize, gaussian: bool, c: &[f32]) -> Vec<f32> {
    let exps = |t: usize, e: &mut [f64]| softmax_exps(&outputs[t * width..(t + 1) * width], e);
    neg_entropy_weights_by(outputs, width, gaussian, c, exps)
}

/// [`neg_entropy_weights`] with a softmax's row t terms e^{z − max z} written into the slice
/// given and their sum returned by `exps(t, ·)`, as [`neg_score_weights_by`] takes them.
pub fn neg_entropy_weights_by(
    outputs: &[f32],
    width: usize,
    gaussian: bool,
    c: &[f32],
    mut exps: impl FnMut(usize, &mut [f64]) -> f64,
) -> Vec<f32> {
    debug_assert_eq!(outputs.len(), c.len() * width);
    let mut out = vec![0.0f32; outputs.len()];
    let mut e = vec![0.0f64; width];
    for (t, &c_t) in c.iter().enumerate() {
        if c_t == 0.0 {
            continue;
        }
        let c_t = c_t as f64;
        if gaussian {
            out[t * width + 1] = -c_t as f32;
            continue;
        }
        let z = &outputs[t * width..(t + 1) * width];
        let max = z.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
        let sum = exps(t, &mut e);
        // ln p_j = z_j − max − ln Σ, exact where p_j underflows.
        let ln_p: Vec<f64> = z.iter().map(|&zj| zj as f64 - max - sum.ln()).collect();
        let h: f64 = -e.iter().zip(&ln_p).map(|(ej, lj)| ej / sum * lj).sum::<f64>();
        for j in 0..width {
            out[t * width + j] = (c_t * e[j] / sum * (ln_p[j] + h)) as f32;
        }
    }
    out
}

/// π floored at ε, as the book's authors' short-corridor code keeps its policy from becoming
/// deterministic (so that every episode ends): each probability below ε is raised to ε, and the
/// mass this takes comes from the most likely action. With two actions: (ε, 1 − ε).
pub fn floor(pi: &mut [f64], eps: f64) {
    let lift: f64 = pi.iter().map(|&p| (eps - p).max(0.0)).sum();
    if lift > 0.0 {
        let top = (0..pi.len()).fold(0, |best, j| if pi[j] > pi[best] { j } else { best });
        pi.iter_mut().for_each(|p| *p = p.max(eps));
        pi[top] -= lift;
    }
}

/// π as an agent acts from it: floored at ε where a floor is set ([`floor`]).
pub fn acting_probs(mut probs: Vec<f32>, floor_at: Option<f64>) -> Vec<f32> {
    if let Some(eps) = floor_at {
        let mut pi: Vec<f64> = probs.iter().map(|&p| p as f64).collect();
        floor(&mut pi, eps);
        probs = pi.into_iter().map(|p| p as f32).collect();
    }
    probs
}

/// −g_t for the study's linear-policy update, which ascends c_t·h(S_t, A_t, θ): g_t = c_t e_{A_t}.
/// (Its code subtracted a scalar from every component of φ(S, A), a shift common to all logits;
/// what is left raises the taken action's logit alone.)
pub fn neg_logit_weights(n_actions: usize, actions: &[usize], c: &[f32]) -> Vec<f32> {
    let mut out = vec![0.0f32; actions.len() * n_actions];
    for (t, (&a, &c_t)) in actions.iter().zip(c).enumerate() {
        out[t * n_actions + a] = -c_t;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The entropy weights are −c ∂H/∂z by central differences of H, for a softmax of three
    /// actions and for a Gaussian's ln σ.
    #[test]
    fn entropy_weights_are_minus_c_times_the_entropys_gradient() {
        let entropy = |z: &[f64]| {
            let m = z.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let e: Vec<f64> = z.iter().map(|x| (x - m).exp()).collect();
            let s: f64 = e.iter().sum();
            -e.iter().map(|x| x / s * (x / s).ln()).sum::<f64>()
        };
        let z = [0.3f32, -1.2, 2.0];
        let c = 0.7f32;
        let got = neg_entropy_weights(&z, 3, false, &[c]);
        for j in 0..3 {
            let (mut up, mut down): (Vec<f64>, Vec<f64>) = (
                z.iter().map(|&x| x as f64).collect(),
                z.iter().map(|&x| x as f64).collect(),
            );
            up[j] += 1e-5;
            down[j] -= 1e-5;
            let dh = (entropy(&up) - entropy(&down)) / 2e-5;
            assert!(
                (got[j] as f64 + c as f64 * dh).abs() < 1e-6,
                "{j}: {} vs {}",
                got[j],
                -c as f64 * dh
            );
        }
        assert_eq!(neg_entropy_weights(&[0.5, -0.3], 2, true, &[c]), vec![0.0, -c]);
        assert_eq!(neg_entropy_weights(&z, 3, false, &[0.0]), vec![0.0; 3]);
    }
    use crate::backend::Backend;
    use crate::param::{host, rows_tensor, MlpSpec, Policy};
    use burn::prelude::*;
    use burn::tensor::activation::log_softmax;
    use rand::SeedableRng;

    /// ∇θ of Σ_t g_tᵀ h(S_t) equals ∇θ of Σ_t c_t ln π(A_t|S_t) computed through Burn's
    /// log_softmax and gather, for every parameter of an MLP with three actions.
    #[test]
    fn logit_weights_give_the_gradient_of_c_ln_pi() {
        for backend in [Backend::Ndarray, Backend::Flex] {
            let dev = backend.train_device();
            let mut rng = rand::rngs::StdRng::seed_from_u64(11);
            let pol = MlpSpec::one_layer(32, crate::param::Init::Xavier).build(
                4,
                3,
                crate::param::Head::Policy,
                Some(&mut rng),
                &dev,
            );
            let phi = [0.1f32, -0.5, 0.3, 0.9, -1.2, 0.4, 0.05, 0.7, 0.6, -0.2, -0.9, 0.0];
            let (actions, c) = ([2usize, 0, 1], [0.7f32, -1.3, 2.1]);
            let grads_of = |loss: Tensor<1>| {
                let grads = loss.backward();
                [
                    host(pol.layers[0].weight.grad(&grads).expect("grad")),
                    host(pol.layers[1].weight.grad(&grads).expect("grad")),
                    host(pol.layers[0].bias.as_ref().expect("bias").grad(&grads).expect("grad")),
                ]
            };
            let z = pol.outputs(rows_tensor(&phi, 3, 4, &dev));
            let g = neg_score_weights(&host(z.clone()), 3, &actions, &c, None);
            let fused = grads_of((z * rows_tensor(&g, 3, 3, &dev)).sum());

            let log_pi = log_softmax(pol.outputs(rows_tensor(&phi, 3, 4, &dev)), 1);
            let idx = Tensor::<2, Int>::from_data(TensorData::new(vec![2i64, 0, 1], [3, 1]), &dev);
            let neg_c = rows_tensor(&c.map(|x| -x), 3, 1, &dev);
            let reference = grads_of((log_pi.gather(1, idx) * neg_c).sum());

            for (f, r) in fused.iter().zip(&reference) {
                let scale = r.iter().fold(0.0f32, |m, x| m.max(x.abs()));
                assert!(scale > 1e-3, "{backend:?}: the gradient is not trivially zero");
                for (a, b) in f.iter().zip(r) {
                    assert!((a - b).abs() <= 1e-5 * scale, "{backend:?}: {a} vs {b}");
                }
            }
        }
    }

    /// ln N(a; μ, σ) with (μ, ln σ) = θ·x, its gradient through the weights and Burn's backward
    /// pass, against the analytic form (a − μ)/σ² ∇μ + ((a − μ)²/σ² − 1) ∇ln σ and against central
    /// differences of the log density itself, on a linear map of three features.
    #[test]
    fn gaussian_weights_give_the_analytic_score() {
        let dev = Backend::Ndarray.train_device();
        let theta = [0.3f32, -0.2, 0.5, -0.4, 0.1, 0.2];
        let (x, a, c) = ([0.8f32, -0.6, 1.0], 1.1f32, 0.7f32);
        let lin = crate::param::LinearPolicy::from_theta(theta.to_vec(), 2, 3, false, &dev);
        let out = lin.outputs(rows_tensor(&x, 1, 3, &dev));
        let g = neg_gaussian_weights(&host(out.clone()), &[a], &[c]);
        let grads = (out * rows_tensor(&g, 1, 2, &dev)).sum().backward();
        let got: Vec<f64> = host(lin.theta.grad(&grads).expect("grad"))
            .iter()
            .map(|&v| -v as f64)
            .collect();

        let dot = |row: &[f64]| row.iter().zip(&x).map(|(t, &x)| t * x as f64).sum::<f64>();
        let log_density = |th: &[f64]| {
            let (mu, ln_sigma) = (dot(&th[..3]), dot(&th[3..]));
            let z = (a as f64 - mu) / ln_sigma.exp();
            -0.5 * z * z - ln_sigma - 0.5 * (2.0 * std::f64::consts::PI).ln()
        };
        let th: Vec<f64> = theta.iter().map(|&v| v as f64).collect();
        let (mu, sigma) = (dot(&th[..3]), dot(&th[3..]).exp());
        let (d_mu, d_ln_sigma) = (
            (a as f64 - mu) / (sigma * sigma),
            ((a as f64 - mu) / sigma).powi(2) - 1.0,
        );
        for k in 0..6 {
            let x_k = x[k % 3] as f64;
            let analytic = c as f64 * if k < 3 { d_mu } else { d_ln_sigma } * x_k;
            let (mut up, mut down) = (th.clone(), th.clone());
            up[k] += 1e-6;
            down[k] -= 1e-6;
            let numeric = c as f64 * (log_density(&up) - log_density(&down)) / 2e-6;
            assert!(
                (got[k] - analytic).abs() < 1e-5,
                "θ[{k}]: Burn {} vs analytic {analytic}",
                got[k]
            );
            assert!(
                (analytic - numeric).abs() < 1e-6,
                "θ[{k}]: analytic {analytic} vs differences {numeric}"
            );
        }
        assert!(
            d_mu.abs() > 0.1 && d_ln_sigma.abs() > 0.1,
            "both parts of the score matter here"
        );
    }

    #[test]
    fn weights_are_c_times_pi_minus_one_hot_and_keep_a_near_greedy_gradient() {
        // π = softmax(0, ln 3) = (1/4, 3/4); action 0, c = 2: −c(e_0 − π) = (−1.5, 1.5).
        let g = neg_score_weights(&[0.0, 3f32.ln()], 2, &[0], &[2.0], None);
        assert!((g[0] + 1.5).abs() < 1e-6 && (g[1] - 1.5).abs() < 1e-6, "{g:?}");
        // π(0) = 1 − 9.4e-14: in f32, 1 − π(0) would be 0 and the gradient lost.
        let g = neg_score_weights(&[30.0, 0.0], 2, &[0], &[1.0], None);
        let expected = (-30f64).exp() / (1.0 + (-30f64).exp());
        assert!(((-g[0] as f64) - expected).abs() < 1e-6 * expected, "{g:?}");
        // A row with c = 0 is padding: all zeros even where the logits are not finite.
        assert_eq!(
            neg_score_weights(&[f32::NAN, 1.0], 2, &[1], &[0.0], None),
            vec![0.0, 0.0]
        );
    }

    /// The authors' floor: (0.01, 0.99) → (0.05, 0.95); above the floor nothing moves; with
    /// three actions the lifted mass comes from the most likely one.
    #[test]
    fn the_floor_lifts_small_probabilities_from_the_largest() {
        let mut two = [0.01, 0.99];
        floor(&mut two, 0.05);
        assert_eq!(two, [0.05, 0.95]);
        let mut fine = [0.3, 0.7];
        floor(&mut fine, 0.05);
        assert_eq!(fine, [0.3, 0.7]);
        let mut three = [0.01, 0.29, 0.7];
        floor(&mut three, 0.05);
        assert!((three[0] - 0.05).abs() < 1e-15 && three[1] == 0.29 && (three[2] - 0.66).abs() < 1e-15);
        // The score uses the floored π: g = c (π' − e_a) for the taken action a.
        let g = neg_score_weights(&[30.0, 0.0], 2, &[0], &[1.0], Some(0.05));
        assert_eq!(g, vec![-0.05, 0.05]);
    }
}
