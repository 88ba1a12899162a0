//! Rust mirrors of the ROS 2 interface package `sh_cardio_msgs` in `msg/`.
//!
//! The `.msg`/`.srv` files in `msg/` are the one source of truth for the wire types: ROS users
//! build them with `colcon build`, the MCAP recorder embeds their text as the `ros2msg` schema
//! ([`ros2msg_schema`]), and the serde structs here follow them field by field, in file order, so
//! that ros2-client's CDR serializer produces exactly what rclcpp/rclpy expect. The tests at the
//! bottom parse the files and fail if a struct and its file drift apart, and pin the CDR bytes.
//!
//! | module | owns |
//! |---|---|
//! | [`definition`] | a small `.msg`/`.srv` parser (fields in order, the `---` split) |
//! | [`builtin`] | upstream types used here: `builtin_interfaces/Time`, `std_msgs/Header`, `rosgraph_msgs/Clock` |
//! | [`messages`] | the topic types: the simulator's five, the HRV node's `HrvMetrics` and a ward monitor's `HrvSummary`, a ward's `Cohort` |
//! | [`services`] | the service request/response types and the [`services::RosService`] trait |

pub mod builtin;
pub mod definition;
pub mod messages;
pub mod services;

pub use builtin::{Clock, Header, Time};
pub use messages::{
    BloodPressure, Cohort, Ecg, Heartbeat, HrvMetrics, HrvSummary, NeuralActivity, SimulationStatus,
};
pub use services::{
    CommandResponse, ComputeHrv, ComputeHrvRequest, ComputeHrvResponse, Reset, ResetRequest,
    RosService, SetDelays, SetDelaysRequest, SetNoise, SetNoiseRequest, StartRecording,
    StartRecordingRequest, StartRecordingResponse, StopRecording, StopRecordingRequest,
    StopRecordingResponse,
};

/// The ROS 2 package name of the interfaces in `msg/`.
pub const PACKAGE: &str = "sh_cardio_msgs";

/// The 4-byte encapsulation header of a CDR little-endian payload (`CDR_LE`, options 0), as it
/// starts every serialized message on the wire and in MCAP/rosbag2 files.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// Whether a type comes from a `.msg` file or from one half of a `.srv` file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterfaceKind {
    /// A message (`pkg/msg/Name`).
    Msg,
    /// The request half of a service (`pkg/srv/Name_Request`).
    Request,
    /// The response half of a service (`pkg/srv/Name_Response`).
    Response,
}

/// The name of a ROS 2 interface type, from which its ROS and DDS spellings follow.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TypeName {
    /// Package, e.g. `sh_cardio_msgs`.
    pub package: &'static str,
    /// Message or service part.
    pub kind: InterfaceKind,
    /// Type name as in the file name, e.g. `Heartbeat` or `SetDelays`.
    pub name: &'static str,
}

impl TypeName {
    /// A message type `package/msg/name`.
    pub const fn msg(package: &'static str, name: &'static str) -> TypeName {
        TypeName {
            package,
            kind: InterfaceKind::Msg,
            name,
        }
    }

    /// The request or response half of service `package/srv/name`.
    pub fn srv_part(package: &'static str, name: &'static str, part: &str) -> TypeName {
        let kind = if part == "Request" {
            InterfaceKind::Request
        } else {
            InterfaceKind::Response
        };
        TypeName {
            package,
            kind,
            name,
        }
    }

    fn folder_and_name(&self) -> (&'static str, String) {
        match self.kind {
            InterfaceKind::Msg => ("msg", self.name.to_string()),
            InterfaceKind::Request => ("srv", format!("{}_Request", self.name)),
            InterfaceKind::Response => ("srv", format!("{}_Response", self.name)),
        }
    }

    /// The ROS 2 type name, e.g. `sh_cardio_msgs/msg/Heartbeat` (what `ros2 topic info` and
    /// MCAP schemas show).
    pub fn ros_name(&self) -> String {
        let (folder, name) = self.folder_and_name();
        format!("{}/{folder}/{name}", self.package)
    }

    /// The short form used inside `.msg` files and after `MSG:` in schemas, e.g. `std_msgs/Header`.
    pub fn resource_name(&self) -> String {
        format!("{}/{}", self.package, self.folder_and_name().1)
    }

