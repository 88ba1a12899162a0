//! How closely the real-time node keeps to the wall clock on this machine, over loopback DDS:
//! the figures the tests used to assert and no longer do, because a loaded machine changes
//! them without anything being wrong. The tests (tests/node_topics.rs, node_parameters.rs,
//! node_stamps.rs, record_node.rs) check what holds however slowly the machine runs the node
//! (counts, order, accounting, causal bounds); this prints how fast it was:
//!
//! 1. real time, default rates, for `NODE_TIMING_SECONDS` (default 10): blood_pressure and
//!    neural_activity received per wall second against the configured 100 Hz, the real-time
//!    factor the status reports, the drift of the stamps behind the wall clock at the last
//!    tick, late ticks and refused publications, and the arrival − stamp offset at a subscriber;
//! 2. twenty commands (ten resets, five `time_scale` sets, five preset changes) spread over
//!    the tick grid: the median arrival − stamp offset before and after (it grew by about
//!    100 ms when each command lost a tick), and where each restart put its run's t = 0
//!    against the moment its request was sent;
//! 3. `publish_rate_hz` 200 and `time_scale` 5 set live: the rate and factor achieved;
//! 4. `sh_cardio node --record` killed with SIGKILL after `NODE_TIMING_SECONDS`: what
//!    `mcap recover` keeps, and how much wall time before the kill the last kept message was
//!    logged (the flush interval, 0.5 s, plus scheduling).
//!
//! Like the tests, this binary leaves the machine's network before `main` (tests/sandbox), so
//! every DDS participant it starts (its own and the node processes') sees loopback only.
//! Domains 41-43.
//!
//! Run: `cargo bench --bench node_timing` (release build; prints, asserts nothing).

#[path = "../tests/node_support/process.rs"]
mod process;
#[path = "../tests/sandbox/mod.rs"]
mod sandbox;
#[path = "../tests/node_support/support.rs"]
mod support;

use std::time::{Duration, Instant};

use ros2_client::rcl_interfaces::{SetParametersRequest, SetParametersResponse};
use ros2_client::{Name, Parameter, ParameterValue, ServiceMapping, ServiceTypeName, Subscription};
use sh_cardio::interfaces::{BloodPressure, NeuralActivity, Reset, ResetRequest, SimulationStatus};
use support::{
    call, first_message, run_origin_ns, setup, stamp_ns, wall_now_ns, Peer, TestNode, DEEP,
};

fn main() {
    // The libraries' shutdown noise (participants dropped in turn) is not a figure.
    if std::env::var_os("RUST_LOG").is_none() {
        let _ = env_logger::builder()
            .filter_level(log::LevelFilter::Off)
            .try_init();
    }
    let seconds: f64 = std::env::var("NODE_TIMING_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10.0);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "node timing over loopback DDS: {} cores, load {}",
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        load.split_whitespace()
            .take(3)
            .collect::<Vec<_>>()
            .join(" ")
    );
    real_time(41, seconds);
    commands_and_live_changes(42);
    sigkill_loss(43, seconds);
}

/// Every message arriving on `subscription` during `window`, with its arrival on the wall
/// clock, ns.
fn receive_for<T: 'static + serde::de::DeserializeOwned>(
    runtime: &tokio::runtime::Runtime,
    subscription: &Subscription<T>,
    window: Duration,
) -> Vec<(T, i64)> {
    support::collect_for(runtime, subscription, window)
        .into_iter()
        .map(|(m, at)| (m, wall_now_ns() - at.elapsed().as_nanos() as i64))
        .collect()
}

/// The `q` quantile of `values` (sorted in place), nearest rank.
fn quantile(values: &mut [f64], q: f64) -> f64 {
    if values.is_empty() {
        return f64::NAN;
    }
    values.sort_by(f64::total_cmp);
    values[((values.len() - 1) as f64 * q).round() as usize]
}

/// Arrival − stamp of blood_pressure samples, ms.
fn offsets_ms(samples: &[(BloodPressure, i64)]) -> Vec<f64> {
    samples
        .iter()
        .map(|(m, at)| (at - stamp_ns(&m.header.stamp)) as f64 * 1e-6)
        .collect()
}

