//! Round trip of the recorder: what goes in through `RecorderHandle::record` comes back out of
//! the file, read with the Rust `mcap` crate, message for message; rotation, drops and refusals.

mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::path::Path;

use record_support::{sample_stream, topic_infos, topic_specs, Published};
use sh_cardio::interfaces::{
    from_cdr, BloodPressure, Clock, Heartbeat, NeuralActivity, RosInterface, SimulationStatus,
};
use sh_cardio::ports::{MessageSink, StartError, StopError};
use sh_cardio::record::recorder::RecorderOptions;
use sh_cardio::record::sink::McapSink;
use sh_cardio::record::{RecordConfig, RecordError, Recorder};

fn options(config: &RecordConfig) -> RecorderOptions {
    RecorderOptions::from_config(config).unwrap()
}

fn metadata() -> BTreeMap<String, String> {
    BTreeMap::from([
        (
            "program_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        ),
        ("preset".to_string(), "printed".to_string()),
        ("seed".to_string(), "42".to_string()),
    ])
}

fn record_all(
    path: &Path,
    messages: &[Published],
    config: &RecordConfig,
) -> sh_cardio::record::RecordingSummary {
    let recorder = Recorder::start(path, topic_specs(), metadata(), options(config)).unwrap();
    let handle = recorder.handle();
    for m in messages {
        let key = handle.key(m.topic).expect("registered topic");
        assert!(handle.record(key, m.log_time_ns, m.publish_time_ns, m.payload.clone()));
    }
    recorder.stop().unwrap()
}

/// Decodes a payload as the named type and returns its JSON form (for comparison).
fn decode_json(type_name: &str, payload: &[u8]) -> serde_json::Value {
    fn as_json<T: serde::de::DeserializeOwned + serde::Serialize>(p: &[u8]) -> serde_json::Value {
        serde_json::to_value(from_cdr::<T>(p).unwrap()).unwrap()
    }
    match type_name {
        n if n == BloodPressure::TYPE.ros_name() => as_json::<BloodPressure>(payload),
        n if n == NeuralActivity::TYPE.ros_name() => as_json::<NeuralActivity>(payload),
        n if n == Heartbeat::TYPE.ros_name() => as_json::<Heartbeat>(payload),
        n if n == SimulationStatus::TYPE.ros_name() => as_json::<SimulationStatus>(payload),
        n if n == Clock::TYPE.ros_name() => as_json::<Clock>(payload),
        other => panic!("unexpected type {other}"),
    }
}

fn read_back(paths: &[std::path::PathBuf]) -> Vec<(String, String, u64, u64, serde_json::Value)> {
    let mut out = Vec::new();
    for path in paths {
        let bytes = std::fs::read(path).unwrap();
        let summary = mcap::Summary::read(&bytes)
            .unwrap()
            .expect("a finished file has a summary");
        assert!(
            !summary.chunk_indexes.is_empty(),
            "{} has no chunk index",
            path.display()
        );
        for message in mcap::MessageStream::new(&bytes).unwrap() {
            let message = message.unwrap();
            let schema = message.channel.schema.as_ref().unwrap();
            out.push((
                message.channel.topic.clone(),
                schema.name.clone(),
                message.log_time,
                message.publish_time,
                decode_json(&schema.name, &message.data),
            ));
        }
    }
    out
}

#[test]
fn every_recorded_message_reads_back_with_the_rust_mcap_crate_in_order_and_equal() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let messages = sample_stream(20.0, 100.0);
    let summary = record_all(&path, &messages, &RecordConfig::default());
    assert_eq!(summary.messages, messages.len() as u64);
    assert_eq!(summary.dropped, 0);
    assert_eq!(summary.files, vec![path.clone()]);
    assert_eq!(summary.messages_per_topic["/blood_pressure"], 2000);

    let back = read_back(&summary.files);
    assert_eq!(back.len(), messages.len());
    for (i, (m, (topic, type_name, log, publish, json))) in messages.iter().zip(&back).enumerate() {
        assert_eq!(
            (m.topic, &m.type_name),
            (topic.as_str(), type_name),
            "message {i}"
        );
        assert_eq!(
            (m.log_time_ns, m.publish_time_ns),
            (*log, *publish),
            "message {i}"
        );
        assert_eq!(&m.json, json, "message {i} on {topic}");
    }

    // The run's parameters are in the file, so it says how to reproduce itself.
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let names: Vec<&str> = summary
        .metadata_indexes
        .iter()
        .map(|m| m.name.as_str())
        .collect();
    assert_eq!(names, ["sh_cardio.run", "rosbag2"]);
    // Newer rosbag2 reads the integer QoS layout when its record has no serialized_metadata.
    let rosbag2 = mcap::read::metadata(&bytes, &summary.metadata_indexes[1]).unwrap();
    assert!(!rosbag2.metadata.contains_key("serialized_metadata"));
    assert_eq!(rosbag2.metadata["ROS_DISTRO"], "humble");
    let index = &summary.metadata_indexes[0];
    let record = mcap::read::metadata(&bytes, index).unwrap();
    assert_eq!(record.metadata["seed"], "42");
    assert_eq!(record.metadata["preset"], "printed");
    assert_eq!(
        record.metadata["program_version"],
        env!("CARGO_PKG_VERSION")
    );
}

