//! The live `ecg` topic over real DDS, checked against the batch synthesiser: a Cyclone DDS
//! subscriber (its Python binding, by hand, as rmw_cyclonedds) and an rclpy subscriber on
//! Fast DDS (ROS 2 from PyPI, `sh_cardio_msgs` built by colcon) each take every block over
//! 60 s of simulated time at `time_scale` 10; every sample arrives once, in order, with no
//! gap, and equals, bit for bit, the sample `sh_cardio simulate --ecg` writes for the same
//! seed and settings. Then a recording's `ecg` channel exported to CSV and replayed to a
//! Cyclone subscriber gives the same samples again; a ward's patients each record their own
//! `ecg`; and the ECG parameters refuse bad values with name, value and range, leaving the
//! stream as it was.
//!
//! Every process runs in the test binary's private network namespace (`tests/sandbox`), each
//! test on its own domain (33-38). Waits are for a condition with a generous deadline; the
//! assertions are on counts, order and exact values, never on wall time.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use process::{
    drain, peer_on_domain, python, run_sh_cardio_ok, signal, spawn_node, spawn_sh_cardio,
    stderr_of, wait_with_timeout, VARYING_SOURCE,
};
use serde_json::Value;

/// Simulated time the subscribers must receive without a gap, s.
const SIM_SECONDS: f64 = 60.0;
/// The node's time scale for the live tests.
const TIME_SCALE: &str = "10";
/// Longest a subscriber waits for its 60 s (6 s of wall time at `TIME_SCALE`, plus discovery
/// and environment start-up on a loaded machine).
const DEADLINE_S: &str = "150";
/// The node stops by itself after this long, whatever happens to the test.
const NODE_DURATION_S: &str = "300";
/// The ECG settings of the node, as ROS parameters: noise of every kind, so that the noise
/// sequence is compared too.
const NODE_ECG: [&str; 7] = [
    "--ros-args",
    "-p",
    "ecg_noise_mv:=0.05",
    "-p",
    "ecg_wander_mv:=0.02",
    "-p",
    "ecg_mains_mv:=0.01",
];
/// The same settings as `simulate` flags.
const BATCH_ECG: [&str; 6] = [
    "--ecg-noise-mv",
    "0.05",
    "--ecg-wander-mv",
    "0.02",
    "--ecg-mains-mv",
    "0.01",
];
/// The default sample rate, Hz.
const RATE_HZ: f64 = 500.0;

/// One sample of `simulate --ecg`'s CSV, by index.
#[derive(Debug, Clone, Copy, PartialEq)]
struct BatchSample {
    t_s: f64,
    ecg_mv: f64,
    r_peak_beat: Option<u64>,
}

/// `sh_cardio simulate` of the node's model and ECG settings, from t = 0 (no transient), for
/// `duration_s`: its ECG, sample `i` at position `i`.
fn batch_ecg(duration_s: f64) -> Vec<BatchSample> {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("ecg.csv");
    let mut args: Vec<String> = [
        "simulate",
        "--beats",
        dir.path().join("beats.csv").to_str().unwrap(),
        "--ecg",
        csv.to_str().unwrap(),
        "--transient-s",
        "0",
        "--duration-s",
        &duration_s.ceil().to_string(),
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    args.extend(VARYING_SOURCE.iter().map(|s| s.to_string()));
    args.extend(BATCH_ECG.iter().map(|s| s.to_string()));
    run_sh_cardio_ok(&args, "simulate failed");
    read_ecg_csv(&csv, "t_s,ecg_mv,r_peak_beat", 0)
}

/// The rows of an ECG CSV whose header is `header`, the sample columns starting at `skip`.
fn read_ecg_csv(path: &Path, header: &str, skip: usize) -> Vec<BatchSample> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header), "{}", path.display());
    lines
        .map(|line| {
            let cells: Vec<&str> = line.split(',').skip(skip).collect();
            BatchSample {
                t_s: cells[0].parse().unwrap(),
                ecg_mv: cells[1].parse().unwrap(),
                r_peak_beat: (!cells[2].is_empty()).then(|| cells[2].parse().unwrap()),
            }
        })
        .collect()
}

/// The blocks a subscriber received, in arrival order, as the peers print them.
struct Received {
    blocks: Vec<Value>,
}

