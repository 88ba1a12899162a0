//! Where each recorded value goes in the record: a state machine fed the recording's
//! messages in file order ([`Reading`]) that pushes samples and annotations into a
//! [`RecordSink`] (the WFDB record writer, the EDF+ writer, both, or a vector in the tests). No
//! I/O of its own.
//!
//! * **Pressure**: each message to the frame nearest its model time. A frame no message
//!   reached (a dropped publication, a skipped tick) is WFDB's invalid sample; a message that
//!   lands on a frame already filled (a tick more than half a period late, followed by one on
//!   time) is left out and counted, never moved.
//! * **ECG**: sample `first_sample_index + k` of a block is record sample `that − origin`; the
//!   samples between two blocks that do not follow on (a dropped publication, the topic
//!   switched off) are invalid, and every R peak a block marks (`r_peak_offsets`) is an `N`
//!   annotation on its sample. Without an ECG, each `heartbeat` is an `N` at 1 ms.
//! * **The end**: a WFDB signal has one rate and one clock, so the record ends, and says why
//!   ([`RecordEnd`]), where the model restarts (pressure time or ECG index going back), where
//!   the ECG's rate changes, or where model time jumps further forward than [`MAX_JUMP_S`]
//!   (only a damaged file does that; filling it would write gigabytes of invalid samples).

use crate::interfaces::Ecg;

use super::layout::{Layout, Signal};

/// The longest stretch of model time filled with invalid samples, s: a day.
pub const MAX_JUMP_S: f64 = 86_400.0;

/// Where the samples and annotations go.
pub trait RecordSink {
    /// Why a sample or annotation could not be taken (the writer's error).
    type Error;
    /// One sample of the signal at `position` (physical units; NaN: invalid).
    fn push(&mut self, position: usize, value: f64) -> Result<(), Self::Error>;
    /// An `N` annotation at `tick` (annotation ticks since sample 0, non-decreasing).
    fn annotate(&mut self, tick: u64) -> Result<(), Self::Error>;
}

/// One decoded message of the recording.
#[derive(Debug, Clone, Copy)]
pub enum Reading<'a> {
    /// `blood_pressure`: model time s, mmHg.
    Pressure { t_s: f64, mmhg: f64 },
    /// `heartbeat`: the beat's model time, s.
    Beat { t_s: f64 },
    /// `ecg`: one block.
    Ecg(&'a Ecg),
}

/// Why the record ends where it does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RecordEnd {
    /// At the recording's end.
    EndOfRecording,
    /// The model restarted (`reset`, `preset`) after reaching `after_s` of model time.
    ModelRestarted { after_s: f64 },
    /// The ECG's rate changed at `at_s` of model time.
    EcgRateChanged { from_hz: f64, to_hz: f64, at_s: f64 },
    /// Model time jumped from `from_s` to `to_s` (more than [`MAX_JUMP_S`]).
    TimeJump { from_s: f64, to_s: f64 },
}

impl std::fmt::Display for RecordEnd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RecordEnd::EndOfRecording => write!(f, "at the end of the recording"),
            RecordEnd::ModelRestarted { after_s } => write!(
                f,
                "where the model restarted (after {after_s} s of model time): the later run is \
                 not in the record"
            ),
            RecordEnd::EcgRateChanged {
                from_hz,
                to_hz,
                at_s,
            } => write!(
                f,
                "where the ECG's rate changed from {from_hz} Hz to {to_hz} Hz (model time \
                 {at_s} s): a WFDB signal has one rate, the rest is not in the record"
            ),
            RecordEnd::TimeJump { from_s, to_s } => write!(
                f,
                "where model time jumps from {from_s} s to {to_s} s (a damaged recording?)"
            ),
        }
    }
}

/// What went into the record besides the samples themselves.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Tally {
    /// Pressure frames no message reached, written invalid.
    pub pressure_missing: u64,
    /// Pressure messages left out: on a frame already filled, before sample 0, or not a finite time.
    pub pressure_left_out: u64,
    /// ECG samples written from the recording.
    pub ecg_samples: u64,
    /// ECG samples the recording lacked, written invalid.
    pub ecg_missing: u64,
}

