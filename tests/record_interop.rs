//! Independent readers: a recording made by the recorder is decoded by `mcap` +
//! `mcap-ros2-support` (from the schema embedded in the file) and by `rosbags`, in Python, and
//! every value must equal what was published. Also after a crash snapshot + `recover`.

mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::time::{Duration, Instant};

use record_support::{expected_json, run_checker, sample_stream, topic_specs};
use sh_cardio::record::recorder::RecorderOptions;
use sh_cardio::record::recover::recover_file;
use sh_cardio::record::scan::BadCrcPolicy;
use sh_cardio::record::{RecordConfig, Recorder};

fn metadata() -> BTreeMap<String, String> {
    BTreeMap::from([("seed".to_string(), "42".to_string())])
}

#[test]
fn python_mcap_ros2_and_rosbags_decode_every_message_with_equal_values() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("interop.mcap");
    let messages = sample_stream(15.0, 100.0);
    let recorder = Recorder::start(
        &path,
        topic_specs(),
        metadata(),
        RecorderOptions::from_config(&RecordConfig::default()).unwrap(),
    )
    .unwrap();
    let handle = recorder.handle();
    for m in &messages {
        assert!(handle.record(
            handle.key(m.topic).unwrap(),
            m.log_time_ns,
            m.publish_time_ns,
            m.payload.clone()
        ));
    }
    recorder.stop().unwrap();
    let expected = dir.path().join("expected.json");
    std::fs::write(
        &expected,
        expected_json(&topic_specs(), &messages).to_string(),
    )
    .unwrap();
    let out = run_checker(&path, &expected, &[]);
    let summary: serde_json::Value = serde_json::from_str(out.trim()).unwrap();
    assert_eq!(summary["mcap"]["/blood_pressure"], 1500);
    assert_eq!(summary["rosbags"]["/blood_pressure"], 1500);
    assert_eq!(
        summary["rosbags"]["/heartbeat"],
        summary["mcap"]["/heartbeat"]
    );

    // The checker is not a rubber stamp: one changed value, one missing message, each fail it.
    let mut tampered = expected_json(&topic_specs(), &messages);
    tampered["topics"]["/heartbeat"]["messages"][3]["message"]["systolic_mmhg"] = 1.0.into();
    std::fs::write(&expected, tampered.to_string()).unwrap();
    assert!(!checker_accepts(&path, &expected));
    let mut extra = expected_json(&topic_specs(), &messages);
    extra["topics"]["/status"]["messages"]
        .as_array_mut()
        .unwrap()
        .push(serde_json::json!({"log_time": 1, "message": {}}));
    std::fs::write(&expected, extra.to_string()).unwrap();
    assert!(!checker_accepts(&path, &expected));
}

fn checker_accepts(recording: &std::path::Path, expected: &std::path::Path) -> bool {
    std::process::Command::new(record_support::python())
        .arg(record_support::checker())
        .arg(recording)
        .arg(expected)
        .output()
        .unwrap()
        .status
        .success()
}

/// Messages the file must hold, read as it is written, before the snapshot is taken.
const READABLE_BEFORE_SNAPSHOT: u64 = 200;

#[test]
fn a_snapshot_taken_mid_recording_recovers_to_a_prefix_of_what_was_recorded_that_both_readers_accept(
) {
    // Messages arrive paced at 500 per second of wall time (log times follow wall time); a copy
    // of the file taken while the writer runs is what a SIGKILL leaves on disk. It is taken
    // once the file holds some messages, however long the writer took to flush them.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("live.mcap");
    let messages = sample_stream(30.0, 100.0);
    let recorder = Recorder::start(
        &path,
        topic_specs(),
        metadata(),
        RecorderOptions::from_config(&RecordConfig::default()).unwrap(),
    )
    .unwrap();
    let handle = recorder.handle();
    let start = Instant::now();
    let t0 = messages[0].log_time_ns;
    let readable = || {
        sh_cardio::record::info::info_file(&path)
            .map(|info| info.messages)
            .unwrap_or(0)
    };
    let mut sent = 0;
    // What the recorder took (a full queue drops and counts instead).
    let mut accepted = Vec::new();
    let mut checked_at = Instant::now();
    let deadline = start + Duration::from_secs(120);
    let snapshot = loop {
        assert!(
            Instant::now() < deadline,
            "{} readable messages",
            readable()
        );
        if checked_at.elapsed() >= Duration::from_millis(50) {
            checked_at = Instant::now();
            if readable() >= READABLE_BEFORE_SNAPSHOT {
                break std::fs::read(&path).unwrap();
            }
        }
        let Some(m) = messages.get(sent) else {
            std::thread::sleep(Duration::from_millis(1));
            continue;
        };
        let due = Duration::from_nanos(m.log_time_ns - t0);
        if start.elapsed() >= due {
            if handle.record(
                handle.key(m.topic).unwrap(),
                m.log_time_ns,
                m.publish_time_ns,
                m.payload.clone(),
            ) {
                accepted.push(m.clone());
            }
            sent += 1;
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
    };
    drop(recorder);
    let crashed = dir.path().join("crashed.mcap");
    std::fs::write(&crashed, &snapshot).unwrap();
    assert!(
        mcap::Summary::read(&snapshot)
            .map(|s| s.is_none())
            .unwrap_or(true),
        "a snapshot of a running recording has no summary"
    );

    let recovered = dir.path().join("recovered.mcap");
    let report = recover_file(&crashed, &recovered, BadCrcPolicy::Drop).unwrap();
    // The file only grew after it held that many readable messages.
    assert!(report.messages >= READABLE_BEFORE_SNAPSHOT, "{report}");
    assert!(report.messages as usize <= accepted.len());

    // Both readers accept the recovered file; it holds, per topic, the first messages that
    // were recorded (a prefix), values and log times equal.
    let expected = dir.path().join("expected.json");
    std::fs::write(
        &expected,
        expected_json(&topic_specs(), &accepted).to_string(),
    )
    .unwrap();
    run_checker(&recovered, &expected, &["--prefix"]);
}

#[test]
fn the_jazzy_qos_layout_is_read_by_both_python_readers_too() {
    use sh_cardio::ports::MessageSink;
    use sh_cardio::record::sink::McapSink;
    use sh_cardio::record::QosLayout;
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("jazzy.mcap");
    let messages = sample_stream(3.0, 100.0);
    let mut sink = McapSink::new(
        RecordConfig {
            qos_layout: QosLayout::Jazzy,
            directory: dir.path().to_path_buf(),
            ..RecordConfig::default()
        },
        metadata(),
    );
    sink.advertise(&record_support::topic_infos());
    sink.start(path.to_str()).unwrap();
    for m in &messages {
        sink.on_message(m.message());
    }
    sink.stop().unwrap();
    let info = sh_cardio::record::info::info_file(&path).unwrap();
    let qos = &info.topics.values().next().unwrap().metadata["offered_qos_profiles"];
    assert!(qos.contains("history: keep_last"), "{qos}");
    // No `rosbag2` record, so rosbag2 ≥ Jazzy assumes its current version and reads the names.
    assert!(info.metadata.iter().all(|(name, _)| name != "rosbag2"));
    let expected = dir.path().join("expected.json");
    std::fs::write(
        &expected,
        expected_json(&topic_specs(), &messages).to_string(),
    )
    .unwrap();
    run_checker(&path, &expected, &[]);
}
