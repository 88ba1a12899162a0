//! The live recorder: a writer thread behind a bounded queue.
//!
//! The publishing path calls [`RecorderHandle::record`], a non-blocking `try_send`: a full
//! queue drops the message and counts it, so recording can never stall the simulation timer.
//! On the writer thread, [`writer_loop`] flushes a chunk every `flush_interval_s` (a crash
//! loses at most that much) and rotates files by size or recorded duration; [`file`] creates,
//! writes and finishes each file. On any I/O error the recording stops with the error in
//! [`RecorderStatus`] while the node keeps publishing. [`Recorder::stop`] (and dropping the
//! recorder) drains the queue and finishes the file with its summary and indexes.
//!
//! Who may start and stop a recording, and which topics it holds, is the node's sink's
//! business ([`super::sink::McapSink`]); a [`Recorder`] is one recording.

mod file;
mod writer_loop;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, SyncSender, TrySendError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

use super::profile::TopicSpec;
use super::writer::WriterOptions;
use super::{RecordConfig, RecordError};

pub use file::rotated_path;
use file::{FileSpec, RecordingFile};
use writer_loop::WriterLoop;

/// A recorded topic: its position in the topic list the [`Recorder`] was started with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicKey(pub u16);

/// Where a recorder is in its life.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RecorderState {
    /// Writing.
    Recording,
    /// Finished cleanly.
    Stopped,
    /// Stopped by an error (the message says which file and why).
    Failed(String),
}

/// A snapshot for the `status` topic.
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderStatus {
    pub state: RecorderState,
    /// The file being written (or last written).
    pub path: PathBuf,
    /// Messages handed to the writer thread so far.
    pub messages_queued: u64,
    /// Messages written to files so far.
    pub messages_written: u64,
    /// Messages dropped because the queue was full.
    pub messages_dropped: u64,
}

/// What a finished recording holds.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordingSummary {
    /// Files written, in order (more than one after rotation).
    pub files: Vec<PathBuf>,
    /// Messages written in all files.
    pub messages: u64,
    /// Messages per fully qualified topic, all files together.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// Messages dropped at the queue.
    pub dropped: u64,
}

/// One message on its way to the writer thread.
struct Message {
    topic: TopicKey,
    log_time_ns: u64,
    publish_time_ns: u64,
    /// CDR with its encapsulation header.
    payload: Vec<u8>,
}

enum Command {
    Message(Message),
    Stop,
}

/// What the handle and the writer thread share.
struct Shared {
    /// False once the writer thread has ended (stopped or failed).
    active: AtomicBool,
    queued: AtomicU64,
    written: AtomicU64,
    dropped: AtomicU64,
    state: Mutex<RecorderState>,
    /// The file being written now (changes at each rotation).
    path: Mutex<PathBuf>,
}

/// The cheap, cloneable side of a recorder that the publishing path holds.
#[derive(Clone)]
pub struct RecorderHandle {
    tx: SyncSender<Command>,
    shared: Arc<Shared>,
    topics: Arc<Vec<String>>,
}

impl RecorderHandle {
    /// The key of a recorded topic (fully qualified name, or a relative name matching its
    /// trailing segments); `None` if the topic is not recorded. A name lookup, for callers
    /// that know topics by name: look a key up once per topic, not per message (the node's
    /// sink knows its keys from the start: [`super::recorded_topics`]).
    pub fn key(&self, topic: &str) -> Option<TopicKey> {
        self.topics
            .iter()
            .position(|t| t == topic || super::topic_matches(t, topic))
            .map(|i| TopicKey(i as u16))
    }

    /// Queues one message without blocking. `payload` is CDR with its encapsulation header.
    /// Returns false if it was not queued (queue full: counted as a drop; recorder stopped or
    /// failed: not counted).
    pub fn record(
        &self,
        topic: TopicKey,
        log_time_ns: u64,
        publish_time_ns: u64,
        payload: Vec<u8>,
    ) -> bool {
        let message = Message {
            topic,
            log_time_ns,
            publish_time_ns,
            payload,
        };
        match self.tx.try_send(Command::Message(message)) {
            Ok(()) => {
                self.shared.queued.fetch_add(1, Ordering::Relaxed);
                true
            }
            Err(TrySendError::Full(_)) => {
                self.shared.dropped.fetch_add(1, Ordering::Relaxed);
                false
            }
            Err(TrySendError::Disconnected(_)) => false,
        }
    }

    /// Whether the writer thread is still taking messages (cheap: one atomic load).
    pub fn is_active(&self) -> bool {
        self.shared.active.load(Ordering::Acquire)
    }

