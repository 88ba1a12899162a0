//! The node's ROS 2 parameters, in one table ([`PARAMETERS`]): for each, its name, the
//! configuration key a start-up value (`-p`, `--params-file`) sets, its type, what
//! `ros2 param describe` says (description with the unit, constraints, range), how its running
//! value is read and what a new value changes. Declaration, descriptors, validation, the
//! start-up translation and the set action are all driven by this table, so a parameter is
//! added in one place.
//!
//! Checking has no side effects ([`check`]); applying is a [`ParameterChange`] sent to the
//! simulation thread. The set action ([`SetAction`]) does nothing when the value already holds,
//! which is what makes the simulation's mirror of its running values into ros2-client's store
//! (after a service call, a restart, a refused change) an echo without effect.
//!
//! `seed` is a parameter like the others: `-p seed:=7` or the config's `seed` chooses the first
//! seed, `ros2 param set /sh_cardio seed 7` reseeds the delay noise from now on, and the
//! parameter reads the seed in use (also after `reset` or `set_noise` reseeded).

use std::str::FromStr;

use ros2_client::parameters::{NumericRange, ParameterDescriptor, ParameterType};
use ros2_client::ParameterValue;

use crate::ecg::config::{AMPLITUDE_RANGE_MV, MAINS_HZ, SAMPLE_RATE_RANGE_HZ};
use crate::ecg::{EcgConfig, EcgConfigError};
use crate::model::params::DELAY_RANGE_S;
use crate::model::{NoiseMode, ParamError, Params, Preset};
use crate::ports::ECG_BLOCK_RANGE_S;

use crate::config::node::{PUBLISH_RATE_RANGE_HZ, TIME_SCALE_RANGE};
pub use crate::ports::RunningValues;

/// The type of a parameter's value, as ROS 2 names it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ValueKind {
    /// `double` (`3.0`, never `3`: ROS 2 keeps a parameter's type).
    Double,
    /// `integer`.
    Integer,
    /// `bool`.
    Bool,
    /// `string`.
    String,
}

impl std::fmt::Display for ValueKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ValueKind::Double => "double",
            ValueKind::Integer => "integer",
            ValueKind::Bool => "bool",
            ValueKind::String => "string",
        })
    }
}

/// The accepted range `describe_parameters` reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Range {
    /// No numeric range (a name, a switch, or a range another parameter bounds).
    None,
    /// Inclusive (min, max) of a double, from the constants the checks use.
    Double(f64, f64),
    /// Inclusive (min, max) of a double whose values are `min + k·step` only.
    DoubleStep(f64, f64, f64),
    /// Inclusive (min, max) of an integer.
    Integer(i64, i64),
}

/// How the node reads and changes one of its own parameters.
#[derive(Debug, Clone, Copy)]
pub struct Access {
    /// The running value.
    pub current: fn(&RunningValues) -> ParameterValue,
    /// What setting `value` (already of the parameter's kind) changes, given the running
    /// values: a typed change, not yet checked against the ranges ([`ParameterChange::check`]).
    pub change: fn(&RunningValues, &ParameterValue) -> Result<ParameterChange, ParameterRefusal>,
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
pub struct Parameter {
    /// The ROS 2 name.
    pub name: &'static str,
    /// The configuration key a start-up value sets (`preset` chooses the base values, as the
    /// `--preset` flag does); `None`: accepted at start-up and ignored.
    pub config_key: Option<&'static str>,
    /// The value's type.
    pub kind: ValueKind,
    /// What it is, with its unit in brackets for a number.
    pub description: &'static str,
    /// Constraints a range cannot say (empty when none).
    pub additional_constraints: &'static str,
    /// What `describe_parameters` gives as the range.
    pub range: Range,
    /// `None` for ros2-client's built-in `use_sim_time`, which that crate declares and checks.
    pub access: Option<Access>,
}

/// Why a parameter value was refused. Nothing changed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterRefusal {
    /// No parameter of that name.
    #[error("unknown parameter `{name}`")]
    Unknown {
        /// The name given.
        name: String,
    },
    /// A value of another type.
    #[error("{name} must be a {expected}{hint}, got {got}")]
    WrongType {
        /// The parameter.
        name: &'static str,
        /// Its type.
        expected: ValueKind,
        /// `(write 3.0, not 3)` for a double.
        hint: &'static str,
        /// The value given, as ros2-client shows it.
        got: String,
    },
    /// A number outside the parameter's range (or not finite).
    #[error("{name} = {value} is out of range: allowed {min} ..= {max}")]
    OutOfRange {
        /// The parameter.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Lowest accepted.
        min: f64,
        /// Highest accepted.
        max: f64,
    },
    /// The model's own check refused it (range, ξ̂ above θ, an unknown name).
    #[error("{source}")]
    Model {
        /// The parameter.
        name: &'static str,
        /// What the model said.
        #[source]
        source: ParamError,
    },
    /// The ECG synthesiser's own check refused it (rate, noise level, mains frequency).
    #[error(transparent)]
    Ecg(#[from] EcgConfigError),
    /// The simulation's mirror of an older value, refused because a user's change of the
    /// parameter is on its way (it brings its own mirror once applied).
    #[error("{name}: the simulation's older value is not mirrored, a newer change is on its way")]
    Superseded {
        /// The parameter.
        name: String,
    },
}

/// A parameter change, typed; [`ParameterChange::check`] says whether it may be applied.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterChange {
    /// New θ_cNa, θ_vNa [s] (the other one unchanged).
    Delays(f64, f64),
    /// New ξ̂_cNa, ξ̂_vNa [s] and mode.
    Noise(f64, f64, NoiseMode),
    /// Respiration on/off.
    Respiration(bool),
    /// New time scale.
    TimeScale(f64),
    /// New sensor rate, Hz.
    PublishRate(f64),
    /// Restart from a preset.
    Preset(Preset),
    /// Reseed the delay noise from now on.
    Seed(u64),
    /// Publish the ECG or not.
    EcgEnabled(bool),
    /// New ECG settings (one of rate, noise, wander, mains changed), from the next sample on.
    Ecg(EcgConfig),
    /// New simulated time per `ecg` message, s, from the next message on.
    EcgBlock(f64),
}

