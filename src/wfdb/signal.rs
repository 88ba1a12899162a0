//! Samples in format 16: each a 16-bit two's-complement amplitude, least significant byte
//! first; signals of one file interleaved frame by frame, `samples_per_frame` samples of each
//! signal per frame, in signal order (`signal(5)`, `header(5)`).

use std::collections::VecDeque;

/// The WFDB "invalid sample" value in format 16 (`-32768`): never written for a real value.
pub const INVALID_ADU: i16 = i16::MIN;
/// The largest magnitude written for a value; beyond it samples are clipped (and counted).
pub const MAX_ADU: i32 = i16::MAX as i32;

/// A physical value in ADC units: `round(value·gain) + baseline`, clipped to ±32767. Returns
/// the units and whether the value was clipped (a NaN becomes [`INVALID_ADU`], counted too).
pub fn to_adu(value: f64, gain: f64, baseline: i32) -> (i16, bool) {
    if value.is_nan() {
        return (INVALID_ADU, true);
    }
    let adu = (value * gain).round() + baseline as f64;
    if adu > MAX_ADU as f64 {
        (MAX_ADU as i16, true)
    } else if adu < -(MAX_ADU as f64) {
        (-MAX_ADU as i16, true)
    } else {
        (adu as i16, false)
    }
}

/// What the header needs to know about one signal once it is written.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct SignalTally {
    /// The first sample, ADC units (the header's "initial value").
    pub initial: i16,
    /// 16-bit signed checksum: the sum of every sample, wrapping.
    pub checksum: i16,
    /// Samples written.
    pub samples: u64,
    /// Samples clipped to the format's range (or NaN).
    pub clipped: u64,
}

/// Interleaves samples of several signals into format-16 frames as soon as a whole frame of
/// every signal is there (signals may arrive at different times: the ECG runs behind the model).
#[derive(Debug, Clone)]
pub struct FrameEncoder {
    samples_per_frame: Vec<usize>,
    pending: Vec<VecDeque<i16>>,
    tallies: Vec<SignalTally>,
    frames: u64,
}

impl FrameEncoder {
    /// An encoder for signals with these samples per frame (each ≥ 1).
    pub fn new(samples_per_frame: &[usize]) -> FrameEncoder {
        FrameEncoder {
            samples_per_frame: samples_per_frame.to_vec(),
            pending: samples_per_frame
                .iter()
                .map(|&n| VecDeque::with_capacity(4 * n))
                .collect(),
            tallies: vec![SignalTally::default(); samples_per_frame.len()],
            frames: 0,
        }
    }

    /// Queues one sample of `signal` (ADC units).
    pub fn push(&mut self, signal: usize, adu: i16, clipped: bool) {
        let tally = &mut self.tallies[signal];
        if tally.samples == 0 {
            tally.initial = adu;
        }
        tally.checksum = tally.checksum.wrapping_add(adu);
        tally.samples += 1;
        tally.clipped += u64::from(clipped);
        self.pending[signal].push_back(adu);
    }

    /// Appends every complete frame to `out` (little-endian bytes).
    pub fn drain_frames(&mut self, out: &mut Vec<u8>) {
        while self
            .pending
            .iter()
            .zip(&self.samples_per_frame)
            .all(|(queue, &n)| queue.len() >= n)
        {
            for (queue, &n) in self.pending.iter_mut().zip(&self.samples_per_frame) {
                for adu in queue.drain(..n) {
                    out.extend_from_slice(&adu.to_le_bytes());
                }
            }
            self.frames += 1;
        }
    }

    /// Complete frames written so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Per-signal tallies over the samples that made it into frames: samples still queued
    /// (an incomplete last frame) are subtracted from the checksum.
    pub fn tallies(&self) -> Vec<SignalTally> {
        self.tallies
            .iter()
            .zip(&self.pending)
            .map(|(tally, queue)| {
                let dropped = queue.iter().fold(0i16, |sum, &a| sum.wrapping_add(a));
                SignalTally {
                    checksum: tally.checksum.wrapping_sub(dropped),
                    samples: tally.samples - queue.len() as u64,
                    ..*tally
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_to_the_nearest_unit_and_clip_at_the_formats_range() {
        assert_eq!(to_adu(1.2345, 1000.0, 0), (1235, false));
        assert_eq!(to_adu(-0.0004, 1000.0, 0), (0, false));
        assert_eq!(to_adu(120.0, 100.0, -25000), (-13000, false));
        assert_eq!(to_adu(40.0, 1000.0, 0), (32767, true));
        assert_eq!(to_adu(-40.0, 1000.0, 0), (-32767, true));
        assert_eq!(to_adu(f64::NAN, 1000.0, 0), (INVALID_ADU, true));
    }

    #[test]
    fn frames_interleave_each_signals_samples_and_wait_for_the_slow_one() {
        let mut enc = FrameEncoder::new(&[2, 1]);
        let mut out = Vec::new();
        for a in [1, 2, 3, 4] {
            enc.push(0, a, false);
        }
        enc.drain_frames(&mut out);
        assert!(out.is_empty(), "the second signal has no sample yet");
        enc.push(1, -1, false);
        enc.push(1, 300, false);
        enc.push(1, 7, false);
        enc.drain_frames(&mut out);
        let words: Vec<i16> = out
            .chunks(2)
            .map(|b| i16::from_le_bytes([b[0], b[1]]))
            .collect();
        assert_eq!(words, [1, 2, -1, 3, 4, 300]);
        assert_eq!(enc.frames(), 2);
        let tallies = enc.tallies();
        assert_eq!((tallies[0].checksum, tallies[0].samples), (10, 4));
        // the third sample of signal 1 is in no frame: not counted
        assert_eq!((tallies[1].checksum, tallies[1].samples), (299, 2));
        assert_eq!(tallies[1].initial, -1);
    }
}
