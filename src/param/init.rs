use rand::rngs::StdRng;
use rand::RngExt;
use serde::{Deserialize, Serialize};

/// How a network's dense layers start.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Init {
    /// Xavier-uniform weights, zero biases (pgrad's networks; the study's actor-critic).
    #[default]
    Xavier,
    /// PyTorch's `nn.Linear` default: weights and biases U(±1/√fan_in) (the study's REINFORCE).
    Torch,
    /// Orthogonal weights times a gain, zero biases (Stable-Baselines3's networks: gain √2 on
    /// hidden layers, 0.01 on a policy's output layer, 1 on a value's).
    Orthogonal,
}

impl Init {
    pub fn is_xavier(&self) -> bool {
        *self == Init::Xavier
    }
}

/// `--init` offers these; PyTorch's default is the study's choice `torch-init`.
impl crate::choices::Choices for Init {
    const ALL: &'static [Self] = &[Init::Xavier, Init::Orthogonal];
}

/// U(−1/√fan_in, 1/√fan_in) for `n` numbers, from the run's own RNG.
pub fn torch_uniform(rng: &mut StdRng, fan_in: usize, n: usize) -> Vec<f32> {
    let b = 1.0 / (fan_in as f64).sqrt();
    (0..n).map(|_| rng.random_range(-b..b) as f32).collect()
}

/// Xavier (Glorot) uniform weights, U(−a, a) with a = √(6 / (fan_in + fan_out)), drawn on the host
/// from the run's own RNG so that initialisation never touches Burn's process-global generator.
pub fn xavier_uniform(rng: &mut StdRng, fan_in: usize, fan_out: usize) -> Vec<f32> {
    let a = (6.0 / (fan_in + fan_out) as f64).sqrt();
    (0..fan_in * fan_out).map(|_| rng.random_range(-a..a) as f32).collect()
}

/// n standard normal draws (Box–Muller on the run's own RNG, both of each pair used).
fn standard_normals(rng: &mut StdRng, n: usize) -> Vec<f64> {
    let mut out = Vec::with_capacity(n + 1);
    while out.len() < n {
        // 1 − U lies in (0, 1]: its logarithm is finite.
        let (u1, u2): (f64, f64) = (1.0 - rng.random::<f64>(), rng.random::<f64>());
        let r = (-2.0 * u1.ln()).sqrt();
        let angle = std::f64::consts::TAU * u2;
        out.extend([r * angle.cos(), r * angle.sin()]);
    }
    out.truncate(n);
    out
}

/// Orthogonal weights (Saxe et al. 2014, as `torch.nn.init.orthogonal_`): a [fan_in, fan_out]
/// matrix W (row-major, as `burn::nn::Linear` holds it) whose columns are orthonormal where
/// fan_in ≥ fan_out (WᵀW = I), its rows otherwise (WWᵀ = I), times `gain`. Drawn as standard
/// normals, then made orthonormal by modified Gram–Schmidt in f64 (the R of the QR with a
/// positive diagonal, torch's sign convention).
pub fn orthogonal(rng: &mut StdRng, fan_in: usize, fan_out: usize, gain: f64) -> Vec<f32> {
    let (long, short) = (fan_in.max(fan_out), fan_in.min(fan_out));
    let mut q: Vec<Vec<f64>> = standard_normals(rng, long * short)
        .chunks(long)
        .map(<[f64]>::to_vec)
        .collect();
    for j in 0..short {
        for k in 0..j {
            let dot: f64 = q[j].iter().zip(&q[k]).map(|(a, b)| a * b).sum();
            let (done, rest) = q.split_at_mut(j);
            for (x, y) in rest[0].iter_mut().zip(&done[k]) {
                *x -= dot * y;
            }
        }
        let norm = q[j].iter().map(|x| x * x).sum::<f64>().sqrt();
        q[j].iter_mut().for_each(|x| *x /= norm);
    }
    // q[j] is the j-th orthonormal vector, of length `long`.
    let mut w = vec![0.0f32; fan_in * fan_out];
    for i in 0..fan_in {
        for o in 0..fan_out {
            let v = if fan_in >= fan_out { q[o][i] } else { q[i][o] };
            w[i * fan_out + o] = (gain * v) as f32;
        }
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    /// WᵀW = g²I for a square and a tall layer, WWᵀ = g²I for a wide one, up to rounding.
    #[test]
    fn orthogonal_weights_are_orthonormal_times_the_gain() {
        for (fan_in, fan_out, gain) in [(6, 6, 2f64.sqrt()), (64, 4, 1.0), (4, 64, 2f64.sqrt()), (64, 2, 0.01)] {
            let mut rng = StdRng::seed_from_u64(7);
            let w = orthogonal(&mut rng, fan_in, fan_out, gain);
            let at = |i: usize, o: usize| w[i * fan_out + o] as f64;
            let (n, dot): (usize, Box<dyn Fn(usize, usize) -> f64>) = if fan_in >= fan_out {
                (fan_out, Box::new(|a, b| (0..fan_in).map(|i| at(i, a) * at(i, b)).sum()))
            } else {
                (fan_in, Box::new(|a, b| (0..fan_out).map(|o| at(a, o) * at(b, o)).sum()))
            };
            for a in 0..n {
                for b in 0..n {
                    let expected = if a == b { gain * gain } else { 0.0 };
                    assert!(
                        (dot(a, b) - expected).abs() < 1e-5 * gain * gain.max(1.0),
                        "{fan_in}x{fan_out} ({a},{b}): {}",
                        dot(a, b)
                    );
                }
            }
            let mut again = StdRng::seed_from_u64(7);
            assert_eq!(w, orthogonal(&mut again, fan_in, fan_out, gain), "reproducible");
        }
    }
}
