//! π's log-probability and entropy as Burn expressions on the policy's outputs: the pieces every
//! learner's loss is written with on its reference path (the learners' own file each holds its
//! loss; the fast path seeds the same gradient on the outputs, tested equal).
//!
//! A softmax policy's outputs are its logits h(s, ·, θ); a Gaussian's are (μ, ln σ) for one real
//! action.

use crate::env::Action;
use crate::param::Distribution;
use burn::prelude::*;
use burn::tensor::activation::log_softmax;

/// ½ ln(2π).
const HALF_LN_TWO_PI: f64 = 0.918_938_533_204_672_8;

/// ln π(A_t|S_t, θ) of each row of `z` (`[B, outputs]`), as a `[B]` tensor.
pub fn log_prob(z: Tensor<2>, actions: &[Action], distribution: Distribution) -> Tensor<1> {
    let [b, _] = z.dims();
    let device = z.device();
    match distribution {
        Distribution::Softmax => {
            let index: Vec<i64> = actions.iter().map(|a| a.index() as i64).collect();
            let index = Tensor::<2, Int>::from_data(TensorData::new(index, [b, 1]), &device);
            log_softmax(z, 1).gather(1, index).reshape([b])
        }
        Distribution::Gaussian => {
            let (mu, ln_sigma) = gaussian(z);
            let a: Vec<f32> = actions.iter().map(|a| a.value()).collect();
            let a = Tensor::<1>::from_data(TensorData::new(a, [b]), &device);
            // −(a − μ)²/(2σ²) − ln σ − ½ ln 2π
            let standardised = (a - mu) / ln_sigma.clone().exp();
            -(standardised.square() * 0.5) - ln_sigma - HALF_LN_TWO_PI
        }
    }
}

/// H(π(·|S_t, θ)) of each row of `z`, as a `[B]` tensor: −Σ_j p_j ln p_j, or ½ ln(2πe) + ln σ.
pub fn entropy(z: Tensor<2>, distribution: Distribution) -> Tensor<1> {
    let [b, _] = z.dims();
    match distribution {
        Distribution::Softmax => {
            let ln_p = log_softmax(z, 1);
            -(ln_p.clone().exp() * ln_p).sum_dim(1).reshape([b])
        }
        Distribution::Gaussian => gaussian(z).1 + (HALF_LN_TWO_PI + 0.5),
    }
}

/// μ and ln σ, the two columns of a Gaussian's outputs, each as a `[B]` tensor.
fn gaussian(z: Tensor<2>) -> (Tensor<1>, Tensor<1>) {
    let [b, _] = z.dims();
    let mu = z.clone().slice([0..b, 0..1]).reshape([b]);
    let ln_sigma = z.slice([0..b, 1..2]).reshape([b]);
    (mu, ln_sigma)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::Backend;

    fn tensor(x: &[f32], rows: usize) -> Tensor<2> {
        let device = Backend::Ndarray.device();
        Tensor::from_data(TensorData::new(x.to_vec(), [rows, x.len() / rows]), &device)
    }

    fn floats(t: Tensor<1>) -> Vec<f32> {
        t.into_data().try_to_vec::<f32>().expect("f32")
    }

    /// Against π computed by hand: logits (0, ln 3) give π = (¼, ¾), H = −¼ ln ¼ − ¾ ln ¾.
    #[test]
    fn a_softmaxs_log_prob_and_entropy_by_hand() {
        let z = tensor(&[0.0, 3f32.ln(), 1.0, 1.0], 2);
        let lp = floats(log_prob(
            z.clone(),
            &[Action::Discrete(1), Action::Discrete(0)],
            Distribution::Softmax,
        ));
        assert!((lp[0] - 0.75f32.ln()).abs() < 1e-6, "{lp:?}");
        assert!((lp[1] - 0.5f32.ln()).abs() < 1e-6, "{lp:?}");
        let h = floats(entropy(z, Distribution::Softmax));
        let want = -(0.25f64 * 0.25f64.ln() + 0.75 * 0.75f64.ln());
        assert!((h[0] as f64 - want).abs() < 1e-6, "{h:?}");
        assert!((h[1] as f64 - 2f64.ln()).abs() < 1e-6, "{h:?}");
    }

    /// Against the normal density: μ 0.5, σ 2 at a = 1.5 gives ln(e^{−1/8} / (2 √(2π))).
    #[test]
    fn a_gaussians_log_prob_and_entropy_by_hand() {
        let z = tensor(&[0.5, 2f32.ln()], 1);
        let lp = floats(log_prob(z.clone(), &[Action::Continuous(1.5)], Distribution::Gaussian));
        let want = -0.125 - 2f64.ln() - 0.5 * (2.0 * std::f64::consts::PI).ln();
        assert!((lp[0] as f64 - want).abs() < 1e-6, "{lp:?} vs {want}");
        let h = floats(entropy(z, Distribution::Gaussian));
        let want = 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E).ln() + 2f64.ln();
        assert!((h[0] as f64 - want).abs() < 1e-6, "{h:?} vs {want}");
    }
}