/// Case 1: the node at real time with a subscriber on both sensor topics and status.
fn real_time(domain: u16, seconds: f64) {
    let node = TestNode::start(setup(domain));
    let mut peer = Peer::new(&node.runtime, domain, "timing_real_time");
    let bp = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let na = peer.subscribe::<NeuralActivity>("/neural_activity", DEEP);
    let status = peer.subscribe::<SimulationStatus>("/status", 100);
    first_message(&node.runtime, &bp, "blood_pressure");
    first_message(&node.runtime, &na, "neural_activity");
    support::collect_for(&node.runtime, &bp, Duration::ZERO);
    support::collect_for(&node.runtime, &na, Duration::ZERO);
    support::collect_for(&node.runtime, &status, Duration::ZERO);
    let window = Duration::from_secs_f64(seconds);
    let started = Instant::now();
    let pressures = receive_for(&node.runtime, &bp, window);
    let listened_s = started.elapsed().as_secs_f64();
    let activities = support::collect_for(&node.runtime, &na, Duration::ZERO).len();
    let statuses = support::collect_for(&node.runtime, &status, Duration::ZERO);
    let mut factors: Vec<f64> = statuses.iter().map(|(s, _)| s.real_time_factor).collect();
    let mut lags_ms: Vec<f64> = statuses.iter().map(|(s, _)| s.stamp_lag_s * 1e3).collect();
    let report = node.stop();
    let rate = pressures.len() as f64 / listened_s;
    let mut offsets = offsets_ms(&pressures);
    println!("== real time, 100 Hz, {listened_s:.1} s (domain {domain})");
    println!(
        "   blood_pressure received {} = {rate:.2} Hz ({:+.2} % of 100 Hz); neural_activity {} \
         (taken after the window, all queued)",
        pressures.len(),
        rate - 100.0,
        activities
    );
    println!(
        "   real-time factor in status min/median/max {:.4}/{:.4}/{:.4} over {} statuses; \
         report simulated/wall {:.4}",
        quantile(&mut factors, 0.0),
        quantile(&mut factors, 0.5),
        quantile(&mut factors, 1.0),
        factors.len(),
        report.sim_s / report.wall_s
    );
    println!(
        "   drift at the last tick {:.3} ms, max lag after a tick {:.3} ms, status stamp_lag_s \
         median {:.3} ms; late ticks {}, refused publications {}",
        report.drift_at_last_tick_s * 1e3,
        report.max_lag_s * 1e3,
        quantile(&mut lags_ms, 0.5),
        report.late_ticks,
        report.dropped_publications
    );
    println!(
        "   arrival − stamp at the subscriber p50/p99/max {:.3}/{:.3}/{:.3} ms; publish \
         lateness p50/p99/max {}/{}/{} µs",
        quantile(&mut offsets, 0.5),
        quantile(&mut offsets, 0.99),
        quantile(&mut offsets, 1.0),
        report.publish_lateness.p50_us,
        report.publish_lateness.p99_us,
        report.publish_lateness.max_us
    );
}