const DOUBLE_HINT: &str = " (write 3.0, not 3)";

fn wrong_type(name: &'static str, kind: ValueKind, value: &ParameterValue) -> ParameterRefusal {
    ParameterRefusal::WrongType {
        name,
        expected: kind,
        hint: if kind == ValueKind::Double {
            DOUBLE_HINT
        } else {
            ""
        },
        got: format!("{value:?}"),
    }
}

fn double(name: &'static str, value: &ParameterValue) -> Result<f64, ParameterRefusal> {
    match value {
        ParameterValue::Double(v) => Ok(*v),
        other => Err(wrong_type(name, ValueKind::Double, other)),
    }
}

fn text<'a>(name: &'static str, value: &'a ParameterValue) -> Result<&'a str, ParameterRefusal> {
    match value {
        ParameterValue::String(s) => Ok(s),
        other => Err(wrong_type(name, ValueKind::String, other)),
    }
}

fn model(name: &'static str) -> impl Fn(ParamError) -> ParameterRefusal {
    move |source| ParameterRefusal::Model { name, source }
}

/// The seed as ROS 2's signed integer: seeds above `i64::MAX` (which the services' `uint64`
/// can set) read as `i64::MAX`.
fn seed_value(seed: u64) -> ParameterValue {
    ParameterValue::Integer(i64::try_from(seed).unwrap_or(i64::MAX))
}

