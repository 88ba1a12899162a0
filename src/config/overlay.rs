//! The YAML overlay engine of the configuration: override trees written key by key over a
//! base tree that has every key, so an unknown key or a value of the wrong kind is refused
//! with its dotted name and origin before serde sees the tree, and every key remembers who set
//! it last (for the blame of a value the validation refuses later).
//!
//! It knows no section of the configuration: the caller gives the base tree and names the
//! mappings whose keys are free-form.

use serde_yaml::{Mapping, Value};

use super::{yaml_input, ConfigError, Origin};

/// Splits a `--set key=value` argument into its dotted key and YAML value.
pub fn parse_set(arg: &str) -> Result<(&str, Value), ConfigError> {
    let (key, raw) = arg
        .split_once('=')
        .filter(|(k, _)| !k.trim().is_empty())
        .ok_or_else(|| ConfigError::BadSet { arg: arg.into() })?;
    yaml_input::check_nesting(raw, yaml_input::MAX_NESTING).map_err(|e| ConfigError::BadValue {
        origin: Origin::Set(arg.into()),
        key: key.trim().into(),
        reason: e.to_string(),
    })?;
    // `key=` sets the empty string (refused where a name or number is needed), not YAML's
    // null, which would silently keep the old value; `key=~` keeps it explicitly.
    let value = if raw.trim().is_empty() {
        Value::String(String::new())
    } else {
        serde_yaml::from_str(raw).unwrap_or_else(|_| Value::String(raw.to_owned()))
    };
    Ok((key.trim(), value))
}

/// `value` under the dotted `path` as a tree (`["model", "x"]` → `{model: {x: value}}`).
pub fn nest(path: &[&str], value: Value) -> Mapping {
    let mut value = value;
    for key in path[1..].iter().rev() {
        let mut m = Mapping::new();
        m.insert(Value::String((*key).to_owned()), value);
        value = Value::Mapping(m);
    }
    let mut top = Mapping::new();
    top.insert(Value::String(path[0].to_owned()), value);
    top
}

/// Overlays applied in turn over one base tree, remembering who set which key.
#[derive(Debug, Clone)]
pub struct Overlays {
    /// Dotted keys of mappings whose keys are the user's, not the schema's (e.g. remap rules).
    free_form: &'static [&'static str],
    /// Every key set so far, dotted, with the origin that set it, in order.
    set_by: Vec<(String, Origin)>,
}