impl Received {
    fn of(result: &Value) -> Received {
        Received {
            blocks: result["blocks"].as_array().expect("blocks").clone(),
        }
    }

    fn index(block: &Value) -> u64 {
        block["first_sample_index"].as_u64().unwrap()
    }

    fn samples(block: &Value) -> Vec<f64> {
        block["samples_mv"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect()
    }

    /// Every sample as (index, value, R-peak beat), in arrival order.
    fn flattened(&self) -> Vec<(u64, f64, Option<u64>)> {
        let mut out = Vec::new();
        for block in &self.blocks {
            let first = Self::index(block);
            let peaks: BTreeMap<u64, u64> = block["r_peak_offsets"]
                .as_array()
                .unwrap()
                .iter()
                .zip(block["r_peak_beat_indices"].as_array().unwrap())
                .map(|(o, b)| (o.as_u64().unwrap(), b.as_u64().unwrap()))
                .collect();
            for (k, mv) in Self::samples(block).into_iter().enumerate() {
                out.push((first + k as u64, mv, peaks.get(&(k as u64)).copied()));
            }
        }
        out
    }
}

/// Every received sample once, in order, without a gap, over at least [`SIM_SECONDS`], each
/// the batch run's bit for bit (R peaks included); every block's header consistent with its
/// samples. Returns the number of samples checked.
fn assert_is_the_batch_stream(received: &Received, what: &str) -> usize {
    let samples = received.flattened();
    assert!(!samples.is_empty(), "{what}: no ecg sample");
    for pair in samples.windows(2) {
        assert_eq!(
            pair[1].0,
            pair[0].0 + 1,
            "{what}: sample {} followed by {} (a gap or a repeat)",
            pair[0].0,
            pair[1].0
        );
    }
    let (first, last) = (samples[0].0, samples.last().unwrap().0);
    let span_s = (last + 1 - first) as f64 / RATE_HZ;
    assert!(
        span_s >= SIM_SECONDS,
        "{what}: {span_s} s of ECG received, {SIM_SECONDS} s expected"
    );
    let batch = batch_ecg(last as f64 / RATE_HZ + 2.0);
    assert!(batch.len() as u64 > last, "the batch run is long enough");
    for &(index, mv, peak) in &samples {
        let b = batch[index as usize];
        assert_eq!(
            mv.to_bits(),
            b.ecg_mv.to_bits(),
            "{what}: sample {index} is {mv} mV live, {} mV in the batch run",
            b.ecg_mv
        );
        assert_eq!(peak, b.r_peak_beat, "{what}: R peak of sample {index}");
    }
    let peaks = samples.iter().filter(|s| s.2.is_some()).count();
    assert!(
        peaks as f64 > SIM_SECONDS / 2.0,
        "{what}: {peaks} R peaks in {span_s} s"
    );
    for block in &received.blocks {
        let index = Received::index(block);
        assert_eq!(block["sample_rate_hz"].as_f64(), Some(RATE_HZ));
        assert_eq!(block["latency_s"].as_f64(), Some(0.5));
        assert_eq!(block["lead"], "ECG");
        assert_eq!(block["unit"], "mV");
        assert_eq!(
            block["sim_time_s"].as_f64().unwrap().to_bits(),
            batch[index as usize].t_s.to_bits(),
            "{what}: block at sample {index}"
        );
    }
    // Stamps are the true sample times on ROS time: one mapping, t = 0 at the same instant
    // for every block (a stamp is rounded to the nanosecond).
    let origins: Vec<i64> = received
        .blocks
        .iter()
        .map(|b| {
            b["stamp_ns"].as_i64().unwrap()
                - (b["sim_time_s"].as_f64().unwrap() * 1e9).round() as i64
        })
        .collect();
    assert!(
        origins.iter().all(|o| (o - origins[0]).abs() <= 1),
        "{what}: stamps off the simulated-time mapping"
    );
    samples.len()
}

/// Waits for `peer` (at most a few minutes), then returns its JSON; fails with its stderr.
fn peer_result(mut peer: Child, what: &str) -> (Value, String) {
    let pipes = drain(&mut peer);
    let status = wait_with_timeout(&mut peer, Duration::from_secs(280), what);
    let stdout = pipes.stdout.join().unwrap();
    let stderr = pipes.stderr.join().unwrap();
    assert!(status.success(), "{what} failed: {stderr}");
    let value = serde_json::from_str(stdout.trim())
        .unwrap_or_else(|e| panic!("{what} printed no JSON ({e}): {stdout}\n{stderr}"));
    (value, stderr)
}

/// `sh_cardio node` on `domain` at [`TIME_SCALE`] with the shared model and ECG settings,
/// stopping by itself after `duration_s` wall seconds.
fn start_node(domain: u16, duration_s: &str, extra: &[&str]) -> Child {
    let mut args = vec!["--duration-s", duration_s, "--time-scale", TIME_SCALE];
    args.extend_from_slice(extra);
    args.extend_from_slice(&VARYING_SOURCE);
    args.extend_from_slice(&NODE_ECG);
    spawn_node(domain, &args)
}

fn stop(mut child: Child, what: &str) -> String {
    signal(&child, "TERM");
    let status = wait_with_timeout(&mut child, Duration::from_secs(20), what);
    let err = stderr_of(&mut child);
    assert!(status.success(), "{what} exit {status}: {err}");
    err
}

/// The Cyclone DDS ECG subscriber on `domain`, topic `topic`.
fn cyclone_peer(domain: u16, topic: &str) -> Child {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/ecg_cyclone_peer.py"
    );
    peer_on_domain(Command::new(python()).arg(script), domain)
        .args([
            &domain.to_string(),
            &SIM_SECONDS.to_string(),
            DEADLINE_S,
            topic,
        ])
        .spawn()
        .expect("start the Cyclone ECG peer")
}

