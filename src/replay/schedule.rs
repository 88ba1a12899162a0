//! When each message is due: the pure timing rule of a replay.
//!
//! A message recorded at `log_time` is due `(log_time - first_log_time) / rate` after the
//! replay started. With `--loop`, pass `n` starts where pass `n-1`'s last message was due, plus
//! one mean message interval, so a loop neither bunches nor stalls at the seam.

use std::time::Duration;

/// The timing of one replay.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Schedule {
    first_log_ns: u64,
    last_log_ns: u64,
    rate: f64,
    /// Recorded-time length of one pass including the seam gap [ns].
    pass_ns: u64,
}

impl Schedule {
    /// A schedule for messages whose log times span `first_log_ns..=last_log_ns` (there are
    /// `count` of them), played at `rate` (> 0).
    pub fn new(first_log_ns: u64, last_log_ns: u64, count: usize, rate: f64) -> Self {
        let span = last_log_ns.saturating_sub(first_log_ns);
        let gap = if count > 1 {
            span / (count as u64 - 1)
        } else {
            1_000_000
        };
        Self {
            first_log_ns,
            last_log_ns,
            rate,
            pass_ns: span + gap.max(1),
        }
    }

    /// Offset from the replay's start at which the message logged at `log_ns` is due in pass
    /// `pass` (0-based).
    pub fn due(&self, log_ns: u64, pass: u64) -> Duration {
        let recorded =
            log_ns.saturating_sub(self.first_log_ns) as f64 + (pass as f64) * self.pass_ns as f64;
        Duration::from_secs_f64(recorded / self.rate * 1e-9)
    }

    /// Wall duration of one pass.
    pub fn pass_duration(&self) -> Duration {
        Duration::from_secs_f64(self.pass_ns as f64 / self.rate * 1e-9)
    }

    /// The recorded span (first to last log time).
    pub fn recorded_span(&self) -> Duration {
        Duration::from_nanos(self.last_log_ns - self.first_log_ns)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn at_rate_one_a_message_is_due_at_its_recorded_offset() {
        let s = Schedule::new(1_000_000_000, 3_000_000_000, 201, 1.0);
        assert_eq!(s.due(1_000_000_000, 0), Duration::ZERO);
        assert_eq!(s.due(2_500_000_000, 0), Duration::from_millis(1500));
    }

    #[test]
    fn rate_ten_compresses_the_timeline_tenfold() {
        let s = Schedule::new(0, 2_000_000_000, 201, 10.0);
        assert_eq!(s.due(1_000_000_000, 0), Duration::from_millis(100));
    }

    #[test]
    fn the_second_pass_starts_one_interval_after_the_first_ends() {
        // 201 messages over 2 s: interval 10 ms; pass length 2.01 s.
        let s = Schedule::new(0, 2_000_000_000, 201, 1.0);
        assert_eq!(s.due(0, 1), Duration::from_millis(2010));
        assert_eq!(s.pass_duration(), Duration::from_millis(2010));
        assert!(s.due(2_000_000_000, 0) < s.due(0, 1));
    }
}
