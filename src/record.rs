//! The MCAP recorder (being written).

/// The `record:` section of the configuration file.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordConfig {}