    /// The DDS type name the ROS 2 RMWs register, e.g. `sh_cardio_msgs::msg::dds_::Heartbeat_`.
    pub fn dds_name(&self) -> String {
        let (folder, name) = self.folder_and_name();
        format!("{}::{folder}::dds_::{name}_", self.package)
    }

    /// The name as ros2-client wants it for creating topics.
    pub fn message_type_name(&self) -> ros2_client::MessageTypeName {
        ros2_client::MessageTypeName::new(self.package, self.name)
    }
}

/// A type another one uses, with its definition text (for the `ros2msg` schema).
#[derive(Debug, Clone, Copy)]
pub struct Dependency {
    /// Its name.
    pub type_name: TypeName,
    /// Its `.msg` text.
    pub definition: &'static str,
}

impl Dependency {
    /// The dependency entry for interface `T`.
    pub const fn of<T: RosInterface>() -> Dependency {
        Dependency {
            type_name: T::TYPE,
            definition: T::DEFINITION,
        }
    }
}

/// A message type that has a `.msg` definition: its Rust mirror, name, text and dependencies.
pub trait RosInterface: ros2_client::Message + Default + Clone + Send + 'static {
    /// The type's name.
    const TYPE: TypeName;
    /// The `.msg` text, as in the file.
    const DEFINITION: &'static str;
    /// Every type it uses, directly or through another, each once, in the order the `ros2msg`
    /// schema lists them (depth first, as rosbag2 does).
    const DEPENDENCIES: &'static [Dependency];
}

/// The full `ros2msg` schema text for MCAP / rosbag2: the type's own `.msg` text, then for each
/// dependency a line of 80 `=`, a line `MSG: pkg/Type`, and its `.msg` text.
pub fn ros2msg_schema<T: RosInterface>() -> String {
    let mut schema = T::DEFINITION.trim_end().to_string();
    for dependency in T::DEPENDENCIES {
        schema.push('\n');
        schema.push_str(&"=".repeat(80));
        schema.push_str("\nMSG: ");
        schema.push_str(&dependency.type_name.resource_name());
        schema.push('\n');
        schema.push_str(dependency.definition.trim_end());
    }
    schema.push('\n');
    schema
}

/// Name, DDS name and `ros2msg` schema of one message type, for the recorder.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaInfo {
    /// e.g. `sh_cardio_msgs/msg/Heartbeat`.
    pub ros_name: String,
    /// e.g. `sh_cardio_msgs::msg::dds_::Heartbeat_`.
    pub dds_name: String,
    /// The concatenated `ros2msg` definition ([`ros2msg_schema`]).
    pub ros2msg: String,
}

impl SchemaInfo {
    /// The schema of `T`.
    pub fn of<T: RosInterface>() -> SchemaInfo {
        SchemaInfo {
            ros_name: T::TYPE.ros_name(),
            dds_name: T::TYPE.dds_name(),
            ros2msg: ros2msg_schema::<T>(),
        }
    }
}

/// Schemas of every type the node publishes (its five topics and `/clock`).
pub fn published_schemas() -> Vec<SchemaInfo> {
    vec![
        SchemaInfo::of::<BloodPressure>(),
        SchemaInfo::of::<NeuralActivity>(),
        SchemaInfo::of::<Heartbeat>(),
        SchemaInfo::of::<SimulationStatus>(),
        SchemaInfo::of::<Clock>(),
        SchemaInfo::of::<Ecg>(),
    ]
}

/// Looks a published type's schema up by ROS name (`sh_cardio_msgs/msg/Heartbeat`).
pub fn schema_by_ros_name(ros_name: &str) -> Option<SchemaInfo> {
    published_schemas()
        .into_iter()
        .find(|schema| schema.ros_name == ros_name)
}

/// A CDR encoding or decoding failure.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    /// The payload does not start with the `CDR_LE`/`CDR_BE` encapsulation header.
    #[error("CDR payload header: expected 00 01 00 00 or 00 00 00 00, got {got:02x?}")]
    BadEncapsulation {
        /// The first bytes found (up to 4).
        got: Vec<u8>,
    },
    /// The serializer or deserializer failed (truncated data, bad string, ...).
    #[error("CDR (de)serialization: {0}")]
    Codec(#[from] rustdds::serialization::Error),
}

