//! A linear MCAP reader that keeps going as far as the file allows: it reads the data section
//! record by record (mcap's sans-io [`LinearReader`] fed from any `Read`), opens each chunk on
//! its own so one damaged chunk costs only its own messages, and treats a truncated tail as the
//! end of the file instead of an error. `info`, `recover`, `export` and `replay` are built on it.

use std::io::Read;

use mcap::records::{op, Channel, Header, MessageHeader, Metadata, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;

/// Largest read handed to the reader at once, whatever it asks for (a truncated chunk's
/// placeholder length asks for 2^64 bytes).
const MAX_READ: usize = 1 << 20;

/// Largest record accepted (16 GiB): anything longer is a placeholder or garbage.
const MAX_RECORD_LEN: usize = 1 << 34;

/// One data-section record, as the visitor sees it. Records inside chunks are reported exactly
/// like records outside them.
#[derive(Debug)]
pub enum ScanEvent<'a> {
    /// The file header (profile, library).
    Header(Header),
    /// A schema definition.
    Schema {
        id: u16,
        name: &'a str,
        encoding: &'a str,
        data: &'a [u8],
    },
    /// A channel definition.
    Channel(Channel),
    /// A message.
    Message {
        header: MessageHeader,
        data: &'a [u8],
    },
    /// A metadata record.
    Metadata(Metadata),
}

/// What to do with a chunk whose CRC does not match its content.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BadCrcPolicy {
    /// Drop the whole chunk: its content is not what was written (what `mcap recover` does:
    /// "Invalid chunk encountered, skipping").
    #[default]
    Drop,
    /// Keep the messages that still parse (the mismatch is reported); for salvaging by hand.
    Keep,
}

/// A chunk that could not be read completely.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkProblem {
    /// Offset of the chunk record in the file.
    pub offset: u64,
    /// What went wrong.
    pub error: String,
    /// Messages of this chunk that were kept anyway.
    pub messages_kept: u64,
}

/// How far the scan got and what it met on the way.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ScanReport {
    /// The data section ended with a DataEnd record (the file was finished properly).
    pub data_end_seen: bool,
    /// Where reading stopped before the data section's end, and why (truncation, garbage).
    pub stopped: Option<(u64, String)>,
    /// Chunks read.
    pub chunks: u64,
    /// Messages reported to the visitor.
    pub messages: u64,
    /// Chunks that were damaged (bad CRC, broken compression, cut short).
    pub chunk_problems: Vec<ChunkProblem>,
}

/// Why a scan could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum ScanError<E: std::error::Error + 'static> {
    /// The input does not start with the MCAP magic: not an MCAP file.
    #[error("not an MCAP file: expected the magic bytes 89 4D 43 41 50 30 0D 0A at offset 0")]
    NotMcap,
    /// Reading the input failed.
    #[error("reading the input failed: {0}")]
    Io(#[from] std::io::Error),
    /// The visitor refused an event.
    #[error(transparent)]
    Visit(E),
}

/// Reads `input` from the start and calls `visit` for each data-section record, in file order.
pub fn scan<R, E, F>(
    mut input: R,
    policy: BadCrcPolicy,
    mut visit: F,
) -> Result<ScanReport, ScanError<E>>
where
    R: Read,
    E: std::error::Error + 'static,
    F: FnMut(ScanEvent<'_>) -> Result<(), E>,
{
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_skip_end_magic(true)
            // A chunk the writer never closed has the placeholder length 2^64-1; the limit turns
            // it into an error instead of an arithmetic overflow inside the reader.
            .with_record_length_limit(MAX_RECORD_LEN),
    );
    let mut report = ScanReport::default();
    // Offset of the next record's start: the 8 magic bytes, then opcode + length + body each.
    let mut offset: u64 = mcap::MAGIC.len() as u64;
    let mut any_record = false;
    let mut bytes_in: u64 = 0;
    while let Some(event) = reader.next_event() {
        let event = match event {
            Ok(event) => event,
            Err(err) => {
                // Garbage, or too short to hold even the magic: not an MCAP file at all.
                if !any_record
                    && (matches!(err, McapError::BadMagic) || bytes_in < mcap::MAGIC.len() as u64)
                {
                    return Err(ScanError::NotMcap);
                }
                report.stopped = Some((offset, describe_stop(&err)));
                break;
            }
        };
        match event {
            LinearReadEvent::ReadRequest(need) => {
                let buf = reader.insert(need.clamp(1, MAX_READ));
                let n = read_some(&mut input, buf)?;
                bytes_in += n as u64;
                reader.notify_read(n);
            }
            LinearReadEvent::Record { opcode, data } => {
                any_record = true;
                let record_offset = offset;
                offset += 9 + data.len() as u64;
                if opcode == op::CHUNK {
                    report.chunks += 1;
                    scan_chunk(data, record_offset, policy, &mut report, &mut visit)?;
                    continue;
                }
                if opcode == op::DATA_END {
                    report.data_end_seen = true;
                    break;
                }
                let record = match mcap::parse_record(opcode, data) {
                    Ok(record) => record,
                    Err(err) => {
                        report.stopped = Some((record_offset, format!("bad record: {err}")));
                        break;
                    }
                };
                deliver(record, &mut report, &mut visit)?;
            }
        }
    }
    if !any_record && report.stopped.is_none() {
        // Ended cleanly without a single record: an empty input.
        return Err(ScanError::NotMcap);
    }
    Ok(report)
}

