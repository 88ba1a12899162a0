//! The HRV node's analysis settings (`window_s`, `update_period_s`, `method`,
//! `artefact_correction`): one table ([`PARAMETERS`]) that declares the ROS parameters, gives
//! their descriptors, and checks every value, whether it comes from `config/hrv.yaml`, a `-p`,
//! a params file or a `ros2 param set`. Checking has no side effects: it returns the change,
//! and applying it is a separate step (a message to the driver thread in the node).

use ros2_client::ParameterValue;

/// Allowed window lengths [s]: from an ultra-short 10 s (only the time-domain metrics are
/// meaningful) to one hour (a long window costs more per update and memory, nothing else).
pub const WINDOW_RANGE_S: (f64, f64) = (10.0, 3600.0);
/// Allowed update periods, in the source's time (beat onsets) [s].
pub const UPDATE_PERIOD_RANGE_S: (f64, f64) = (0.5, 3600.0);
/// The method presets the node offers (`hrv::Method::from_name` knows them).
pub const METHODS: [&str; 2] = ["neurokit2", "task_force"];

/// Parameter names, spelled once.
pub mod names {
    /// Window length [s].
    pub const WINDOW_S: &str = "window_s";
    /// Update period [s].
    pub const UPDATE_PERIOD_S: &str = "update_period_s";
    /// Method preset name.
    pub const METHOD: &str = "method";
    /// Artefact correction on/off.
    pub const ARTEFACT_CORRECTION: &str = "artefact_correction";
}

/// What the analysis runs with. Defaults: a 300 s window (the Task Force short-term length),
/// an update every 5 s, NeuroKit2's method, no artefact correction (NeuroKit2's `hrv()`
/// default: it analyses the peaks it is given).
#[derive(Debug, Clone, PartialEq)]
pub struct HrvSettings {
    /// Sliding window length, in the source's time [s].
    pub window_s: f64,
    /// Time between two periodic updates, in the source's time (beat onsets) [s]; an update
    /// is due at the first beat at or after the previous update + this period.
    pub update_period_s: f64,
    /// Method preset: `neurokit2` or `task_force`.
    pub method: String,
    /// Run Lipponen & Tarvainen (2019) artefact correction on the window before analysis.
    pub artefact_correction: bool,
}

impl Default for HrvSettings {
    fn default() -> Self {
        HrvSettings {
            window_s: 300.0,
            update_period_s: 5.0,
            method: "neurokit2".into(),
            artefact_correction: false,
        }
    }
}

/// Why a setting was refused. Nothing changed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingError {
    /// Not one of the node's parameters.
    #[error("unknown parameter `{name}` (the hrv node has: window_s, update_period_s, method, artefact_correction)")]
    Unknown {
        /// The name given.
        name: String,
    },
    /// A value of the wrong type.
    #[error("{name} must be {expected}, got {got}")]
    WrongType {
        /// Parameter.
        name: &'static str,
        /// What it takes.
        expected: &'static str,
        /// What was given.
        got: String,
    },
    /// A number outside the parameter's range (or not finite).
    #[error("{name} = {value} is outside {min} ..= {max}")]
    OutOfRange {
        /// Parameter.
        name: &'static str,
        /// Value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A method name that is not a preset.
    #[error("method `{value}` is not known (expected neurokit2 or task_force)")]
    UnknownMethod {
        /// The name given.
        value: String,
    },
}

/// A checked change of one setting.
#[derive(Debug, Clone, PartialEq)]
pub enum SettingChange {
    /// New window length [s].
    WindowS(f64),
    /// New update period [s].
    UpdatePeriodS(f64),
    /// New method preset.
    Method(String),
    /// Artefact correction on or off.
    ArtefactCorrection(bool),
}

/// As a log line shows it: the parameter name and its new value.
impl std::fmt::Display for SettingChange {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SettingChange::WindowS(v) => write!(f, "window_s = {v} s"),
            SettingChange::UpdatePeriodS(v) => write!(f, "update_period_s = {v} s"),
            SettingChange::Method(m) => write!(f, "method = {m}"),
            SettingChange::ArtefactCorrection(on) => write!(f, "artefact_correction = {on}"),
        }
    }
}