/// Serializes `value` as a complete CDR little-endian payload: [`CDR_LE_HEADER`] then the data,
/// byte for byte what the node sends on the wire and what rosbag2 stores.
pub fn to_cdr<T: serde::Serialize>(value: &T) -> Result<Vec<u8>, CdrError> {
    let mut bytes = CDR_LE_HEADER.to_vec();
    rustdds::serialization::to_writer_with_rep_id(
        &mut bytes,
        value,
        rustdds::RepresentationIdentifier::CDR_LE,
    )?;
    Ok(bytes)
}

/// Decodes a complete CDR payload (with its 4-byte header, either byte order).
pub fn from_cdr<T: serde::de::DeserializeOwned>(payload: &[u8]) -> Result<T, CdrError> {
    let encoding = match payload.get(..4) {
        Some([0x00, 0x01, _, _]) => rustdds::RepresentationIdentifier::CDR_LE,
        Some([0x00, 0x00, _, _]) => rustdds::RepresentationIdentifier::CDR_BE,
        _ => {
            return Err(CdrError::BadEncapsulation {
                got: payload.iter().take(4).copied().collect(),
            })
        }
    };
    let (value, _) =
        rustdds::serialization::deserialize_from_cdr_with_rep_id::<T>(&payload[4..], encoding)?;
    Ok(value)
}

#[cfg(test)]
mod field_recorder;

#[cfg(test)]
mod tests {
    use super::definition::{parse_fields, split_service, FieldDef};
    use super::field_recorder::record_fields;
    use super::*;

    /// The `.msg` type a Rust field of the recorded kind stands for.
    fn rust_kind_matches(msg_type: &str, rust_kind: &str) -> bool {
        // Nested types are recorded by their Rust struct name, which is the ROS type's base name.
        if let Some(element) = msg_type.strip_suffix("[]") {
            return rust_kind == "?[]"
                || rust_kind
                    .strip_suffix("[]")
                    .is_some_and(|kind| rust_kind_matches(element, kind));
        }
        let base = msg_type.rsplit('/').next().unwrap_or(msg_type);
        base == rust_kind
    }

    fn assert_mirrors<T: serde::Serialize + Default>(what: &str, definition: &str) {
        let file: Vec<FieldDef> = parse_fields(definition).unwrap();
        let rust = record_fields(&T::default());
        let file_names: Vec<&str> = file.iter().map(|f| f.name.as_str()).collect();
        let rust_names: Vec<&str> = rust.iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(
            rust_names, file_names,
            "{what}: Rust struct fields differ from the definition's fields"
        );
        for (field, (_, kind)) in file.iter().zip(&rust) {
            assert!(
                rust_kind_matches(&field.type_name, kind),
                "{what}.{}: definition says `{}`, Rust struct has `{kind}`",
                field.name,
                field.type_name
            );
        }
    }

    fn assert_value_mirrors<T: serde::Serialize>(what: &str, definition: &str, value: &T) {
        let file: Vec<FieldDef> = parse_fields(definition).unwrap();
        let rust = record_fields(value);
        assert_eq!(rust.len(), file.len(), "{what}: field count");
        for (field, (_, kind)) in file.iter().zip(&rust) {
            assert!(
                rust_kind_matches(&field.type_name, kind),
                "{what}.{}: definition says `{}`, Rust struct has `{kind}`",
                field.name,
                field.type_name
            );
        }
    }

    fn assert_service_mirrors<S: RosService>()
    where
        S::Request: serde::Serialize,
        S::Response: serde::Serialize,
    {
        let (request, response) = split_service(S::DEFINITION).unwrap();
        let request = if parse_fields(request).unwrap().is_empty() {
            // rosidl's placeholder member of an empty structure.
            "uint8 structure_needs_at_least_one_member\n"
        } else {
            request
        };
        assert_mirrors::<S::Request>(&format!("{}_Request", S::NAME), request);
        assert_mirrors::<S::Response>(&format!("{}_Response", S::NAME), response);
    }

