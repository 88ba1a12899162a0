//! One faster-than-real-time run: discard the transient, hand every beat after it and, if
//! asked, samples of every signal at a fixed rate to a [`RunSink`] as they are made (a file
//! writer streams them in bounded memory; [`run`] keeps them).

use std::ops::ControlFlow;

use crate::model::{Beat, ModelError, Params, Sample, Simulation};

use super::BatchError;

/// What to run.
#[derive(Debug, Clone)]
pub struct RunSpec {
    /// Model parameters (validated when the run starts).
    pub params: Params,
    /// Delay-noise seed.
    pub seed: u64,
    /// Simulated time to run, s, transient included.
    pub duration_s: f64,
    /// Initial stretch whose beats and samples are discarded, s (the paper uses 500 s).
    pub transient_s: f64,
    /// Rate of kept samples, Hz of simulated time; `None` keeps none. Rounded to a whole number
    /// of steps per sample.
    pub sample_rate_hz: Option<f64>,
}

/// What a run produced (after the transient).
#[derive(Debug, Clone, Default)]
pub struct RunOutput {
    /// Every beat with `t_s ≥ transient_s`.
    pub beats: Vec<Beat>,
    /// Samples at the requested rate with `t_s ≥ transient_s`.
    pub samples: Vec<Sample>,
    /// Integration steps taken.
    pub steps: u64,
}

/// Longest batch run, simulated s (about 116 days). What a run holds in memory no longer
/// grows with its length (beats and samples stream to their files), so the bound is the time
/// it takes: at the speed the README reports (~6000 simulated s per CPU s) this is about half
/// an hour of one core, 10^4 times the paper's 1000 s runs; its beats.csv is about 2 GB. Step
/// counts (≤ 10^13 at the smallest step) and beat times (f64, 2 ns resolution at 10^7 s) stay
/// exact far beyond it.
pub const MAX_DURATION_S: f64 = 1e7;

/// Shortest batch run, simulated s: a heart period is about 0.9 s, so a shorter run has no
/// beat to report.
pub const MIN_DURATION_S: f64 = 1.0;

/// Lowest sample rate, Hz: one sample per 1000 s.
pub const MIN_SAMPLE_RATE_HZ: f64 = 1e-3;

/// Highest sample rate, Hz: one sample per step at the smallest step the model accepts
/// (1 µs); a run refuses more than one sample per its own step.
pub const MAX_SAMPLE_RATE_HZ: f64 = 1e6;

/// Beats reserved up front at most: a run's expected beat count is only a guess, and a huge
/// reservation would fail before the first step.
const MAX_RESERVED_BEATS: usize = 1 << 16;

impl RunSpec {
    /// Checks the run's own numbers (the model checks its parameters).
    pub fn check(&self) -> Result<(), BatchError> {
        BatchError::check_range(
            "duration_s",
            self.duration_s,
            (MIN_DURATION_S, MAX_DURATION_S),
            false,
        )?;
        BatchError::check_range(
            "transient_s",
            self.transient_s,
            (0.0, MAX_DURATION_S),
            false,
        )?;
        if self.transient_s >= self.duration_s {
            return Err(BatchError::Invalid(format!(
                "transient_s = {} s leaves nothing of duration_s = {} s",
                self.transient_s, self.duration_s
            )));
        }
        if let Some(rate) = self.sample_rate_hz {
            // at most one sample per step
            let max = (1.0 / self.params.step_s).min(MAX_SAMPLE_RATE_HZ);
            BatchError::check_range("sample_rate_hz", rate, (MIN_SAMPLE_RATE_HZ, max), false)?;
        }
        Ok(())
    }

    /// Steps between kept samples.
    pub fn sample_stride(&self) -> Option<u64> {
        self.sample_rate_hz
            .map(|rate| ((1.0 / (rate * self.params.step_s)).round() as u64).max(1))
    }
}

/// How often (simulated seconds) a run reports progress ([`RunSink::progress`]).
pub const PROGRESS_EVERY_S: f64 = 10.0;

/// Where a run's beats and samples go as they are made: a file writer streams them, a
/// [`RunOutput`] keeps them.
pub trait RunSink {
    /// A beat after the transient.
    fn beat(&mut self, beat: &Beat) -> Result<(), BatchError>;
    /// A sample after the transient, at the spec's rate.
    fn sample(&mut self, sample: &Sample) -> Result<(), BatchError>;
    /// Called every [`PROGRESS_EVERY_S`] of simulated time with the time reached, s;
    /// `Break` ends the run there (an interrupt), with everything before it delivered.
    fn progress(&mut self, t_s: f64) -> Result<ControlFlow<()>, BatchError> {
        let _ = t_s;
        Ok(ControlFlow::Continue(()))
    }
    /// Called after every integration step (transient included) with the simulation and the
    /// beat that step returned: what a recorder of the model's state between samples (the ECG)
    /// needs. Does nothing by default.
    fn step(&mut self, sim: &Simulation, beat: Option<&Beat>) -> Result<(), BatchError> {
        let _ = (sim, beat);
        Ok(())
    }
}