/// The state of one export.
#[derive(Debug)]
pub struct Assembler {
    layout: Layout,
    pressure_at: usize,
    ecg_at: Option<usize>,
    /// Next pressure frame.
    next_frame: u64,
    last_pressure_s: f64,
    /// Next ECG sample of the record (record numbering).
    next_ecg: u64,
    last_ecg_s: f64,
    /// The last annotation's tick.
    last_tick: Option<u64>,
    tally: Tally,
    end: Option<RecordEnd>,
}

impl Assembler {
    /// An export laid out as `layout`.
    pub fn new(layout: Layout) -> Assembler {
        Assembler {
            pressure_at: layout.position(Signal::ArterialPressure).unwrap_or(0),
            ecg_at: layout.position(Signal::Ecg),
            layout,
            next_frame: 0,
            last_pressure_s: f64::NEG_INFINITY,
            next_ecg: 0,
            last_ecg_s: f64::NEG_INFINITY,
            last_tick: None,
            tally: Tally::default(),
            end: None,
        }
    }

    /// Takes the next message; `Ok(false)` once the record has ended (read no further).
    pub fn take<S: RecordSink>(
        &mut self,
        reading: Reading<'_>,
        sink: &mut S,
    ) -> Result<bool, S::Error> {
        if self.end.is_some() {
            return Ok(false);
        }
        match reading {
            Reading::Pressure { t_s, mmhg } => self.pressure(t_s, mmhg, sink)?,
            Reading::Beat { t_s } if self.layout.ecg.is_none() => self.beat(t_s, sink)?,
            Reading::Beat { .. } => {} // with an ECG, its own R-peak marks are the beats
            Reading::Ecg(block) => self.ecg(block, sink)?,
        }
        Ok(self.end.is_none())
    }

    /// What was written and why the record ends.
    pub fn finish(self) -> (Tally, RecordEnd) {
        (self.tally, self.end.unwrap_or(RecordEnd::EndOfRecording))
    }

    fn pressure<S: RecordSink>(
        &mut self,
        t_s: f64,
        mmhg: f64,
        sink: &mut S,
    ) -> Result<(), S::Error> {
        if !t_s.is_finite() {
            self.tally.pressure_left_out += 1;
            return Ok(());
        }
        if t_s < self.last_pressure_s {
            self.end = Some(RecordEnd::ModelRestarted {
                after_s: self.last_pressure_s,
            });
            return Ok(());
        }
        if self.last_pressure_s.is_finite() && t_s - self.last_pressure_s > MAX_JUMP_S {
            self.end = Some(RecordEnd::TimeJump {
                from_s: self.last_pressure_s,
                to_s: t_s,
            });
            return Ok(());
        }
        self.last_pressure_s = t_s;
        let frame = ((t_s - self.layout.start_s) * self.layout.frame_rate_hz).round();
        if frame < self.next_frame as f64 {
            self.tally.pressure_left_out += 1;
            return Ok(());
        }
        let frame = frame as u64;
        while self.next_frame < frame {
            sink.push(self.pressure_at, f64::NAN)?;
            self.tally.pressure_missing += 1;
            self.next_frame += 1;
        }
        sink.push(self.pressure_at, mmhg)?;
        self.next_frame += 1;
        Ok(())
    }

    fn beat<S: RecordSink>(&mut self, t_s: f64, sink: &mut S) -> Result<(), S::Error> {
        let tick = ((t_s - self.layout.start_s) * self.layout.annotation_ticks_per_s()).round();
        if tick >= 0.0 && self.last_tick.is_none_or(|last| tick as u64 > last) {
            sink.annotate(tick as u64)?;
            self.last_tick = Some(tick as u64);
        }
        Ok(())
    }