    #[test]
    fn every_message_struct_mirrors_its_msg_file() {
        assert_mirrors::<BloodPressure>("BloodPressure", BloodPressure::DEFINITION);
        assert_mirrors::<NeuralActivity>("NeuralActivity", NeuralActivity::DEFINITION);
        assert_mirrors::<Heartbeat>("Heartbeat", Heartbeat::DEFINITION);
        assert_mirrors::<SimulationStatus>("SimulationStatus", SimulationStatus::DEFINITION);
        assert_mirrors::<Header>("Header", Header::DEFINITION);
        assert_mirrors::<Time>("Time", Time::DEFINITION);
        assert_mirrors::<Clock>("Clock", Clock::DEFINITION);
        assert_mirrors::<HrvMetrics>("HrvMetrics", HrvMetrics::DEFINITION);
        // A sequence's element kind shows only when it has an element.
        let listed = HrvMetrics {
            not_computed: vec!["sdnn_ms:undefined".into()],
            ..HrvMetrics::default()
        };
        assert_value_mirrors("HrvMetrics", HrvMetrics::DEFINITION, &listed);
        let cohort = Cohort {
            patient_index: vec![7],
            patient_namespace: vec!["/patient_007".into()],
            patient_seed: vec![1],
            patient_values: vec!["{}".into()],
            ..Cohort::default()
        };
        assert_value_mirrors("Cohort", Cohort::DEFINITION, &cohort);
        let summary = HrvSummary {
            patient_namespace: vec!["/patient_007".into()],
            patient_regime: vec!["regular".into()],
            patient_rr_distinct: vec![1],
            patient_window_end_s: vec![300.0],
            patient_beats_used: vec![290],
            patient_mean_hr_bpm: vec![60.0],
            patient_sdnn_ms: vec![1.0],
            patient_rmssd_ms: vec![1.0],
            patient_beats_received: vec![300],
            patient_beats_refused: vec![0],
            patient_beats_missing: vec![0],
            patient_source_restarts: vec![0],
            ..HrvSummary::default()
        };
        assert_value_mirrors("HrvSummary", HrvSummary::DEFINITION, &summary);
        let block = Ecg {
            samples_mv: vec![0.5],
            r_peak_offsets: vec![0],
            r_peak_beat_indices: vec![3],
            ..Ecg::default()
        };
        assert_mirrors::<Ecg>("Ecg", Ecg::DEFINITION);
        assert_value_mirrors("Ecg", Ecg::DEFINITION, &block);
    }

    #[test]
    fn every_service_struct_mirrors_its_srv_file() {
        assert_service_mirrors::<SetDelays>();
        assert_service_mirrors::<SetNoise>();
        assert_service_mirrors::<Reset>();
        assert_service_mirrors::<StartRecording>();
        assert_service_mirrors::<StopRecording>();
        assert_service_mirrors::<ComputeHrv>();
    }

    #[test]
    fn the_drift_check_notices_a_missing_field() {
        let result = std::panic::catch_unwind(|| {
            assert_mirrors::<Time>("Time", "int32 sec\nuint32 nanosec\nint32 extra\n")
        });
        assert!(
            result.is_err(),
            "a field only in the file must fail the check"
        );
        let result = std::panic::catch_unwind(|| {
            assert_mirrors::<Time>("Time", "int32 sec\nint32 nanosec\n")
        });
        assert!(result.is_err(), "a type mismatch must fail the check");
    }

    #[test]
    fn the_cmake_file_lists_every_interface_file() {
        let cmake = include_str!("../msg/CMakeLists.txt");
        for file in [
            "msg/BloodPressure.msg",
            "msg/NeuralActivity.msg",
            "msg/Heartbeat.msg",
            "msg/SimulationStatus.msg",
            "srv/SetDelays.srv",
            "srv/SetNoise.srv",
            "srv/Reset.srv",
            "srv/StartRecording.srv",
            "srv/StopRecording.srv",
            "msg/HrvMetrics.msg",
            "srv/ComputeHrv.srv",
            "msg/Cohort.msg",
            "msg/HrvSummary.msg",
            "msg/Ecg.msg",
        ] {
            assert!(cmake.contains(&format!("\"{file}\"")), "{file} missing");
        }
        assert!(cmake.contains("DEPENDENCIES std_msgs builtin_interfaces"));
    }

