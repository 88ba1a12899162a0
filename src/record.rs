//! The MCAP recorder (ROS 2 profile) and the tools that read its files back.
//!
//! A recording is an [MCAP](https://mcap.dev/spec) file that follows the ROS 2 profile, so
//! `ros2 bag`, Foxglove, the `mcap` CLI, `mcap-ros2-support` and `rosbags` read it unchanged:
//! header profile `ros2`; one schema per message type with encoding `ros2msg` holding the full
//! concatenated `.msg` definition; channels with message encoding `cdr` and the
//! `offered_qos_profiles` metadata rosbag2 writes; payloads are CDR with the 4-byte
//! encapsulation header; zstd-compressed chunks.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`profile`] | what makes a file a ROS 2 MCAP: topic specs, QoS YAML, library string, CDR framing |
//! | [`writer`] | [`writer::Ros2Writer`], a sans-thread writer generic over `W: Write + Seek` |
//! | [`output`] | where a recording may be written: service paths confined, existing files never replaced by accident |
//! | [`recorder`] | [`recorder::Recorder`]: one recording, a writer thread behind a bounded queue (its loop: timed flushes, rotation, failure state; its files: create, write, finish, fsync) |
//! | [`recorded_topics`] | which of the node's topics a recording holds, and their keys, decided once when the node advertises them |
//! | [`scan`] | a linear, truncation-tolerant reader of MCAP records (the base of `info`, `recover`, `export`, `replay`) |
//! | [`recover`] | `sh_cardio mcap recover`: rebuild an indexed file from a damaged one |
//! | [`info`] | `sh_cardio mcap info`: topics, counts, time range |
//! | [`export`] | `sh_cardio export --csv`: one CSV per topic from the typed message mirrors |
//! | [`export_waveforms`] | `sh_cardio export --wfdb/--edf`: a recording as a WFDB record and/or an EDF+ file (the ECG at its rate, pressure, R-peak annotations) |
//! | [`atomic_file`] | output files of the repair tools that appear only when complete, and the file-identity test against the input |
//! | [`sink`] | [`sink::McapSink`]: the recording session behind the node's `MessageSink` hook and recording services (one recording at a time, its status) |
//!
//! Recording never blocks the simulation: the caller hands a serialized message to
//! [`recorder::RecorderHandle::record`], which is a non-blocking `try_send`; a full queue is a
//! counted drop, never a wait.

pub mod atomic_file;
pub mod export;
pub mod export_waveforms;
pub mod info;
pub mod output;
pub mod profile;
pub mod recorded_topics;
pub mod recorder;
pub mod recover;
pub mod scan;
pub mod sink;
pub mod writer;

use std::path::PathBuf;

pub use profile::{QosDurability, QosLayout, QosProfile, QosReliability, TopicSpec};
pub use recorder::{Recorder, RecorderHandle, RecorderState, RecorderStatus, RecordingSummary};
pub use writer::Ros2Writer;

/// Chunk compression of a recording.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Compression {
    /// zstd (what rosbag2's MCAP plugin writes by default, the ROS 2 profile's usual choice).
    #[default]
    Zstd,
    /// lz4: faster, larger.
    Lz4,
    /// Uncompressed chunks.
    None,
}

