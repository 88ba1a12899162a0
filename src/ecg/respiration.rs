//! Breathing as the ECG sees it: the model's respiratory drive turned into a smooth signal
//! ρ(t) in [−1, 1] that moves the baseline and scales the beats.
//!
//! The model drives its neurons with `R(t) = |sin(π f_r t + Δφ_p)|`
//! ([`crate::model::equations::respiration`]), whose period is 1/f_r. Squared, it is smooth
//! with the same period: `ρ(t) = 2R(t)² − 1 = −cos(2π f_r t + 2Δφ_p)`, so the ECG breathes
//! exactly when the model does (the vagal phase Δφ_p, which gates the respiratory sinus
//! arrhythmia). [`Respiration::rho`] evaluates it through the model's own function; the
//! synthesiser steps the cosine from sample to sample (`super::oscillator`), equal to it within
//! 10⁻¹³. With respiration off the model
//! uses R's mean and the ECG does not breathe: ρ = 0.

use crate::model::{equations, Params};

/// The model's respiration settings, as the ECG needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Respiration {
    /// Whether the model's respiration is on.
    pub on: bool,
    /// f_r, Hz.
    pub hz: f64,
    /// Δφ_p, rad.
    pub phase_rad: f64,
}

impl Respiration {
    /// The respiration of a model with these parameters.
    pub fn of(params: &Params) -> Respiration {
        Respiration {
            on: params.respiration,
            hz: params.respiration_hz,
            phase_rad: params.delta_phi_p_rad,
        }
    }

    /// No breathing.
    pub fn off() -> Respiration {
        Respiration {
            on: false,
            hz: 0.0,
            phase_rad: 0.0,
        }
    }

    /// ρ(t) in [−1, 1] at simulated time `t_s` (0 with respiration off).
    #[inline]
    pub fn rho(&self, t_s: f64) -> f64 {
        if !self.on {
            return 0.0;
        }
        let r = equations::respiration(true, t_s, self.hz, self.phase_rad);
        2.0 * r * r - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rho_is_minus_cosine_at_the_breathing_rate() {
        let resp = Respiration {
            on: true,
            hz: 0.2,
            phase_rad: 0.3,
        };
        for k in 0..500 {
            let t = k as f64 * 0.037;
            let expected = -(2.0 * std::f64::consts::PI * 0.2 * t + 0.6).cos();
            assert!((resp.rho(t) - expected).abs() < 1e-12);
        }
        assert_eq!(Respiration::off().rho(3.0), 0.0);
    }
}
