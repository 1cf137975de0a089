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
}

impl Init {
    pub fn is_xavier(&self) -> bool {
        *self == Init::Xavier
    }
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
