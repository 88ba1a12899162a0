//! [`Ros2Writer`]: an MCAP writer that follows the ROS 2 profile, generic over
//! `W: Write + Seek` and free of threads and clocks (the [`super::recorder`] drives it).

use std::collections::BTreeMap;
use std::io::{Seek, Write};

use mcap::records::{MessageHeader, Metadata};
use mcap::{McapResult, WriteOptions, Writer};

use super::profile::{TopicSpec, MESSAGE_ENCODING, PROFILE, SCHEMA_ENCODING};
use super::Compression;

/// Handle of a topic registered with a [`Ros2Writer`] (its MCAP channel id).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ChannelId(pub u16);

/// Name of the metadata record that says how to reproduce a recording.
pub const RUN_METADATA_NAME: &str = "sh_cardio.run";

/// Writer options that matter for a live recording.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WriterOptions {
    /// Chunk compression.
    pub compression: Compression,
    /// Target uncompressed chunk size in bytes.
    pub chunk_size_bytes: u64,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            chunk_size_bytes: 256 * 1024,
        }
    }
}

impl WriterOptions {
    fn mcap_options(&self) -> WriteOptions {
        let compression = match self.compression {
            Compression::Zstd => Some(mcap::Compression::Zstd),
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::None => None,
        };
        WriteOptions::new()
            .profile(PROFILE)
            .library(super::library_string())
            .compression(compression)
            .chunk_size(Some(self.chunk_size_bytes))
            // One thread: the recorder must stay a small, predictable load on a shared core.
            .compression_threads(0)
    }
}

/// Totals of what a [`Ros2Writer`] has written.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct WriterStats {
    /// Messages per topic.
    pub messages_per_topic: BTreeMap<String, u64>,
    /// All messages.
    pub messages: u64,
    /// Smallest and largest `log_time` in ns, if any message was written.
    pub log_time_range_ns: Option<(u64, u64)>,
}

/// A ROS 2 profile MCAP writer: registers topics as schema + channel pairs, writes CDR
/// payloads with per-channel sequence numbers, and the run metadata record.
pub struct Ros2Writer<W: Write + Seek> {
    inner: Writer<W>,
    topics: Vec<(ChannelId, String)>,
    sequences: BTreeMap<u16, u32>,
    stats: WriterStats,
}

impl<W: Write + Seek> Ros2Writer<W> {
    /// Starts a file on `sink` (writes the magic and the header record).
    pub fn new(sink: W, options: WriterOptions) -> McapResult<Self> {
        Ok(Self {
            inner: options.mcap_options().create(sink)?,
            topics: Vec::new(),
            sequences: BTreeMap::new(),
            stats: WriterStats::default(),
        })
    }

    /// Adds the topic's schema (`ros2msg`) and channel (`cdr`, `offered_qos_profiles`).
    /// Adding the same spec twice returns the same channel.
    pub fn add_topic(&mut self, spec: &TopicSpec) -> McapResult<ChannelId> {
        let schema_id =
            self.inner
                .add_schema(&spec.type_name, SCHEMA_ENCODING, spec.definition.as_bytes())?;
        let channel_id = self.inner.add_channel(
            schema_id,
            &spec.topic,
            MESSAGE_ENCODING,
            &spec.channel_metadata(),
        )?;
        let id = ChannelId(channel_id);
        if !self.topics.iter().any(|(c, _)| *c == id) {
            self.topics.push((id, spec.topic.clone()));
            self.stats
                .messages_per_topic
                .entry(spec.topic.clone())
                .or_insert(0);
        }
        Ok(id)
    }

    /// Writes a metadata record (`name` plus string pairs).
    pub fn write_metadata(
        &mut self,
        name: &str,
        metadata: &BTreeMap<String, String>,
    ) -> McapResult<()> {
        self.inner.write_metadata(&Metadata {
            name: name.to_string(),
            metadata: metadata.clone(),
        })
    }

