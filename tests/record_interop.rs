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

#[test]
fn a_snapshot_taken_mid_recording_recovers_to_a_file_both_readers_accept_missing_at_most_a_second()
{
    // Messages arrive paced at 500 per second of wall time (log times follow wall time); a copy
    // of the file taken while the writer runs is what a SIGKILL leaves on disk.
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
    let wall_per_log_ns = 1.0; // log time advances with wall time
    let t0 = messages[0].log_time_ns;
    let mut sent = 0;
    let snapshot_after = Duration::from_millis(2600);
    while start.elapsed() < snapshot_after && sent < messages.len() {
        let m = &messages[sent];
        let due = Duration::from_nanos(((m.log_time_ns - t0) as f64 * wall_per_log_ns) as u64);
        if start.elapsed() >= due {
            handle.record(
                handle.key(m.topic).unwrap(),
                m.log_time_ns,
                m.publish_time_ns,
                m.payload.clone(),
            );
            sent += 1;
        } else {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
    let snapshot = std::fs::read(&path).unwrap();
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
    assert!(report.messages > 0);
    let published = &messages[..sent];
    let kept = report.messages as usize;
    assert!(kept <= sent);
    let lost_span_s = if kept < sent {
        (published[sent - 1].log_time_ns - published[kept].log_time_ns) as f64 * 1e-9
    } else {
        0.0
    };
    assert!(
        lost_span_s <= 1.0,
        "recovery lost {lost_span_s:.3} s ({} of {sent} messages)",
        sent - kept
    );

    // Both readers accept the recovered file; it holds exactly the first `kept` published
    // messages per topic, values equal, and misses at most the last second.
    let expected = dir.path().join("expected.json");
    std::fs::write(
        &expected,
        expected_json(&topic_specs(), published).to_string(),
    )
    .unwrap();
    run_checker(&recovered, &expected, &["--allow-missing-tail-s", "1.0"]);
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