/// Every parameter of the node, and ros2-client's built-in `use_sim_time`.
pub const PARAMETERS: [Parameter; 18] = [
    Parameter {
        name: "theta_cna_s",
        config_key: Some("model.theta_cna_s"),
        kind: ValueKind::Double,
        description: "Nominal cardiac sympathetic delay theta_cNa, before noise [s]",
        additional_constraints: "at least xi_cna_s, so that theta + xi stays >= 0",
        range: Range::Double(DELAY_RANGE_S.0, DELAY_RANGE_S.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.params.theta_cna_s),
            change: |r, v| {
                Ok(ParameterChange::Delays(
                    double("theta_cna_s", v)?,
                    r.params.theta_vna_s,
                ))
            },
        }),
    },
    Parameter {
        name: "theta_vna_s",
        config_key: Some("model.theta_vna_s"),
        kind: ValueKind::Double,
        description: "Nominal vascular sympathetic delay theta_vNa, before noise [s]",
        additional_constraints: "at least xi_vna_s, so that theta + xi stays >= 0",
        range: Range::Double(DELAY_RANGE_S.0, DELAY_RANGE_S.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.params.theta_vna_s),
            change: |r, v| {
                Ok(ParameterChange::Delays(
                    r.params.theta_cna_s,
                    double("theta_vna_s", v)?,
                ))
            },
        }),
    },
    Parameter {
        name: "xi_cna_s",
        config_key: Some("model.xi_cna_s"),
        kind: ValueKind::Double,
        description: "Half-width of the uniform noise xi ~ U[-xi_cna_s, xi_cna_s] on theta_cNa [s]",
        additional_constraints: "at most theta_cna_s",
        range: Range::Double(DELAY_RANGE_S.0, DELAY_RANGE_S.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.params.xi_cna_s),
            change: |r, v| {
                let p = &r.params;
                Ok(ParameterChange::Noise(
                    double("xi_cna_s", v)?,
                    p.xi_vna_s,
                    p.noise_mode,
                ))
            },
        }),
    },
    Parameter {
        name: "xi_vna_s",
        config_key: Some("model.xi_vna_s"),
        kind: ValueKind::Double,
        description: "Half-width of the uniform noise xi ~ U[-xi_vna_s, xi_vna_s] on theta_vNa [s]",
        additional_constraints: "at most theta_vna_s",
        range: Range::Double(DELAY_RANGE_S.0, DELAY_RANGE_S.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.params.xi_vna_s),
            change: |r, v| {
                let p = &r.params;
                Ok(ParameterChange::Noise(
                    p.xi_cna_s,
                    double("xi_vna_s", v)?,
                    p.noise_mode,
                ))
            },
        }),
    },
    Parameter {
        name: "noise_mode",
        config_key: Some("model.noise_mode"),
        kind: ValueKind::String,
        description: "When the delay noise xi is drawn: once per cardiac cycle (per-beat) or at \
                      every integration step (per-step)",
        additional_constraints: "one of: per-beat, per-step",
        range: Range::None,
        access: Some(Access {
            current: |r| ParameterValue::String(r.params.noise_mode.to_string()),
            change: |r, v| {
                let mode =
                    NoiseMode::from_str(text("noise_mode", v)?).map_err(model("noise_mode"))?;
                Ok(ParameterChange::Noise(
                    r.params.xi_cna_s,
                    r.params.xi_vna_s,
                    mode,
                ))
            },
        }),
    },
    Parameter {
        name: "respiration",
        config_key: Some("model.respiration"),
        kind: ValueKind::Bool,
        description: "Respiratory modulation of the neural activities: on (true), or off (false: \
                      replaced by its mean 2/pi)",
        additional_constraints: "",
        range: Range::None,
        access: Some(Access {
            current: |r| ParameterValue::Boolean(r.params.respiration),
            change: |_, v| match v {
                ParameterValue::Boolean(on) => Ok(ParameterChange::Respiration(*on)),
                other => Err(wrong_type("respiration", ValueKind::Bool, other)),
            },
        }),
    },
    Parameter {
        name: "time_scale",
        config_key: Some("node.time_scale"),
        kind: ValueKind::Double,
        description: "Simulated time per wall-clock time [s/s]: 1 = real time, 0 = paused; \
                      /clock is published when it is not 1",
        additional_constraints: "",
        range: Range::Double(TIME_SCALE_RANGE.0, TIME_SCALE_RANGE.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.time_scale),
            change: |_, v| Ok(ParameterChange::TimeScale(double("time_scale", v)?)),
        }),
    },
    Parameter {
        name: "publish_rate_hz",
        config_key: Some("node.publish_rate_hz"),
        kind: ValueKind::Double,
        description:
            "Rate of the blood_pressure and neural_activity topics, on the wall clock [Hz]",
        additional_constraints: "",
        range: Range::Double(PUBLISH_RATE_RANGE_HZ.0, PUBLISH_RATE_RANGE_HZ.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.publish_rate_hz),
            change: |_, v| Ok(ParameterChange::PublishRate(double("publish_rate_hz", v)?)),
        }),
    },
    Parameter {
        name: "preset",
        config_key: Some("preset"),
        kind: ValueKind::String,
        description: "Parameter preset of the model; setting it restarts the model at t = 0 from \
                      that preset, keeping delays, noise and respiration",
        additional_constraints: "one of: printed, original-cvna, figure-fit",
        range: Range::None,
        access: Some(Access {
            current: |r| ParameterValue::String(r.preset.clone()),
            change: |_, v| {
                let preset = Preset::from_str(text("preset", v)?).map_err(model("preset"))?;
                Ok(ParameterChange::Preset(preset))
            },
        }),
    },
    Parameter {
        name: "seed",
        config_key: Some("seed"),
        kind: ValueKind::Integer,
        description: "Seed of the delay-noise generator (PCG64); setting it reseeds the noise \
                      from now on, as set_noise with reseed does",
        additional_constraints: "",
        range: Range::Integer(0, i64::MAX),
        access: Some(Access {
            current: |r| seed_value(r.seed),
            change: |_, v| match v {
                ParameterValue::Integer(seed) => u64::try_from(*seed)
                    .map(ParameterChange::Seed)
                    .map_err(|_| ParameterRefusal::OutOfRange {
                        name: "seed",
                        value: *seed as f64,
                        min: 0.0,
                        max: i64::MAX as f64,
                    }),
                other => Err(wrong_type("seed", ValueKind::Integer, other)),
            },
        }),
    },
    Parameter {
        name: "ecg_enabled",
        config_key: Some("node.ecg_enabled"),
        kind: ValueKind::Bool,
        description: "Publish the synthetic ECG on the ecg topic (sh_cardio_msgs/msg/Ecg), \
                      0.5 s behind the model; off, the stream keeps its place without computing \
                      samples",
        additional_constraints: "",
        range: Range::None,
        access: Some(Access {
            current: |r| ParameterValue::Boolean(r.ecg.enabled),
            change: |_, v| match v {
                ParameterValue::Boolean(on) => Ok(ParameterChange::EcgEnabled(*on)),
                other => Err(wrong_type("ecg_enabled", ValueKind::Bool, other)),
            },
        }),
    },
    Parameter {
        name: "ecg_rate_hz",
        config_key: Some("node.ecg_rate_hz"),
        kind: ValueKind::Double,
        description: "Sample rate of the ECG, in simulated time [Hz]; a change takes effect from \
                      the next sample, without a gap",
        additional_constraints: "",
        range: Range::Double(SAMPLE_RATE_RANGE_HZ.0, SAMPLE_RATE_RANGE_HZ.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.ecg.config.sample_rate_hz),
            change: |r, v| {
                Ok(ParameterChange::Ecg(EcgConfig {
                    sample_rate_hz: double("ecg_rate_hz", v)?,
                    ..r.ecg.config
                }))
            },
        }),
    },
    Parameter {
        name: "ecg_noise_mv",
        config_key: Some("node.ecg_noise_mv"),
        kind: ValueKind::Double,
        description: "White measurement noise on the ECG, standard deviation [mV]",
        additional_constraints: "",
        range: Range::Double(AMPLITUDE_RANGE_MV.0, AMPLITUDE_RANGE_MV.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.ecg.config.noise_mv),
            change: |r, v| {
                Ok(ParameterChange::Ecg(EcgConfig {
                    noise_mv: double("ecg_noise_mv", v)?,
                    ..r.ecg.config
                }))
            },
        }),
    },
    Parameter {
        name: "ecg_wander_mv",
        config_key: Some("node.ecg_wander_mv"),
        kind: ValueKind::Double,
        description: "Random baseline wander of the ECG (0.3 Hz low-pass), RMS [mV]",
        additional_constraints: "",
        range: Range::Double(AMPLITUDE_RANGE_MV.0, AMPLITUDE_RANGE_MV.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.ecg.config.wander_mv),
            change: |r, v| {
                Ok(ParameterChange::Ecg(EcgConfig {
                    wander_mv: double("ecg_wander_mv", v)?,
                    ..r.ecg.config
                }))
            },
        }),
    },
    Parameter {
        name: "ecg_mains_mv",
        config_key: Some("node.ecg_mains_mv"),
        kind: ValueKind::Double,
        description: "Mains interference on the ECG, amplitude [mV]",
        additional_constraints: "",
        range: Range::Double(AMPLITUDE_RANGE_MV.0, AMPLITUDE_RANGE_MV.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.ecg.config.mains_mv),
            change: |r, v| {
                Ok(ParameterChange::Ecg(EcgConfig {
                    mains_mv: double("ecg_mains_mv", v)?,
                    ..r.ecg.config
                }))
            },
        }),
    },
    Parameter {
        name: "ecg_mains_hz",
        config_key: Some("node.ecg_mains_hz"),
        kind: ValueKind::Double,
        description: "Frequency of the mains interference on the ECG [Hz]",
        additional_constraints: "50.0 or 60.0",
        range: Range::DoubleStep(MAINS_HZ[0], MAINS_HZ[1], MAINS_HZ[1] - MAINS_HZ[0]),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.ecg.config.mains_hz),
            change: |r, v| {
                Ok(ParameterChange::Ecg(EcgConfig {
                    mains_hz: double("ecg_mains_hz", v)?,
                    ..r.ecg.config
                }))
            },
        }),
    },
    Parameter {
        name: "ecg_block_s",
        config_key: Some("node.ecg_block_s"),
        kind: ValueKind::Double,
        description: "Simulated time one ecg message covers [s]: whole blocks of \
                      round(ecg_block_s * ecg_rate_hz) samples, published at the first tick \
                      after they are final; 0 = every final sample at every tick",
        additional_constraints: "",
        range: Range::Double(ECG_BLOCK_RANGE_S.0, ECG_BLOCK_RANGE_S.1),
        access: Some(Access {
            current: |r| ParameterValue::Double(r.ecg.block_s),
            change: |_, v| Ok(ParameterChange::EcgBlock(double("ecg_block_s", v)?)),
        }),
    },
    Parameter {
        name: "use_sim_time",
        config_key: None,
        kind: ValueKind::Bool,
        description:
            "ros2-client's built-in; accepted and ignored: the node's stamps always follow \
                      the simulation, which is its own clock",
        additional_constraints: "",
        range: Range::None,
        access: None,
    },
];

