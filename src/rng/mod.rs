//! Seed derivation: every random stream comes from (seed, purpose, index...), so results never
//! depend on thread count or on the order in which work is scheduled.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

/// Purpose tags: the first part of every derived stream, so streams for different jobs never
/// coincide.
pub mod purpose {
    pub const TERRAIN: u64 = 0x7e44a1;
    pub const SIMULATE: u64 = 0x51a7;
    pub const PLANNER: u64 = 0x9a77;
    pub const EXECUTE: u64 = 0xe8ec;
    pub const EXPERIMENT: u64 = 0xe4be;
}

/// SplitMix64 finaliser: a bijective, well-mixing step used to combine seed parts.
#[inline]
pub fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A seed for the stream named by `parts` under `seed`.
pub fn derive(seed: u64, parts: &[u64]) -> u64 {
    parts
        .iter()
        .fold(splitmix64(seed), |acc, &p| splitmix64(acc ^ splitmix64(p)))
}

/// The generator for the stream named by `parts` under `seed`.
pub fn stream(seed: u64, parts: &[u64]) -> Xoshiro256PlusPlus {
    Xoshiro256PlusPlus::seed_from_u64(derive(seed, parts))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_by_every_part() {
        let a = derive(1, &[2, 3]);
        assert_eq!(a, derive(1, &[2, 3]));
        assert_ne!(a, derive(1, &[3, 2]));
        assert_ne!(a, derive(2, &[2, 3]));
        assert_ne!(a, derive(1, &[2]));
    }
}