fn describe_stop(err: &McapError) -> String {
    match err {
        McapError::UnexpectedEof => "file ends in the middle of a record (truncated)".into(),
        McapError::RecordTooLarge { opcode, .. } if *opcode == op::CHUNK => {
            "chunk the writer never closed (placeholder length: the writer stopped mid-chunk)"
                .into()
        }
        other => other.to_string(),
    }
}

fn read_some<R: Read>(input: &mut R, buf: &mut [u8]) -> std::io::Result<usize> {
    loop {
        match input.read(buf) {
            Ok(n) => return Ok(n),
            Err(err) if err.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(err) => return Err(err),
        }
    }
}

/// Passes a parsed record to the visitor if it is one it cares about.
fn deliver<E, F>(
    record: Record<'_>,
    report: &mut ScanReport,
    visit: &mut F,
) -> Result<(), ScanError<E>>
where
    E: std::error::Error + 'static,
    F: FnMut(ScanEvent<'_>) -> Result<(), E>,
{
    let event = match record {
        Record::Header(header) => ScanEvent::Header(header),
        Record::Schema { header, data } => {
            return visit(ScanEvent::Schema {
                id: header.id,
                name: &header.name,
                encoding: &header.encoding,
                data: &data,
            })
            .map_err(ScanError::Visit)
        }
        Record::Channel(channel) => ScanEvent::Channel(channel),
        Record::Message { header, data } => {
            report.messages += 1;
            return visit(ScanEvent::Message {
                header,
                data: &data,
            })
            .map_err(ScanError::Visit);
        }
        Record::Metadata(metadata) => ScanEvent::Metadata(metadata),
        _ => return Ok(()),
    };
    visit(event).map_err(ScanError::Visit)
}

/// Reads the records inside one chunk (its body is `data`); damage is reported, not fatal.
fn scan_chunk<E, F>(
    data: &[u8],
    offset: u64,
    policy: BadCrcPolicy,
    report: &mut ScanReport,
    visit: &mut F,
) -> Result<(), ScanError<E>>
where
    E: std::error::Error + 'static,
    F: FnMut(ScanEvent<'_>) -> Result<(), E>,
{
    let mut inner = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true),
    );
    let mut framed = Vec::with_capacity(9 + data.len());
    framed.push(op::CHUNK);
    framed.extend_from_slice(&(data.len() as u64).to_le_bytes());
    framed.extend_from_slice(data);
    let mut fed = false;
    let mut records: Vec<Record<'static>> = Vec::new();
    let mut problem: Option<String> = None;
    while let Some(event) = inner.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(need)) => {
                if fed {
                    inner.notify_read(0);
                } else {
                    let _ = need;
                    let buf = inner.insert(framed.len());
                    buf[..framed.len()].copy_from_slice(&framed);
                    inner.notify_read(framed.len());
                    fed = true;
                }
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(record) => records.push(record.into_owned()),
                    Err(err) => {
                        problem = Some(format!("bad record inside chunk: {err}"));
                        break;
                    }
                }
            }
            Err(err) => {
                problem = Some(match err {
                    McapError::UnexpectedEof | McapError::UnexpectedEoc => {
                        "chunk ends in the middle of a record".into()
                    }
                    other => other.to_string(),
                });
                break;
            }
        }
    }
    let crc_failed = problem
        .as_deref()
        .is_some_and(|p| p.starts_with("Chunk CRC failed"));
    if crc_failed && policy == BadCrcPolicy::Drop {
        records.retain(|r| !matches!(r, Record::Message { .. }));
    }
    let kept = records
        .iter()
        .filter(|r| matches!(r, Record::Message { .. }))
        .count() as u64;
    if let Some(error) = problem {
        report.chunk_problems.push(ChunkProblem {
            offset,
            error,
            messages_kept: kept,
        });
    }
    for record in records {
        deliver(record, report, visit)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::profile::{serialize_cdr, QosProfile, TopicSpec};
    use crate::record::writer::{Ros2Writer, WriterOptions};
    use std::io::Cursor;

    /// A file of `n` messages in chunks of about `chunk` messages, and the offsets where each
    /// flush ended.
    pub(crate) fn sample_file(n: u64, chunk: u64, finish: bool) -> Vec<u8> {
        let mut writer =
            Ros2Writer::new(Cursor::new(Vec::new()), WriterOptions::default()).unwrap();
        let spec = TopicSpec::new("x", "pkg/msg/X", "float64 v\n", QosProfile::default());
        let channel = writer.add_topic(&spec).unwrap();
        for i in 0..n {
            writer
                .write(channel, i, i, &serialize_cdr(&(i as f64)).unwrap())
                .unwrap();
            if (i + 1) % chunk == 0 {
                writer.flush().unwrap();
            }
        }
        if finish {
            writer.finish().unwrap().0.into_inner()
        } else {
            writer.flush().unwrap();
            writer_bytes(writer)
        }
    }

    fn writer_bytes(writer: Ros2Writer<Cursor<Vec<u8>>>) -> Vec<u8> {
        // Finishing appends only the summary; the data section is what an unfinished file holds.
        let (cursor, _) = writer.finish().unwrap();
        let bytes = cursor.into_inner();
        let summary_start = {
            let footer = &bytes[bytes.len() - 8 - 20..bytes.len() - 8];
            u64::from_le_bytes(footer[..8].try_into().unwrap())
        };
        // Drop DataEnd (opcode + len + crc = 13 bytes) and everything after.
        bytes[..summary_start as usize - 13].to_vec()
    }

    fn count(bytes: &[u8]) -> (ScanReport, Vec<f64>) {
        let mut values = Vec::new();
        let report = scan(Cursor::new(bytes), BadCrcPolicy::Keep, |event| {
            if let ScanEvent::Message { data, .. } = event {
                values.push(crate::record::profile::deserialize_cdr::<f64>(data).unwrap());
            }
            Ok::<(), std::io::Error>(())
        })
        .unwrap();
        (report, values)
    }

    #[test]
    fn a_complete_file_scans_to_data_end() {
        let bytes = sample_file(100, 10, true);
        let (report, values) = count(&bytes);
        assert!(report.data_end_seen);
        assert!(report.stopped.is_none());
        assert_eq!(report.chunks, 10);
        assert_eq!(values, (0..100).map(|i| i as f64).collect::<Vec<_>>());
    }

    #[test]
    fn a_file_cut_anywhere_yields_every_message_of_its_complete_chunks() {
        let bytes = sample_file(100, 10, false);
        let (full, _) = count(&bytes);
        assert_eq!(full.messages, 100);
        for cut in (20..bytes.len()).step_by(37) {
            let (report, values) = count(&bytes[..cut]);
            assert!(!report.data_end_seen);
            // Values are a prefix in whole chunks of ten.
            assert_eq!(values.len() % 10, 0, "cut at {cut}");
            assert!(values.iter().enumerate().all(|(i, v)| *v == i as f64));
        }
    }

    #[test]
    fn a_corrupted_chunk_costs_only_its_own_messages_under_the_drop_policy() {
        let mut bytes = sample_file(100, 10, true);
        // Flip a byte in the middle of the file (inside some chunk's compressed data).
        let middle = bytes.len() / 3;
        bytes[middle] ^= 0xff;
        let mut values = Vec::new();
        let report = scan(Cursor::new(&bytes), BadCrcPolicy::Drop, |event| {
            if let ScanEvent::Message { data, .. } = event {
                if let Ok(v) = crate::record::profile::deserialize_cdr::<f64>(data) {
                    values.push(v);
                }
            }
            Ok::<(), std::io::Error>(())
        })
        .unwrap();
        assert_eq!(report.chunk_problems.len(), 1, "{report:?}");
        assert_eq!(values.len(), 90);
        assert!(report.data_end_seen);
    }

    #[test]
    fn garbage_is_not_an_mcap_file() {
        let err = scan(
            Cursor::new(b"hello world, this is text".to_vec()),
            BadCrcPolicy::Keep,
            |_| Ok::<(), std::io::Error>(()),
        )
        .unwrap_err();
        assert!(matches!(err, ScanError::NotMcap));
    }
}
