//! Faster-than-real-time experiments, each a driver of the pure core: runs to CSV, parameter
//! sweeps (bifurcation diagrams), RR histograms, the paper reproduction and the speed benchmark.
//!
//! | module | owns |
//! |---|---|
//! | [`run`] | one run: transient, beats after it, samples at a chosen rate, progress callback |
//! | [`attractor`] | the beats of one run after its transient (RR, pressures): one point of a sweep or a map |
//! | [`ecg`] | the run's ECG as it goes: `ecg.csv` and a WFDB record (ECG, arterial pressure, beat annotations) |
//! | [`csv`] | the `beats.csv` / `samples.csv` / `sweep.csv` formats |
//! | [`sweep`] | a parameter swept over a range, one run per value, on all cores |
//! | [`map`] | regime maps over two or three parameters, sharded for clusters, results in Parquet |
//! | [`stats`] | summary statistics of RR series: moments, extrema, dominant oscillation period |
//! | [`histogram`] | probability histograms of RR intervals; the real-data reader (nsr2db format) |
//! | [`reproduce`] | every figure and claim of the paper, under each preset, and `REPRODUCTION.md`, from tables of runs, figures and claims |
//! | [`bench`] | simulated seconds per CPU second; the full sweep's wall time |

pub mod attractor;
pub mod bench;
pub mod csv;
pub mod ecg;
pub mod histogram;
pub mod map;
pub mod reproduce;
pub mod run;
pub mod stats;
pub mod sweep;

use std::path::PathBuf;

/// Why a batch job stopped.
#[derive(Debug, thiserror::Error)]
pub enum BatchError {
    /// The model left its domain (see [`crate::model::ModelError`]).
    #[error(transparent)]
    Model(#[from] crate::model::ModelError),
    /// The parameters were rejected before anything ran.
    #[error(transparent)]
    Params(#[from] crate::model::ParamError),
    /// The configuration could not be built.
    #[error(transparent)]
    Config(#[from] crate::config::ConfigError),
    /// A file could not be read or written. The Display names the file only: the I/O error
    /// is the source, which `{:#}` (anyhow) prints after it, once.
    #[error("{path}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// An input file has a line that is not what its format says.
    #[error("{path}:{line}: {reason}")]
    Parse {
        path: PathBuf,
        line: usize,
        reason: String,
    },
    /// The ECG settings were rejected before anything ran.
    #[error(transparent)]
    EcgConfig(#[from] crate::ecg::EcgConfigError),
    /// The ECG synthesiser was fed out of order (a driver bug).
    #[error(transparent)]
    EcgStream(#[from] crate::ecg::EcgStreamError),
    /// A WFDB record could not be written (or exists already).
    #[error(transparent)]
    Wfdb(#[from] crate::wfdb::WfdbError),
    /// An EDF+ file could not be written (or exists already).
    #[error(transparent)]
    Edf(#[from] crate::edf::EdfError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A number outside the range this module accepts for it (the limits say why each bound
    /// is where it is: docs/LIMITS.md). Not recoverable by retrying: a smaller value is needed.
    #[error("{name} = {value} is outside {min} ..= {max}")]
    OutOfRange {
        /// The quantity, as its field is named (`duration_s`, `bins`).
        name: &'static str,
        /// The value given.
        value: f64,
        /// Smallest value accepted (exclusive for durations: a run of 0 s is none).
        min: f64,
        /// Largest value accepted.
        max: f64,
    },
    /// A sweep with more values than [`sweep::MAX_VALUES`]: its results and the figure would
    /// not fit, and it would not finish.
    #[error(
        "a sweep from {from} to {to} in steps of {step:e} has {values:e} values; at most {max} are allowed"
    )]
    TooManyValues {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Increment.
        step: f64,
        /// How many values that makes (a float: it may exceed every integer type).
        values: f64,
        /// [`sweep::MAX_VALUES`].
        max: usize,
    },
    /// A sweep whose runs together would simulate more than [`sweep::MAX_SIMULATED_S`]: it
    /// keeps every RR interval of every run in memory.
    #[error(
        "{values} values × {duration_s} s = {total_s:e} simulated s; a sweep may simulate at most {max_s:e} s"
    )]
    SweepTooLong {
        /// Values in the sweep.
        values: usize,
        /// Simulated time per value, s.
        duration_s: f64,
        /// Their product, s.
        total_s: f64,
        /// [`sweep::MAX_SIMULATED_S`].
        max_s: f64,
    },
    /// A request that makes no sense (empty range, zero bins, ...).
    #[error("{0}")]
    Invalid(String),
}

impl BatchError {
    /// [`BatchError::OutOfRange`] unless `min ≤ value ≤ max` (`min < value` when
    /// `min_exclusive`); NaN is outside every range.
    pub fn check_range(
        name: &'static str,
        value: f64,
        (min, max): (f64, f64),
        min_exclusive: bool,
    ) -> Result<(), BatchError> {
        let above_min = if min_exclusive {
            value > min
        } else {
            value >= min
        };
        if above_min && value <= max {
            Ok(())
        } else {
            Err(BatchError::OutOfRange {
                name,
                value,
                min,
                max,
            })
        }
    }

    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> BatchError {
        let path = path.into();
        move |source| BatchError::Io { path, source }
    }
}
