//! One faster-than-real-time run: discard the transient, keep every beat after it and, if asked,
//! samples of every signal at a fixed rate.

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

impl RunSpec {
    /// Checks the run's own numbers (the model checks its parameters).
    pub fn check(&self) -> Result<(), BatchError> {
        if !(self.duration_s.is_finite() && self.duration_s > 0.0) {
            return Err(BatchError::Invalid(format!(
                "duration_s = {} must be a positive number of seconds",
                self.duration_s
            )));
        }
        if !(self.transient_s.is_finite() && self.transient_s >= 0.0) {
            return Err(BatchError::Invalid(format!(
                "transient_s = {} must be ≥ 0 s",
                self.transient_s
            )));
        }
        if self.transient_s >= self.duration_s {
            return Err(BatchError::Invalid(format!(
                "transient_s = {} s leaves nothing of duration_s = {} s",
                self.transient_s, self.duration_s
            )));
        }
        if let Some(rate) = self.sample_rate_hz {
            let max = 1.0 / self.params.step_s;
            if !(rate.is_finite() && rate > 0.0 && rate <= max) {
                return Err(BatchError::Invalid(format!(
                    "sample_rate_hz = {rate} must be in (0, {max}] (one sample per step at most)"
                )));
            }
        }
        Ok(())
    }

    /// Steps between kept samples.
    pub fn sample_stride(&self) -> Option<u64> {
        self.sample_rate_hz
            .map(|rate| ((1.0 / (rate * self.params.step_s)).round() as u64).max(1))
    }
}

/// How often (simulated seconds) [`run`] reports progress.
pub const PROGRESS_EVERY_S: f64 = 10.0;

/// Runs `spec`, calling `progress(t_s)` every [`PROGRESS_EVERY_S`] of simulated time.
pub fn run(spec: &RunSpec, progress: &mut dyn FnMut(f64)) -> Result<RunOutput, BatchError> {
    run_observed(spec, progress, &mut |_, _| Ok(()))
}

/// What [`run_observed`] shows the simulation after every step, with the beat that step
/// returned (transient included): the ECG recorder is one.
pub type StepObserver<'a> = dyn FnMut(&Simulation, Option<&Beat>) -> Result<(), BatchError> + 'a;

/// [`run`], with `observer` called after every step.
pub fn run_observed(
    spec: &RunSpec,
    progress: &mut dyn FnMut(f64),
    observer: &mut StepObserver<'_>,
) -> Result<RunOutput, BatchError> {
    spec.check()?;
    let mut sim = Simulation::new(spec.params.clone(), spec.seed)?;
    let total_steps = (spec.duration_s / spec.params.step_s).round() as u64;
    let transient_steps = (spec.transient_s / spec.params.step_s).round() as u64;
    let stride = spec.sample_stride();
    let progress_stride = ((PROGRESS_EVERY_S / spec.params.step_s).round() as u64).max(1);
    let expected_beats = ((spec.duration_s - spec.transient_s) / 0.4) as usize;
    let mut out = RunOutput {
        beats: Vec::with_capacity(expected_beats),
        samples: Vec::with_capacity(
            stride.map_or(0, |s| ((total_steps - transient_steps) / s + 1) as usize),
        ),
        steps: 0,
    };
    while sim.steps() < total_steps {
        let beat = sim.step()?;
        observer(&sim, beat.as_ref())?;
        if let Some(beat) = beat {
            if beat.t_s >= spec.transient_s {
                out.beats.push(beat);
            }
        }
        let n = sim.steps();
        if let Some(stride) = stride {
            if n >= transient_steps && n % stride == 0 {
                out.samples.push(sim.sample());
            }
        }
        if n % progress_stride == 0 {
            progress(sim.time_s());
        }
    }
    out.steps = sim.steps();
    Ok(out)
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
    let mut rr = Vec::with_capacity(((duration_s - transient_s).max(0.0) / 0.4) as usize);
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
            assert!(matches!(run(&s, &mut |_| {}), Err(BatchError::Invalid(_))));
        }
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
