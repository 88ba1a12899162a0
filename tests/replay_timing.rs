//! Replay over real DDS (loopback): a subscriber receives the recorded sequence — count, order,
//! values — with the recorded relative timing (at rate 1 and at rate 10), and `/clock` from the
//! recorded stamps. Each test has its own ROS_DOMAIN_ID (60-69).

mod record_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use record_support::{sample_stream, topic_specs, Published};
use ros2_client::{Name, NodeName, NodeOptions, Subscription};
use serde::de::DeserializeOwned;
use sh_cardio::interfaces::{from_cdr, BloodPressure, Clock, Heartbeat, RosInterface};
use sh_cardio::record::recorder::RecorderOptions;
use sh_cardio::record::{RecordConfig, Recorder};
use sh_cardio::replay::{load, play, ReplayOptions};
use sh_cardio::ros::network::loopback_context;

fn record(path: &Path, messages: &[Published]) {
    let recorder = Recorder::start(
        path,
        topic_specs(),
        BTreeMap::new(),
        RecorderOptions::from_config(&RecordConfig::default()).unwrap(),
    )
    .unwrap();
    let handle = recorder.handle();
    for m in messages {
        handle.record(
            handle.key(m.topic).unwrap(),
            m.log_time_ns,
            m.publish_time_ns,
            m.payload.clone(),
        );
    }
    recorder.stop().unwrap();
}

fn subscribe<T: RosInterface + DeserializeOwned>(
    node: &mut ros2_client::Node,
    topic: &str,
) -> Subscription<T> {
    let qos = ros2_client::QosProfile::subscription_default()
        .reliability(ros2_client::qos::Reliability::Reliable {
            when_full: ros2_client::qos::WhenFull::DEFAULT,
        })
        .history(ros2_client::qos::History::KeepLast { depth: 5000 });
    let topic = node
        .create_topic(
            &Name::parse(topic).unwrap(),
            T::TYPE.message_type_name(),
            &qos,
        )
        .unwrap();
    node.create_subscription::<T>(&topic, Some(qos)).unwrap()
}

/// Receives until `idle` passes without a message; returns (message, receive instant).
async fn collect<T: DeserializeOwned + 'static>(
    sub: Subscription<T>,
    idle: Duration,
    limit: Duration,
) -> Vec<(T, Instant)> {
    let mut out = Vec::new();
    let deadline = tokio::time::Instant::now() + limit;
    loop {
        let wait = if out.is_empty() {
            deadline
        } else {
            (tokio::time::Instant::now() + idle).min(deadline)
        };
        match tokio::time::timeout_at(wait, sub.async_take()).await {
            Ok(Ok((msg, _))) => out.push((msg, Instant::now())),
            Ok(Err(e)) => panic!("read error {e:?}"),
            Err(_) => break,
        }
    }
    out
}

struct Received {
    pressure: Vec<(BloodPressure, Instant)>,
    beats: Vec<(Heartbeat, Instant)>,
    clock: Vec<(Clock, Instant)>,
}

fn replay_and_receive(
    domain: u16,
    path: &Path,
    rate: f64,
    topics: &[String],
) -> (Received, sh_cardio::replay::PlayReport) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    runtime.block_on(async {
        let peer = loopback_context(domain).unwrap();
        let mut node = peer
            .new_node(
                NodeName::new("/", "replay_listener").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        let pressure = subscribe::<BloodPressure>(&mut node, "/blood_pressure");
        let beats = subscribe::<Heartbeat>(&mut node, "/heartbeat");
        let clock = subscribe::<Clock>(&mut node, "/clock");
        let spinner = node.spinner().unwrap();
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });

        let recording = load(path, topics).unwrap();
        let player = loopback_context(domain).unwrap();
        let options = ReplayOptions {
            rate,
            wait_for_subscribers: Some(Duration::from_secs(15)),
            delay: Duration::from_millis(700),
            ..ReplayOptions::default()
        };
        let limit = Duration::from_secs(40);
        let (report, pressure, beats, clock) = tokio::join!(
            async {
                play(&player, &recording, &options, std::future::pending::<()>())
                    .await
                    .unwrap()
            },
            collect(pressure, Duration::from_secs(2), limit),
            collect(beats, Duration::from_secs(3), limit),
            collect(clock, Duration::from_secs(2), limit),
        );
        (
            Received {
                pressure,
                beats,
                clock,
            },
            report,
        )
    })
}

