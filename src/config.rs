//! The configuration file (`config/default.yaml` and files like it) and `--set key=value`
//! overrides: one [`Config`] for the batch commands and the node alike.
//!
//! Layering, last wins: the preset's parameters (`--preset`, else the file's `preset:`, else
//! `printed`), then the file's keys, then each `--set`. In the file's `model:` section a key
//! set to `~` (null) keeps the preset's value: `config/default.yaml` lists every parameter but
//! leaves the two that the presets change (`c_hat_vna`, `k_vna`) to the preset, so
//! `--preset figure-fit` still means what it says.
//!
//! Every problem stops loading with the file (or `--set`), the dotted key and the reason:
//! unknown keys, wrong types, values out of range (the model's own validation, then the node's
//! and the recorder's).
//!
//! Without `--config`, the copy of `config/default.yaml` built into the binary is used, so the
//! file in the repository and the defaults of a bare `sh_cardio node` cannot drift apart.

use std::fmt;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use serde_yaml::{Mapping, Value};

pub mod metadata;
pub mod node;
pub mod overlay;
pub mod ros_args;
pub mod yaml_input;

pub use metadata::run_metadata;
use overlay::{describe, nest, parse_set, Overlays};

use crate::model::{ParamError, Params, Preset};
use crate::record::RecordConfig;
use node::NodeConfig;

/// The text of `config/default.yaml`, as built into the binary.
pub const DEFAULT_CONFIG_YAML: &str = include_str!("../config/default.yaml");

/// Where a configuration value came from, for error messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Origin {
    /// A file given with `--config`.
    File(PathBuf),
    /// The built-in copy of `config/default.yaml`.
    BuiltIn,
    /// A `--set key=value` argument.
    Set(String),
    /// A command-line flag such as `--preset`.
    Flag(&'static str),
    /// A ROS 2 argument: `-p name:=value`, or a parameter in a `--params-file` (described).
    RosArgument(String),
    /// A cohort patient's value: drawn from, or given by, a cohort file (described: the file,
    /// the patient, the spread).
    Cohort(String),
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Origin::File(path) => write!(f, "{}", path.display()),
            Origin::BuiltIn => f.write_str("built-in config/default.yaml"),
            Origin::Set(arg) => write!(f, "--set {arg}"),
            Origin::Flag(flag) => write!(f, "--{flag}"),
            Origin::RosArgument(what) => f.write_str(what),
            Origin::Cohort(what) => f.write_str(what),
        }
    }
}

/// One override of a configuration value: a dotted key (`node.time_scale`; a bare model
/// parameter name means `model.<name>`), its value as YAML, and where it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Where it was given, for errors.
    pub origin: Origin,
    /// The dotted key.
    pub key: String,
    /// The value (null keeps the value below it).
    pub value: Value,
}

impl Override {
    /// A `--set key=value` argument. The value is YAML; text that is not YAML is a string, and
    /// `key=` the empty string.
    pub fn from_set(arg: &str) -> Result<Override, ConfigError> {
        let (key, value) = parse_set(arg)?;
        Ok(Override {
            origin: Origin::Set(arg.into()),
            key: key.into(),
            value,
        })
    }
}

/// `--set` arguments as labelled overrides (see [`Config::load_with_origins`]).
pub fn labelled_sets(sets: &[String]) -> Result<Vec<Override>, ConfigError> {
    sets.iter().map(|arg| Override::from_set(arg)).collect()
}

/// Why a configuration could not be loaded. Nothing has started when this is returned.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The file could not be read, or was refused before parsing (too large, not text,
    /// nested too deep: see [`yaml_input`]). The Display names the file; the reason is the
    /// source, which `{:#}` prints after it, once.
    #[error("{path}")]
    Read {
        path: PathBuf,
        #[source]
        source: yaml_input::YamlInputError,
    },
    /// Not valid YAML (the reason carries line and column).
    #[error("{origin}: not valid YAML: {reason}")]
    Syntax { origin: Origin, reason: String },
    /// A key this program does not know (a typo, or a parameter of another version).
    #[error("{origin}: key `{key}`: unknown key; expected one of: {expected}")]
    UnknownKey {
        origin: Origin,
        key: String,
        expected: String,
    },
    /// A value of the wrong type or form.
    #[error("{origin}: key `{key}`: {reason}")]
    BadValue {
        origin: Origin,
        key: String,
        reason: String,
    },
    /// A `--set` argument that is not `key=value`.
    #[error("--set {arg}: expected key=value, e.g. model.theta_cna_s=3.0")]
    BadSet { arg: String },
}

