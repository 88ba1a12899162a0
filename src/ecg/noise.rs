//! Measurement noise: white Gaussian noise, random baseline wander and mains interference,
//! from a seeded generator of the ECG's own.
//!
//! The generator is PCG64 (`Lcg128Xsl64`, as the model's delay noise), on a stream of its own
//! ([`ECG_STREAM`]) so that the ECG's noise never repeats the model's ξ draws for the same seed.
//! Every draw is written out here, so results are bit-stable across crate versions: a uniform is
//! `u = (next_u64 >> 11)·2⁻⁵³` in [0, 1); a standard normal comes from the ziggurat of Marsaglia
//! and Tsang (J. Stat. Softw. 5(8), 2000) in Doornik's ZIGNOR form (2005: 128 layers,
//! `R = 3.442619855899`, `V = 9.91256303526217·10⁻³`, layer from the low 7 bits of the same draw,
//! Marsaglia's tail method below the base), its table built with the pure-Rust `libm` `exp` and
//! `ln`, as `exp`, `sin` and `cos` in this module's siblings: IEEE basic operations only, so the
//! same bits on every machine. About 98.8 % of normals cost one draw and one multiplication (the
//! polar method before it paid a `ln`, a `sqrt` and a division per pair, two thirds of the
//! synthesiser's time with noise on). Per sample, in this order: the white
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

/// Layers of the ziggurat.
const ZIGNOR_LAYERS: usize = 128;
/// Where the base layer's tail starts.
const ZIGNOR_R: f64 = 3.442619855899;
/// The area of each layer (of the unnormalised density `exp(−x²/2)`).
const ZIGNOR_V: f64 = 9.91256303526217e-3;

/// The ziggurat's table: `x[i]` the right edge of layer `i` (`x[0] = V/f(R)`, the base's width
/// as a rectangle of area `V`; `x[1] = R`; `x[128] = 0`), `ratio[i] = x[i+1]/x[i]`.
#[derive(Debug, Clone)]
struct Ziggurat {
    x: [f64; ZIGNOR_LAYERS + 1],
    ratio: [f64; ZIGNOR_LAYERS],
}

impl Ziggurat {
    fn new() -> Ziggurat {
        let mut x = [0.0; ZIGNOR_LAYERS + 1];
        let mut f = elementary::exp(-0.5 * ZIGNOR_R * ZIGNOR_R);
        x[0] = ZIGNOR_V / f;
        x[1] = ZIGNOR_R;
        for i in 2..ZIGNOR_LAYERS {
            x[i] = (-2.0 * libm::log(ZIGNOR_V / x[i - 1] + f)).sqrt();
            f = elementary::exp(-0.5 * x[i] * x[i]);
        }
        let mut ratio = [0.0; ZIGNOR_LAYERS];
        for (i, r) in ratio.iter_mut().enumerate() {
            *r = x[i + 1] / x[i];
        }
        Ziggurat { x, ratio }
    }
}

/// The noise source of one synthesiser.
#[derive(Debug, Clone)]
pub struct MeasurementNoise {
    rng: Pcg64,
    ziggurat: Ziggurat,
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
            ziggurat: Ziggurat::new(),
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

    /// A uniform in (0, 1]: the argument of a logarithm.
    #[inline]
    fn unit_open(&mut self) -> f64 {
        ((self.rng.next_u64() >> 11) + 1) as f64 * UNIT_53
    }

    /// One standard normal value (ZIGNOR; see the module's note).
    #[inline]
    pub fn normal(&mut self) -> f64 {
        loop {
            let bits = self.rng.next_u64();
            let z = &self.ziggurat;
            let u = 2.0 * ((bits >> 11) as f64 * UNIT_53) - 1.0;
            let layer = (bits & (ZIGNOR_LAYERS as u64 - 1)) as usize;
            // inside the rectangle every layer shares with the one above
            if u.abs() < z.ratio[layer] {
                return u * z.x[layer];
            }
            if layer == 0 {
                return self.normal_tail(u < 0.0);
            }
            // the wedge: accept under the density
            let x = u * z.x[layer];
            let f0 = elementary::exp(-0.5 * (z.x[layer] * z.x[layer] - x * x));
            let f1 = elementary::exp(-0.5 * (z.x[layer + 1] * z.x[layer + 1] - x * x));
            if f1 + self.unit() * (f0 - f1) < 1.0 {
                return x;
            }
        }
    }

    /// A normal beyond `±ZIGNOR_R` (Marsaglia 1964): `x = ln(u₁)/R`, `y = ln(u₂)` until
    /// `−2y ≥ x²`, then `R − x` (negated for the lower tail).
    #[cold]
    fn normal_tail(&mut self, negative: bool) -> f64 {
        loop {
            let x = libm::log(self.unit_open()) / ZIGNOR_R;
            let y = libm::log(self.unit_open());
            if -2.0 * y >= x * x {
                return if negative { x - ZIGNOR_R } else { ZIGNOR_R - x };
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

    /// `Φ(x)`, the standard normal CDF.
    fn phi(x: f64) -> f64 {
        0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
    }

    #[test]
    fn the_ziggurat_table_closes_on_the_constants() {
        let z = Ziggurat::new();
        let f = |x: f64| (-0.5 * x * x).exp();
        // the base: rectangle R·f(R) plus the tail ∫_R^∞ f = √(π/2)·erfc(R/√2) makes V
        let tail =
            (std::f64::consts::PI / 2.0).sqrt() * libm::erfc(ZIGNOR_R / std::f64::consts::SQRT_2);
        assert!((ZIGNOR_R * f(ZIGNOR_R) + tail - ZIGNOR_V).abs() < 1e-12);
        // every layer has area V, the top one too (x[128] = 0, f(0) = 1); the published R and V
        // carry 13 and 15 digits, and the recurrence walks their error up to 1.2e-9 at the top
        for i in 1..ZIGNOR_LAYERS {
            let area = z.x[i] * (f(z.x[i + 1]) - f(z.x[i]));
            assert!((area / ZIGNOR_V - 1.0).abs() < 5e-9, "layer {i}: {area}");
        }
        assert!(z.x.windows(2).skip(1).all(|w| w[1] < w[0]));
    }

    #[test]
    fn normals_pass_kolmogorov_smirnov_and_fill_the_tails() {
        let mut noise = MeasurementNoise::new(&config(1.0, 0.0), 11);
        let n = 1_000_000;
        let mut values: Vec<f64> = (0..n).map(|_| noise.normal()).collect();
        let beyond_r = values.iter().filter(|v| v.abs() > ZIGNOR_R).count();
        values.sort_by(f64::total_cmp);
        let d = values
            .iter()
            .enumerate()
            .map(|(i, &v)| {
                let cdf = phi(v);
                (cdf - i as f64 / n as f64).max((i + 1) as f64 / n as f64 - cdf)
            })
            .fold(0.0, f64::max);
        // the 0.1 % critical value of the KS statistic
        assert!(d < 1.95 / (n as f64).sqrt(), "D = {d}");
        // the tail beyond R, 2(1 − Φ(R)) = 5.8e-4: 576 expected, sd 24
        let expected = 2.0 * (1.0 - phi(ZIGNOR_R)) * n as f64;
        assert!(
            (beyond_r as f64 - expected).abs() < 5.0 * expected.sqrt(),
            "{beyond_r} vs {expected}"
        );
        assert!(values[n - 1] > 4.0 && values[0] < -4.0);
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
