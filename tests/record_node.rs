//! The recorder inside the real node, over real DDS on loopback (ROS_DOMAIN_ID 70-74 and 40):
//! what the file holds equals what a subscriber received; the recording services; SIGTERM gives
//! a finished file; after SIGKILL, `mcap recover` gives a valid file that is a prefix of what
//! the node published (in order, nothing missing); a disk that fills up stops the recorder with
//! an error in `status` while the node keeps publishing. Every file is also read by the
//! independent Python readers. Each test waits for a count (messages in the file, samples
//! received) with a generous deadline, never for a fixed time; how much a SIGKILL loses in wall
//! time is what `cargo bench --bench node_timing` prints.

#[path = "node_support/support.rs"]
mod node_support;
mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use node_support::{
    assert_in_order_with_at_most, call, collect_n, collect_until, first_message, setup, wait_for,
    Peer, DATA_TIMEOUT, DEEP, MATCH_TIMEOUT,
};
use sh_cardio::interfaces::{
    from_cdr, BloodPressure, Clock, Ecg, Heartbeat, NeuralActivity, RosInterface, SimulationStatus,
    StartRecording, StartRecordingRequest, StopRecording, StopRecordingRequest,
};
use sh_cardio::ports::MessageSink;
use sh_cardio::record::recover::recover_file;
use sh_cardio::record::scan::BadCrcPolicy;
use sh_cardio::record::sink::McapSink;
use sh_cardio::record::RecordConfig;
use sh_cardio::ros::{run_node, NodeSetup};

/// A recorded message decoded by the Rust mirrors: (topic, log_time, JSON value).
type Decoded = (String, u64, serde_json::Value);

fn decode_file(path: &Path) -> (Vec<Decoded>, BTreeMap<String, String>) {
    let mut out = Vec::new();
    let mut types = BTreeMap::new();
    let recording = sh_cardio::replay::load(path, &[]).expect("readable recording");
    for channel in &recording.channels {
        types.insert(channel.topic.clone(), channel.type_name.clone());
    }
    for m in &recording.messages {
        let channel = &recording.channels[m.channel];
        fn j<T: serde::de::DeserializeOwned + serde::Serialize>(p: &[u8]) -> serde_json::Value {
            serde_json::to_value(from_cdr::<T>(p).expect("decodes")).unwrap()
        }
        let t = channel.type_name.as_str();
        let value = if t == BloodPressure::TYPE.ros_name() {
            j::<BloodPressure>(&m.payload)
        } else if t == NeuralActivity::TYPE.ros_name() {
            j::<NeuralActivity>(&m.payload)
        } else if t == Heartbeat::TYPE.ros_name() {
            j::<Heartbeat>(&m.payload)
        } else if t == SimulationStatus::TYPE.ros_name() {
            j::<SimulationStatus>(&m.payload)
        } else if t == Clock::TYPE.ros_name() {
            j::<Clock>(&m.payload)
        } else if t == Ecg::TYPE.ros_name() {
            j::<Ecg>(&m.payload)
        } else {
            panic!("unexpected type {t}")
        };
        out.push((channel.topic.clone(), m.log_time_ns, value));
    }
    (out, types)
}

/// Runs both Python readers on `path`, expecting exactly the Rust decoding of the file, so
/// three independent CDR decoders must agree on every value.
fn python_readers_agree(path: &Path, dir: &Path, extra: &[&str]) {
    let (decoded, types) = decode_file(path);
    let mut topics = serde_json::Map::new();
    for (topic, type_name) in &types {
        // The Rust reader sorts by log time; the checker compares per topic in file order,
        // which is log-time order within a topic for this recorder.
        let list: Vec<serde_json::Value> = decoded
            .iter()
            .filter(|(t, _, _)| t == topic)
            .map(|(_, log, v)| serde_json::json!({"log_time": log, "message": v}))
            .collect();
        topics.insert(
            topic.clone(),
            serde_json::json!({"type": type_name, "messages": list}),
        );
    }
    let expected = dir.join(format!(
        "{}.expected.json",
        path.file_name().unwrap().to_string_lossy()
    ));
    std::fs::write(
        &expected,
        serde_json::json!({ "topics": topics }).to_string(),
    )
    .unwrap();
    record_support::run_checker(path, &expected, extra);
}

