//! Model commands from services and parameters: checked without side effects first (the
//! model's `Params::check_*`), applied between integration steps only when valid. A refused
//! request leaves the running simulation exactly as it was and says which field, which value
//! and what range.

use std::str::FromStr;

use ros2_client::ParameterValue;

use crate::interfaces::{CommandResponse, ResetRequest, SetDelaysRequest, SetNoiseRequest};
use crate::model::{NoiseMode, ParamError, Params, Preset, Simulation};

use super::node_config::{check_range, PUBLISH_RATE_RANGE_HZ, TIME_SCALE_RANGE};
use crate::model::params::DELAY_RANGE_S;

fn refused(error: impl std::fmt::Display) -> CommandResponse {
    CommandResponse {
        success: false,
        message: format!("refused: {error}"),
    }
}

/// `set_delays`: new nominal θ_cNa, θ_vNa.
pub fn set_delays(sim: &mut Simulation, request: &SetDelaysRequest) -> CommandResponse {
    if let Err(e) = sim
        .params()
        .check_delays(request.theta_cna_s, request.theta_vna_s)
    {
        return refused(e);
    }
    match sim.set_delays(request.theta_cna_s, request.theta_vna_s) {
        Ok(()) => CommandResponse {
            success: true,
            message: format!(
                "theta_cna_s = {} s, theta_vna_s = {} s from t = {:.3} s",
                request.theta_cna_s,
                request.theta_vna_s,
                sim.time_s()
            ),
        },
        Err(e) => refused(e),
    }
}

/// Parses a noise mode; the empty string keeps `current`.
pub fn parse_noise_mode(text: &str, current: NoiseMode) -> Result<NoiseMode, ParamError> {
    if text.is_empty() {
        Ok(current)
    } else {
        NoiseMode::from_str(text)
    }
}

/// `set_noise`: new ξ̂ half-widths, mode, optional reseed.
pub fn set_noise(sim: &mut Simulation, request: &SetNoiseRequest) -> CommandResponse {
    let mode = match parse_noise_mode(&request.noise_mode, sim.params().noise_mode) {
        Ok(mode) => mode,
        Err(e) => return refused(format!("noise_mode: {e}")),
    };
    if let Err(e) = sim.params().check_noise(request.xi_cna_s, request.xi_vna_s) {
        return refused(e);
    }
    let reseed = request.reseed.then_some(request.seed);
    match sim.set_noise(request.xi_cna_s, request.xi_vna_s, mode, reseed) {
        Ok(()) => CommandResponse {
            success: true,
            message: format!(
                "xi_cna_s = {} s, xi_vna_s = {} s, noise_mode = {mode}{} from t = {:.3} s",
                request.xi_cna_s,
                request.xi_vna_s,
                match reseed {
                    Some(seed) => format!(", reseeded with {seed}"),
                    None => String::new(),
                },
                sim.time_s()
            ),
        },
        Err(e) => refused(e),
    }
}

/// `reset`: back to t = 0 with the current parameters.
pub fn reset(sim: &mut Simulation, request: &ResetRequest) -> CommandResponse {
    let reseed = request.reseed.then_some(request.seed);
    sim.reset(reseed);
    CommandResponse {
        success: true,
        message: format!("reset to t = 0 with seed {}", sim.seed()),
    }
}

/// Names of the node's declared ROS 2 parameters.
pub mod names {
    /// θ_cNa [s] (Double).
    pub const THETA_CNA_S: &str = "theta_cna_s";
    /// θ_vNa [s] (Double).
    pub const THETA_VNA_S: &str = "theta_vna_s";
    /// ξ̂_cNa [s] (Double).
    pub const XI_CNA_S: &str = "xi_cna_s";
    /// ξ̂_vNa [s] (Double).
    pub const XI_VNA_S: &str = "xi_vna_s";
    /// `per-beat` / `per-step` (String).
    pub const NOISE_MODE: &str = "noise_mode";
    /// Respiration on/off (Bool).
    pub const RESPIRATION: &str = "respiration";
    /// Simulated/wall time ratio (Double).
    pub const TIME_SCALE: &str = "time_scale";
    /// Sensor-topic rate [Hz] (Double).
    pub const PUBLISH_RATE_HZ: &str = "publish_rate_hz";
    /// Parameter preset (String); setting it restarts the model from that preset.
    pub const PRESET: &str = "preset";
}

