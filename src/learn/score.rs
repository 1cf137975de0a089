//! The policy-gradient term as a weighted sum of the logits.
//!
//! For a softmax policy π(·|s) = softmax h(s, ·, θ), the score is
//! ∇_θ ln π(a|s, θ) = (∂h/∂θ)ᵀ (e_a − π(·|s)). So Σ_t c_t ∇ln π(A_t|S_t, θ) is the gradient of
//! Σ_t g_tᵀ h(S_t, ·, θ) with g_t = c_t (e_{A_t} − π(·|S_t)) held constant. Autodiff then
//! differentiates only the forward pass of the logits: no log-softmax and no gather in the graph,
//! the same gradient (tested against the analytic score and against Burn's `log_softmax`).

/// −g_t for every row (the loss is −J), row-major [rows, n_actions], from the logits of the
/// forward pass. π is computed in f64, and 1 − π(a|s) as Σ_{b≠a} π(b|s), so a near-greedy
/// policy keeps its small gradient. A row with c_t = 0 (padding, a run that stopped) is zero.
pub fn neg_score_weights(logits: &[f32], n_actions: usize, actions: &[usize], c: &[f32]) -> Vec<f32> {
    debug_assert_eq!(logits.len(), actions.len() * n_actions);
    debug_assert_eq!(c.len(), actions.len());
    let mut out = vec![0.0f32; logits.len()];
    let mut pi = vec![0.0f64; n_actions];
    for (t, (&a, &c_t)) in actions.iter().zip(c).enumerate() {
        if c_t == 0.0 {
            continue;
        }
        let z = &logits[t * n_actions..(t + 1) * n_actions];
        let max = z.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
        for (p, &zj) in pi.iter_mut().zip(z) {
            *p = (zj as f64 - max).exp();
        }
        let sum: f64 = pi.iter().sum();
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
