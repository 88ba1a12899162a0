//! The stochastic part of the delays: `θ → θ + ξ`, `ξ ~ U[-ξ̂, ξ̂]`, independent for the heart
//! (cNa) and the vessels (vNa), drawn once per cardiac cycle or at every step.
//!
//! The generator is named and fixed here — PCG64 (`Lcg128Xsl64`, O'Neill 2014) seeded through
//! `SeedableRng::seed_from_u64` — and the uniform draw is written out rather than taken from a
//! distribution crate whose algorithm may change between versions: `u = (next_u64 >> 11)·2⁻⁵³`
//! in [0, 1), `ξ = ξ̂ (2u - 1)`. The same seed and the same sequence of commands therefore give
//! bit-identical output on every machine. Draw order per event: ξ_cNa, then ξ_vNa.

use std::fmt;
use std::str::FromStr;

use rand::{Rng as _, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::error::ParamError;

/// When new delay noise is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum NoiseMode {
    /// One ξ per cardiac cycle, drawn at each beat and held until the next (the paper's choice:
    /// noradrenaline buffers the sympathetic input over a cycle).
    #[default]
    PerBeat,
    /// A new ξ at every integration step (the paper's "continuous" variant).
    PerStep,
}

impl NoiseMode {
    /// The mode's name in config files, services and CSV.
    pub fn name(self) -> &'static str {
        match self {
            NoiseMode::PerBeat => "per-beat",
            NoiseMode::PerStep => "per-step",
        }
    }
}

impl fmt::Display for NoiseMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for NoiseMode {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "per-beat" => Ok(NoiseMode::PerBeat),
            "per-step" => Ok(NoiseMode::PerStep),
            _ => Err(ParamError::UnknownNoiseMode {
                name: echo_excerpt(s),
            }),
        }
    }
}

/// `text` as it may be echoed back in an error: a name from a peer can be any length, and the
/// error travels to the service reply, stderr and `/rosout`. Longer than 40 characters, it is
/// cut with its length stated.
fn echo_excerpt(text: &str) -> String {
    const MAX_CHARS: usize = 40;
    if text.chars().count() <= MAX_CHARS {
        return text.to_owned();
    }
    let head: String = text.chars().take(MAX_CHARS).collect();
    format!("{head}… ({} bytes)", text.len())
}

/// The seeded source of delay noise.
#[derive(Debug, Clone)]
pub struct DelayNoise {
    rng: Pcg64,
    /// ξ̂_cNa, s.
    pub amplitude_cna_s: f64,
    /// ξ̂_vNa, s.
    pub amplitude_vna_s: f64,
}

/// `2⁻⁵³`: scales the top 53 bits of a u64 onto [0, 1).
const UNIT_53: f64 = 1.0 / (1u64 << 53) as f64;

impl DelayNoise {
    /// A source with the given seed and amplitudes (s).
    pub fn new(seed: u64, amplitude_cna_s: f64, amplitude_vna_s: f64) -> DelayNoise {
        DelayNoise {
            rng: Pcg64::seed_from_u64(seed),
            amplitude_cna_s,
            amplitude_vna_s,
        }
    }

    /// Restarts the generator from `seed`.
    pub fn reseed(&mut self, seed: u64) {
        self.rng = Pcg64::seed_from_u64(seed);
    }

    /// Whether any noise is configured (no draws are made otherwise).
    #[inline]
    pub fn is_active(&self) -> bool {
        self.amplitude_cna_s > 0.0 || self.amplitude_vna_s > 0.0
    }

    #[inline]
    fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * UNIT_53
    }

    /// Draws (ξ_cNa, ξ_vNa) in seconds, each uniform on [-ξ̂, ξ̂).
    #[inline]
    pub fn draw(&mut self) -> (f64, f64) {
        let u_c = self.unit();
        let u_v = self.unit();
        (
            self.amplitude_cna_s * (2.0 * u_c - 1.0),
            self.amplitude_vna_s * (2.0 * u_v - 1.0),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unknown_mode_is_echoed_cut_to_forty_characters() {
        let long = "x".repeat(10_000);
        let err = long.parse::<NoiseMode>().unwrap_err().to_string();
        assert!(err.len() < 200, "{} bytes echoed", err.len());
        assert!(err.contains("(10000 bytes)"), "{err}");
        let short = "sometimes".parse::<NoiseMode>().unwrap_err().to_string();
        assert!(short.contains("`sometimes`"), "{short}");
    }

    #[test]
    fn draws_stay_within_the_amplitude_and_fill_it() {
        let mut noise = DelayNoise::new(7, 1.0, 0.25);
        let (mut min_c, mut max_c, mut sum_c) = (f64::MAX, f64::MIN, 0.0);
        let n = 100_000;
        for _ in 0..n {
            let (c, v) = noise.draw();
            assert!((-1.0..1.0).contains(&c));
            assert!((-0.25..0.25).contains(&v));
            min_c = min_c.min(c);
            max_c = max_c.max(c);
            sum_c += c;
        }
        assert!(min_c < -0.999 && max_c > 0.999);
        // mean of U[-1,1) over 1e5 draws: sd 0.577/√1e5 ≈ 0.0018; 5 sd
        assert!((sum_c / n as f64).abs() < 0.01);
    }

    #[test]
    fn the_sequence_is_pinned_by_the_seed() {
        let a: Vec<_> = (0..5)
            .map(|_| DelayNoise::new(42, 1.0, 1.0))
            .map(|mut n| n.draw())
            .collect();
        assert!(a.windows(2).all(|w| w[0] == w[1]));
        let mut n1 = DelayNoise::new(42, 1.0, 1.0);
        let mut n2 = DelayNoise::new(43, 1.0, 1.0);
        assert_ne!(n1.draw(), n2.draw());
    }

    #[test]
    fn mode_names_round_trip() {
        for m in [NoiseMode::PerBeat, NoiseMode::PerStep] {
            assert_eq!(m.name().parse::<NoiseMode>().unwrap(), m);
        }
        assert!("sometimes".parse::<NoiseMode>().is_err());
    }
}