/// Everything a run needs: which preset, the seed, the model parameters, and the node's and
/// recorder's sections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The preset the parameters started from (recorded with results so they can be rerun).
    pub preset: Preset,
    /// Seed of the delay-noise generator (PCG64): same seed and parameters, same output.
    pub seed: u64,
    /// The model parameters, after every override.
    pub model: Params,
    /// The ROS 2 node.
    pub node: NodeConfig,
    /// The MCAP recorder.
    pub record: RecordConfig,
}

/// The keys a `--set` may name without the `model.` prefix are the model's own.
const SECTIONS: [&str; 5] = ["preset", "seed", "model", "node", "record"];

/// Mappings whose keys are the user's, not the schema's.
const FREE_FORM: [&str; 1] = ["node.remap"];

impl Config {
    /// Loads `path` (or the built-in default), applies `preset` if given and every `--set`
    /// in order, and validates the result.
    pub fn load(
        path: Option<&Path>,
        preset: Option<&str>,
        sets: &[String],
    ) -> Result<Config, ConfigError> {
        Config::load_with_origins(path, preset, &labelled_sets(sets)?)
    }

    /// As [`Config::load`], with overrides that each say where they came from (so that an
    /// error blames `-p theta_cna_s:=...` rather than a `--set` the user never typed).
    pub fn load_with_origins(
        path: Option<&Path>,
        preset: Option<&str>,
        overrides: &[Override],
    ) -> Result<Config, ConfigError> {
        let (origin, text) = Config::read(path)?;
        Config::from_yaml_with_origins(&text, origin, preset, overrides)
    }

    fn read(path: Option<&Path>) -> Result<(Origin, String), ConfigError> {
        Ok(match path {
            Some(path) => {
                let text =
                    yaml_input::read_yaml_file(path).map_err(|source| ConfigError::Read {
                        path: path.to_owned(),
                        source,
                    })?;
                (Origin::File(path.to_owned()), text)
            }
            None => (Origin::BuiltIn, DEFAULT_CONFIG_YAML.to_owned()),
        })
    }

    /// As [`Config::load`], from YAML text; `origin` names it in errors.
    pub fn from_yaml(
        text: &str,
        origin: Origin,
        preset: Option<&str>,
        sets: &[String],
    ) -> Result<Config, ConfigError> {
        Config::from_yaml_with_origins(text, origin, preset, &labelled_sets(sets)?)
    }

    /// As [`Config::from_yaml`], with labelled overrides (see [`Config::load_with_origins`]).
    pub fn from_yaml_with_origins(
        text: &str,
        origin: Origin,
        preset: Option<&str>,
        overrides: &[Override],
    ) -> Result<Config, ConfigError> {
        Config::from_yaml_in_layers(text, origin, preset, overrides, |_| {
            Ok::<_, ConfigError>(LateLayer::default())
        })
    }

    /// As [`Config::load_with_origins`], with a last layer that depends on the layers below it:
    /// `late` sees the node's name and namespace they give and returns a preset and overrides
    /// to apply over everything (the ROS parameters, whose params-file sections are chosen by
    /// the node's name). The file is read and the result validated once.
    pub fn load_in_layers<E: From<ConfigError>>(
        path: Option<&Path>,
        preset: Option<&str>,
        overrides: &[Override],
        late: impl FnOnce(&NodeIdentity) -> Result<LateLayer, E>,
    ) -> Result<Config, E> {
        let (origin, text) = Config::read(path)?;
        Config::from_yaml_in_layers(&text, origin, preset, overrides, late)
    }

    /// As [`Config::load_in_layers`], from YAML text; `origin` names it in errors.
    pub fn from_yaml_in_layers<E: From<ConfigError>>(
        text: &str,
        origin: Origin,
        preset: Option<&str>,
        overrides: &[Override],
        late: impl FnOnce(&NodeIdentity) -> Result<LateLayer, E>,
    ) -> Result<Config, E> {
        let file = parse_file(text, &origin)?;
        // 1. the preset: flag, else file, else printed
        let preset = match preset {
            Some(name) => parse_preset(name, &Origin::Flag("preset"))?,
            None => file_preset(&file, &origin)?,
        };
        // 2. the base tree for that preset, with the file and every override merged over it
        let mut overlays = Overlays::new(&FREE_FORM);
        let mut tree = layered_tree(preset, &file, &origin, overrides, &mut overlays)?;
        let identity = NodeIdentity::of(&tree);
        let late = late(&identity)?;
        if let Some((late_origin, name)) = &late.preset {
            let late_preset = parse_preset(name, late_origin)?;
            if late_preset != preset {
                // Another base: the same layers over it (in memory; nothing is read again).
                overlays = Overlays::new(&FREE_FORM);
                tree = layered_tree(late_preset, &file, &origin, overrides, &mut overlays)?;
            }
        }
        for o in &late.overrides {
            merge_override(&mut tree, o, &mut overlays)?;
        }
        // 3. typed, then validated
        Ok(finish(tree, &origin, &overlays)?)
    }

