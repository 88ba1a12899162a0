//! Which of the node's topics a recording holds, decided once when the node advertises them:
//! the [`TopicSpec`] of each recorded topic (schema, QoS for rosbag2) in [`TopicKey`] order, and
//! the key of each node topic index, so that recording a message is an index, not a name
//! match.
//!
//! A topic is recorded when `record.topics` selects it and its type has a schema
//! ([`schema_by_ros_name`]); a new topic the node advertises with a known type is recorded
//! without any change here.

use crate::interfaces::schema_by_ros_name;
use crate::ports::TopicInfo;
use crate::ports::TopicQos;

use super::profile::{QosDurability, QosProfile, QosReliability, TopicSpec};
use super::recorder::TopicKey;
use super::RecordConfig;

/// The recorded topics of one node.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedTopics {
    /// The recorded topics, a [`TopicKey`] being a position in this list.
    specs: Vec<TopicSpec>,
    /// The key of each of the node's topics, by the index the node publishes it under; `None`
    /// where the topic is not recorded.
    keys: Vec<Option<TopicKey>>,
}

impl RecordedTopics {
    /// The topics of `topics` that `config` records, with `config.qos_layout`. Logs a warning
    /// for a type without a schema and for a `record.topics` entry that names no topic.
    pub fn new(topics: &[TopicInfo], config: &RecordConfig) -> Self {
        let mut specs = Vec::new();
        let mut keys = Vec::with_capacity(topics.len());
        for info in topics {
            let ros_name = info.type_name.ros_name();
            let Some(schema) = schema_by_ros_name(&ros_name) else {
                log::warn!(
                    "recorder: no schema for {ros_name}; {} is not recorded",
                    info.topic
                );
                keys.push(None);
                continue;
            };
            if !config.selects(&info.topic) {
                keys.push(None);
                continue;
            }
            keys.push(Some(TopicKey(specs.len() as u16)));
            specs.push(TopicSpec {
                qos_layout: config.qos_layout,
                ..TopicSpec::new(
                    info.topic.clone(),
                    ros_name,
                    schema.ros2msg,
                    offered_qos(info.qos),
                )
            });
        }
        for entry in &config.topics {
            if !topics
                .iter()
                .any(|info| super::topic_matches(&info.topic, entry))
            {
                let names: Vec<&str> = topics.iter().map(|t| t.topic.as_str()).collect();
                log::warn!(
                    "recorder: record.topics entry `{entry}` names none of the node's topics ({}); \
                     it records nothing",
                    names.join(", ")
                );
            }
        }
        Self { specs, keys }
    }

    /// The key of the node's topic `index`; `None` if it is not recorded.
    pub fn key(&self, index: usize) -> Option<TopicKey> {
        self.keys.get(index).copied().flatten()
    }

    /// The recorded topics in key order (what a [`super::Recorder`] is started with).
    pub fn specs(&self) -> &[TopicSpec] {
        &self.specs
    }
}

/// The node's offered QoS in rosbag2's terms.
fn offered_qos(qos: TopicQos) -> QosProfile {
    QosProfile {
        reliability: if qos.reliable {
            QosReliability::Reliable
        } else {
            QosReliability::BestEffort
        },
        durability: if qos.transient_local {
            QosDurability::TransientLocal
        } else {
            QosDurability::Volatile
        },
        depth: Some(qos.depth as u32),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::{BloodPressure, Heartbeat, RosInterface, TypeName};

    fn info(topic: &str, type_name: TypeName) -> TopicInfo {
        TopicInfo {
            topic: topic.into(),
            type_name,
            qos: TopicQos {
                reliable: true,
                transient_local: false,
                depth: 10,
            },
        }
    }

    #[test]
    fn keys_are_positions_among_the_selected_topics_and_unselected_ones_have_none() {
        let topics = [
            info("/ns/blood_pressure", BloodPressure::TYPE),
            info("/ns/heartbeat", Heartbeat::TYPE),
            info("/ns/heartbeat_copy", Heartbeat::TYPE),
        ];
        let config = RecordConfig {
            topics: vec!["heartbeat".into(), "/ns/heartbeat_copy".into()],
            ..RecordConfig::default()
        };
        let recorded = RecordedTopics::new(&topics, &config);
        assert_eq!(recorded.key(0), None);
        assert_eq!(recorded.key(1), Some(TopicKey(0)));
        assert_eq!(recorded.key(2), Some(TopicKey(1)));
        assert_eq!(recorded.key(3), None, "an index the node never advertised");
        let names: Vec<&str> = recorded.specs().iter().map(|s| s.topic.as_str()).collect();
        assert_eq!(names, ["/ns/heartbeat", "/ns/heartbeat_copy"]);
    }

    #[test]
    fn every_topic_with_a_schema_is_recorded_by_default_with_its_offered_qos() {
        let mut status = info("/status", crate::interfaces::SimulationStatus::TYPE);
        status.qos = TopicQos {
            reliable: false,
            transient_local: true,
            depth: 1,
        };
        let recorded = RecordedTopics::new(&[status], &RecordConfig::default());
        assert_eq!(recorded.key(0), Some(TopicKey(0)));
        let qos = recorded.specs()[0].qos;
        assert_eq!(qos.reliability, QosReliability::BestEffort);
        assert_eq!(qos.durability, QosDurability::TransientLocal);
        assert_eq!(qos.depth, Some(1));
    }
}
