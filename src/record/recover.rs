//! `sh_cardio mcap recover IN OUT`: rebuilds a valid, indexed MCAP from a damaged one.
//!
//! The input is read linearly with [`super::scan`] (so a missing summary, a truncated tail, a
//! chunk with a bad CRC or broken compression cost only what they must), and every schema,
//! channel, metadata record and complete message is written again with the ids it had, into a
//! fresh file with chunk and message indexes, statistics and a summary section.
//!
//! The output is written beside its final name and moved there only when complete
//! ([`super::atomic_file::AtomicFile`]): a failed recovery leaves nothing behind and never truncates
//! an existing file. An output that is the input under another name (a hard link, a symlink) is
//! refused by file identity before anything is created.

use std::collections::{BTreeMap, BTreeSet};
use std::convert::Infallible;
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::{MessageHeader, Metadata};
use mcap::{McapError, WriteOptions, Writer};

use super::atomic_file::{same_file, AtomicFile, FileIdentity};
use super::scan::{scan, BadCrcPolicy, ScanError, ScanEvent, ScanReport};

/// What a recovery kept and what it met.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecoverReport {
    /// How the input read.
    pub scan: ScanReport,
    /// Messages written to the output.
    pub messages: u64,
    /// Messages dropped because their channel record was lost.
    pub orphan_messages: u64,
    /// Schemas written.
    pub schemas: usize,
    /// Channels written.
    pub channels: usize,
    /// Metadata records written.
    pub metadata: usize,
}

impl std::fmt::Display for RecoverReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "recovered {} messages on {} channels ({} schemas, {} metadata records) from {} chunks",
            self.messages, self.channels, self.schemas, self.metadata, self.scan.chunks
        )?;
        if self.scan.data_end_seen {
            writeln!(f, "input: complete data section")?;
        }
        if let Some((offset, why)) = &self.scan.stopped {
            writeln!(f, "input: stopped at byte {offset}: {why}")?;
        }
        for problem in &self.scan.chunk_problems {
            writeln!(
                f,
                "input: chunk at byte {}: {} ({} messages kept)",
                problem.offset, problem.error, problem.messages_kept
            )?;
        }
        if self.orphan_messages > 0 {
            writeln!(
                f,
                "dropped {} messages whose channel record was lost",
                self.orphan_messages
            )?;
        }
        Ok(())
    }
}

