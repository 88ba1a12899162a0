//! Loading a recording for replay: its replayable channels and its messages in log-time order.
//!
//! Messages are held in memory (a simulated hour at default rates is about 100 MB of CDR) and
//! sorted by `log_time` (stable, so equal stamps keep file order): a writer may interleave
//! topics slightly out of order, a replay must not.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufReader;
use std::path::Path;

use crate::record::profile::{QosProfile, MESSAGE_ENCODING, QOS_METADATA_KEY};
use crate::record::scan::{scan, BadCrcPolicy, ScanEvent};
use crate::record::topic_matches;

use super::ReplayError;

/// One topic to republish.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayChannel {
    /// Fully qualified topic name as recorded.
    pub topic: String,
    /// ROS type name from the schema (`pkg/msg/Type`).
    pub type_name: String,
    /// The recorded publisher QoS (`offered_qos_profiles`), or ROS defaults when absent.
    pub qos: QosProfile,
    /// The recorded schema's encoding (`ros2msg`) and text, for the live view.
    pub schema_encoding: String,
    /// See `schema_encoding`.
    pub schema_data: Vec<u8>,
    /// Messages of this channel in the recording.
    pub messages: u64,
}

impl ReplayChannel {
    /// `(package, type)` of the type name, e.g. `("sh_cardio_msgs", "Heartbeat")`.
    pub fn package_and_type(&self) -> Option<(&str, &str)> {
        let mut parts = self.type_name.split('/');
        let package = parts.next()?;
        let last = parts.next_back()?;
        Some((package, last))
    }
}

/// One recorded message.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayMessage {
    /// Index into [`Recording::channels`].
    pub channel: usize,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    /// CDR with its encapsulation header.
    pub payload: Vec<u8>,
}

/// A recording ready to replay.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Recording {
    pub channels: Vec<ReplayChannel>,
    /// In log-time order.
    pub messages: Vec<ReplayMessage>,
    /// Channels left out and why (`topic → reason`).
    pub skipped: BTreeMap<String, String>,
}

impl Recording {
    /// Index of the channel with this topic.
    pub fn channel_index(&self, topic: &str) -> Option<usize> {
        self.channels.iter().position(|c| c.topic == topic)
    }
}

/// Reads `path`; only `topics` if not empty (relative or absolute names).
pub fn load(path: &Path, topics: &[String]) -> Result<Recording, ReplayError> {
    let read_err = |reason: String| ReplayError::Read {
        path: path.to_path_buf(),
        reason,
    };
    let file = File::open(path).map_err(|e| read_err(e.to_string()))?;
    // id → (name, encoding, data)
    let mut schemas: BTreeMap<u16, (String, String, Vec<u8>)> = BTreeMap::new();
    let mut by_id: BTreeMap<u16, usize> = BTreeMap::new();
    let mut out = Recording::default();
    let wanted = |topic: &str| topics.is_empty() || topics.iter().any(|t| topic_matches(topic, t));
    let report = scan(
        BufReader::with_capacity(1 << 20, file),
        BadCrcPolicy::Drop,
        |event| {
            match event {
                ScanEvent::Schema {
                    id,
                    name,
                    encoding,
                    data,
                } => {
                    schemas.insert(id, (name.to_string(), encoding.to_string(), data.to_vec()));
                }
                ScanEvent::Channel(c) => {
                    if !wanted(&c.topic) || by_id.contains_key(&c.id) {
                        return Ok(());
                    }
                    if c.message_encoding != MESSAGE_ENCODING {
                        out.skipped.insert(
                            c.topic,
                            format!(
                                "message encoding {:?}, expected \"cdr\"",
                                c.message_encoding
                            ),
                        );
                        return Ok(());
                    }
                    let Some((type_name, schema_encoding, schema_data)) =
                        schemas.get(&c.schema_id).cloned()
                    else {
                        out.skipped
                            .insert(c.topic, "channel has no schema (type unknown)".into());
                        return Ok(());
                    };
                    let qos = c
                        .metadata
                        .get(QOS_METADATA_KEY)
                        .and_then(|y| QosProfile::from_rosbag2_yaml(y))
                        .unwrap_or_default();
                    // Two channels on one topic (e.g. files joined): publish them as one.
                    let index = match out.channels.iter().position(|x| x.topic == c.topic) {
                        Some(i) => i,
                        None => {
                            out.channels.push(ReplayChannel {
                                topic: c.topic,
                                type_name,
                                qos,
                                schema_encoding,
                                schema_data,
                                messages: 0,
                            });
                            out.channels.len() - 1
                        }
                    };
                    by_id.insert(c.id, index);
                }
                ScanEvent::Message { header, data } => {
                    if let Some(&channel) = by_id.get(&header.channel_id) {
                        out.channels[channel].messages += 1;
                        out.messages.push(ReplayMessage {
                            channel,
                            log_time_ns: header.log_time,
                            publish_time_ns: header.publish_time,
                            payload: data.to_vec(),
                        });
                    }
                }
                _ => {}
            }
            Ok::<(), std::convert::Infallible>(())
        },
    )
    .map_err(|e| read_err(crate::error_text::one_line(&e)))?;
    if let Some((offset, why)) = report.stopped {
        log::warn!(
            "{}: reading stopped at byte {offset} ({why}); replaying what came before",
            path.display()
        );
    }
    out.messages.sort_by_key(|m| m.log_time_ns);
    if out.messages.is_empty() {
        return Err(ReplayError::Empty {
            path: path.to_path_buf(),
            reason: if out.channels.is_empty() {
                format!(
                    "no replayable channel selected (skipped: {:?})",
                    out.skipped
                )
            } else {
                "the selected channels have no messages".into()
            },
        });
    }
    Ok(out)
}
