//! The `node:` section of the configuration file: how the node appears on the ROS graph, how
//! fast it publishes and runs, and where its DDS traffic may go.

use serde::{Deserialize, Serialize};

use crate::ecg::{EcgConfig, EcgConfigError};
use crate::live_view::{BindError, LiveViewBind};
use crate::ports::{EcgSettings, TopicId, DEFAULT_ECG_BLOCK_S, ECG_BLOCK_RANGE_S};

/// Highest sensor-topic rate accepted, Hz: a 1 ms model step gives at most one new sample per
/// millisecond.
pub const MAX_PUBLISH_RATE_HZ: f64 = 1000.0;
/// Lowest sensor-topic rate accepted, Hz.
pub const MIN_PUBLISH_RATE_HZ: f64 = 1.0;
/// Longest accepted busy-wait before a tick, µs (half a period at 100 Hz).
pub const MAX_SPIN_WAIT_US: u32 = 5000;
/// Largest accepted ratio of simulated to wall time. One core does ≈ 5,000 simulated seconds per
/// CPU second, so 1000 leaves headroom for publishing.
pub const MAX_TIME_SCALE: f64 = 1000.0;
/// Accepted `time_scale` (0 pauses): one definition for the config's validation, the
/// parameter check and what `describe_parameters` reports.
pub const TIME_SCALE_RANGE: (f64, f64) = (0.0, MAX_TIME_SCALE);
/// Accepted `publish_rate_hz`, Hz, used the same three ways.
pub const PUBLISH_RATE_RANGE_HZ: (f64, f64) = (MIN_PUBLISH_RATE_HZ, MAX_PUBLISH_RATE_HZ);

/// The `node:` section. Every field has a default, so an empty section is valid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodeConfig {
    /// ROS node name (`ros2 node list` shows `<namespace>/<name>`).
    pub name: String,
    /// ROS namespace, `/` for none. Topics and services are relative names, so they move with it.
    pub namespace: String,
    /// Rate of `blood_pressure` and `neural_activity` in wall-clock Hz (1 ..= 1000). Each sample
    /// is the model state at that instant; with `time_scale` > 1 the samples are sparser in
    /// simulated time, while `heartbeat` still carries every beat.
    pub publish_rate_hz: f64,
    /// Rate of `status` in wall-clock Hz.
    pub status_rate_hz: f64,
    /// Simulated seconds per wall second: 1 = real time, > 1 accelerated, 0 = paused.
    pub time_scale: f64,
    /// Request/reply wire format of the node's own services, matching the peer's RMW.
    pub service_mapping: ServiceMappingName,
    /// Reliability of the sensor streams (`blood_pressure`, `neural_activity`).
    pub sensor_reliability: SensorReliability,
    /// Keep-last depth of `heartbeat`: a subscriber that falls this many beats behind loses beats.
    pub heartbeat_depth: usize,
    /// Where discovery and data may go unless the environment says otherwise
    /// (`ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY`).
    pub network: NetworkRange,
    /// DDS domain; when absent, `ROS_DOMAIN_ID` or 0.
    pub domain_id: Option<u16>,
    /// Publish `/clock` (rosgraph_msgs/Clock): `auto` = when `time_scale` ≠ 1.
    pub clock: ClockMode,
    /// Also log to `/rosout` (stderr always).
    pub rosout: bool,
    /// Busy-wait this long before each tick instead of sleeping through it, µs (0 ..= 5000).
    /// Removes the operating system's wake-up lateness from the publication instants at a CPU
    /// cost of about `spin_wait_us × publish_rate_hz` (1000 µs at 100 Hz ≈ 10 % of a core).
    pub spin_wait_us: u32,
    /// Run the node under `SCHED_FIFO` at this priority (1 ..= 99), its simulation threads one
    /// above (so a due tick preempts RustDDS's event loop); 0 = the normal scheduler. Like
    /// `chrt -f P sh_cardio node`; needs root, `CAP_SYS_NICE` or an `rtprio` limit, and is
    /// applied by `sh_cardio node` and `sh_cardio cohort` (the base configuration's, for the
    /// whole ward) at start-up (a refusal is a warning, not a failure).
    pub realtime_priority: u8,
    /// Skip writing samples of the volatile topics (`blood_pressure`, `neural_activity`,
    /// `heartbeat`, `/clock`) while no subscriber is matched: nobody could receive them, and
    /// RustDDS's per-sample cost is the node's largest. `false` writes every sample regardless.
    pub skip_unsubscribed: bool,
    /// Topic and service remapping, `from: to` (ROS names, relative to the namespace or
    /// absolute), like `-r from:=to` (which `sh_cardio node --ros-args` adds here).
    pub remap: std::collections::BTreeMap<String, String>,
    /// Publish the synthetic ECG on `ecg` (docs/ECG.md). On by default: it is the node's one
    /// waveform with ground truth, its synthesiser costs about 0.005 % of a core at real
    /// time, and like every volatile topic it is not written while nobody subscribes.
    pub ecg_enabled: bool,
    /// ECG sample rate, Hz of simulated time (125 ..= 1000).
    pub ecg_rate_hz: f64,
    /// ECG white measurement noise, standard deviation, mV (0 ..= 5).
    pub ecg_noise_mv: f64,
    /// ECG random baseline wander, RMS, mV (0 ..= 5).
    pub ecg_wander_mv: f64,
    /// ECG mains interference amplitude, mV (0 ..= 5).
    pub ecg_mains_mv: f64,
    /// Mains frequency, Hz: 50 or 60.
    pub ecg_mains_hz: f64,
    /// Simulated time one `ecg` message covers, s (0 ..= 1; 0 = one message per tick with
    /// whatever samples are final).
    pub ecg_block_s: f64,
    /// Serve the node's topics over the Foxglove WebSocket protocol on this TCP port (the live
    /// view, docs/LIVEVIEW.md); 0 = off, the default. One server per process: a ward's first
    /// patient's setting serves every patient.
    pub foxglove_port: u32,
    /// Address the live view listens on (an IP address): loopback (`127.0.0.1`, the default,
    /// or `::1`) unless `network: subnet` lets the node's data leave this machine.
    pub foxglove_address: String,
}

