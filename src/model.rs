//! The pure simulation core: the Seidel-Herzel model with stochastic sympathetic delays.
//!
//! Nothing in here knows about ROS, tokio, files or clocks (a test in `tests/model_purity.rs`
//! reads these sources and fails if such an import appears). Drivers — the batch experiments in
//! [`crate::batch`] and the real-time node in [`crate::ros`] — build a [`Simulation`] and call
//! [`Simulation::step`] in a loop; a heartbeat comes back as a [`Beat`] value. Commands (new
//! delays, noise, reset) are methods called between steps.
//!
//! Equations, event rules and numerics follow `MODEL.md` (committed as `docs/MODEL.md`), which
//! fixes what the seed paper leaves implicit.
//!
//! | module | owns |
//! |---|---|
//! | [`params`] | every parameter with its unit, the three presets, validation |
//! | [`equations`] | the algebraic relations of the model (sat, F(φ), f_s, f_p, S, τ_v, ν_b, ν_s, ν_p) |
//! | [`delay_line`] | the ring buffers holding ν_s and ν_p on the integration grid, read by linear interpolation |
//! | [`elementary`] | portable, fast `ln`/`exp`/`pow` (bit-identical on every machine) |
//! | [`rk4`] | the classical fourth-order Runge-Kutta step, allocation-free |
//! | [`delay_noise`] | the seeded, named RNG and the uniform ξ draws |
//! | [`simulation`] | the state, the step, beat and end-of-systole events |
//! | [`error`] | [`ParamError`] and [`ModelError`] |

pub mod delay_line;
pub mod delay_noise;
pub mod elementary;
pub mod equations;
pub mod error;
pub mod params;
pub mod rk4;
pub mod simulation;

pub use delay_noise::NoiseMode;
pub use error::{ModelError, ParamError};
pub use params::{InitialState, Params, Preset};
pub use simulation::{Beat, Sample, Simulation};
