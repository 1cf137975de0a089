//! Seeded random streams.
//!
//! Every random number a run uses comes from a stream derived from `(seed, purpose, index)`, never
//! from Burn's process-global RNG. Episode `e` of a run always sees the same stream whether the run
//! is alone, inside a parallel sweep, or resumed after an interruption, so nothing but the seed
//! needs saving.

use rand::rngs::StdRng;
use rand::SeedableRng;

/// What a stream is used for; each purpose has its own key space.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Stream {
    /// Initial parameters (index = draw number, for re-draws).
    Init = 1,
    /// Training episode `index`: its reset and its action samples.
    Episode = 2,
    /// Evaluation episode `index`.
    Evaluation = 3,
    /// Evaluation episodes of the initialisation filter.
    InitFilter = 4,
    /// A report's bootstrap (index = which statistic of which method or pair).
    Bootstrap = 5,
    /// A copy's episode in a vector of environments (index = copy·2³² + its episode): its reset.
    Reset = 6,
    /// Rollout `index` of a run shaped by rollouts: its action samples.
    Rollout = 7,
    /// Rollout `index`'s minibatches (PPO): each epoch's permutation of its samples, in turn.
    Minibatch = 8,
}

/// The ChaCha12 stream keyed by `(seed, purpose, index)`.
pub fn stream(seed: u64, purpose: Stream, index: u64) -> StdRng {
    let mut key = [0u8; 32];
    key[0..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&(purpose as u64).to_le_bytes());
    key[16..24].copy_from_slice(&index.to_le_bytes());
    StdRng::from_seed(key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(7, Stream::Episode, 3).random();
        let b: u64 = stream(7, Stream::Episode, 3).random();
        let c: u64 = stream(7, Stream::Episode, 4).random();
        let d: u64 = stream(7, Stream::Evaluation, 3).random();
        let e: u64 = stream(8, Stream::Episode, 3).random();
        assert_eq!(a, b);
        assert!(a != c && a != d && a != e && c != d);
    }
}