impl RunSink for RunOutput {
    fn beat(&mut self, beat: &Beat) -> Result<(), BatchError> {
        self.beats.push(*beat);
        Ok(())
    }

    fn sample(&mut self, sample: &Sample) -> Result<(), BatchError> {
        self.samples.push(*sample);
        Ok(())
    }
}

/// How a streamed run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    /// Integration steps taken.
    pub steps: u64,
    /// Simulated time reached, s.
    pub t_s: f64,
    /// Whether the sink stopped the run before `duration_s`.
    pub stopped_early: bool,
}

/// Runs `spec`, handing every beat and sample after the transient to `sink` as it is made.
pub fn run_into(spec: &RunSpec, sink: &mut dyn RunSink) -> Result<RunEnd, BatchError> {
    spec.check()?;
    let mut sim = Simulation::new(spec.params.clone(), spec.seed)?;
    let total_steps = (spec.duration_s / spec.params.step_s).round() as u64;
    let transient_steps = (spec.transient_s / spec.params.step_s).round() as u64;
    let stride = spec.sample_stride();
    let progress_stride = ((PROGRESS_EVERY_S / spec.params.step_s).round() as u64).max(1);
    let mut stopped_early = false;
    while sim.steps() < total_steps {
        let beat = sim.step()?;
        sink.step(&sim, beat.as_ref())?;
        if let Some(beat) = beat {
            if beat.t_s >= spec.transient_s {
                sink.beat(&beat)?;
            }
        }
        let n = sim.steps();
        if let Some(stride) = stride {
            if n >= transient_steps && n % stride == 0 {
                sink.sample(&sim.sample())?;
            }
        }
        if n % progress_stride == 0 && sink.progress(sim.time_s())?.is_break() {
            stopped_early = sim.steps() < total_steps;
            break;
        }
    }
    Ok(RunEnd {
        steps: sim.steps(),
        t_s: sim.time_s(),
        stopped_early,
    })
}

/// What [`run_observed`] shows the simulation after every step, with the beat that step
/// returned (transient included): the ECG recorder is one.
pub type StepObserver<'a> = dyn FnMut(&Simulation, Option<&Beat>) -> Result<(), BatchError> + 'a;

/// Runs `spec` and keeps everything it makes, calling `progress(t_s)` every
/// [`PROGRESS_EVERY_S`] of simulated time. For runs whose length the caller bounds (the
/// reproduction's); `simulate` streams with [`run_into`].
pub fn run(spec: &RunSpec, progress: &mut dyn FnMut(f64)) -> Result<RunOutput, BatchError> {
    run_observed(spec, progress, &mut |_, _| Ok(()))
}

/// [`run`], with `observer` called after every step.
pub fn run_observed(
    spec: &RunSpec,
    progress: &mut dyn FnMut(f64),
    observer: &mut StepObserver<'_>,
) -> Result<RunOutput, BatchError> {
    struct Keep<'a, 'b> {
        out: RunOutput,
        progress: &'a mut dyn FnMut(f64),
        observer: &'a mut StepObserver<'b>,
    }
    impl RunSink for Keep<'_, '_> {
        fn step(&mut self, sim: &Simulation, beat: Option<&Beat>) -> Result<(), BatchError> {
            (self.observer)(sim, beat)
        }
        fn beat(&mut self, beat: &Beat) -> Result<(), BatchError> {
            self.out.beat(beat)
        }
        fn sample(&mut self, sample: &Sample) -> Result<(), BatchError> {
            self.out.sample(sample)
        }
        fn progress(&mut self, t_s: f64) -> Result<ControlFlow<()>, BatchError> {
            (self.progress)(t_s);
            Ok(ControlFlow::Continue(()))
        }
    }
    spec.check()?;
    let expected_beats = ((spec.duration_s - spec.transient_s) / 0.4) as usize;
    let mut keep = Keep {
        out: RunOutput {
            beats: Vec::with_capacity(expected_beats.min(MAX_RESERVED_BEATS)),
            ..RunOutput::default()
        },
        progress,
        observer,
    };
    let end = run_into(spec, &mut keep)?;
    keep.out.steps = end.steps;
    Ok(keep.out)
}

