//! The ROS 2 command-line arguments: everything between `--ros-args` and `--` (or the end),
//! as a ROS user types them by hand and as `ros2 launch` generates them for a node:
//!
//! - `-r`/`--remap [node:]from:=to`: `__node:=NAME`, `__ns:=/NS`, and topic or service names;
//! - `-p`/`--param name:=value` (the value is YAML, as in rcl) and `--params-file FILE`
//!   (the `/**: ros__parameters:` format, node selectors with `*` and `**` wildcards);
//! - `--log-level LEVEL` (or `sh_cardio:=LEVEL`), `--enable-rosout-logs`, `--disable-rosout-logs`,
//!   `--disable-external-lib-logs` (accepted; RustDDS is quiet unless `RUST_LOG` asks).
//!
//! Anything else (`--enclave`, `--log-config-file`, ...) is refused by name, so a launch file
//! that depends on it fails at start-up instead of being silently half-applied.
//!
//! The assignments are parsed here, not interpreted: `ros::parameter_overrides` turns them into
//! configuration overrides (through the node's parameter table, `ros::parameters`) so that a
//! bad value is refused by the same validation as the config file. Parameter files come first,
//! then `-p` assignments, each in command-line order (the last assignment of a name wins).

use std::path::{Path, PathBuf};

use serde_yaml::Value;

/// Why the ROS arguments were refused. Nothing has started when this is returned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RosArgsError {
    /// A flag that takes a value came last.
    #[error("--ros-args: {flag} needs a value")]
    MissingValue {
        /// The flag.
        flag: String,
    },
    /// A `-r` or `-p` rule that is not `from:=to` / `name:=value`, or names something invalid.
    #[error("--ros-args: {flag} {rule}: {reason}")]
    BadRule {
        /// `-r` or `-p`.
        flag: &'static str,
        /// The rule as given.
        rule: String,
        /// What is wrong.
        reason: String,
    },
    /// A ROS argument this node does not implement.
    #[error(
        "--ros-args: {flag} is not supported by sh_cardio (supported: -r/--remap, -p/--param, \
         --params-file, --log-level, --enable-rosout-logs, --disable-rosout-logs, \
         --disable-external-lib-logs)"
    )]
    Unsupported {
        /// The argument.
        flag: String,
    },
    /// A params file that cannot be read or is not in the ROS 2 format.
    #[error("{path}: {reason}")]
    ParamsFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// One `-r` rule.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Remap {
    /// `node:` prefix: the rule applies only to a node of that (original) name.
    pub node: Option<String>,
    /// Name matched (`__node`, `__ns`, or a topic/service name).
    pub from: String,
    /// Replacement.
    pub to: String,
}

/// A parameter value from the command line or a params file.
#[derive(Debug, Clone, PartialEq)]
pub struct ParameterAssignment {
    /// ROS parameter name.
    pub name: String,
    /// Value, as YAML.
    pub value: Value,
    /// Where it was given, for errors.
    pub origin: String,
}

/// Everything given in `--ros-args` sections, parsed but not yet applied.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RosArgs {
    /// `-r` rules in order.
    pub remaps: Vec<Remap>,
    /// `--params-file` paths in order.
    pub params_files: Vec<PathBuf>,
    /// `-p` assignments in order.
    pub parameters: Vec<ParameterAssignment>,
    /// `--log-level`.
    pub log_level: Option<log::LevelFilter>,
    /// `--enable-rosout-logs` / `--disable-rosout-logs` (the last one wins).
    pub rosout: Option<bool>,
}

/// Splits a command line into its ordinary arguments and the tokens of its `--ros-args`
/// sections (rcl's rule: a section runs from `--ros-args` to a lone `--` or the end; there may
/// be several).
pub fn split_command_line<I, T>(args: I) -> (Vec<T>, Vec<T>)
where
    I: IntoIterator<Item = T>,
    T: AsRef<std::ffi::OsStr>,
{
    let mut ordinary = Vec::new();
    let mut ros = Vec::new();
    let mut in_ros = false;
    for arg in args {
        let text = arg.as_ref();
        if in_ros {
            if text == "--" {
                in_ros = false;
            } else if text != "--ros-args" {
                ros.push(arg);
            }
        } else if text == "--ros-args" {
            in_ros = true;
        } else {
            ordinary.push(arg);
        }
    }
    (ordinary, ros)
}