/// Why a recovery failed. Whatever the variant, nothing was left at the output path (an
/// existing file there keeps its content). Not recoverable by retrying as is.
#[derive(Debug, thiserror::Error)]
pub enum RecoverError {
    /// The input could not be opened.
    #[error("cannot open {path}")]
    Open {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The output (its temporary file beside the final name) could not be created: missing
    /// directory, permissions, read-only file system.
    #[error("cannot create {path}")]
    Create {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Input and output are the same file, by device and inode (the same path, a hard link, a
    /// symlink): recovering would replace the only copy of the input.
    #[error(
        "input {} and output {} are the same file (device {}, inode {})",
        input.display(), output.display(), identity.device, identity.inode
    )]
    SameFile {
        input: PathBuf,
        output: PathBuf,
        identity: FileIdentity,
    },
    /// The input is not MCAP, holds no readable record, or could not be read.
    #[error(transparent)]
    Read(ScanError<Infallible>),
    /// Writing the output failed (full disk, I/O error, a device like `/dev/full`).
    #[error("writing the output failed")]
    Write(#[source] McapError),
    /// The finished output could not be moved onto its name.
    #[error("cannot move the finished output onto {path}")]
    Commit {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

impl From<ScanError<McapError>> for RecoverError {
    /// The visitor's errors are the writer's: they are about the output, not the input.
    fn from(err: ScanError<McapError>) -> Self {
        match err.into_visit() {
            Ok(write) => RecoverError::Write(write),
            Err(read) => RecoverError::Read(read),
        }
    }
}

/// Recovers `input` into `output`, file paths version: refuses an output that is the input,
/// and writes the output under a temporary name, moved onto `output` only on success.
pub fn recover_file(
    input: &Path,
    output: &Path,
    policy: BadCrcPolicy,
) -> Result<RecoverReport, RecoverError> {
    let open_error = |source| RecoverError::Open {
        path: input.to_path_buf(),
        source,
    };
    let reader = File::open(input).map_err(open_error)?;
    let identity = FileIdentity::of(&reader.metadata().map_err(open_error)?);
    let create_error = |source| RecoverError::Create {
        path: output.to_path_buf(),
        source,
    };
    if same_file(identity, output).map_err(create_error)? {
        return Err(RecoverError::SameFile {
            input: input.to_path_buf(),
            output: output.to_path_buf(),
            identity,
        });
    }
    let mut out = AtomicFile::create(output).map_err(create_error)?;
    let report = {
        let mut sink = BufWriter::new(out.file_mut());
        let report = recover(BufReader::with_capacity(1 << 20, reader), &mut sink, policy)?;
        sink.flush()
            .map_err(|e| RecoverError::Write(McapError::Io(e)))?;
        report
    };
    let path = out.target().to_path_buf();
    out.commit()
        .map_err(|source| RecoverError::Commit { path, source })?;
    Ok(report)
}

/// Recovers the MCAP stream `input` into `output` (a fresh, finished, indexed MCAP).
pub fn recover<R: Read, W: Write + Seek>(
    input: R,
    output: W,
    policy: BadCrcPolicy,
) -> Result<RecoverReport, RecoverError> {
    let mut output = Some(output);
    let mut writer: Option<Writer<W>> = None;
    let mut report = RecoverReport::default();
    let mut schemas = BTreeSet::new();
    let mut channels = BTreeMap::new();
    let scan_report = scan(input, policy, |event| {
        if writer.is_none() {
            let (profile, library) = match &event {
                ScanEvent::Header(h) => (h.profile.clone(), h.library.clone()),
                _ => (String::new(), String::new()),
            };
            let library = if library.is_empty() {
                super::library_string()
            } else {
                library
            };
            let sink = output.take().expect("output is taken once");
            writer = Some(
                WriteOptions::new()
                    .profile(profile)
                    .library(library)
                    .compression(Some(mcap::Compression::Zstd))
                    .compression_threads(0)
                    .create(sink)?,
            );
        }
        let w = writer.as_mut().expect("created above");
        match event {
            ScanEvent::Header(_) => {}
            ScanEvent::Schema {
                id,
                name,
                encoding,
                data,
            } => {
                if id != 0 {
                    w.add_schema_with_id(id, name, encoding, data)?;
                    schemas.insert(id);
                }
            }
            ScanEvent::Channel(channel) => {
                if channel.schema_id == 0 || schemas.contains(&channel.schema_id) {
                    w.add_channel_with_id(
                        channel.id,
                        channel.schema_id,
                        &channel.topic,
                        &channel.message_encoding,
                        &channel.metadata,
                    )?;
                    channels.insert(channel.id, channel.topic);
                }
            }
            ScanEvent::Message { header, data } => {
                if channels.contains_key(&header.channel_id) {
                    w.write_to_known_channel(
                        &MessageHeader {
                            channel_id: header.channel_id,
                            sequence: header.sequence,
                            log_time: header.log_time,
                            publish_time: header.publish_time,
                        },
                        data,
                    )?;
                    report.messages += 1;
                } else {
                    report.orphan_messages += 1;
                }
            }
            ScanEvent::Metadata(Metadata { name, metadata }) => {
                w.write_metadata(&Metadata { name, metadata })?;
                report.metadata += 1;
            }
        }
        Ok::<(), McapError>(())
    })?;
    report.scan = scan_report;
    report.schemas = schemas.len();
    report.channels = channels.len();
    // The scan delivers at least one record or fails, so the writer exists.
    let mut writer = writer.ok_or(RecoverError::Read(ScanError::NoRecord {
        offset: mcap::MAGIC.len() as u64,
        reason: "no record to recover".into(),
    }))?;
    writer.finish().map_err(RecoverError::Write)?;
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::profile::{deserialize_cdr, serialize_cdr, QosProfile, TopicSpec};
    use crate::record::writer::{Ros2Writer, WriterOptions};
    use std::io::Cursor;

    fn unfinished_file(n: u64, flush_every: u64) -> Vec<u8> {
        // A writer that is never finished: what a SIGKILL leaves (the sink is taken with the
        // chunk still open by leaking nothing: we copy the bytes out of a shared buffer).
        let buffer = SharedBuf::default();
        let mut writer = Ros2Writer::new(buffer.clone(), WriterOptions::default()).unwrap();
        let spec = TopicSpec::new("x", "pkg/msg/X", "float64 v\n", QosProfile::default());
        let channel = writer.add_topic(&spec).unwrap();
        for i in 0..n {
            writer
                .write(channel, i, i, &serialize_cdr(&(i as f64)).unwrap())
                .unwrap();
            if (i + 1) % flush_every == 0 {
                writer.flush().unwrap();
            }
        }
        let bytes = buffer.0.lock().unwrap().get_ref().clone();
        std::mem::forget(writer);
        bytes
    }

    #[derive(Clone, Default)]
    struct SharedBuf(std::sync::Arc<std::sync::Mutex<Cursor<Vec<u8>>>>);
    impl Write for SharedBuf {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().write(buf)
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    impl Seek for SharedBuf {
        fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
            self.0.lock().unwrap().seek(pos)
        }
    }

    #[test]
    fn an_unfinished_file_recovers_to_an_indexed_file_with_every_flushed_message() {
        // 95 messages, flushed every 10: the last 5 sit in an open chunk and are lost.
        let bytes = unfinished_file(95, 10);
        assert!(
            mcap::Summary::read(&bytes).is_err() || mcap::Summary::read(&bytes).unwrap().is_none()
        );
        let mut out = Cursor::new(Vec::new());
        let report = recover(Cursor::new(&bytes), &mut out, BadCrcPolicy::Keep).unwrap();
        assert_eq!(report.messages, 90, "{report}");
        assert!(report.scan.stopped.is_some());
        let out = out.into_inner();
        let summary = mcap::Summary::read(&out).unwrap().expect("summary");
        assert_eq!(summary.stats.unwrap().message_count, 90);
        assert!(!summary.chunk_indexes.is_empty());
        let values: Vec<f64> = mcap::MessageStream::new(&out)
            .unwrap()
            .map(|m| deserialize_cdr::<f64>(&m.unwrap().data).unwrap())
            .collect();
        assert_eq!(values, (0..90).map(|i| i as f64).collect::<Vec<_>>());
    }

    #[test]
    fn recovering_a_complete_file_keeps_everything_and_the_header() {
        let mut writer =
            Ros2Writer::new(Cursor::new(Vec::new()), WriterOptions::default()).unwrap();
        let spec = TopicSpec::new("x", "pkg/msg/X", "float64 v\n", QosProfile::default());
        let channel = writer.add_topic(&spec).unwrap();
        writer
            .write_metadata("m", &BTreeMap::from([("k".into(), "v".into())]))
            .unwrap();
        for i in 0..50u64 {
            writer
                .write(channel, i, i, &serialize_cdr(&(i as f64)).unwrap())
                .unwrap();
        }
        let bytes = writer.finish().unwrap().0.into_inner();
        let mut out = Cursor::new(Vec::new());
        let report = recover(Cursor::new(&bytes), &mut out, BadCrcPolicy::Keep).unwrap();
        assert_eq!(report.messages, 50);
        assert_eq!(report.metadata, 1);
        assert!(report.scan.data_end_seen);
        let out = out.into_inner();
        let mut profile = String::new();
        scan(Cursor::new(&out), BadCrcPolicy::Keep, |e| {
            if let ScanEvent::Header(h) = e {
                profile = h.profile;
            }
            Ok::<(), std::io::Error>(())
        })
        .unwrap();
        assert_eq!(profile, "ros2");
    }

    #[test]
    fn a_chunk_with_a_bad_crc_is_dropped_by_default_and_kept_on_request() {
        // Uncompressed chunks of 10 messages: a flipped payload byte breaks only the CRC.
        let options = WriterOptions {
            compression: crate::record::Compression::None,
            ..WriterOptions::default()
        };
        let mut writer = Ros2Writer::new(Cursor::new(Vec::new()), options).unwrap();
        let spec = TopicSpec::new("x", "pkg/msg/X", "float64 v\n", QosProfile::default());
        let channel = writer.add_topic(&spec).unwrap();
        for i in 0..50u64 {
            let payload = serialize_cdr(&(1000.0 + i as f64)).unwrap();
            writer.write(channel, i, i, &payload).unwrap();
            if (i + 1) % 10 == 0 {
                writer.flush().unwrap();
            }
        }
        let mut bytes = writer.finish().unwrap().0.into_inner();
        // The payload of message 25 (1025.0) appears once; corrupt its last byte.
        let needle = 1025.0f64.to_le_bytes();
        let at = bytes.windows(8).position(|w| w == needle).unwrap();
        bytes[at + 7] ^= 0x01;

        let mut dropped = Cursor::new(Vec::new());
        let report = recover(Cursor::new(&bytes), &mut dropped, BadCrcPolicy::Drop).unwrap();
        assert_eq!(report.messages, 40, "{report}");
        assert_eq!(report.scan.chunk_problems.len(), 1);
        assert!(
            matches!(
                report.scan.chunk_problems[0].error,
                crate::record::scan::ChunkError::BadCrc { .. }
            ),
            "{report}"
        );

        let mut kept = Cursor::new(Vec::new());
        let report = recover(Cursor::new(&bytes), &mut kept, BadCrcPolicy::Keep).unwrap();
        assert_eq!(report.messages, 50, "{report}");
        assert_eq!(report.scan.chunk_problems[0].messages_kept, 10);
    }
}
