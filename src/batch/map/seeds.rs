//! The seed of every run of a map, derived from the map's seed and the run's number alone, so a
//! point gives the same bits however the map is sharded, ordered or threaded.
//!
//! The mixing function is SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number
//! generators", OOPSLA 2014; the reference `splitmix64.c` by Vigna): run `n` gets the `n`-th
//! output (counting from 0) of a SplitMix64 generator whose state starts at the map's seed.
//! SplitMix64's output at position `n` is a closed form of `n`, so any run's seed is computed
//! directly, and consecutive outputs are well mixed, so neighbouring points (and the seeds
//! 1, 2, 3 users type) still get unrelated delay-noise streams. Run `n` of point `p` with
//! `K` seeds per point is `p·K + r` for replica `r`.

/// SplitMix64's state increment (the golden ratio, 2⁶⁴/φ).
pub const GOLDEN_GAMMA: u64 = 0x9E37_79B9_7F4A_7C15;

/// SplitMix64's output function: a bijective mix of the 64 bits of `z`.
pub fn splitmix64_mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The `n`-th output (from 0) of SplitMix64 seeded with `seed`.
pub fn splitmix64_nth(seed: u64, n: u64) -> u64 {
    splitmix64_mix(seed.wrapping_add(n.wrapping_add(1).wrapping_mul(GOLDEN_GAMMA)))
}

/// The delay-noise seed of replica `replica` (< `replicas`) of point `point_index`.
pub fn run_seed(map_seed: u64, point_index: u64, replica: u32, replicas: u32) -> u64 {
    let run = point_index
        .wrapping_mul(u64::from(replicas))
        .wrapping_add(u64::from(replica));
    splitmix64_nth(map_seed, run)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix64_matches_the_reference_outputs_for_seed_zero() {
        // splitmix64.c with x = 0: the published first five outputs
        let expected = [
            0xE220_A839_7B1D_CDAF,
            0x6E78_9E6A_A1B9_65F4,
            0x06C4_5D18_8009_454F,
            0xF88B_B8A8_724C_81EC,
            0x1B39_896A_51A8_749B,
        ];
        let got: Vec<u64> = (0..5).map(|n| splitmix64_nth(0, n)).collect();
        assert_eq!(got, expected);
    }

    #[test]
    fn replicas_of_a_point_follow_each_other_in_the_stream() {
        assert_eq!(run_seed(7, 0, 0, 1), splitmix64_nth(7, 0));
        assert_eq!(run_seed(7, 3, 1, 4), splitmix64_nth(7, 13));
        assert_ne!(run_seed(7, 3, 1, 4), run_seed(8, 3, 1, 4));
    }
}