impl RosArgs {
    /// Parses the tokens of the `--ros-args` sections (without the markers).
    pub fn parse(tokens: &[String]) -> Result<RosArgs, RosArgsError> {
        let mut out = RosArgs::default();
        let mut it = tokens.iter();
        while let Some(flag) = it.next() {
            let mut value = |flag: &str| {
                it.next()
                    .cloned()
                    .ok_or_else(|| RosArgsError::MissingValue {
                        flag: flag.to_string(),
                    })
            };
            match flag.as_str() {
                "-r" | "--remap" => out.remaps.push(parse_remap(&value(flag)?)?),
                "-p" | "--param" => {
                    let rule = value(flag)?;
                    let (name, raw) = split_rule("-p", &rule)?;
                    if name.contains(':') {
                        return Err(bad(
                            "-p",
                            &rule,
                            "node-prefixed parameters are not supported",
                        ));
                    }
                    super::yaml_input::check_nesting(raw, super::yaml_input::MAX_NESTING)
                        .map_err(|e| bad("-p", &rule, &e.to_string()))?;
                    let value = serde_yaml::from_str(raw)
                        .map_err(|e| bad("-p", &rule, &format!("not a YAML value: {e}")))?;
                    out.parameters.push(ParameterAssignment {
                        name: name.to_string(),
                        value,
                        origin: format!("-p {rule}"),
                    });
                }
                "--params-file" => out.params_files.push(PathBuf::from(value(flag)?)),
                "--log-level" => {
                    let rule = value(flag)?;
                    // `LEVEL` or `logger:=LEVEL`; only this node's logger exists.
                    let level = match rule.split_once(":=") {
                        Some((_, level)) => level.to_string(),
                        None => rule.clone(),
                    };
                    out.log_level = Some(parse_level(&level).ok_or_else(|| {
                        bad(
                            "--log-level",
                            &rule,
                            "expected debug, info, warn, error or fatal",
                        )
                    })?);
                }
                "--enable-rosout-logs" => out.rosout = Some(true),
                "--disable-rosout-logs" => out.rosout = Some(false),
                "--disable-external-lib-logs" => {}
                other => {
                    return Err(RosArgsError::Unsupported {
                        flag: other.to_string(),
                    })
                }
            }
        }
        Ok(out)
    }

    /// The node name and namespace after `__node` / `__ns` rules for a node originally named
    /// `name` in `namespace`.
    pub fn node_identity(&self, name: &str, namespace: &str) -> (String, String) {
        let mut name_out = name.to_string();
        let mut ns_out = namespace.to_string();
        for rule in self.remaps.iter().filter(|r| applies(r, name)) {
            match rule.from.as_str() {
                "__node" | "__name" => name_out = rule.to.clone(),
                "__ns" => ns_out = rule.to.clone(),
                _ => {}
            }
        }
        (name_out, ns_out)
    }

    /// The topic and service rules (`from` → `to`) for a node originally named `name`.
    pub fn name_remaps(&self, name: &str) -> Vec<(String, String)> {
        self.remaps
            .iter()
            .filter(|r| applies(r, name) && !r.from.starts_with("__"))
            .map(|r| (r.from.clone(), r.to.clone()))
            .collect()
    }

    /// Every parameter assignment for the node `fully_qualified_name` (after remapping), in the
    /// order they apply: params files first, then `-p`.
    pub fn assignments(
        &self,
        fully_qualified_name: &str,
    ) -> Result<Vec<ParameterAssignment>, RosArgsError> {
        let mut out = Vec::new();
        for path in &self.params_files {
            out.extend(read_params_file(path, fully_qualified_name)?);
        }
        out.extend(self.parameters.iter().cloned());
        Ok(out)
    }
}

fn applies(rule: &Remap, node_name: &str) -> bool {
    rule.node.as_deref().is_none_or(|n| n == node_name)
}

fn bad(flag: &'static str, rule: &str, reason: &str) -> RosArgsError {
    RosArgsError::BadRule {
        flag,
        rule: rule.to_string(),
        reason: reason.to_string(),
    }
}

fn parse_level(level: &str) -> Option<log::LevelFilter> {
    match level.to_ascii_lowercase().as_str() {
        "debug" => Some(log::LevelFilter::Debug),
        "info" => Some(log::LevelFilter::Info),
        "warn" | "warning" => Some(log::LevelFilter::Warn),
        "error" | "fatal" => Some(log::LevelFilter::Error),
        _ => None,
    }
}

fn split_rule<'a>(flag: &'static str, rule: &'a str) -> Result<(&'a str, &'a str), RosArgsError> {
    rule.split_once(":=")
        .filter(|(a, b)| !a.is_empty() && !b.is_empty())
        .ok_or_else(|| bad(flag, rule, "expected NAME:=VALUE"))
}