    /// The current state and counters.
    pub fn status(&self) -> RecorderStatus {
        RecorderStatus {
            state: self.shared.state.lock().expect("poisoned").clone(),
            path: self.shared.path.lock().expect("poisoned").clone(),
            messages_queued: self.shared.queued.load(Ordering::Relaxed),
            messages_written: self.shared.written.load(Ordering::Relaxed),
            messages_dropped: self.shared.dropped.load(Ordering::Relaxed),
        }
    }
}

/// Options of one recording, derived from [`RecordConfig`].
#[derive(Debug, Clone, PartialEq)]
pub struct RecorderOptions {
    pub writer: WriterOptions,
    pub queue_depth: usize,
    pub flush_interval: Duration,
    /// 0: no limit.
    pub max_bag_size_bytes: u64,
    /// 0: no limit.
    pub max_bag_duration_ns: u64,
    /// Replace existing files atomically instead of refusing them (see [`output`]).
    pub overwrite: bool,
}

impl RecorderOptions {
    /// Options from a checked configuration section.
    pub fn from_config(config: &RecordConfig) -> Result<Self, RecordError> {
        config.check()?;
        Ok(Self {
            writer: WriterOptions {
                compression: config.compression,
                chunk_size_bytes: config.chunk_size_bytes,
            },
            queue_depth: config.queue_depth,
            flush_interval: Duration::from_secs_f64(config.flush_interval_s),
            max_bag_size_bytes: config.max_bag_size_bytes,
            max_bag_duration_ns: (config.max_bag_duration_s * 1e9) as u64,
            overwrite: config.overwrite,
        })
    }
}

/// A running recording: owns the writer thread.
pub struct Recorder {
    handle: RecorderHandle,
    thread: Option<JoinHandle<Result<RecordingSummary, RecordError>>>,
    path: PathBuf,
}

impl Recorder {
    /// Creates `path`, writes header, schemas, channels and the run `metadata` record, and
    /// starts the writer thread. Fails synchronously if the file cannot be created or written.
    pub fn start(
        path: &Path,
        topics: Vec<TopicSpec>,
        metadata: BTreeMap<String, String>,
        options: RecorderOptions,
    ) -> Result<Self, RecordError> {
        let spec = FileSpec {
            topics,
            metadata,
            writer: options.writer,
            overwrite: options.overwrite,
        };
        let first = RecordingFile::open(path, &spec, 0)?;
        let (tx, rx) = mpsc::sync_channel(options.queue_depth);
        let shared = Arc::new(Shared {
            active: AtomicBool::new(true),
            queued: AtomicU64::new(0),
            written: AtomicU64::new(0),
            dropped: AtomicU64::new(0),
            state: Mutex::new(RecorderState::Recording),
            path: Mutex::new(path.to_path_buf()),
        });
        let handle = RecorderHandle {
            tx,
            shared: shared.clone(),
            topics: Arc::new(spec.topics.iter().map(|t| t.topic.clone()).collect()),
        };
        let writer = WriterLoop::new(path.to_path_buf(), spec, &options, shared.clone());
        let thread = std::thread::Builder::new()
            .name("sh_cardio-recorder".into())
            .spawn(move || {
                let result = writer.run(first, rx);
                let final_state = match &result {
                    Ok(_) => RecorderState::Stopped,
                    Err(err) => {
                        log::error!("recording stopped: {err}");
                        RecorderState::Failed(err.to_string())
                    }
                };
                *shared.state.lock().expect("poisoned") = final_state;
                shared.active.store(false, Ordering::Release);
                result.map(|mut summary| {
                    summary.dropped = shared.dropped.load(Ordering::Relaxed);
                    summary
                })
            })
            .map_err(|source| RecordError::Create {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            handle,
            thread: Some(thread),
            path: path.to_path_buf(),
        })
    }

    /// The handle the publishing path uses (clone it to keep it past [`Recorder::stop`]).
    pub fn handle(&self) -> &RecorderHandle {
        &self.handle
    }

    /// The first file of this recording.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes everything queued so far, finishes the file (summary, indexes, footer) and
    /// returns what was recorded, or the error that stopped the recording earlier.
    pub fn stop(mut self) -> Result<RecordingSummary, RecordError> {
        self.stop_inner()
    }

    fn stop_inner(&mut self) -> Result<RecordingSummary, RecordError> {
        let Some(thread) = self.thread.take() else {
            return Err(RecordError::NotRecording);
        };
        // A blocking send: it waits only for the writer thread to take queued messages, and
        // fails at once if the thread already ended (after an error).
        let _ = self.handle.tx.send(Command::Stop);
        thread.join().unwrap_or_else(|_| {
            Err(RecordError::WriterPanicked {
                path: self.path.clone(),
            })
        })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if self.thread.is_some() {
            if let Err(err) = self.stop_inner() {
                log::error!("finishing recording {}: {err}", self.path.display());
            }
        }
    }
}
