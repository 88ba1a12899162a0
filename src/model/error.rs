//! Errors of the simulation core. Each carries the numbers that explain it; text is made only
//! by `Display`, at the edges (service responses, logs, `main`).

use thiserror::Error;

/// A parameter value that cannot be used. Returned by validation before anything changes, so
/// the caller's running simulation is untouched. Always recoverable: fix the value and retry.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ParamError {
    /// The value is NaN or infinite.
    #[error("{name} = {value} is not a finite number")]
    NotFinite { name: &'static str, value: f64 },
    /// The value is finite but outside the physically meaningful range this model accepts.
    #[error("{name} = {value} is out of range: allowed {min} ..= {max}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// The noise amplitude ξ̂ exceeds its mean delay θ, so θ + ξ could become negative
    /// (a signal arriving before it was sent). The rule is: reject, never clamp.
    #[error(
        "{xi_name} = {xi_s} s exceeds {theta_name} = {theta_s} s: the effective delay θ + ξ \
         would become negative (allowed {xi_name} ..= {theta_s} s)"
    )]
    NoiseExceedsDelay {
        xi_name: &'static str,
        xi_s: f64,
        theta_name: &'static str,
        theta_s: f64,
    },
    /// The integration step is too coarse for the systolic pulse (τ_sys / 10 at most).
    #[error(
        "step_s = {step_s} s is too large for tau_sys_s = {tau_sys_s} s: allowed up to {max_s} s"
    )]
    StepTooLarge {
        step_s: f64,
        tau_sys_s: f64,
        max_s: f64,
    },
    /// A preset name that does not exist.
    #[error("unknown preset `{name}`: expected one of printed, original-cvna, figure-fit")]
    UnknownPreset { name: String },
    /// A noise-mode name that does not exist.
    #[error("unknown noise mode `{name}`: expected per-beat or per-step")]
    UnknownNoiseMode { name: String },
}

/// The model left its physiological domain during a run. Not recoverable for this run: the
/// simulation refuses further steps (each returns the same error) until it is reset.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A state variable became NaN or infinite.
    #[error("{quantity} became non-finite ({value}) at t = {t_s:.3} s")]
    NonFinite {
        quantity: &'static str,
        value: f64,
        t_s: f64,
    },
    /// A quantity left the range where the model means anything (e.g. τ_v ≤ 0, which makes the
    /// diastolic pressure grow without bound, or p ≤ 0 mmHg).
    #[error(
        "{quantity} = {value:.6} left its physiological range {min} ..= {max} at t = {t_s:.3} s"
    )]
    NonPhysiological {
        quantity: &'static str,
        value: f64,
        min: f64,
        max: f64,
        t_s: f64,
    },
}