fn parse_remap(rule: &str) -> Result<Remap, RosArgsError> {
    let (from, to) = split_rule("-r", rule)?;
    // `node:from` — the prefix is the part before a single ':' on the left-hand side.
    let (node, from) = match from.split_once(':') {
        Some((node, from)) => (Some(node.to_string()), from),
        None => (None, from),
    };
    match from {
        "__node" | "__name" => {
            ros2_client::NodeName::new("/", to)
                .map_err(|e| bad("-r", rule, &format!("invalid node name: {e}")))?;
        }
        "__ns" => {
            if !to.starts_with('/') {
                return Err(bad(
                    "-r",
                    rule,
                    "a namespace must be absolute (start with /)",
                ));
            }
            ros2_client::NodeName::new(to, "n")
                .map_err(|e| bad("-r", rule, &format!("invalid namespace: {e}")))?;
        }
        _ => {
            for name in [from, to] {
                check_name(name).map_err(|reason| bad("-r", rule, &reason))?;
            }
        }
    }
    Ok(Remap {
        node,
        from: from.to_string(),
        to: to.to_string(),
    })
}

/// A topic or service name, relative or absolute (no `~` or substitutions).
pub fn check_name(name: &str) -> Result<(), String> {
    ros2_client::Name::parse(name)
        .map(|_| ())
        .map_err(|e| format!("`{name}` is not a valid topic or service name: {e:?}"))
}

/// `name` resolved in `namespace`: absolute names stay, relative ones go under the namespace.
pub fn resolve(namespace: &str, name: &str) -> String {
    if name.starts_with('/') {
        name.to_string()
    } else if namespace == "/" || namespace.is_empty() {
        format!("/{name}")
    } else {
        format!("{}/{name}", namespace.trim_end_matches('/'))
    }
}

/// The resolved name of the node's `name` (relative or absolute) after the first matching
/// remap rule (rcl applies the first rule whose resolved `from` equals the resolved name).
pub fn remapped(namespace: &str, name: &str, rules: &[(String, String)]) -> String {
    let resolved = resolve(namespace, name);
    rules
        .iter()
        .find(|(from, _)| resolve(namespace, from) == resolved)
        .map(|(_, to)| resolve(namespace, to))
        .unwrap_or(resolved)
}

/// Does a params-file node selector (`/**`, `/ns/node`, `node`, `/**/node`, `/ns/*`) match
/// the fully-qualified node name?
pub fn selector_matches(selector: &str, fully_qualified_name: &str) -> bool {
    let selector = selector.trim_start_matches('/');
    let name = fully_qualified_name.trim_start_matches('/');
    let pattern: Vec<&str> = selector.split('/').collect();
    let tokens: Vec<&str> = name.split('/').collect();
    // A bare node name without a namespace selects the node in the root namespace only.
    glob(&pattern, &tokens)
}

fn glob(pattern: &[&str], tokens: &[&str]) -> bool {
    match pattern.split_first() {
        None => tokens.is_empty(),
        Some((&"**", rest)) => (0..=tokens.len()).any(|skip| glob(rest, &tokens[skip..])),
        Some((p, rest)) => match tokens.split_first() {
            Some((t, trest)) => (*p == "*" || p == t) && glob(rest, trest),
            None => false,
        },
    }
}

fn read_params_file(
    path: &Path,
    fully_qualified_name: &str,
) -> Result<Vec<ParameterAssignment>, RosArgsError> {
    let fail = |reason: String| RosArgsError::ParamsFile {
        path: path.to_owned(),
        reason,
    };
    let text = super::yaml_input::read_yaml_file(path)
        .map_err(|e| fail(crate::error_text::one_line(&e)))?;
    let document: Value =
        serde_yaml::from_str(&text).map_err(|e| fail(format!("not valid YAML: {e}")))?;
    let Value::Mapping(sections) = document else {
        return Err(fail(
            "expected node selectors at the top level (e.g. `/**:`) with `ros__parameters:` under each".into(),
        ));
    };
    let mut out = Vec::new();
    for (selector, section) in &sections {
        let Value::String(selector) = selector else {
            return Err(fail(format!("node selector {selector:?} is not a string")));
        };
        let parameters = match section.get("ros__parameters") {
            Some(Value::Mapping(m)) => m,
            Some(Value::Null) => continue,
            _ => {
                return Err(fail(format!(
                    "`{selector}` has no `ros__parameters:` mapping"
                )))
            }
        };
        if !selector_matches(selector, fully_qualified_name) {
            continue;
        }
        let mut flat = Vec::new();
        flatten("", parameters, &mut flat);
        for (name, value) in flat {
            out.push(ParameterAssignment {
                origin: format!("{} ({selector}: ros__parameters: {name})", path.display()),
                name,
                value,
            });
        }
    }
    Ok(out)
}