fn with_time_scale(mut setup: NodeSetup, scale: f64) -> NodeSetup {
    setup.node.time_scale = scale;
    setup
}

/// Every message the node published, as handed to its sink: (topic, log_time, JSON).
type PublishedLog = Arc<Mutex<Vec<Decoded>>>;

/// The recorder's sink plus a log of what the node published through the hook.
struct Tee {
    recorder: McapSink,
    topics: Vec<String>,
    published: PublishedLog,
}

impl MessageSink for Tee {
    fn advertise(&mut self, topics: &[sh_cardio::ports::TopicInfo]) {
        self.topics = topics.iter().map(|t| t.topic.clone()).collect();
        self.recorder.advertise(topics);
    }
    fn on_message(&mut self, message: sh_cardio::ports::PublishedMessage) {
        use sh_cardio::ports::Outgoing;
        let json = match &message.payload {
            Outgoing::BloodPressure(m) => serde_json::to_value(m),
            Outgoing::NeuralActivity(m) => serde_json::to_value(m),
            Outgoing::Heartbeat(m) => serde_json::to_value(m),
            Outgoing::Status(m) => serde_json::to_value(m),
            Outgoing::Clock(m) => serde_json::to_value(m),
            Outgoing::Ecg(m) => serde_json::to_value(m),
        }
        .unwrap();
        if self.recorder.status().recording {
            self.published.lock().unwrap().push((
                self.topics[message.topic_index].clone(),
                message.log_time_ns,
                json,
            ));
        }
        self.recorder.on_message(message);
    }
    fn status(&self) -> sh_cardio::ports::RecordingStatus {
        self.recorder.status()
    }
    fn start(&mut self, path: Option<&str>) -> Result<String, sh_cardio::ports::StartError> {
        self.recorder.start(path)
    }
    fn stop(&mut self) -> Result<(String, u64), sh_cardio::ports::StopError> {
        self.recorder.stop()
    }
    fn finish(&mut self) {
        self.recorder.finish()
    }
}

struct RecordingNode {
    published: PublishedLog,
    runtime: tokio::runtime::Runtime,
    stop: Option<tokio::sync::oneshot::Sender<()>>,
    task: Option<
        tokio::task::JoinHandle<Result<sh_cardio::ros::RunReport, sh_cardio::ros::NodeError>>,
    >,
}

impl RecordingNode {
    fn start(setup: NodeSetup, record: RecordConfig) -> Self {
        let _ = env_logger::builder().is_test(true).try_init();
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
            .unwrap();
        let metadata = BTreeMap::from([("seed".to_string(), setup.seed.to_string())]);
        let published = Arc::new(Mutex::new(Vec::new()));
        let sink: Box<dyn MessageSink> = Box::new(Tee {
            recorder: McapSink::new(record, metadata),
            topics: Vec::new(),
            published: published.clone(),
        });
        let (stop, stopped) = tokio::sync::oneshot::channel::<()>();
        let task = runtime.spawn(run_node(setup, Some(sink), async {
            let _ = stopped.await;
        }));
        Self {
            runtime,
            stop: Some(stop),
            task: Some(task),
            published,
        }
    }

    /// Stops the node (as SIGINT would) and returns its report.
    fn stop(&mut self) -> sh_cardio::ros::RunReport {
        let _ = self.stop.take().expect("not stopped").send(());
        let task = self.task.take().expect("not stopped");
        self.runtime
            .block_on(task)
            .unwrap()
            .expect("node ran without error")
    }
}

