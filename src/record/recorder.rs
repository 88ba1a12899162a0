//! The live recorder: a writer thread behind a bounded queue.
//!
//! The publishing path calls [`RecorderHandle::record`], a non-blocking `try_send`: a full
//! queue drops the message and counts it, so recording can never stall the simulation timer.
//! The writer thread flushes a chunk every `flush_interval_s` (a crash loses at most that
//! much), rotates files by size or recorded duration, and on any I/O error stops with the error
//! in [`RecorderStatus`] while the node keeps publishing. [`Recorder::stop`] (and dropping the
//! recorder) drains the queue and finishes the file with its summary and indexes.
//!
//! [`RecordingControl`] is the piece the node holds: start/stop by service, one recording at a
//! time, and the hook its publish path calls.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, Mutex, RwLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::output::{self, OutputFile, Requester};
use super::profile::{QosLayout, TopicSpec, ROSBAG2_METADATA_NAME};
use super::writer::{ChannelId, Ros2Writer, WriterOptions, RUN_METADATA_NAME};
use super::{RecordConfig, RecordError};

/// Index of a topic registered with a [`Recorder`] (position in its topic list).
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

enum Command {
    Message {
        topic: TopicKey,
        log_time_ns: u64,
        publish_time_ns: u64,
        payload: Vec<u8>,
    },
    Stop,
}

struct Shared {
    /// False once the writer thread has ended (stopped or failed).
    active: AtomicBool,
    queued: AtomicU64,
    written: AtomicU64,
    dropped: AtomicU64,
    state: Mutex<RecorderState>,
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
    /// trailing segments); `None` if the topic is not recorded.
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
        match self.tx.try_send(Command::Message {
            topic,
            log_time_ns,
            publish_time_ns,
            payload,
        }) {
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

/// The file written after `index` rotations: `index` 0 is `base` itself, then
/// `stem_1.ext`, `stem_2.ext`, … beside it.
pub fn rotated_path(base: &Path, index: u32) -> PathBuf {
    if index == 0 {
        return base.to_path_buf();
    }
    let stem = base
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "recording".into());
    let name = match base.extension() {
        Some(ext) => format!("{stem}_{index}.{}", ext.to_string_lossy()),
        None => format!("{stem}_{index}"),
    };
    base.with_file_name(name)
}

type FileWriter = Ros2Writer<SizedFile>;

/// A buffered file that counts its own length for size-based rotation.
struct SizedFile {
    inner: BufWriter<File>,
    position: u64,
    len: Arc<AtomicU64>,
}

impl Write for SizedFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.position += n as u64;
        self.len.fetch_max(self.position, Ordering::Relaxed);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl Seek for SizedFile {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.position = self.inner.seek(pos)?;
        Ok(self.position)
    }
    fn stream_position(&mut self) -> std::io::Result<u64> {
        Ok(self.position)
    }
}

/// One open output file with its topics registered.
struct OpenFile {
    /// Where the file goes when finished, and where it is written meanwhile
    /// ([`OutputFile::writing`]: its path, or its temporary name in overwrite mode).
    output: OutputFile,
    writer: FileWriter,
    channels: Vec<ChannelId>,
    len: Arc<AtomicU64>,
    first_log_time_ns: Option<u64>,
}

fn open_file(
    path: &Path,
    topics: &[TopicSpec],
    metadata: &BTreeMap<String, String>,
    options: &WriterOptions,
    split_index: u32,
    overwrite: bool,
) -> Result<OpenFile, RecordError> {
    let (file, output) = output::create(path, overwrite)?;
    let path = &output.writing().to_path_buf();
    let len = Arc::new(AtomicU64::new(0));
    let sink = SizedFile {
        inner: BufWriter::with_capacity(64 * 1024, file),
        position: 0,
        len: len.clone(),
    };
    let write_err = |source| RecordError::Write {
        path: path.to_path_buf(),
        source,
    };
    let mut writer = Ros2Writer::new(sink, *options).map_err(write_err)?;
    let mut channels = Vec::with_capacity(topics.len());
    for spec in topics {
        channels.push(writer.add_topic(spec).map_err(write_err)?);
    }
    let mut metadata = metadata.clone();
    metadata.insert("split_index".into(), split_index.to_string());
    writer
        .write_metadata(RUN_METADATA_NAME, &metadata)
        .map_err(write_err)?;
    if topics.iter().any(|t| t.qos_layout == QosLayout::Humble) {
        // Tells newer rosbag2 to read the integer QoS layout (see ROSBAG2_METADATA_NAME).
        writer
            .write_metadata(
                ROSBAG2_METADATA_NAME,
                &BTreeMap::from([("ROS_DISTRO".to_string(), "humble".to_string())]),
            )
            .map_err(write_err)?;
    }
    // Put header, schemas, channels and metadata on disk now: a path that accepts create()
    // but not writes (a full disk, /proc) fails here, synchronously, for the caller.
    writer.flush().map_err(write_err)?;
    Ok(OpenFile {
        output,
        writer,
        channels,
        len,
        first_log_time_ns: None,
    })
}

