//! The node's topics as the layers around it name them: which topic ([`TopicId`]), under
//! which resolved name and type ([`TopicInfo`]), with which QoS ([`TopicQos`]). The recorder
//! and replay take these without importing the ROS adapter.

use crate::interfaces::TypeName;

/// One topic the node publishes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TopicInfo {
    /// Fully resolved ROS name, e.g. `/blood_pressure`, `/ns/heartbeat`, `/clock`.
    pub topic: String,
    /// Its type (`.ros_name()`, `.dds_name()`; schema via [`crate::interfaces::schema_by_ros_name`]).
    pub type_name: TypeName,
    /// Its offered QoS.
    pub qos: TopicQos,
}

/// Summary of a topic's QoS for recorders (rosbag2's `offered_qos_profiles`) and for the
/// adapter that turns it into a DDS profile (`crate::ros::qos`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TopicQos {
    /// Reliable (else best effort).
    pub reliable: bool,
    /// Transient local (else volatile).
    pub transient_local: bool,
    /// Keep-last depth.
    pub depth: usize,
}

/// One of the node's topics. Its position in [`TopicId::ALL`] is its index in the list the
/// recorder is given (`MessageSink::advertise`), because that list is made from `ALL`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TopicId {
    /// `blood_pressure`.
    BloodPressure,
    /// `neural_activity`.
    NeuralActivity,
    /// `heartbeat`.
    Heartbeat,
    /// `status`.
    Status,
    /// `/clock`.
    Clock,
    /// `ecg`.
    Ecg,
}

impl TopicId {
    /// Every topic, in the order the node advertises them.
    pub const ALL: [TopicId; 6] = [
        TopicId::BloodPressure,
        TopicId::NeuralActivity,
        TopicId::Heartbeat,
        TopicId::Status,
        TopicId::Clock,
        TopicId::Ecg,
    ];

    /// The name before remapping (what `remap` rules and `record.topics` name).
    pub const fn name(self) -> &'static str {
        match self {
            TopicId::BloodPressure => "blood_pressure",
            TopicId::NeuralActivity => "neural_activity",
            TopicId::Heartbeat => "heartbeat",
            TopicId::Status => "status",
            TopicId::Clock => "/clock",
            TopicId::Ecg => "ecg",
        }
    }

    /// Its index in [`TopicId::ALL`] (and in the recorder's topic list).
    pub const fn index(self) -> usize {
        self as usize
    }
}
