//! Shared helpers of the record/replay tests: the Python interpreter of the interop checks, and a
//! deterministic stream of the node's message types (what the node publishes, without DDS).
#![allow(dead_code)]

use std::path::PathBuf;

use sh_cardio::interfaces::{
    messages::header_at, to_cdr, BloodPressure, Clock, Heartbeat, NeuralActivity, RosInterface,
    SimulationStatus, Time,
};
use sh_cardio::ports::TopicQos;
use sh_cardio::ports::{Outgoing, PublishedMessage, TopicInfo};
use sh_cardio::record::{QosProfile, TopicSpec};

/// The venv interpreter with `mcap`, `mcap-ros2-support` and `rosbags` (tests/requirements.txt),
/// created on first use.
pub fn python() -> PathBuf {
    crate::sandbox::python_env().python.clone()
}

/// The interop checker script.
pub fn checker() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/mcap_interop/check_recording.py")
}

/// One message as the node would publish it.
#[derive(Debug, Clone)]
pub struct Published {
    pub topic: &'static str,
    pub type_name: String,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    pub payload: Vec<u8>,
    pub json: serde_json::Value,
    /// The typed message, as the node hands it to its sink.
    pub outgoing: Outgoing,
}

impl Published {
    /// The message as the node hands it to its sink, its topic numbered as in [`topic_infos`].
    pub fn message(&self) -> PublishedMessage {
        PublishedMessage {
            topic_index: topic_specs()
                .iter()
                .position(|s| s.topic == self.topic)
                .expect("one of the node's topics"),
            log_time_ns: self.log_time_ns,
            publish_time_ns: self.publish_time_ns,
            payload: self.outgoing.clone(),
        }
    }
}

fn published<T: RosInterface + serde::Serialize + Clone>(
    topic: &'static str,
    log_time_ns: u64,
    publish_time_ns: u64,
    msg: &T,
    typed: fn(T) -> Outgoing,
) -> Published {
    Published {
        topic,
        type_name: T::TYPE.ros_name(),
        log_time_ns,
        publish_time_ns,
        payload: to_cdr(msg).unwrap(),
        json: serde_json::to_value(msg).unwrap(),
        outgoing: typed(msg.clone()),
    }
}

/// The node's topics as it advertises them to its sink: the names, types and depths of
/// [`topic_specs`], in the same order.
pub fn topic_infos() -> Vec<TopicInfo> {
    let info = |topic: &str, type_name, depth| TopicInfo {
        topic: topic.into(),
        type_name,
        qos: TopicQos {
            reliable: true,
            transient_local: false,
            depth,
        },
    };
    vec![
        info("/blood_pressure", BloodPressure::TYPE, 100),
        info("/neural_activity", NeuralActivity::TYPE, 100),
        info("/heartbeat", Heartbeat::TYPE, 1000),
        info("/status", SimulationStatus::TYPE, 10),
        info("/clock", Clock::TYPE, 1),
    ]
}

/// Topic specs of the node's topics (reliable, depth 100; heartbeat deeper; status depth 10).
pub fn topic_specs() -> Vec<TopicSpec> {
    fn spec<T: RosInterface>(topic: &str, depth: u32) -> TopicSpec {
        TopicSpec::new(
            topic,
            T::TYPE.ros_name(),
            sh_cardio::interfaces::ros2msg_schema::<T>(),
            QosProfile {
                depth: Some(depth),
                ..QosProfile::default()
            },
        )
    }
    vec![
        spec::<BloodPressure>("/blood_pressure", 100),
        spec::<NeuralActivity>("/neural_activity", 100),
        spec::<Heartbeat>("/heartbeat", 1000),
        spec::<SimulationStatus>("/status", 10),
        spec::<Clock>("/clock", 1),
    ]
}

/// Wall-clock origin of the synthetic run [ns since the epoch].
pub const WALL_ORIGIN_NS: u64 = 1_765_600_000_000_000_000;

