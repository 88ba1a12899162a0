//! What the real-time driver measures about itself: publication lateness against the timer's
//! schedule, interval jitter between consecutive publications, simulated-time lag, CPU time.
//! Printed at shutdown (`sh_cardio node` prints it on stderr), so a run under
//! `timeout -s INT 600 sh_cardio node` is a benchmark.

use std::time::{Duration, Instant};

/// A distribution of µs values in fixed memory: exact below 64 µs, then 32 buckets per
/// octave (each at most 1/32 ≈ 3 % wide), so a quantile is off by less than 3.2 % and the
/// maximum is exact, however long the run. A patient keeps two of these (7 KB each) where it
/// once kept every tick's value (8 MB after a long run, per patient: a ward multiplies it).
#[derive(Debug, Clone)]
pub struct Histogram {
    counts: Vec<u64>,
    total: u64,
    max_us: u32,
}

/// Values below this are counted exactly.
const EXACT_BELOW_US: u32 = 64;
/// Buckets per octave above [`EXACT_BELOW_US`].
const PER_OCTAVE: u32 = 32;

impl Default for Histogram {
    fn default() -> Self {
        Histogram {
            counts: vec![0; Histogram::bucket(u32::MAX) + 1],
            total: 0,
            max_us: 0,
        }
    }
}

impl Histogram {
    fn bucket(value_us: u32) -> usize {
        if value_us < EXACT_BELOW_US {
            return value_us as usize;
        }
        let octave = 31 - value_us.leading_zeros(); // 6..=31
        let sub = (value_us >> (octave - 5)) & (PER_OCTAVE - 1);
        (EXACT_BELOW_US + (octave - 6) * PER_OCTAVE + sub) as usize
    }

    /// The smallest value of bucket `index`.
    fn lower_bound(index: usize) -> u32 {
        let index = index as u32;
        if index < EXACT_BELOW_US {
            return index;
        }
        let octave = (index - EXACT_BELOW_US) / PER_OCTAVE + 6;
        let sub = (index - EXACT_BELOW_US) % PER_OCTAVE;
        (1 << octave) | (sub << (octave - 5))
    }

    /// Counts one value.
    pub fn record(&mut self, value_us: u32) {
        self.counts[Histogram::bucket(value_us)] += 1;
        self.total += 1;
        self.max_us = self.max_us.max(value_us);
    }

    /// Values counted.
    pub fn count(&self) -> u64 {
        self.total
    }

    /// The `q` quantile (0..=1) by nearest rank, as its bucket's smallest value (never above
    /// the maximum), µs; 0 when empty.
    pub fn quantile_us(&self, q: f64) -> u32 {
        if self.total == 0 {
            return 0;
        }
        let rank = ((q * self.total as f64).ceil() as u64).clamp(1, self.total);
        let mut seen = 0;
        for (index, &n) in self.counts.iter().enumerate() {
            seen += n;
            if seen >= rank {
                return Histogram::lower_bound(index).min(self.max_us);
            }
        }
        self.max_us
    }

    /// Median, 99th percentile and maximum.
    pub fn quantiles(&self) -> Quantiles {
        Quantiles {
            p50_us: self.quantile_us(0.5),
            p99_us: self.quantile_us(0.99),
            max_us: self.max_us,
        }
    }
}

/// Per-tick measurements.
#[derive(Debug, Clone)]
pub struct TickStats {
    period_s: f64,
    last_publish: Option<Instant>,
    /// Publication instant − scheduled tick instant, µs.
    lateness_us: Histogram,
    /// |interval between publications − period|, µs.
    jitter_us: Histogram,
    /// Largest lag after a tick of the stamps behind the pacer's mapping (start wall time +
    /// wall time elapsed × time_scale; at `time_scale` 1, the wall clock), s.
    max_lag_s: f64,
    /// Lag after the last tick, s.
    last_lag_s: f64,
}

impl TickStats {
    /// How far the stamps lagged the wall-clock mapping after the last tick, s.
    pub fn last_lag_s(&self) -> f64 {
        self.last_lag_s
    }
}

