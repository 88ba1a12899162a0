//! ROS 2 parameter assignments at start-up (`-p name:=value`, `--params-file`) as configuration
//! overrides: each parameter's configuration key comes from the node's parameter table
//! ([`crate::ros::parameters::PARAMETERS`]), and its YAML value is handed on as a value, so
//! `-p theta_cna_s:="'3.0'"` (a string) is refused as the config file would refuse it, not read
//! as the number it looks like.
//!
//! This lives in the ROS adapter, beside the parameter table it reads; the configuration does
//! not know that table, and the argument parser ([`crate::config::ros_args`]) only parses.

use crate::config::ros_args::ParameterAssignment;
use crate::config::{LateLayer, Origin, Override};

use super::parameters;

/// What the parameter assignments do to the configuration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParameterOverrides {
    /// The preset to start from, when `preset` was assigned (the last assignment), and the
    /// configuration overrides, each with its origin, in order: the last layer of the config.
    pub layer: LateLayer,
    /// Assignments accepted but without effect (a note for the log).
    pub ignored: Vec<String>,
}

/// Why a parameter assignment was refused. Nothing has started when this is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RosParameterError {
    /// A parameter this node does not have.
    #[error("{origin}: unknown parameter `{name}` (sh_cardio has: {known})")]
    Unknown {
        /// Where it was given.
        origin: String,
        /// Its name.
        name: String,
        /// The parameters that exist.
        known: String,
    },
    /// `preset` given something other than a name.
    #[error("{origin}: preset must be a name (printed, original-cvna, figure-fit), got {value}")]
    PresetNotAName {
        /// Where it was given.
        origin: String,
        /// The value, as YAML.
        value: String,
    },
}

