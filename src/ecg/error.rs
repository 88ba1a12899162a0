//! Errors of the ECG synthesiser, one enum per kind of operation, each with the numbers that
//! explain it.

use thiserror::Error;

/// A setting that cannot be used. Returned before anything is built; always recoverable: fix
/// the value and retry.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EcgConfigError {
    /// The value is NaN or infinite.
    #[error("{name} = {value} is not a finite number")]
    NotFinite { name: &'static str, value: f64 },
    /// The value is outside its allowed range.
    #[error("{name} = {value} is out of range: allowed {min} ..= {max}")]
    OutOfRange {
        name: &'static str,
        value: f64,
        min: f64,
        max: f64,
    },
    /// The value is not one of a few allowed ones.
    #[error("{name} = {value} is not one of {allowed:?}")]
    NotOneOf {
        name: &'static str,
        value: f64,
        allowed: &'static [f64],
    },
}

/// Input to a running synthesiser that breaks its contract (beats in time order, never behind
/// what it was told is known). The synthesiser is unchanged by a refused input, so the caller
/// may go on; but a stream that produces these has a bug in its driver.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EcgStreamError {
    /// A beat time or RR interval that is NaN, infinite or (RR) not positive.
    #[error("beat {index}: t_s = {t_s}, rr_interval_s = {rr_interval_s} must be finite, RR > 0")]
    BadBeat {
        index: u64,
        t_s: f64,
        rr_interval_s: f64,
    },
    /// Beats must come in time order.
    #[error("beat {index} at t = {t_s} s comes before the previous beat at {previous_s} s")]
    OutOfOrder {
        index: u64,
        t_s: f64,
        previous_s: f64,
    },
    /// An input for a time the synthesiser was already told was complete (its samples may be
    /// out already).
    #[error(
        "{what} at t = {t_s} s arrived after the stream was declared complete up to {known_s} s"
    )]
    Late {
        what: &'static str,
        t_s: f64,
        known_s: f64,
    },
}