/// `seconds` of the node's output at `rate_hz`: blood pressure and neural activity every tick,
/// a heartbeat every 0.83 s, status every second. Values are irregular floats (not round), so
/// any precision loss shows.
pub fn sample_stream(seconds: f64, rate_hz: f64) -> Vec<Published> {
    let mut out = Vec::new();
    let ticks = (seconds * rate_hz).round() as u64;
    let mut next_beat = 0.31f64;
    let mut beat_index = 0u64;
    let mut next_status = 1.0f64;
    for k in 0..ticks {
        let t = k as f64 / rate_hz;
        let stamp_ns = (t * 1e9).round() as i64 + 1_000_000_000;
        let log = WALL_ORIGIN_NS + (t * 1e9).round() as u64;
        let header = header_at(stamp_ns);
        let p = 110.0 + 30.0 * (t * 7.3).sin() + t.sqrt() * 1e-3;
        out.push(published(
            "/blood_pressure",
            log,
            stamp_ns as u64,
            &BloodPressure {
                header: header.clone(),
                pressure_mmhg: p,
                dp_dt_mmhg_per_s: 219.0 * (t * 7.3).cos(),
                tau_v_s: 1.8 + 0.1 * (t / 3.0).sin(),
                in_systole: (t * 1.2).fract() < 0.15,
                sim_time_s: t,
            },
            Outgoing::BloodPressure,
        ));
        out.push(published(
            "/neural_activity",
            log + 1_000,
            stamp_ns as u64,
            &NeuralActivity {
                header: header.clone(),
                baroreceptor_activity: 0.02 * (p - 50.0),
                sympathetic_activity: (0.8 - 0.7 * 0.02 * (p - 50.0)).max(0.0),
                parasympathetic_activity: 0.3 * 0.02 * (p - 50.0),
                sympathetic_activity_delayed_cardiac: 0.4 + 0.01 * t.cos(),
                sympathetic_activity_delayed_vascular: 0.41 + 0.01 * t.sin(),
                parasympathetic_activity_delayed: 0.33 + 1e-9 * t,
                c_cna: 0.5 + 0.1 * (t / 10.0).sin(),
                c_vna: 0.6 + 0.1 * (t / 10.0).cos(),
                sinus_phase: (t / 0.83).fract(),
                sim_time_s: t,
            },
            Outgoing::NeuralActivity,
        ));
        if t >= next_beat {
            out.push(published(
                "/heartbeat",
                log + 2_000,
                stamp_ns as u64,
                &Heartbeat {
                    header: header.clone(),
                    beat_index,
                    beat_time_s: next_beat,
                    rr_interval_s: 0.83,
                    heart_rate_bpm: 60.0 / 0.83,
                    systolic_mmhg: 139.7 + 0.01 * beat_index as f64,
                    diastolic_mmhg: 88.9,
                    contractility_mmhg: 50.2,
                    theta_cna_s: 1.65 + 0.1 * (beat_index as f64).sin(),
                    theta_vna_s: 1.65 - 0.05,
                    xi_cna_s: 0.1 * (beat_index as f64).sin(),
                    xi_vna_s: -0.05,
                    theta_cna_nominal_s: 1.65,
                    theta_vna_nominal_s: 1.65,
                },
                Outgoing::Heartbeat,
            ));
            beat_index += 1;
            next_beat += 0.83;
        }
        if t >= next_status {
            out.push(published(
                "/status",
                log + 3_000,
                stamp_ns as u64,
                &SimulationStatus {
                    header: header.clone(),
                    sim_time_s: t,
                    wall_time_s: t,
                    time_scale: 1.0,
                    real_time_factor: 0.9999,
                    steps: (t * 1000.0) as u64,
                    beats: beat_index,
                    publish_rate_hz: rate_hz,
                    theta_cna_s: 1.65,
                    theta_vna_s: 1.65,
                    noise_mode: "per-beat".into(),
                    preset: "printed".into(),
                    seed: 42,
                    recording: true,
                    recording_path: "x.mcap".into(),
                    ..SimulationStatus::default()
                },
                Outgoing::Status,
            ));
            next_status += 1.0;
        }
        if k % 10 == 0 {
            out.push(published(
                "/clock",
                log + 4_000,
                stamp_ns as u64,
                &Clock {
                    clock: Time::from_nanos(stamp_ns),
                },
                Outgoing::Clock,
            ));
        }
    }
    out
}

/// The checker's expected-values document for `messages` (all topics of `specs`).
pub fn expected_json(specs: &[TopicSpec], messages: &[Published]) -> serde_json::Value {
    let mut topics = serde_json::Map::new();
    for spec in specs {
        let list: Vec<serde_json::Value> = messages
            .iter()
            .filter(|m| m.topic == spec.topic)
            .map(|m| serde_json::json!({"log_time": m.log_time_ns, "message": m.json}))
            .collect();
        topics.insert(
            spec.topic.clone(),
            serde_json::json!({"type": spec.type_name, "messages": list}),
        );
    }
    serde_json::json!({ "topics": topics })
}

/// Runs the Python checker; returns its stdout, panics with its stderr on failure.
pub fn run_checker(
    recording: &std::path::Path,
    expected: &std::path::Path,
    extra: &[&str],
) -> String {
    let out = std::process::Command::new(python())
        .arg(checker())
        .arg(recording)
        .arg(expected)
        .args(extra)
        .output()
        .expect("running the python checker");
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(
        out.status.success(),
        "independent readers rejected {}:\n{}\n{}",
        recording.display(),
        stdout,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}
