//! The cohort file (`config/ward.yaml`): how many patients, their namespaces, the cohort seed,
//! each model parameter as a fixed value or a distribution, and per-patient overrides by index.
//!
//! ```yaml
//! patients: 20                 # default size (--patients overrides)
//! namespace_prefix: patient_   # patient 7 is /patient_007
//! seed: 1                      # cohort seed: patient seeds and draws derive from it
//! parameters:                  # model parameters by their config name
//!   theta_cna_s: {uniform: [1.4, 2.0]}
//!   k_vna: {normal: {mean: 1.2, sd: 0.15}}
//!   tau_v0_s: {log_normal: {median: 0.8, sigma: 0.1}}
//!   respiration: true          # a plain value: the same for everyone
//! overrides:                   # by patient index, over the draws
//!   3: {theta_cna_s: 3.0, xi_cna_s: 1.0, xi_vna_s: 1.0}
//! ```

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use serde_yaml::{Mapping, Value};

use crate::config::yaml_input;
use crate::model::Params;

use super::distribution::{Distribution, DistributionError};

/// Default namespace prefix: patient 7 is `/patient_007`.
pub const DEFAULT_PREFIX: &str = "patient_";

/// How one parameter is given in the file.
#[derive(Debug, Clone, PartialEq)]
pub enum Spread {
    /// A number, or a distribution of numbers, within the parameter's valid range.
    Numeric(Distribution),
    /// A value that is not a number (`respiration: true`, `noise_mode: per-step`): the same for
    /// every patient, checked by the configuration like any override.
    Value(Value),
}

/// A cohort file, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct CohortFile {
    /// Where it was read from (for messages and metadata).
    pub path: PathBuf,
    /// Its text (recorded in the recordings' metadata so a run can be reproduced).
    pub text: String,
    /// The cohort size the file gives, if it gives one.
    pub patients: Option<u32>,
    /// Namespace of patient `i`: `/<prefix><i, 3 digits>`.
    pub namespace_prefix: String,
    /// The cohort seed.
    pub seed: u64,
    /// Each named model parameter's spread, by config name (without `model.`).
    pub parameters: BTreeMap<String, Spread>,
    /// Values for single patients, over the spreads: index → name → value.
    pub overrides: BTreeMap<u32, BTreeMap<String, Value>>,
}

/// Why a cohort file cannot be used. Every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum CohortFileError {
    /// The file could not be read, is not YAML, or is nested too deep.
    #[error("{path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The reader's error.
        #[source]
        source: yaml_input::YamlInputError,
    },
    /// Not YAML.
    #[error("{path}: not YAML: {source}")]
    Yaml {
        /// The file.
        path: PathBuf,
        /// The parser's error.
        #[source]
        source: serde_yaml::Error,
    },
    /// A key or value has the wrong shape.
    #[error("{path}: key `{key}`: {reason}")]
    Shape {
        /// The file.
        path: PathBuf,
        /// The dotted key.
        key: String,
        /// What is wrong.
        reason: String,
    },
    /// A distribution does not fit its parameter's range.
    #[error("{path}: {source}")]
    Distribution {
        /// The file.
        path: PathBuf,
        /// Which parameter and why.
        #[source]
        source: DistributionError,
    },
}

/// The valid range of model parameter `name` (a config name), `None` for a parameter that is
/// not a number.
pub fn numeric_range(name: &str) -> Option<(f64, f64)> {
    Params::numeric_range(name)
}

fn shape(path: &Path, key: impl Into<String>, reason: impl Into<String>) -> CohortFileError {
    CohortFileError::Shape {
        path: path.to_path_buf(),
        key: key.into(),
        reason: reason.into(),
    }
}

fn number(value: &Value) -> Option<f64> {
    value.as_f64()
}

/// The two numbers of `[a, b]`.
fn pair(value: &Value) -> Option<(f64, f64)> {
    match value.as_sequence().map(Vec::as_slice) {
        Some([a, b]) => Some((number(a)?, number(b)?)),
        _ => None,
    }
}

/// `{a: x, b: y}` with exactly keys `a` and `b`, both numbers.
fn named_pair(value: &Value, a: &str, b: &str) -> Option<(f64, f64)> {
    let map = value.as_mapping()?;
    if map.len() != 2 {
        return None;
    }
    Some((number(map.get(a)?)?, number(map.get(b)?)?))
}

/// One entry of `parameters:`.
fn parse_spread(path: &Path, name: &str, value: &Value) -> Result<Spread, CohortFileError> {
    let key = format!("parameters.{name}");
    let range = numeric_range(name);
    let distribution = match value {
        Value::Mapping(map) if map.len() == 1 => {
            let (kind, args) = map.iter().next().expect("one entry");
            let kind = kind.as_str().unwrap_or_default();
            let parsed = match kind {
                "uniform" => pair(args).map(|(low, high)| Distribution::Uniform { low, high }),
                "normal" => named_pair(args, "mean", "sd")
                    .map(|(mean, sd)| Distribution::Normal { mean, sd }),
                "log_normal" => named_pair(args, "median", "sigma")
                    .map(|(median, sigma)| Distribution::LogNormal { median, sigma }),
                _ => {
                    return Err(shape(
                        path,
                        &key,
                        format!(
                            "unknown distribution `{kind}`: expected uniform, normal or log_normal"
                        ),
                    ))
                }
            };
            parsed.ok_or_else(|| {
                shape(
                    path,
                    &key,
                    format!(
                        "`{kind}` takes {}",
                        match kind {
                            "uniform" => "[low, high]",
                            "normal" => "{mean: M, sd: S}",
                            _ => "{median: M, sigma: S}",
                        }
                    ),
                )
            })?
        }
        Value::Number(_) => Distribution::Fixed(number(value).expect("a number")),
        Value::Mapping(_) | Value::Sequence(_) => {
            return Err(shape(path, &key, "expected a value or one distribution"))
        }
        other => return Ok(Spread::Value(other.clone())),
    };
    let Some(range) = range else {
        return Err(shape(
            path,
            &key,
            "not a numeric model parameter: only a plain value can be given",
        ));
    };
    distribution
        .check(name, range)
        .map_err(|source| CohortFileError::Distribution {
            path: path.to_path_buf(),
            source,
        })?;
    Ok(Spread::Numeric(distribution))
}

