//! Every parameter of the model, with its unit, the paper's values, the named presets and the
//! validation that keeps a run meaningful.
//!
//! Names follow the paper's symbols with units appended: `k_s_b` is k_s^b, `theta_cna_s` is
//! θ_cNa in seconds, `c_hat_vna` is ĉ_vNa. Dimensionless quantities (neural activities,
//! noradrenaline concentrations, exponents) carry no unit suffix.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::delay_noise::NoiseMode;
use super::error::ParamError;

/// The named parameter sets of `MODEL.md`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Preset {
    /// Every value as printed in the paper, with its modification `ĉ_vNa = 1.0`.
    #[default]
    Printed,
    /// As `printed` but `ĉ_vNa = 10.0`, Seidel & Herzel's original value.
    OriginalCvna,
    /// As `printed` but `k_vNa = 2.2`: a fit (not a correction) that brings the printed
    /// equations close to the paper's figures; see `MODEL.md`.
    FigureFit,
}

impl Preset {
    /// All presets, in the order reports list them.
    pub const ALL: [Preset; 3] = [Preset::Printed, Preset::OriginalCvna, Preset::FigureFit];

    /// The preset's name as used in config files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Preset::Printed => "printed",
            Preset::OriginalCvna => "original-cvna",
            Preset::FigureFit => "figure-fit",
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Preset {
    type Err = ParamError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Preset::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| ParamError::UnknownPreset { name: s.to_owned() })
    }
}

/// The state the model starts from at t = 0. The history of ν_s and ν_p before t = 0 is held
/// constant at the values this state produces (diastole, dp/dt = -p/τ_v). Irrelevant after the
/// 500 s transient the paper discards.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialState {
    /// Cardiac noradrenaline concentration c_cNa(0), dimensionless.
    pub c_cna: f64,
    /// Vascular noradrenaline concentration c_vNa(0), dimensionless.
    pub c_vna: f64,
    /// Sinus-node phase φ(0), in [0, 1).
    pub phi: f64,
    /// Arterial pressure p(0), mmHg (the model starts in diastole).
    pub p_mmhg: f64,
}

impl Default for InitialState {
    fn default() -> Self {
        InitialState {
            c_cna: 0.5,
            c_vna: 0.5,
            phi: 0.0,
            p_mmhg: 80.0,
        }
    }
}

