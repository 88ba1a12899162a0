//! A synthetic single-lead ECG locked to the model's beats: every R peak is a model beat
//! (within one sample), so a QRS detector, an HRV pipeline or a monitor display fed this signal
//! can be scored against known truth.
//!
//! Pure like [`crate::model`]: no I/O, clocks or threads (`tests/model_purity.rs` checks). The
//! batch run ([`crate::batch`]) feeds a [`EcgSynthesiser`] the beats of its simulation as they
//! come and writes what it releases; a live publisher can drive the same synthesiser block by
//! block and gets the same samples. Equations, constants and their sources: [`morphology`] and
//! `docs/ECG.md`.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`morphology`] | the five Gaussian waves of ECGSYN, their scale in mV, the Fridericia T-wave law, QT and the stream's lead |
//! | [`respiration`] | the model's respiratory drive as a smooth signal ρ(t) |
//! | [`oscillator`] | sinusoids stepped from sample to sample, exact every 1024 samples |
//! | [`noise`] | seeded white noise, baseline wander and mains interference |
//! | [`config`] | sample rate, noise and modulation settings, and their ranges |
//! | [`synthesiser`] | the causal stream: beats in, final samples out after [`LATENCY_S`] |
//! | [`error`] | [`EcgConfigError`] and [`EcgStreamError`] |

pub mod config;
pub mod error;
pub mod morphology;
pub mod noise;
pub mod oscillator;
pub mod respiration;
pub mod synthesiser;

pub use config::EcgConfig;
pub use error::{EcgConfigError, EcgStreamError};
pub use morphology::Morphology;
pub use respiration::Respiration;
pub use synthesiser::{EcgBeat, EcgSample, EcgSynthesiser, Ready, LATENCY_S};