impl Default for NodeConfig {
    fn default() -> Self {
        NodeConfig {
            name: "sh_cardio".into(),
            namespace: "/".into(),
            publish_rate_hz: 100.0,
            status_rate_hz: 1.0,
            time_scale: 1.0,
            service_mapping: ServiceMappingName::Fastdds,
            sensor_reliability: SensorReliability::Reliable,
            heartbeat_depth: 1000,
            network: NetworkRange::Localhost,
            domain_id: None,
            clock: ClockMode::Auto,
            rosout: true,
            spin_wait_us: 0,
            realtime_priority: 0,
            skip_unsubscribed: true,
            remap: Default::default(),
            ecg_enabled: true,
            ecg_rate_hz: EcgConfig::default().sample_rate_hz,
            ecg_noise_mv: EcgConfig::default().noise_mv,
            ecg_wander_mv: EcgConfig::default().wander_mv,
            ecg_mains_mv: EcgConfig::default().mains_mv,
            ecg_mains_hz: EcgConfig::default().mains_hz,
            ecg_block_s: DEFAULT_ECG_BLOCK_S,
            foxglove_port: 0,
            foxglove_address: crate::live_view::DEFAULT_ADDRESS.into(),
        }
    }
}

/// Which RMW's service wire format the node's services speak.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ServiceMappingName {
    /// Fast DDS (ROS 2's default RMW): ros2-client's `ServiceMapping::Enhanced`.
    #[default]
    Fastdds,
    /// rmw_cyclonedds: `ServiceMapping::Cyclone`.
    Cyclonedds,
}

impl ServiceMappingName {
    /// The ros2-client mapping.
    pub fn mapping(self) -> ros2_client::ServiceMapping {
        match self {
            ServiceMappingName::Fastdds => ros2_client::ServiceMapping::Enhanced,
            ServiceMappingName::Cyclonedds => ros2_client::ServiceMapping::Cyclone,
        }
    }
}

impl std::str::FromStr for ServiceMappingName {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fastdds" => Ok(ServiceMappingName::Fastdds),
            "cyclonedds" => Ok(ServiceMappingName::Cyclonedds),
            other => Err(format!(
                "unknown service mapping `{other}`: expected fastdds or cyclonedds"
            )),
        }
    }
}

/// Reliability of the sensor streams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SensorReliability {
    /// Reliable (what `ros2 topic echo` and rclpy's default subscriber use, so they match).
    #[default]
    Reliable,
    /// Best effort, like ROS 2's sensor-data profile (only best-effort subscribers' fit).
    BestEffort,
}