#[test]
fn the_recording_holds_exactly_what_a_subscriber_received_at_time_scale_five() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("node.mcap");
    let mut node = RecordingNode::start(
        with_time_scale(setup(70), 5.0),
        RecordConfig {
            path: Some(path.clone()),
            ..RecordConfig::default()
        },
    );
    let mut peer = Peer::new(&node.runtime, 70, "record_listener");
    let beats_sub = peer.subscribe::<Heartbeat>("/heartbeat", 1000);
    let bp_sub = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let status_sub = peer.subscribe::<SimulationStatus>("/status", 10);
    let first_bp = first_message(&node.runtime, &bp_sub, "the first blood_pressure");
    let bp: Vec<BloodPressure> = collect_n(&node.runtime, &bp_sub, 400, "400 blood_pressure");
    let beats: Vec<Heartbeat> = collect_n(&node.runtime, &beats_sub, 10, "10 heartbeats");
    let status = wait_for(
        &node.runtime,
        &status_sub,
        MATCH_TIMEOUT,
        "a status while recording",
        |s| s.recording && s.recorded_messages > 0,
    );
    assert_eq!(status.recording_path, path.display().to_string());
    assert_eq!(
        status.recording_dropped_messages, 0,
        "no drops at default rates"
    );
    assert!(
        status.recording_error.is_empty(),
        "{}",
        status.recording_error
    );
    let report = node.stop();

    // The file is finished (summary present) and holds a contiguous run of beats from index 0.
    let bytes = std::fs::read(&path).unwrap();
    assert!(
        mcap::Summary::read(&bytes).unwrap().is_some(),
        "clean stop must finish the file"
    );
    let (decoded, types) = decode_file(&path);
    assert_eq!(types["/blood_pressure"], "sh_cardio_msgs/msg/BloodPressure");
    assert!(
        types.contains_key("/clock"),
        "time_scale 5 publishes /clock, which is recorded"
    );
    let recorded_beats: Vec<Heartbeat> = decoded
        .iter()
        .filter(|(t, _, _)| t == "/heartbeat")
        .map(|(_, _, v)| serde_json::from_value(v.clone()).unwrap())
        .collect();
    assert!(
        recorded_beats.len() >= beats.len(),
        "{} beats recorded, {} received",
        recorded_beats.len(),
        beats.len()
    );
    assert!(
        recorded_beats
            .iter()
            .enumerate()
            .all(|(i, b)| b.beat_index == i as u64),
        "beats missing from the recording"
    );
    // Every beat the subscriber got is in the file, equal.
    for beat in &beats {
        assert_eq!(&recorded_beats[beat.beat_index as usize], beat);
    }
    // The blood pressure the subscriber received is an equal run of the recording, in order,
    // missing at most the publications DDS refused (the recorder takes those too).
    let recorded_bp: Vec<BloodPressure> = decoded
        .iter()
        .filter(|(t, _, _)| t == "/blood_pressure")
        .map(|(_, _, v)| serde_json::from_value(v.clone()).unwrap())
        .collect();
    let received_bp: Vec<BloodPressure> = std::iter::once(first_bp).chain(bp).collect();
    assert_in_order_with_at_most(
        &received_bp,
        &recorded_bp,
        report.dropped_publications,
        "received blood_pressure in the recording",
    );

    // Round trip: the file holds exactly what the node published while recording — same count
    // per topic, same values, same log times, in the same order per topic.
    let published = node.published.lock().unwrap().clone();
    for topic in [
        "/blood_pressure",
        "/neural_activity",
        "/heartbeat",
        "/status",
        "/clock",
    ] {
        let sent: Vec<&Decoded> = published.iter().filter(|(t, _, _)| t == topic).collect();
        let kept: Vec<&Decoded> = decoded.iter().filter(|(t, _, _)| t == topic).collect();
        assert_eq!(
            kept.len(),
            sent.len(),
            "{topic}: recorded vs published count"
        );
        assert!(
            sent.iter().zip(&kept).all(|(a, b)| a == b),
            "{topic}: recorded ≠ published"
        );
    }
    // blood_pressure, neural_activity and /clock at each of the 401 ticks or more.
    assert!(
        published.len() > 1200,
        "{} messages published",
        published.len()
    );

    python_readers_agree(&path, dir.path(), &[]);
}

