//! The hook through which every message the node publishes can also go somewhere else (the
//! MCAP recorder of `crate::record`). The simulation task calls the sink right after each
//! publication, so a sink must never block: queue and return.

use super::message::PublishedMessage;
use super::topic::TopicInfo;

/// What a recorder reports for `status`.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RecordingStatus {
    /// Writing now.
    pub recording: bool,
    /// File being written.
    pub path: String,
    /// Messages written since the recording started.
    pub recorded_messages: u64,
    /// Messages dropped because the queue was full.
    pub dropped_messages: u64,
    /// Last error, empty if none.
    pub error: String,
}

/// An error of the sink behind the port, kept whole as the source of [`StartError`] and
/// [`StopError`] (this module cannot name the recorder's own error type: the recorder depends
/// on it, not the other way round).
pub type SinkError = Box<dyn std::error::Error + Send + Sync>;

/// Why `start_recording` did not start a recording. The texts are the service's reply.
#[derive(Debug, thiserror::Error)]
pub enum StartError {
    /// The node runs without a recorder.
    #[error("this node has no recorder")]
    NoRecorder,
    /// The sink has not been told the node's topics yet ([`MessageSink::advertise`] comes
    /// first); ask again once the node runs.
    #[error("the recorder has not been set up yet")]
    NotSetUp,
    /// The request was refused before anything changed (already recording, a path that is
    /// taken or outside the recording directory): the caller may ask again differently.
    #[error(transparent)]
    Refused(SinkError),
    /// The recording could not be started (the file could not be created or written); the node
    /// keeps publishing and the sink's status shows this until a recording starts.
    #[error(transparent)]
    Failed(SinkError),
}

/// Why `stop_recording` did not finish a recording.
#[derive(Debug, thiserror::Error)]
pub enum StopError {
    /// The node runs without a recorder.
    #[error("this node has no recorder")]
    NoRecorder,
    /// The sink has not been told the node's topics yet.
    #[error("the recorder has not been set up yet")]
    NotSetUp,
    /// Nothing is being recorded.
    #[error("not recording")]
    NotRecording,
    /// The recording had already stopped on an error (disk full, I/O error), or could not be
    /// finished: its files hold what was flushed before.
    #[error(transparent)]
    Failed(SinkError),
}

/// A consumer of everything the node publishes. All methods are called from the simulation
/// task and must return quickly.
pub trait MessageSink: Send {
    /// The node's topics, once, before the first message.
    fn advertise(&mut self, topics: &[TopicInfo]);
    /// One published message. Must not block.
    fn on_message(&mut self, message: PublishedMessage);
    /// Whether a message on topic `topic_index` would be used now (a sink beside another may
    /// then skip the copy): `true` unless the sink knows better (the live view while nobody
    /// watches that topic).
    fn wants(&self, topic_index: usize) -> bool {
        let _ = topic_index;
        true
    }
    /// State for `status`.
    fn status(&self) -> RecordingStatus {
        RecordingStatus::default()
    }
    /// The `start_recording` service: start writing to `path` (or the configured path).
    /// Returns the path being written.
    fn start(&mut self, path: Option<&str>) -> Result<String, StartError> {
        let _ = path;
        Err(StartError::NoRecorder)
    }
    /// The `stop_recording` service: finish the file. Returns its path and message count.
    fn stop(&mut self) -> Result<(String, u64), StopError> {
        Err(StopError::NoRecorder)
    }
    /// Shutdown: finish whatever is open.
    fn finish(&mut self) {}
}

/// A sink that keeps every message in memory, shared with the caller (tests, benchmarks).
#[derive(Debug, Clone, Default)]
pub struct MemorySink {
    inner: std::sync::Arc<std::sync::Mutex<MemorySinkState>>,
}

/// What a [`MemorySink`] saw.
#[derive(Debug, Clone, Default)]
pub struct MemorySinkState {
    /// From `advertise`.
    pub topics: Vec<TopicInfo>,
    /// Every message, in order.
    pub messages: Vec<PublishedMessage>,
    /// Whether `finish` was called.
    pub finished: bool,
}

impl MemorySink {
    /// A snapshot of what the sink saw so far.
    pub fn snapshot(&self) -> MemorySinkState {
        self.inner.lock().expect("memory sink lock").clone()
    }
}

impl MessageSink for MemorySink {
    fn advertise(&mut self, topics: &[TopicInfo]) {
        self.inner.lock().expect("memory sink lock").topics = topics.to_vec();
    }
    fn on_message(&mut self, message: PublishedMessage) {
        self.inner
            .lock()
            .expect("memory sink lock")
            .messages
            .push(message);
    }
    fn finish(&mut self) {
        self.inner.lock().expect("memory sink lock").finished = true;
    }
}