/// All parameters of one model instance. Defaults are the paper's printed values
/// ([`Preset::Printed`]); every field can be overridden from the config file or `--set`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    // --- baroreceptors, eq. (1): ν_b = k1 (p - p0) + k2 dp/dt
    /// k1, mmHg⁻¹.
    pub k1_per_mmhg: f64,
    /// k2, s·mmHg⁻¹.
    pub k2_s_per_mmhg: f64,
    /// p^(0), the pressure at which baroreceptors fall silent, mmHg.
    pub p0_mmhg: f64,

    // --- sympathetic activity, eq. (2)
    /// ν_s^(0), resting sympathetic activity.
    pub nu_s0: f64,
    /// k_s^b, baroreceptor inhibition of sympathetic activity.
    pub k_s_b: f64,
    /// k_s^r, respiratory modulation of sympathetic activity.
    pub k_s_r: f64,
    /// Δφ_s^r, respiratory phase shift of the sympathetic modulation, rad.
    pub delta_phi_s_rad: f64,

    // --- parasympathetic activity, eq. (3)
    /// ν_p^(0), resting parasympathetic activity.
    pub nu_p0: f64,
    /// k_p^b, baroreceptor excitation of parasympathetic activity.
    pub k_p_b: f64,
    /// k_p^r, respiratory modulation of parasympathetic activity.
    pub k_p_r: f64,
    /// Δφ_p^r, respiratory phase shift of the parasympathetic modulation, rad.
    pub delta_phi_p_rad: f64,

    // --- respiration
    /// Respiratory modulation on (`|sin(π f_r t + Δφ)|`) or replaced by its mean 2/π (the
    /// paper's analyses run with it off).
    pub respiration: bool,
    /// f_r, respiratory frequency, Hz.
    pub respiration_hz: f64,

    // --- noradrenaline kinetics, eqs. (4) and (12)
    /// τ_cNa, cardiac noradrenaline time constant, s.
    pub tau_cna_s: f64,
    /// τ_vNa, vascular noradrenaline time constant, s.
    pub tau_vna_s: f64,
    /// k^s_cNa, cardiac noradrenaline release per unit sympathetic activity, s⁻¹.
    pub k_cna: f64,
    /// k^s_vNa, vascular noradrenaline release per unit sympathetic activity, s⁻¹.
    pub k_vna: f64,

    // --- sinus node, eqs. (5)-(8)
    /// T^(0), intrinsic period of the sinus node, s.
    pub t0_s: f64,
    /// k_φ^cNa, sympathetic acceleration of the phase velocity.
    pub k_phi_cna: f64,
    /// ĉ_cNa, saturation level of cardiac noradrenaline.
    pub c_hat_cna: f64,
    /// n_cNa, Hill exponent of cardiac noradrenaline saturation.
    pub n_cna: f64,
    /// k_φ^p, vagal deceleration of the phase velocity.
    pub k_phi_p: f64,
    /// ν̂_p, saturation level of delayed parasympathetic activity.
    pub nu_hat_p: f64,
    /// n_p, Hill exponent of parasympathetic saturation.
    pub n_p: f64,

    // --- contractility, eqs. (9)-(10)
    /// S^(0), baseline contractility, mmHg.
    pub s0_mmhg: f64,
    /// k_S^c, contractility gain of cardiac noradrenaline, mmHg.
    pub k_s_c_mmhg: f64,
    /// k_S^t, contractility gain of the previous period (Starling), mmHg·s⁻¹.
    pub k_s_t_mmhg_per_s: f64,
    /// Ŝ, contractility saturation level, mmHg.
    pub s_hat_mmhg: f64,
    /// n_S, Hill exponent of contractility saturation.
    pub n_s: f64,

    // --- Windkessel, eq. (11), and the pulse
    /// τ_v^(0), Windkessel time constant without vascular noradrenaline, s.
    pub tau_v0_s: f64,
    /// τ̄_v, reduction of τ_v at saturating vascular noradrenaline, s.
    pub tau_v_bar_s: f64,
    /// ĉ_vNa, saturation level of vascular noradrenaline: 1.0 is the paper's modification,
    /// 10.0 Seidel & Herzel's original (which lets τ_v go negative).
    pub c_hat_vna: f64,
    /// n_vNa, Hill exponent of vascular noradrenaline saturation.
    pub n_vna: f64,
    /// τ_sys, duration of the systolic pressure pulse, s.
    pub tau_sys_s: f64,

    // --- delays and their noise (the paper's section 4)
    /// θ_p, delay of the vagal signal to the sinus node, s.
    pub theta_p_s: f64,
    /// θ_cNa, mean delay of the sympathetic signal to the heart, s.
    pub theta_cna_s: f64,
    /// θ_vNa, mean delay of the sympathetic signal to the vessels, s.
    pub theta_vna_s: f64,
    /// ξ̂_cNa, half-width of the uniform noise on θ_cNa, s (0 = deterministic).
    pub xi_cna_s: f64,
    /// ξ̂_vNa, half-width of the uniform noise on θ_vNa, s (0 = deterministic).
    pub xi_vna_s: f64,
    /// When ξ is drawn: once per cardiac cycle (default, as the paper) or at every step.
    pub noise_mode: NoiseMode,

    // --- numerics
    /// h, the fixed RK4 step, s. The paper uses 1 ms.
    pub step_s: f64,
    /// The state at t = 0.
    pub initial: InitialState,
}

impl Default for Params {
    fn default() -> Self {
        Params::preset(Preset::Printed)
    }
}

/// Largest mean delay accepted for θ_cNa, θ_vNa, s. Far beyond physiology (the paper explores
/// up to 4 s) but keeps ring buffers bounded.
pub const MAX_DELAY_S: f64 = 30.0;

/// Accepted range of a mean delay θ and of a noise half-width ξ̂, s (ξ̂ is further bounded
/// by its θ). One definition for the checks below and for what the node's
/// `describe_parameters` reports.
pub const DELAY_RANGE_S: (f64, f64) = (0.0, MAX_DELAY_S);

