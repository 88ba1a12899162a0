//! The QoS of each topic and service, chosen as ROS 2 users expect (see docs/NODE.md):
//!
//! | topic | QoS | why |
//! |---|---|---|
//! | `blood_pressure`, `neural_activity` | reliable (config: best-effort), volatile, keep-last 10 | matches `ros2 topic echo` and rclpy's default (reliable) subscribers; a full send window drops the sample instead of stalling the simulation |
//! | `heartbeat` | reliable, volatile, keep-last `heartbeat_depth` (1000) | every beat matters; the deep history lets a subscriber that keeps up on average lose none |
//! | `ecg` | as the sensor streams (reliable by default), volatile, keep-last 100 | a waveform: like the other waveforms it follows `sensor_reliability`, so `ros2 topic echo` and rclpy's default subscriber match; a gap in a waveform is damage, so it keeps 5 s of blocks (of the default 50 ms) for a subscriber that stalls; a full send window drops a block (the gap shows in `first_sample_index`) instead of stalling the simulation |
//! | `hrv` (the HRV node's) | reliable, volatile, keep-last 10 | every update matters to a recorder; a reader more than ten updates behind loses the oldest |
//! | `status` | reliable, transient-local, keep-last 1 | a late joiner gets the current state at once |
//! | `/clock` | best-effort, volatile, keep-last 1 | rclcpp's `ClockQoS`; only the newest time matters |
//! | services | reliable, volatile, keep-last 10 | ROS 2 `rmw_qos_profile_services_default` |

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;

use crate::config::node::{NodeConfig, SensorReliability};
use crate::ports::TopicQos;

/// A reliable publisher never waits longer than this for send-window space on a sensor topic.
pub const SENSOR_WHEN_FULL: WhenFull = WhenFull::Fail;
/// Heartbeats never wait either: a simulation thread steps a whole ward, so a wait for one
/// patient's stalled subscriber would delay every other patient's ticks. A beat the window has
/// no room for is held by the outputs and sent, in order, when it frees
/// (`entities::RosOutputs`).
pub const HEARTBEAT_WHEN_FULL: WhenFull = WhenFull::Fail;

impl TopicQos {
    /// The ros2-client profile.
    pub fn profile(self, when_full: WhenFull) -> QosProfile {
        let base = QosProfile::publisher_default();
        let base = if self.reliable {
            base.reliability(Reliability::Reliable { when_full })
        } else {
            base.reliability(Reliability::BestEffort)
        };
        base.durability(if self.transient_local {
            Durability::TransientLocal
        } else {
            Durability::Volatile
        })
        .history(History::KeepLast { depth: self.depth })
    }
}

/// QoS of the two sensor streams.
pub fn sensor(config: &NodeConfig) -> TopicQos {
    TopicQos {
        reliable: config.sensor_reliability == SensorReliability::Reliable,
        transient_local: false,
        depth: 10,
    }
}

/// Keep-last depth of `ecg`: 5 s of blocks at the default `ecg_block_s` of 50 ms (1 s with
/// `ecg_block_s: 0` at the default 100 Hz tick).
pub const ECG_DEPTH: usize = 100;

/// QoS of `ecg`: the sensor streams' reliability, a deeper history.
pub fn ecg(config: &NodeConfig) -> TopicQos {
    TopicQos {
        depth: ECG_DEPTH,
        ..sensor(config)
    }
}

/// QoS of `heartbeat`.
pub fn heartbeat(config: &NodeConfig) -> TopicQos {
    TopicQos {
        reliable: true,
        transient_local: false,
        depth: config.heartbeat_depth,
    }
}

/// QoS of the HRV node's `hrv`: reliable like `heartbeat` (every update matters to a
/// recorder), volatile, keep-last 10 (a reader that falls behind by more than ten updates
/// loses the oldest).
pub const HRV: TopicQos = TopicQos {
    reliable: true,
    transient_local: false,
    depth: 10,
};

/// QoS of `status`.
pub const STATUS: TopicQos = TopicQos {
    reliable: true,
    transient_local: true,
    depth: 1,
};

/// QoS of `/clock`.
pub const CLOCK: TopicQos = TopicQos {
    reliable: false,
    transient_local: false,
    depth: 1,
};

/// QoS of service requests and replies.
pub fn service() -> QosProfile {
    TopicQos {
        reliable: true,
        transient_local: false,
        depth: 10,
    }
    .profile(WhenFull::DEFAULT)
}
