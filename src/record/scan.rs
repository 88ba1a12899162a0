//! A linear MCAP reader that keeps going as far as the file allows: it reads the data section
//! record by record (mcap's sans-io [`LinearReader`] fed from any `Read`), opens each chunk on
//! its own so one damaged chunk costs only its own messages, and treats a truncated tail as the
//! end of the file instead of an error. `info`, `recover`, `export` and `replay` are built on it.
//!
//! Nothing a file declares is trusted with memory: top-level records are read in pieces of at
//! most [`MAX_READ`] (a length field can ask for more than the file holds, not make us allocate
//! it), and a chunk's declared uncompressed size is checked against
//! [`MAX_CHUNK_UNCOMPRESSED_BYTES`] and against what its compressed bytes can possibly expand to
//! ([`max_expansion`]) before the chunk is handed to a decompressor, which then gets that size as
//! its record length limit.

use std::convert::Infallible;
use std::io::Read;

use mcap::records::{op, Channel, Header, MessageHeader, Metadata, Record};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use mcap::McapError;

/// Largest read handed to the reader at once, whatever it asks for (a truncated chunk's
/// placeholder length asks for 2^64 bytes).
const MAX_READ: usize = 1 << 20;

/// Largest record accepted (16 GiB): anything longer is a placeholder or garbage.
const MAX_RECORD_LEN: usize = 1 << 34;

/// Largest uncompressed chunk accepted: 1 GiB. Writers close a chunk at a target size of
/// KiB to a few MiB (this recorder 256 KiB, rosbag2's MCAP plugin 768 KiB, the `mcap` CLI
/// 4 MiB), or just past one message bigger than that; a larger declared size is damage, and
/// accepting it would let one header field decide how much memory a reader may take.
pub const MAX_CHUNK_UNCOMPRESSED_BYTES: u64 = 1 << 30;

/// The most uncompressed bytes one compressed byte can stand for in a chunk with this
/// `compression`, by the format's own limits; `None` for a compression this reader does not
/// decode (such a chunk fails in the decompressor lookup, before any allocation).
///
/// - `""` (uncompressed): the records are the chunk's bytes, so the sizes are equal.
/// - `lz4`: a sequence's match length grows by 255 per extra length byte, so no block expands
///   more than 255-fold.
/// - `zstd`: the densest block is an RLE block, 4 bytes (3-byte block header, the byte) for at
///   most 128 KiB of output, a 32768-fold expansion.
pub fn max_expansion(compression: &str) -> Option<u64> {
    match compression {
        "" => Some(1),
        "lz4" => Some(255),
        "zstd" => Some(32_768),
        _ => None,
    }
}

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

/// What to do with the messages of a chunk whose content could not be verified against its
/// CRC: a CRC mismatch, or damage that stopped reading before the CRC could be checked (broken
/// compression, a record running past the chunk).
///
/// Such messages may be altered: an lz4 or zstd decoder can turn out garbage for a while before
/// it notices the damage, and a damaged record length makes a message of the bytes of others.
/// Schemas, channels and metadata of the chunk are kept either way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum BadCrcPolicy {
    /// Drop the chunk's messages: nothing passed on is other than what was written (what
    /// `mcap recover` does: "Invalid chunk encountered, skipping").
    #[default]
    Drop,
    /// Keep the messages that still parse (the damage is reported); for salvaging by hand.
    Keep,
}

/// Why a chunk could not be read completely. Never fatal to a scan: reading goes on with the
/// next record, and the chunk's messages read before the damage are kept or dropped as the
/// [`BadCrcPolicy`] says.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ChunkError {
    /// The chunk's header fields do not parse or contradict the record's length.
    #[error("chunk header is damaged: {reason}")]
    BadHeader { reason: String },
    /// The declared uncompressed size is more than [`MAX_CHUNK_UNCOMPRESSED_BYTES`], or more
    /// than `compressed_size` bytes of this compression can expand to ([`max_expansion`]);
    /// the chunk is not decompressed at all.
    #[error(
        "chunk declares {uncompressed_size} uncompressed bytes for {compressed_size} bytes of \
         {compression:?} compression: outside what is accepted (at most {limit}; exactly the \
         compressed size without compression)"
    )]
    ImplausibleSize {
        compression: String,
        uncompressed_size: u64,
        compressed_size: u64,
        /// The bound it broke: the smaller of the absolute and the expansion limit.
        limit: u64,
    },
    /// The records do not match the chunk's CRC (its content is not what was written).
    #[error("chunk CRC mismatch: saved {saved:08X}, calculated {calculated:08X}")]
    BadCrc { saved: u32, calculated: u32 },
    /// A record runs past the end of the chunk (cut short, or a damaged length).
    #[error("chunk ends in the middle of a record")]
    Truncated,
    /// A record inside the chunk does not parse.
    #[error("bad record inside chunk: {reason}")]
    BadRecord { reason: String },
    /// The compressed data is broken, or the compression is one this reader cannot decode.
    #[error("chunk cannot be decompressed: {reason}")]
    Undecodable { reason: String },
}

