//! Who else is in the ROS graph: the nodes other participants announce on
//! `ros_discovery_info` (`rmw_dds_common/msg/ParticipantEntitiesInfo`, transient-local, what
//! `ros2 node list` reads), heard for a while before a ward starts, so that a second process
//! given an overlapping index range sees the first's patients and refuses instead of
//! publishing a second `/patient_007` beside the first.
//!
//! Every RMW of ROS 2 (Fast DDS, Cyclone DDS) and ros2-client publish it, so this sees the
//! product's own processes and any ROS 2 node alike. It is a start-up check: two processes
//! started within the same listening time can still both start, and the graph is only as
//! complete as DDS discovery was by the end of the wait (docs/WARD.md says so).

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use ros2_client::builtin_topics::ros_discovery;
use ros2_client::entities_info::ParticipantEntitiesInfo;
use ros2_client::gid::Gid;
use rustdds::policy::{Durability, History, Reliability};
use rustdds::{QosPolicyBuilder, RTPSEntity, TopicKind};

use super::host::{create_err, CreateError, Host};

/// A ROS node another participant announces.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord)]
pub struct GraphNode {
    /// Its namespace, e.g. `/patient_007`.
    pub namespace: String,
    /// Its name, e.g. `sh_cardio`.
    pub name: String,
}

impl GraphNode {
    /// `/namespace/name`.
    pub fn fully_qualified(&self) -> String {
        if self.namespace.ends_with('/') {
            format!("{}{}", self.namespace, self.name)
        } else {
            format!("{}/{}", self.namespace, self.name)
        }
    }
}

/// Listens to `ros_discovery_info` on `host`'s participant for `listen` and returns every node
/// the other participants announce (their latest announcement each), sorted.
pub async fn nodes_of_others(host: &Host, listen: Duration) -> Result<Vec<GraphNode>, CreateError> {
    let participant = host.context().domain_participant();
    let own = Gid::from(participant.guid());
    let topic = participant
        .create_topic(
            ros_discovery::TOPIC_NAME.to_string(),
            ros_discovery::TYPE_NAME.to_string(),
            &ros_discovery::QOS_PUB,
            TopicKind::NoKey,
        )
        .map_err(create_err("ros_discovery_info"))?;
    // Transient-local and reliable, to be given each participant's latest announcement on
    // matching; a deep history so that many participants' announcements arriving together
    // are all kept until taken.
    let qos = QosPolicyBuilder::new()
        .durability(Durability::TransientLocal)
        .reliability(Reliability::Reliable {
            max_blocking_time: rustdds::Duration::ZERO,
        })
        .history(History::KeepLast { depth: 256 })
        .build();
    let subscriber = participant
        .create_subscriber(&qos)
        .map_err(create_err("ros_discovery_info subscriber"))?;
    let mut reader = subscriber
        .create_datareader_no_key_cdr::<ParticipantEntitiesInfo>(&topic, Some(qos))
        .map_err(create_err("ros_discovery_info reader"))?;
    let mut latest: BTreeMap<Gid, ParticipantEntitiesInfo> = BTreeMap::new();
    let end = Instant::now() + listen;
    loop {
        while let Ok(Some(sample)) = reader.take_next_sample() {
            let info = sample.into_value();
            if info.gid() != own {
                latest.insert(info.gid(), info);
            }
        }
        let now = Instant::now();
        if now >= end {
            break;
        }
        tokio::time::sleep((end - now).min(Duration::from_millis(50))).await;
    }
    let mut nodes: Vec<GraphNode> = latest
        .values()
        .flat_map(|info| info.nodes().iter())
        .map(|n| GraphNode {
            namespace: n.namespace().to_string(),
            name: n.name().to_string(),
        })
        .collect();
    nodes.sort();
    nodes.dedup();
    Ok(nodes)
}

/// The nodes of `seen` that have the same fully qualified name as one of `ours`.
pub fn taken<'a>(seen: &'a [GraphNode], ours: &[GraphNode]) -> Vec<&'a GraphNode> {
    seen.iter().filter(|n| ours.contains(n)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn node(namespace: &str, name: &str) -> GraphNode {
        GraphNode {
            namespace: namespace.into(),
            name: name.into(),
        }
    }

    #[test]
    fn a_node_is_taken_only_by_the_same_namespace_and_name() {
        let seen = [
            node("/patient_003", "sh_cardio"),
            node("/patient_004", "hrv"),
            node("/", "sh_cardio_ward_000_009"),
        ];
        let ours = [
            node("/patient_003", "sh_cardio"),
            node("/patient_004", "sh_cardio"),
        ];
        assert_eq!(taken(&seen, &ours), [&seen[0]]);
        assert_eq!(seen[0].fully_qualified(), "/patient_003/sh_cardio");
        assert_eq!(seen[2].fully_qualified(), "/sh_cardio_ward_000_009");
    }
}
