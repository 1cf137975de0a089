use rand::rngs::StdRng;
use rand::RngExt;

/// Xavier (Glorot) uniform weights, U(−a, a) with a = √(6 / (fan_in + fan_out)), drawn on the host
/// from the run's own RNG so that initialisation never touches Burn's process-global generator.
pub fn xavier_uniform(rng: &mut StdRng, fan_in: usize, fan_out: usize) -> Vec<f32> {
    let a = (6.0 / (fan_in + fan_out) as f64).sqrt();
    (0..fan_in * fan_out).map(|_| rng.random_range(-a..a) as f32).collect()
}