#[test]
fn size_rotation_splits_into_finished_files_that_together_hold_every_message() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.mcap");
    let messages = sample_stream(30.0, 100.0);
    let config = RecordConfig {
        max_bag_size_bytes: 60_000,
        chunk_size_bytes: 8 * 1024,
        ..RecordConfig::default()
    };
    let summary = record_all(&path, &messages, &config);
    assert!(summary.files.len() >= 3, "{:?}", summary.files);
    assert_eq!(summary.files[0], path);
    assert_eq!(summary.files[1], dir.path().join("big_1.mcap"));
    for file in &summary.files[..summary.files.len() - 1] {
        let len = std::fs::metadata(file).unwrap().len();
        // A file ends at the first chunk boundary past the limit: bounded overshoot.
        assert!(
            (60_000..60_000 + 3 * 8 * 1024).contains(&len),
            "{} is {len} bytes",
            file.display()
        );
    }
    let back = read_back(&summary.files);
    assert_eq!(back.len(), messages.len());
    assert!(messages.iter().zip(&back).all(|(m, b)| m.json == b.4));
}

#[test]
fn duration_rotation_starts_a_new_file_every_max_bag_duration_of_recorded_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("timed.mcap");
    let messages = sample_stream(25.0, 50.0);
    let config = RecordConfig {
        max_bag_duration_s: 10.0,
        ..RecordConfig::default()
    };
    let summary = record_all(&path, &messages, &config);
    assert_eq!(summary.files.len(), 3, "{:?}", summary.files);
    for file in &summary.files {
        let bytes = std::fs::read(file).unwrap();
        let stats = mcap::Summary::read(&bytes).unwrap().unwrap().stats.unwrap();
        let span_s = (stats.message_end_time - stats.message_start_time) as f64 * 1e-9;
        assert!(span_s < 10.0, "{} spans {span_s} s", file.display());
    }
    assert_eq!(read_back(&summary.files).len(), messages.len());
}

#[test]
fn a_path_under_proc_is_refused_at_start_with_the_path_in_the_message() {
    let err = Recorder::start(
        Path::new("/proc/sh_cardio_cannot_write_here.mcap"),
        topic_specs(),
        metadata(),
        options(&RecordConfig::default()),
    )
    .err()
    .expect("cannot record under /proc");
    assert!(matches!(err, RecordError::Create { .. }), "{err:?}");
    assert!(
        err.to_string()
            .contains("/proc/sh_cardio_cannot_write_here.mcap"),
        "{err}"
    );
}

#[test]
fn an_existing_device_is_refused_before_anything_is_written() {
    // /dev/full accepts open() and fails every write with ENOSPC; as an existing file it is
    // refused before that (a full disk is tested in record_node.rs).
    let err = Recorder::start(
        Path::new("/dev/full"),
        topic_specs(),
        metadata(),
        options(&RecordConfig::default()),
    )
    .err()
    .expect("cannot record to an existing device");
    assert!(matches!(err, RecordError::PathRefused(_)), "{err:?}");
    assert!(err.to_string().contains("/dev/full"), "{err}");
}

#[test]
fn a_full_queue_drops_and_counts_instead_of_blocking_the_caller() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tiny_queue.mcap");
    let config = RecordConfig {
        queue_depth: 4,
        ..RecordConfig::default()
    };
    let recorder = Recorder::start(&path, topic_specs(), metadata(), options(&config)).unwrap();
    let handle = recorder.handle();
    let key = handle.key("blood_pressure").unwrap();
    let payload = record_support::sample_stream(0.01, 100.0)[0]
        .payload
        .clone();
    let total = 200_000u64;
    for i in 0..total {
        handle.record(key, i, i, payload.clone());
    }
    let status = handle.status();
    let summary = recorder.stop().unwrap();
    assert!(
        summary.dropped > 0,
        "a queue of 4 must overflow under 200k messages"
    );
    assert_eq!(
        summary.dropped,
        status.messages_dropped.max(summary.dropped)
    );
    // Never blocks: a call that waited for the writer would have dropped nothing, so the
    // drops above show that a full queue returns at once (no wall-clock bound needed).
    assert_eq!(summary.messages + summary.dropped, total);
}

#[test]
fn the_sink_records_a_selected_subset_and_refuses_double_start_and_idle_stop() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("subset.mcap");
    let mut sink = McapSink::new(
        RecordConfig {
            topics: vec!["heartbeat".into(), "/status".into()],
            directory: dir.path().to_path_buf(),
            ..RecordConfig::default()
        },
        metadata(),
    );
    assert!(
        matches!(sink.start(path.to_str()), Err(StartError::NotSetUp)),
        "the topics come first"
    );
    sink.advertise(&topic_infos());
    assert!(matches!(sink.stop(), Err(StopError::NotRecording)));
    assert!(!sink.status().recording);
    sink.start(path.to_str()).unwrap();
    assert!(sink.status().recording);
    let again = sink.start(dir.path().join("other.mcap").to_str());
    match &again {
        Err(StartError::Refused(source)) => assert!(
            matches!(
                source.downcast_ref::<RecordError>(),
                Some(RecordError::AlreadyRecording { .. })
            ),
            "{source:?}"
        ),
        other => panic!("expected a refusal, got {other:?}"),
    }
    let messages = sample_stream(10.0, 100.0);
    for m in &messages {
        sink.on_message(m.message());
    }
    let (written_path, count) = sink.stop().unwrap();
    assert_eq!(written_path, path.display().to_string());
    let expected = messages
        .iter()
        .filter(|m| m.topic == "/heartbeat" || m.topic == "/status")
        .count() as u64;
    assert_eq!(count, expected);
    let info = sh_cardio::record::info::info_file(&path).unwrap();
    let topics: Vec<&str> = info.topics.values().map(|t| t.topic.as_str()).collect();
    assert_eq!(topics, ["/heartbeat", "/status"]);
    let status = sink.status();
    assert!(!status.recording && status.error.is_empty(), "{status:?}");
    assert_eq!(status.recorded_messages, expected);
    // A second recording after the first one stopped is fine.
    sink.start(dir.path().join("second.mcap").to_str()).unwrap();
    assert!(sink.status().recording);
}