/// A chunk that could not be read completely.
#[derive(Debug, Clone, PartialEq)]
pub struct ChunkProblem {
    /// Offset of the chunk record in the file.
    pub offset: u64,
    /// What went wrong.
    pub error: ChunkError,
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
    /// Reading the input failed (the I/O error is the source, printed after by `{:#}` or
    /// [`crate::error_text::one_line`]).
    #[error("reading the input failed")]
    Io(#[from] std::io::Error),
    /// Not a single record could be read (the file ends inside its header, or garbage follows
    /// the magic): there is nothing to show or recover.
    #[error("no record could be read: at byte {offset}, {reason}")]
    NoRecord { offset: u64, reason: String },
    /// The visitor refused an event.
    #[error(transparent)]
    Visit(E),
}

impl<E: std::error::Error + 'static> ScanError<E> {
    /// Separates the visitor's own error (`Ok`, e.g. writing the output failed) from the errors
    /// of reading the input (`Err`).
    pub fn into_visit(self) -> Result<E, ScanError<Infallible>> {
        match self {
            ScanError::Visit(e) => Ok(e),
            ScanError::NotMcap => Err(ScanError::NotMcap),
            ScanError::Io(e) => Err(ScanError::Io(e)),
            ScanError::NoRecord { offset, reason } => Err(ScanError::NoRecord { offset, reason }),
        }
    }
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
                if !any_record {
                    let reason = match err {
                        McapError::UnexpectedEof => format!(
                            "the file ends after {bytes_in} bytes, inside its first record \
                             (the header)"
                        ),
                        other => describe_stop(&other),
                    };
                    return Err(ScanError::NoRecord { offset, reason });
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
                    Err(err) if record_offset == mcap::MAGIC.len() as u64 => {
                        return Err(ScanError::NoRecord {
                            offset: record_offset,
                            reason: format!("the first record does not parse: {err}"),
                        });
                    }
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
        McapError::RecordTooLarge { opcode, len } if *opcode != op::CHUNK => {
            format!("record (opcode {opcode:#04x}) declares {len} bytes: damaged length field")
        }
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
    let (mut records, problem) = match check_chunk_header(data) {
        Ok(uncompressed_size) => read_chunk_records(data, uncompressed_size),
        Err(problem) => (Vec::new(), Some(problem)),
    };
    if problem.is_some() && policy == BadCrcPolicy::Drop {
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

/// Parses a chunk's header and bounds its declared uncompressed size (see
/// [`MAX_CHUNK_UNCOMPRESSED_BYTES`], [`max_expansion`]) before anything is decompressed.
fn check_chunk_header(data: &[u8]) -> Result<u64, ChunkError> {
    let header = match mcap::parse_record(op::CHUNK, data) {
        Ok(Record::Chunk { header, .. }) => header,
        Ok(other) => {
            return Err(ChunkError::BadHeader {
                reason: format!("parsed as opcode {:#04x}", other.opcode()),
            })
        }
        Err(err) => {
            return Err(ChunkError::BadHeader {
                reason: err.to_string(),
            })
        }
    };
    let Some(expansion) = max_expansion(&header.compression) else {
        return Err(ChunkError::Undecodable {
            reason: format!("unsupported compression {:?}", header.compression),
        });
    };
    let limit = header
        .compressed_size
        .saturating_mul(expansion)
        .min(MAX_CHUNK_UNCOMPRESSED_BYTES);
    let plausible = if header.compression.is_empty() {
        header.uncompressed_size == header.compressed_size
    } else {
        header.uncompressed_size <= limit
    };
    if !plausible {
        return Err(ChunkError::ImplausibleSize {
            compression: header.compression,
            uncompressed_size: header.uncompressed_size,
            compressed_size: header.compressed_size,
            limit,
        });
    }
    Ok(header.uncompressed_size)
}

/// Reads the records of a chunk whose header passed [`check_chunk_header`], with a fresh
/// reader whose record length limit is the chunk's size: no record inside can claim more.
/// Returns what was read before any damage, and the damage.
fn read_chunk_records(
    data: &[u8],
    uncompressed_size: u64,
) -> (Vec<Record<'static>>, Option<ChunkError>) {
    // Also bounds the header and any padding, which are part of the (real) record bytes.
    let limit = usize::try_from(uncompressed_size)
        .unwrap_or(usize::MAX)
        .max(data.len());
    let mut inner = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(limit),
    );
    let mut fed = false;
    let mut records: Vec<Record<'static>> = Vec::new();
    while let Some(event) = inner.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(_)) => {
                if fed {
                    inner.notify_read(0);
                } else {
                    // The chunk record again, framed as the reader expects it.
                    let length = 9 + data.len();
                    let buf = inner.insert(length);
                    buf[0] = op::CHUNK;
                    buf[1..9].copy_from_slice(&(data.len() as u64).to_le_bytes());
                    buf[9..length].copy_from_slice(data);
                    inner.notify_read(length);
                    fed = true;
                }
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                match mcap::parse_record(opcode, data) {
                    Ok(record) => records.push(record.into_owned()),
                    Err(err) => {
                        let reason = err.to_string();
                        return (records, Some(ChunkError::BadRecord { reason }));
                    }
                }
            }
            Err(err) => return (records, Some(chunk_error(err))),
        }
    }
    (records, None)
}