impl TickStats {
    /// Empty statistics for a timer of `period_s`.
    pub fn new(period_s: f64) -> TickStats {
        TickStats {
            period_s,
            last_publish: None,
            lateness_us: Histogram::default(),
            jitter_us: Histogram::default(),
            max_lag_s: 0.0,
            last_lag_s: 0.0,
        }
    }

    /// The timer period changed: intervals across the change are not jitter.
    pub fn set_period(&mut self, period_s: f64) {
        self.period_s = period_s;
        self.last_publish = None;
    }

    /// Records one tick's publication.
    pub fn record(&mut self, published: Instant, lateness: Duration, lag_s: f64) {
        self.lateness_us
            .record(lateness.as_micros().min(u32::MAX as u128) as u32);
        if let Some(last) = self.last_publish {
            let interval = published.saturating_duration_since(last).as_secs_f64();
            let deviation_us = ((interval - self.period_s).abs() * 1e6).round();
            self.jitter_us
                .record(deviation_us.min(u32::MAX as f64) as u32);
        }
        self.last_publish = Some(published);
        self.max_lag_s = self.max_lag_s.max(lag_s);
        self.last_lag_s = lag_s;
    }
}

/// The `q` quantile (0..=1) of `values` by nearest rank, µs; 0 when empty.
pub fn quantile_us(values: &[u32], q: f64) -> u32 {
    if values.is_empty() {
        return 0;
    }
    let mut sorted = values.to_vec();
    sorted.sort_unstable();
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// CPU time (user + system) of this process so far, s, from `/proc/self/stat` (Linux; assumes
/// the kernel's USER_HZ of 100). `None` where that file does not exist.
pub fn cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

/// Median, 99th percentile and maximum of a distribution, µs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Quantiles {
    /// Median, µs.
    pub p50_us: u32,
    /// 99th percentile, µs.
    pub p99_us: u32,
    /// Maximum, µs.
    pub max_us: u32,
}

impl Quantiles {
    /// Of `values`, µs.
    pub fn of(values: &[u32]) -> Quantiles {
        Quantiles {
            p50_us: quantile_us(values, 0.5),
            p99_us: quantile_us(values, 0.99),
            max_us: values.iter().copied().max().unwrap_or(0),
        }
    }
}

/// A run's figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RunReport {
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// Simulated time advanced (across resets), s.
    pub sim_s: f64,
    /// Integration steps.
    pub steps: u64,
    /// Ticks that fired a period or more late.
    pub late_ticks: u64,
    /// Publications refused by DDS (full send window on a reliable topic).
    pub dropped_publications: u64,
    /// How far the last tick's stamps lagged the pacer's mapping (start wall time + wall time
    /// elapsed × time_scale, continuous across time-scale changes, resets and presets), s: at
    /// `time_scale` 1, the header stamp against the wall clock (on the monotonic clock since
    /// start), which is what a subscriber sees. Below one step, h, plus the tick's own
    /// publication time when the pacing loses nothing.
    pub drift_at_last_tick_s: f64,
    /// Largest lag after any tick, s.
    pub max_lag_s: f64,
    /// Publication instant after the scheduled tick instant.
    pub publish_lateness: Quantiles,
    /// Interval jitter |Δt − period| between consecutive sensor publications.
    pub interval_jitter: Quantiles,
    /// Ticks measured.
    pub ticks: usize,
    /// CPU seconds used during the run.
    pub cpu_s: Option<f64>,
    /// CPU use as a percentage of one core over the run.
    pub cpu_percent_of_one_core: Option<f64>,
}

