//! `config/hrv.yaml`: the HRV node's configuration file (an `hrv:` section with the analysis
//! settings, a `node:` section with its ROS identity and transport), and the overrides the
//! command line puts over it (`--namespace`, `-p`, `--params-file`).
//!
//! Every problem stops loading with the file (or the `-p`), the dotted key and the reason, as
//! the main configuration ([`crate::config`]) does; nothing starts.

use std::collections::BTreeMap;
use std::path::Path;

use serde_yaml::{Mapping, Value};

use crate::config::node::{NetworkRange, ServiceMappingName};
use crate::config::ros_args::{self, RosArgs, RosArgsError};
use crate::config::{yaml_input, ConfigError, Origin};

use super::settings::{self, HrvSettings};

/// The text of `config/hrv.yaml`, as built into the binary (used without `--config`).
pub const DEFAULT_HRV_CONFIG_YAML: &str = include_str!("../../../config/hrv.yaml");

/// Largest subscriber history of `heartbeat` (beats held while the driver catches up).
pub const MAX_HEARTBEAT_DEPTH: usize = 100_000;

/// The node's ROS identity and transport.
#[derive(Debug, Clone, PartialEq)]
pub struct HrvRosConfig {
    /// Node name.
    pub name: String,
    /// Namespace; `heartbeat` and `hrv` are relative to it, so it selects the patient.
    pub namespace: String,
    /// Service request/reply format.
    pub service_mapping: ServiceMappingName,
    /// Where DDS traffic may go.
    pub network: NetworkRange,
    /// DDS domain (`None`: `ROS_DOMAIN_ID` or 0).
    pub domain_id: Option<u16>,
    /// Also log to `/rosout`.
    pub rosout: bool,
    /// Keep-last depth of the reliable `heartbeat` subscription: how many beats may wait
    /// unread (a burst at a high time_scale) before the oldest would be lost.
    pub heartbeat_depth: usize,
    /// Topic and service remapping (`-r from:=to`), by the relative name.
    pub remap: BTreeMap<String, String>,
}

impl Default for HrvRosConfig {
    fn default() -> Self {
        HrvRosConfig {
            name: "hrv".into(),
            namespace: "/".into(),
            service_mapping: ServiceMappingName::Fastdds,
            network: NetworkRange::Localhost,
            domain_id: None,
            rosout: true,
            heartbeat_depth: 10_000,
            remap: BTreeMap::new(),
        }
    }
}

impl HrvRosConfig {
    /// The absolute name of `name` (relative to the namespace, after remapping).
    pub fn resolved_name(&self, name: &str) -> String {
        let rules: Vec<(String, String)> = self
            .remap
            .iter()
            .map(|(from, to)| (from.clone(), to.clone()))
            .collect();
        crate::config::ros_args::remapped(&self.namespace, name, &rules)
    }
}

/// Everything the HRV node needs from its configuration.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct HrvNodeConfig {
    /// The analysis settings (`hrv:`).
    pub settings: HrvSettings,
    /// The ROS side (`node:`).
    pub node: HrvRosConfig,
}

