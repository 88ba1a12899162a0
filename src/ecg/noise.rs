//! Measurement noise: white Gaussian noise, random baseline wander and mains interference,
//! from a seeded generator of the ECG's own.
//!
//! The generator is PCG64 (`Lcg128Xsl64`, as the model's delay noise), on a stream of its own
//! ([`ECG_STREAM`]) so that the ECG's noise never repeats the model's ξ draws for the same seed.
//! Every draw is written out here, so results are bit-stable across crate versions: a uniform is
//! `u = (next_u64 >> 11)·2⁻⁵³` in [0, 1); a normal pair comes from Marsaglia's polar method
//! (`v₁, v₂ = 2u − 1` until `0 < s = v₁² + v₂² < 1`, then `vᵢ·√(−2 ln s / s)`, `ln` from the
//! pure-Rust `libm` crate, as `exp`, `sin` and `cos` in this module's siblings: IEEE basic
//! operations only, so the same bits on every machine), first value used first. Per sample, in this order: the white
//! value (if `noise_mv > 0`), the wander innovation (if `wander_mv > 0`). The sequence depends
//! only on the seed, the configuration and the sample index, never on how samples are asked for.

use rand::Rng as _;
use rand_pcg::Pcg64;

use crate::model::elementary;

use super::config::EcgConfig;
use super::oscillator::Oscillator;

/// The PCG stream (increment selector) of ECG noise: "ECG" in ASCII.
pub const ECG_STREAM: u128 = 0x45_43_47;
/// Corner frequency of the baseline wander's first-order low-pass, Hz (below the 0.5 Hz that
/// ECG high-pass filters remove).
pub const WANDER_CORNER_HZ: f64 = 0.3;

/// `2⁻⁵³`.
const UNIT_53: f64 = 1.0 / (1u64 << 53) as f64;

/// The noise source of one synthesiser.
#[derive(Debug, Clone)]
pub struct MeasurementNoise {
    rng: Pcg64,
    spare: Option<f64>,
    white_mv: f64,
    wander_mv: f64,
    /// `a = exp(−2π f_c/f_s)`: the wander's pole.
    wander_pole: f64,
    /// `√(1 − a²)`: keeps the wander's variance at `wander_mv²`.
    wander_gain: f64,
    wander_state_mv: Option<f64>,
    mains_mv: f64,
    mains: Oscillator,
}

impl MeasurementNoise {
    /// The noise of `config` from `seed`.
    pub fn new(config: &EcgConfig, seed: u64) -> MeasurementNoise {
        let state = ((seed as u128) << 64) | (seed ^ 0x9e37_79b9_7f4a_7c15) as u128;
        let rng = Pcg64::new(state, ECG_STREAM);
        let pole =
            elementary::exp(-2.0 * std::f64::consts::PI * WANDER_CORNER_HZ / config.sample_rate_hz);
        MeasurementNoise {
            rng,
            spare: None,
            white_mv: config.noise_mv,
            wander_mv: config.wander_mv,
            wander_pole: pole,
            wander_gain: (1.0 - pole * pole).sqrt(),
            wander_state_mv: None,
            mains_mv: config.mains_mv,
            mains: Oscillator::new(config.mains_hz / config.sample_rate_hz, 0.0),
        }
    }

    #[inline]
    fn unit(&mut self) -> f64 {
        (self.rng.next_u64() >> 11) as f64 * UNIT_53
    }

    /// One standard normal value.
    #[inline]
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare.take() {
            return z;
        }
        loop {
            let v1 = 2.0 * self.unit() - 1.0;
            let v2 = 2.0 * self.unit() - 1.0;
            let s = v1 * v1 + v2 * v2;
            if s > 0.0 && s < 1.0 {
                let m = (-2.0 * libm::log(s) / s).sqrt();
                self.spare = Some(v2 * m);
                return v1 * m;
            }
        }
    }

    /// The noise of sample `index`, mV. Must be called once per sample, in index order.
    #[inline]
    pub fn next(&mut self, index: u64) -> f64 {
        let mut noise = 0.0;
        if self.white_mv > 0.0 {
            noise += self.white_mv * self.normal();
        }
        if self.wander_mv > 0.0 {
            let innovation = self.wander_mv * self.normal();
            let w = match self.wander_state_mv {
                // the first value is drawn from the stationary distribution
                None => innovation,
                Some(w) => self.wander_pole * w + self.wander_gain * innovation,
            };
            self.wander_state_mv = Some(w);
            noise += w;
        }
        if self.mains_mv > 0.0 {
            noise += self.mains_mv * self.mains.at(index).1;
        }
        noise
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(noise_mv: f64, wander_mv: f64) -> EcgConfig {
        EcgConfig {
            noise_mv,
            wander_mv,
            ..EcgConfig::default()
        }
    }

    #[test]
    fn white_noise_has_the_configured_spread_and_no_offset() {
        let mut noise = MeasurementNoise::new(&config(0.05, 0.0), 3);
        let n = 200_000;
        let values: Vec<f64> = (0..n).map(|i| noise.next(i)).collect();
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        // sd of the mean 0.05/√2e5 ≈ 1.1e-4 mV: 5 sd; sd of the variance estimate ≈ 0.3 %
        assert!(mean.abs() < 6e-4, "{mean}");
        assert!((var.sqrt() / 0.05 - 1.0).abs() < 0.015, "{}", var.sqrt());
    }

    #[test]
    fn wander_is_slow_and_has_the_configured_rms() {
        let mut noise = MeasurementNoise::new(&config(0.0, 0.1), 9);
        let values: Vec<f64> = (0..2_000_000).map(|i| noise.next(i)).collect();
        let rms = (values.iter().map(|v| v * v).sum::<f64>() / values.len() as f64).sqrt();
        // 4000 s of a 0.3-Hz process: about 7500 independent stretches
        assert!((rms / 0.1 - 1.0).abs() < 0.05, "{rms}");
        let step_rms = (values
            .windows(2)
            .map(|w| (w[1] - w[0]).powi(2))
            .sum::<f64>()
            / values.len() as f64)
            .sqrt();
        // an AR(1) with pole a moves by √(2(1 − a)) of its RMS per step: the corner is right
        let a = (-2.0 * std::f64::consts::PI * WANDER_CORNER_HZ / 500.0).exp();
        let expected = (2.0 * (1.0 - a)).sqrt();
        assert!((step_rms / rms / expected - 1.0).abs() < 0.05, "{step_rms}");
    }

    #[test]
    fn the_seed_pins_the_sequence_and_differs_from_the_models_stream() {
        let draw = |seed| {
            let mut n = MeasurementNoise::new(&config(1.0, 0.0), seed);
            (0..8).map(|i| n.next(i)).collect::<Vec<_>>()
        };
        assert_eq!(draw(42), draw(42));
        assert_ne!(draw(42), draw(43));
        let mut model = crate::model::delay_noise::DelayNoise::new(42, 1.0, 1.0);
        let mut ecg = MeasurementNoise::new(&config(1.0, 0.0), 42);
        let (c, _) = model.draw();
        assert_ne!(c, 2.0 * ecg.unit() - 1.0);
    }

    #[test]
    fn mains_is_a_sine_at_the_mains_frequency() {
        let c = EcgConfig {
            mains_mv: 0.2,
            mains_hz: 60.0,
            ..EcgConfig::default()
        };
        let mut noise = MeasurementNoise::new(&c, 1);
        for i in 0..1000u64 {
            let expected = 0.2 * (2.0 * std::f64::consts::PI * 60.0 * i as f64 / 500.0).sin();
            assert!((noise.next(i) - expected).abs() < 1e-9);
        }
    }
}
