//! Seeded, named random streams: one `seed` parameter, one independent stream per name
//! (`splitmix64(seed ^ fnv1a64(name))` seeds a Xoshiro256++), so switching one sensor off or
//! adding a new stream never changes another stream's numbers.

use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;
use rand_xoshiro::Xoshiro256PlusPlus;
use serde::{Deserialize, Serialize};

/// 64-bit FNV-1a hash of a stream name.
pub fn fnv1a64(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// One step of SplitMix64 (Steele, Lea & Flood 2014), used as a seed mixer.
pub fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// Per-stream seed derived from the master seed and the stream's name.
pub fn stream_seed(seed: u64, name: &str) -> u64 {
    splitmix64(seed ^ fnv1a64(name))
}

/// A named Gaussian noise stream; its state is part of the FMU state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NoiseStream {
    rng: Xoshiro256PlusPlus,
}

impl NoiseStream {
    /// The stream `name` of master seed `seed`.
    pub fn new(seed: u64, name: &str) -> Self {
        NoiseStream {
            rng: Xoshiro256PlusPlus::seed_from_u64(stream_seed(seed, name)),
        }
    }

    /// One standard normal deviate. (Inline: eight a step in the SensorSuite; the call
    /// crossed crates.)
    #[inline]
    pub fn standard_normal(&mut self) -> f64 {
        self.rng.sample(StandardNormal)
    }

    /// One N(0, σ²) deviate. A deviate is drawn even for σ = 0, so the stream's position
    /// does not depend on σ.
    #[inline]
    pub fn normal(&mut self, sigma: f64) -> f64 {
        sigma * self.standard_normal()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = NoiseStream::new(7, "depth");
        let mut b = NoiseStream::new(7, "depth");
        let mut c = NoiseStream::new(7, "gravimeter");
        let mut d = NoiseStream::new(8, "depth");
        let va: Vec<f64> = (0..10).map(|_| a.standard_normal()).collect();
        let vb: Vec<f64> = (0..10).map(|_| b.standard_normal()).collect();
        let vc: Vec<f64> = (0..10).map(|_| c.standard_normal()).collect();
        let vd: Vec<f64> = (0..10).map(|_| d.standard_normal()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
        assert_ne!(va, vd);
    }

    #[test]
    fn fnv_matches_reference_vector() {
        // FNV-1a 64 test vector: "a" -> 0xaf63dc4c8601ec8c.
        assert_eq!(fnv1a64("a"), 0xaf63_dc4c_8601_ec8c);
        assert_eq!(fnv1a64(""), 0xcbf2_9ce4_8422_2325);
    }
}