    fn validate(&self, origin: &Origin, blame: &dyn Fn(&str) -> Origin) -> Result<(), ConfigError> {
        self.model.validate().map_err(|e| {
            let err = param_error(e, origin.clone());
            match err {
                ConfigError::BadValue { key, reason, .. } => ConfigError::BadValue {
                    origin: blame(&key),
                    key,
                    reason,
                },
                other => other,
            }
        })?;
        self.node.validate().map_err(|e| {
            let key = format!("node.{}", e.field());
            ConfigError::BadValue {
                origin: blame(&key),
                key,
                reason: e.to_string(),
            }
        })?;
        self.record.check().map_err(|e| {
            let key = match &e {
                crate::record::RecordError::InvalidConfig { field, .. } => field.to_string(),
                _ => "record".into(),
            };
            ConfigError::BadValue {
                origin: blame(&key),
                key,
                reason: e.to_string(),
            }
        })?;
        Ok(())
    }

    /// The whole configuration as YAML, for metadata records and `--dump-config`.
    pub fn to_yaml(&self) -> String {
        serde_yaml::to_string(self).unwrap_or_else(|e| format!("# unserializable: {e}"))
    }
}

/// A model validation error as a config error naming `model.<parameter>`.
pub fn param_error(err: ParamError, origin: Origin) -> ConfigError {
    let key = match &err {
        ParamError::NotFinite { name, .. } | ParamError::OutOfRange { name, .. } => {
            format!("model.{name}")
        }
        ParamError::NoiseExceedsDelay { xi_name, .. } => format!("model.{xi_name}"),
        ParamError::StepTooLarge { .. } => "model.step_s".into(),
        ParamError::UnknownPreset { .. } => "preset".into(),
        ParamError::UnknownNoiseMode { .. } => "model.noise_mode".into(),
    };
    ConfigError::BadValue {
        origin,
        key,
        reason: err.to_string(),
    }
}

/// The node's name and namespace as the layers below the last give them.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NodeIdentity {
    /// `node.name`.
    pub name: String,
    /// `node.namespace`.
    pub namespace: String,
}

impl NodeIdentity {
    fn of(tree: &Mapping) -> NodeIdentity {
        let node = &tree["node"];
        let text = |key: &str, default: String| node[key].as_str().map_or(default, str::to_owned);
        let defaults = NodeConfig::default();
        NodeIdentity {
            name: text("name", defaults.name),
            namespace: text("namespace", defaults.namespace),
        }
    }
}

/// The last layer of [`Config::load_in_layers`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LateLayer {
    /// A preset to start from instead, with where it was given.
    pub preset: Option<(Origin, String)>,
    /// Overrides over every other layer, in order.
    pub overrides: Vec<Override>,
}

fn parse_file(text: &str, origin: &Origin) -> Result<Mapping, ConfigError> {
    yaml_input::check_nesting(text, yaml_input::MAX_NESTING).map_err(|e| ConfigError::Syntax {
        origin: origin.clone(),
        reason: e.to_string(),
    })?;
    let file: Value = serde_yaml::from_str(text).map_err(|e| ConfigError::Syntax {
        origin: origin.clone(),
        reason: e.to_string(),
    })?;
    match file {
        Value::Mapping(m) => Ok(m),
        Value::Null => Ok(Mapping::new()),
        _ => Err(ConfigError::BadValue {
            origin: origin.clone(),
            key: "(top level)".into(),
            reason: "expected a mapping of sections (preset, seed, model, node, record)".into(),
        }),
    }
}

fn file_preset(file: &Mapping, origin: &Origin) -> Result<Preset, ConfigError> {
    match file.get("preset") {
        Some(Value::String(name)) => parse_preset(name, origin),
        Some(Value::Null) | None => Ok(Preset::Printed),
        Some(other) => Err(ConfigError::BadValue {
            origin: origin.clone(),
            key: "preset".into(),
            reason: format!("expected a preset name, got {}", describe(other)),
        }),
    }
}

