//! What makes an MCAP file a ROS 2 recording: the profile string, the schema and message
//! encodings, the `ros2msg` concatenated definition, the `offered_qos_profiles` channel
//! metadata as rosbag2 writes it, and the CDR encapsulation header on every payload.
//!
//! References: the MCAP ROS 2 profile (`docs/specification/profiles/ros2.md` in
//! foxglove/mcap) and rosbag2's `rosbag2_storage/qos.cpp`.

use std::collections::BTreeMap;

/// Header profile of a ROS 2 MCAP file.
pub const PROFILE: &str = "ros2";
/// Schema encoding: `.msg` text with dependencies appended.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding: OMG CDR with the RTPS encapsulation header.
pub const MESSAGE_ENCODING: &str = "cdr";
/// Channel metadata key holding the publisher's QoS as a YAML list.
pub const QOS_METADATA_KEY: &str = "offered_qos_profiles";
/// Encapsulation header of little-endian plain CDR (`CDR_LE`, options 0).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];
/// Encapsulation header of big-endian plain CDR (`CDR_BE`).
pub const CDR_BE_HEADER: [u8; 4] = [0x00, 0x00, 0x00, 0x00];
/// Separator between a definition and each dependency in a `ros2msg` schema (80 `=`).
pub const DEFINITION_SEPARATOR: &str =
    "================================================================================";

/// `builtin_interfaces/Time` as shipped by ROS 2 (comments dropped).
pub const BUILTIN_INTERFACES_TIME: &str = "int32 sec\nuint32 nanosec\n";
/// `std_msgs/Header` as shipped by ROS 2 (comments dropped).
pub const STD_MSGS_HEADER: &str = "builtin_interfaces/Time stamp\nstring frame_id\n";
/// `rosgraph_msgs/Clock` as shipped by ROS 2 (comments dropped).
pub const ROSGRAPH_MSGS_CLOCK: &str = "builtin_interfaces/Time clock\n";

/// Builds a `ros2msg` schema: the type's own `.msg` text, then for each dependency a line of 80
/// `=`, a line `MSG: pkg/Type` and that type's text — the layout rosbag2 and
/// `mcap-ros2-support` expect. Dependencies are named `pkg/Type` (no `/msg/`).
pub fn concatenated_definition(own: &str, dependencies: &[(&str, &str)]) -> String {
    let mut out = String::with_capacity(own.len() + 128 * dependencies.len());
    out.push_str(own.trim_end());
    out.push('\n');
    for (name, text) in dependencies {
        out.push_str(DEFINITION_SEPARATOR);
        out.push('\n');
        out.push_str("MSG: ");
        out.push_str(name);
        out.push('\n');
        out.push_str(text.trim_end());
        out.push('\n');
    }
    out
}

/// Prefixes a CDR body (as serialized from offset 0) with the little-endian encapsulation header.
pub fn frame_cdr_le(body: &[u8]) -> Vec<u8> {
    let mut out = Vec::with_capacity(body.len() + 4);
    out.extend_from_slice(&CDR_LE_HEADER);
    out.extend_from_slice(body);
    out
}

/// Serializes `message` as a ROS 2 payload: encapsulation header `CDR_LE`, then the
/// little-endian CDR body (alignment counted from the end of the header, as RTPS does).
pub fn serialize_cdr<T: serde::Serialize>(
    message: &T,
) -> Result<Vec<u8>, rustdds::serialization::Error> {
    let mut out = Vec::with_capacity(128);
    out.extend_from_slice(&CDR_LE_HEADER);
    rustdds::serialization::to_writer_with_rep_id(
        &mut out,
        message,
        rustdds::RepresentationIdentifier::CDR_LE,
    )?;
    Ok(out)
}

