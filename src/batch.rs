//! Faster-than-real-time experiments, each a driver of the pure core: runs to CSV, parameter
//! sweeps (bifurcation diagrams), RR histograms, the paper reproduction and the speed benchmark.
//!
//! | module | owns |
//! |---|---|
//! | [`run`] | one run: transient, beats after it, samples at a chosen rate, progress callback |
//! | [`ecg`] | the run's ECG as it goes: `ecg.csv` and a WFDB record (ECG, arterial pressure, beat annotations) |
//! | [`csv`] | the `beats.csv` / `samples.csv` / `sweep.csv` formats |
//! | [`sweep`] | a parameter swept over a range, one run per value, on all cores |
//! | [`stats`] | summary statistics of RR series: moments, extrema, dominant oscillation period |
//! | [`histogram`] | probability histograms of RR intervals; the real-data reader (nsr2db format) |
//! | [`reproduce`] | every figure and claim of the paper, under each preset, and `REPRODUCTION.md`, from tables of runs, figures and claims |
//! | [`bench`] | simulated seconds per CPU second; the full sweep's wall time |

pub mod bench;
pub mod csv;
pub mod ecg;
pub mod histogram;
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
    /// A file could not be read or written.
    #[error("{path}: {source}")]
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
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] crate::plot::PlotError),
    /// A request that makes no sense (empty range, zero bins, ...).
    #[error("{0}")]
    Invalid(String),
}

impl BatchError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> BatchError {
        let path = path.into();
        move |source| BatchError::Io { path, source }
    }
}