/// What `describe_parameters` says about one parameter (ROS 2 `ParameterDescriptor`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParameterDoc {
    /// The parameter's name ([`names`]).
    pub name: &'static str,
    /// What it is, with its unit in brackets for a number.
    pub description: &'static str,
    /// Constraints a range cannot say (empty when none).
    pub additional_constraints: &'static str,
    /// Accepted (min, max) of a double, from the same constants the checks use.
    pub range: Option<(f64, f64)>,
}

/// The descriptions of every parameter the node declares, and of ros2-client's built-in
/// `use_sim_time`. The ranges are the checks' own constants, so the two cannot disagree.
pub const PARAMETER_DOCS: [ParameterDoc; 10] = [
    ParameterDoc {
        name: names::THETA_CNA_S,
        description: "Nominal cardiac sympathetic delay theta_cNa, before noise [s]",
        additional_constraints: "at least xi_cna_s, so that theta + xi stays >= 0",
        range: Some(DELAY_RANGE_S),
    },
    ParameterDoc {
        name: names::THETA_VNA_S,
        description: "Nominal vascular sympathetic delay theta_vNa, before noise [s]",
        additional_constraints: "at least xi_vna_s, so that theta + xi stays >= 0",
        range: Some(DELAY_RANGE_S),
    },
    ParameterDoc {
        name: names::XI_CNA_S,
        description: "Half-width of the uniform noise xi ~ U[-xi_cna_s, xi_cna_s] on theta_cNa [s]",
        additional_constraints: "at most theta_cna_s",
        range: Some(DELAY_RANGE_S),
    },
    ParameterDoc {
        name: names::XI_VNA_S,
        description: "Half-width of the uniform noise xi ~ U[-xi_vna_s, xi_vna_s] on theta_vNa [s]",
        additional_constraints: "at most theta_vna_s",
        range: Some(DELAY_RANGE_S),
    },
    ParameterDoc {
        name: names::NOISE_MODE,
        description: "When the delay noise xi is drawn: once per cardiac cycle (per-beat) or at \
                      every integration step (per-step)",
        additional_constraints: "one of: per-beat, per-step",
        range: None,
    },
    ParameterDoc {
        name: names::RESPIRATION,
        description: "Respiratory modulation of the neural activities: on (true), or off (false: \
                      replaced by its mean 2/pi)",
        additional_constraints: "",
        range: None,
    },
    ParameterDoc {
        name: names::TIME_SCALE,
        description: "Simulated time per wall-clock time [s/s]: 1 = real time, 0 = paused; \
                      /clock is published when it is not 1",
        additional_constraints: "",
        range: Some(TIME_SCALE_RANGE),
    },
    ParameterDoc {
        name: names::PUBLISH_RATE_HZ,
        description:
            "Rate of the blood_pressure and neural_activity topics, on the wall clock [Hz]",
        additional_constraints: "",
        range: Some(PUBLISH_RATE_RANGE_HZ),
    },
    ParameterDoc {
        name: names::PRESET,
        description: "Parameter preset of the model; setting it restarts the model at t = 0 from \
                      that preset, keeping delays, noise and respiration",
        additional_constraints: "one of: printed, original-cvna, figure-fit",
        range: None,
    },
    ParameterDoc {
        name: "use_sim_time",
        description:
            "ros2-client's built-in; accepted and ignored: the node's stamps always follow \
                      the simulation, which is its own clock",
        additional_constraints: "",
        range: None,
    },
];

impl ParameterDoc {
    /// As ros2-client's `ParameterDescriptor` (the type is filled in from the current value
    /// when it is served).
    pub fn descriptor(&self) -> ros2_client::parameters::ParameterDescriptor {
        use ros2_client::parameters::{NumericRange, ParameterDescriptor, ParameterType};
        ParameterDescriptor {
            name: self.name.to_string(),
            param_type: ParameterType::NotSet,
            description: self.description.to_string(),
            additional_constraints: self.additional_constraints.to_string(),
            read_only: false,
            dynamic_typing: false,
            range: match self.range {
                Some((from_value, to_value)) => NumericRange::FloatingPointRange {
                    from_value,
                    to_value,
                    // 0: any value in the range.
                    step: 0.0,
                },
                None => NumericRange::NotSpecified,
            },
        }
    }
}

