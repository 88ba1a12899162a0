//! [`McapSink`]: the recorder as the node's [`MessageSink`], and the recording session: at most
//! one recording at a time, started by `record.path` at start-up or by `start_recording`,
//! stopped by `stop_recording` or at shutdown, and the status the node publishes.
//!
//! The node calls the sink right after each publication, on its simulation task, and owns it
//! (`&mut self`), so the session needs no locks; only the recorder's counters are shared, with
//! its writer thread. Which topics are recorded, and their keys, is decided once when the node
//! advertises its topics ([`RecordedTopics`]).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::ports::{
    MessageSink, PublishedMessage, RecordingStatus, StartError, StopError, TopicInfo,
};

use super::output::{self, Requester};
use super::recorded_topics::RecordedTopics;
use super::recorder::{Recorder, RecorderOptions, RecorderState, RecorderStatus};
use super::{RecordConfig, RecordError};

/// The recorder behind the node's sink hook.
pub struct McapSink {
    config: RecordConfig,
    /// Written into every file (what the configuration's `run_metadata` gives).
    metadata: BTreeMap<String, String>,
    /// What is recorded, set by [`MessageSink::advertise`]; `None` before.
    topics: Option<RecordedTopics>,
    /// The running recording, or one that failed (kept until the next start or stop, so that
    /// `status` shows its error).
    recorder: Option<Recorder>,
    /// The end state of the last recording that was stopped or replaced.
    last: Option<RecorderStatus>,
    /// A start failure (e.g. `record.path` unwritable at startup), shown in `status` until the
    /// next successful start.
    start_error: Option<String>,
}

impl McapSink {
    /// A sink that records per `config` (starting once the node advertises its topics if
    /// `config.path` is set) and writes `metadata` (parameters, preset, seed, program version)
    /// into every file.
    pub fn new(config: RecordConfig, metadata: BTreeMap<String, String>) -> Self {
        Self {
            config,
            metadata,
            topics: None,
            recorder: None,
            last: None,
            start_error: None,
        }
    }

    /// Starts recording to `requested` (a `start_recording` path, confined to
    /// `record.directory`: see [`output`]), or to the operator's `record.path` when `None`.
    fn begin(&mut self, requested: Option<&Path>) -> Result<PathBuf, RecordError> {
        let (requested, requester) = match (requested, self.config.path.as_deref()) {
            (Some(path), _) => (path, Requester::Service),
            (None, Some(path)) => (path, Requester::Operator),
            (None, None) => {
                return Err(RecordError::InvalidConfig {
                    field: "path",
                    value: String::new(),
                    expected: "a file name (request path or record.path)",
                })
            }
        };
        let path = output::resolve(
            requested,
            requester,
            &self.config.directory,
            self.config.confine_service_paths,
        )?;
        if let Some(current) = &self.recorder {
            if current.handle().status().state == RecorderState::Recording {
                return Err(RecordError::AlreadyRecording {
                    path: current.path().to_path_buf(),
                });
            }
        }
        if let Some(failed) = self.recorder.take() {
            // A failed recorder: keep its end state before replacing it.
            self.last = Some(failed.handle().status());
        }
        let specs = self
            .topics
            .as_ref()
            .map(|t| t.specs().to_vec())
            .unwrap_or_default();
        let options = RecorderOptions::from_config(&self.config)?;
        let recorder = Recorder::start(&path, specs, self.metadata.clone(), options)?;
        self.recorder = Some(recorder);
        log::info!("recording to {}", path.display());
        Ok(path)
    }

    /// The running (or last) recording's status; `None` if nothing was ever recorded.
    fn recorder_status(&self) -> Option<RecorderStatus> {
        match &self.recorder {
            Some(recorder) => Some(recorder.handle().status()),
            None => self.last.clone(),
        }
    }
}

impl MessageSink for McapSink {
    fn advertise(&mut self, topics: &[TopicInfo]) {
        self.topics = Some(RecordedTopics::new(topics, &self.config));
        if self.config.path.is_some() {
            if let Err(err) = self.begin(None) {
                log::error!("recorder: {err}; the node keeps publishing without recording");
                self.start_error = Some(err.to_string());
            }
        }
    }

    fn on_message(&mut self, message: PublishedMessage) {
        let Some(handle) = self.recorder.as_ref().map(Recorder::handle) else {
            return;
        };
        if !handle.is_active() {
            return;
        }
        let Some(key) = self
            .topics
            .as_ref()
            .and_then(|t| t.key(message.topic_index))
        else {
            return;
        };
        match message.payload.to_cdr() {
            Ok(payload) => {
                handle.record(key, message.log_time_ns, message.publish_time_ns, payload);
            }
            Err(err) => {
                let topics = self.topics.as_ref().map(RecordedTopics::specs);
                let topic = topics.map_or("?", |t| t[usize::from(key.0)].topic.as_str());
                log::warn!("recorder: cannot serialize a message on {topic}: {err}");
            }
        }
    }

    fn status(&self) -> RecordingStatus {
        let mut out = RecordingStatus::default();
        if let Some(status) = self.recorder_status() {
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

    fn start(&mut self, path: Option<&str>) -> Result<String, StartError> {
        if self.topics.is_none() {
            return Err(StartError::NotSetUp);
        }
        let path = path.filter(|p| !p.trim().is_empty()).map(Path::new);
        match self.begin(path) {
            Ok(path) => {
                self.start_error = None;
                Ok(path.display().to_string())
            }
            Err(err @ (RecordError::AlreadyRecording { .. } | RecordError::PathRefused(_))) => {
                log::warn!("recorder: start_recording refused: {err}");
                Err(StartError::Refused(Box::new(err)))
            }
            Err(err) => {
                log::error!("recorder: {err}; the node keeps publishing without recording");
                self.start_error = Some(err.to_string());
                Err(StartError::Failed(Box::new(err)))
            }
        }
    }

    fn stop(&mut self) -> Result<(String, u64), StopError> {
        if self.topics.is_none() {
            return Err(StopError::NotSetUp);
        }
        let Some(recorder) = self.recorder.take() else {
            return Err(StopError::NotRecording);
        };
        let handle = recorder.handle().clone();
        let result = recorder.stop();
        self.last = Some(handle.status());
        let summary = result.map_err(|err| match err {
            RecordError::NotRecording => StopError::NotRecording,
            other => StopError::Failed(Box::new(other)),
        })?;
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

    fn finish(&mut self) {
        let recording = self
            .recorder_status()
            .is_some_and(|s| s.state == RecorderState::Recording);
        if recording {
            if let Err(err) = self.stop() {
                log::error!("recorder: finishing the recording: {err}");
            }
        }
    }
}
