//! Replay over real DDS (loopback): a subscriber receives the recorded sequence — every
//! message, in order, with equal values — and `/clock` from the recorded stamps, at rate 1 and
//! at rate 10; the timing a replay follows is the pure [`Schedule`] of the recording, checked
//! here against the recorded spacing. Nothing is measured in wall-clock time: how closely the
//! player keeps to that schedule on a given machine is what `cargo bench --bench replay_timing`
//! prints. Each test has its own ROS_DOMAIN_ID (60-69).

mod record_support;
mod replay_support;
#[path = "sandbox/mod.rs"]
mod sandbox;

use std::path::Path;
use std::time::Duration;

use record_support::{sample_stream, Published};
use replay_support::{clock_due, expected, record, replay_and_receive, subscribe, Received};
use ros2_client::{NodeName, NodeOptions};
use sh_cardio::interfaces::{BloodPressure, Heartbeat};
use sh_cardio::replay::schedule::Schedule;
use sh_cardio::replay::{load, play, PlayReport, ReplayOptions};
use sh_cardio::ros::network::loopback_context;

/// Every blood-pressure and heartbeat message arrived once, in recorded order, equal to what
/// was recorded; `/clock` is the recorded stamps, every one the player published.
fn check_delivery(messages: &[Published], received: &Received, report: &PlayReport) {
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

    // `/clock` is the recorded stamps, one every clock period of recorded time: a function of
    // the recording alone. What the player published (reliable, and refused rather than queued
    // when the reader's window is full) all arrived, in order, starting with the first.
    let due = clock_due(messages, ReplayOptions::default().clock_period);
    let stamps: Vec<i64> = received
        .clock
        .iter()
        .map(|(c, _)| c.clock.to_nanos())
        .collect();
    assert_eq!(
        stamps.len() as u64,
        report.clock_messages,
        "every /clock the player published arrived"
    );
    assert_eq!(stamps.first(), due.first(), "the first /clock");
    let mut at = 0;
    for (i, stamp) in stamps.iter().enumerate() {
        let found = due[at..]
            .iter()
            .position(|d| d == stamp)
            .unwrap_or_else(|| {
                panic!("/clock {i} ({stamp} ns) is not a due stamp after the one before")
            });
        at += found + 1;
    }
}

/// The recording read back holds the recorded messages in order, and the schedule the player
/// follows puts each at its recorded offset from the first, divided by `rate`.
fn check_schedule(path: &Path, messages: &[Published], rate: f64) {
    let recording = load(path, &[]).unwrap();
    let logs: Vec<u64> = recording.messages.iter().map(|m| m.log_time_ns).collect();
    let recorded: Vec<u64> = messages.iter().map(|m| m.log_time_ns).collect();
    assert_eq!(logs, recorded, "the recording's messages in their order");
    let (first, last) = (logs[0], logs[logs.len() - 1]);
    let schedule = Schedule::new(first, last, logs.len(), rate);
    assert_eq!(schedule.recorded_span(), Duration::from_nanos(last - first));
    let mut previous = Duration::ZERO;
    for (i, &log) in logs.iter().enumerate() {
        let due = schedule.due(log, 0);
        let spacing = Duration::from_secs_f64((log - first) as f64 * 1e-9 / rate);
        assert_eq!(
            due, spacing,
            "message {i}: due at its recorded offset / {rate}"
        );
        assert!(
            due >= previous,
            "message {i} is due before the one before it"
        );
        previous = due;
    }
}

fn without_clock(seconds: f64) -> Vec<Published> {
    // Without /clock in the file, so the player synthesizes it from the stamps.
    sample_stream(seconds, 100.0)
        .into_iter()
        .filter(|m| m.topic != "/clock")
        .collect()
}