/// Why a payload could not be decoded.
#[derive(Debug, thiserror::Error)]
pub enum PayloadError {
    /// Fewer than the 4 bytes of the encapsulation header.
    #[error("payload has {got} bytes, expected at least the 4-byte CDR encapsulation header")]
    TooShort { got: usize },
    /// An encapsulation this reader does not decode (e.g. XCDR2 `0x0007`).
    #[error("unsupported CDR encapsulation {got:#06x}: expected CDR_LE 0x0001 or CDR_BE 0x0000")]
    Encapsulation { got: u16 },
    /// The CDR body does not match the type.
    #[error("CDR body does not decode as the expected type: {0}")]
    Cdr(#[from] rustdds::serialization::Error),
}

/// Decodes a ROS 2 payload (encapsulation header + CDR body) into `T`.
pub fn deserialize_cdr<T: serde::de::DeserializeOwned>(payload: &[u8]) -> Result<T, PayloadError> {
    if payload.len() < 4 {
        return Err(PayloadError::TooShort { got: payload.len() });
    }
    let kind = u16::from_be_bytes([payload[0], payload[1]]);
    let body = &payload[4..];
    let encoding = match kind {
        0x0001 => rustdds::RepresentationIdentifier::CDR_LE,
        0x0000 => rustdds::RepresentationIdentifier::CDR_BE,
        got => return Err(PayloadError::Encapsulation { got }),
    };
    Ok(rustdds::serialization::deserialize_from_cdr_with_rep_id::<T>(body, encoding)?.0)
}

/// Reliability of a publisher, as rosbag2 records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosReliability {
    #[default]
    Reliable,
    BestEffort,
}

/// Durability of a publisher, as rosbag2 records it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum QosDurability {
    #[default]
    Volatile,
    TransientLocal,
}

/// Name of the metadata record rosbag2's MCAP plugin reads for bag-level facts.
///
/// Newer rosbag2 (Jazzy; the current ros2/rosbag2 source) decodes `offered_qos_profiles` according to the bag metadata
/// version: integer enums below version 9, policy names from 9 (Jazzy) on. It takes the version
/// from this record's `serialized_metadata`; a `rosbag2` record *without* that key makes it
/// assume version 8, and with no record at all it assumes its own current version. So a file in
/// the [`QosLayout::Humble`] layout carries a `rosbag2` record with only `ROS_DISTRO`, which
/// Humble (whose plugin ignores the record and always reads integers) and newer rosbag2 (which
/// then read integers too) both accept; a [`QosLayout::Jazzy`] file carries none.
pub const ROSBAG2_METADATA_NAME: &str = "rosbag2";

/// Which rosbag2 layout `offered_qos_profiles` is written in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum QosLayout {
    /// rmw enum integers (`history: 1`), rosbag2 metadata version ≤ 8 (Humble; also what
    /// `rosbags` writes for version 8).
    #[default]
    Humble,
    /// Lower-case names (`history: keep_last`), rosbag2 metadata version 9 (Jazzy and later).
    Jazzy,
}

/// The part of a publisher's QoS that rosbag2 stores and replays. Deadline, lifespan and
/// liveliness lease are infinite (the ROS 2 defaults this node uses).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct QosProfile {
    pub reliability: QosReliability,
    pub durability: QosDurability,
    /// History depth; `None` means keep-all.
    pub depth: Option<u32>,
}

impl Default for QosProfile {
    fn default() -> Self {
        Self {
            reliability: QosReliability::Reliable,
            durability: QosDurability::Volatile,
            depth: Some(10),
        }
    }
}

/// rmw's "infinite" duration as rosbag2 serializes it (`RMW_DURATION_INFINITE` split in sec/nsec).
const INFINITE_SEC: i64 = 9_223_372_036;
const INFINITE_NSEC: i64 = 854_775_807;

impl QosProfile {
    /// The `offered_qos_profiles` value: a one-element YAML list in the integer-enum layout
    /// rosbag2 writes into MCAP channel metadata (rmw enum values: history keep_last 1 /
    /// keep_all 2; reliability reliable 1 / best_effort 2; durability transient_local 1 /
    /// volatile 2; liveliness automatic 1). `rosbags` and ROS 2 Humble parse this form; Jazzy
    /// parses it for files without a newer rosbag2 metadata version.
    pub fn to_rosbag2_yaml(&self) -> String {
        self.to_rosbag2_yaml_as(QosLayout::Humble)
    }