fn chunk_error(err: McapError) -> ChunkError {
    match err {
        McapError::BadChunkCrc { saved, calculated } => ChunkError::BadCrc { saved, calculated },
        McapError::UnexpectedEof | McapError::UnexpectedEoc | McapError::RecordTooLarge { .. } => {
            ChunkError::Truncated
        }
        McapError::BadChunkLength { .. } | McapError::ChunkTooLarge(_) | McapError::Parse(_) => {
            ChunkError::BadHeader {
                reason: err.to_string(),
            }
        }
        other => ChunkError::Undecodable {
            reason: other.to_string(),
        },
    }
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
        // Magic, then the header record: opcode, length, body.
        let header_len = u64::from_le_bytes(bytes[9..17].try_into().unwrap()) as usize;
        let header_end = 8 + 9 + header_len;
        for cut in (20..bytes.len()).step_by(37) {
            if cut < header_end {
                let err = scan(Cursor::new(&bytes[..cut]), BadCrcPolicy::Keep, |_| {
                    Ok::<(), std::io::Error>(())
                })
                .unwrap_err();
                assert!(
                    matches!(err, ScanError::NoRecord { .. }),
                    "cut at {cut}: {err}"
                );
                continue;
            }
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

    /// Offset of the first chunk record's `uncompressed_size` field, and the chunk's
    /// compressed size.
    fn first_chunk_sizes(bytes: &[u8]) -> (usize, u64) {
        let mut at = 8;
        while bytes[at] != op::CHUNK {
            at += 9 + u64::from_le_bytes(bytes[at + 1..at + 9].try_into().unwrap()) as usize;
        }
        let field = at + 9 + 16;
        let compression_len =
            u32::from_le_bytes(bytes[field + 12..field + 16].try_into().unwrap()) as usize;
        let compressed_at = field + 16 + compression_len;
        let compressed =
            u64::from_le_bytes(bytes[compressed_at..compressed_at + 8].try_into().unwrap());
        (field, compressed)
    }

    #[test]
    fn a_chunk_declaring_more_than_its_bytes_can_hold_is_refused_before_decompression() {
        let intact = sample_file(100, 10, true);
        let (field, compressed) = first_chunk_sizes(&intact);
        for declared in [
            u64::MAX,
            MAX_CHUNK_UNCOMPRESSED_BYTES + 1,
            compressed * 32_768 + 1,
        ] {
            let mut bytes = intact.clone();
            bytes[field..field + 8].copy_from_slice(&declared.to_le_bytes());
            let (report, values) = count(&bytes);
            assert_eq!(report.chunk_problems.len(), 1, "{declared}: {report:?}");
            let problem = &report.chunk_problems[0];
            assert!(
                matches!(
                    &problem.error,
                    ChunkError::ImplausibleSize { uncompressed_size, compressed_size, limit, .. }
                        if *uncompressed_size == declared
                            && *compressed_size == compressed
                            && *limit == (compressed * 32_768).min(MAX_CHUNK_UNCOMPRESSED_BYTES)
                ),
                "{problem:?}"
            );
            // Only the first chunk's ten messages are lost.
            assert_eq!(values, (10..100).map(|i| i as f64).collect::<Vec<_>>());
        }
    }

    #[test]
    fn an_uncompressed_chunk_must_declare_its_own_size() {
        let options = WriterOptions {
            compression: crate::record::Compression::None,
            chunk_size_bytes: 1 << 20,
        };
        let mut writer = Ros2Writer::new(Cursor::new(Vec::new()), options).unwrap();
        let spec = TopicSpec::new("x", "pkg/msg/X", "float64 v\n", QosProfile::default());
        let channel = writer.add_topic(&spec).unwrap();
        for i in 0..20u64 {
            let payload = serialize_cdr(&(i as f64)).unwrap();
            writer.write(channel, i, i, &payload).unwrap();
        }
        let mut bytes = writer.finish().unwrap().0.into_inner();
        let (field, compressed) = first_chunk_sizes(&bytes);
        bytes[field..field + 8].copy_from_slice(&(compressed + 1).to_le_bytes());
        let (report, values) = count(&bytes);
        assert!(values.is_empty());
        assert!(
            matches!(
                report.chunk_problems[0].error,
                ChunkError::ImplausibleSize { .. }
            ),
            "{report:?}"
        );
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