/// Largest integration step, s; also bounded by τ_sys / [`MIN_STEPS_PER_SYSTOLE`].
pub const MAX_STEP_S: f64 = 0.01;

/// The systolic pulse must span at least this many steps.
pub const MIN_STEPS_PER_SYSTOLE: f64 = 10.0;

impl Params {
    /// The parameters of a named preset.
    pub fn preset(preset: Preset) -> Params {
        let printed = Params {
            k1_per_mmhg: 0.02,
            k2_s_per_mmhg: 0.00125,
            p0_mmhg: 50.0,
            nu_s0: 0.8,
            k_s_b: 0.7,
            k_s_r: 0.1,
            delta_phi_s_rad: 0.0,
            nu_p0: 0.0,
            k_p_b: 0.3,
            k_p_r: 0.1,
            delta_phi_p_rad: 0.0,
            respiration: false,
            respiration_hz: 0.2,
            tau_cna_s: 2.0,
            tau_vna_s: 2.0,
            k_cna: 1.2,
            k_vna: 1.2,
            t0_s: 1.1,
            k_phi_cna: 1.6,
            c_hat_cna: 2.0,
            n_cna: 2.0,
            k_phi_p: 5.8,
            nu_hat_p: 2.5,
            n_p: 2.0,
            s0_mmhg: 25.0,
            k_s_c_mmhg: 40.0,
            k_s_t_mmhg_per_s: 10.0,
            s_hat_mmhg: 70.0,
            n_s: 2.5,
            tau_v0_s: 2.2,
            tau_v_bar_s: 1.2,
            c_hat_vna: 1.0,
            n_vna: 1.5,
            tau_sys_s: 0.125,
            theta_p_s: 0.5,
            theta_cna_s: 1.65,
            theta_vna_s: 1.65,
            xi_cna_s: 0.0,
            xi_vna_s: 0.0,
            noise_mode: NoiseMode::PerBeat,
            step_s: 0.001,
            initial: InitialState::default(),
        };
        match preset {
            Preset::Printed => printed,
            Preset::OriginalCvna => Params {
                c_hat_vna: 10.0,
                ..printed
            },
            Preset::FigureFit => Params {
                k_vna: 2.2,
                ..printed
            },
        }
    }

    /// The accepted range of numeric parameter `name` (its config name: `theta_cna_s`,
    /// `initial.p_mmhg`), inclusive; `None` for a name that is not a numeric parameter. The
    /// delays and noise half-widths have [`DELAY_RANGE_S`] (and ξ̂ ≤ θ, checked together).
    pub fn numeric_range(name: &str) -> Option<(f64, f64)> {
        if matches!(
            name,
            "theta_cna_s" | "theta_vna_s" | "xi_cna_s" | "xi_vna_s"
        ) {
            return Some(DELAY_RANGE_S);
        }
        Params::preset(Preset::Printed)
            .ranges()
            .into_iter()
            .find(|(n, ..)| *n == name)
            .map(|(_, _, min, max)| (min, max))
    }

    /// Whether `name` is a model parameter's config name (numeric or not: `respiration`,
    /// `noise_mode`).
    pub fn is_parameter(name: &str) -> bool {
        Params::numeric_range(name).is_some() || matches!(name, "respiration" | "noise_mode")
    }

    /// Checks every value: finite, in its physical range, delays non-negative including
    /// θ - ξ̂, step small enough. Has no side effects; the first problem found is returned.
    pub fn validate(&self) -> Result<(), ParamError> {
        for (name, value, min, max) in self.ranges() {
            check_range(name, value, min, max)?;
        }
        if self.step_s > self.tau_sys_s / MIN_STEPS_PER_SYSTOLE {
            return Err(ParamError::StepTooLarge {
                step_s: self.step_s,
                tau_sys_s: self.tau_sys_s,
                max_s: self.tau_sys_s / MIN_STEPS_PER_SYSTOLE,
            });
        }
        self.check_delays(self.theta_cna_s, self.theta_vna_s)?;
        self.check_noise(self.xi_cna_s, self.xi_vna_s)
    }