/// The defaults for `preset` with the file and `overrides` merged over them, noting in
/// `overlays` which layer set each key.
fn layered_tree(
    preset: Preset,
    file: &Mapping,
    origin: &Origin,
    overrides: &[Override],
    overlays: &mut Overlays,
) -> Result<Mapping, ConfigError> {
    let mut tree = base_tree(preset);
    let mut file_without_preset = file.clone();
    file_without_preset.remove("preset");
    overlays.apply(&mut tree, &file_without_preset, origin)?;
    for o in overrides {
        merge_override(&mut tree, o, overlays)?;
    }
    Ok(tree)
}

fn merge_override(
    tree: &mut Mapping,
    o: &Override,
    overlays: &mut Overlays,
) -> Result<(), ConfigError> {
    let mut path: Vec<&str> = o.key.split('.').collect();
    if !SECTIONS.contains(&path[0]) {
        path.insert(0, "model"); // `--set theta_cna_s=3` means model.theta_cna_s
    }
    if path == ["preset"] {
        return Err(ConfigError::BadValue {
            origin: o.origin.clone(),
            key: "preset".into(),
            reason: "choose the preset with --preset (it decides the base values)".into(),
        });
    }
    overlays.apply(tree, &nest(&path, o.value.clone()), &o.origin)
}

/// The merged tree as a typed, validated [`Config`]; a rejected value is blamed on whatever
/// set it last.
fn finish(tree: Mapping, origin: &Origin, overlays: &Overlays) -> Result<Config, ConfigError> {
    let config: Config =
        serde_yaml::from_value(Value::Mapping(tree)).map_err(|e| ConfigError::BadValue {
            origin: origin.clone(),
            key: "(after overrides)".into(),
            reason: e.to_string(),
        })?;
    let blame = |key: &str| overlays.blame(key).unwrap_or_else(|| origin.clone());
    config.validate(origin, &blame)?;
    Ok(config)
}

fn parse_preset(name: &str, origin: &Origin) -> Result<Preset, ConfigError> {
    name.parse().map_err(|e: ParamError| ConfigError::BadValue {
        origin: origin.clone(),
        key: "preset".into(),
        reason: e.to_string(),
    })
}

