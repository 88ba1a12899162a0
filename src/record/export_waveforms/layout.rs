//! What an exported record is made of, decided once from the recording's first messages: the
//! frame rate (the pressure's publish rate on the model's clock), the model time of sample 0,
//! and, when the recording has an `ecg` topic, the ECG's rate and which of its samples is the
//! record's sample 0. Pure arithmetic on times and rates; the shell reads the messages.
//!
//! **The pressure's rate.** The node publishes `blood_pressure` once per tick of the wall
//! clock, so on the model's clock its messages are `publish_rate_hz / time_scale` apart, each
//! late by the tick's wake-up latency times the time scale (at `time_scale` 10 a 1-ms late
//! wake-up is 10 ms of model time), and a tick that overran a period skips grid points. The
//! rate is the whole number of Hz nearest the mean of the intervals near the median (a skipped
//! tick's double interval left out), accepted if the messages keep
//! to its grid over the whole probe: the phase of each message against the grid (its offset
//! from the nearest grid point, as an angle) is averaged as a unit vector, and the length of
//! the mean, the phase coherence, must be at least [`PHASE_COHERENCE_MIN`]. Late ticks and
//! skipped ones leave it near 1; a rate that is not a whole number of Hz drifts through every
//! phase and brings it near 0 (`time_scale` 3 at 100 Hz gives 33.3 Hz: refused rather than
//! written on a 33 Hz grid that slips a frame every 30).
//!
//! **Sample 0.** Without an ECG, the first pressure message. With one, a sample of the ECG's
//! grid (ECG sample `n` of a run is at exactly `n / f_s`): the ECG's first sample, or, when the
//! pressure starts earlier, the ECG sample at or before the first pressure message, the ECG
//! invalid until its first block. So a node recorded from its start gives sample 0 = ECG
//! sample 0 = model time 0, as `simulate --wfdb --transient-s 0` does.

use crate::wfdb::writer::samples_per_frame;
use crate::wfdb::{SignalSpec, WfdbError};

/// Pressure messages the rate is checked on (10 s at 100 Hz, 100 s of model time at 10 Hz): a
/// rate off a whole number of Hz by 0.1 % drifts a whole period over them.
pub const RATE_PROBE_MESSAGES: usize = 1024;
/// The least phase coherence of the pressure messages against their rate's grid (1: every
/// message on it). A rate off by a drift of `D` periods over the probe gives
/// `|sin(πD) / (πD)|`: under 0.3 from `D` = 0.75 on (7·10⁻⁴ of the rate over 1024 messages) and at
/// most 0.22 beyond one period. Late ticks lower it without drift: a node at `time_scale` 10 on
/// a 2-core machine with a load average of 5 gave 0.76.
pub const PHASE_COHERENCE_MIN: f64 = 0.3;
/// Annotation time resolution without an ECG, ticks per second: beats at 1 ms.
pub const BEAT_TICKS_PER_S: f64 = 1000.0;

/// The signals of an exported record, in file order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Signal {
    /// `ecg.samples_mv`, at the ECG's rate (first, as `simulate --wfdb` writes it).
    Ecg,
    /// `blood_pressure.pressure_mmhg`, one sample per frame.
    ArterialPressure,
}

/// What the recording's first messages say.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordingStart {
    /// Model times of the first pressure messages, s, in file order, up to
    /// [`RATE_PROBE_MESSAGES`] and up to the first one that goes back (a restart).
    pub pressure_times_s: Vec<f64>,
    /// The first `ecg` message, if the recording has one.
    pub ecg: Option<EcgStart>,
}

/// The first `ecg` message's numbering.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgStart {
    /// `sim_time_s`: model time of its first sample, s.
    pub sim_time_s: f64,
    /// `first_sample_index`.
    pub first_sample_index: u64,
    /// `sample_rate_hz`.
    pub sample_rate_hz: f64,
}

/// Why no layout could be made.
#[derive(Debug, thiserror::Error)]
pub enum LayoutError {
    /// Fewer than two pressure messages.
    #[error("fewer than two blood_pressure messages")]
    NoPressure,
    /// The pressure messages do not keep to the grid of a whole number of Hz.
    #[error(
        "blood_pressure is not at a steady whole-number rate: its messages drift against the \
         {rate_hz} Hz grid their intervals suggest (median {median_s} s; phase coherence \
         {coherence:.3}, {PHASE_COHERENCE_MIN} needed)"
    )]
    NoRate {
        rate_hz: f64,
        median_s: f64,
        coherence: f64,
    },
    /// The first `ecg` message's rate is not a positive finite number.
    #[error("the ecg topic's sample_rate_hz = {rate_hz} is not a positive number")]
    BadEcgRate { rate_hz: f64 },
    /// The ECG's rate is not a whole multiple of the pressure's (one record, one frame rate).
    #[error(transparent)]
    Wfdb(#[from] WfdbError),
}