/// What the parameter validator compares a new value with: the running values.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterSnapshot {
    /// Model parameters in force.
    pub params: Params,
    /// Current time scale.
    pub time_scale: f64,
    /// Current sensor rate, Hz.
    pub publish_rate_hz: f64,
    /// Current preset name.
    pub preset: String,
}

impl ParameterSnapshot {
    /// Notes `change` as if the simulation had applied it already. One `set_parameters`
    /// request with several parameters checks each against this snapshot before the
    /// simulation thread has applied the first: without this, setting `theta_cna_s` and
    /// `theta_vna_s` together sent the second with the old value of the first, undoing it.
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
        }
    }

    /// The parameters to declare, with their current values.
    pub fn declarations(&self) -> Vec<(&'static str, ParameterValue)> {
        let p = &self.params;
        vec![
            (names::THETA_CNA_S, ParameterValue::Double(p.theta_cna_s)),
            (names::THETA_VNA_S, ParameterValue::Double(p.theta_vna_s)),
            (names::XI_CNA_S, ParameterValue::Double(p.xi_cna_s)),
            (names::XI_VNA_S, ParameterValue::Double(p.xi_vna_s)),
            (
                names::NOISE_MODE,
                ParameterValue::String(p.noise_mode.to_string()),
            ),
            (names::RESPIRATION, ParameterValue::Boolean(p.respiration)),
            (names::TIME_SCALE, ParameterValue::Double(self.time_scale)),
            (
                names::PUBLISH_RATE_HZ,
                ParameterValue::Double(self.publish_rate_hz),
            ),
            (names::PRESET, ParameterValue::String(self.preset.clone())),
        ]
    }
}

fn expect_double(name: &str, value: &ParameterValue) -> Result<f64, String> {
    match value {
        ParameterValue::Double(v) => Ok(*v),
        other => Err(format!(
            "{name} must be a double (write 3.0, not 3), got {other:?}"
        )),
    }
}

/// A parameter change, checked and typed.
#[derive(Debug, Clone, PartialEq)]
pub enum ParameterChange {
    /// New θ_cNa, θ_vNa (the other one unchanged).
    Delays(f64, f64),
    /// New ξ̂ and mode.
    Noise(f64, f64, NoiseMode),
    /// Respiration on/off.
    Respiration(bool),
    /// New time scale.
    TimeScale(f64),
    /// New sensor rate, Hz.
    PublishRate(f64),
    /// Restart from a preset.
    Preset(Preset),
}