    /// Checks a new pair of mean delays against the current noise amplitudes, without
    /// changing anything. Delays are in seconds.
    pub fn check_delays(&self, theta_cna_s: f64, theta_vna_s: f64) -> Result<(), ParamError> {
        let (min_s, max_s) = DELAY_RANGE_S;
        check_range("theta_cna_s", theta_cna_s, min_s, max_s)?;
        check_range("theta_vna_s", theta_vna_s, min_s, max_s)?;
        check_noise_fits("xi_cna_s", self.xi_cna_s, "theta_cna_s", theta_cna_s)?;
        check_noise_fits("xi_vna_s", self.xi_vna_s, "theta_vna_s", theta_vna_s)
    }

    /// Checks new noise amplitudes ξ̂ (seconds) against the current mean delays, without
    /// changing anything.
    pub fn check_noise(&self, xi_cna_s: f64, xi_vna_s: f64) -> Result<(), ParamError> {
        let (min_s, max_s) = DELAY_RANGE_S;
        check_range("xi_cna_s", xi_cna_s, min_s, max_s)?;
        check_range("xi_vna_s", xi_vna_s, min_s, max_s)?;
        check_noise_fits("xi_cna_s", xi_cna_s, "theta_cna_s", self.theta_cna_s)?;
        check_noise_fits("xi_vna_s", xi_vna_s, "theta_vna_s", self.theta_vna_s)
    }

    /// The largest delay any signal can be read back with, s: what the ring buffers must hold.
    pub fn max_delay_s(&self) -> f64 {
        (self.theta_cna_s + self.xi_cna_s)
            .max(self.theta_vna_s + self.xi_vna_s)
            .max(self.theta_p_s)
    }