/// The defaults of every section as a YAML tree, model values from `preset`.
fn base_tree(preset: Preset) -> Mapping {
    let config = Config {
        preset,
        seed: 1,
        model: Params::preset(preset),
        node: NodeConfig::default(),
        record: RecordConfig::default(),
    };
    match serde_yaml::to_value(&config) {
        Ok(Value::Mapping(m)) => m,
        _ => Mapping::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn load(text: &str, preset: Option<&str>, sets: &[&str]) -> Result<Config, ConfigError> {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        Config::from_yaml(text, Origin::File("test.yaml".into()), preset, &sets)
    }

    #[test]
    fn a_bad_node_or_record_value_is_blamed_on_the_exact_key_and_the_setting_that_set_it() {
        let overrides = vec![
            Override::from_set("node.publish_rate_hz=5000").unwrap(),
            Override {
                origin: Origin::Flag("time-scale"),
                key: "node.time_scale".into(),
                value: Value::from(2),
            },
        ];
        let err = Config::from_yaml_with_origins("", Origin::BuiltIn, None, &overrides)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("--set node.publish_rate_hz=5000: key `node.publish_rate_hz`"),
            "{err}"
        );
        let overrides = labelled_sets(&[
            "record.queue_depth=0".to_string(),
            "record.compression=lz4".to_string(),
        ])
        .unwrap();
        let err = Config::from_yaml_with_origins("", Origin::BuiltIn, None, &overrides)
            .unwrap_err()
            .to_string();
        assert!(
            err.starts_with("--set record.queue_depth=0: key `record.queue_depth`"),
            "{err}"
        );
    }

    #[test]
    fn the_default_file_is_the_printed_preset_and_the_section_defaults() {
        let c = Config::load(None, None, &[]).unwrap();
        assert_eq!(c.preset, Preset::Printed);
        assert_eq!(c.model, Params::preset(Preset::Printed));
        assert_eq!(c.node, NodeConfig::default());
        assert_eq!(c.record, RecordConfig::default());
        assert_eq!(c.seed, 1);
    }

    #[test]
    fn the_default_file_names_every_model_parameter() {
        let file: Value = serde_yaml::from_str(DEFAULT_CONFIG_YAML).unwrap();
        let listed = file["model"].as_mapping().unwrap();
        let all = match serde_yaml::to_value(Params::default()).unwrap() {
            Value::Mapping(m) => m,
            _ => unreachable!(),
        };
        for key in all.keys() {
            assert!(
                listed.contains_key(key),
                "config/default.yaml lacks model.{key:?}"
            );
        }
    }

    #[test]
    fn a_preset_flag_is_not_undone_by_the_default_file() {
        for preset in Preset::ALL {
            let c = Config::load(None, Some(preset.name()), &[]).unwrap();
            assert_eq!(c.model, Params::preset(preset), "{preset}");
        }
    }

    #[test]
    fn sets_apply_in_order_with_or_without_the_model_prefix() {
        let c = load(
            "",
            None,
            &[
                "model.theta_cna_s=3.0",
                "theta_vna_s=2.5",
                "seed=42",
                "noise_mode=per-step",
            ],
        )
        .unwrap();
        assert_eq!(c.model.theta_cna_s, 3.0);
        assert_eq!(c.model.theta_vna_s, 2.5);
        assert_eq!(c.seed, 42);
        assert_eq!(c.model.noise_mode, crate::model::NoiseMode::PerStep);
        let c = load("", None, &["initial.p_mmhg=95"]).unwrap();
        assert_eq!(c.model.initial.p_mmhg, 95.0);
    }

    #[test]
    fn an_unknown_key_names_file_key_and_alternatives() {
        let err = load("model:\n  theta_cna: 3\n", None, &[]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.starts_with("test.yaml: key `model.theta_cna`: unknown key"),
            "{text}"
        );
        assert!(text.contains("model.theta_cna_s"), "{text}");
        let err = load("", None, &["nodee.x=1"]).unwrap_err();
        assert!(matches!(err, ConfigError::UnknownKey { .. }), "{err}");
    }

    #[test]
    fn a_wrong_type_names_the_key() {
        let err = load("model:\n  theta_cna_s: fast\n", None, &[]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("key `model.theta_cna_s`") && text.contains("a number"),
            "{text}"
        );
    }

    #[test]
    fn an_out_of_range_value_is_rejected_with_the_range() {
        let err = load("model:\n  xi_cna_s: 2.0\n", None, &[]).unwrap_err();
        let text = err.to_string();
        assert!(
            text.contains("key `model.xi_cna_s`") && text.contains("1.65"),
            "{text}"
        );
        let err = load("", None, &["node.publish_rate_hz=5000"]).unwrap_err();
        assert!(err.to_string().contains("publish_rate_hz"), "{err}");
        // blamed on the override that set it, not on the file
        let err = load("", None, &["xi_cna_s=3"]).unwrap_err().to_string();
        assert!(
            err.starts_with("--set xi_cna_s=3: key `model.xi_cna_s`"),
            "{err}"
        );
    }

    #[test]
    fn node_remap_takes_the_users_own_keys_and_checks_the_names() {
        let c = load("node:\n  remap:\n    blood_pressure: abp\n", None, &[]).unwrap();
        assert_eq!(
            c.node.remap.get("blood_pressure").map(String::as_str),
            Some("abp")
        );
        let e = load("node:\n  remap:\n    blood_pressure: 9abp\n", None, &[]).unwrap_err();
        assert!(e.to_string().contains("remap"), "{e}");
        assert!(e.to_string().contains("9abp"), "{e}");
    }

    #[test]
    fn broken_yaml_and_bad_sets_are_reported() {
        assert!(matches!(
            load("model: [1,\n", None, &[]),
            Err(ConfigError::Syntax { .. })
        ));
        assert!(matches!(
            load("", None, &["theta_cna_s"]),
            Err(ConfigError::BadSet { .. })
        ));
        assert!(matches!(
            load("", Some("fancy"), &[]),
            Err(ConfigError::BadValue { .. })
        ));
    }

    #[test]
    fn a_missing_file_is_reported_with_its_path() {
        let err = Config::load(Some(Path::new("/nonexistent/x.yaml")), None, &[]).unwrap_err();
        let text = format!("{:#}", anyhow::Error::new(err));
        assert_eq!(
            text, "/nonexistent/x.yaml: cannot read: No such file or directory (os error 2)",
            "the path, then each cause once"
        );
    }

    #[test]
    fn a_negative_whole_number_is_blamed_on_the_set_that_gave_it() {
        for (set, key) in [
            ("seed=-1", "seed"),
            ("record.queue_depth=2.5", "record.queue_depth"),
        ] {
            let err = load("", None, &[set]).unwrap_err().to_string();
            assert!(
                err.starts_with(&format!(
                    "--set {set}: key `{key}`: expected a whole number"
                )),
                "{err}"
            );
        }
    }
}
