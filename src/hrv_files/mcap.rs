//! The `heartbeat` topic of an MCAP recording: this node's recorder or a rosbag2 bag, read
//! with the project's truncation-tolerant scanner ([`crate::record::scan`]) and decoded with
//! the message mirror [`crate::interfaces::Heartbeat`].
//!
//! A channel counts when its topic is `heartbeat` in any namespace (`/heartbeat`,
//! `/patient1/heartbeat`) and its schema is `sh_cardio_msgs/msg/Heartbeat`. With several such
//! topics the caller names one (`--topic`). Beats are in log-time order (a stable sort, as the
//! replay orders them); their time is `beat_time_s`, the model's time since start or reset, so
//! a recording made at `time_scale` 100 is analysed on the heart's own clock.
//! A payload that does not decode is counted and skipped; a damaged chunk is skipped as the
//! scanner skips it and a truncated tail ends the data (both reported in
//! [`BeatFile::stopped_early`]).

use std::collections::BTreeMap;
use std::io::BufReader;
use std::path::Path;

use crate::interfaces::{Heartbeat, RosInterface};
use crate::record::profile::deserialize_cdr;
use crate::record::scan::{scan, BadCrcPolicy, ScanEvent};
use crate::record::topic_matches;

use super::{BeatFile, FileBeat, HrvFileError, InputFormat};

/// The topic name (relative) the node publishes beats on.
pub const HEARTBEAT_TOPIC: &str = "heartbeat";

struct Found {
    /// channel id → topic, for heartbeat channels.
    heartbeat: BTreeMap<u16, String>,
    /// Every topic with its type, for the error message.
    topics: Vec<String>,
    /// (log time, topic, beat) in file order.
    messages: Vec<(u64, String, FileBeat)>,
    undecodable: u64,
}

/// Reads the heartbeat beats of the recording at `path`; `topic` chooses among several
/// heartbeat topics (a relative or absolute name, matched as the recorder matches topics).
pub fn read(path: &Path, topic: Option<&str>) -> Result<BeatFile, HrvFileError> {
    let file = std::fs::File::open(path).map_err(HrvFileError::io(path))?;
    let type_name = Heartbeat::TYPE.ros_name();
    let mut schemas: BTreeMap<u16, String> = BTreeMap::new();
    let mut found = Found {
        heartbeat: BTreeMap::new(),
        topics: Vec::new(),
        messages: Vec::new(),
        undecodable: 0,
    };
    let report = scan(
        BufReader::with_capacity(1 << 20, file),
        BadCrcPolicy::Drop,
        |event| {
            match event {
                ScanEvent::Schema { id, name, .. } => {
                    schemas.insert(id, name.to_string());
                }
                ScanEvent::Channel(c) => {
                    let schema = schemas.get(&c.schema_id).map_or("?", String::as_str);
                    let entry = format!("{} ({schema})", c.topic);
                    if !found.topics.contains(&entry) {
                        found.topics.push(entry);
                    }
                    if schema == type_name && topic_matches(&c.topic, HEARTBEAT_TOPIC) {
                        found.heartbeat.insert(c.id, c.topic.clone());
                    }
                }
                ScanEvent::Message { header, data } => {
                    if let Some(topic) = found.heartbeat.get(&header.channel_id) {
                        match deserialize_cdr::<Heartbeat>(data) {
                            Ok(m) => found.messages.push((
                                header.log_time,
                                topic.clone(),
                                FileBeat {
                                    beat_index: m.beat_index,
                                    time_s: m.beat_time_s,
                                    rr_s: m.rr_interval_s,
                                },
                            )),
                            Err(_) => found.undecodable += 1,
                        }
                    }
                }
                _ => {}
            }
            Ok::<(), std::convert::Infallible>(())
        },
    )
    .map_err(|e| HrvFileError::Mcap {
        path: path.into(),
        reason: crate::error_text::one_line(&e),
    })?;
    let chosen = choose_topic(path, &found, topic)?;
    let mut messages: Vec<(u64, FileBeat)> = found
        .messages
        .into_iter()
        .filter(|(_, t, _)| *t == chosen)
        .map(|(log_time, _, beat)| (log_time, beat))
        .collect();
    messages.sort_by_key(|(log_time, _)| *log_time);
    let mut damage: Vec<String> = report
        .chunk_problems
        .iter()
        .map(|p| format!("chunk at byte {} skipped: {}", p.offset, p.error))
        .collect();
    if let Some((offset, why)) = report.stopped {
        damage.push(format!("reading stopped at byte {offset}: {why}"));
    }
    Ok(BeatFile {
        format: InputFormat::Mcap,
        beats: messages.into_iter().map(|(_, b)| b).collect(),
        undecodable: found.undecodable,
        stopped_early: (!damage.is_empty()).then(|| damage.join("; ")),
        source: Some(chosen),
    })
}

/// The one heartbeat topic to read: the only one, or the one `wanted` names.
fn choose_topic(path: &Path, found: &Found, wanted: Option<&str>) -> Result<String, HrvFileError> {
    let mut candidates: Vec<&String> = found.heartbeat.values().collect();
    candidates.sort();
    candidates.dedup();
    if let Some(wanted) = wanted {
        candidates.retain(|t| topic_matches(t, wanted));
    }
    match candidates.as_slice() {
        [] => Err(HrvFileError::NoHeartbeatTopic {
            path: path.into(),
            topics: found.topics.clone(),
        }),
        [one] => Ok((*one).clone()),
        many => Err(HrvFileError::AmbiguousTopic {
            path: path.into(),
            topics: many.iter().map(|t| (*t).clone()).collect(),
        }),
    }
}
