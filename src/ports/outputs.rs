//! The simulation driver's output port: where its messages go ([`Outputs`]) and the values in
//! force it reports after a command ([`RunningValues`]). The node implements it with DDS
//! publishers and the recorder, a ward with one per patient, the tests with a list.

use crate::ecg::EcgConfig;
use crate::model::Params;

use super::message::Outgoing;
use super::sink::MessageSink;
use super::topic::TopicId;

/// The values in force, as the node's parameters read them: what a parameter change is
/// compared with and what the parameter store mirrors.
#[derive(Debug, Clone, PartialEq)]
pub struct RunningValues {
    /// Model parameters in force.
    pub params: Params,
    /// Current time scale, simulated s per wall s.
    pub time_scale: f64,
    /// Current sensor rate, Hz.
    pub publish_rate_hz: f64,
    /// Current preset name.
    pub preset: String,
    /// Seed of the delay noise in use.
    pub seed: u64,
    /// The live ECG's settings in force.
    pub ecg: EcgSettings,
}

/// What the live `ecg` topic publishes: whether it does, and the synthesiser's settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgSettings {
    /// Whether `ecg` is published.
    pub enabled: bool,
    /// Rate and noise (and the respiratory modulation, which the node leaves at its defaults).
    pub config: EcgConfig,
}

/// Where the driver's messages go.
pub trait Outputs {
    /// Publishes `message` on `topic` (stamped `stamp_ns` on ROS time) and hands a copy to the
    /// recorder. `false` when DDS refused it (counted as a dropped publication).
    fn publish(&mut self, topic: TopicId, stamp_ns: i64, message: Outgoing) -> bool;
    /// The recorder, if the node has one.
    fn sink(&mut self) -> Option<&mut (dyn MessageSink + 'static)>;
    /// The running values changed (or may have) after a command; `applied_change` when it was
    /// a parameter change: mirror them into the parameters.
    fn parameters_changed(&mut self, running: RunningValues, applied_change: bool);
}