fn expected<T: DeserializeOwned>(messages: &[Published], topic: &str) -> Vec<(T, u64)> {
    messages
        .iter()
        .filter(|m| m.topic == topic)
        .map(|m| (from_cdr::<T>(&m.payload).unwrap(), m.log_time_ns))
        .collect()
}

/// Signed arrival offsets [ms]: (arrival − first arrival) − (recorded offset / rate).
fn arrival_offsets_ms<T>(received: &[(T, Instant)], log_times: &[u64], rate: f64) -> Vec<f64> {
    let r0 = received[0].1;
    let l0 = log_times[0];
    received
        .iter()
        .zip(log_times)
        .map(|((_, r), l)| {
            let got = r.duration_since(r0).as_secs_f64();
            let want = (l - l0) as f64 * 1e-9 / rate;
            (got - want) * 1e3
        })
        .collect()
}

/// Timing errors [ms], sorted: each arrival offset's distance from the median offset, so one
/// late first message (a reliable handshake) does not shift every other error.
fn timing_errors_ms(offsets: &[f64]) -> Vec<f64> {
    let mut sorted = offsets.to_vec();
    sorted.sort_by(f64::total_cmp);
    let centre = percentile(&sorted, 0.5);
    let mut errors: Vec<f64> = offsets.iter().map(|o| (o - centre).abs()).collect();
    errors.sort_by(f64::total_cmp);
    errors
}

fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}

/// The timing tests run one at a time: two replays at once on 2 shared cores measure each
/// other, not the player.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    SERIAL.lock().unwrap_or_else(|e| e.into_inner())
}

/// Timing tolerances: the median is what the player achieves; p95 and the end-of-run error
/// leave room for a loaded CI machine's scheduler (the load average here reaches 4-5 on
/// 2 cores while the other jobs build), which delays sender and receiver alike.
const MEDIAN_MS: f64 = 2.0;
const P95_MS: f64 = 15.0;
const LAST_MS: f64 = 15.0;

fn check(messages: &[Published], received: &Received, rate: f64) {
    let (median_ms, p95_ms) = (MEDIAN_MS, P95_MS);
    let want_bp: Vec<(BloodPressure, u64)> = expected(messages, "/blood_pressure");
    let want_hb: Vec<(Heartbeat, u64)> = expected(messages, "/heartbeat");
    assert_eq!(
        received.pressure.len(),
        want_bp.len(),
        "blood_pressure count"
    );
    assert_eq!(received.beats.len(), want_hb.len(), "heartbeat count");
    for (i, ((got, _), (want, _))) in received.pressure.iter().zip(&want_bp).enumerate() {
        assert_eq!(got, want, "blood_pressure message {i}");
    }
    for (i, ((got, _), (want, _))) in received.beats.iter().zip(&want_hb).enumerate() {
        assert_eq!(got, want, "heartbeat message {i}");
    }
    let logs: Vec<u64> = want_bp.iter().map(|(_, l)| *l).collect();
    let offsets = arrival_offsets_ms(&received.pressure, &logs, rate);
    let errors = timing_errors_ms(&offsets);
    let (median, p95, max) = (
        percentile(&errors, 0.5),
        percentile(&errors, 0.95),
        errors[errors.len() - 1],
    );
    eprintln!("rate {rate}: timing error median {median:.3} ms, p95 {p95:.3} ms, max {max:.3} ms");
    assert!(
        median <= median_ms,
        "median timing error {median:.3} ms > {median_ms} ms"
    );
    assert!(p95 <= p95_ms, "p95 timing error {p95:.3} ms > {p95_ms} ms");
    // No cumulative drift: the last message arrives when it is due.
    let mut sorted = offsets.clone();
    sorted.sort_by(f64::total_cmp);
    let last = (offsets[offsets.len() - 1] - percentile(&sorted, 0.5)).abs();
    assert!(
        last <= LAST_MS,
        "the last message is {last:.3} ms off its due time"
    );

    // /clock follows the recorded stamps and never goes backwards.
    assert!(
        received.clock.len() >= 10,
        "only {} /clock messages",
        received.clock.len()
    );
    let stamps: Vec<i64> = received
        .clock
        .iter()
        .map(|(c, _)| c.clock.to_nanos())
        .collect();
    assert!(
        stamps.windows(2).all(|w| w[0] <= w[1]),
        "/clock went backwards"
    );
    let first_stamp = messages.iter().map(|m| m.publish_time_ns).min().unwrap() as i64;
    let last_stamp = messages.iter().map(|m| m.publish_time_ns).max().unwrap() as i64;
    assert!(stamps[0] >= first_stamp && *stamps.last().unwrap() <= last_stamp);
    assert!(
        *stamps.last().unwrap() >= last_stamp - 20_000_000,
        "/clock stopped early"
    );
}