#[test]
fn recording_services_refuse_an_unwritable_path_then_record_and_report_the_count() {
    let dir = tempfile::tempdir().unwrap();
    let record = RecordConfig {
        directory: dir.path().to_path_buf(),
        confine_service_paths: false,
        ..RecordConfig::default()
    };
    let mut node = RecordingNode::start(setup(71), record);
    let mut peer = Peer::new(&node.runtime, 71, "record_client");
    let mapping = ros2_client::ServiceMapping::Enhanced;
    let start = peer.client::<StartRecording>("/start_recording", mapping);
    let stop = peer.client::<StopRecording>("/stop_recording", mapping);
    let bp_sub = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let status_sub = peer.subscribe::<SimulationStatus>("/status", 10);
    first_message(&node.runtime, &bp_sub, "blood_pressure");

    let idle = call(&node.runtime, &peer, &stop, StopRecordingRequest::default());
    assert!(!idle.success, "stop without a recording must be refused");

    let refused = call(
        &node.runtime,
        &peer,
        &start,
        StartRecordingRequest {
            path: "/proc/sh_cardio/no.mcap".into(),
        },
    );
    assert!(!refused.success);
    assert!(
        refused.message.contains("/proc/sh_cardio/no.mcap"),
        "{}",
        refused.message
    );
    let status = wait_for(
        &node.runtime,
        &status_sub,
        MATCH_TIMEOUT,
        "status with the error",
        |s| !s.recording_error.is_empty(),
    );
    assert!(!status.recording);
    // The node kept publishing.
    samples_simulated_after(&node.runtime, &bp_sub, status.sim_time_s, 20);

    let path = dir.path().join("by_service.mcap");
    let started = call(
        &node.runtime,
        &peer,
        &start,
        StartRecordingRequest {
            path: path.display().to_string(),
        },
    );
    assert!(started.success, "{}", started.message);
    assert_eq!(started.path, path.display().to_string());
    let recording = wait_for(
        &node.runtime,
        &status_sub,
        DATA_TIMEOUT,
        "300 messages recorded",
        |s| s.recording && s.recorded_messages >= 300,
    );
    let stopped = call(&node.runtime, &peer, &stop, StopRecordingRequest::default());
    assert!(stopped.success, "{}", stopped.message);
    assert_eq!(stopped.path, path.display().to_string());
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("finished by stop_recording");
    assert_eq!(summary.stats.unwrap().message_count, stopped.message_count);
    assert!(
        stopped.message_count >= recording.recorded_messages,
        "{} messages in the file, {} recorded before the stop",
        stopped.message_count,
        recording.recorded_messages
    );
    node.stop();
}