/// Case 2 and 3: twenty commands, then a live rate and time-scale change.
fn commands_and_live_changes(domain: u16) {
    let node = TestNode::start(setup(domain));
    let mut peer = Peer::new(&node.runtime, domain, "timing_commands");
    let bp = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let status = peer.subscribe::<SimulationStatus>("/status", 100);
    let reset = peer.client::<Reset>("/reset", ServiceMapping::Enhanced);
    let qos = sh_cardio::ros::qos::service();
    let set_parameters = peer
        .node
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/sh_cardio", "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos,
        )
        .expect("set_parameters client");
    first_message(&node.runtime, &bp, "blood_pressure");
    let set = |name: &str, value: ParameterValue| {
        call(
            &node.runtime,
            &peer,
            &set_parameters,
            SetParametersRequest {
                parameter: vec![Parameter {
                    name: name.into(),
                    value,
                }
                .into()],
            },
        );
    };
    let median_offset = || {
        support::collect_for(&node.runtime, &bp, Duration::ZERO);
        quantile(
            &mut offsets_ms(&receive_for(&node.runtime, &bp, Duration::from_secs(2))),
            0.5,
        )
    };
    let before_ms = median_offset();
    let mut run = support::collect_for(&node.runtime, &bp, Duration::from_millis(100))
        .last()
        .map_or(0, |(m, _)| run_origin_ns(&m.header.stamp, m.sim_time_s));
    let mut starts_ms = Vec::new();
    for k in 0..20 {
        let sent_ns = wall_now_ns();
        match k {
            0..10 => {
                call(&node.runtime, &peer, &reset, ResetRequest::default());
            }
            10..15 => set("time_scale", ParameterValue::Double(1.0)),
            _ => set(
                "preset",
                // A preset other than the one in force (15: figure-fit, 16: printed, …): a restart.
                ParameterValue::String(if k % 2 == 1 { "figure-fit" } else { "printed" }.into()),
            ),
        }
        if !(10..15).contains(&k) {
            run = run_after(&node, &bp, run);
            starts_ms.push((run - sent_ns) as f64 * 1e-6);
        }
        std::thread::sleep(Duration::from_millis(53));
    }
    let after_ms = median_offset();
    println!("== twenty commands spread over the tick grid (domain {domain})");
    println!(
        "   median arrival − stamp {before_ms:.3} ms before, {after_ms:.3} ms after (growth \
         {:.3} ms)",
        after_ms - before_ms
    );
    println!(
        "   restart's t = 0 − request sent, min/median/max {:.3}/{:.3}/{:.3} ms over {} restarts",
        quantile(&mut starts_ms, 0.0),
        quantile(&mut starts_ms, 0.5),
        quantile(&mut starts_ms, 1.0),
        starts_ms.len()
    );

    set("publish_rate_hz", ParameterValue::Double(200.0));
    set("time_scale", ParameterValue::Double(5.0));
    support::wait_for(
        &node.runtime,
        &status,
        support::DATA_TIMEOUT,
        "time_scale 5",
        |s| s.time_scale == 5.0,
    );
    support::collect_for(&node.runtime, &bp, Duration::from_millis(200));
    let window = Duration::from_secs(2);
    let samples = support::collect_for(&node.runtime, &bp, window).len();
    support::collect_for(&node.runtime, &status, Duration::ZERO);
    let later = support::wait_for(
        &node.runtime,
        &status,
        support::DATA_TIMEOUT,
        "a status",
        |_| true,
    );
    node.stop();
    println!(
        "   after publish_rate_hz 200, time_scale 5: blood_pressure {:.1} Hz, real-time factor \
         {:.3}",
        samples as f64 / window.as_secs_f64(),
        later.real_time_factor
    );
}

/// The run origin (ROS time of t = 0) of the first blood_pressure sample of a run other than
/// `previous`.
fn run_after(node: &TestNode, bp: &Subscription<BloodPressure>, previous: i64) -> i64 {
    let sample = support::wait_for(
        &node.runtime,
        bp,
        support::DATA_TIMEOUT,
        "a sample of the new run",
        |m| run_origin_ns(&m.header.stamp, m.sim_time_s) != previous,
    );
    run_origin_ns(&sample.header.stamp, sample.sim_time_s)
}

/// Case 4: a recording node killed with SIGKILL.
fn sigkill_loss(domain: u16, seconds: f64) {
    let dir = tempfile::tempdir().expect("a temporary directory");
    let path = dir.path().join("killed.mcap");
    let mut node = process::spawn_node(domain, &["--record", path.to_str().unwrap()]);
    let deadline = Instant::now() + support::DATA_TIMEOUT;
    while sh_cardio::record::info::info_file(&path).map_or(0, |i| i.messages) == 0
        && Instant::now() < deadline
    {
        std::thread::sleep(Duration::from_millis(20));
    }
    std::thread::sleep(Duration::from_secs_f64(seconds));
    let killed_ns = wall_now_ns();
    process::signal(&node, "KILL");
    let _ = process::wait_with_timeout(&mut node, Duration::from_secs(60), "the killed node");
    let recovered = dir.path().join("recovered.mcap");
    println!(
        "== SIGKILL while recording, {seconds:.1} s after the first messages (domain {domain})"
    );
    match sh_cardio::record::recover::recover_file(
        &path,
        &recovered,
        sh_cardio::record::scan::BadCrcPolicy::Drop,
    ) {
        Ok(report) => {
            let last_ns = sh_cardio::record::info::info_file(&recovered)
                .ok()
                .and_then(|i| i.log_time_range_ns)
                .map_or(0, |(_, last)| last as i64);
            println!(
                "   recovered {} messages; the last one logged {:.3} s before the kill",
                report.messages,
                (killed_ns - last_ns) as f64 * 1e-9
            );
        }
        Err(e) => println!("   recovery failed: {e}"),
    }
}
