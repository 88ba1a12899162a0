//! Shared by the replay tests and the replay timing bench: record a synthetic stream, replay it
//! over loopback DDS to a listener, and (for the bench) the arrival-time arithmetic.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;
use std::time::{Duration, Instant};

use crate::record_support::{topic_specs, Published};
use ros2_client::{Name, NodeName, NodeOptions, Subscription};
use serde::de::DeserializeOwned;
use sh_cardio::interfaces::{
    from_cdr, BloodPressure, Clock, Heartbeat, NeuralActivity, RosInterface, SimulationStatus,
};
use sh_cardio::record::recorder::RecorderOptions;
use sh_cardio::record::{RecordConfig, Recorder};
use sh_cardio::replay::{load, play, ReplayOptions};
use sh_cardio::ros::network::loopback_context;

/// Records `messages` (all topics of `topic_specs`) into `path`.
pub fn record(path: &Path, messages: &[Published]) {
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

pub fn subscribe<T: RosInterface + DeserializeOwned>(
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

/// Longest a replay and its reception may take (seconds when idle; only a defect makes it
/// expire, however loaded the machine).
pub const REPLAY_TIMEOUT: Duration = Duration::from_secs(120);

/// Receives until `n` messages arrived (or [`REPLAY_TIMEOUT`] passed: the caller's count
/// check then says what is missing); returns (message, receive instant).
pub async fn collect_n<T: DeserializeOwned + 'static>(
    sub: Subscription<T>,
    n: usize,
) -> Vec<(T, Instant)> {
    collect_until(sub, tokio::sync::watch::channel(Some(n)).1).await
}

/// Receives until as many messages arrived as `target` says (it may say so only later), or
/// [`REPLAY_TIMEOUT`] passed.
async fn collect_until<T: DeserializeOwned + 'static>(
    sub: Subscription<T>,
    mut target: tokio::sync::watch::Receiver<Option<usize>>,
) -> Vec<(T, Instant)> {
    let mut out = Vec::new();
    let deadline = tokio::time::sleep(REPLAY_TIMEOUT);
    tokio::pin!(deadline);
    loop {
        let wanted = *target.borrow_and_update();
        if wanted.is_some_and(|n| out.len() >= n) {
            break;
        }
        tokio::select! {
            taken = sub.async_take() => match taken {
                Ok((msg, _)) => out.push((msg, Instant::now())),
                Err(e) => panic!("read error {e:?}"),
            },
            changed = target.changed(), if wanted.is_none() => {
                if changed.is_err() {
                    break;
                }
            }
            _ = &mut deadline => break,
        }
    }
    out
}

/// What the listener received, each message with its arrival instant.
pub struct Received {
    pub pressure: Vec<(BloodPressure, Instant)>,
    pub beats: Vec<(Heartbeat, Instant)>,
    pub clock: Vec<(Clock, Instant)>,
}

/// Replays `path` at `rate` on `domain` to a listener of blood_pressure, heartbeat and /clock,
/// receiving until every recorded blood_pressure and heartbeat message arrived and as many
/// `/clock` messages as the player reports it published.
pub fn replay_and_receive(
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
        // Not checked, but subscribed: the player starts once every replayed topic has a
        // subscriber.
        let _neural = subscribe::<NeuralActivity>(&mut node, "/neural_activity");
        let _status = subscribe::<SimulationStatus>(&mut node, "/status");
        let spinner = node.spinner().unwrap();
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });

        let recording = load(path, topics).unwrap();
        let recorded = |topic: &str| {
            recording
                .channel_index(topic)
                .map_or(0, |i| recording.channels[i].messages as usize)
        };
        let (pressure_n, beats_n) = (recorded("/blood_pressure"), recorded("/heartbeat"));
        let player = loopback_context(domain).unwrap();
        let options = ReplayOptions {
            rate,
            wait_for_subscribers: Some(Duration::from_secs(60)),
            delay: Duration::from_millis(700),
            ..ReplayOptions::default()
        };
        let (clock_n_tx, clock_n_rx) = tokio::sync::watch::channel(None);
        let (report, pressure, beats, clock) = tokio::join!(
            async {
                let report = play(&player, &recording, &options, std::future::pending::<()>())
                    .await
                    .unwrap();
                let _ = clock_n_tx.send(Some(report.clock_messages as usize));
                report
            },
            collect_n(pressure, pressure_n),
            collect_n(beats, beats_n),
            collect_until(clock, clock_n_rx),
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

/// The messages recorded on `topic`, decoded, with their log times.
pub fn expected<T: DeserializeOwned>(messages: &[Published], topic: &str) -> Vec<(T, u64)> {
    messages
        .iter()
        .filter(|m| m.topic == topic)
        .map(|m| (from_cdr::<T>(&m.payload).unwrap(), m.log_time_ns))
        .collect()
}

/// The `/clock` stamps a replay of `messages` publishes: each message's stamp (its publish
/// time, else its log time) when a clock period has passed since the last one published.
pub fn clock_due(messages: &[Published], period: Duration) -> Vec<i64> {
    let period_ns = period.as_nanos() as u64;
    let mut due = Vec::new();
    let mut last: Option<u64> = None;
    for m in messages {
        let stamp = if m.publish_time_ns > 0 {
            m.publish_time_ns
        } else {
            m.log_time_ns
        };
        if last.is_none_or(|prev| stamp >= prev + period_ns) {
            due.push(stamp as i64);
            last = Some(stamp);
        }
    }
    due
}

/// Signed arrival offsets [ms]: (arrival − first arrival) − (recorded offset / rate).
pub fn arrival_offsets_ms<T>(received: &[(T, Instant)], log_times: &[u64], rate: f64) -> Vec<f64> {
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
pub fn timing_errors_ms(offsets: &[f64]) -> Vec<f64> {
    let mut sorted = offsets.to_vec();
    sorted.sort_by(f64::total_cmp);
    let centre = percentile(&sorted, 0.5);
    let mut errors: Vec<f64> = offsets.iter().map(|o| (o - centre).abs()).collect();
    errors.sort_by(f64::total_cmp);
    errors
}

pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    sorted[((sorted.len() - 1) as f64 * p).round() as usize]
}