/// The RR intervals of a run after its transient, s: what sweeps and histograms use.
pub fn rr_intervals(
    params: &Params,
    seed: u64,
    duration_s: f64,
    transient_s: f64,
) -> Result<Vec<f64>, ModelError> {
    let mut sim = match Simulation::new(params.clone(), seed) {
        Ok(sim) => sim,
        Err(_) => return Ok(Vec::new()),
    };
    let total_steps = (duration_s / params.step_s).round() as u64;
    let expected = ((duration_s - transient_s).max(0.0) / 0.4) as usize;
    let mut rr = Vec::with_capacity(expected.min(MAX_RESERVED_BEATS));
    while sim.steps() < total_steps {
        if let Some(beat) = sim.step()? {
            if beat.t_s >= transient_s {
                rr.push(beat.rr_interval_s);
            }
        }
    }
    Ok(rr)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> RunSpec {
        RunSpec {
            params: Params::default(),
            seed: 1,
            duration_s: 60.0,
            transient_s: 20.0,
            sample_rate_hz: Some(50.0),
        }
    }

    #[test]
    fn only_beats_and_samples_after_the_transient_are_kept() {
        let mut calls = 0;
        let out = run(&spec(), &mut |_| calls += 1).unwrap();
        assert!(out.beats.iter().all(|b| b.t_s >= 20.0));
        assert!(
            out.beats.len() > 35 && out.beats.len() < 50,
            "{}",
            out.beats.len()
        );
        // 40 s at 50 Hz, both ends included
        assert_eq!(out.samples.len(), 2001);
        assert!((out.samples[0].t_s - 20.0).abs() < 1e-9);
        assert!(out
            .samples
            .windows(2)
            .all(|w| (w[1].t_s - w[0].t_s - 0.02).abs() < 1e-9));
        assert_eq!(out.steps, 60_000);
        assert_eq!(calls, 6);
    }

    #[test]
    fn nonsense_runs_are_refused_before_running() {
        let bad = [
            RunSpec {
                duration_s: -1.0,
                ..spec()
            },
            RunSpec {
                transient_s: 100.0,
                ..spec()
            },
            RunSpec {
                sample_rate_hz: Some(5000.0),
                ..spec()
            },
        ];
        for s in bad {
            assert!(matches!(
                run(&s, &mut |_| {}),
                Err(BatchError::Invalid(_) | BatchError::OutOfRange { .. })
            ));
        }
        for duration_s in [-1.0, 0.0, 1e-300, 1e12, 1e308, f64::NAN, f64::INFINITY] {
            let s = RunSpec {
                duration_s,
                ..spec()
            };
            assert!(
                matches!(
                    run(&s, &mut |_| {}),
                    Err(BatchError::OutOfRange {
                        name: "duration_s",
                        ..
                    })
                ),
                "{duration_s}"
            );
        }
    }

    /// Keeps beats and stops after `stop_after` progress calls.
    struct StopAfter {
        out: RunOutput,
        stop_after: usize,
        calls: usize,
    }

    impl RunSink for StopAfter {
        fn beat(&mut self, beat: &Beat) -> Result<(), BatchError> {
            self.out.beat(beat)
        }
        fn sample(&mut self, sample: &Sample) -> Result<(), BatchError> {
            self.out.sample(sample)
        }
        fn progress(&mut self, _t_s: f64) -> Result<ControlFlow<()>, BatchError> {
            self.calls += 1;
            Ok(if self.calls >= self.stop_after {
                ControlFlow::Break(())
            } else {
                ControlFlow::Continue(())
            })
        }
    }

    #[test]
    fn a_sink_that_stops_the_run_gets_the_full_runs_beats_up_to_then() {
        let full = run(&spec(), &mut |_| {}).unwrap();
        let mut sink = StopAfter {
            out: RunOutput::default(),
            stop_after: 4,
            calls: 0,
        };
        let end = run_into(&spec(), &mut sink).unwrap();
        assert!(end.stopped_early);
        assert_eq!(end.steps, 40_000, "stopped at the fourth 10 s report");
        let n = sink.out.beats.len();
        assert!(n > 5, "{n} beats between 20 and 40 s");
        assert_eq!(sink.out.beats[..], full.beats[..n]);
        assert!(full.beats[n].t_s > 40.0 - 1e-9);
        assert_eq!(sink.out.samples[..], full.samples[..sink.out.samples.len()]);
    }

    #[test]
    fn rr_intervals_match_the_beats_of_a_full_run() {
        let s = spec();
        let out = run(&s, &mut |_| {}).unwrap();
        let rr = rr_intervals(&s.params, s.seed, s.duration_s, s.transient_s).unwrap();
        let from_beats: Vec<f64> = out.beats.iter().map(|b| b.rr_interval_s).collect();
        assert_eq!(rr, from_beats);
    }
}
