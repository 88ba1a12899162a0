//! `sh_cardio mcap info FILE`: what a recording holds — topics with their types and message
//! counts, the time range, metadata records, and whether the file is complete. Read linearly
//! (see [`super::scan`]), so it also describes a truncated file.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::Path;

use super::scan::{scan, BadCrcPolicy, ScanError, ScanEvent, ScanReport};

/// One channel of a file.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Topic name as recorded (fully qualified for ROS 2 files).
    pub topic: String,
    /// Schema name (`pkg/msg/Type`), empty if the channel has no schema.
    pub type_name: String,
    /// Message encoding (`cdr` for ROS 2).
    pub message_encoding: String,
    /// Messages read on this channel.
    pub messages: u64,
    /// Smallest and largest log time in ns.
    pub log_time_range_ns: Option<(u64, u64)>,
    /// Channel metadata (for ROS 2: `offered_qos_profiles`).
    pub metadata: BTreeMap<String, String>,
}

/// What a file holds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FileInfo {
    /// Header profile (`ros2`).
    pub profile: String,
    /// Header library string (the writing program).
    pub library: String,
    /// Channels by id.
    pub topics: BTreeMap<u16, TopicInfo>,
    /// Messages read, all channels.
    pub messages: u64,
    /// Smallest and largest log time in ns, all channels.
    pub log_time_range_ns: Option<(u64, u64)>,
    /// Metadata records in file order.
    pub metadata: Vec<(String, BTreeMap<String, String>)>,
    /// How far reading got (complete or where it stopped, damaged chunks).
    pub scan: ScanReport,
}

/// Reads a file's [`FileInfo`].
pub fn info_file(path: &Path) -> Result<FileInfo, ScanError<std::convert::Infallible>> {
    let file = File::open(path)?;
    info(BufReader::with_capacity(1 << 20, file))
}

/// Reads a stream's [`FileInfo`].
pub fn info<R: Read>(input: R) -> Result<FileInfo, ScanError<std::convert::Infallible>> {
    let mut out = FileInfo::default();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let report = scan(input, BadCrcPolicy::Drop, |event| {
        match event {
            ScanEvent::Header(h) => {
                out.profile = h.profile;
                out.library = h.library;
            }
            ScanEvent::Schema { id, name, .. } => {
                schemas.insert(id, name.to_string());
            }
            ScanEvent::Channel(c) => {
                out.topics.entry(c.id).or_insert_with(|| TopicInfo {
                    type_name: schemas.get(&c.schema_id).cloned().unwrap_or_default(),
                    topic: c.topic,
                    message_encoding: c.message_encoding,
                    messages: 0,
                    log_time_range_ns: None,
                    metadata: c.metadata,
                });
            }
            ScanEvent::Message { header, .. } => {
                out.messages += 1;
                let t = header.log_time;
                widen(&mut out.log_time_range_ns, t);
                if let Some(topic) = out.topics.get_mut(&header.channel_id) {
                    topic.messages += 1;
                    widen(&mut topic.log_time_range_ns, t);
                }
            }
            ScanEvent::Metadata(m) => out.metadata.push((m.name, m.metadata)),
        }
        Ok(())
    })?;
    out.scan = report;
    Ok(out)
}

fn widen(range: &mut Option<(u64, u64)>, t: u64) {
    *range = Some(match *range {
        None => (t, t),
        Some((lo, hi)) => (lo.min(t), hi.max(t)),
    });
}

fn seconds(ns: u64) -> String {
    format!("{}.{:09}", ns / 1_000_000_000, ns % 1_000_000_000)
}

impl std::fmt::Display for FileInfo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(f, "profile:  {}", self.profile)?;
        writeln!(f, "library:  {}", self.library)?;
        writeln!(f, "messages: {}", self.messages)?;
        match self.log_time_range_ns {
            Some((lo, hi)) => writeln!(
                f,
                "start:    {} s\nend:      {} s\nduration: {:.3} s",
                seconds(lo),
                seconds(hi),
                (hi - lo) as f64 * 1e-9
            )?,
            None => writeln!(f, "time:     (no messages)")?,
        }
        let state = if self.scan.data_end_seen {
            "complete".to_string()
        } else {
            match &self.scan.stopped {
                Some((offset, why)) => {
                    format!("INCOMPLETE at byte {offset}: {why} (run `sh_cardio mcap recover`)")
                }
                None => "INCOMPLETE: no data-end record".to_string(),
            }
        };
        writeln!(f, "file:     {state}; {} chunks", self.scan.chunks)?;
        for p in &self.scan.chunk_problems {
            writeln!(
                f,
                "          damaged chunk at byte {}: {}",
                p.offset, p.error
            )?;
        }
        writeln!(f, "topics:")?;
        let width = self
            .topics
            .values()
            .map(|t| t.topic.len())
            .max()
            .unwrap_or(0);
        for t in self.topics.values() {
            let rate = match t.log_time_range_ns {
                Some((lo, hi)) if hi > lo && t.messages > 1 => {
                    format!(
                        "{:8.2} Hz",
                        (t.messages - 1) as f64 / ((hi - lo) as f64 * 1e-9)
                    )
                }
                _ => "        -   ".to_string(),
            };
            writeln!(
                f,
                "  {:width$}  {:>8} msgs  {rate}  {} [{}]",
                t.topic, t.messages, t.type_name, t.message_encoding
            )?;
        }
        if !self.metadata.is_empty() {
            writeln!(f, "metadata:")?;
            for (name, map) in &self.metadata {
                writeln!(f, "  {name}:")?;
                for (k, v) in map {
                    let lines = v.lines().count();
                    if lines > 1 {
                        // Long values (a whole config, rosbag2's metadata YAML): size only.
                        writeln!(f, "    {k}: <{lines} lines, {} bytes>", v.len())?;
                    } else {
                        writeln!(f, "    {k}: {v}")?;
                    }
                }
            }
        }
        Ok(())
    }
}