    /// Every scalar parameter with its accepted range (inclusive). Delays and noise are
    /// checked by [`Params::check_delays`] and [`Params::check_noise`].
    fn ranges(&self) -> [(&'static str, f64, f64, f64); 39] {
        let i = &self.initial;
        [
            ("k1_per_mmhg", self.k1_per_mmhg, 0.0, 1.0),
            ("k2_s_per_mmhg", self.k2_s_per_mmhg, 0.0, 0.1),
            ("p0_mmhg", self.p0_mmhg, 0.0, 200.0),
            ("nu_s0", self.nu_s0, 0.0, 10.0),
            ("k_s_b", self.k_s_b, 0.0, 10.0),
            ("k_s_r", self.k_s_r, 0.0, 10.0),
            ("delta_phi_s_rad", self.delta_phi_s_rad, -10.0, 10.0),
            ("nu_p0", self.nu_p0, 0.0, 10.0),
            ("k_p_b", self.k_p_b, 0.0, 10.0),
            ("k_p_r", self.k_p_r, 0.0, 10.0),
            ("delta_phi_p_rad", self.delta_phi_p_rad, -10.0, 10.0),
            ("respiration_hz", self.respiration_hz, 0.01, 2.0),
            ("tau_cna_s", self.tau_cna_s, 0.01, 100.0),
            ("tau_vna_s", self.tau_vna_s, 0.01, 100.0),
            ("k_cna", self.k_cna, 0.0, 100.0),
            ("k_vna", self.k_vna, 0.0, 100.0),
            ("t0_s", self.t0_s, 0.2, 5.0),
            ("k_phi_cna", self.k_phi_cna, 0.0, 100.0),
            ("c_hat_cna", self.c_hat_cna, 0.001, 100.0),
            ("n_cna", self.n_cna, 0.5, 10.0),
            ("k_phi_p", self.k_phi_p, 0.0, 100.0),
            ("nu_hat_p", self.nu_hat_p, 0.001, 100.0),
            ("n_p", self.n_p, 0.5, 10.0),
            ("s0_mmhg", self.s0_mmhg, 0.0, 300.0),
            ("k_s_c_mmhg", self.k_s_c_mmhg, 0.0, 300.0),
            ("k_s_t_mmhg_per_s", self.k_s_t_mmhg_per_s, 0.0, 300.0),
            ("s_hat_mmhg", self.s_hat_mmhg, 0.001, 300.0),
            ("n_s", self.n_s, 0.5, 10.0),
            ("tau_v0_s", self.tau_v0_s, 0.01, 20.0),
            ("tau_v_bar_s", self.tau_v_bar_s, 0.0, 20.0),
            ("c_hat_vna", self.c_hat_vna, 0.001, 100.0),
            ("n_vna", self.n_vna, 0.5, 10.0),
            ("tau_sys_s", self.tau_sys_s, 0.01, 1.0),
            ("theta_p_s", self.theta_p_s, 0.0, 10.0),
            ("step_s", self.step_s, 1e-6, MAX_STEP_S),
            ("initial.c_cna", i.c_cna, 0.0, 100.0),
            ("initial.c_vna", i.c_vna, 0.0, 100.0),
            ("initial.phi", i.phi, 0.0, 0.999_999),
            ("initial.p_mmhg", i.p_mmhg, 1.0, 300.0),
        ]
    }
}

fn check_range(name: &'static str, value: f64, min: f64, max: f64) -> Result<(), ParamError> {
    if !value.is_finite() {
        return Err(ParamError::NotFinite { name, value });
    }
    if value < min || value > max {
        return Err(ParamError::OutOfRange {
            name,
            value,
            min,
            max,
        });
    }
    Ok(())
}

fn check_noise_fits(
    xi_name: &'static str,
    xi_s: f64,
    theta_name: &'static str,
    theta_s: f64,
) -> Result<(), ParamError> {
    if xi_s > theta_s {
        return Err(ParamError::NoiseExceedsDelay {
            xi_name,
            xi_s,
            theta_name,
            theta_s,
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_differ_only_where_model_md_says() {
        let printed = Params::preset(Preset::Printed);
        assert_eq!(printed.c_hat_vna, 1.0);
        assert_eq!(printed.k_vna, 1.2);
        let original = Params::preset(Preset::OriginalCvna);
        assert_eq!(
            original,
            Params {
                c_hat_vna: 10.0,
                ..printed.clone()
            }
        );
        let fit = Params::preset(Preset::FigureFit);
        assert_eq!(
            fit,
            Params {
                k_vna: 2.2,
                ..printed
            }
        );
    }

    #[test]
    fn every_preset_is_valid() {
        for p in Preset::ALL {
            Params::preset(p).validate().unwrap();
            assert_eq!(p.name().parse::<Preset>().unwrap(), p);
        }
        assert!(matches!(
            "nope".parse::<Preset>(),
            Err(ParamError::UnknownPreset { .. })
        ));
    }

    #[test]
    fn noise_larger_than_its_delay_is_rejected_with_both_numbers() {
        let p = Params::default();
        let err = p.check_noise(2.0, 0.0).unwrap_err();
        assert_eq!(
            err,
            ParamError::NoiseExceedsDelay {
                xi_name: "xi_cna_s",
                xi_s: 2.0,
                theta_name: "theta_cna_s",
                theta_s: 1.65
            }
        );
        assert!(err
            .to_string()
            .contains("xi_cna_s = 2 s exceeds theta_cna_s = 1.65 s"));
    }

    #[test]
    fn negative_and_non_finite_delays_are_rejected() {
        let p = Params::default();
        assert!(matches!(
            p.check_delays(-0.1, 1.0),
            Err(ParamError::OutOfRange {
                name: "theta_cna_s",
                ..
            })
        ));
        assert!(matches!(
            p.check_delays(1.0, f64::NAN),
            Err(ParamError::NotFinite {
                name: "theta_vna_s",
                ..
            })
        ));
    }

    #[test]
    fn a_delay_below_current_noise_is_rejected() {
        let p = Params {
            xi_vna_s: 1.0,
            ..Params::default()
        };
        assert!(matches!(
            p.check_delays(1.65, 0.5),
            Err(ParamError::NoiseExceedsDelay {
                xi_name: "xi_vna_s",
                ..
            })
        ));
    }

    #[test]
    fn a_coarse_step_is_rejected() {
        let p = Params {
            step_s: 0.02,
            ..Params::default()
        };
        assert!(matches!(
            p.validate(),
            Err(ParamError::OutOfRange { name: "step_s", .. })
        ));
        let p = Params {
            step_s: 0.005,
            tau_sys_s: 0.03,
            ..Params::default()
        };
        assert!(matches!(p.validate(), Err(ParamError::StepTooLarge { .. })));
    }
}