impl RunReport {
    /// Assembles the report.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        stats: &TickStats,
        wall_s: f64,
        sim_s: f64,
        steps: u64,
        late_ticks: u64,
        dropped_publications: u64,
        cpu_s: Option<f64>,
    ) -> RunReport {
        RunReport {
            wall_s,
            sim_s,
            steps,
            late_ticks,
            dropped_publications,
            drift_at_last_tick_s: stats.last_lag_s,
            max_lag_s: stats.max_lag_s,
            publish_lateness: stats.lateness_us.quantiles(),
            interval_jitter: stats.jitter_us.quantiles(),
            ticks: usize::try_from(stats.lateness_us.count()).unwrap_or(usize::MAX),
            cpu_s,
            cpu_percent_of_one_core: cpu_s.filter(|_| wall_s > 0.0).map(|c| 100.0 * c / wall_s),
        }
    }

    /// One line for the log.
    pub fn summary(&self) -> String {
        format!(
            "wall {:.1} s, simulated {:.3} s ({} steps), late ticks {}, dropped publications {}, \
             drift (stamp behind the wall-clock mapping) {:.3} ms (max {:.3} ms), publish lateness p50/p99/max {}/{}/{} µs, \
             interval jitter p50/p99/max {}/{}/{} µs, CPU {}",
            self.wall_s,
            self.sim_s,
            self.steps,
            self.late_ticks,
            self.dropped_publications,
            self.drift_at_last_tick_s * 1e3,
            self.max_lag_s * 1e3,
            self.publish_lateness.p50_us,
            self.publish_lateness.p99_us,
            self.publish_lateness.max_us,
            self.interval_jitter.p50_us,
            self.interval_jitter.p99_us,
            self.interval_jitter.max_us,
            match (self.cpu_s, self.cpu_percent_of_one_core) {
                (Some(s), Some(p)) => format!("{s:.2} s = {p:.2} % of one core"),
                _ => "unknown".into(),
            }
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_by_nearest_rank() {
        let values: Vec<u32> = (1..=100).collect();
        assert_eq!(quantile_us(&values, 0.5), 50);
        assert_eq!(quantile_us(&values, 0.99), 99);
        assert_eq!(quantile_us(&[], 0.99), 0);
    }

    #[test]
    fn jitter_is_the_deviation_from_the_period() {
        let mut stats = TickStats::new(0.01);
        let t0 = Instant::now();
        stats.record(t0, Duration::ZERO, 0.0);
        stats.record(
            t0 + Duration::from_micros(10_300),
            Duration::from_micros(300),
            0.0,
        );
        stats.record(t0 + Duration::from_micros(20_000), Duration::ZERO, 0.0005);
        assert_eq!(stats.jitter_us.count(), 2);
        assert_eq!(stats.jitter_us.quantiles().max_us, 300);
        assert_eq!(stats.lateness_us.count(), 3);
        assert_eq!(stats.lateness_us.quantile_us(0.5), 0);
        assert_eq!(stats.lateness_us.quantiles().max_us, 300);
        assert_eq!(stats.max_lag_s, 0.0005);
    }

    #[test]
    fn the_histogram_is_exact_below_64_us_and_within_a_thirty_second_above() {
        let mut h = Histogram::default();
        let values: Vec<u32> = (0..200_000u32).map(|i| (i * 7919) % 1_000_003).collect();
        for &v in &values {
            h.record(v);
        }
        assert_eq!(h.count(), values.len() as u64);
        for q in [0.01, 0.1, 0.5, 0.9, 0.99, 0.999] {
            let exact = quantile_us(&values, q);
            let ours = h.quantile_us(q);
            assert!(ours <= exact, "q {q}: {ours} > {exact}");
            assert!(
                f64::from(exact - ours) <= f64::from(exact) / 32.0 + 1.0,
                "q {q}: {ours} vs {exact}"
            );
        }
        assert_eq!(h.quantiles().max_us, *values.iter().max().unwrap());
        let mut small = Histogram::default();
        for v in [3, 5, 5, 63] {
            small.record(v);
        }
        assert_eq!(small.quantile_us(0.5), 5);
        assert_eq!(small.quantile_us(1.0), 63);
        for v in [0, 1, 63, 64, 65, 100, 1000, 1 << 20, u32::MAX] {
            let b = Histogram::bucket(v);
            assert!(Histogram::lower_bound(b) <= v, "{v}");
            assert!(
                b + 1 >= Histogram::default().counts.len() || Histogram::lower_bound(b + 1) > v,
                "{v}"
            );
        }
    }

    #[test]
    fn this_process_has_a_cpu_time() {
        let cpu = cpu_seconds().expect("/proc/self/stat on Linux");
        assert!(cpu >= 0.0);
    }
}