/// The `record:` section of the configuration file.
///
/// Every field has a default, so an empty section (or none) means "do not record at start,
/// record every topic when asked to".
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordConfig {
    /// File to record to from the start of the run (`--record FILE` sets it). `None`: recording
    /// starts only through the `start_recording` service.
    pub path: Option<PathBuf>,
    /// Topics to record, relative (`blood_pressure`) or absolute (`/ns/blood_pressure`) names.
    /// Empty: every topic the node publishes.
    pub topics: Vec<String>,
    /// Start a new file once the current one reaches this many bytes (rosbag2's
    /// `--max-bag-size`). 0: no size limit.
    pub max_bag_size_bytes: u64,
    /// Start a new file once the current one spans this much recorded time, in seconds
    /// (rosbag2's `--max-bag-duration`). 0: no duration limit.
    pub max_bag_duration_s: f64,
    /// Messages the queue between the publishing path and the writer thread holds. When it is
    /// full a message is dropped and counted (reported in `status`), so the timer never waits.
    pub queue_depth: usize,
    /// Seconds between forced chunk flushes: the most data a crash or SIGKILL can lose.
    pub flush_interval_s: f64,
    /// Target uncompressed chunk size in bytes; a chunk also ends at every flush.
    pub chunk_size_bytes: u64,
    /// Chunk compression.
    pub compression: Compression,
    /// Layout of the `offered_qos_profiles` channel metadata: `humble` (rmw enum integers, read
    /// by every rosbag2 and by rosbags) or `jazzy` (policy names, rosbag2 metadata version 9).
    pub qos_layout: QosLayout,
    /// The directory `start_recording` paths are resolved in and confined to (any peer on the
    /// domain may call the service). Default: the working directory.
    pub directory: PathBuf,
    /// Whether `start_recording` paths must stay inside [`Self::directory`]. Turn off only on a
    /// domain whose every participant you trust.
    pub confine_service_paths: bool,
    /// Replace an existing file at the recording path, atomically (written beside it, renamed
    /// over it when finished). Off: an existing file or symlink is refused.
    pub overwrite: bool,
}

/// Upper bounds of the recorder's sizes and counts, each with its reason.
pub mod limits {
    /// Queue slots [messages]: the queue is allocated up front, and at the node's ≈ 400
    /// messages per second at 100 Hz this holds 40 minutes of backlog (≈ 0.3 GB at most).
    pub const MAX_QUEUE_DEPTH: usize = 1 << 20;
    /// Chunk size [bytes]: a chunk is built in memory before it is compressed and written.
    pub const MAX_CHUNK_SIZE_BYTES: u64 = 64 * 1024 * 1024;
    /// Entries in `record.topics`: the node publishes five topics.
    pub const MAX_TOPICS: usize = 64;
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self {
            path: None,
            topics: Vec::new(),
            max_bag_size_bytes: 0,
            max_bag_duration_s: 0.0,
            queue_depth: 8192,
            flush_interval_s: 0.5,
            chunk_size_bytes: 256 * 1024,
            compression: Compression::Zstd,
            qos_layout: QosLayout::Humble,
            directory: PathBuf::from("."),
            confine_service_paths: true,
            overwrite: false,
        }
    }
}

impl RecordConfig {
    /// Checks the values without side effects; the error names the field, value and range.
    pub fn check(&self) -> Result<(), RecordError> {
        if !(1..=limits::MAX_QUEUE_DEPTH).contains(&self.queue_depth) {
            return Err(RecordError::InvalidConfig {
                field: "record.queue_depth",
                value: self.queue_depth.to_string(),
                expected: "1 ..= 1048576 messages (the queue is allocated up front)",
            });
        }
        if self.topics.len() > limits::MAX_TOPICS {
            return Err(RecordError::InvalidConfig {
                field: "record.topics",
                value: format!("{} entries", self.topics.len()),
                expected: "at most 64 entries (the node publishes five topics)",
            });
        }
        if !(self.flush_interval_s.is_finite()
            && self.flush_interval_s > 0.0
            && self.flush_interval_s <= 60.0)
        {
            return Err(RecordError::InvalidConfig {
                field: "record.flush_interval_s",
                value: self.flush_interval_s.to_string(),
                expected: "a number of seconds in (0, 60]",
            });
        }
        if !(self.max_bag_duration_s.is_finite() && self.max_bag_duration_s >= 0.0) {
            return Err(RecordError::InvalidConfig {
                field: "record.max_bag_duration_s",
                value: self.max_bag_duration_s.to_string(),
                expected: "0 (no limit) or a positive number of seconds",
            });
        }
        if !(1..=limits::MAX_CHUNK_SIZE_BYTES).contains(&self.chunk_size_bytes) {
            return Err(RecordError::InvalidConfig {
                field: "record.chunk_size_bytes",
                value: self.chunk_size_bytes.to_string(),
                expected: "1 ..= 67108864 bytes (a chunk is built in memory)",
            });
        }
        Ok(())
    }