/// The row of `name`.
pub fn find(name: &str) -> Option<&'static Parameter> {
    PARAMETERS.iter().find(|p| p.name == name)
}

/// The names of the table, for an error that lists them.
pub fn known_names() -> String {
    PARAMETERS.map(|p| p.name).join(", ")
}

fn own(name: &str) -> Result<(&'static Parameter, Access), ParameterRefusal> {
    find(name)
        .and_then(|p| p.access.map(|a| (p, a)))
        .ok_or_else(|| ParameterRefusal::Unknown { name: name.into() })
}

impl Parameter {
    /// As ros2-client's `ParameterDescriptor` (ros2-client fills in the type from the current
    /// value when it serves it).
    pub fn descriptor(&self) -> ParameterDescriptor {
        ParameterDescriptor {
            name: self.name.to_string(),
            param_type: ParameterType::NotSet,
            description: self.description.to_string(),
            additional_constraints: self.additional_constraints.to_string(),
            read_only: false,
            dynamic_typing: false,
            // Step 0: any value in the range.
            range: match self.range {
                Range::Double(from_value, to_value) => NumericRange::FloatingPointRange {
                    from_value,
                    to_value,
                    step: 0.0,
                },
                Range::DoubleStep(from_value, to_value, step) => NumericRange::FloatingPointRange {
                    from_value,
                    to_value,
                    step,
                },
                Range::Integer(from_value, to_value) => NumericRange::IntegerRange {
                    from_value,
                    to_value,
                    step: 1,
                },
                Range::None => NumericRange::NotSpecified,
            },
        }
    }
}