    /// The `offered_qos_profiles` value in the given layout.
    pub fn to_rosbag2_yaml_as(&self, layout: QosLayout) -> String {
        let (history, depth) = match self.depth {
            Some(depth) => (("1", "keep_last"), depth),
            None => (("2", "keep_all"), 0),
        };
        let reliability = match self.reliability {
            QosReliability::Reliable => ("1", "reliable"),
            QosReliability::BestEffort => ("2", "best_effort"),
        };
        let durability = match self.durability {
            QosDurability::TransientLocal => ("1", "transient_local"),
            QosDurability::Volatile => ("2", "volatile"),
        };
        let liveliness = ("1", "automatic");
        let pick = |(number, name): (&'static str, &'static str)| match layout {
            QosLayout::Humble => number,
            QosLayout::Jazzy => name,
        };
        let (history, reliability, durability, liveliness) = (
            pick(history),
            pick(reliability),
            pick(durability),
            pick(liveliness),
        );
        let inf = format!("    sec: {INFINITE_SEC}\n    nsec: {INFINITE_NSEC}");
        format!(
            "- history: {history}\n  depth: {depth}\n  reliability: {reliability}\n  durability: {durability}\n  deadline:\n{inf}\n  lifespan:\n{inf}\n  liveliness: {liveliness}\n  liveliness_lease_duration:\n{inf}\n  avoid_ros_namespace_conventions: false"
        )
    }

    /// Parses an `offered_qos_profiles` value written by rosbag2 (integer enums, Humble) or by
    /// newer rosbag2 (string enums such as `keep_last`, Jazzy). Uses the first profile of the
    /// list; `None` if the text is not such a list.
    pub fn from_rosbag2_yaml(text: &str) -> Option<Self> {
        let list: Vec<BTreeMap<String, serde_yaml::Value>> = serde_yaml::from_str(text).ok()?;
        let first = list.first()?;
        let word = |key: &str| -> Option<String> {
            match first.get(key)? {
                serde_yaml::Value::Number(n) => Some(n.to_string()),
                serde_yaml::Value::String(s) => Some(s.to_ascii_lowercase()),
                _ => None,
            }
        };
        let reliability = match word("reliability")?.as_str() {
            "2" | "best_effort" => QosReliability::BestEffort,
            _ => QosReliability::Reliable,
        };
        let durability = match word("durability")?.as_str() {
            "1" | "transient_local" => QosDurability::TransientLocal,
            _ => QosDurability::Volatile,
        };
        let depth = match word("history")?.as_str() {
            "2" | "keep_all" => None,
            _ => Some(
                first
                    .get("depth")
                    .and_then(serde_yaml::Value::as_u64)
                    .unwrap_or(10)
                    .max(1) as u32,
            ),
        };
        Some(Self {
            reliability,
            durability,
            depth,
        })
    }
}

/// One topic to record: its fully qualified name, ROS type, schema text and offered QoS.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSpec {
    /// Fully qualified topic name, e.g. `/blood_pressure` or `/patient1/blood_pressure`.
    pub topic: String,
    /// ROS 2 type name `pkg/msg/Type`, e.g. `sh_cardio_msgs/msg/BloodPressure`.
    pub type_name: String,
    /// The concatenated `ros2msg` definition (see [`concatenated_definition`]).
    pub definition: String,
    /// QoS the node's publisher offers.
    pub qos: QosProfile,
    /// Layout of the `offered_qos_profiles` metadata.
    pub qos_layout: QosLayout,
}

impl TopicSpec {
    /// A spec; a relative `topic` is made absolute (`blood_pressure` → `/blood_pressure`).
    pub fn new(
        topic: impl Into<String>,
        type_name: impl Into<String>,
        definition: impl Into<String>,
        qos: QosProfile,
    ) -> Self {
        let topic = topic.into();
        let topic = if topic.starts_with('/') {
            topic
        } else {
            format!("/{topic}")
        };
        Self {
            topic,
            type_name: type_name.into(),
            definition: definition.into(),
            qos,
            qos_layout: QosLayout::Humble,
        }
    }

    /// `/clock` with `rosgraph_msgs/msg/Clock` and the QoS rclcpp uses for it.
    pub fn clock() -> Self {
        Self::new(
            "/clock",
            "rosgraph_msgs/msg/Clock",
            concatenated_definition(
                ROSGRAPH_MSGS_CLOCK,
                &[("builtin_interfaces/Time", BUILTIN_INTERFACES_TIME)],
            ),
            QosProfile {
                reliability: QosReliability::BestEffort,
                durability: QosDurability::Volatile,
                depth: Some(1),
            },
        )
    }

