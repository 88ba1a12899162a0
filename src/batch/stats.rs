//! Summary statistics of RR-interval series, and the classification the paper uses: a
//! "regular" heart rate (period essentially constant) or an oscillating one (Mayer-like waves).

pub use crate::hrv::regime::REGULAR_SPREAD_S;

/// Moments and extremes of a series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    /// Number of values.
    pub count: usize,
    /// Arithmetic mean.
    pub mean: f64,
    /// Standard deviation (population).
    pub sd: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
    /// Skewness (third standardized moment).
    pub skewness: f64,
    /// Kurtosis (fourth standardized moment; 3 for a normal distribution).
    pub kurtosis: f64,
}

impl Summary {
    /// Statistics of `values`; `None` when empty.
    pub fn of(values: &[f64]) -> Option<Summary> {
        if values.is_empty() {
            return None;
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let (mut m2, mut m3, mut m4) = (0.0, 0.0, 0.0);
        let (mut min, mut max) = (f64::INFINITY, f64::NEG_INFINITY);
        for &v in values {
            let d = v - mean;
            m2 += d * d;
            m3 += d * d * d;
            m4 += d * d * d * d;
            min = min.min(v);
            max = max.max(v);
        }
        let (m2, m3, m4) = (m2 / n, m3 / n, m4 / n);
        let sd = m2.sqrt();
        let (skewness, kurtosis) = if m2 > 0.0 {
            (m3 / (m2 * sd), m4 / (m2 * m2))
        } else {
            (0.0, 0.0)
        };
        Some(Summary {
            count: values.len(),
            mean,
            sd,
            min,
            max,
            skewness,
            kurtosis,
        })
    }

    /// max - min.
    pub fn spread(&self) -> f64 {
        self.max - self.min
    }

    /// Whether the series is "regular" in the paper's sense (see [`REGULAR_SPREAD_S`]).
    pub fn is_regular(&self) -> bool {
        self.spread() < REGULAR_SPREAD_S
    }
}

/// Count, mean, standard deviation and extremes of a series seen one value at a time, in
/// constant memory: the summary of a run that streams its beats to a file. Count, mean (the
/// running sum divided by the count, added in order), min and max equal [`Summary::of`]'s
/// bit for bit; the SD is Welford's update, equal to the two-pass SD up to rounding in the
/// last bits.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RunningSummary {
    count: usize,
    sum: f64,
    welford_mean: f64,
    /// Σ (v - mean)² so far (Welford's M2).
    m2: f64,
    min: f64,
    max: f64,
}

impl RunningSummary {
    /// Adds one value.
    pub fn push(&mut self, v: f64) {
        if self.count == 0 {
            (self.min, self.max) = (v, v);
        }
        self.count += 1;
        self.sum += v;
        let delta = v - self.welford_mean;
        self.welford_mean += delta / self.count as f64;
        self.m2 += delta * (v - self.welford_mean);
        self.min = self.min.min(v);
        self.max = self.max.max(v);
    }

    /// The summary so far; `None` before the first value. Skewness and kurtosis are not
    /// tracked (0).
    pub fn summary(&self) -> Option<Summary> {
        (self.count > 0).then(|| {
            let n = self.count as f64;
            Summary {
                count: self.count,
                mean: self.sum / n,
                sd: (self.m2 / n).sqrt(),
                min: self.min,
                max: self.max,
                skewness: 0.0,
                kurtosis: 0.0,
            }
        })
    }
}

/// Grid on which the RR tachogram is resampled for the period estimate, s.
const TACHOGRAM_STEP_S: f64 = 0.25;