impl RunningValues {
    /// The parameters to declare, with their running values (the table's order).
    pub fn declarations(&self) -> Vec<(&'static str, ParameterValue)> {
        PARAMETERS
            .iter()
            .filter_map(|p| p.access.map(|a| (p.name, (a.current)(self))))
            .collect()
    }

    /// Whether `name` already has `value`: setting it again changes nothing.
    pub fn holds(&self, name: &str, value: &ParameterValue) -> bool {
        own(name).is_ok_and(|(_, a)| (a.current)(self) == *value)
    }

    /// Notes `change` as if the simulation had applied it already. One `set_parameters`
    /// request with several parameters reaches the set action for each before the simulation
    /// thread has applied the first: without this, setting `theta_cna_s` and `theta_vna_s`
    /// together sent the second with the old value of the first, undoing it.
    pub fn note(&mut self, change: &ParameterChange) {
        let p = &mut self.params;
        match *change {
            ParameterChange::Delays(cna, vna) => {
                p.theta_cna_s = cna;
                p.theta_vna_s = vna;
            }
            ParameterChange::Noise(cna, vna, mode) => {
                p.xi_cna_s = cna;
                p.xi_vna_s = vna;
                p.noise_mode = mode;
            }
            ParameterChange::Respiration(on) => p.respiration = on,
            ParameterChange::TimeScale(scale) => self.time_scale = scale,
            ParameterChange::PublishRate(rate) => self.publish_rate_hz = rate,
            ParameterChange::Preset(preset) => {
                self.params = Params::preset(preset);
                self.preset = preset.to_string();
            }
            ParameterChange::Seed(seed) => self.seed = seed,
            ParameterChange::EcgEnabled(on) => self.ecg.enabled = on,
            ParameterChange::Ecg(config) => self.ecg.config = config,
            ParameterChange::EcgBlock(block_s) => self.ecg.block_s = block_s,
        }
    }
}

fn in_range(
    name: &'static str,
    value: f64,
    (min, max): (f64, f64),
) -> Result<(), ParameterRefusal> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(ParameterRefusal::OutOfRange {
            name,
            value,
            min,
            max,
        })
    }
}

impl ParameterChange {
    /// Whether the change may be applied to `running`, without side effects: the model's own
    /// checks for delays and noise, the node's ranges for its rates.
    pub fn check(&self, running: &RunningValues) -> Result<(), ParameterRefusal> {
        let p = &running.params;
        match *self {
            ParameterChange::Delays(cna, vna) => {
                p.check_delays(cna, vna).map_err(model("theta_cna_s"))
            }
            ParameterChange::Noise(cna, vna, _) => {
                p.check_noise(cna, vna).map_err(model("xi_cna_s"))
            }
            ParameterChange::TimeScale(scale) => in_range("time_scale", scale, TIME_SCALE_RANGE),
            ParameterChange::PublishRate(rate) => {
                in_range("publish_rate_hz", rate, PUBLISH_RATE_RANGE_HZ)
            }
            ParameterChange::Ecg(config) => Ok(config.validate()?),
            ParameterChange::EcgBlock(block_s) => {
                in_range("ecg_block_s", block_s, ECG_BLOCK_RANGE_S)
            }
            ParameterChange::Respiration(_)
            | ParameterChange::Preset(_)
            | ParameterChange::Seed(_)
            | ParameterChange::EcgEnabled(_) => Ok(()),
        }
    }
}

/// Checks `name = value` against the running values, without side effects, and says what it
/// would change. The refusal names parameter, value and allowed range.
pub fn check(
    running: &RunningValues,
    name: &str,
    value: &ParameterValue,
) -> Result<ParameterChange, ParameterRefusal> {
    let (_, access) = own(name)?;
    let change = (access.change)(running, value)?;
    change.check(running)?;
    Ok(change)
}