    /// The channel metadata this topic gets in the file.
    pub fn channel_metadata(&self) -> BTreeMap<String, String> {
        BTreeMap::from([(
            QOS_METADATA_KEY.to_string(),
            self.qos.to_rosbag2_yaml_as(self.qos_layout),
        )])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn definition_appends_each_dependency_after_80_equals() {
        let text = concatenated_definition(
            "std_msgs/Header header\nfloat64 x\n",
            &[
                ("std_msgs/Header", STD_MSGS_HEADER),
                ("builtin_interfaces/Time", BUILTIN_INTERFACES_TIME),
            ],
        );
        let expected = format!(
            "std_msgs/Header header\nfloat64 x\n{sep}\nMSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n{sep}\nMSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n",
            sep = "=".repeat(80)
        );
        assert_eq!(text, expected);
    }

    #[test]
    fn qos_yaml_is_the_rosbag2_integer_layout_and_parses_back() {
        let qos = QosProfile {
            reliability: QosReliability::BestEffort,
            durability: QosDurability::TransientLocal,
            depth: Some(100),
        };
        let yaml = qos.to_rosbag2_yaml();
        assert!(yaml.starts_with("- history: 1\n  depth: 100\n  reliability: 2\n  durability: 1\n  deadline:\n    sec: 9223372036\n    nsec: 854775807\n"), "{yaml}");
        assert!(yaml.ends_with("avoid_ros_namespace_conventions: false"));
        assert_eq!(QosProfile::from_rosbag2_yaml(&yaml), Some(qos));
    }

    #[test]
    fn the_jazzy_layout_names_the_policies_and_parses_back() {
        let qos = QosProfile::default();
        let yaml = qos.to_rosbag2_yaml_as(QosLayout::Jazzy);
        assert!(yaml.starts_with("- history: keep_last\n  depth: 10\n  reliability: reliable\n  durability: volatile\n"), "{yaml}");
        assert!(yaml.contains("  liveliness: automatic\n"));
        assert_eq!(QosProfile::from_rosbag2_yaml(&yaml), Some(qos));
    }

    #[test]
    fn jazzy_string_qos_parses() {
        let yaml = "- history: keep_all\n  depth: 0\n  reliability: best_effort\n  durability: volatile\n  deadline:\n    sec: 0\n    nsec: 0\n  lifespan:\n    sec: 0\n    nsec: 0\n  liveliness: automatic\n  liveliness_lease_duration:\n    sec: 0\n    nsec: 0\n  avoid_ros_namespace_conventions: false";
        let qos = QosProfile::from_rosbag2_yaml(yaml).unwrap();
        assert_eq!(qos.reliability, QosReliability::BestEffort);
        assert_eq!(qos.depth, None);
    }

    #[derive(Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Stamped {
        sec: i32,
        nanosec: u32,
        frame_id: String,
        value: f64,
    }

    #[test]
    fn cdr_payload_has_the_encapsulation_header_and_aligns_after_it() {
        let msg = Stamped {
            sec: 1,
            nanosec: 2,
            frame_id: "a".into(),
            value: 0.5,
        };
        let bytes = serialize_cdr(&msg).unwrap();
        // header, sec, nanosec, string length 2 + "a\0", 2 padding bytes to 8-alignment
        // relative to the body, then the f64.
        let mut expected = vec![0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 2, 0, 0, 0, b'a', 0];
        expected.extend_from_slice(&[0, 0]);
        expected.extend_from_slice(&0.5f64.to_le_bytes());
        assert_eq!(bytes, expected);
        assert_eq!(deserialize_cdr::<Stamped>(&bytes).unwrap(), msg);
    }

    #[test]
    fn short_or_foreign_payloads_are_refused_with_what_was_found() {
        assert!(matches!(
            deserialize_cdr::<Stamped>(&[0, 1]),
            Err(PayloadError::TooShort { got: 2 })
        ));
        assert!(matches!(
            deserialize_cdr::<Stamped>(&[0, 7, 0, 0, 1]),
            Err(PayloadError::Encapsulation { got: 7 })
        ));
    }
}