/// Checks `name = value` against the running values, without side effects, and says what it
/// would change. The error text names parameter, value and allowed range.
pub fn check_parameter(
    snapshot: &ParameterSnapshot,
    name: &str,
    value: &ParameterValue,
) -> Result<ParameterChange, String> {
    let p = &snapshot.params;
    match name {
        names::THETA_CNA_S | names::THETA_VNA_S => {
            let v = expect_double(name, value)?;
            let (c, vna) = if name == names::THETA_CNA_S {
                (v, p.theta_vna_s)
            } else {
                (p.theta_cna_s, v)
            };
            p.check_delays(c, vna).map_err(|e| e.to_string())?;
            Ok(ParameterChange::Delays(c, vna))
        }
        names::XI_CNA_S | names::XI_VNA_S => {
            let v = expect_double(name, value)?;
            let (c, vna) = if name == names::XI_CNA_S {
                (v, p.xi_vna_s)
            } else {
                (p.xi_cna_s, v)
            };
            p.check_noise(c, vna).map_err(|e| e.to_string())?;
            Ok(ParameterChange::Noise(c, vna, p.noise_mode))
        }
        names::NOISE_MODE => match value {
            ParameterValue::String(text) => NoiseMode::from_str(text)
                .map(|mode| ParameterChange::Noise(p.xi_cna_s, p.xi_vna_s, mode))
                .map_err(|e| format!("noise_mode: {e}")),
            other => Err(format!("noise_mode must be a string, got {other:?}")),
        },
        names::RESPIRATION => match value {
            ParameterValue::Boolean(on) => Ok(ParameterChange::Respiration(*on)),
            other => Err(format!("respiration must be a bool, got {other:?}")),
        },
        names::TIME_SCALE => {
            let v = expect_double(name, value)?;
            let (min, max) = TIME_SCALE_RANGE;
            check_range("time_scale", v, min, max).map_err(|e| e.to_string())?;
            Ok(ParameterChange::TimeScale(v))
        }
        names::PUBLISH_RATE_HZ => {
            let v = expect_double(name, value)?;
            let (min_hz, max_hz) = PUBLISH_RATE_RANGE_HZ;
            check_range("publish_rate_hz", v, min_hz, max_hz).map_err(|e| e.to_string())?;
            Ok(ParameterChange::PublishRate(v))
        }
        names::PRESET => match value {
            ParameterValue::String(text) => Preset::from_str(text)
                .map(ParameterChange::Preset)
                .map_err(|e| e.to_string()),
            other => Err(format!("preset must be a string, got {other:?}")),
        },
        other => Err(format!("unknown parameter `{other}`")),
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn sim() -> Simulation {
        Simulation::new(Params::preset(Preset::Printed), 1).unwrap()
    }

    fn advance(sim: &mut Simulation, steps: usize) {
        for _ in 0..steps {
            sim.step().unwrap();
        }
    }

    #[test]
    fn valid_delays_are_applied() {
        let mut sim = sim();
        let response = set_delays(
            &mut sim,
            &SetDelaysRequest {
                theta_cna_s: 3.0,
                theta_vna_s: 1.5,
            },
        );
        assert!(response.success, "{}", response.message);
        assert_eq!(sim.params().theta_cna_s, 3.0);
        assert_eq!(sim.params().theta_vna_s, 1.5);
    }

    #[test]
    fn a_negative_delay_is_refused_naming_field_value_and_range_and_changes_nothing() {
        let mut sim = sim();
        advance(&mut sim, 100);
        let before = sim.clone();
        let response = set_delays(
            &mut sim,
            &SetDelaysRequest {
                theta_cna_s: -1.0,
                theta_vna_s: 1.65,
            },
        );
        assert!(!response.success);
        assert!(
            response.message.contains("theta_cna_s"),
            "{}",
            response.message
        );
        assert!(response.message.contains("-1"), "{}", response.message);
        assert!(
            response.message.contains("0 ..= 30"),
            "{}",
            response.message
        );
        assert_eq!(sim.params(), before.params());
        assert_eq!(sim.sample(), before.sample());
    }

    #[test]
    fn non_finite_delays_and_noise_above_the_delay_are_refused() {
        let mut sim = sim();
        for theta in [f64::NAN, f64::INFINITY] {
            let r = set_delays(
                &mut sim,
                &SetDelaysRequest {
                    theta_cna_s: theta,
                    theta_vna_s: 1.65,
                },
            );
            assert!(!r.success);
        }
        let before = sim.params().clone();
        let r = set_noise(
            &mut sim,
            &SetNoiseRequest {
                xi_cna_s: 2.0,
                xi_vna_s: 0.0,
                noise_mode: String::new(),
                reseed: false,
                seed: 0,
            },
        );
        assert!(!r.success);
        assert!(r.message.contains("xi_cna_s"), "{}", r.message);
        assert_eq!(sim.params(), &before);
    }

    #[test]
    fn an_unknown_noise_mode_is_refused() {
        let mut sim = sim();
        let r = set_noise(
            &mut sim,
            &SetNoiseRequest {
                xi_cna_s: 0.5,
                xi_vna_s: 0.5,
                noise_mode: "sometimes".into(),
                reseed: false,
                seed: 0,
            },
        );
        assert!(!r.success);
        assert!(r.message.contains("noise_mode"), "{}", r.message);
        assert!(r.message.contains("sometimes"), "{}", r.message);
        assert_eq!(sim.params().xi_cna_s, 0.0);
    }

    #[test]
    fn noise_with_reseed_is_applied() {
        let mut sim = sim();
        let r = set_noise(
            &mut sim,
            &SetNoiseRequest {
                xi_cna_s: 0.5,
                xi_vna_s: 0.25,
                noise_mode: "per-step".into(),
                reseed: true,
                seed: 99,
            },
        );
        assert!(r.success, "{}", r.message);
        assert_eq!(sim.params().noise_mode, NoiseMode::PerStep);
        assert_eq!(sim.seed(), 99);
    }

    #[test]
    fn reset_returns_to_time_zero() {
        let mut sim = sim();
        advance(&mut sim, 500);
        let r = reset(&mut sim, &ResetRequest::default());
        assert!(r.success);
        assert_eq!(sim.steps(), 0);
    }

    fn snapshot() -> ParameterSnapshot {
        ParameterSnapshot {
            params: Params::preset(Preset::Printed),
            time_scale: 1.0,
            publish_rate_hz: 100.0,
            preset: "printed".into(),
        }
    }

    #[test]
    fn parameters_are_checked_against_the_running_values() {
        let s = snapshot();
        assert_eq!(
            check_parameter(&s, names::THETA_CNA_S, &ParameterValue::Double(3.0)),
            Ok(ParameterChange::Delays(3.0, s.params.theta_vna_s))
        );
        let err = check_parameter(&s, names::PUBLISH_RATE_HZ, &ParameterValue::Double(5000.0))
            .unwrap_err();
        assert!(err.contains("publish_rate_hz = 5000"), "{err}");
        assert!(err.contains("1 ..= 1000"), "{err}");
        assert!(check_parameter(&s, names::THETA_CNA_S, &ParameterValue::Integer(3)).is_err());
        assert!(check_parameter(&s, names::XI_CNA_S, &ParameterValue::Double(5.0)).is_err());
        assert!(check_parameter(&s, names::PRESET, &ParameterValue::String("x".into())).is_err());
        assert_eq!(
            check_parameter(
                &s,
                names::PRESET,
                &ParameterValue::String("figure-fit".into())
            ),
            Ok(ParameterChange::Preset(Preset::FigureFit))
        );
        assert!(check_parameter(&s, names::TIME_SCALE, &ParameterValue::Double(-1.0)).is_err());
    }

    #[test]
    fn two_delays_set_in_one_request_both_take_effect() {
        // Each parameter of one request is checked before the simulation applies the first;
        // the noted snapshot carries the first into the second's change.
        let mut s = snapshot();
        let first = check_parameter(&s, names::THETA_CNA_S, &ParameterValue::Double(2.8)).unwrap();
        s.note(&first);
        let second = check_parameter(&s, names::THETA_VNA_S, &ParameterValue::Double(1.9)).unwrap();
        assert_eq!(second, ParameterChange::Delays(2.8, 1.9));
        s.note(&ParameterChange::Preset(Preset::FigureFit));
        assert_eq!(s.preset, "figure-fit");
        assert_eq!(s.params, Params::preset(Preset::FigureFit));
    }

    #[test]
    fn every_declared_parameter_is_described_once_with_its_checks_range() {
        let s = snapshot();
        let declared: Vec<&str> = s.declarations().iter().map(|(name, _)| *name).collect();
        let described: Vec<&str> = PARAMETER_DOCS.iter().map(|d| d.name).collect();
        for name in &declared {
            assert_eq!(described.iter().filter(|d| *d == name).count(), 1, "{name}");
        }
        assert_eq!(described.len(), declared.len() + 1, "and use_sim_time");
        for (name, _) in s.declarations() {
            let doc = PARAMETER_DOCS.iter().find(|d| d.name == name).unwrap();
            assert!(!doc.description.is_empty(), "{name}");
            if let Some((min, max)) = doc.range {
                // The ends are accepted, a step beyond either is refused.
                for (v, ok) in [
                    (min, true),
                    (max, true),
                    (min - 0.5, false),
                    (max + 0.5, false),
                ] {
                    let result = match name {
                        // ξ̂ is also bounded by θ: check the range against a long delay.
                        names::XI_CNA_S | names::XI_VNA_S => {
                            let mut wide = s.clone();
                            wide.params.theta_cna_s = max;
                            wide.params.theta_vna_s = max;
                            check_parameter(&wide, name, &ParameterValue::Double(v))
                        }
                        names::THETA_CNA_S | names::THETA_VNA_S => {
                            let mut quiet = s.clone();
                            quiet.params.xi_cna_s = 0.0;
                            quiet.params.xi_vna_s = 0.0;
                            check_parameter(&quiet, name, &ParameterValue::Double(v))
                        }
                        _ => check_parameter(&s, name, &ParameterValue::Double(v)),
                    };
                    assert_eq!(result.is_ok(), ok, "{name} = {v}: {result:?}");
                }
            }
        }
    }

    #[test]
    fn every_declared_parameter_passes_its_own_check() {
        let s = snapshot();
        for (name, value) in s.declarations() {
            assert!(check_parameter(&s, name, &value).is_ok(), "{name}");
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