/// The dominant period of the RR series' oscillation, s: the RR intervals as a function of beat
/// time, resampled every 0.25 s, mean removed; the lag of the first autocorrelation maximum after
/// its first zero crossing, if that maximum exceeds 0.3 (a clear rhythm). `None` for regular or
/// aperiodic series. Lags up to `max_period_s` are searched.
pub fn dominant_period_s(beat_times_s: &[f64], rr_s: &[f64], max_period_s: f64) -> Option<f64> {
    if beat_times_s.len() != rr_s.len() || rr_s.len() < 8 {
        return None;
    }
    let (t0, t1) = (beat_times_s[0], *beat_times_s.last()?);
    let n = ((t1 - t0) / TACHOGRAM_STEP_S) as usize;
    if n < 16 {
        return None;
    }
    let mut grid = Vec::with_capacity(n);
    let mut j = 0;
    for i in 0..n {
        let t = t0 + i as f64 * TACHOGRAM_STEP_S;
        while j + 1 < beat_times_s.len() && beat_times_s[j + 1] <= t {
            j += 1;
        }
        let v = if j + 1 < beat_times_s.len() {
            let f = (t - beat_times_s[j]) / (beat_times_s[j + 1] - beat_times_s[j]);
            rr_s[j] + f * (rr_s[j + 1] - rr_s[j])
        } else {
            rr_s[j]
        };
        grid.push(v);
    }
    let mean = grid.iter().sum::<f64>() / n as f64;
    grid.iter_mut().for_each(|v| *v -= mean);
    let var: f64 = grid.iter().map(|v| v * v).sum::<f64>() / n as f64;
    if var <= 1e-12 {
        return None;
    }
    let max_lag = ((max_period_s / TACHOGRAM_STEP_S) as usize).min(n / 2);
    let acf = |lag: usize| -> f64 {
        grid[..n - lag]
            .iter()
            .zip(&grid[lag..])
            .map(|(a, b)| a * b)
            .sum::<f64>()
            / ((n - lag) as f64 * var)
    };
    let mut lag = 1;
    while lag < max_lag && acf(lag) > 0.0 {
        lag += 1;
    }
    // the first local maximum after the zero crossing, if clear: the fundamental, not a
    // multiple of it
    let (mut prev, mut here) = (acf(lag), acf(lag + 1));
    while lag + 2 < max_lag {
        let next = acf(lag + 2);
        if here >= prev && here > next && here > 0.3 {
            return Some((lag + 1) as f64 * TACHOGRAM_STEP_S);
        }
        (prev, here) = (here, next);
        lag += 1;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn moments_of_a_known_sample() {
        let s = Summary::of(&[1.0, 2.0, 3.0, 4.0]).unwrap();
        assert_eq!(s.mean, 2.5);
        assert!((s.sd - 1.25f64.sqrt()).abs() < 1e-15);
        // m4 = (2·1.5⁴ + 2·0.5⁴)/4 = 2.5625; kurtosis = 2.5625 / 1.25² = 1.64
        assert!((s.kurtosis - 1.64).abs() < 1e-12);
        assert_eq!(s.skewness, 0.0);
        assert_eq!((s.min, s.max), (1.0, 4.0));
        assert!(Summary::of(&[]).is_none());
        assert!(Summary::of(&[0.8, 0.8005]).unwrap().is_regular());
        assert!(!Summary::of(&[0.6, 1.1]).unwrap().is_regular());
    }

    #[test]
    fn the_running_summary_agrees_with_the_two_pass_one() {
        let values: Vec<f64> = (0..10_000)
            .map(|i| 0.8 + 0.3 * (i as f64 * 0.37).sin())
            .collect();
        let mut running = RunningSummary::default();
        assert!(running.summary().is_none());
        values.iter().for_each(|&v| running.push(v));
        let (a, b) = (running.summary().unwrap(), Summary::of(&values).unwrap());
        assert_eq!(
            (a.count, a.mean, a.min, a.max),
            (b.count, b.mean, b.min, b.max)
        );
        assert!((a.sd - b.sd).abs() < 1e-12 * b.sd, "{} vs {}", a.sd, b.sd);
        let mut one = RunningSummary::default();
        one.push(0.8);
        assert_eq!(one.summary().unwrap().sd, 0.0);
    }

    #[test]
    fn the_period_of_a_sinusoidal_tachogram_is_found() {
        // beats every ~0.8 s, RR modulated with a 10 s period
        let mut t = 0.0;
        let (mut times, mut rr) = (vec![], vec![]);
        while t < 300.0 {
            let r = 0.8 + 0.1 * (2.0 * std::f64::consts::PI * t / 10.0).sin();
            t += r;
            times.push(t);
            rr.push(r);
        }
        let period = dominant_period_s(&times, &rr, 30.0).unwrap();
        assert!((period - 10.0).abs() < 0.5, "{period}");
        let flat = vec![0.8; times.len()];
        assert_eq!(dominant_period_s(&times, &flat, 30.0), None);
    }
}