/// Discovery range when the environment does not decide.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum NetworkRange {
    /// Loopback only: simulated patient data stays on this machine.
    #[default]
    Localhost,
    /// Every interface (multicast discovery on the LAN).
    Subnet,
}

/// When to publish `/clock`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum ClockMode {
    /// When `time_scale` ≠ 1.
    #[default]
    Auto,
    /// Always.
    Always,
    /// Never.
    Never,
}

/// A `node:` value outside its allowed range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NodeConfigError {
    /// A number outside its range (or not finite).
    #[error("node.{name} = {value} is out of range: allowed {min} ..= {max}")]
    OutOfRange {
        /// Field name.
        name: &'static str,
        /// Rejected value.
        value: f64,
        /// Lowest allowed.
        min: f64,
        /// Highest allowed.
        max: f64,
    },
    /// A name ROS 2 would not accept.
    #[error("node.{field} = `{value}` is not a valid ROS 2 name: {reason}")]
    BadName {
        /// `name` or `namespace`.
        field: &'static str,
        /// Rejected value.
        value: String,
        /// What ros2-client said.
        reason: String,
    },
    /// Remapping puts two of the node's topics (or two services) on one name, which would
    /// carry two types or two request layouts there.
    #[error("node.remap: {kind}s `{first}` and `{second}` would both be `{resolved}`")]
    NameClash {
        /// `topic` or `service`.
        kind: &'static str,
        /// The names before remapping.
        first: &'static str,
        /// See `first`.
        second: &'static str,
        /// The one name both resolve to.
        resolved: String,
    },
    /// An ECG setting out of its range (the synthesiser's own check, whose names are the
    /// `node:` keys).
    #[error("node.{0}")]
    Ecg(#[from] EcgConfigError),
    /// A live-view address that cannot be used (not an address, or not loopback while the
    /// node's traffic stays on this machine).
    #[error("node.{0}")]
    LiveView(#[from] BindError),
}

/// The node's topics, as named before remapping (what `remap` rules and `record.topics` name).
pub const TOPIC_NAMES: [&str; 6] = [
    TopicId::BloodPressure.name(),
    TopicId::NeuralActivity.name(),
    TopicId::Heartbeat.name(),
    TopicId::Status.name(),
    TopicId::Clock.name(),
    TopicId::Ecg.name(),
];

/// The node's own services, as named before remapping.
pub const SERVICE_NAMES: [&str; 5] = [
    "set_delays",
    "set_noise",
    "reset",
    "start_recording",
    "stop_recording",
];

impl NodeConfigError {
    /// The `node:` key the error is about (for blaming the setting that set it).
    pub fn field(&self) -> &'static str {
        match self {
            NodeConfigError::OutOfRange { name, .. } => name,
            NodeConfigError::BadName { field, .. } => field,
            NodeConfigError::NameClash { .. } => "remap",
            NodeConfigError::Ecg(
                EcgConfigError::NotFinite { name, .. }
                | EcgConfigError::OutOfRange { name, .. }
                | EcgConfigError::NotOneOf { name, .. },
            ) => name,
            NodeConfigError::LiveView(e) => e.field(),
        }
    }
}

/// Checks one number against an inclusive range (NaN fails).
pub fn check_range(
    name: &'static str,
    value: f64,
    min: f64,
    max: f64,
) -> Result<(), NodeConfigError> {
    if value.is_finite() && (min..=max).contains(&value) {
        Ok(())
    } else {
        Err(NodeConfigError::OutOfRange {
            name,
            value,
            min,
            max,
        })
    }
}