fn finish_file(file: OpenFile) -> Result<(PathBuf, super::writer::WriterStats), RecordError> {
    let OpenFile { output, writer, .. } = file;
    let path = output.writing().to_path_buf();
    let (sink, stats) = writer.finish().map_err(|source| RecordError::Write {
        path: path.clone(),
        source,
    })?;
    let file = sink.inner.into_inner().map_err(|err| RecordError::Write {
        path: path.clone(),
        source: mcap::McapError::Io(err.into_error()),
    })?;
    if output.temporary.is_some() {
        // Overwrite mode: the old file is replaced only by a complete new one that is on the
        // device, so a crash at any point leaves one or the other whole.
        let replace = file.sync_all().and_then(|()| output.commit());
        replace.map_err(|err| RecordError::Write {
            path: path.clone(),
            source: mcap::McapError::Io(err),
        })?;
        return Ok((output.path, stats));
    }
    // The file is complete in the page cache now (a crash of this process loses nothing);
    // forcing it to the device can take long on a busy disk, so it happens off the caller's
    // path (`stop_recording` runs on the node's simulation task).
    let sync_path = path.clone();
    let _ = std::thread::Builder::new()
        .name("sh_cardio-fsync".into())
        .spawn(move || {
            if let Err(err) = file.sync_all() {
                log::warn!("fsync of {}: {err}", sync_path.display());
            }
        });
    Ok((path, stats))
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
        let first = open_file(
            path,
            &topics,
            &metadata,
            &options.writer,
            0,
            options.overwrite,
        )?;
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
            topics: Arc::new(topics.iter().map(|t| t.topic.clone()).collect()),
        };
        let base = path.to_path_buf();
        let thread = std::thread::Builder::new()
            .name("sh_cardio-recorder".into())
            .spawn(move || {
                let result = run_writer(first, rx, &base, &topics, &metadata, &options, &shared);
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

    /// The handle the publishing path uses.
    pub fn handle(&self) -> RecorderHandle {
        self.handle.clone()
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

fn run_writer(
    first: OpenFile,
    rx: mpsc::Receiver<Command>,
    base: &Path,
    topics: &[TopicSpec],
    metadata: &BTreeMap<String, String>,
    options: &RecorderOptions,
    shared: &Shared,
) -> Result<RecordingSummary, RecordError> {
    let mut summary = RecordingSummary {
        files: Vec::new(),
        messages: 0,
        messages_per_topic: topics.iter().map(|t| (t.topic.clone(), 0)).collect(),
        dropped: 0,
    };
    let mut file = first;
    let mut split_index = 0u32;
    let mut dirty = false;
    let mut next_flush = Instant::now() + options.flush_interval;
    let absorb = |summary: &mut RecordingSummary,
                  (path, stats): (PathBuf, super::writer::WriterStats)| {
        summary.files.push(path);
        summary.messages += stats.messages;
        for (topic, n) in stats.messages_per_topic {
            *summary.messages_per_topic.entry(topic).or_insert(0) += n;
        }
    };
    loop {
        let timeout = next_flush.saturating_duration_since(Instant::now());
        let command = match rx.recv_timeout(timeout) {
            Ok(command) => Some(command),
            Err(RecvTimeoutError::Timeout) => None,
            Err(RecvTimeoutError::Disconnected) => Some(Command::Stop),
        };
        match command {
            Some(Command::Message {
                topic,
                log_time_ns,
                publish_time_ns,
                payload,
            }) => {
                let Some(&channel) = file.channels.get(topic.0 as usize) else {
                    continue;
                };
                let rotate_for_duration = options.max_bag_duration_ns > 0
                    && file.first_log_time_ns.is_some_and(|t0| {
                        log_time_ns.saturating_sub(t0) >= options.max_bag_duration_ns
                    });
                if rotate_for_duration {
                    split_index += 1;
                    file = rotate(
                        file,
                        base,
                        split_index,
                        topics,
                        metadata,
                        options,
                        shared,
                        &mut summary,
                        absorb,
                    )?;
                }
                let write = file
                    .writer
                    .write(channel, log_time_ns, publish_time_ns, &payload);
                if let Err(source) = write {
                    return Err(RecordError::Write {
                        path: file.output.writing().to_path_buf(),
                        source,
                    });
                }
                file.first_log_time_ns.get_or_insert(log_time_ns);
                shared.written.fetch_add(1, Ordering::Relaxed);
                dirty = true;
                if options.max_bag_size_bytes > 0
                    && file.len.load(Ordering::Relaxed) >= options.max_bag_size_bytes
                {
                    split_index += 1;
                    file = rotate(
                        file,
                        base,
                        split_index,
                        topics,
                        metadata,
                        options,
                        shared,
                        &mut summary,
                        absorb,
                    )?;
                    dirty = false;
                }
            }
            Some(Command::Stop) => {
                absorb(&mut summary, finish_file(file)?);
                return Ok(summary);
            }
            None => {}
        }
        if Instant::now() >= next_flush {
            if dirty {
                file.writer.flush().map_err(|source| RecordError::Write {
                    path: file.output.writing().to_path_buf(),
                    source,
                })?;
                dirty = false;
            }
            next_flush = Instant::now() + options.flush_interval;
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn rotate(
    file: OpenFile,
    base: &Path,
    split_index: u32,
    topics: &[TopicSpec],
    metadata: &BTreeMap<String, String>,
    options: &RecorderOptions,
    shared: &Shared,
    summary: &mut RecordingSummary,
    absorb: impl Fn(&mut RecordingSummary, (PathBuf, super::writer::WriterStats)),
) -> Result<OpenFile, RecordError> {
    absorb(summary, finish_file(file)?);
    let path = rotated_path(base, split_index);
    let next = open_file(
        &path,
        topics,
        metadata,
        &options.writer,
        split_index,
        options.overwrite,
    )?;
    log::info!("recording continues in {}", path.display());
    *shared.path.lock().expect("poisoned") = path;
    Ok(next)
}

/// What the node holds: at most one recording at a time, started and stopped by config,
/// command line or service, and the hook its publish path calls.
pub struct RecordingControl {
    topics: Vec<TopicSpec>,
    metadata: BTreeMap<String, String>,
    config: RecordConfig,
    recorder: Mutex<Option<Recorder>>,
    handle: RwLock<Option<RecorderHandle>>,
    last: Mutex<Option<RecorderStatus>>,
}

impl RecordingControl {
    /// A control for the node's `topics` (all it publishes; `config.topics` selects which are
    /// recorded) and the run `metadata` written into each file.
    pub fn new(
        topics: Vec<TopicSpec>,
        metadata: BTreeMap<String, String>,
        config: RecordConfig,
    ) -> Self {
        Self {
            topics,
            metadata,
            config,
            recorder: Mutex::new(None),
            handle: RwLock::new(None),
            last: Mutex::new(None),
        }
    }

    /// Starts recording to `requested` (a `start_recording` path, confined to
    /// `record.directory`: see [`output`]), or to the operator's `record.path` when `None`.
    pub fn start(&self, requested: Option<&Path>) -> Result<PathBuf, RecordError> {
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
        let mut slot = self.recorder.lock().expect("poisoned");
        if let Some(current) = slot.as_ref() {
            if current.handle.status().state == RecorderState::Recording {
                return Err(RecordError::AlreadyRecording {
                    path: current.path().to_path_buf(),
                });
            }
        }
        if let Some(old) = slot.take() {
            // A failed recorder: collect its end state before replacing it.
            *self.last.lock().expect("poisoned") = Some(old.handle.status());
            drop(old);
        }
        let topics: Vec<TopicSpec> = self
            .topics
            .iter()
            .filter(|t| self.config.selects(&t.topic))
            .map(|t| TopicSpec {
                qos_layout: self.config.qos_layout,
                ..t.clone()
            })
            .collect();
        let options = RecorderOptions::from_config(&self.config)?;
        let recorder = Recorder::start(&path, topics, self.metadata.clone(), options)?;
        *self.handle.write().expect("poisoned") = Some(recorder.handle());
        *slot = Some(recorder);
        log::info!("recording to {}", path.display());
        Ok(path)
    }

    /// Stops the running recording and returns its summary.
    pub fn stop(&self) -> Result<RecordingSummary, RecordError> {
        let recorder = self.recorder.lock().expect("poisoned").take();
        let handle = self.handle.write().expect("poisoned").take();
        let Some(recorder) = recorder else {
            return Err(RecordError::NotRecording);
        };
        let result = recorder.stop();
        if let Some(handle) = handle {
            *self.last.lock().expect("poisoned") = Some(handle.status());
        }
        result
    }

    /// The publish-path hook: records `payload` (CDR with header) on `topic` if a recording is
    /// running and selects it. Never blocks on the writer.
    pub fn record(&self, topic: &str, log_time_ns: u64, publish_time_ns: u64, payload: Vec<u8>) {
        let guard = self.handle.read().expect("poisoned");
        if let Some(handle) = guard.as_ref() {
            if let Some(key) = handle.key(topic) {
                handle.record(key, log_time_ns, publish_time_ns, payload);
            }
        }
    }

    /// Whether a recording is running (so the caller can skip serializing).
    pub fn is_recording(&self) -> bool {
        self.handle
            .read()
            .expect("poisoned")
            .as_ref()
            .is_some_and(RecorderHandle::is_active)
    }

    /// The running (or last) recording's status; `None` if nothing was ever recorded.
    pub fn status(&self) -> Option<RecorderStatus> {
        if let Some(handle) = self.handle.read().expect("poisoned").as_ref() {
            return Some(handle.status());
        }
        self.last.lock().expect("poisoned").clone()
    }
}

impl Drop for RecordingControl {
    fn drop(&mut self) {
        if let Ok(summary) = self.stop() {
            log::info!(
                "recording finished: {} messages in {:?}",
                summary.messages,
                summary.files
            );
        }
    }
}
