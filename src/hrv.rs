//! Heart-rate-variability (HRV) analysis of an RR-interval series: the standard short-term panel
//! (time domain, frequency domain, nonlinear) and Lipponen & Tarvainen (2019) artefact
//! detection and correction.
//!
//! Like [`crate::model`], this module is pure: no ROS, no files, no clocks. The live `hrv` node
//! ([`crate::ros`]) and the offline `sh_cardio hrv --input` command both feed it beats and
//! publish or write what it returns.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`series`] | the input: beats (onset time, RR interval) and what makes one unusable |
//! | [`method`] | how the numbers are computed (interpolation, detrending, PSD estimator, DFA scales, entropy), with the NeuroKit2-compatible and Task Force presets |
//! | [`metrics`] | the result: every metric as a value or the reason it was not computed |
//! | [`time_domain`] | mean RR, SDNN, RMSSD, SDSD, pNN50, pNN20, heart rate |
//! | [`frequency`] | resampling, detrending, the PSD and the band powers |
//! | [`nonlinear`] | Poincaré SD1/SD2, DFA α1/α2, sample entropy |
//! | [`artefacts`] | Lipponen & Tarvainen detection and correction |
//! | [`window`] | the sliding window a live stream fills: gaps, restarts, refused beats, counts |
//!
//! Units: RR-derived quantities are in milliseconds (`_ms`, `_ms2`) as every HRV toolbox reports
//! them; times and frequencies in seconds and hertz (`_s`, `_hz`).

pub mod artefacts;
pub mod frequency;
pub mod method;
pub mod metrics;
pub mod nonlinear;
pub mod series;
pub mod time_domain;
pub mod window;

pub use method::Method;
pub use metrics::{HrvMetrics, Metric, NotComputed};
pub use series::RrSeries;