    /// Writes one message: `payload` is the CDR encapsulation header plus body; times in ns.
    pub fn write(
        &mut self,
        channel: ChannelId,
        log_time_ns: u64,
        publish_time_ns: u64,
        payload: &[u8],
    ) -> McapResult<()> {
        let sequence = self.sequences.entry(channel.0).or_insert(0);
        *sequence = sequence.wrapping_add(1);
        self.inner.write_to_known_channel(
            &MessageHeader {
                channel_id: channel.0,
                sequence: *sequence,
                log_time: log_time_ns,
                publish_time: publish_time_ns,
            },
            payload,
        )?;
        self.stats.messages += 1;
        if let Some((_, topic)) = self.topics.iter().find(|(c, _)| *c == channel) {
            if let Some(count) = self.stats.messages_per_topic.get_mut(topic) {
                *count += 1;
            }
        }
        self.stats.log_time_range_ns = Some(match self.stats.log_time_range_ns {
            None => (log_time_ns, log_time_ns),
            Some((lo, hi)) => (lo.min(log_time_ns), hi.max(log_time_ns)),
        });
        Ok(())
    }

    /// Ends the open chunk and flushes it to the sink, so a reader (or `recover`) sees every
    /// message written so far even if the process dies next.
    pub fn flush(&mut self) -> McapResult<()> {
        self.inner.flush()
    }

    /// What has been written so far.
    pub fn stats(&self) -> &WriterStats {
        &self.stats
    }

    /// Writes the summary section (schemas, channels, statistics, chunk and metadata indexes)
    /// and the footer, and hands back the sink.
    pub fn finish(mut self) -> McapResult<(W, WriterStats)> {
        self.inner.finish()?;
        let stats = std::mem::take(&mut self.stats);
        Ok((self.inner.into_inner(), stats))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::profile::{serialize_cdr, QosProfile};
    use std::io::Cursor;

    fn spec() -> TopicSpec {
        TopicSpec::new("x", "pkg/msg/X", "float64 v\n", QosProfile::default())
    }

    #[test]
    fn a_finished_file_reads_back_with_profile_schema_channel_and_messages() {
        let mut writer =
            Ros2Writer::new(Cursor::new(Vec::new()), WriterOptions::default()).unwrap();
        let channel = writer.add_topic(&spec()).unwrap();
        assert_eq!(writer.add_topic(&spec()).unwrap(), channel);
        writer
            .write_metadata(
                RUN_METADATA_NAME,
                &BTreeMap::from([("seed".into(), "7".into())]),
            )
            .unwrap();
        for i in 0..1000u64 {
            let payload = serialize_cdr(&(i as f64)).unwrap();
            writer
                .write(channel, 1_000 + i, 2_000 + i, &payload)
                .unwrap();
        }
        let (sink, stats) = writer.finish().unwrap();
        assert_eq!(stats.messages, 1000);
        assert_eq!(stats.messages_per_topic["/x"], 1000);
        assert_eq!(stats.log_time_range_ns, Some((1_000, 1_999)));
        let bytes = sink.into_inner();

        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let stats = summary.stats.unwrap();
        assert_eq!(stats.message_count, 1000);
        assert_eq!(summary.metadata_indexes.len(), 1);
        let messages: Vec<_> = mcap::MessageStream::new(&bytes)
            .unwrap()
            .collect::<Result<_, _>>()
            .unwrap();
        assert_eq!(messages.len(), 1000);
        let first = &messages[0];
        assert_eq!(first.channel.topic, "/x");
        assert_eq!(first.channel.message_encoding, "cdr");
        assert!(first.channel.metadata["offered_qos_profiles"].starts_with("- history: 1"));
        let schema = first.channel.schema.as_ref().unwrap();
        assert_eq!(schema.name, "pkg/msg/X");
        assert_eq!(schema.encoding, "ros2msg");
        assert_eq!(first.sequence, 1);
        assert_eq!(messages[999].sequence, 1000);
        assert_eq!(messages[999].publish_time, 2_999);
        assert_eq!(&messages[5].data[..4], &[0, 1, 0, 0]);
    }
}