/// Turns parameter assignments into configuration overrides, in order. Unknown names are
/// refused; `use_sim_time` is accepted and ignored (the node is its own clock).
pub fn parameter_overrides(
    assignments: &[ParameterAssignment],
) -> Result<ParameterOverrides, RosParameterError> {
    let mut out = ParameterOverrides::default();
    for a in assignments {
        let Some(parameter) = parameters::find(&a.name) else {
            return Err(RosParameterError::Unknown {
                origin: a.origin.clone(),
                name: a.name.clone(),
                known: parameters::known_names(),
            });
        };
        match parameter.config_key {
            None => out.ignored.push(format!("{} ({})", a.name, a.origin)),
            Some("preset") => match &a.value {
                serde_yaml::Value::String(name) => {
                    out.layer.preset = Some((Origin::RosArgument(a.origin.clone()), name.clone()))
                }
                other => {
                    return Err(RosParameterError::PresetNotAName {
                        origin: a.origin.clone(),
                        value: serde_yaml::to_string(other)
                            .unwrap_or_default()
                            .trim()
                            .to_string(),
                    })
                }
            },
            Some(key) => out.layer.overrides.push(Override {
                origin: Origin::RosArgument(a.origin.clone()),
                key: key.to_string(),
                value: a.value.clone(),
            }),
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ros_args::RosArgs;
    use crate::config::Config;
    use serde_yaml::Value;

    fn args(line: &str) -> Vec<String> {
        line.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn parameters_become_labelled_overrides_and_unknown_names_are_refused() {
        let parsed = RosArgs::parse(&args(
            "-p theta_cna_s:=3.0 -p respiration:=false -p preset:=figure-fit -p use_sim_time:=true",
        ))
        .unwrap();
        let overrides = parameter_overrides(&parsed.assignments("/sh_cardio").unwrap()).unwrap();
        assert_eq!(
            overrides.layer.preset,
            Some((
                Origin::RosArgument("-p preset:=figure-fit".into()),
                "figure-fit".to_string()
            ))
        );
        assert_eq!(
            overrides.layer.overrides,
            vec![
                Override {
                    origin: Origin::RosArgument("-p theta_cna_s:=3.0".into()),
                    key: "model.theta_cna_s".into(),
                    value: Value::from(3.0),
                },
                Override {
                    origin: Origin::RosArgument("-p respiration:=false".into()),
                    key: "model.respiration".into(),
                    value: Value::Bool(false),
                },
            ]
        );
        assert_eq!(overrides.ignored.len(), 1);
        let unknown = RosArgs::parse(&args("-p theta_cNa:=3.0")).unwrap();
        let e = parameter_overrides(&unknown.assignments("/sh_cardio").unwrap()).unwrap_err();
        assert!(
            e.to_string().contains("unknown parameter `theta_cNa`"),
            "{e}"
        );
        assert!(e.to_string().contains("theta_cna_s"), "{e}");
    }

    #[test]
    fn a_parameter_value_stays_the_yaml_value_it_was_given() {
        // A quoted number is a string in YAML, as rcl reads it: refused for a double, where a
        // parse → print → parse round trip would have read it as 3.0.
        let quoted = RosArgs::parse(&args("-p theta_cna_s:='3.0'")).unwrap();
        let overrides = parameter_overrides(&quoted.assignments("/sh_cardio").unwrap()).unwrap();
        assert_eq!(
            overrides.layer.overrides[0].value,
            Value::String("3.0".into())
        );
        let err =
            Config::from_yaml_with_origins("", Origin::BuiltIn, None, &overrides.layer.overrides)
                .unwrap_err()
                .to_string();
        assert!(
            err.starts_with("-p theta_cna_s:='3.0': key `model.theta_cna_s`"),
            "{err}"
        );
        let seed = RosArgs::parse(&args("-p seed:=7 -p time_scale:=2.5")).unwrap();
        let overrides = parameter_overrides(&seed.assignments("/sh_cardio").unwrap()).unwrap();
        let config =
            Config::from_yaml_with_origins("", Origin::BuiltIn, None, &overrides.layer.overrides)
                .unwrap();
        assert_eq!(config.seed, 7);
        assert_eq!(config.node.time_scale, 2.5);
        let bad = RosArgs::parse(&args("-p preset:=[a]")).unwrap();
        assert!(matches!(
            parameter_overrides(&bad.assignments("/sh_cardio").unwrap()),
            Err(RosParameterError::PresetNotAName { .. })
        ));
    }

    #[test]
    fn every_parameter_of_the_table_sets_a_configuration_key_or_is_ignored() {
        let config = Config::load(None, None, &[]).unwrap();
        for parameter in &parameters::PARAMETERS {
            let Some(key) = parameter.config_key else {
                assert!(parameter.access.is_none(), "{}", parameter.name);
                continue;
            };
            if key == "preset" {
                continue;
            }
            // Setting the key to its own value is accepted: the key exists in the config.
            let value = match key.split_once('.') {
                Some((section, name)) => {
                    let tree = serde_yaml::to_value(&config).unwrap();
                    tree[section][name].clone()
                }
                None => serde_yaml::to_value(&config).unwrap()[key].clone(),
            };
            assert_ne!(value, Value::Null, "{key}");
            let set = Override {
                origin: Origin::RosArgument(parameter.name.into()),
                key: key.into(),
                value,
            };
            Config::from_yaml_with_origins("", Origin::BuiltIn, None, &[set])
                .unwrap_or_else(|e| panic!("{}: {e}", parameter.name));
        }
    }

    #[test]
    fn params_files_of_other_nodes_do_not_matter() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("params.yaml");
        std::fs::write(
            &path,
            "/**:\n  ros__parameters:\n    theta_cna_s: 2.5\n    use_sim_time: false\n\
             /other_node:\n  ros__parameters:\n    anything: 1\n\
             /ward/sh_cardio:\n  ros__parameters:\n    xi_cna_s: 0.5\n",
        )
        .unwrap();
        let line = format!("-p theta_cna_s:=3.0 --params-file {}", path.display());
        let parsed = RosArgs::parse(&args(&line)).unwrap();
        // The file's other section is not this node's, so its unknown key does not matter.
        assert!(parameter_overrides(&parsed.assignments("/ward/sh_cardio").unwrap()).is_ok());
    }
}