impl Overlays {
    /// No overlay applied yet; `free_form` as in [`Overlays::free_form`].
    pub fn new(free_form: &'static [&'static str]) -> Self {
        Self {
            free_form,
            set_by: Vec::new(),
        }
    }

    /// Writes `overlay` from `origin` over `base` (see [`Overlays::merge`]).
    pub fn apply(
        &mut self,
        base: &mut Mapping,
        overlay: &Mapping,
        origin: &Origin,
    ) -> Result<(), ConfigError> {
        self.merge(base, overlay, "", origin)
    }

    /// The origin that last set `key` (dotted) or a key under it; `None` if no overlay did.
    pub fn blame(&self, key: &str) -> Option<Origin> {
        let under = format!("{key}.");
        self.set_by
            .iter()
            .rev()
            .find(|(k, _)| k == key || k.starts_with(&under))
            .map(|(_, origin)| origin.clone())
    }

    /// Writes `overlay` over `base`, key by key; every overlay key must exist in `base`. A
    /// null overlay value keeps the base value. Mappings merge recursively; anything else
    /// replaces, after a shallow type check (number for number, bool for bool, ...), so that
    /// errors name the key rather than surfacing later from serde.
    fn merge(
        &mut self,
        base: &mut Mapping,
        overlay: &Mapping,
        prefix: &str,
        origin: &Origin,
    ) -> Result<(), ConfigError> {
        for (key, value) in overlay {
            let name = match key {
                Value::String(s) => s.clone(),
                other => {
                    return Err(ConfigError::BadValue {
                        origin: origin.clone(),
                        key: format!("{prefix}{}", describe(other)),
                        reason: "keys must be strings".into(),
                    })
                }
            };
            let dotted = format!("{prefix}{name}");
            let Some(slot) = base.get_mut(key) else {
                let mut expected: Vec<String> = base
                    .keys()
                    .filter_map(|k| k.as_str().map(|s| format!("{prefix}{s}")))
                    .collect();
                expected.sort();
                return Err(ConfigError::UnknownKey {
                    origin: origin.clone(),
                    key: dotted,
                    expected: expected.join(", "),
                });
            };
            match (slot, value) {
                (_, Value::Null) => {}
                (Value::Mapping(inner), Value::Mapping(over))
                    if self.free_form.contains(&dotted.as_str()) =>
                {
                    // A user's own keys (e.g. remap rules): entries are added, not checked against
                    // a base; their values are the typed struct's to check.
                    for (k, v) in over {
                        inner.insert(k.clone(), v.clone());
                    }
                    self.set_by.push((dotted, origin.clone()));
                }
                (Value::Mapping(inner), Value::Mapping(over)) => {
                    self.merge(inner, over, &format!("{dotted}."), origin)?
                }
                (Value::Mapping(_), other) => {
                    return Err(ConfigError::BadValue {
                        origin: origin.clone(),
                        key: dotted,
                        reason: format!("expected a section (mapping), got {}", describe(other)),
                    });
                }
                (slot, other) => {
                    if let Some(reason) = type_mismatch(slot, other) {
                        return Err(ConfigError::BadValue {
                            origin: origin.clone(),
                            key: dotted,
                            reason,
                        });
                    }
                    *slot = coerce(slot, other.clone());
                    self.set_by.push((dotted, origin.clone()));
                }
            }
        }
        Ok(())
    }
}

/// A reason when `value` cannot stand where `default` stands (a null default accepts anything:
/// it is an optional field).
fn type_mismatch(default: &Value, value: &Value) -> Option<String> {
    if let (Value::Number(d), Value::Number(v)) = (default, value) {
        // Every whole-number key of the configuration is unsigned (seed, depths, sizes): a
        // negative or fractional value is refused here, with its key and origin, rather than
        // by serde after the merge, which could name neither.
        if d.is_u64() && !v.is_u64() {
            return Some(format!(
                "expected a whole number ≥ 0 (like the default {d}), got {}",
                describe(value)
            ));
        }
    }
    let ok = match default {
        Value::Null => true,
        Value::Number(_) => matches!(value, Value::Number(_)),
        Value::Bool(_) => matches!(value, Value::Bool(_)),
        Value::String(_) => matches!(value, Value::String(_) | Value::Number(_) | Value::Bool(_)),
        Value::Sequence(_) => matches!(value, Value::Sequence(_)),
        _ => true,
    };
    (!ok).then(|| {
        format!(
            "expected {} (like the default {}), got {}",
            describe_kind(default),
            serde_yaml::to_string(default).unwrap_or_default().trim(),
            describe(value)
        )
    })
}

/// Strings written without quotes that YAML read as numbers or booleans (`path: 123`) go back
/// to strings where a string is expected.
fn coerce(default: &Value, value: Value) -> Value {
    match (default, &value) {
        (Value::String(_), Value::Number(n)) => Value::String(n.to_string()),
        (Value::String(_), Value::Bool(b)) => Value::String(b.to_string()),
        _ => value,
    }
}

fn describe_kind(v: &Value) -> &'static str {
    match v {
        Value::Null => "nothing",
        Value::Bool(_) => "true or false",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a section",
        Value::Tagged(_) => "a tagged value",
    }
}

/// `v` for an error message: its kind and its YAML text.
pub fn describe(v: &Value) -> String {
    let text = serde_yaml::to_string(v).unwrap_or_default();
    format!("{} `{}`", describe_kind(v), text.trim())
}
