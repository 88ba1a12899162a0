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

/// What the live `ecg` topic publishes: whether it does, the synthesiser's settings, and how
/// many samples go into one message.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgSettings {
    /// Whether `ecg` is published.
    pub enabled: bool,
    /// Rate and noise (and the respiratory modulation, which the node leaves at its defaults).
    pub config: EcgConfig,
    /// Simulated time one `ecg` message covers, s: the stream releases whole blocks of
    /// `round(block_s · f_s)` samples (at least one), so at real time it publishes `1 / block_s`
    /// messages per second whatever the tick rate. 0 releases every final sample at every tick.
    pub block_s: f64,
}

/// Allowed `block_s`, s: up to a second (the stream's latency grows by up to one block).
pub const ECG_BLOCK_RANGE_S: (f64, f64) = (0.0, 1.0);

/// The default `block_s`, s: 20 messages per second, 25 samples each at 500 Hz. A message per
/// 100-Hz tick made the `ecg` topic as costly as a second `blood_pressure`: RustDDS's cost is per
/// message, not per sample (docs/NODE.md, "With the `ecg` topic"); a display refreshes at 20 Hz
/// without a visible step.
pub const DEFAULT_ECG_BLOCK_S: f64 = 0.05;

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