/// A model parameter's name as the file gives it (`model.` prefix optional).
fn parameter_name(key: &Value) -> Option<String> {
    let name = key.as_str()?;
    Some(name.strip_prefix("model.").unwrap_or(name).to_string())
}

fn parse_parameters(
    path: &Path,
    value: &Value,
) -> Result<BTreeMap<String, Spread>, CohortFileError> {
    let Some(map) = value.as_mapping() else {
        return Err(shape(
            path,
            "parameters",
            "expected a mapping of parameter names",
        ));
    };
    let mut out = BTreeMap::new();
    for (key, value) in map {
        let name =
            parameter_name(key).ok_or_else(|| shape(path, "parameters", "a key is not a name"))?;
        if !Params::is_parameter(&name) {
            return Err(shape(
                path,
                format!("parameters.{name}"),
                "unknown model parameter",
            ));
        }
        out.insert(name.clone(), parse_spread(path, &name, value)?);
    }
    Ok(out)
}

fn parse_overrides(
    path: &Path,
    value: &Value,
) -> Result<BTreeMap<u32, BTreeMap<String, Value>>, CohortFileError> {
    let Some(map) = value.as_mapping() else {
        return Err(shape(
            path,
            "overrides",
            "expected a mapping of patient indices",
        ));
    };
    let mut out = BTreeMap::new();
    for (key, values) in map {
        let index = key
            .as_u64()
            .or_else(|| key.as_str().and_then(|s| s.parse().ok()))
            .and_then(|i| u32::try_from(i).ok())
            .ok_or_else(|| shape(path, "overrides", format!("{key:?} is not a patient index")))?;
        let Some(values) = values.as_mapping() else {
            return Err(shape(
                path,
                format!("overrides.{index}"),
                "expected parameter: value",
            ));
        };
        let mut patient = BTreeMap::new();
        for (name, value) in values {
            let name = parameter_name(name)
                .ok_or_else(|| shape(path, format!("overrides.{index}"), "a key is not a name"))?;
            if !Params::is_parameter(&name) {
                return Err(shape(
                    path,
                    format!("overrides.{index}.{name}"),
                    "unknown model parameter",
                ));
            }
            patient.insert(name, value.clone());
        }
        out.insert(index, patient);
    }
    Ok(out)
}

impl CohortFile {
    /// Reads and checks `path`.
    pub fn read(path: &Path) -> Result<CohortFile, CohortFileError> {
        let text = yaml_input::read_yaml_file(path).map_err(|source| CohortFileError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        CohortFile::parse(path, &text)
    }

    /// Parses `text` as read from `path`.
    pub fn parse(path: &Path, text: &str) -> Result<CohortFile, CohortFileError> {
        yaml_input::check_nesting(text, yaml_input::MAX_NESTING).map_err(|source| {
            CohortFileError::Read {
                path: path.to_path_buf(),
                source,
            }
        })?;
        let value: Value = serde_yaml::from_str(text).map_err(|source| CohortFileError::Yaml {
            path: path.to_path_buf(),
            source,
        })?;
        let empty = Mapping::new();
        let map = match &value {
            Value::Null => &empty,
            Value::Mapping(map) => map,
            _ => return Err(shape(path, "(top level)", "expected a mapping")),
        };
        let mut file = CohortFile {
            path: path.to_path_buf(),
            text: text.to_string(),
            patients: None,
            namespace_prefix: DEFAULT_PREFIX.into(),
            seed: 1,
            parameters: BTreeMap::new(),
            overrides: BTreeMap::new(),
        };
        for (key, value) in map {
            match key.as_str().unwrap_or_default() {
                "patients" => {
                    let n = value.as_u64().and_then(|n| u32::try_from(n).ok());
                    file.patients =
                        Some(n.ok_or_else(|| shape(path, "patients", "expected a whole number"))?);
                }
                "namespace_prefix" => {
                    file.namespace_prefix = value
                        .as_str()
                        .ok_or_else(|| shape(path, "namespace_prefix", "expected a string"))?
                        .to_string();
                }
                "seed" => {
                    file.seed = value
                        .as_u64()
                        .ok_or_else(|| shape(path, "seed", "expected a whole number ≥ 0"))?;
                }
                "parameters" => file.parameters = parse_parameters(path, value)?,
                "overrides" => file.overrides = parse_overrides(path, value)?,
                other => return Err(shape(
                    path,
                    other,
                    "unknown key; expected patients, namespace_prefix, seed, parameters, overrides",
                )),
            }
        }
        Ok(file)
    }
}