/// The model parameters of `preset` with the running node's delays, noise, respiration and
/// step carried over (a preset names the physiology, not the experiment).
pub fn preset_params(preset: Preset, running: &Params) -> Params {
    Params {
        theta_cna_s: running.theta_cna_s,
        theta_vna_s: running.theta_vna_s,
        xi_cna_s: running.xi_cna_s,
        xi_vna_s: running.xi_vna_s,
        noise_mode: running.noise_mode,
        respiration: running.respiration,
        step_s: running.step_s,
        ..Params::preset(preset)
    }
}

/// What ros2-client's validator and set action do with a new value, over the running values
/// the simulation thread keeps up to date ([`SetAction::sync`]).
///
/// The validator checks ([`check`]); the set action turns the value into a change relative to
/// the values noted so far and hands it on, and does nothing when the value already holds. So
/// a change is checked once, by the validator, and the simulation's mirror of its own values
/// into the store (which runs both callbacks) neither re-checks nor re-sends anything.
///
/// Changes sent but not yet applied are counted: while one is on its way, the noted values are
/// ahead of the simulation's, so [`SetAction::sync`] keeps them and tells the simulation not
/// to mirror its (older) values, which the set action would otherwise take for a user's. A
/// user's change can still arrive between that answer and the mirror's writes; so the mirror
/// writes inside [`SetAction::mirror`], and the callbacks its writes run refuse them
/// ([`ParameterRefusal::Superseded`]) when a change is on its way by then.
#[derive(Debug, Clone)]
pub struct SetAction {
    state: std::sync::Arc<std::sync::Mutex<Noted>>,
}

#[derive(Debug)]
struct Noted {
    values: RunningValues,
    /// Changes handed on and not yet applied by the simulation.
    pending: u32,
    /// The thread writing the simulation's values into the store ([`SetAction::mirror`]), while
    /// it does: the callbacks on that thread are the mirror's, not a user's.
    mirroring: Option<std::thread::ThreadId>,
}

impl Noted {
    /// Whether the callback running now is the mirror's, and then whether to refuse it.
    fn mirror_refusal(&self, name: &str) -> Option<Result<(), ParameterRefusal>> {
        if self.mirroring != Some(std::thread::current().id()) {
            return None;
        }
        Some(if self.pending > 0 {
            Err(ParameterRefusal::Superseded { name: name.into() })
        } else {
            Ok(())
        })
    }
}