    /// Whether `topic` (a fully qualified name such as `/ns/blood_pressure`) is selected by
    /// [`Self::topics`]. An entry matches the full name or its trailing segments.
    pub fn selects(&self, topic: &str) -> bool {
        if self.topics.is_empty() {
            return true;
        }
        self.topics.iter().any(|entry| topic_matches(topic, entry))
    }
}

/// Whether the fully qualified `topic` is named by `entry` (absolute: equal; relative: equal to
/// its trailing segments, so `blood_pressure` matches `/ns/blood_pressure`).
pub fn topic_matches(topic: &str, entry: &str) -> bool {
    if entry.starts_with('/') {
        return topic == entry;
    }
    let topic = topic.trim_start_matches('/');
    topic == entry
        || (topic.len() > entry.len()
            && topic.ends_with(entry)
            && topic.as_bytes()[topic.len() - entry.len() - 1] == b'/')
}

/// Why recording could not start or stopped. Every variant names the file it concerns.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// A configuration value is out of range. Not recoverable without a new value.
    #[error("{field} = {value}: expected {expected}")]
    InvalidConfig {
        field: &'static str,
        value: String,
        expected: &'static str,
    },
    /// The output file could not be created (missing directory, permissions, read-only or
    /// pseudo file system). Recording does not start; the node keeps publishing.
    #[error("cannot create recording {path}: {source}")]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Writing failed (disk full, I/O error). The recorder stops; the file holds what was
    /// flushed before and can be repaired with `sh_cardio mcap recover`.
    #[error("writing recording {path} failed: {source}")]
    Write {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },
    /// The path was refused before anything was created (it exists, or a `start_recording`
    /// path leaves the recording directory). Nothing was written; ask again with another path.
    #[error(transparent)]
    PathRefused(#[from] output::PathRefusal),
    /// A message names a topic that was not registered with the recorder.
    #[error("topic {topic} is not registered with the recorder (registered: {registered})")]
    UnknownTopic { topic: String, registered: String },
    /// `start_recording` while a recording is running.
    #[error("already recording to {path}")]
    AlreadyRecording { path: PathBuf },
    /// `stop_recording` while nothing is being recorded.
    #[error("not recording")]
    NotRecording,
    /// The writer thread panicked; the file is as it was last flushed.
    #[error("the recorder's writer thread for {path} panicked")]
    WriterPanicked { path: PathBuf },
}

/// The program's identity as written into every recording's header `library` field.
pub fn library_string() -> String {
    format!(
        "sh_cardio {} (mcap-rs {})",
        env!("CARGO_PKG_VERSION"),
        mcap::VERSION
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_entries_match_trailing_segments_only() {
        assert!(topic_matches("/blood_pressure", "blood_pressure"));
        assert!(topic_matches("/ns/blood_pressure", "blood_pressure"));
        assert!(!topic_matches("/ns/xblood_pressure", "blood_pressure"));
        assert!(topic_matches("/ns/blood_pressure", "/ns/blood_pressure"));
        assert!(!topic_matches("/ns/blood_pressure", "/blood_pressure"));
    }

    #[test]
    fn default_config_is_valid_and_selects_everything() {
        let config = RecordConfig::default();
        config.check().unwrap();
        assert!(config.selects("/anything"));
    }

    #[test]
    fn zero_queue_depth_is_refused_with_the_field_name() {
        let config = RecordConfig {
            queue_depth: 0,
            ..RecordConfig::default()
        };
        let err = config.check().unwrap_err().to_string();
        assert!(err.contains("record.queue_depth"), "{err}");
    }

    #[test]
    fn config_round_trips_through_yaml_and_refuses_unknown_keys() {
        let config = RecordConfig {
            path: Some("x.mcap".into()),
            topics: vec!["heartbeat".into()],
            ..RecordConfig::default()
        };
        let text = serde_yaml::to_string(&config).unwrap();
        let back: RecordConfig = serde_yaml::from_str(&text).unwrap();
        assert_eq!(back, config);
        assert!(serde_yaml::from_str::<RecordConfig>("bogus: 1").is_err());
    }
}
