//! One file of a recording: created without destroying anything ([`super::super::output`]),
//! opened with header, schemas, channels and the run metadata already on disk, written by
//! [`TopicKey`], and finished with its summary and indexes, then made durable.
//!
//! Nothing here knows about threads, queues or rotation policy: the writer loop decides when a
//! file ends, this module only how.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use super::super::output::{self, OutputFile};
use super::super::profile::{QosLayout, TopicSpec, ROSBAG2_METADATA_NAME};
use super::super::writer::{ChannelId, Ros2Writer, WriterOptions, WriterStats, RUN_METADATA_NAME};
use super::super::RecordError;
use super::TopicKey;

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

/// What every file of one recording is opened with.
pub(super) struct FileSpec {
    /// The recorded topics; a [`TopicKey`] is a position in this list.
    pub topics: Vec<TopicSpec>,
    /// The run metadata (each file adds its own `split_index`).
    pub metadata: BTreeMap<String, String>,
    pub writer: WriterOptions,
    /// Replace an existing file atomically instead of refusing it.
    pub overwrite: bool,
}

/// One open output file with its topics registered.
pub(super) struct RecordingFile {
    /// Where the file goes when finished, and where it is written meanwhile
    /// ([`OutputFile::writing`]: its path, or its temporary name in overwrite mode).
    output: OutputFile,
    writer: Ros2Writer<SizedFile>,
    /// MCAP channel by [`TopicKey`].
    channels: Vec<ChannelId>,
    /// Bytes written so far (shared with the [`SizedFile`] inside the writer).
    len: Arc<AtomicU64>,
    first_log_time_ns: Option<u64>,
}

impl RecordingFile {
    /// Creates `path` and writes header, schemas, channels and metadata, flushed: a path that
    /// accepts the creation but not writes (a full disk, /proc) fails here, synchronously.
    pub(super) fn open(
        path: &Path,
        spec: &FileSpec,
        split_index: u32,
    ) -> Result<Self, RecordError> {
        let (file, output) = output::create(path, spec.overwrite)?;
        let writing = output.writing().to_path_buf();
        let write_err = |source| RecordError::Write {
            path: writing.clone(),
            source,
        };
        let len = Arc::new(AtomicU64::new(0));
        let sink = SizedFile {
            inner: BufWriter::with_capacity(64 * 1024, file),
            position: 0,
            len: len.clone(),
        };
        let mut writer = Ros2Writer::new(sink, spec.writer).map_err(write_err)?;
        let mut channels = Vec::with_capacity(spec.topics.len());
        for topic in &spec.topics {
            channels.push(writer.add_topic(topic).map_err(write_err)?);
        }
        let mut metadata = spec.metadata.clone();
        metadata.insert("split_index".into(), split_index.to_string());
        writer
            .write_metadata(RUN_METADATA_NAME, &metadata)
            .map_err(write_err)?;
        if spec
            .topics
            .iter()
            .any(|t| t.qos_layout == QosLayout::Humble)
        {
            // Tells newer rosbag2 to read the integer QoS layout (see ROSBAG2_METADATA_NAME).
            let distro = BTreeMap::from([("ROS_DISTRO".to_string(), "humble".to_string())]);
            writer
                .write_metadata(ROSBAG2_METADATA_NAME, &distro)
                .map_err(write_err)?;
        }
        writer.flush().map_err(write_err)?;
        Ok(Self {
            output,
            writer,
            channels,
            len,
            first_log_time_ns: None,
        })
    }

    /// Writes one message. Returns false (and writes nothing) for a key this file does not
    /// have, which only a hand-made [`TopicKey`] can be.
    pub(super) fn write(
        &mut self,
        topic: TopicKey,
        log_time_ns: u64,
        publish_time_ns: u64,
        payload: &[u8],
    ) -> Result<bool, RecordError> {
        let Some(&channel) = self.channels.get(usize::from(topic.0)) else {
            return Ok(false);
        };
        self.writer
            .write(channel, log_time_ns, publish_time_ns, payload)
            .map_err(|source| self.write_error(source))?;
        self.first_log_time_ns.get_or_insert(log_time_ns);
        Ok(true)
    }

    /// Ends the current chunk and puts it in the page cache.
    pub(super) fn flush(&mut self) -> Result<(), RecordError> {
        self.writer
            .flush()
            .map_err(|source| self.write_error(source))
    }

    /// Bytes in the file so far.
    pub(super) fn len_bytes(&self) -> u64 {
        self.len.load(Ordering::Relaxed)
    }

    /// Whether a message logged at `log_time_ns` lies `duration_ns` or more after this file's
    /// first message.
    pub(super) fn would_span(&self, log_time_ns: u64, duration_ns: u64) -> bool {
        self.first_log_time_ns
            .is_some_and(|t0| log_time_ns.saturating_sub(t0) >= duration_ns)
    }

    fn write_error(&self, source: mcap::McapError) -> RecordError {
        RecordError::Write {
            path: self.output.writing().to_path_buf(),
            source,
        }
    }

    /// Writes summary, indexes and footer, and returns where the file is and what it holds.
    ///
    /// In overwrite mode the old file is replaced only by a complete new one that is on the
    /// device, so a crash at any point leaves one or the other whole. Otherwise the file is
    /// complete in the page cache when this returns (a crash of this process loses nothing);
    /// forcing it to the device can take long on a busy disk, so that happens on a thread of
    /// its own, off the caller's path (`stop_recording` runs on the node's simulation task).
    pub(super) fn finish(self) -> Result<(PathBuf, WriterStats), RecordError> {
        let Self { output, writer, .. } = self;
        let writing = output.writing().to_path_buf();
        let io_error = |err: std::io::Error| RecordError::Write {
            path: writing.clone(),
            source: mcap::McapError::Io(err),
        };
        let (sink, stats) = writer.finish().map_err(|source| RecordError::Write {
            path: writing.clone(),
            source,
        })?;
        let file = sink
            .inner
            .into_inner()
            .map_err(|err| io_error(err.into_error()))?;
        if output.temporary.is_some() {
            output.commit(&file).map_err(io_error)?;
            return Ok((output.path, stats));
        }
        let _ = std::thread::Builder::new()
            .name("sh_cardio-fsync".into())
            .spawn(move || {
                if let Err(err) = file.sync_all() {
                    log::warn!("fsync of {}: {err}", writing.display());
                }
            });
        Ok((output.path, stats))
    }
}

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
