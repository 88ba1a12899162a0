//! The writer thread's loop: takes messages off the queue into the current file, flushes a
//! chunk every `flush_interval` (the most a crash can lose), and starts the next file when the
//! current one reaches `max_bag_size_bytes` or spans `max_bag_duration_ns` of recorded time.

use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::mpsc::{Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::super::writer::WriterStats;
use super::super::RecordError;
use super::file::{rotated_path, FileSpec, RecordingFile};
use super::{Command, Message, RecorderOptions, RecordingSummary, Shared};

/// The state of one recording on its writer thread, apart from the file being written (which
/// [`WriterLoop::run`] holds, so that a rotation can finish it by value).
pub(super) struct WriterLoop {
    /// The first file's path; rotated files are named after it ([`rotated_path`]).
    base: PathBuf,
    spec: FileSpec,
    flush_interval: Duration,
    /// 0: no limit.
    max_bag_size_bytes: u64,
    /// 0: no limit.
    max_bag_duration_ns: u64,
    /// Counters and the current path, read by the handle's `status`.
    shared: Arc<Shared>,
    /// Files finished so far and what they hold.
    summary: RecordingSummary,
    /// Rotations so far (the current file's `split_index`).
    split_index: u32,
    /// Messages written since the last flush.
    dirty: bool,
    next_flush: Instant,
}

impl WriterLoop {
    pub(super) fn new(
        base: PathBuf,
        spec: FileSpec,
        options: &RecorderOptions,
        shared: Arc<Shared>,
    ) -> Self {
        let summary = RecordingSummary {
            files: Vec::new(),
            messages: 0,
            messages_per_topic: spec.topics.iter().map(|t| (t.topic.clone(), 0)).collect(),
            dropped: 0,
        };
        Self {
            base,
            spec,
            flush_interval: options.flush_interval,
            max_bag_size_bytes: options.max_bag_size_bytes,
            max_bag_duration_ns: options.max_bag_duration_ns,
            shared,
            summary,
            split_index: 0,
            dirty: false,
            next_flush: Instant::now() + options.flush_interval,
        }
    }

    /// Runs until [`Command::Stop`] (or every sender is gone), then finishes the current file.
    /// An error ends the recording; the files hold what was flushed before it.
    pub(super) fn run(
        mut self,
        mut file: RecordingFile,
        queue: Receiver<Command>,
    ) -> Result<RecordingSummary, RecordError> {
        loop {
            let timeout = self.next_flush.saturating_duration_since(Instant::now());
            match queue.recv_timeout(timeout) {
                Ok(Command::Message(message)) => {
                    if self.too_long_with(&file, &message) {
                        file = self.rotate(file)?;
                    }
                    self.write(&mut file, &message)?;
                    if self.too_large(&file) {
                        file = self.rotate(file)?;
                    }
                }
                Ok(Command::Stop) | Err(RecvTimeoutError::Disconnected) => {
                    self.absorb(file.finish()?);
                    return Ok(self.summary);
                }
                Err(RecvTimeoutError::Timeout) => {}
            }
            if Instant::now() >= self.next_flush {
                if self.dirty {
                    file.flush()?;
                    self.dirty = false;
                }
                self.next_flush = Instant::now() + self.flush_interval;
            }
        }
    }

    /// Whether `message` would make `file` span `max_bag_duration_ns` or more: it goes into
    /// the next file.
    fn too_long_with(&self, file: &RecordingFile, message: &Message) -> bool {
        self.max_bag_duration_ns > 0
            && file.would_span(message.log_time_ns, self.max_bag_duration_ns)
    }

    /// Whether `file` has reached `max_bag_size_bytes`: the next message goes into the next
    /// file.
    fn too_large(&self, file: &RecordingFile) -> bool {
        self.max_bag_size_bytes > 0 && file.len_bytes() >= self.max_bag_size_bytes
    }

    fn write(&mut self, file: &mut RecordingFile, message: &Message) -> Result<(), RecordError> {
        let written = file.write(
            message.topic,
            message.log_time_ns,
            message.publish_time_ns,
            &message.payload,
        )?;
        if written {
            self.shared.written.fetch_add(1, Ordering::Relaxed);
            self.dirty = true;
        }
        Ok(())
    }

    /// Finishes `file` and opens the next one.
    fn rotate(&mut self, file: RecordingFile) -> Result<RecordingFile, RecordError> {
        self.absorb(file.finish()?);
        self.split_index += 1;
        let path = rotated_path(&self.base, self.split_index);
        let next = RecordingFile::open(&path, &self.spec, self.split_index)?;
        log::info!("recording continues in {}", path.display());
        *self.shared.path.lock().expect("poisoned") = path;
        self.dirty = false;
        Ok(next)
    }

    fn absorb(&mut self, (path, stats): (PathBuf, WriterStats)) {
        self.summary.files.push(path);
        self.summary.messages += stats.messages;
        for (topic, n) in stats.messages_per_topic {
            *self.summary.messages_per_topic.entry(topic).or_insert(0) += n;
        }
    }
}