/// Nested parameter mappings are dotted names in ROS 2 (`a: {b: 1}` is `a.b`).
fn flatten(prefix: &str, mapping: &serde_yaml::Mapping, out: &mut Vec<(String, Value)>) {
    for (key, value) in mapping {
        let key = match key {
            Value::String(s) => s.clone(),
            other => serde_yaml::to_string(other)
                .map(|s| s.trim().to_string())
                .unwrap_or_default(),
        };
        let name = if prefix.is_empty() {
            key
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            Value::Mapping(inner) => flatten(&name, inner, out),
            other => out.push((name, other.clone())),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(line: &str) -> Vec<String> {
        line.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn sections_are_split_out_like_rcl_does() {
        let (ordinary, ros) = split_command_line(args(
            "sh_cardio node --time-scale 2 --ros-args -r __ns:=/p1 -- --duration-s 5 --ros-args -p seed:=3",
        ));
        assert_eq!(
            ordinary,
            args("sh_cardio node --time-scale 2 --duration-s 5")
        );
        assert_eq!(ros, args("-r __ns:=/p1 -p seed:=3"));
    }

    #[test]
    fn remaps_rename_the_node_and_move_names() {
        let parsed = RosArgs::parse(&args(
            "-r __node:=patient -r __ns:=/ward2 -r blood_pressure:=abp -r other:heartbeat:=/x --remap status:=/diag/sh",
        ))
        .unwrap();
        assert_eq!(
            parsed.node_identity("sh_cardio", "/"),
            ("patient".to_string(), "/ward2".to_string())
        );
        let rules = parsed.name_remaps("sh_cardio");
        // The `other:` rule is for another node.
        assert_eq!(rules.len(), 2);
        assert_eq!(remapped("/ward2", "blood_pressure", &rules), "/ward2/abp");
        assert_eq!(remapped("/ward2", "status", &rules), "/diag/sh");
        assert_eq!(remapped("/ward2", "heartbeat", &rules), "/ward2/heartbeat");
        // An absolute `from` matches the resolved name too.
        let abs = vec![("/ward2/heartbeat".to_string(), "beats".to_string())];
        assert_eq!(remapped("/ward2", "heartbeat", &abs), "/ward2/beats");
        assert_eq!(remapped("/", "heartbeat", &[]), "/heartbeat");
    }

    #[test]
    fn bad_rules_are_refused_by_name() {
        let err = |line: &str| RosArgs::parse(&args(line)).unwrap_err().to_string();
        assert!(err("-r blood_pressure").contains("expected NAME:=VALUE"));
        assert!(err("-r __ns:=ward").contains("must be absolute"));
        assert!(err("-r bp:=9lives").contains("not a valid topic"));
        assert!(err("-p").contains("-p needs a value"));
        assert!(err("--enclave /x").contains("--enclave is not supported"));
        assert!(err("--log-level loud").contains("expected debug"));
    }

    #[test]
    fn selectors_match_like_ros_params_files() {
        assert!(selector_matches("/**", "/sh_cardio"));
        assert!(selector_matches("/**", "/a/b/sh_cardio"));
        assert!(selector_matches("sh_cardio", "/sh_cardio"));
        assert!(!selector_matches("sh_cardio", "/ward/sh_cardio"));
        assert!(selector_matches("/ward/sh_cardio", "/ward/sh_cardio"));
        assert!(selector_matches("/**/sh_cardio", "/ward/sh_cardio"));
        assert!(selector_matches("/ward/*", "/ward/sh_cardio"));
        assert!(!selector_matches("/other/*", "/ward/sh_cardio"));
        assert!(!selector_matches("/**/talker", "/ward/sh_cardio"));
    }

    #[test]
    fn params_files_apply_the_matching_sections_first() {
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
        let names: Vec<String> = parsed
            .assignments("/ward/sh_cardio")
            .unwrap()
            .into_iter()
            .map(|a| format!("{}={:?}", a.name, a.value))
            .collect();
        assert_eq!(
            names,
            vec![
                "theta_cna_s=Number(2.5)",
                "use_sim_time=Bool(false)",
                "xi_cna_s=Number(0.5)",
                "theta_cna_s=Number(3.0)"
            ]
        );
        std::fs::write(&path, "theta_cna_s: 3\n").unwrap();
        let e = parsed
            .assignments("/ward/sh_cardio")
            .unwrap_err()
            .to_string();
        assert!(e.contains("ros__parameters"), "{e}");
        let missing = RosArgs::parse(&args("--params-file /nonexistent/p.yaml")).unwrap();
        assert!(missing
            .assignments("/sh_cardio")
            .unwrap_err()
            .to_string()
            .contains("cannot read"));
    }
}