    #[test]
    fn type_names_follow_the_ros_and_dds_conventions() {
        assert_eq!(Heartbeat::TYPE.ros_name(), "sh_cardio_msgs/msg/Heartbeat");
        assert_eq!(
            Heartbeat::TYPE.dds_name(),
            "sh_cardio_msgs::msg::dds_::Heartbeat_"
        );
        assert_eq!(Header::TYPE.resource_name(), "std_msgs/Header");
        assert_eq!(
            SetDelays::request_type().dds_name(),
            "sh_cardio_msgs::srv::dds_::SetDelays_Request_"
        );
        assert_eq!(
            SetDelays::response_type().ros_name(),
            "sh_cardio_msgs/srv/SetDelays_Response"
        );
        assert_eq!(
            Heartbeat::TYPE.message_type_name().dds_msg_type(),
            Heartbeat::TYPE.dds_name(),
            "ros2-client must register the same DDS type name"
        );
    }

    #[test]
    fn the_schema_concatenates_dependencies_as_rosbag2_does() {
        let schema = ros2msg_schema::<Heartbeat>();
        let separator = "=".repeat(80);
        assert!(schema.starts_with(Heartbeat::DEFINITION.trim_end()));
        let header_at = schema
            .find(&format!("\n{separator}\nMSG: std_msgs/Header\n"))
            .expect("Header section");
        let time_at = schema
            .find(&format!("\n{separator}\nMSG: builtin_interfaces/Time\n"))
            .expect("Time section");
        assert!(header_at < time_at);
        assert_eq!(schema.matches(&separator).count(), 2);
        assert!(schema.contains("builtin_interfaces/Time stamp"));
        assert!(schema.contains("uint32 nanosec"));
        assert_eq!(
            schema_by_ros_name("rosgraph_msgs/msg/Clock")
                .unwrap()
                .dds_name,
            "rosgraph_msgs::msg::dds_::Clock_"
        );
    }