/// Why the ROS arguments could not be applied. Nothing has started.
#[derive(Debug, thiserror::Error)]
pub enum HrvArgsError {
    /// A params file that cannot be read, or a bad rule.
    #[error(transparent)]
    RosArgs(#[from] RosArgsError),
    /// A value refused by the configuration's checks (names the `-p` or the file and key).
    #[error(transparent)]
    Config(#[from] ConfigError),
}

const SECTIONS: [&str; 2] = ["hrv", "node"];
const NODE_KEYS: [&str; 8] = [
    "name",
    "namespace",
    "service_mapping",
    "network",
    "domain_id",
    "rosout",
    "heartbeat_depth",
    "remap",
];

fn bad(origin: &Origin, key: &str, reason: impl Into<String>) -> ConfigError {
    ConfigError::BadValue {
        origin: origin.clone(),
        key: key.to_string(),
        reason: reason.into(),
    }
}

fn unknown(origin: &Origin, key: &str, expected: &[&str]) -> ConfigError {
    ConfigError::UnknownKey {
        origin: origin.clone(),
        key: key.to_string(),
        expected: expected.join(", "),
    }
}

fn text(origin: &Origin, key: &str, value: &Value) -> Result<String, ConfigError> {
    value
        .as_str()
        .map(str::to_string)
        .ok_or_else(|| bad(origin, key, format!("expected a string, got {value:?}")))
}

impl HrvNodeConfig {
    /// Loads `path` (or the built-in `config/hrv.yaml`).
    pub fn load(path: Option<&Path>) -> Result<HrvNodeConfig, ConfigError> {
        let (origin, text) = match path {
            Some(path) => (
                Origin::File(path.to_owned()),
                yaml_input::read_yaml_file(path).map_err(|source| ConfigError::Read {
                    path: path.to_owned(),
                    source,
                })?,
            ),
            None => (
                Origin::File("built-in config/hrv.yaml".into()),
                DEFAULT_HRV_CONFIG_YAML.to_string(),
            ),
        };
        HrvNodeConfig::from_yaml(&text, &origin)
    }

    /// Parses configuration text; `origin` names it in errors.
    pub fn from_yaml(text: &str, origin: &Origin) -> Result<HrvNodeConfig, ConfigError> {
        yaml_input::check_nesting(text, yaml_input::MAX_NESTING).map_err(|e| {
            ConfigError::Syntax {
                origin: origin.clone(),
                reason: e.to_string(),
            }
        })?;
        let tree: Value = serde_yaml::from_str(text).map_err(|e| ConfigError::Syntax {
            origin: origin.clone(),
            reason: e.to_string(),
        })?;
        let mut config = HrvNodeConfig::default();
        let sections = match tree {
            Value::Mapping(m) => m,
            Value::Null => Mapping::new(),
            _ => {
                return Err(bad(
                    origin,
                    "(top level)",
                    "expected the sections hrv, node",
                ))
            }
        };
        for (section, body) in &sections {
            let section = text_key(origin, section)?;
            if !SECTIONS.contains(&section.as_str()) {
                return Err(unknown(origin, &section, &SECTIONS));
            }
            let body = match body {
                Value::Mapping(m) => m.clone(),
                Value::Null => Mapping::new(),
                _ => return Err(bad(origin, &section, "expected a mapping")),
            };
            for (key, value) in &body {
                let key = format!("{section}.{}", text_key(origin, key)?);
                config.set(&key, value, origin)?;
            }
        }
        Ok(config)
    }

    /// Sets one dotted key (`hrv.window_s`, `node.namespace`), checked; `origin` is blamed
    /// when the value is refused, and then nothing changed.
    pub fn set(&mut self, key: &str, value: &Value, origin: &Origin) -> Result<(), ConfigError> {
        match key.split_once('.') {
            Some(("hrv", name)) => {
                let change =
                    settings::check(name, &settings::from_yaml(value)).map_err(|e| match e {
                        settings::SettingError::Unknown { .. } => {
                            unknown(origin, key, &settings::PARAMETERS.map(|p| p.name))
                        }
                        other => bad(origin, key, other.to_string()),
                    })?;
                self.settings.apply(&change);
                Ok(())
            }
            Some(("node", name)) => self.set_node(name, key, value, origin),
            _ => Err(unknown(origin, key, &SECTIONS)),
        }
    }

    /// Puts the ROS arguments over the configuration: `-r __node`/`-r __ns` (after any
    /// `--name`/`--namespace` the caller set), topic and service remaps, the rosout switch, and
    /// the parameter assignments (params files, then `-p`) for this node as `hrv.<name>`, each
    /// checked like the file and blamed on its own origin. `use_sim_time` is accepted and has no
    /// effect (the node runs on the source's time); any other name is refused.
    pub fn apply_ros_args(&mut self, ros: &RosArgs) -> Result<(), HrvArgsError> {
        let original_name = self.node.name.clone();
        let (name, namespace) = ros.node_identity(&self.node.name, &self.node.namespace);
        let origin = Origin::RosArgument("-r".into());
        self.set("node.name", &Value::from(name), &origin)?;
        self.set("node.namespace", &Value::from(namespace), &origin)?;
        for (from, to) in ros.name_remaps(&original_name) {
            self.node.remap.insert(from, to);
        }
        if let Some(rosout) = ros.rosout {
            self.node.rosout = rosout;
        }
        let fully_qualified = ros_args::resolve(&self.node.namespace, &self.node.name);
        for assignment in ros.assignments(&fully_qualified)? {
            if assignment.name == "use_sim_time" {
                log::info!(
                    "ROS parameter use_sim_time ({}) accepted and ignored: the hrv node runs on \
                     the source's time",
                    assignment.origin
                );
                continue;
            }
            let key = format!("hrv.{}", assignment.name);
            self.set(
                &key,
                &assignment.value,
                &Origin::RosArgument(assignment.origin.clone()),
            )?;
        }
        Ok(())
    }

    fn set_node(
        &mut self,
        name: &str,
        key: &str,
        value: &Value,
        origin: &Origin,
    ) -> Result<(), ConfigError> {
        let node = &mut self.node;
        match name {
            "name" => {
                let name = text(origin, key, value)?;
                ros2_client::NodeName::new("/", &name)
                    .map_err(|e| bad(origin, key, format!("invalid node name: {e:?}")))?;
                node.name = name;
            }
            "namespace" => {
                let ns = text(origin, key, value)?;
                let ns = if ns.starts_with('/') {
                    ns
                } else {
                    format!("/{ns}")
                };
                ros2_client::NodeName::new(&ns, "n")
                    .map_err(|e| bad(origin, key, format!("invalid namespace: {e:?}")))?;
                node.namespace = ns;
            }
            "service_mapping" => {
                node.service_mapping = serde_yaml::from_value(value.clone())
                    .map_err(|_| bad(origin, key, "expected fastdds or cyclonedds"))?
            }
            "network" => {
                node.network = serde_yaml::from_value(value.clone())
                    .map_err(|_| bad(origin, key, "expected localhost or subnet"))?
            }
            "domain_id" => {
                node.domain_id = match value {
                    Value::Null => None,
                    v => match v.as_u64() {
                        Some(d) if d <= 232 => Some(d as u16),
                        _ => return Err(bad(origin, key, "expected ~ or a domain id 0 ..= 232")),
                    },
                }
            }
            "rosout" => {
                node.rosout = value
                    .as_bool()
                    .ok_or_else(|| bad(origin, key, "expected true or false"))?
            }
            "heartbeat_depth" => {
                node.heartbeat_depth = match value.as_u64() {
                    Some(d) if (1..=MAX_HEARTBEAT_DEPTH as u64).contains(&d) => d as usize,
                    _ => {
                        return Err(bad(
                            origin,
                            key,
                            format!("expected a depth 1 ..= {MAX_HEARTBEAT_DEPTH}"),
                        ))
                    }
                }
            }
            "remap" => {
                let Value::Mapping(rules) = value else {
                    return Err(bad(origin, key, "expected a mapping from: to"));
                };
                for (from, to) in rules {
                    let (from, to) = (text_key(origin, from)?, text(origin, key, to)?);
                    for n in [&from, &to] {
                        crate::config::ros_args::check_name(n).map_err(|r| bad(origin, key, r))?;
                    }
                    node.remap.insert(from, to);
                }
            }
            _ => return Err(unknown(origin, key, &NODE_KEYS)),
        }
        Ok(())
    }
}

fn text_key(origin: &Origin, key: &Value) -> Result<String, ConfigError> {
    key.as_str()
        .map(str::to_string)
        .ok_or_else(|| bad(origin, &format!("{key:?}"), "a key must be a string"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> Origin {
        Origin::File("hrv.yaml".into())
    }

    #[test]
    fn the_built_in_file_holds_the_defaults() {
        let config = HrvNodeConfig::load(None).unwrap();
        assert_eq!(config, HrvNodeConfig::default());
    }

    #[test]
    fn a_file_sets_the_analysis_and_the_node() {
        let config = HrvNodeConfig::from_yaml(
            "hrv:\n  window_s: 60\n  method: task_force\nnode:\n  namespace: patient_a\n  domain_id: 7\n",
            &file(),
        )
        .unwrap();
        assert_eq!(config.settings.window_s, 60.0);
        assert_eq!(config.settings.method, "task_force");
        assert_eq!(config.node.namespace, "/patient_a");
        assert_eq!(config.node.domain_id, Some(7));
        assert_eq!(
            config.node.resolved_name("heartbeat"),
            "/patient_a/heartbeat"
        );
    }

    #[test]
    fn errors_name_the_file_the_key_and_the_reason() {
        let cases = [
            ("hrv:\n  window_s: 5\n", "hrv.window_s", "outside"),
            ("hrv:\n  window: 60\n", "hrv.window", "unknown key"),
            ("hrv:\n  method: kubios\n", "hrv.method", "kubios"),
            (
                "node:\n  heartbeat_depth: 0\n",
                "node.heartbeat_depth",
                "depth",
            ),
            ("patient: 1\n", "patient", "unknown key"),
            (
                "hrv:\n  artefact_correction: maybe\n",
                "hrv.artefact_correction",
                "bool",
            ),
        ];
        for (text, key, reason) in cases {
            let message = HrvNodeConfig::from_yaml(text, &file())
                .unwrap_err()
                .to_string();
            assert!(message.starts_with("hrv.yaml: key `"), "{message}");
            assert!(message.contains(&format!("`{key}`")), "{message}");
            assert!(message.contains(reason), "{message}");
        }
        let syntax = HrvNodeConfig::from_yaml("hrv: [", &file()).unwrap_err();
        assert!(matches!(syntax, ConfigError::Syntax { .. }));
    }

    fn ros(tokens: &[&str]) -> RosArgs {
        RosArgs::parse(&tokens.iter().map(|t| t.to_string()).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn ros_arguments_select_the_patient_and_set_parameters() {
        let mut config = HrvNodeConfig::default();
        config
            .apply_ros_args(&ros(&[
                "-r",
                "__ns:=/patient_b",
                "-r",
                "heartbeat:=/patient_a/heartbeat",
                "-p",
                "window_s:=60",
                "-p",
                "use_sim_time:=true",
            ]))
            .unwrap();
        assert_eq!(config.node.namespace, "/patient_b");
        assert_eq!(
            config.node.resolved_name("heartbeat"),
            "/patient_a/heartbeat"
        );
        assert_eq!(config.node.resolved_name("hrv"), "/patient_b/hrv");
        assert_eq!(config.settings.window_s, 60.0);
    }

    #[test]
    fn a_bad_or_unknown_ros_parameter_is_refused_by_its_origin() {
        for (rule, needle) in [
            (
                "update_period_s:=0",
                "-p update_period_s:=0: key `hrv.update_period_s`",
            ),
            (
                "theta_cna_s:=2",
                "-p theta_cna_s:=2: key `hrv.theta_cna_s`: unknown key",
            ),
        ] {
            let mut config = HrvNodeConfig::default();
            let err = config.apply_ros_args(&ros(&["-p", rule])).unwrap_err();
            assert!(err.to_string().starts_with(needle), "{err}");
        }
    }

    #[test]
    fn a_refused_value_changes_nothing() {
        let mut config = HrvNodeConfig::default();
        let origin = Origin::RosArgument("-p window_s:=1".into());
        let err = config
            .set("hrv.window_s", &Value::from(1.0), &origin)
            .unwrap_err();
        assert!(err
            .to_string()
            .starts_with("-p window_s:=1: key `hrv.window_s`"));
        assert_eq!(config, HrvNodeConfig::default());
    }
}