    fn ecg<S: RecordSink>(&mut self, block: &Ecg, sink: &mut S) -> Result<(), S::Error> {
        let (Some(layout), Some(at)) = (self.layout.ecg, self.ecg_at) else {
            return Ok(());
        };
        if block.sample_rate_hz != layout.rate_hz {
            self.end = Some(RecordEnd::EcgRateChanged {
                from_hz: layout.rate_hz,
                to_hz: block.sample_rate_hz,
                at_s: block.sim_time_s,
            });
            return Ok(());
        }
        let next_index = layout.origin_index + self.next_ecg;
        if block.first_sample_index < next_index {
            self.end = Some(RecordEnd::ModelRestarted {
                after_s: self.last_ecg_s,
            });
            return Ok(());
        }
        let gap = block.first_sample_index - next_index;
        if gap as f64 > MAX_JUMP_S * layout.rate_hz {
            self.end = Some(RecordEnd::TimeJump {
                from_s: self.last_ecg_s,
                to_s: block.sim_time_s,
            });
            return Ok(());
        }
        for _ in 0..gap {
            sink.push(at, f64::NAN)?;
        }
        self.tally.ecg_missing += gap;
        let first = block.first_sample_index - layout.origin_index;
        for &mv in &block.samples_mv {
            sink.push(at, mv)?;
        }
        let len = block.samples_mv.len() as u64;
        self.tally.ecg_samples += len;
        self.next_ecg = first + len;
        self.last_ecg_s = block.sim_time_s + len.saturating_sub(1) as f64 / layout.rate_hz;
        for &offset in &block.r_peak_offsets {
            let tick = first + u64::from(offset);
            // A mark past the block or out of order (a damaged message) is no beat.
            if u64::from(offset) < len && self.last_tick.is_none_or(|last| tick > last) {
                sink.annotate(tick)?;
                self.last_tick = Some(tick);
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::record::export_waveforms::layout::EcgLayout;

    /// The pushes and annotations, as the writer would get them.
    #[derive(Debug, Default)]
    struct Collected {
        samples: [Vec<f64>; 2],
        ticks: Vec<u64>,
    }

    impl RecordSink for Collected {
        type Error = std::convert::Infallible;
        fn push(&mut self, position: usize, value: f64) -> Result<(), Self::Error> {
            self.samples[position].push(value);
            Ok(())
        }
        fn annotate(&mut self, tick: u64) -> Result<(), Self::Error> {
            self.ticks.push(tick);
            Ok(())
        }
    }

    fn pressure_only() -> Layout {
        Layout {
            frame_rate_hz: 10.0,
            start_s: 0.1,
            ecg: None,
        }
    }

    fn with_ecg() -> Layout {
        Layout {
            frame_rate_hz: 10.0,
            start_s: 0.0,
            ecg: Some(EcgLayout {
                rate_hz: 100.0,
                origin_index: 0,
                samples_per_frame: 10,
            }),
        }
    }

    fn block(first: u64, n: usize, peaks: &[u32], rate_hz: f64) -> Ecg {
        Ecg {
            sim_time_s: first as f64 / rate_hz,
            first_sample_index: first,
            sample_rate_hz: rate_hz,
            samples_mv: (0..n).map(|k| (first + k as u64) as f64 * 0.001).collect(),
            r_peak_offsets: peaks.to_vec(),
            r_peak_beat_indices: (0..peaks.len() as u64).collect(),
            ..Ecg::default()
        }
    }

    fn feed(layout: Layout, readings: &[Reading<'_>]) -> (Collected, Tally, RecordEnd) {
        let mut a = Assembler::new(layout);
        let mut out = Collected::default();
        for r in readings {
            if !a.take(*r, &mut out).unwrap() {
                break;
            }
        }
        let (tally, end) = a.finish();
        (out, tally, end)
    }

    fn p(t_s: f64, mmhg: f64) -> Reading<'static> {
        Reading::Pressure { t_s, mmhg }
    }

    #[test]
    fn late_ticks_keep_their_frame_a_dropped_one_is_invalid_and_a_collision_is_left_out() {
        let readings = [
            p(0.1, 1.0),
            p(0.2 + 0.03, 2.0), // late, still nearest frame 1
            p(0.4, 4.0),        // frame 2 dropped
            p(0.5 + 0.06, 5.0), // over half a period late: frame 5's place
            p(0.6, 6.0),        // on time, frame 5 already filled: left out
            p(0.7, 7.0),
        ];
        let (out, tally, end) = feed(pressure_only(), &readings);
        let got: Vec<String> = out.samples[0].iter().map(|v| format!("{v}")).collect();
        assert_eq!(got, ["1", "2", "NaN", "4", "NaN", "5", "7"]);
        assert_eq!(tally.pressure_missing, 2);
        assert_eq!(tally.pressure_left_out, 1);
        assert_eq!(end, RecordEnd::EndOfRecording);
    }

    #[test]
    fn without_an_ecg_beats_are_annotated_at_one_millisecond() {
        let readings = [
            p(0.1, 1.0),
            Reading::Beat { t_s: 0.05 }, // before sample 0
            Reading::Beat { t_s: 0.8234 },
            Reading::Beat { t_s: 1.6 },
        ];
        let (out, _, _) = feed(pressure_only(), &readings);
        assert_eq!(out.ticks, [723, 1500]);
    }

    #[test]
    fn ecg_blocks_follow_on_a_lost_one_is_invalid_and_r_peaks_are_annotated_at_their_samples() {
        let (b0, b1, b3) = (
            block(0, 10, &[3], 100.0),
            block(10, 10, &[], 100.0),
            block(30, 10, &[0, 9], 100.0), // block 2 lost
        );
        let readings = [
            p(0.1, 1.0),
            Reading::Ecg(&b0),
            Reading::Beat { t_s: 0.5 }, // ignored: the ECG marks the beats
            Reading::Ecg(&b1),
            Reading::Ecg(&b3),
        ];
        let (out, tally, end) = feed(with_ecg(), &readings);
        let ecg = &out.samples[0];
        assert_eq!(ecg.len(), 40);
        assert!(ecg[..20]
            .iter()
            .enumerate()
            .all(|(i, v)| *v == i as f64 * 0.001));
        assert!(ecg[20..30].iter().all(|v| v.is_nan()));
        assert_eq!(ecg[30], 30.0 * 0.001);
        assert_eq!(out.ticks, [3, 30, 39]);
        let pressure: Vec<String> = out.samples[1].iter().map(|v| format!("{v}")).collect();
        assert_eq!(
            pressure,
            ["NaN", "1"],
            "frame 0 (model time 0) had no message"
        );
        assert_eq!((tally.ecg_samples, tally.ecg_missing), (30, 10));
        assert_eq!(end, RecordEnd::EndOfRecording);
    }

    #[test]
    fn the_record_ends_where_the_model_restarts_or_the_ecg_rate_changes() {
        let (b0, again) = (block(0, 10, &[], 100.0), block(0, 10, &[], 100.0));
        let readings = [
            Reading::Ecg(&b0),
            p(0.1, 1.0),
            p(0.2, 2.0),
            p(0.1, 9.0),
            p(0.2, 9.0),
        ];
        let (out, _, end) = feed(with_ecg(), &readings);
        assert_eq!(end, RecordEnd::ModelRestarted { after_s: 0.2 });
        assert_eq!(out.samples[1].len(), 3, "nothing of the new run");
        let (_, _, end) = feed(with_ecg(), &[Reading::Ecg(&b0), Reading::Ecg(&again)]);
        assert_eq!(end, RecordEnd::ModelRestarted { after_s: 0.09 });
        let faster = block(10, 20, &[], 200.0);
        let (out, _, end) = feed(with_ecg(), &[Reading::Ecg(&b0), Reading::Ecg(&faster)]);
        assert_eq!(
            end,
            RecordEnd::EcgRateChanged {
                from_hz: 100.0,
                to_hz: 200.0,
                at_s: 0.05
            }
        );
        assert_eq!(out.samples[0].len(), 10);
        assert!(end.to_string().contains("from 100 Hz to 200 Hz"), "{end}");
    }

    #[test]
    fn a_damaged_time_jump_ends_the_record_instead_of_filling_it() {
        let readings = [p(0.1, 1.0), p(1e12, 2.0), p(f64::NAN, 3.0)];
        let (out, _, end) = feed(pressure_only(), &readings);
        assert_eq!(
            end,
            RecordEnd::TimeJump {
                from_s: 0.1,
                to_s: 1e12
            }
        );
        assert_eq!(out.samples[0].len(), 1);
        let (_, tally, _) = feed(pressure_only(), &[p(0.1, 1.0), p(f64::NAN, 3.0)]);
        assert_eq!(tally.pressure_left_out, 1);
    }
}