/// The ECG's place in the record.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EcgLayout {
    /// Samples per second, Hz: the annotations' time resolution too.
    pub rate_hz: f64,
    /// The `first_sample_index` numbering's index of the record's sample 0.
    pub origin_index: u64,
    /// ECG samples per frame (`rate_hz / frame_rate_hz`).
    pub samples_per_frame: usize,
}

/// The record's time base and signals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Frames per second = the pressure's rate, Hz.
    pub frame_rate_hz: f64,
    /// Model time of sample 0, s.
    pub start_s: f64,
    /// The ECG, when the recording has one.
    pub ecg: Option<EcgLayout>,
}

impl Layout {
    /// The layout of a record of a recording that starts as `start` says.
    pub fn plan(start: &RecordingStart) -> Result<Layout, LayoutError> {
        let times = &start.pressure_times_s;
        if times.len() < 2 {
            return Err(LayoutError::NoPressure);
        }
        let frame_rate_hz = steady_rate_hz(times)?;
        let first_pressure_s = times[0];
        let Some(ecg) = start.ecg else {
            return Ok(Layout {
                frame_rate_hz,
                start_s: first_pressure_s,
                ecg: None,
            });
        };
        let rate_hz = ecg.sample_rate_hz;
        if !(rate_hz.is_finite() && rate_hz > 0.0) {
            return Err(LayoutError::BadEcgRate { rate_hz });
        }
        let samples_per_frame = samples_per_frame("ECG", rate_hz, frame_rate_hz)?;
        // ECG samples before its first block that the pressure already covers.
        let lead = ((ecg.sim_time_s - first_pressure_s) * rate_hz).ceil();
        let lead = if lead > 0.0 {
            (lead as u64).min(ecg.first_sample_index)
        } else {
            0
        };
        Ok(Layout {
            frame_rate_hz,
            start_s: ecg.sim_time_s - lead as f64 / rate_hz,
            ecg: Some(EcgLayout {
                rate_hz,
                origin_index: ecg.first_sample_index - lead,
                samples_per_frame,
            }),
        })
    }

    /// The signals in file order.
    pub fn signals(&self) -> Vec<Signal> {
        match self.ecg {
            Some(_) => vec![Signal::Ecg, Signal::ArterialPressure],
            None => vec![Signal::ArterialPressure],
        }
    }

    /// The header's specification of each signal.
    pub fn signal_specs(&self) -> Vec<SignalSpec> {
        self.signals()
            .iter()
            .map(|signal| match (signal, self.ecg) {
                (Signal::Ecg, Some(ecg)) => SignalSpec::ecg_mv(ecg.samples_per_frame),
                _ => SignalSpec::abp_mmhg(1),
            })
            .collect()
    }

    /// The position of `signal` in the record, if it has it.
    pub fn position(&self, signal: Signal) -> Option<usize> {
        self.signals().iter().position(|s| *s == signal)
    }

    /// Annotation ticks per second: the ECG's rate with an ECG, 1 ms without.
    pub fn annotation_ticks_per_s(&self) -> f64 {
        self.ecg.map_or(BEAT_TICKS_PER_S, |ecg| ecg.rate_hz)
    }
}