#[test]
fn start_recording_never_destroys_a_file_and_stays_in_the_recording_directory() {
    let outer = tempfile::tempdir().unwrap();
    let dir = outer.path().join("recordings");
    std::fs::create_dir_all(dir.join("day1")).unwrap();
    let precious = outer.path().join("notes.txt");
    std::fs::write(&precious, b"not a recording").unwrap();
    std::fs::write(dir.join("old.mcap"), b"an earlier recording").unwrap();
    std::os::unix::fs::symlink(&precious, dir.join("link.mcap")).unwrap();
    let record = RecordConfig {
        directory: dir.clone(),
        ..RecordConfig::default()
    };
    let mut node = RecordingNode::start(setup(72), record);
    let mut peer = Peer::new(&node.runtime, 72, "hostile_record_client");
    let mapping = ros2_client::ServiceMapping::Enhanced;
    let start = peer.client::<StartRecording>("/start_recording", mapping);
    let stop = peer.client::<StopRecording>("/stop_recording", mapping);
    let status_sub = peer.subscribe::<SimulationStatus>("/status", 10);
    let ask = |path: &str| {
        call(
            &node.runtime,
            &peer,
            &start,
            StartRecordingRequest { path: path.into() },
        )
    };

    for (path, why) in [
        ("old.mcap", "already exists"),
        ("link.mcap", "already exists"),
        ("../escape.mcap", "`..` is not allowed"),
        ("day1/../../escape.mcap", "`..` is not allowed"),
        (
            "/tmp/sh_cardio_outside.mcap",
            "outside the recording directory",
        ),
        (
            precious.to_str().unwrap(),
            "outside the recording directory",
        ),
    ] {
        let reply = ask(path);
        assert!(!reply.success, "{path} must be refused");
        assert!(reply.message.contains(why), "{path}: {}", reply.message);
    }
    assert_eq!(std::fs::read(&precious).unwrap(), b"not a recording");
    assert_eq!(
        std::fs::read(dir.join("old.mcap")).unwrap(),
        b"an earlier recording"
    );
    assert!(!outer.path().join("escape.mcap").exists());
    assert!(!Path::new("/tmp/sh_cardio_outside.mcap").exists());

    let first = ask("day1/run.mcap");
    assert!(first.success, "{}", first.message);
    let again = ask("day1/other.mcap");
    assert!(!again.success && again.message.contains("already recording"));
    // A refused request is answered to its caller; the healthy recording shows no error.
    let status = wait_for(
        &node.runtime,
        &status_sub,
        MATCH_TIMEOUT,
        "status while recording, with messages written",
        |s| s.recording && s.recorded_messages > 0,
    );
    assert_eq!(status.recording_error, "", "the recording is healthy");
    let stopped = call(&node.runtime, &peer, &stop, StopRecordingRequest::default());
    assert!(stopped.success, "{}", stopped.message);
    let recorded = std::fs::read(dir.join("day1/run.mcap")).unwrap();
    assert!(mcap::Summary::read(&recorded).unwrap().is_some());

    // Reusing the name is refused and leaves the first recording whole.
    let reuse = ask("day1/run.mcap");
    assert!(!reuse.success && reuse.message.contains("already exists"));
    assert_eq!(std::fs::read(dir.join("day1/run.mcap")).unwrap(), recorded);
    node.stop();
}

fn binary() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_sh_cardio"))
}

fn spawn_node(domain: u16, args: &[&str], shell_prefix: Option<&str>) -> Child {
    let mut command = match shell_prefix {
        None => {
            let mut c = Command::new(binary());
            c.arg("node").args(args);
            c
        }
        Some(prefix) => {
            let quoted: Vec<String> = args.iter().map(|a| format!("'{a}'")).collect();
            let mut c = Command::new("sh");
            c.arg("-c").arg(format!(
                "{prefix}; exec '{}' node {}",
                binary().display(),
                quoted.join(" ")
            ));
            c
        }
    };
    command
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .env("ROS_LOCALHOST_ONLY", "1")
        .env("RUST_LOG", "sh_cardio=info")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("starting sh_cardio node")
}

fn signal(child: &Child, name: &str) {
    let status = Command::new("kill")
        .arg(format!("-{name}"))
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(status.success());
}

