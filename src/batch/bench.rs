//! The speed benchmark behind `sh_cardio bench` (and the figures in the README): simulated
//! seconds per CPU second of one model instance, and the wall time of the paper's full θ_cNa
//! sweep on all cores. Measurements, not assertions: machines here are shared and noisy.

use std::time::Instant;

use crate::model::{NoiseMode, Params, Simulation};

use super::sweep::{self, Points, SweepSpec};
use super::BatchError;

/// CPU time consumed by the calling thread, s (`CLOCK_THREAD_CPUTIME_ID`): unlike wall time it
/// does not count time the scheduler gave to other processes.
pub fn thread_cpu_time_s() -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes one timespec through a valid pointer.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    if rc != 0 {
        return f64::NAN;
    }
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

/// One single-instance measurement.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedFigure {
    /// What was run.
    pub label: String,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// CPU time of the stepping thread, s.
    pub cpu_s: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Beats seen (a sanity check that the run did what it says).
    pub beats: u64,
}

impl SpeedFigure {
    /// Simulated seconds per CPU second.
    pub fn speed(&self) -> f64 {
        self.simulated_s / self.cpu_s
    }
}

/// Longest single-instance case, simulated s: about three minutes of one core each at the
/// measured speed (four cases run), 500 times the default 2000 s.
pub const MAX_DURATION_S: f64 = 1e6;

/// Steps one instance for `simulated_s` and times it.
pub fn measure_instance(
    label: &str,
    params: &Params,
    seed: u64,
    simulated_s: f64,
) -> Result<SpeedFigure, BatchError> {
    BatchError::check_range(
        "duration_s",
        simulated_s,
        (super::run::MIN_DURATION_S, MAX_DURATION_S),
        false,
    )?;
    let mut sim = Simulation::new(params.clone(), seed)?;
    let steps = (simulated_s / params.step_s).round() as u64;
    let wall = Instant::now();
    let cpu = thread_cpu_time_s();
    for _ in 0..steps {
        sim.step()?;
    }
    Ok(SpeedFigure {
        label: label.to_owned(),
        simulated_s,
        cpu_s: thread_cpu_time_s() - cpu,
        wall_s: wall.elapsed().as_secs_f64(),
        beats: sim.beats(),
    })
}

/// The single-instance cases the README reports: deterministic, and stochastic delays per beat
/// and per step (θ = 1.65 ± 1 s, the paper's high-noise regular case).
pub fn instance_cases() -> Vec<(String, Params)> {
    let base = Params::default();
    let noisy = |mode: NoiseMode| Params {
        xi_cna_s: 1.0,
        xi_vna_s: 1.0,
        noise_mode: mode,
        ..base.clone()
    };
    vec![
        ("deterministic, θ = 1.65/1.65 s".into(), base.clone()),
        (
            "stochastic per beat, 1.65 ± 1 s".into(),
            noisy(NoiseMode::PerBeat),
        ),
        (
            "stochastic per step, 1.65 ± 1 s".into(),
            noisy(NoiseMode::PerStep),
        ),
        (
            "oscillating, θ_cNa = 3 s".into(),
            Params {
                theta_cna_s: 3.0,
                ..base
            },
        ),
    ]
}

/// The sweep the README's speed goal names: θ_cNa from 0 to 4 s in `step_s` steps, 1000 s each with
/// a 500 s transient, at θ_vNa = 1.65 s.
pub fn full_sweep_spec(step_s: f64) -> SweepSpec {
    SweepSpec {
        base: Params::default(),
        seed: 1,
        param: "theta_cna_s".into(),
        from: 0.0,
        to: 4.0,
        step: step_s,
        duration_s: 1000.0,
        transient_s: 500.0,
        points: Points::All,
    }
}

/// Wall time of a sweep on the current rayon pool, s, and the simulated seconds it covered.
pub fn measure_sweep(
    spec: &SweepSpec,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<(f64, f64), BatchError> {
    let started = Instant::now();
    let points = sweep::sweep(spec, progress)?;
    let wall_s = started.elapsed().as_secs_f64();
    Ok((wall_s, points.len() as f64 * spec.duration_s))
}

/// The ECG synthesiser's cost against the model's, for the same simulated time.
#[derive(Debug, Clone, PartialEq)]
pub struct EcgCostFigure {
    /// What was run.
    pub label: String,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// CPU time of the model's steps alone, s.
    pub model_cpu_s: f64,
    /// CPU time of the synthesiser alone, fed the same beats as a driver does, s.
    pub ecg_cpu_s: f64,
    /// Model steps between the calls that take the samples (10: `simulate`; 50: the node's
    /// default 50-ms `ecg` blocks).
    pub steps_per_call: u64,
    /// Samples produced.
    pub samples: u64,
}

impl EcgCostFigure {
    /// The synthesiser's cost as a share of the model's, %.
    pub fn percent_of_model(&self) -> f64 {
        100.0 * self.ecg_cpu_s / self.model_cpu_s
    }
}

/// Steps the model for `simulated_s` (timed), then runs the synthesiser over its beats with
/// the calls a driver makes (timed on its own): the samples taken every `steps_per_call` steps
/// (≥ 1), each beat pushed before the call that follows it.
pub fn measure_ecg(
    label: &str,
    params: &Params,
    config: crate::ecg::EcgConfig,
    simulated_s: f64,
    steps_per_call: u64,
) -> Result<EcgCostFigure, BatchError> {
    use crate::ecg::{EcgSynthesiser, Respiration};
    let steps_per_call = steps_per_call.max(1);
    let mut sim = Simulation::new(params.clone(), 1)?;
    let steps = (simulated_s / params.step_s).round() as u64;
    let mut beats = Vec::with_capacity((simulated_s / 0.3) as usize);
    let cpu = thread_cpu_time_s();
    for _ in 0..steps {
        if let Some(beat) = sim.step()? {
            beats.push(crate::ecg::EcgBeat::from(&beat));
        }
    }
    let model_cpu_s = thread_cpu_time_s() - cpu;
    let mut ecg = EcgSynthesiser::new(config, 1, Respiration::of(params))?;
    let (mut samples, mut sum) = (0u64, 0.0);
    let mut next = beats.iter().peekable();
    // the calls alone (a division per step to find them would cost more than the samples)
    let calls = (1..=steps.div_ceil(steps_per_call)).map(|c| (c * steps_per_call).min(steps));
    let cpu = thread_cpu_time_s();
    for k in calls {
        let now = k as f64 * params.step_s;
        while let Some(beat) = next.next_if(|b| b.t_s <= now) {
            ecg.push_beat(*beat)?;
        }
        for sample in ecg.ready(now) {
            samples += 1;
            sum += sample.ecg_mv;
        }
    }
    let ecg_cpu_s = thread_cpu_time_s() - cpu;
    std::hint::black_box(sum);
    Ok(EcgCostFigure {
        label: label.to_owned(),
        simulated_s,
        model_cpu_s,
        ecg_cpu_s,
        steps_per_call,
        samples,
    })
}
