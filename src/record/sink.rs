//! [`McapSink`]: the recorder as the node's [`MessageSink`] — the node calls it right after
//! each publication (on its simulation task), and the `start_recording` / `stop_recording`
//! services and `status` go through it.

use std::collections::BTreeMap;
use std::path::Path;

use crate::interfaces::schema_by_ros_name;
use crate::ros::{MessageSink, PublishedMessage, RecordingStatus, TopicInfo};

use super::profile::{QosDurability, QosProfile, QosReliability, TopicSpec};
use super::recorder::{RecorderState, RecordingControl};
use super::{RecordConfig, RecordError};

/// The recorder behind the node's sink hook.
pub struct McapSink {
    config: RecordConfig,
    metadata: BTreeMap<String, String>,
    control: Option<RecordingControl>,
    /// Topic names by the node's topic index, `None` where the type has no schema.
    topics: Vec<String>,
    /// A start failure (e.g. `record.path` unwritable at startup), shown in `status` until the
    /// next successful start.
    start_error: Option<String>,
}

impl McapSink {
    /// A sink that records per `config` (starting at once if `config.path` is set) and writes
    /// `metadata` (parameters, preset, seed, program version) into every file.
    pub fn new(config: RecordConfig, metadata: BTreeMap<String, String>) -> Self {
        Self {
            config,
            metadata,
            control: None,
            topics: Vec::new(),
            start_error: None,
        }
    }

    /// The metadata record for a run: `program_version`, `preset`, `seed` and every model
    /// parameter and node setting as `model.<name>` / `node.<name>` (their YAML form), so a
    /// recording says how to reproduce itself.
    pub fn run_metadata(config: &crate::config::Config) -> BTreeMap<String, String> {
        let mut out = BTreeMap::new();
        out.insert(
            "program_version".into(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        out.insert("program".into(), super::library_string());
        out.insert("preset".into(), config.preset.to_string());
        out.insert("seed".into(), config.seed.to_string());
        flatten_into("model", &config.model, &mut out);
        flatten_into("node", &config.node, &mut out);
        if let Ok(text) = serde_yaml::to_string(config) {
            out.insert("config_yaml".into(), text);
        }
        out
    }
}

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

impl MessageSink for McapSink {
    fn advertise(&mut self, topics: &[TopicInfo]) {
        let mut specs = Vec::new();
        self.topics.clear();
        for info in topics {
            let ros_name = info.type_name.ros_name();
            self.topics.push(info.topic.clone());
            let Some(schema) = schema_by_ros_name(&ros_name) else {
                log::warn!(
                    "recorder: no schema for {ros_name}; {} is not recorded",
                    info.topic
                );
                continue;
            };
            specs.push(TopicSpec::new(
                info.topic.clone(),
                ros_name,
                schema.ros2msg,
                QosProfile {
                    reliability: if info.qos.reliable {
                        QosReliability::Reliable
                    } else {
                        QosReliability::BestEffort
                    },
                    durability: if info.qos.transient_local {
                        QosDurability::TransientLocal
                    } else {
                        QosDurability::Volatile
                    },
                    depth: Some(info.qos.depth as u32),
                },
            ));
        }
        for entry in &self.config.topics {
            if !topics
                .iter()
                .any(|info| super::topic_matches(&info.topic, entry))
            {
                log::warn!(
                    "recorder: record.topics entry `{entry}` names none of the node's topics ({}); \
                     it records nothing",
                    self.topics.join(", ")
                );
            }
        }
        let control = RecordingControl::new(specs, self.metadata.clone(), self.config.clone());
        if self.config.path.is_some() {
            if let Err(err) = control.start(None) {
                log::error!("recorder: {err}; the node keeps publishing without recording");
                self.start_error = Some(err.to_string());
            }
        }
        self.control = Some(control);
    }

    fn on_message(&mut self, message: PublishedMessage) {
        let Some(control) = self.control.as_ref() else {
            return;
        };
        if !control.is_recording() {
            return;
        }
        let Some(topic) = self.topics.get(message.topic_index) else {
            return;
        };
        match message.payload.to_cdr() {
            Ok(payload) => {
                control.record(topic, message.log_time_ns, message.publish_time_ns, payload)
            }
            Err(err) => log::warn!("recorder: cannot serialize a message on {topic}: {err}"),
        }
    }

    fn status(&self) -> RecordingStatus {
        let status = self.control.as_ref().and_then(RecordingControl::status);
        let mut out = RecordingStatus::default();
        if let Some(status) = status {
            out.recording = status.state == RecorderState::Recording;
            out.path = status.path.display().to_string();
            out.recorded_messages = status.messages_written;
            out.dropped_messages = status.messages_dropped;
            if let RecorderState::Failed(err) = status.state {
                out.error = err;
            }
        }
        // A start that failed is worth showing until a recording runs again; a refused
        // request (already recording, path refused) was answered to its caller and is not
        // the recorder's state.
        if out.error.is_empty() && !out.recording {
            if let Some(err) = &self.start_error {
                out.error = err.clone();
            }
        }
        if !out.recording && out.error.is_empty() {
            out.path.clear();
        }
        out
    }

    fn start(&mut self, path: Option<&str>) -> Result<String, String> {
        let control = self
            .control
            .as_ref()
            .ok_or_else(|| "the recorder has not been set up yet".to_string())?;
        let path = path.filter(|p| !p.trim().is_empty()).map(Path::new);
        match control.start(path) {
            Ok(path) => {
                self.start_error = None;
                Ok(path.display().to_string())
            }
            Err(err @ (RecordError::AlreadyRecording { .. } | RecordError::PathRefused(_))) => {
                log::warn!("recorder: start_recording refused: {err}");
                Err(err.to_string())
            }
            Err(err) => {
                log::error!("recorder: {err}; the node keeps publishing without recording");
                self.start_error = Some(err.to_string());
                Err(err.to_string())
            }
        }
    }

    fn stop(&mut self) -> Result<(String, u64), String> {
        let control = self
            .control
            .as_ref()
            .ok_or_else(|| "the recorder has not been set up yet".to_string())?;
        match control.stop() {
            Ok(summary) => {
                let path = summary
                    .files
                    .last()
                    .map(|p| p.display().to_string())
                    .unwrap_or_default();
                log::info!(
                    "recording finished: {} messages in {} file(s), last {path}",
                    summary.messages,
                    summary.files.len()
                );
                Ok((path, summary.messages))
            }
            Err(err) => Err(err.to_string()),
        }
    }

    fn finish(&mut self) {
        if let Some(control) = self.control.as_ref() {
            if control
                .status()
                .is_some_and(|s| s.state == RecorderState::Recording)
            {
                if let Err(err) = self.stop() {
                    log::error!("recorder: finishing the recording: {err}");
                }
            }
        }
    }
}