#[test]
fn a_cyclone_dds_subscriber_gets_every_sample_of_the_batch_ecg_over_a_minute_at_time_scale_ten() {
    let domain = 33;
    let node = start_node(domain, NODE_DURATION_S, &[]);
    let (result, _) = peer_result(cyclone_peer(domain, "ecg"), "the Cyclone ECG peer");
    let node_err = stop(node, "the node");
    let checked = assert_is_the_batch_stream(&Received::of(&result), "Cyclone");
    eprintln!(
        "Cyclone: {checked} samples in {} blocks, all equal to the batch run's",
        result["blocks"].as_array().unwrap().len()
    );
    assert!(node_err.contains("shutting down"), "{node_err}");
}

#[test]
fn an_rclpy_subscriber_gets_every_sample_of_the_batch_ecg_over_a_minute_at_time_scale_ten() {
    let domain = 34;
    let _net = sandbox::confine();
    let ros = sandbox::ros2_env();
    let node = start_node(domain, NODE_DURATION_S, &[]);
    let peer = ros
        .python()
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/rclpy_peer.py"
        ))
        .args([
            "ecg",
            "--sim-seconds",
            &SIM_SECONDS.to_string(),
            "--deadline-s",
            DEADLINE_S,
        ])
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("start the rclpy peer");
    let (result, _) = peer_result(peer, "the rclpy peer");
    stop(node, "the node");
    assert_eq!(
        result["rmw"], "rmw_fastrtps_cpp",
        "the peer runs on Fast DDS"
    );
    let checked = assert_is_the_batch_stream(&Received::of(&result), "rclpy");
    eprintln!("rclpy: {checked} samples, all equal to the batch run's");
}