impl NodeConfig {
    /// Checks every value without side effects.
    pub fn validate(&self) -> Result<(), NodeConfigError> {
        let (min_hz, max_hz) = PUBLISH_RATE_RANGE_HZ;
        check_range("publish_rate_hz", self.publish_rate_hz, min_hz, max_hz)?;
        check_range("status_rate_hz", self.status_rate_hz, 0.1, 100.0)?;
        let (min, max) = TIME_SCALE_RANGE;
        check_range("time_scale", self.time_scale, min, max)?;
        check_range(
            "heartbeat_depth",
            self.heartbeat_depth as f64,
            1.0,
            100_000.0,
        )?;
        check_range(
            "spin_wait_us",
            f64::from(self.spin_wait_us),
            0.0,
            f64::from(MAX_SPIN_WAIT_US),
        )?;
        check_range(
            "realtime_priority",
            f64::from(self.realtime_priority),
            0.0,
            99.0,
        )?;
        for (from, to) in &self.remap {
            for name in [from, to] {
                super::ros_args::check_name(name).map_err(|reason| NodeConfigError::BadName {
                    field: "remap",
                    value: format!("{from}: {to}"),
                    reason,
                })?;
            }
        }
        if let Some(domain) = self.domain_id {
            check_range("domain_id", f64::from(domain), 0.0, 232.0)?;
        }
        check_range(
            "ecg_block_s",
            self.ecg_block_s,
            ECG_BLOCK_RANGE_S.0,
            ECG_BLOCK_RANGE_S.1,
        )?;
        self.ecg_settings().config.validate()?;
        self.live_view()?;
        self.node_name()?;
        self.check_distinct("topic", &TOPIC_NAMES)?;
        self.check_distinct("service", &SERVICE_NAMES)
    }