#[test]
fn replay_at_rate_one_delivers_the_recorded_sequence_on_the_recorded_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rate1.mcap");
    let messages = without_clock(4.0);
    record(&path, &messages);
    check_schedule(&path, &messages, 1.0);
    let (received, report) = replay_and_receive(60, &path, 1.0, &[]);
    eprintln!("{report:?}");
    assert_eq!(report.passes, 1);
    assert_eq!(report.not_published, 0);
    assert_eq!(
        report.published.values().sum::<u64>(),
        messages.len() as u64
    );
    assert!(report.clock_messages > 0);
    check_delivery(&messages, &received, &report);
}

#[test]
fn replay_at_rate_ten_delivers_the_sequence_on_a_tenfold_compressed_schedule() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rate10.mcap");
    let messages = without_clock(20.0);
    record(&path, &messages);
    check_schedule(&path, &messages, 10.0);
    let recording = load(&path, &[]).unwrap();
    let (first, last) = (
        recording.messages[0].log_time_ns,
        recording.messages.last().unwrap().log_time_ns,
    );
    let at_one = Schedule::new(first, last, recording.messages.len(), 1.0);
    let at_ten = Schedule::new(first, last, recording.messages.len(), 10.0);
    // A loop pass too is a tenth as long (to the nanosecond a Duration rounds to).
    let tenth_ns = at_one.pass_duration().as_nanos() as f64 / 10.0;
    let pass_ns = at_ten.pass_duration().as_nanos() as f64;
    assert!(
        (pass_ns - tenth_ns).abs() <= 1.0,
        "{pass_ns} ns, not {tenth_ns} ns"
    );
    let (received, report) = replay_and_receive(61, &path, 10.0, &[]);
    assert_eq!(report.passes, 1);
    assert_eq!(report.not_published, 0);
    check_delivery(&messages, &received, &report);
}

#[test]
fn loop_replays_whole_passes_back_to_back_until_shutdown() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("loop.mcap");
    let messages: Vec<Published> = sample_stream(1.0, 100.0)
        .into_iter()
        .filter(|m| m.topic == "/blood_pressure")
        .collect();
    record(&path, &messages);
    let recording = load(&path, &["blood_pressure".to_string()]).unwrap();
    assert_eq!(recording.channels.len(), 1, "--topics selects one channel");
    let n = messages.len() as u64;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap();
    let (report, received) = runtime.block_on(async {
        let peer = loopback_context(63).unwrap();
        let mut node = peer
            .new_node(
                NodeName::new("/", "loop_listener").unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .unwrap();
        let pressure = subscribe::<BloodPressure>(&mut node, "/blood_pressure");
        let spinner = node.spinner().unwrap();
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
        let player = loopback_context(63).unwrap();
        let options = ReplayOptions {
            rate: 4.0,
            loop_playback: true,
            wait_for_subscribers: Some(Duration::from_secs(60)),
            ..ReplayOptions::default()
        };
        // Stop once the listener has a message of the third pass: by then two passes are
        // complete, whatever the machine's speed. The bound only keeps a broken player from
        // hanging the test.
        let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
        let listen = async move {
            let mut received = 0u64;
            let deadline = tokio::time::sleep(Duration::from_secs(120));
            tokio::pin!(deadline);
            while received <= 2 * n {
                tokio::select! {
                    taken = pressure.async_take() => {
                        taken.expect("read error");
                        received += 1;
                    }
                    _ = &mut deadline => break,
                }
            }
            let _ = stop_tx.send(());
            received
        };
        let stop = async move {
            let _ = stop_rx.await;
        };
        let (report, received) = tokio::join!(
            async { play(&player, &recording, &options, stop).await.unwrap() },
            listen
        );
        (report, received)
    });
    assert!(
        received > 2 * n,
        "the listener got {received} of {n} per pass"
    );
    assert!(report.passes >= 2, "{report:?}");
    // Whole passes, back to back, and the one under way when the shutdown came.
    let published = report.published["/blood_pressure"];
    assert!(
        published >= report.passes * n && published < (report.passes + 1) * n,
        "{published} messages in {} passes of {n}",
        report.passes
    );
    assert!(
        published >= received,
        "{published} published, {received} received"
    );
}