impl SetAction {
    /// Over `running` (the node's values at start).
    pub fn new(running: RunningValues) -> SetAction {
        SetAction {
            state: std::sync::Arc::new(std::sync::Mutex::new(Noted {
                values: running,
                pending: 0,
                mirroring: None,
            })),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Noted> {
        // A panic while holding the lock cannot leave the state half-written (every write is
        // one assignment), so a poisoned lock is still usable.
        self.state.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The validator: `Ok` when `name = value` may be set.
    pub fn validate(&self, name: &str, value: &ParameterValue) -> Result<(), ParameterRefusal> {
        let noted = self.lock();
        if let Some(mirror) = noted.mirror_refusal(name) {
            return mirror;
        }
        if noted.values.holds(name, value) {
            return Ok(());
        }
        check(&noted.values, name, value).map(|_| ())
    }

    /// The set action: the change to send to the simulation (counted as pending until
    /// [`SetAction::sync`] says it was applied), `None` when the value already holds. Called
    /// after [`SetAction::validate`] accepted the value.
    pub fn change(
        &self,
        name: &str,
        value: &ParameterValue,
    ) -> Result<Option<ParameterChange>, ParameterRefusal> {
        let mut noted = self.lock();
        if let Some(mirror) = noted.mirror_refusal(name) {
            // The mirror writes the values the simulation runs with: nothing to send.
            return mirror.map(|()| None);
        }
        if noted.values.holds(name, value) {
            return Ok(None);
        }
        let (_, access) = own(name)?;
        let change = (access.change)(&noted.values, value)?;
        noted.values.note(&change);
        noted.pending += 1;
        Ok(Some(change))
    }

    /// The simulation applied a command (`applied_change`: one this set action sent) and runs
    /// with `running`. Returns whether to mirror `running` into the store: not while other
    /// changes are on their way (the store holds their newer values already, and the last of
    /// them brings the mirror).
    pub fn sync(&self, running: RunningValues, applied_change: bool) -> bool {
        let mut noted = self.lock();
        if applied_change {
            noted.pending = noted.pending.saturating_sub(1);
        }
        if noted.pending == 0 {
            noted.values = running;
            true
        } else {
            false
        }
    }

    /// Runs `write`, the simulation's writes of its values into the store, as the mirror: the
    /// validator and set action they run on this thread send nothing, and refuse a value when
    /// a user's change arrived since [`SetAction::sync`] allowed the mirror.
    pub fn mirror<R>(&self, write: impl FnOnce() -> R) -> R {
        self.lock().mirroring = Some(std::thread::current().id());
        let result = write();
        self.lock().mirroring = None;
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn running() -> RunningValues {
        RunningValues {
            params: Params::preset(Preset::Printed),
            time_scale: 1.0,
            publish_rate_hz: 100.0,
            preset: "printed".into(),
            seed: 1,
            ecg: crate::config::node::NodeConfig::default().ecg_settings(),
        }
    }

    #[test]
    fn parameters_are_checked_against_the_running_values() {
        let s = running();
        assert_eq!(
            check(&s, "theta_cna_s", &ParameterValue::Double(3.0)),
            Ok(ParameterChange::Delays(3.0, s.params.theta_vna_s))
        );
        let err = check(&s, "publish_rate_hz", &ParameterValue::Double(5000.0))
            .unwrap_err()
            .to_string();
        assert!(err.contains("publish_rate_hz = 5000"), "{err}");
        assert!(err.contains("1 ..= 1000"), "{err}");
        assert!(matches!(
            check(&s, "theta_cna_s", &ParameterValue::Integer(3)),
            Err(ParameterRefusal::WrongType {
                name: "theta_cna_s",
                expected: ValueKind::Double,
                ..
            })
        ));
        assert!(check(&s, "xi_cna_s", &ParameterValue::Double(5.0)).is_err());
        assert!(check(&s, "preset", &ParameterValue::String("x".into())).is_err());
        assert_eq!(
            check(&s, "preset", &ParameterValue::String("figure-fit".into())),
            Ok(ParameterChange::Preset(Preset::FigureFit))
        );
        assert!(check(&s, "time_scale", &ParameterValue::Double(-1.0)).is_err());
        assert_eq!(
            check(&s, "seed", &ParameterValue::Integer(7)),
            Ok(ParameterChange::Seed(7))
        );
        assert!(matches!(
            check(&s, "seed", &ParameterValue::Integer(-1)),
            Err(ParameterRefusal::OutOfRange { name: "seed", .. })
        ));
        assert_eq!(
            check(&s, "theta_cNa", &ParameterValue::Double(3.0)),
            Err(ParameterRefusal::Unknown {
                name: "theta_cNa".into()
            })
        );
    }

    #[test]
    fn two_delays_set_in_one_request_both_take_effect() {
        // Each parameter of one request reaches the set action before the simulation applies
        // the first; the noted values carry the first into the second's change.
        let action = SetAction::new(running());
        let first = action
            .change("theta_cna_s", &ParameterValue::Double(2.8))
            .unwrap();
        assert_eq!(first, Some(ParameterChange::Delays(2.8, 1.65)));
        let second = action
            .change("theta_vna_s", &ParameterValue::Double(1.9))
            .unwrap();
        assert_eq!(second, Some(ParameterChange::Delays(2.8, 1.9)));
        let mut s = running();
        s.note(&ParameterChange::Preset(Preset::FigureFit));
        assert_eq!(s.preset, "figure-fit");
        assert_eq!(s.params, Params::preset(Preset::FigureFit));
    }

    #[test]
    fn noise_then_a_shorter_delay_in_one_request_refuses_the_delay_that_no_longer_fits() {
        // ξ̂_cNa = 1.0 s fits the running θ_cNa = 1.65 s; the same request's θ_cNa = 0.5 s
        // would leave ξ̂ > θ, so the validator refuses it against the noted noise.
        let action = SetAction::new(running());
        assert_eq!(
            action.validate("xi_cna_s", &ParameterValue::Double(1.0)),
            Ok(())
        );
        assert!(action
            .change("xi_cna_s", &ParameterValue::Double(1.0))
            .unwrap()
            .is_some());
        assert!(matches!(
            action.validate("theta_cna_s", &ParameterValue::Double(0.5)),
            Err(ParameterRefusal::Model { .. })
        ));
    }

    #[test]
    fn setting_the_value_that_holds_is_no_change_and_needs_no_check() {
        let action = SetAction::new(running());
        for (name, value) in running().declarations() {
            assert_eq!(action.validate(name, &value), Ok(()), "{name}");
            assert_eq!(action.change(name, &value), Ok(None), "{name}");
        }
        // A new value is a change once; the simulation's echo of it is none.
        let new = ParameterValue::Double(10.0);
        assert_eq!(
            action.change("time_scale", &new),
            Ok(Some(ParameterChange::TimeScale(10.0)))
        );
        assert_eq!(action.change("time_scale", &new), Ok(None));
        let mut synced = running();
        synced.time_scale = 10.0;
        assert!(action.sync(synced, true), "nothing else on its way: mirror");
        assert_eq!(action.change("time_scale", &new), Ok(None));
    }

    #[test]
    fn a_users_change_arriving_during_the_mirror_is_not_overwritten_by_it() {
        let action = SetAction::new(running());
        let old_s = running().params.theta_vna_s;
        assert!(action.sync(running(), false), "nothing on its way: mirror");
        // The user's change slips in after sync allowed the mirror, before its writes.
        let users = ParameterValue::Double(old_s + 0.4);
        action.validate("theta_vna_s", &users).unwrap();
        assert!(action.change("theta_vna_s", &users).unwrap().is_some());
        // The mirror's write of the older value: refused, nothing sent.
        let older = ParameterValue::Double(old_s);
        let refused = action.mirror(|| {
            (
                action.validate("theta_vna_s", &older),
                action.change("theta_vna_s", &older),
            )
        });
        assert!(matches!(
            refused.0,
            Err(ParameterRefusal::Superseded { .. })
        ));
        assert!(matches!(
            refused.1,
            Err(ParameterRefusal::Superseded { .. })
        ));
        // Outside the mirror, the same value is a user's change again (sent).
        assert!(action.change("theta_vna_s", &older).unwrap().is_some());
        // Once every change is applied, the mirror's writes go through and send nothing.
        let mut applied = running();
        applied.params.theta_vna_s = old_s;
        assert!(!action.sync(applied.clone(), true));
        assert!(action.sync(applied, true));
        let written = action.mirror(|| action.change("theta_vna_s", &older));
        assert_eq!(written, Ok(None));
    }

    #[test]
    fn while_a_change_is_on_its_way_the_simulations_older_values_are_not_mirrored() {
        let action = SetAction::new(running());
        let change = action.change("theta_cna_s", &ParameterValue::Double(3.0));
        assert_eq!(change, Ok(Some(ParameterChange::Delays(3.0, 1.65))));
        // The simulation applies a service call first: its θ_cNa is still the old one.
        assert!(!action.sync(running(), false), "no mirror of the old θ_cNa");
        // The noted value stands, so setting it again is still no change, and the old value
        // is a change of its own.
        assert_eq!(
            action.change("theta_cna_s", &ParameterValue::Double(3.0)),
            Ok(None)
        );
        // Then the parameter change arrives.
        let mut applied = running();
        applied.params.theta_cna_s = 3.0;
        assert!(action.sync(applied, true));
    }

    #[test]
    fn every_declared_parameter_is_described_once_with_its_checks_range() {
        let s = running();
        let declared: Vec<&str> = s.declarations().iter().map(|(name, _)| *name).collect();
        let described: Vec<&str> = PARAMETERS.iter().map(|d| d.name).collect();
        for name in &declared {
            assert_eq!(described.iter().filter(|d| *d == name).count(), 1, "{name}");
        }
        assert_eq!(described.len(), declared.len() + 1, "and use_sim_time");
        for (name, _) in s.declarations() {
            let doc = find(name).unwrap();
            assert!(!doc.description.is_empty(), "{name}");
            if let Range::Double(min, max) = doc.range {
                // The ends are accepted, a step beyond either is refused.
                for (v, ok) in [
                    (min, true),
                    (max, true),
                    (min - 0.5, false),
                    (max + 0.5, false),
                ] {
                    let result = match name {
                        // ξ̂ is also bounded by θ: check the range against a long delay.
                        "xi_cna_s" | "xi_vna_s" => {
                            let mut wide = s.clone();
                            wide.params.theta_cna_s = max;
                            wide.params.theta_vna_s = max;
                            check(&wide, name, &ParameterValue::Double(v))
                        }
                        "theta_cna_s" | "theta_vna_s" => {
                            let mut quiet = s.clone();
                            quiet.params.xi_cna_s = 0.0;
                            quiet.params.xi_vna_s = 0.0;
                            check(&quiet, name, &ParameterValue::Double(v))
                        }
                        _ => check(&s, name, &ParameterValue::Double(v)),
                    };
                    assert_eq!(result.is_ok(), ok, "{name} = {v}: {result:?}");
                }
            }
        }
    }

    #[test]
    fn every_declared_parameter_passes_its_own_check_and_has_its_kind() {
        let s = running();
        for (name, value) in s.declarations() {
            assert!(check(&s, name, &value).is_ok(), "{name}");
            let kind = match value {
                ParameterValue::Double(_) => ValueKind::Double,
                ParameterValue::Integer(_) => ValueKind::Integer,
                ParameterValue::Boolean(_) => ValueKind::Bool,
                ParameterValue::String(_) => ValueKind::String,
                other => panic!("{name} declared as {other:?}"),
            };
            assert_eq!(find(name).unwrap().kind, kind, "{name}");
        }
    }

    #[test]
    fn a_preset_keeps_the_experiment_settings() {
        let mut running = Params::preset(Preset::Printed);
        running.theta_cna_s = 3.0;
        let p = preset_params(Preset::FigureFit, &running);
        assert_eq!(p.theta_cna_s, 3.0);
        assert_eq!(p.k_vna, Params::preset(Preset::FigureFit).k_vna);
    }
}
