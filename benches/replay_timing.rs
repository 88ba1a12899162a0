//! How closely a replay keeps to its schedule on this machine: records a synthetic stream,
//! replays it over loopback DDS at rate 1 and rate 10 to a listener in the same process, and
//! prints the arrival-time errors (each arrival's offset from the first, against the recorded
//! offset divided by the rate, centred on the median so that a late first message does not
//! shift the rest), the error of the last message and the span of the whole replay; and for
//! `/clock`, how many of the stamps due the player published (it refuses rather than queues
//! when the reader's window is full) and how far the last one received lies before the
//! recording's last stamp.
//!
//! These are figures, not pass/fail: the tests (tests/replay_timing.rs) check that every
//! message arrives, in order, on the schedule the recording defines. Like the tests, this
//! binary leaves the machine's network before `main` (tests/sandbox), so DDS stays on loopback.
//!
//! Run: `cargo bench --bench replay_timing`.

#[path = "../tests/record_support/mod.rs"]
mod record_support;
#[path = "../tests/replay_support/mod.rs"]
mod replay_support;
#[path = "../tests/sandbox/mod.rs"]
mod sandbox;

use record_support::{sample_stream, Published};
use replay_support::{
    arrival_offsets_ms, clock_due, expected, percentile, record, replay_and_receive,
    timing_errors_ms,
};
use sh_cardio::interfaces::BloodPressure;
use sh_cardio::replay::ReplayOptions;

fn main() {
    let dir = tempfile::tempdir().expect("a temporary directory");
    println!("replay timing over loopback DDS (blood_pressure at 100 Hz, errors in ms)");
    println!(
        "rate  seconds  messages  median    p95     max    last  span_s  max_lateness_ms  \
         clock_published/due  clock_end_gap_ms"
    );
    for (domain, seconds, rate) in [(66u16, 4.0, 1.0), (67u16, 20.0, 10.0)] {
        let path = dir.path().join(format!("rate{rate}.mcap"));
        let messages: Vec<Published> = sample_stream(seconds, 100.0)
            .into_iter()
            .filter(|m| m.topic != "/clock")
            .collect();
        record(&path, &messages);
        let (received, report) = replay_and_receive(domain, &path, rate, &[]);
        let want: Vec<(BloodPressure, u64)> = expected(&messages, "/blood_pressure");
        if received.pressure.len() != want.len() {
            println!(
                "{rate:>4}  received {} of {} blood_pressure messages: no figures",
                received.pressure.len(),
                want.len()
            );
            continue;
        }
        let logs: Vec<u64> = want.iter().map(|(_, l)| *l).collect();
        let offsets = arrival_offsets_ms(&received.pressure, &logs, rate);
        let errors = timing_errors_ms(&offsets);
        let mut sorted = offsets.clone();
        sorted.sort_by(f64::total_cmp);
        let last = (offsets[offsets.len() - 1] - percentile(&sorted, 0.5)).abs();
        let (first_at, last_at) = (
            received.pressure[0].1,
            received.pressure[received.pressure.len() - 1].1,
        );
        let due = clock_due(&messages, ReplayOptions::default().clock_period);
        let last_stamp = messages
            .iter()
            .map(|m| m.publish_time_ns)
            .max()
            .unwrap_or(0) as i64;
        let clock_gap_ms = received.clock.last().map_or(f64::NAN, |(c, _)| {
            (last_stamp - c.clock.to_nanos()) as f64 * 1e-6
        });
        println!(
            "{rate:>4}  {seconds:>7}  {:>8}  {:>6.3}  {:>6.3}  {:>6.3}  {:>6.3}  {:>6.3}  {:>15.3}  \
             {:>10}/{:<8}  {clock_gap_ms:>16.3}",
            received.pressure.len(),
            percentile(&errors, 0.5),
            percentile(&errors, 0.95),
            errors[errors.len() - 1],
            last,
            last_at.duration_since(first_at).as_secs_f64(),
            report.max_lateness.as_secs_f64() * 1e3,
            report.clock_messages,
            due.len(),
        );
    }
}