    #[test]
    fn heartbeat_cdr_bytes_are_pinned() {
        let beat = Heartbeat {
            header: Header {
                stamp: Time { sec: 1, nanosec: 2 },
                frame_id: "f".into(),
            },
            beat_index: 3,
            beat_time_s: 0.5,
            rr_interval_s: 1.0,
            heart_rate_bpm: 60.0,
            systolic_mmhg: 2.0,
            diastolic_mmhg: -2.0,
            contractility_mmhg: 0.25,
            theta_cna_s: 1.5,
            theta_vna_s: 4.0,
            xi_cna_s: 0.0,
            xi_vna_s: -0.5,
            theta_cna_nominal_s: 1.5,
            theta_vna_nominal_s: 4.5,
        };
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0x00, 0x01, 0x00, 0x00,                         // CDR_LE encapsulation
            0x01, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, // stamp sec=1, nanosec=2
            0x02, 0x00, 0x00, 0x00, b'f', 0x00,             // frame_id "f" (length 2 incl. NUL)
            0x00, 0x00,                                     // pad data offset 14 -> 16 (uint64 aligns to 8)
            0x03, 0, 0, 0, 0, 0, 0, 0,                      // beat_index = 3
            0, 0, 0, 0, 0, 0, 0xe0, 0x3f,                   // 0.5
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f,                   // 1.0
            0, 0, 0, 0, 0, 0, 0x4e, 0x40,                   // 60.0
            0, 0, 0, 0, 0, 0, 0x00, 0x40,                   // 2.0
            0, 0, 0, 0, 0, 0, 0x00, 0xc0,                   // -2.0
            0, 0, 0, 0, 0, 0, 0xd0, 0x3f,                   // 0.25
            0, 0, 0, 0, 0, 0, 0xf8, 0x3f,                   // 1.5
            0, 0, 0, 0, 0, 0, 0x10, 0x40,                   // 4.0
            0, 0, 0, 0, 0, 0, 0x00, 0x00,                   // 0.0
            0, 0, 0, 0, 0, 0, 0xe0, 0xbf,                   // -0.5
            0, 0, 0, 0, 0, 0, 0xf8, 0x3f,                   // 1.5
            0, 0, 0, 0, 0, 0, 0x12, 0x40,                   // 4.5
        ];
        let bytes = to_cdr(&beat).unwrap();
        assert_eq!(bytes, expected);
        assert_eq!(from_cdr::<Heartbeat>(&bytes).unwrap(), beat);
    }

    #[test]
    fn blood_pressure_and_service_cdr_bytes_are_pinned() {
        let sample = BloodPressure {
            header: Header::default(),
            pressure_mmhg: 2.0,
            dp_dt_mmhg_per_s: 0.0,
            tau_v_s: 1.0,
            in_systole: true,
            sim_time_s: 0.5,
        };
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0x00, 0x01, 0x00, 0x00,
            0, 0, 0, 0, 0, 0, 0, 0,             // stamp 0
            0x01, 0, 0, 0, 0x00,                // frame_id "" (length 1: the NUL)
            0, 0, 0,                            // pad data offset 13 -> 16 (float64 aligns to 8)
            0, 0, 0, 0, 0, 0, 0, 0x40,          // 2.0
            0, 0, 0, 0, 0, 0, 0, 0,             // 0.0
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f,       // 1.0
            0x01,                               // true
            0, 0, 0, 0, 0, 0, 0,                // pad data offset 41 -> 48
            0, 0, 0, 0, 0, 0, 0xe0, 0x3f,       // 0.5
        ];
        assert_eq!(to_cdr(&sample).unwrap(), expected);

        let request = SetNoiseRequest {
            xi_cna_s: 0.5,
            xi_vna_s: 0.0,
            noise_mode: "per-step".into(),
            reseed: true,
            seed: 7,
        };
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0x00, 0x01, 0x00, 0x00,
            0, 0, 0, 0, 0, 0, 0xe0, 0x3f,       // 0.5
            0, 0, 0, 0, 0, 0, 0, 0,             // 0.0
            0x09, 0, 0, 0, b'p', b'e', b'r', b'-', b's', b't', b'e', b'p', 0x00, // "per-step"
            0x01,                               // reseed
            0, 0,                               // pad data offset 30 -> 32
            0x07, 0, 0, 0, 0, 0, 0, 0,          // seed
        ];
        assert_eq!(to_cdr(&request).unwrap(), expected);
    }

    #[test]
    fn hrv_metrics_cdr_bytes_are_pinned() {
        let metrics = HrvMetrics {
            header: Header {
                stamp: Time { sec: 1, nanosec: 2 },
                frame_id: "f".into(),
            },
            window_start: Time { sec: 3, nanosec: 4 },
            window_end: Time { sec: 1, nanosec: 2 },
            window_s: 0.5,
            window_covered_s: 1.0,
            beats_used: 5,
            beats_corrected: 6,
            beats_missing: 7,
            beats_refused: 8,
            beats_received: 9,
            source_restarts: 10,
            mean_rr_ms: 2.0,
            sdnn_ms: f64::NAN,
            not_computed: vec!["sdnn_ms:undefined".into()],
            method: "neurokit2".into(),
            method_summary: "s".into(),
            interpolation_rate_hz: 4.0,
            artefact_correction: true,
            ..HrvMetrics::default()
        };
        let zero = [0u8; 8];
        let mut expected: Vec<u8> = vec![0x00, 0x01, 0x00, 0x00]; // CDR_LE encapsulation
        #[rustfmt::skip]
        expected.extend([
            0x01, 0, 0, 0, 0x02, 0, 0, 0,           // header.stamp sec=1, nanosec=2
            0x02, 0, 0, 0, b'f', 0x00,              // frame_id "f"
            0x00, 0x00,                             // pad 14 -> 16 (Time aligns to 4)
            0x03, 0, 0, 0, 0x04, 0, 0, 0,           // window_start 3 s 4 ns
            0x01, 0, 0, 0, 0x02, 0, 0, 0,           // window_end
            0, 0, 0, 0, 0, 0, 0xe0, 0x3f,           // window_s 0.5
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f,           // window_covered_s 1.0
            0x05, 0, 0, 0, 0x06, 0, 0, 0,           // beats_used, beats_corrected (uint32)
            0x07, 0, 0, 0, 0, 0, 0, 0,              // beats_missing (uint64)
            0x08, 0, 0, 0, 0, 0, 0, 0,              // beats_refused
            0x09, 0, 0, 0, 0, 0, 0, 0,              // beats_received
            0x0a, 0, 0, 0,                          // source_restarts (uint32)
            0, 0, 0, 0,                             // pad 84 -> 88 (float64 aligns to 8)
            0, 0, 0, 0, 0, 0, 0x00, 0x40,           // mean_rr_ms 2.0
            0, 0, 0, 0, 0, 0, 0xf8, 0x7f,           // sdnn_ms NaN (quiet NaN bits)
        ]);
        for _ in 0..21 {
            expected.extend(zero); // the other 21 metrics, 0.0
        }
        #[rustfmt::skip]
        expected.extend([
            0x01, 0, 0, 0,                          // not_computed: one element
            0x12, 0, 0, 0,                          // "sdnn_ms:undefined" (17 + NUL)
        ]);
        expected.extend(b"sdnn_ms:undefined\0");
        #[rustfmt::skip]
        expected.extend([
            0x00, 0x00,                             // pad 298 -> 300
            0x0a, 0, 0, 0,                          // "neurokit2" (9 + NUL)
        ]);
        expected.extend(b"neurokit2\0");
        #[rustfmt::skip]
        expected.extend([
            0x00, 0x00,                             // pad 314 -> 316
            0x02, 0, 0, 0, b's', 0x00,              // method_summary "s"
            0, 0, 0, 0, 0, 0,                       // pad 322 -> 328
            0, 0, 0, 0, 0, 0, 0x10, 0x40,           // interpolation_rate_hz 4.0
            0x01,                                   // artefact_correction
        ]);
        let bytes = to_cdr(&metrics).unwrap();
        assert_eq!(bytes, expected);
        let decoded: HrvMetrics = from_cdr(&bytes).unwrap();
        assert!(decoded.sdnn_ms.is_nan());
        assert_eq!(to_cdr(&decoded).unwrap(), bytes);
    }

    #[test]
    fn ecg_cdr_bytes_are_pinned() {
        let block = Ecg {
            header: Header {
                stamp: Time { sec: 1, nanosec: 2 },
                frame_id: String::new(),
            },
            sim_time_s: 0.5,
            first_sample_index: 250,
            sample_rate_hz: 500.0,
            latency_s: 0.5,
            lead: "ECG".into(),
            unit: "mV".into(),
            samples_mv: vec![1.0, -0.5],
            r_peak_offsets: vec![1],
            r_peak_beat_indices: vec![7],
        };
        #[rustfmt::skip]
        let expected: Vec<u8> = vec![
            0x00, 0x01, 0x00, 0x00,                         // CDR_LE encapsulation
            0x01, 0, 0, 0, 0x02, 0, 0, 0,                   // stamp sec=1, nanosec=2
            0x01, 0, 0, 0, 0x00,                            // frame_id "" (the NUL)
            0, 0, 0,                                        // pad 13 -> 16
            0, 0, 0, 0, 0, 0, 0xe0, 0x3f,                   // sim_time_s 0.5
            0xfa, 0, 0, 0, 0, 0, 0, 0,                      // first_sample_index 250
            0, 0, 0, 0, 0, 0x40, 0x7f, 0x40,                // sample_rate_hz 500.0
            0, 0, 0, 0, 0, 0, 0xe0, 0x3f,                   // latency_s 0.5
            0x04, 0, 0, 0, b'E', b'C', b'G', 0x00,          // lead "ECG"
            0x03, 0, 0, 0, b'm', b'V', 0x00,                // unit "mV"
            0x00,                                           // pad 63 -> 64
            0x02, 0, 0, 0,                                  // samples_mv: 2 elements
            0, 0, 0, 0,                                     // pad 68 -> 72 (float64 aligns to 8)
            0, 0, 0, 0, 0, 0, 0xf0, 0x3f,                   // 1.0
            0, 0, 0, 0, 0, 0, 0xe0, 0xbf,                   // -0.5
            0x01, 0, 0, 0, 0x01, 0, 0, 0,                   // r_peak_offsets [1]
            0x01, 0, 0, 0, 0, 0, 0, 0,                      // r_peak_beat_indices: 1, pad 100 -> 104
            0x07, 0, 0, 0, 0, 0, 0, 0,                      // 7
        ];
        let bytes = to_cdr(&block).unwrap();
        assert_eq!(bytes, expected);
        assert_eq!(from_cdr::<Ecg>(&bytes).unwrap(), block);
    }

    #[test]
    fn a_payload_without_encapsulation_header_is_refused() {
        assert!(matches!(
            from_cdr::<Time>(&[0x12, 0x34]),
            Err(CdrError::BadEncapsulation { .. })
        ));
    }
}