fn wait_exit(child: &mut Child, limit: Duration) -> std::process::ExitStatus {
    let deadline = Instant::now() + limit;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("the node did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits until the file at `path`, read as it is being written, satisfies `done` (`what`).
fn wait_for_file(
    path: &Path,
    what: &str,
    done: impl Fn(&sh_cardio::record::info::FileInfo) -> bool,
) {
    let deadline = Instant::now() + DATA_TIMEOUT;
    loop {
        if let Ok(info) = sh_cardio::record::info::info_file(path) {
            if done(&info) {
                return;
            }
        }
        assert!(
            Instant::now() < deadline,
            "{} has not {what} after {DATA_TIMEOUT:?}",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// Waits until the file at `path`, read as it is being written, holds `messages` messages.
fn wait_for_messages_in(path: &Path, messages: u64) {
    wait_for_file(path, &format!("{messages} readable messages"), |info| {
        info.messages >= messages
    });
}

/// Messages in the file at `path` that `mcap recover` keeps after a SIGKILL, and before it.
const MESSAGES_BEFORE_THE_SIGNAL: u64 = 200;

/// Takes blood_pressure samples until `n` of them were simulated after `since_s`.
fn samples_simulated_after(
    runtime: &tokio::runtime::Runtime,
    subscription: &ros2_client::Subscription<BloodPressure>,
    since_s: f64,
    n: usize,
) -> Vec<BloodPressure> {
    collect_until(
        runtime,
        subscription,
        &format!("{n} blood_pressure samples simulated after {since_s} s"),
        |got| got.iter().filter(|m| m.sim_time_s > since_s).count() >= n,
    )
}

#[test]
fn sigterm_gives_a_finished_file_without_recovery() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("term.mcap");
    let mut child = spawn_node(40, &["--record", path.to_str().unwrap()], None);
    wait_for_messages_in(&path, MESSAGES_BEFORE_THE_SIGNAL);
    signal(&child, "TERM");
    let status = wait_exit(&mut child, DATA_TIMEOUT);
    assert!(status.success(), "node exit status {status}");
    let bytes = std::fs::read(&path).unwrap();
    let summary = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("a SIGTERM-ed recording is finished");
    let stats = summary.stats.unwrap();
    assert!(
        stats.message_count >= MESSAGES_BEFORE_THE_SIGNAL,
        "{} messages in the finished file, {MESSAGES_BEFORE_THE_SIGNAL} readable before SIGTERM",
        stats.message_count
    );
    assert!(summary
        .metadata_indexes
        .iter()
        .any(|m| m.name == "sh_cardio.run"));
    let info = sh_cardio::record::info::info_file(&path).unwrap();
    assert!(info.scan.data_end_seen);
    assert_eq!(info.profile, "ros2");
    assert_eq!(info.messages, stats.message_count);
    python_readers_agree(&path, dir.path(), &[]);
}

/// The wall clock in ns since the Unix epoch (what the recorder logs messages at).
fn wall_now_ns() -> u64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
}

/// The values of `topic` in a decoded file, in file order.
fn recorded<T: serde::de::DeserializeOwned>(decoded: &[Decoded], topic: &str) -> Vec<T> {
    decoded
        .iter()
        .filter(|(t, _, _)| t == topic)
        .map(|(_, _, v)| serde_json::from_value(v.clone()).unwrap())
        .collect()
}

#[test]
fn sigkill_then_recover_gives_a_valid_prefix_of_what_the_node_published() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    // A subscriber sees what the node published, to hold the recording against.
    let mut peer = Peer::new(&runtime, 73, "killed_node_listener");
    let bp_sub = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let beats_sub = peer.subscribe::<Heartbeat>("/heartbeat", 1000);
    let mut child = spawn_node(73, &["--record", path.to_str().unwrap()], None);
    // Kill once the file holds what the subscriber received first: messages logged after
    // the 100th sample arrived (the recorder logs them in publication order, at the wall
    // time of publication).
    let received_bp = collect_n(&runtime, &bp_sub, 100, "100 blood_pressure samples");
    let received_by_ns = wall_now_ns();
    wait_for_file(
        &path,
        "messages logged after the 100th sample arrived",
        |info| {
            info.messages >= MESSAGES_BEFORE_THE_SIGNAL
                && info
                    .log_time_range_ns
                    .is_some_and(|(_, last)| last >= received_by_ns)
        },
    );
    signal(&child, "KILL");
    wait_exit(&mut child, DATA_TIMEOUT);
    let received_bp: Vec<BloodPressure> = received_bp
        .into_iter()
        .chain(std::iter::from_fn(|| {
            bp_sub.take().ok().flatten().map(|(m, _)| m)
        }))
        .collect();
    let received_beats: Vec<Heartbeat> =
        std::iter::from_fn(|| beats_sub.take().ok().flatten().map(|(m, _)| m)).collect();

    let bytes = std::fs::read(&path).unwrap();
    assert!(
        mcap::Summary::read(&bytes)
            .map(|s| s.is_none())
            .unwrap_or(true),
        "a killed recording has no summary"
    );
    let recovered = dir.path().join("recovered.mcap");
    let report = recover_file(&path, &recovered, BadCrcPolicy::Drop).unwrap();
    // The file only grew after it held that many messages.
    assert!(report.messages >= MESSAGES_BEFORE_THE_SIGNAL, "{report}");
    let bytes = std::fs::read(&recovered).unwrap();
    let stats = mcap::Summary::read(&bytes)
        .unwrap()
        .expect("recovered file is indexed")
        .stats
        .unwrap();
    assert_eq!(stats.message_count, report.messages);

    // A prefix of the node's output: beats from the first, one by one; samples in order; and
    // every sample and beat the subscriber received up to the recording's end is in it, equal,
    // in the order received.
    let (decoded, _) = decode_file(&recovered);
    let beats: Vec<Heartbeat> = recorded(&decoded, "/heartbeat");
    assert!(
        beats
            .iter()
            .enumerate()
            .all(|(i, b)| b.beat_index == i as u64),
        "the recovered beats are not 0, 1, 2, …: {:?}",
        beats.iter().map(|b| b.beat_index).collect::<Vec<_>>()
    );
    let pressures: Vec<BloodPressure> = recorded(&decoded, "/blood_pressure");
    assert!(!pressures.is_empty(), "no blood_pressure recovered");
    assert!(
        pressures
            .windows(2)
            .all(|w| w[1].sim_time_s > w[0].sim_time_s),
        "recovered blood_pressure out of order"
    );
    let end_s = pressures.last().unwrap().sim_time_s;
    let received_in_file: Vec<&BloodPressure> = received_bp
        .iter()
        .filter(|m| m.sim_time_s <= end_s)
        .collect();
    assert!(
        received_in_file.len() >= 100,
        "only {} of the samples received before the file's end are in it",
        received_in_file.len()
    );
    let mut at = 0;
    for m in &received_in_file {
        let found = pressures[at..]
            .iter()
            .position(|p| p == *m)
            .unwrap_or_else(|| {
                panic!(
                    "received sample at {} s (recording ends at {end_s} s) is missing from the \
                     recovered file",
                    m.sim_time_s
                )
            });
        at += found + 1;
    }
    for beat in received_beats
        .iter()
        .filter(|b| (b.beat_index as usize) < beats.len())
    {
        assert_eq!(
            &beats[beat.beat_index as usize], beat,
            "received ≠ recovered"
        );
    }
    python_readers_agree(&recovered, dir.path(), &[]);
}

#[test]
fn a_disk_that_fills_up_stops_the_recorder_with_an_error_while_the_node_keeps_publishing() {
    // The file size limit (ulimit -f, SIGXFSZ ignored) makes writes fail with EFBIG once the
    // file reaches 256 blocks — a full disk for this process, without root.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("full.mcap");
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let mut peer = Peer::new(&runtime, 74, "full_disk_listener");
    let status_sub = peer.subscribe::<SimulationStatus>("/status", 10);
    let bp_sub = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let mut child = spawn_node(
        74,
        &[
            "--record",
            path.to_str().unwrap(),
            "--set",
            "node.publish_rate_hz=1000",
        ],
        Some("trap '' XFSZ; ulimit -f 256"),
    );
    let failed = wait_for(
        &runtime,
        &status_sub,
        DATA_TIMEOUT,
        "status reporting the recorder error",
        |s| !s.recording_error.is_empty(),
    );
    assert!(!failed.recording, "{failed:?}");
    assert!(
        failed.recording_error.contains("full.mcap"),
        "{}",
        failed.recording_error
    );
    // Still publishing after the recorder stopped.
    samples_simulated_after(&runtime, &bp_sub, failed.sim_time_s, 200);
    assert!(
        child.try_wait().unwrap().is_none(),
        "the node must keep running"
    );
    signal(&child, "TERM");
    let status = wait_exit(&mut child, DATA_TIMEOUT);
    assert!(status.success(), "exit {status}");
    // What was flushed before the failure is recoverable.
    let report =
        recover_file(&path, &dir.path().join("salvaged.mcap"), BadCrcPolicy::Drop).unwrap();
    assert!(report.messages > 0, "{report}");
}