    /// Fails when two of `names` resolve to the same name after remapping.
    fn check_distinct(
        &self,
        kind: &'static str,
        names: &[&'static str],
    ) -> Result<(), NodeConfigError> {
        let resolved: Vec<String> = names.iter().map(|n| self.resolved_name(n)).collect();
        for (i, a) in resolved.iter().enumerate() {
            if let Some(j) = resolved[i + 1..].iter().position(|b| b == a) {
                return Err(NodeConfigError::NameClash {
                    kind,
                    first: names[i],
                    second: names[i + 1 + j],
                    resolved: a.clone(),
                });
            }
        }
        Ok(())
    }

    /// The ros2-client node name.
    pub fn node_name(&self) -> Result<ros2_client::NodeName, NodeConfigError> {
        let namespace = if self.namespace.starts_with('/') {
            self.namespace.clone()
        } else {
            format!("/{}", self.namespace)
        };
        ros2_client::NodeName::new(&namespace, &self.name).map_err(|e| NodeConfigError::BadName {
            field: "name",
            value: format!("{namespace}/{}", self.name),
            reason: e.to_string(),
        })
    }

    /// The resolved name of one of the node's topics or services (`name` relative, or
    /// absolute like `/clock`) after `remap`.
    pub fn resolved_name(&self, name: &str) -> String {
        let namespace = self.node_name().map(|n| n.namespace().to_string());
        let namespace = namespace.unwrap_or_else(|_| "/".into());
        let rules: Vec<(String, String)> = self
            .remap
            .iter()
            .map(|(a, b)| (a.clone(), b.clone()))
            .collect();
        super::ros_args::remapped(&namespace, name, &rules)
    }

    /// The live ECG's settings (the respiratory modulation at the synthesiser's defaults, as
    /// `simulate` has them).
    pub fn ecg_settings(&self) -> EcgSettings {
        EcgSettings {
            enabled: self.ecg_enabled,
            config: EcgConfig {
                sample_rate_hz: self.ecg_rate_hz,
                noise_mv: self.ecg_noise_mv,
                wander_mv: self.ecg_wander_mv,
                mains_mv: self.ecg_mains_mv,
                mains_hz: self.ecg_mains_hz,
                ..EcgConfig::default()
            },
            block_s: self.ecg_block_s,
        }
    }

    /// Where the live view listens; `None` when it is off (`foxglove_port: 0`). A
    /// non-loopback `foxglove_address` needs `network: subnet`: the one setting that lets the
    /// node's data leave this machine, for DDS and the live view alike.
    pub fn live_view(&self) -> Result<Option<LiveViewBind>, NodeConfigError> {
        check_range("foxglove_port", f64::from(self.foxglove_port), 0.0, 65535.0)?;
        let port = u16::try_from(self.foxglove_port).unwrap_or(0);
        let allow_remote = self.network == NetworkRange::Subnet;
        Ok(LiveViewBind::from_settings(
            port,
            &self.foxglove_address,
            allow_remote,
        )?)
    }

    /// Whether `/clock` is published at this time scale.
    pub fn publishes_clock(&self, time_scale: f64) -> bool {
        match self.clock {
            ClockMode::Auto => time_scale != 1.0,
            ClockMode::Always => true,
            ClockMode::Never => false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_remap_that_puts_two_topics_or_two_services_on_one_name_is_refused() {
        for (from, to, kind) in [
            ("blood_pressure", "heartbeat", "topic"),
            ("set_delays", "reset", "service"),
        ] {
            let config = NodeConfig {
                remap: [(from.to_string(), to.to_string())].into(),
                ..NodeConfig::default()
            };
            let err = config.validate().unwrap_err();
            assert!(
                matches!(&err, NodeConfigError::NameClash { kind: k, .. } if *k == kind),
                "{err}"
            );
        }
        let fine = NodeConfig {
            remap: [("blood_pressure".to_string(), "abp".to_string())].into(),
            ..NodeConfig::default()
        };
        fine.validate().unwrap();
    }

    #[test]
    fn topic_ids_index_their_own_place_in_the_advertised_list() {
        for (i, id) in TopicId::ALL.iter().enumerate() {
            assert_eq!(id.index(), i);
            assert_eq!(TOPIC_NAMES[i], id.name());
        }
    }

    #[test]
    fn the_default_config_is_valid_and_loopback_only() {
        let config = NodeConfig::default();
        assert_eq!(config.validate(), Ok(()));
        assert_eq!(config.network, NetworkRange::Localhost);
        assert_eq!(
            config.service_mapping.mapping(),
            ros2_client::ServiceMapping::Enhanced
        );
    }

    #[test]
    fn out_of_range_rates_are_refused_with_the_range() {
        let config = NodeConfig {
            publish_rate_hz: 5000.0,
            ..NodeConfig::default()
        };
        let err = config.validate().unwrap_err();
        assert_eq!(
            err.to_string(),
            "node.publish_rate_hz = 5000 is out of range: allowed 1 ..= 1000"
        );
        let config = NodeConfig {
            time_scale: f64::NAN,
            ..NodeConfig::default()
        };
        assert!(config.validate().is_err());
        let config = NodeConfig {
            ecg_rate_hz: 100.0,
            ..NodeConfig::default()
        };
        let err = config.validate().unwrap_err();
        assert_eq!(
            err.to_string(),
            "node.ecg_rate_hz = 100 is out of range: allowed 125 ..= 1000"
        );
        assert_eq!(err.field(), "ecg_rate_hz");
    }

    #[test]
    fn unknown_keys_are_refused_and_values_spelled_as_in_the_docs() {
        let parsed: NodeConfig = serde_yaml::from_str(
            "service_mapping: cyclonedds\nsensor_reliability: best-effort\nnetwork: subnet\nclock: always\n",
        )
        .unwrap();
        assert_eq!(parsed.service_mapping, ServiceMappingName::Cyclonedds);
        assert_eq!(parsed.sensor_reliability, SensorReliability::BestEffort);
        assert_eq!(parsed.network, NetworkRange::Subnet);
        assert!(serde_yaml::from_str::<NodeConfig>("publish_rate: 3\n").is_err());
    }

    #[test]
    fn the_live_view_is_off_by_default_and_loopback_unless_the_network_is_opened() {
        assert_eq!(NodeConfig::default().live_view(), Ok(None));
        let on = NodeConfig {
            foxglove_port: 8765,
            ..NodeConfig::default()
        };
        let bind = on.live_view().unwrap().unwrap();
        assert_eq!(bind.socket_addr().to_string(), "127.0.0.1:8765");
        let everywhere = NodeConfig {
            foxglove_address: "0.0.0.0".into(),
            ..on.clone()
        };
        let err = everywhere.validate().unwrap_err();
        assert_eq!(err.field(), "foxglove_address");
        assert!(err
            .to_string()
            .starts_with("node.foxglove_address = 0.0.0.0 is not a loopback"));
        let opened = NodeConfig {
            network: NetworkRange::Subnet,
            ..everywhere
        };
        assert_eq!(opened.validate(), Ok(()));
        let too_high = NodeConfig {
            foxglove_port: 70000,
            ..NodeConfig::default()
        };
        assert_eq!(
            too_high.validate().unwrap_err().to_string(),
            "node.foxglove_port = 70000 is out of range: allowed 0 ..= 65535"
        );
    }

    #[test]
    fn a_bad_node_name_is_refused() {
        let config = NodeConfig {
            name: "bad name".into(),
            ..NodeConfig::default()
        };
        assert!(matches!(
            config.validate(),
            Err(NodeConfigError::BadName { .. })
        ));
    }
}
