//! What a synthesiser is asked to make: sample rate, measurement noise, respiratory modulation.
//! Checked as a whole before anything is built ([`EcgConfig::validate`]); a bad value comes
//! back as an [`EcgConfigError`] with its name, value and range.

use super::error::EcgConfigError;

/// Allowed sample rates, Hz.
pub const SAMPLE_RATE_RANGE_HZ: (f64, f64) = (125.0, 1000.0);
/// Allowed noise and modulation amplitudes, mV (5 mV is several times a QRS: beyond it the
/// "ECG" is noise).
pub const AMPLITUDE_RANGE_MV: (f64, f64) = (0.0, 5.0);
/// Allowed respiratory amplitude modulation, fraction of the beat's amplitude.
pub const MODULATION_RANGE: (f64, f64) = (0.0, 0.5);
/// Mains frequencies, Hz.
pub const MAINS_HZ: [f64; 2] = [50.0, 60.0];

/// The synthesiser's settings. Every amplitude is in millivolts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgConfig {
    /// Samples per second of simulated time, Hz.
    pub sample_rate_hz: f64,
    /// Standard deviation of white Gaussian measurement noise, mV (0: none).
    pub noise_mv: f64,
    /// RMS of random baseline wander (first-order low-pass of white noise, corner
    /// [`super::noise::WANDER_CORNER_HZ`]), mV (0: none).
    pub wander_mv: f64,
    /// Amplitude of mains interference, mV (0: none).
    pub mains_mv: f64,
    /// Mains frequency, Hz (50 or 60).
    pub mains_hz: f64,
    /// Baseline moved by breathing, `B ρ(t)`, mV: ECGSYN's `z₀(t) = A sin(2π f₂ t)`,
    /// A = 0.15 mV, driven by the model's respiration instead of ECGSYN's own.
    pub respiratory_baseline_mv: f64,
    /// Beat amplitude modulated by breathing, `(1 + m ρ(t))`: the rotation of the heart's
    /// electrical axis with the lungs' volume (the basis of ECG-derived respiration, Moody et
    /// al. 1985). 0.1 is a typical single-lead depth, a choice of this crate.
    pub respiratory_modulation: f64,
}

impl Default for EcgConfig {
    fn default() -> Self {
        EcgConfig {
            sample_rate_hz: 500.0,
            noise_mv: 0.0,
            wander_mv: 0.0,
            mains_mv: 0.0,
            mains_hz: 50.0,
            respiratory_baseline_mv: 0.15,
            respiratory_modulation: 0.1,
        }
    }
}

fn check_range(name: &'static str, value: f64, range: (f64, f64)) -> Result<(), EcgConfigError> {
    if !value.is_finite() {
        return Err(EcgConfigError::NotFinite { name, value });
    }
    if value < range.0 || value > range.1 {
        return Err(EcgConfigError::OutOfRange {
            name,
            value,
            min: range.0,
            max: range.1,
        });
    }
    Ok(())
}

impl EcgConfig {
    /// Checks every field; the first bad one is reported.
    pub fn validate(&self) -> Result<(), EcgConfigError> {
        check_range("ecg_rate_hz", self.sample_rate_hz, SAMPLE_RATE_RANGE_HZ)?;
        check_range("ecg_noise_mv", self.noise_mv, AMPLITUDE_RANGE_MV)?;
        check_range("ecg_wander_mv", self.wander_mv, AMPLITUDE_RANGE_MV)?;
        check_range("ecg_mains_mv", self.mains_mv, AMPLITUDE_RANGE_MV)?;
        if !MAINS_HZ.contains(&self.mains_hz) {
            return Err(EcgConfigError::NotOneOf {
                name: "ecg_mains_hz",
                value: self.mains_hz,
                allowed: &MAINS_HZ,
            });
        }
        check_range(
            "ecg_respiratory_baseline_mv",
            self.respiratory_baseline_mv,
            AMPLITUDE_RANGE_MV,
        )?;
        check_range(
            "ecg_respiratory_modulation",
            self.respiratory_modulation,
            MODULATION_RANGE,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_bad_value_is_refused_with_its_name_value_and_range() {
        let bad = [
            (
                EcgConfig {
                    sample_rate_hz: 100.0,
                    ..EcgConfig::default()
                },
                "ecg_rate_hz = 100 is out of range: allowed 125 ..= 1000",
            ),
            (
                EcgConfig {
                    noise_mv: -0.1,
                    ..EcgConfig::default()
                },
                "ecg_noise_mv = -0.1 is out of range: allowed 0 ..= 5",
            ),
            (
                EcgConfig {
                    noise_mv: f64::NAN,
                    ..EcgConfig::default()
                },
                "ecg_noise_mv = NaN is not a finite number",
            ),
            (
                EcgConfig {
                    mains_hz: 55.0,
                    ..EcgConfig::default()
                },
                "ecg_mains_hz = 55 is not one of [50.0, 60.0]",
            ),
        ];
        for (config, message) in bad {
            assert_eq!(config.validate().unwrap_err().to_string(), message);
        }
        assert!(EcgConfig::default().validate().is_ok());
    }
}
