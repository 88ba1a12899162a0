//! What the simulation node publishes, typed ([`Outgoing`]), and one publication as a recorder
//! receives it ([`PublishedMessage`]).

use crate::interfaces::{
    to_cdr, BloodPressure, CdrError, Clock, Ecg, Heartbeat, NeuralActivity, RosInterface,
    SimulationStatus, TypeName,
};

/// A message as published, typed.
#[derive(Debug, Clone, PartialEq)]
pub enum Outgoing {
    /// On `blood_pressure`.
    BloodPressure(BloodPressure),
    /// On `neural_activity`.
    NeuralActivity(NeuralActivity),
    /// On `heartbeat`.
    Heartbeat(Heartbeat),
    /// On `status`.
    Status(SimulationStatus),
    /// On `/clock`.
    Clock(Clock),
    /// On `ecg`.
    Ecg(Ecg),
}

impl Outgoing {
    /// The message's type.
    pub fn type_name(&self) -> TypeName {
        match self {
            Outgoing::BloodPressure(_) => BloodPressure::TYPE,
            Outgoing::NeuralActivity(_) => NeuralActivity::TYPE,
            Outgoing::Heartbeat(_) => Heartbeat::TYPE,
            Outgoing::Status(_) => SimulationStatus::TYPE,
            Outgoing::Clock(_) => Clock::TYPE,
            Outgoing::Ecg(_) => Ecg::TYPE,
        }
    }

    /// The CDR payload as on the wire, with its 4-byte encapsulation header.
    pub fn to_cdr(&self) -> Result<Vec<u8>, CdrError> {
        match self {
            Outgoing::BloodPressure(m) => to_cdr(m),
            Outgoing::NeuralActivity(m) => to_cdr(m),
            Outgoing::Heartbeat(m) => to_cdr(m),
            Outgoing::Status(m) => to_cdr(m),
            Outgoing::Clock(m) => to_cdr(m),
            Outgoing::Ecg(m) => to_cdr(m),
        }
    }
}

/// One publication.
#[derive(Debug, Clone, PartialEq)]
pub struct PublishedMessage {
    /// Index into the list given to [`super::MessageSink::advertise`].
    pub topic_index: usize,
    /// Wall-clock time of publication, ns since the Unix epoch (MCAP `log_time`).
    pub log_time_ns: u64,
    /// The message's own stamp on ROS time, ns (MCAP `publish_time`).
    pub publish_time_ns: u64,
    /// The message.
    pub payload: Outgoing,
}
