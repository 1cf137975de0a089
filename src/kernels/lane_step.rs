//! One lane's optimiser step of one parameter, element by element: Adam's (as Burn computes it)
//! and RMSprop's (as PyTorch does), in the widest registers the CPU has.

use super::width::Width;

/// Adam's β₁ and β₂ (PyTorch's and Burn's defaults).
pub(crate) const BETA_1: f32 = 0.9;
pub(crate) const BETA_2: f32 = 0.999;

/// One lane's step of one parameter, with the constants of that step.
#[derive(Clone, Copy, Debug)]
pub(crate) enum LaneStep {
    Adam {
        factor: f32,
        eps: f32,
        rate: f32,
        first: bool,
    },
    Rmsprop {
        alpha: f32,
        epsilon: f32,
        rate: f32,
    },
}

impl LaneStep {
    /// θ, m and v of one lane moved by the gradient g (times `scale`, if given), by the widest
    /// code path this CPU has: AVX-512 holds 16 floats, AVX2 8 and SSE2 4, and each element
    /// takes the same IEEE operations in the same order in all three (no FMA), so the bits are
    /// the same.
    pub(crate) fn apply(self, theta: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32], scale: Option<f32>) {
        self.apply_in(Width::widest(), theta, m, v, g, scale)
    }

    /// [`LaneStep::apply`] in `width`'s registers (`None`: plain code), a width the CPU has.
    pub(crate) fn apply_in(
        self,
        width: Option<Width>,
        theta: &mut [f32],
        m: &mut [f32],
        v: &mut [f32],
        g: &[f32],
        scale: Option<f32>,
    ) {
        match width {
            Some(width) => width.compiled(
                #[inline(always)]
                || self.apply_plain(theta, m, v, g, scale),
            ),
            None => self.apply_plain(theta, m, v, g, scale),
        }
    }

    #[inline(always)]
    pub(crate) fn apply_plain(self, theta: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32], scale: Option<f32>) {
        // One loop per case, with nothing left to decide inside it, so that each vectorises.
        match scale {
            Some(s) => self.elements(theta, m, v, g, |gi| gi * s),
            None => self.elements(theta, m, v, g, |gi| gi),
        }
    }

    #[inline(always)]
    fn elements(self, theta: &mut [f32], m: &mut [f32], v: &mut [f32], g: &[f32], scaled: impl Fn(f32) -> f32) {
        let n = theta.len();
        let (m, v, g) = (&mut m[..n], &mut v[..n], &g[..n]);
        match self {
            // Burn's first step sets m = (1 − β₁) g; later ones β₁ m + (1 − β₁) g (the two
            // differ only in the sign of a zero, which Burn's bits keep).
            LaneStep::Adam {
                factor,
                eps,
                rate,
                first,
            } => {
                let theta_step = |m: f32, v: f32| m * factor / (v.sqrt() + eps) * rate;
                if first {
                    for i in 0..n {
                        let gi = scaled(g[i]);
                        (m[i], v[i]) = (gi * (1.0 - BETA_1), gi * gi * (1.0 - BETA_2));
                        theta[i] -= theta_step(m[i], v[i]);
                    }
                } else {
                    for i in 0..n {
                        let gi = scaled(g[i]);
                        m[i] = m[i] * BETA_1 + gi * (1.0 - BETA_1);
                        v[i] = v[i] * BETA_2 + gi * gi * (1.0 - BETA_2);
                        theta[i] -= theta_step(m[i], v[i]);
                    }
                }
            }
            // PyTorch's kernels: addcmul v·α + ((1 − α)·g)·g, then addcdiv θ + ((−lr)·g) / (√v + ε).
            LaneStep::Rmsprop { alpha, epsilon, rate } => {
                for i in 0..n {
                    let gi = scaled(g[i]);
                    v[i] = v[i] * alpha + (1.0 - alpha) * gi * gi;
                    theta[i] += -rate * gi / (v[i].sqrt() + epsilon);
                }
            }
        }
    }
}
