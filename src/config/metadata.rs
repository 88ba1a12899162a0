//! The run metadata every recording carries (its `sh_cardio.run` record), so that a file says
//! how to reproduce itself: program, preset, seed, and every model parameter and node setting.

use std::collections::BTreeMap;

use super::Config;

/// `program_version`, `program`, `preset`, `seed`, every model parameter and node setting as
/// `model.<name>` / `node.<name>` (their YAML form), and the whole configuration as
/// `config_yaml`.
pub fn run_metadata(config: &Config) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    out.insert(
        "program_version".into(),
        env!("CARGO_PKG_VERSION").to_string(),
    );
    out.insert("program".into(), crate::record::library_string());
    out.insert("preset".into(), config.preset.to_string());
    out.insert("seed".into(), config.seed.to_string());
    flatten_into("model", &config.model, &mut out);
    flatten_into("node", &config.node, &mut out);
    if let Ok(text) = serde_yaml::to_string(config) {
        out.insert("config_yaml".into(), text);
    }
    out
}

/// The top-level fields of `value` as `prefix.field` → YAML text (strings unquoted).
fn flatten_into<T: serde::Serialize>(prefix: &str, value: &T, out: &mut BTreeMap<String, String>) {
    if let Ok(serde_yaml::Value::Mapping(map)) = serde_yaml::to_value(value) {
        for (k, v) in map {
            let key = match k {
                serde_yaml::Value::String(s) => s,
                other => format!("{other:?}"),
            };
            let text = match v {
                serde_yaml::Value::String(s) => s,
                other => serde_yaml::to_string(&other)
                    .unwrap_or_default()
                    .trim_end()
                    .to_string(),
            };
            out.insert(format!("{prefix}.{key}"), text);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_metadata_names_the_seed_the_preset_and_every_model_parameter() {
        let config =
            Config::from_yaml("", super::super::Origin::BuiltIn, None, &["seed=7".into()]).unwrap();
        let metadata = run_metadata(&config);
        assert_eq!(metadata["seed"], "7");
        assert_eq!(metadata["preset"], config.preset.to_string());
        assert_eq!(
            metadata["model.theta_cna_s"],
            config.model.theta_cna_s.to_string()
        );
        assert!(metadata.contains_key("node.publish_rate_hz"));
        let back: Config = serde_yaml::from_str(&metadata["config_yaml"]).unwrap();
        assert_eq!(back, config);
    }
}
