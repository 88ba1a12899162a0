//! The services' request and response types, mirroring the two halves of `msg/srv/*.srv`.
//! A request with no fields (`StopRecording`) carries the one-byte placeholder member
//! `structure_needs_at_least_one_member` that rosidl adds to empty structures, so its CDR matches
//! what rclcpp/rclpy send.

use serde::{Deserialize, Serialize};

use super::definition::split_service;
use super::{TypeName, PACKAGE};

/// `sh_cardio_msgs/srv/SetDelays` request.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SetDelaysRequest {
    /// New nominal θ_cNa [s].
    pub theta_cna_s: f64,
    /// New nominal θ_vNa [s].
    pub theta_vna_s: f64,
}

/// `sh_cardio_msgs/srv/SetNoise` request.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SetNoiseRequest {
    /// New ξ̂_cNa [s].
    pub xi_cna_s: f64,
    /// New ξ̂_vNa [s].
    pub xi_vna_s: f64,
    /// `per-beat`, `per-step`, or empty to keep the current mode.
    pub noise_mode: String,
    /// Restart the noise generator from `seed`.
    pub reseed: bool,
    /// Seed used when `reseed`.
    pub seed: u64,
}

/// `sh_cardio_msgs/srv/Reset` request.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ResetRequest {
    /// Restart the noise generator from `seed`.
    pub reseed: bool,
    /// Seed used when `reseed`.
    pub seed: u64,
}

/// The response of `SetDelays`, `SetNoise` and `Reset` (same fields, distinct ROS types).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CommandResponse {
    /// True when the request was applied.
    pub success: bool,
    /// What was done, or why it was refused (field, value, allowed range).
    pub message: String,
}

/// `sh_cardio_msgs/srv/StartRecording` request.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StartRecordingRequest {
    /// Output file; empty uses `record.path`.
    pub path: String,
}

/// `sh_cardio_msgs/srv/StartRecording` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StartRecordingResponse {
    /// True when recording started.
    pub success: bool,
    /// What was done, or why not.
    pub message: String,
    /// The file being written.
    pub path: String,
}

/// `sh_cardio_msgs/srv/StopRecording` request (no fields; see the module doc).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StopRecordingRequest {
    /// rosidl's placeholder for an empty structure; always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `sh_cardio_msgs/srv/StopRecording` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct StopRecordingResponse {
    /// True when a recording was stopped.
    pub success: bool,
    /// What was done, or why not.
    pub message: String,
    /// The file that was finished.
    pub path: String,
    /// Messages written to it.
    pub message_count: u64,
}

/// `sh_cardio_msgs/srv/ComputeHrv` request (no fields; see the module doc).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputeHrvRequest {
    /// rosidl's placeholder for an empty structure; always 0.
    pub structure_needs_at_least_one_member: u8,
}

/// `sh_cardio_msgs/srv/ComputeHrv` response.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct ComputeHrvResponse {
    /// True when the window held beats and the metrics were computed and published.
    pub success: bool,
    /// What was done, or why not.
    pub message: String,
    /// The metrics (default, all zero, when `success` is false).
    pub metrics: super::messages::HrvMetrics,
}

/// A service type of `sh_cardio_msgs`: its name, `.srv` text and Rust request/response types.
pub trait RosService {
    /// Rust mirror of the request half.
    type Request: ros2_client::Message + Default + Clone + Send + Sync + 'static;
    /// Rust mirror of the response half.
    type Response: ros2_client::Message + Default + Clone + Send + Sync + 'static;
    /// The service type name without suffix, e.g. `SetDelays`.
    const NAME: &'static str;
    /// The `.srv` text.
    const DEFINITION: &'static str;

    /// The type name for ros2-client (`sh_cardio_msgs/srv/NAME`).
    fn service_type_name() -> ros2_client::ServiceTypeName {
        ros2_client::ServiceTypeName::new(PACKAGE, Self::NAME)
    }
    /// The request half of [`Self::DEFINITION`].
    fn request_definition() -> &'static str {
        split_service(Self::DEFINITION)
            .expect("the .srv files are checked by tests")
            .0
    }
    /// The response half of [`Self::DEFINITION`].
    fn response_definition() -> &'static str {
        split_service(Self::DEFINITION)
            .expect("the .srv files are checked by tests")
            .1
    }
    /// ROS name of the request type, e.g. `sh_cardio_msgs/srv/SetDelays_Request`.
    fn request_type() -> TypeName {
        TypeName::srv_part(PACKAGE, Self::NAME, "Request")
    }
    /// ROS name of the response type.
    fn response_type() -> TypeName {
        TypeName::srv_part(PACKAGE, Self::NAME, "Response")
    }
}

macro_rules! service_interface {
    ($marker:ident, $name:literal, $req:ty, $resp:ty) => {
        #[doc = concat!("Marker for the `sh_cardio_msgs/srv/", $name, "` service.")]
        #[derive(Debug, Clone, Copy)]
        pub struct $marker;
        impl RosService for $marker {
            type Request = $req;
            type Response = $resp;
            const NAME: &'static str = $name;
            const DEFINITION: &'static str = include_str!(concat!("../../msg/srv/", $name, ".srv"));
        }
    };
}

service_interface!(SetDelays, "SetDelays", SetDelaysRequest, CommandResponse);
service_interface!(SetNoise, "SetNoise", SetNoiseRequest, CommandResponse);
service_interface!(Reset, "Reset", ResetRequest, CommandResponse);
service_interface!(
    StartRecording,
    "StartRecording",
    StartRecordingRequest,
    StartRecordingResponse
);
service_interface!(
    StopRecording,
    "StopRecording",
    StopRecordingRequest,
    StopRecordingResponse
);

service_interface!(
    ComputeHrv,
    "ComputeHrv",
    ComputeHrvRequest,
    ComputeHrvResponse
);

impl ros2_client::Message for SetDelaysRequest {}
impl ros2_client::Message for SetNoiseRequest {}
impl ros2_client::Message for ResetRequest {}
impl ros2_client::Message for CommandResponse {}
impl ros2_client::Message for StartRecordingRequest {}
impl ros2_client::Message for StartRecordingResponse {}
impl ros2_client::Message for StopRecordingRequest {}
impl ros2_client::Message for StopRecordingResponse {}
impl ros2_client::Message for ComputeHrvRequest {}
impl ros2_client::Message for ComputeHrvResponse {}