#[test]
fn a_recorded_ecg_exports_and_replays_as_the_batch_ecg() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("run.mcap");
    // 8 wall s at time_scale 10: about 80 s of simulated time, recorded from t = 0.
    let mut node = start_node(35, "8", &["--record", mcap.to_str().unwrap()]);
    let status = wait_with_timeout(&mut node, Duration::from_secs(60), "the recording node");
    assert!(status.success(), "{}", stderr_of(&mut node));

    let csv_dir = export_csv(&mcap, &dir.path().join("csv"));
    let exported = read_ecg_csv(
        &csv_dir.join("ecg.csv"),
        "log_time_ns,publish_time_ns,sample_index,stamp_ns,t_s,ecg_mv,r_peak_beat",
        4,
    );
    assert!(
        exported.len() as f64 >= SIM_SECONDS * RATE_HZ,
        "{} samples recorded",
        exported.len()
    );
    let batch = batch_ecg(exported.len() as f64 / RATE_HZ + 2.0);
    // Recorded from the start: sample i is row i, every value the batch run's, bit for bit.
    for (index, (got, want)) in exported.iter().zip(&batch).enumerate() {
        assert_eq!(
            (got.t_s.to_bits(), got.ecg_mv.to_bits(), got.r_peak_beat),
            (want.t_s.to_bits(), want.ecg_mv.to_bits(), want.r_peak_beat),
            "exported sample {index}: {got:?}, batch {want:?}"
        );
    }

    // Replayed: a Cyclone subscriber gets the recorded blocks (every one after it matched).
    let domain = 36;
    let peer = cyclone_peer(domain, "ecg");
    let replay = spawn_sh_cardio(
        domain,
        "replay",
        &[
            mcap.to_str().unwrap(),
            "--topics",
            "ecg",
            "--wait-for-subscribers",
            "60",
        ],
    );
    let (result, _) = peer_result(peer, "the Cyclone ECG peer of the replay");
    let mut replay = replay;
    let status = wait_with_timeout(&mut replay, Duration::from_secs(120), "the replay");
    assert!(status.success(), "{}", stderr_of(&mut replay));
    let received = Received::of(&result).flattened();
    assert!(
        received.windows(2).all(|w| w[1].0 == w[0].0 + 1),
        "the replayed samples have a gap or a repeat"
    );
    assert!(
        received.len() as f64 >= SIM_SECONDS * RATE_HZ,
        "{} samples replayed",
        received.len()
    );
    for (index, mv, peak) in received {
        let want = exported[index as usize];
        assert_eq!(
            (mv.to_bits(), peak),
            (want.ecg_mv.to_bits(), want.r_peak_beat),
            "replayed sample {index}"
        );
    }
}

#[test]
fn every_patient_of_a_ward_records_its_own_ecg() {
    let dir = tempfile::tempdir().unwrap();
    let mcap = dir.path().join("ward.mcap");
    let mut ward = spawn_sh_cardio(
        37,
        "cohort",
        &[
            "--patients",
            "2",
            "--time-scale",
            "10",
            "--duration-s",
            "3",
            "--record",
            mcap.to_str().unwrap(),
            "--set",
            "node.ecg_noise_mv=0.05",
        ],
    );
    let status = wait_with_timeout(&mut ward, Duration::from_secs(60), "the ward");
    assert!(status.success(), "{}", stderr_of(&mut ward));
    let csv_dir = export_csv(&mcap, &dir.path().join("csv"));
    let header = "log_time_ns,publish_time_ns,sample_index,stamp_ns,t_s,ecg_mv,r_peak_beat";
    let patients: Vec<Vec<BatchSample>> = ["patient_000_ecg.csv", "patient_001_ecg.csv"]
        .iter()
        .map(|name| read_ecg_csv(&csv_dir.join(name), header, 4))
        .collect();
    for (i, samples) in patients.iter().enumerate() {
        // ≈ 30 s of simulated time: every sample from 0, in order
        assert!(samples.len() > 10_000, "patient {i}: {}", samples.len());
        for (index, s) in samples.iter().enumerate() {
            assert_eq!(s.t_s, index as f64 / RATE_HZ, "patient {i} sample {index}");
        }
        assert!(samples.iter().any(|s| s.r_peak_beat.is_some()));
    }
    // Their own seeds: the noise differs.
    let n = patients[0].len().min(patients[1].len());
    assert!((0..n).any(|k| patients[0][k].ecg_mv != patients[1][k].ecg_mv));
}