/// One ROS parameter of the node: its documentation and range, from the constants the check uses.
#[derive(Debug, Clone, Copy)]
pub struct HrvParameter {
    /// Name ([`names`]).
    pub name: &'static str,
    /// What it is, with its unit.
    pub description: &'static str,
    /// Constraints a range cannot express.
    pub additional_constraints: &'static str,
    /// (min, max) of a double.
    pub range: Option<(f64, f64)>,
}

/// Every parameter of the node.
pub const PARAMETERS: [HrvParameter; 4] = [
    HrvParameter {
        name: names::WINDOW_S,
        description: "Sliding window length, in the source's time [s] (300: Task Force short-term; 60: ultra-short)",
        additional_constraints: "a change keeps the beats already held (the window shrinks or grows to the new length)",
        range: Some(WINDOW_RANGE_S),
    },
    HrvParameter {
        name: names::UPDATE_PERIOD_S,
        description: "Time between periodic hrv messages, in the source's time (beat onsets) [s]",
        additional_constraints: "",
        range: Some(UPDATE_PERIOD_RANGE_S),
    },
    HrvParameter {
        name: names::METHOD,
        description: "Method preset: neurokit2 (NeuroKit2 0.3.0's defaults) or task_force",
        additional_constraints: "one of: neurokit2, task_force",
        range: None,
    },
    HrvParameter {
        name: names::ARTEFACT_CORRECTION,
        description: "Correct ectopic, missed and extra beats (Lipponen & Tarvainen 2019) before analysis",
        additional_constraints: "",
        range: None,
    },
];

impl HrvParameter {
    /// The ROS 2 descriptor (`ros2 param describe`).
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
                    step: 0.0,
                },
                None => NumericRange::NotSpecified,
            },
        }
    }
}

fn number(name: &'static str, value: &ParameterValue) -> Result<f64, SettingError> {
    match value {
        ParameterValue::Double(v) => Ok(*v),
        // `ros2 param set /hrv window_s 60` sends an integer.
        ParameterValue::Integer(v) => Ok(*v as f64),
        other => Err(SettingError::WrongType {
            name,
            expected: "a number",
            got: format!("{other:?}"),
        }),
    }
}

fn in_range(name: &'static str, value: f64, (min, max): (f64, f64)) -> Result<f64, SettingError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(value)
    } else {
        Err(SettingError::OutOfRange {
            name,
            value,
            min,
            max,
        })
    }
}

/// Checks a value for parameter `name` (no side effects).
pub fn check(name: &str, value: &ParameterValue) -> Result<SettingChange, SettingError> {
    match name {
        names::WINDOW_S => Ok(SettingChange::WindowS(in_range(
            names::WINDOW_S,
            number(names::WINDOW_S, value)?,
            WINDOW_RANGE_S,
        )?)),
        names::UPDATE_PERIOD_S => Ok(SettingChange::UpdatePeriodS(in_range(
            names::UPDATE_PERIOD_S,
            number(names::UPDATE_PERIOD_S, value)?,
            UPDATE_PERIOD_RANGE_S,
        )?)),
        names::METHOD => match value {
            ParameterValue::String(text) if METHODS.contains(&text.as_str()) => {
                Ok(SettingChange::Method(text.clone()))
            }
            ParameterValue::String(text) => Err(SettingError::UnknownMethod {
                value: text.clone(),
            }),
            other => Err(SettingError::WrongType {
                name: names::METHOD,
                expected: "a string",
                got: format!("{other:?}"),
            }),
        },
        names::ARTEFACT_CORRECTION => match value {
            ParameterValue::Boolean(on) => Ok(SettingChange::ArtefactCorrection(*on)),
            other => Err(SettingError::WrongType {
                name: names::ARTEFACT_CORRECTION,
                expected: "a bool",
                got: format!("{other:?}"),
            }),
        },
        other => Err(SettingError::Unknown {
            name: other.to_string(),
        }),
    }
}