#[test]
fn replay_at_rate_one_delivers_the_recorded_sequence_with_its_timing() {
    let _one_at_a_time = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rate1.mcap");
    // Without /clock in the file, so the player synthesizes it from the stamps.
    let messages: Vec<Published> = sample_stream(4.0, 100.0)
        .into_iter()
        .filter(|m| m.topic != "/clock")
        .collect();
    record(&path, &messages);
    let (received, report) = replay_and_receive(60, &path, 1.0, &[]);
    eprintln!("{report:?}");
    assert_eq!(report.passes, 1);
    assert_eq!(report.not_published, 0);
    assert!(report.clock_messages > 100);
    check(&messages, &received, 1.0);
}

#[test]
fn replay_at_rate_ten_compresses_the_timing_tenfold() {
    let _one_at_a_time = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rate10.mcap");
    let messages: Vec<Published> = sample_stream(20.0, 100.0)
        .into_iter()
        .filter(|m| m.topic != "/clock")
        .collect();
    record(&path, &messages);
    let started = Instant::now();
    let (received, _report) = replay_and_receive(61, &path, 10.0, &[]);
    let (first, last) = (received.pressure[0].1, received.pressure.last().unwrap().1);
    let span = last.duration_since(first).as_secs_f64();
    assert!(
        (span - 2.0).abs() < 0.05,
        "20 s at rate 10 took {span:.3} s"
    );
    assert!(started.elapsed() < Duration::from_secs(30));
    check(&messages, &received, 10.0);
}

#[test]
fn loop_replays_whole_passes_back_to_back_until_shutdown() {
    let _one_at_a_time = serial();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("loop.mcap");
    let messages: Vec<Published> = sample_stream(1.0, 100.0)
        .into_iter()
        .filter(|m| m.topic == "/blood_pressure")
        .collect();
    record(&path, &messages);
    let recording = load(&path, &["blood_pressure".to_string()]).unwrap();
    assert_eq!(recording.channels.len(), 1, "--topics selects one channel");
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let report = runtime.block_on(async {
        let player = loopback_context(63).unwrap();
        let options = ReplayOptions {
            rate: 4.0,
            loop_playback: true,
            ..ReplayOptions::default()
        };
        // One pass is 1 s of recording at rate 4: 0.25 s. Stop in the middle of the third.
        let stop = tokio::time::sleep(Duration::from_millis(625));
        play(&player, &recording, &options, stop).await.unwrap()
    });
    assert_eq!(report.passes, 2, "{report:?}");
    let n = messages.len() as u64;
    let published = report.published["/blood_pressure"];
    assert!(
        published > 2 * n && published < 3 * n,
        "{published} of {n} per pass"
    );
}