/// The pressure's rate from its first messages' times (see the module doc).
pub fn steady_rate_hz(times_s: &[f64]) -> Result<f64, LayoutError> {
    let mut intervals: Vec<f64> = times_s.windows(2).map(|w| w[1] - w[0]).collect();
    intervals.sort_by(f64::total_cmp);
    let median_s = intervals[intervals.len() / 2];
    // The candidate: the mean of the intervals within half a median of it (a tick late by L
    // makes the intervals P + L and P − L; a skipped tick's 2P is left out).
    let typical: Vec<f64> = intervals
        .iter()
        .copied()
        .filter(|d| (0.5 * median_s..=1.5 * median_s).contains(d))
        .collect();
    let rate_hz = (typical.len() as f64 / typical.iter().sum::<f64>()).round();
    // Each message's offset from the grid of that rate, as a phase: late ticks scatter the
    // phases a little, a wrong rate turns them round the circle.
    let (mut sin, mut cos) = (0.0, 0.0);
    for t in times_s {
        let cycles = (t - times_s[0]) * rate_hz;
        let (s, c) = (std::f64::consts::TAU * (cycles - cycles.round())).sin_cos();
        sin += s;
        cos += c;
    }
    let coherence = sin.hypot(cos) / times_s.len() as f64;
    if median_s > 0.0 && rate_hz >= 1.0 && coherence >= PHASE_COHERENCE_MIN {
        Ok(rate_hz)
    } else {
        Err(LayoutError::NoRate {
            rate_hz,
            median_s,
            coherence,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tick times at `rate` Hz of model time, each late by `late(k)` s.
    fn ticks(rate: f64, n: usize, late: impl Fn(usize) -> f64) -> Vec<f64> {
        (1..=n).map(|k| k as f64 / rate + late(k)).collect()
    }

    #[test]
    fn a_rate_is_found_through_tick_latency_and_skipped_ticks() {
        // time_scale 10 at 100 Hz: 10 Hz of model time; wake-ups up to 12 ms of model time
        // late, every 50th 80 ms late (its interval 0.18 s, the next 0.02 s), two ticks skipped
        let late = |k: usize| {
            if k % 50 == 7 {
                0.08
            } else {
                0.001 * ((k * 7) % 13) as f64
            }
        };
        let mut times = ticks(10.0, 300, late);
        times.remove(100);
        times.remove(200);
        assert_eq!(steady_rate_hz(&times).unwrap(), 10.0);
        assert_eq!(steady_rate_hz(&ticks(100.0, 1024, |_| 0.0)).unwrap(), 100.0);
    }

    #[test]
    fn a_rate_that_is_not_a_whole_number_of_hz_is_refused() {
        // time_scale 3 at 100 Hz: 33.3 Hz of model time, ticks on a 1-ms step grid
        let times: Vec<f64> = (1..=1024).map(|k| (k * 30) as f64 * 0.001).collect();
        let err = steady_rate_hz(&times).unwrap_err();
        assert!(
            matches!(err, LayoutError::NoRate { rate_hz, .. } if rate_hz == 33.0),
            "{err:?}"
        );
        let still = [5.0, 5.0, 5.0];
        assert!(matches!(
            steady_rate_hz(&still),
            Err(LayoutError::NoRate { .. })
        ));
    }

    #[test]
    fn without_an_ecg_sample_zero_is_the_first_pressure_message() {
        let start = RecordingStart {
            pressure_times_s: ticks(100.0, 64, |_| 0.0),
            ecg: None,
        };
        let layout = Layout::plan(&start).unwrap();
        assert_eq!(layout.start_s, 0.01);
        assert_eq!(layout.signals(), [Signal::ArterialPressure]);
        assert_eq!(layout.annotation_ticks_per_s(), 1000.0);
    }

    #[test]
    fn a_node_recorded_from_its_start_begins_at_ecg_sample_zero() {
        // pressure from the first tick at 0.1 s, the ECG's first block at sample 0
        let start = RecordingStart {
            pressure_times_s: ticks(10.0, 64, |_| 0.002),
            ecg: Some(EcgStart {
                sim_time_s: 0.0,
                first_sample_index: 0,
                sample_rate_hz: 500.0,
            }),
        };
        let layout = Layout::plan(&start).unwrap();
        assert_eq!(layout.start_s, 0.0);
        let ecg = layout.ecg.unwrap();
        assert_eq!((ecg.origin_index, ecg.samples_per_frame), (0, 50));
        assert_eq!(layout.signals(), [Signal::Ecg, Signal::ArterialPressure]);
        assert_eq!(layout.position(Signal::ArterialPressure), Some(1));
        assert_eq!(layout.annotation_ticks_per_s(), 500.0);
    }

    #[test]
    fn an_ecg_that_starts_after_the_pressure_is_invalid_until_its_first_block() {
        // pressure from 12.005 s, the ECG (switched on later) from sample 10000 = 20 s
        let start = RecordingStart {
            pressure_times_s: (0..64).map(|k| 12.005 + k as f64 * 0.01).collect(),
            ecg: Some(EcgStart {
                sim_time_s: 20.0,
                first_sample_index: 10_000,
                sample_rate_hz: 500.0,
            }),
        };
        let layout = Layout::plan(&start).unwrap();
        let ecg = layout.ecg.unwrap();
        // 7.995 s before the ECG: 3998 samples (ceil), sample 0 at 12.004 s
        assert_eq!(ecg.origin_index, 10_000 - 3998);
        assert!(
            (layout.start_s - 12.004).abs() < 1e-12,
            "{}",
            layout.start_s
        );
    }

    #[test]
    fn an_ecg_rate_that_is_no_multiple_of_the_pressures_is_refused_by_both_rates() {
        let start = RecordingStart {
            pressure_times_s: ticks(100.0, 64, |_| 0.0),
            ecg: Some(EcgStart {
                sim_time_s: 0.0,
                first_sample_index: 0,
                sample_rate_hz: 125.0,
            }),
        };
        let err = Layout::plan(&start).unwrap_err();
        assert_eq!(
            err.to_string(),
            "ECG at 125 Hz is not a whole multiple of the frame rate 100 Hz"
        );
        let bad = RecordingStart {
            ecg: Some(EcgStart {
                sample_rate_hz: f64::NAN,
                ..start.ecg.unwrap()
            }),
            ..start
        };
        assert!(matches!(
            Layout::plan(&bad),
            Err(LayoutError::BadEcgRate { .. })
        ));
    }
}
