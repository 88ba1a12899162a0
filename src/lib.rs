//! # sh_cardio — the Seidel-Herzel baroreflex model with stochastic sympathetic delays
//!
//! A real-time ROS 2 node and a set of batch experiments built on one pure simulation core.
//! The model is the Seidel-Herzel (SH) model of the baroreceptor-cardiac reflex as restated by
//! Dudkowska & Makowiec ("Influence of stochastic delays in Seidel-Herzel model of human
//! cardiorespiratory system"), with their `ĉ_vNa = 1.0` modification and stochastic delays
//! `θ + ξ`, `ξ ~ U[-ξ̂, ξ̂]`.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`model`] | the pure simulation core: parameters and presets, equations, delay lines, RK4 stepping, beat events, the seeded delay-noise source. No ROS, no I/O, no async, no clocks. |
//! | [`error_text`] | errors as one line (message, then each cause once) where the library needs text |
//! | [`config`] | the YAML configuration file (`config/default.yaml`) and `--set key=value` overrides, with errors that name file, key and reason |
//! | [`ecg`] | a synthetic ECG locked to the model's beats (ECGSYN's Gaussian waves, Fridericia QT, the model's respiration, seeded noise), streamed with a fixed latency; pure like the model |
//! | [`hrv`] | heart-rate-variability analysis of RR series (time, frequency, nonlinear metrics; artefact correction), pure like the model |
//! | [`hrv_files`] | beats from files for the offline `sh_cardio hrv --input`: `beats.csv`, PhysioNet RR text, MCAP `heartbeat`; the windowed run, its CSV table and summary |
//! | [`cohort`] | planning a ward: the cohort file, per-patient distributions and seeds (pure; [`ros::ward`] runs it) |
//! | [`batch`] | faster-than-real-time experiments driving the core: simulate to CSV, parameter sweeps, regime maps (sharded, Parquet), statistics, histograms, the paper reproduction, the benchmark |
//! | [`plot`] | PNG figures (plotters, bundled DejaVu Sans font) |
//! | [`interfaces`] | Rust mirrors of the ROS 2 interface package in `msg/` (`sh_cardio_msgs`), with the `.msg`/`.srv` text embedded |
//! | [`ports`] | the types the simulation driver, the recorder, replay and the ROS adapter share: topics, published messages, the recorder hook, the output port, the logger |
//! | [`ros`] | the ROS 2 adapter: the host (one participant per process), the simulation node's patients and pool, publishers, services, parameters, the HRV node |
//! | [`record`] | the MCAP recorder (ROS 2 profile), `mcap recover`/`info`, CSV export |
//! | [`live_view`] | the live view: the node's topics as CDR with their `ros2msg` schemas over the Foxglove WebSocket protocol (Foxglove, Lichtblick), one server per process, beside the recorder |
//! | [`wfdb`] | PhysioNet WFDB records (header, format-16 signals, multi-frequency, MIT annotations), never overwriting a record |
//! | [`edf`] | EDF+ files (the European Data Format with annotations) of the same signals and beats, never overwriting a file |
//! | [`waveform_files`] | a run's or an export's WFDB record and EDF+ file together: one feed, everything asked for or nothing |
//! | [`new_file`] | output files linked into place when complete, never over an existing file |
//! | [`replay`] | republishing a recording on its topics with its original timing |
//!
//! The core is driven the same way by every caller: build a [`model::Simulation`] from
//! [`model::Params`], call [`model::Simulation::step`] and look at what it returns (a beat is a
//! value, not a callback); change delays or noise between steps.

pub mod batch;
pub mod cohort;
pub mod config;
pub mod ecg;
pub mod edf;
pub mod error_text;
pub mod hrv;
pub mod hrv_files;
pub mod interfaces;
pub mod live_view;
pub mod model;
pub mod new_file;
pub mod plot;
pub mod ports;
pub mod record;
pub mod replay;
pub mod ros;
pub mod waveform_files;
pub mod wfdb;