#[test]
fn ecg_parameters_refuse_bad_values_by_name_value_and_range_and_apply_good_ones() {
    use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
    use ros2_client::{Name, Parameter, ParameterValue, ServiceMapping, ServiceTypeName};
    use sh_cardio::interfaces::Ecg;
    use support::{call, first_message, setup, wait_for, Peer, TestNode};

    let domain = 38;
    let node = TestNode::start(setup(domain));
    let mut peer = Peer::new(&node.runtime, domain, "ecg_param_client");
    let ecg = peer.subscribe::<Ecg>("/ecg", 1000);
    let qos = sh_cardio::ros::qos::service();
    let set_client = peer
        .node
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/sh_cardio", "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos,
        )
        .expect("set_parameters client");
    let set = |name: &str, value: ParameterValue| {
        let request = SetParametersRequest {
            parameter: vec![Parameter {
                name: name.into(),
                value,
            }
            .into()],
        };
        let response = call(&node.runtime, &peer, &set_client, request);
        let result = response.results.into_iter().next().expect("one result");
        (result.successful, result.reason)
    };
    let first = first_message(&node.runtime, &ecg, "the first ecg block");
    assert_eq!(first.sample_rate_hz, 500.0);

    for (name, value, reason) in [
        (
            "ecg_rate_hz",
            ParameterValue::Double(100.0),
            "ecg_rate_hz = 100 is out of range: allowed 125 ..= 1000",
        ),
        (
            "ecg_rate_hz",
            ParameterValue::Double(1500.0),
            "ecg_rate_hz = 1500 is out of range: allowed 125 ..= 1000",
        ),
        (
            "ecg_noise_mv",
            ParameterValue::Double(-0.1),
            "ecg_noise_mv = -0.1 is out of range: allowed 0 ..= 5",
        ),
        (
            "ecg_noise_mv",
            ParameterValue::Double(f64::NAN),
            "ecg_noise_mv = NaN is not a finite number",
        ),
        (
            "ecg_mains_hz",
            ParameterValue::Double(55.0),
            "ecg_mains_hz = 55 is not one of [50.0, 60.0]",
        ),
        (
            "ecg_enabled",
            ParameterValue::Integer(1),
            // ros2-client keeps a parameter's type and refuses another before asking the node
            "Cannot change type of parameter 'ecg_enabled' from Bool to Integer",
        ),
    ] {
        let (ok, why) = set(name, value.clone());
        assert!(!ok, "{name} = {value:?} must be refused");
        assert!(why.contains(reason), "{name}: `{why}` lacks `{reason}`");
    }
    // The stream went on unchanged: 500 Hz, contiguous from the first block on.
    let mut next = first.first_sample_index + first.samples_mv.len() as u64;
    loop {
        let block = first_message(&node.runtime, &ecg, "ecg blocks after the refusals");
        assert_eq!(block.sample_rate_hz, 500.0, "a refused rate took effect");
        assert_eq!(block.first_sample_index, next, "a gap in the stream");
        next += block.samples_mv.len() as u64;
        if block.sim_time_s > first.sim_time_s + 2.0 {
            break;
        }
    }

    let (ok, why) = set("ecg_rate_hz", ParameterValue::Double(250.0));
    assert!(ok, "{why}");
    let at_250 = wait_for(
        &node.runtime,
        &ecg,
        support::MATCH_TIMEOUT,
        "a 250-Hz block",
        |b: &Ecg| b.sample_rate_hz == 250.0,
    );
    assert!(!at_250.samples_mv.is_empty());
    // Off, then on again: the stream resumes in step with the model, past the samples the
    // model made while it was off, and contiguous again from there.
    let (ok, why) = set("ecg_enabled", ParameterValue::Boolean(false));
    assert!(ok, "{why}");
    std::thread::sleep(Duration::from_secs(1));
    let (ok, why) = set("ecg_enabled", ParameterValue::Boolean(true));
    assert!(ok, "{why}");
    let mut expected = at_250.first_sample_index + at_250.samples_mv.len() as u64;
    let (skipped_from, block) = loop {
        let block = first_message(&node.runtime, &ecg, "ecg blocks after ecg_enabled := true");
        if block.first_sample_index > expected {
            break (expected, block);
        }
        assert_eq!(block.first_sample_index, expected, "a repeat");
        expected = block.first_sample_index + block.samples_mv.len() as u64;
    };
    assert_eq!(block.sample_rate_hz, 250.0);
    let after = first_message(&node.runtime, &ecg, "the next block");
    assert_eq!(
        after.first_sample_index,
        block.first_sample_index + block.samples_mv.len() as u64
    );
    eprintln!(
        "ecg off for 1 s: samples {skipped_from}..{} skipped",
        block.first_sample_index
    );
    node.stop();
}

/// `sh_cardio export MCAP --csv DIR`, which must succeed; returns `DIR`.
fn export_csv(mcap: &std::path::Path, dir: &std::path::Path) -> std::path::PathBuf {
    run_sh_cardio_ok(
        &[
            "export",
            mcap.to_str().unwrap(),
            "--csv",
            dir.to_str().unwrap(),
        ],
        "export",
    );
    dir.to_path_buf()
}
