//! A policy's parameters copied to the host, to act between updates without building tensors.
//!
//! Acting asks for π(·|s) of one state at a time while θ stays fixed until the next update.
//! Burn's cost is per op (a few µs for each of the half-dozen ops of a tiny forward pass), the
//! arithmetic well under one: so a learner copies θ out once per update and evaluates the same
//! function here. Training never reads this copy; gradients come from the Burn module.

/// The host copy of one policy: the function of the module's `logits`, then a softmax.
#[derive(Clone, Debug)]
pub enum HostPolicy {
    /// h = W₂ᵀ relu(W₁ᵀ x + b₁) + b₂, weights row-major [d_in, d_out] as in `burn::nn::Linear`.
    Mlp {
        w1: Vec<f32>,
        b1: Vec<f32>,
        w2: Vec<f32>,
        b2: Vec<f32>,
        d_in: usize,
        hidden: usize,
        n_actions: usize,
    },
    /// h_a = θ_a · x, θ row-major [n_actions, d].
    Linear {
        theta: Vec<f32>,
        n_actions: usize,
        d: usize,
    },
}

impl HostPolicy {
    pub fn n_actions(&self) -> usize {
        match self {
            HostPolicy::Mlp { n_actions, .. } | HostPolicy::Linear { n_actions, .. } => *n_actions,
        }
    }

    /// Action preferences h(s, ·, θ) for the features `phi` of one state.
    pub fn logits(&self, phi: &[f32]) -> Vec<f32> {
        match self {
            HostPolicy::Mlp {
                w1,
                b1,
                w2,
                b2,
                d_in,
                hidden,
                n_actions,
            } => {
                debug_assert_eq!(phi.len(), *d_in);
                let mut h = b1.clone();
                for (i, &x) in phi.iter().enumerate() {
                    for (hj, &w) in h.iter_mut().zip(&w1[i * hidden..(i + 1) * hidden]) {
                        *hj += x * w;
                    }
                }
                let mut z = b2.clone();
                for (j, &hj) in h.iter().enumerate() {
                    // ReLU as Burn's: a NaN passes through.
                    if hj <= 0.0 {
                        continue;
                    }
                    for (za, &w) in z.iter_mut().zip(&w2[j * n_actions..(j + 1) * n_actions]) {
                        *za += hj * w;
                    }
                }
                z
            }
            HostPolicy::Linear { theta, n_actions, d } => {
                debug_assert_eq!(phi.len(), *d);
                (0..*n_actions)
                    .map(|a| theta[a * d..(a + 1) * d].iter().zip(phi).map(|(t, x)| t * x).sum())
                    .collect()
            }
        }
    }

    /// π(·|s, θ) for the features `phi` of one state.
    pub fn probs(&self, phi: &[f32]) -> Vec<f32> {
        softmax(&self.logits(phi))
    }

    /// Every parameter is finite.
    pub fn is_finite(&self) -> bool {
        let all = |v: &[f32]| v.iter().all(|x| x.is_finite());
        match self {
            HostPolicy::Mlp { w1, b1, w2, b2, .. } => all(w1) && all(b1) && all(w2) && all(b2),
            HostPolicy::Linear { theta, .. } => all(theta),
        }
    }
}

/// softmax(h) = exp(h − max h) / Σ exp(h − max h), in f64 and rounded once to f32.
pub fn softmax(logits: &[f32]) -> Vec<f32> {
    let max = logits.iter().copied().fold(f32::NEG_INFINITY, f32::max) as f64;
    let e: Vec<f64> = logits.iter().map(|&z| (z as f64 - max).exp()).collect();
    let sum: f64 = e.iter().sum();
    e.iter().map(|x| (x / sum) as f32).collect()
}
