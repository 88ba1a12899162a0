//! Files this project did not write: a rosbag2-format MCAP bag made by an independent writer
//! (`rosbags`, metadata version 9 as Jazzy's rosbag2 writes it) for the node's types is read by
//! `mcap info`, exported to CSV with the right values, and replayed over DDS (domain 62) so that
//! a subscriber receives exactly the written messages.

mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::{Path, PathBuf};
use std::time::Duration;

use ros2_client::{Name, NodeName, NodeOptions};
use sh_cardio::interfaces::{BloodPressure, Heartbeat, RosInterface};
use sh_cardio::record::export::{export_csv, Decoders};
use sh_cardio::replay::{load, play, ReplayOptions};
use sh_cardio::ros::network::loopback_context;

/// Writes the bag with the Python writer; returns (the .mcap file, the expected messages).
fn rosbag2_file(dir: &Path) -> (PathBuf, serde_json::Value) {
    let script =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/mcap_interop/make_rosbag2_recording.py");
    let msg_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("msg/msg");
    let bag = dir.join("bag");
    let expected = dir.join("bag.expected.json");
    let out = std::process::Command::new(record_support::python())
        .arg(script)
        .arg(msg_dir)
        .arg(&bag)
        .arg(&expected)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let file = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
    let expected: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&expected).unwrap()).unwrap();
    (file, expected)
}

fn expected_messages<T: serde::de::DeserializeOwned>(
    expected: &serde_json::Value,
    topic: &str,
) -> Vec<(u64, T)> {
    expected["topics"][topic]["messages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            (
                m["log_time"].as_u64().unwrap(),
                serde_json::from_value(m["message"].clone()).unwrap(),
            )
        })
        .collect()
}

#[test]
fn info_and_csv_export_read_a_rosbag2_bag_with_exact_values() {
    let dir = tempfile::tempdir().unwrap();
    let (file, expected) = rosbag2_file(dir.path());
    let info = sh_cardio::record::info::info_file(&file).unwrap();
    assert_eq!(info.profile, "ros2");
    assert!(info.scan.data_end_seen);
    let counts: Vec<(String, u64)> = info
        .topics
        .values()
        .map(|t| (t.topic.clone(), t.messages))
        .collect();
    assert_eq!(
        counts,
        vec![
            ("/blood_pressure".to_string(), 300),
            ("/heartbeat".to_string(), 4)
        ]
    );

    let csv_dir = dir.path().join("csv");
    let report = export_csv(&file, &csv_dir, &[], &Decoders::project()).unwrap();
    assert!(
        report.skipped.is_empty() && report.decode_errors.is_empty(),
        "{report:?}"
    );
    let text = std::fs::read_to_string(csv_dir.join("blood_pressure.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "log_time_ns,publish_time_ns,header.stamp.sec,header.stamp.nanosec,header.frame_id,pressure_mmhg,dp_dt_mmhg_per_s,tau_v_s,in_systole,sim_time_s"
    );
    let want: Vec<(u64, BloodPressure)> = expected_messages(&expected, "/blood_pressure");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), want.len());
    for (row, (log, msg)) in rows.iter().zip(&want) {
        assert_eq!(row[0].parse::<u64>().unwrap(), *log);
        // Floats are written in the shortest form that parses back to the same value.
        assert_eq!(row[5].parse::<f64>().unwrap(), msg.pressure_mmhg);
        assert_eq!(row[6].parse::<f64>().unwrap(), msg.dp_dt_mmhg_per_s);
        assert_eq!(row[8], msg.in_systole.to_string());
    }
    assert_eq!(report.files["/heartbeat"].1, 4);
}

#[test]
fn a_rosbag2_bag_replays_to_a_subscriber_message_for_message() {
    let dir = tempfile::tempdir().unwrap();
    let (file, expected) = rosbag2_file(dir.path());
    let recording = load(&file, &[]).unwrap();
    assert_eq!(recording.messages.len(), 304);
    let qos = &recording.channels[recording.channel_index("/blood_pressure").unwrap()].qos;
    assert_eq!(
        qos.depth,
        Some(100),
        "the v9 (string enum) QoS of the bag is understood"
    );

    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let (bp, beats) = runtime.block_on(async {
        let peer = loopback_context(62).unwrap();
        let mut node = peer
            .new_node(
                NodeName::new("/", "bag_listener").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        let qos = ros2_client::QosProfile::subscription_default()
            .reliability(ros2_client::qos::Reliability::Reliable {
                when_full: ros2_client::qos::WhenFull::DEFAULT,
            })
            .history(ros2_client::qos::History::KeepLast { depth: 1000 });
        let bp_topic = node
            .create_topic(
                &Name::parse("/blood_pressure").unwrap(),
                BloodPressure::TYPE.message_type_name(),
                &qos,
            )
            .unwrap();
        let hb_topic = node
            .create_topic(
                &Name::parse("/heartbeat").unwrap(),
                Heartbeat::TYPE.message_type_name(),
                &qos,
            )
            .unwrap();
        let bp_sub = node
            .create_subscription::<BloodPressure>(&bp_topic, Some(qos.clone()))
            .unwrap();
        let hb_sub = node
            .create_subscription::<Heartbeat>(&hb_topic, Some(qos))
            .unwrap();
        let spinner = node.spinner().unwrap();
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
        let player = loopback_context(62).unwrap();
        let options = ReplayOptions {
            rate: 2.0,
            wait_for_subscribers: Some(Duration::from_secs(120)),
            delay: Duration::from_millis(700),
            ..ReplayOptions::default()
        };
        let play_task = play(&player, &recording, &options, std::future::pending::<()>());
        let receive = async {
            let mut bp = Vec::new();
            let mut beats = Vec::new();
            let deadline = tokio::time::Instant::now() + Duration::from_secs(120);
            while bp.len() < 300 || beats.len() < 4 {
                tokio::select! {
                    m = bp_sub.async_take() => bp.push(m.unwrap().0),
                    m = hb_sub.async_take() => beats.push(m.unwrap().0),
                    _ = tokio::time::sleep_until(deadline) => break,
                }
            }
            (bp, beats)
        };
        let (report, received) = tokio::join!(play_task, receive);
        let report = report.unwrap();
        assert_eq!(report.published["/blood_pressure"], 300);
        received
    });
    let want_bp: Vec<BloodPressure> =
        expected_messages::<BloodPressure>(&expected, "/blood_pressure")
            .into_iter()
            .map(|(_, m)| m)
            .collect();
    let want_hb: Vec<Heartbeat> = expected_messages::<Heartbeat>(&expected, "/heartbeat")
        .into_iter()
        .map(|(_, m)| m)
        .collect();
    assert_eq!(bp, want_bp);
    assert_eq!(beats, want_hb);
}