impl HrvSettings {
    /// Applies a checked change.
    pub fn apply(&mut self, change: &SettingChange) {
        match change {
            SettingChange::WindowS(v) => self.window_s = *v,
            SettingChange::UpdatePeriodS(v) => self.update_period_s = *v,
            SettingChange::Method(name) => self.method = name.clone(),
            SettingChange::ArtefactCorrection(on) => self.artefact_correction = *on,
        }
    }

    /// The parameters to declare, with their current values.
    pub fn declarations(&self) -> Vec<(&'static str, ParameterValue)> {
        vec![
            (names::WINDOW_S, ParameterValue::Double(self.window_s)),
            (
                names::UPDATE_PERIOD_S,
                ParameterValue::Double(self.update_period_s),
            ),
            (names::METHOD, ParameterValue::String(self.method.clone())),
            (
                names::ARTEFACT_CORRECTION,
                ParameterValue::Boolean(self.artefact_correction),
            ),
        ]
    }

    /// Checks every value (for settings built from a file).
    pub fn validate(&self) -> Result<(), SettingError> {
        for (name, value) in self.declarations() {
            check(name, &value)?;
        }
        Ok(())
    }
}

/// A YAML value as the parameter value it stands for (`-p window_s:=60`, a params file or
/// `config/hrv.yaml`), so that one check serves them all.
pub fn from_yaml(value: &serde_yaml::Value) -> ParameterValue {
    use serde_yaml::Value;
    match value {
        Value::Bool(b) => ParameterValue::Boolean(*b),
        Value::Number(n) => match n.as_i64() {
            Some(i) => ParameterValue::Integer(i),
            None => ParameterValue::Double(n.as_f64().unwrap_or(f64::NAN)),
        },
        Value::String(s) => ParameterValue::String(s.clone()),
        _ => ParameterValue::NotSet,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_declared_parameter_has_one_description_and_its_range_is_the_checks() {
        let settings = HrvSettings::default();
        assert!(settings.validate().is_ok(), "the defaults are valid");
        for (name, value) in settings.declarations() {
            let doc: Vec<_> = PARAMETERS.iter().filter(|p| p.name == name).collect();
            assert_eq!(doc.len(), 1, "{name}");
            assert!(check(name, &value).is_ok());
            if let Some((min, max)) = doc[0].range {
                for (v, ok) in [
                    (min, true),
                    (max, true),
                    (min * 0.99, false),
                    (max * 1.01, false),
                ] {
                    assert_eq!(
                        check(name, &ParameterValue::Double(v)).is_ok(),
                        ok,
                        "{name} = {v}"
                    );
                }
            }
        }
        assert_eq!(PARAMETERS.len(), settings.declarations().len());
    }

    #[test]
    fn bad_values_are_refused_with_the_reason() {
        assert!(matches!(
            check(names::WINDOW_S, &ParameterValue::Double(f64::NAN)),
            Err(SettingError::OutOfRange { .. })
        ));
        assert!(matches!(
            check(names::WINDOW_S, &ParameterValue::String("60".into())),
            Err(SettingError::WrongType { .. })
        ));
        assert_eq!(
            check(names::METHOD, &ParameterValue::String("kubios".into())),
            Err(SettingError::UnknownMethod {
                value: "kubios".into()
            })
        );
        assert!(matches!(
            check("window", &ParameterValue::Double(60.0)),
            Err(SettingError::Unknown { .. })
        ));
        assert_eq!(
            check(names::WINDOW_S, &ParameterValue::Integer(60)),
            Ok(SettingChange::WindowS(60.0)),
            "ros2 param set sends 60 as an integer"
        );
    }

    #[test]
    fn applying_a_change_sets_only_that_setting() {
        let mut settings = HrvSettings::default();
        settings.apply(&SettingChange::WindowS(60.0));
        settings.apply(&SettingChange::Method("task_force".into()));
        assert_eq!(settings.window_s, 60.0);
        assert_eq!(settings.method, "task_force");
        assert_eq!(settings.update_period_s, 5.0);
        assert!(!settings.artefact_correction);
    }
}
