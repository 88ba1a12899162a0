//! The runs behind the figures and claims, each named: the run table (what each run changes in
//! the preset and how long it is), the two bifurcation sweeps, and one preset's results looked
//! up by name. Figures and claims ask for `RunName::Mayer`, never for "the 18th job".

use std::collections::BTreeMap;

use rayon::prelude::*;

use crate::batch::run::{run, RunSpec};
use crate::batch::stats::Summary;
use crate::batch::sweep::{sweep, Points, SweepPoint, SweepSpec};
use crate::batch::BatchError;
use crate::model::{Beat, NoiseMode, Params, Preset, Sample};

use super::ReproduceSpec;

/// Seconds of signal shown in the time-series figures.
pub const WINDOW_S: f64 = 60.0;
/// Sample rate of the time-series windows, Hz: enough to draw a 1 s pulse smoothly.
pub const WINDOW_SAMPLE_RATE_HZ: f64 = 100.0;

/// Every run of one preset besides the sweeps. The preset itself is the paper's regular case:
/// θ_cNa = θ_vNa = 1.65 s, no delay noise, respiration replaced by its mean.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum RunName {
    /// Window of the preset with respiration on (Fig. 3a).
    RespirationWindow,
    /// Window of the preset as it is (Fig. 3b).
    RegularWindow,
    /// Window of 1.65 ± 1 s per-beat delay noise (Fig. 7).
    StochasticRegularWindow,
    /// Window of θ = 3/3 s without noise (Fig. 9a).
    OscillatingWindow,
    /// Window of 3 ± 1 s per-beat delay noise (Fig. 9b).
    OscillatingStochasticWindow,
    /// The preset as it is, full length: the regular heart rate and pressures.
    Regular,
    /// The preset with respiration on, full length: the RSA period.
    Respiration,
    /// The preset with ĉ_vNa = 10 instead of the printed 1.0, full length.
    OriginalCvna,
    /// θ_cNa = 3 s, θ_vNa = 1.65 s (the oscillating case of Fig. 4), full length: the Mayer-like
    /// wave period.
    Mayer,
    /// 1.65 ± 1 s with a new ξ every integration step instead of every beat, histogram length.
    PerStep,
    /// Histogram panel of Fig. 8: 1.65 s, no noise.
    RegularXi0s,
    /// Histogram panel of Fig. 8: 1.65 ± 0.25 s.
    RegularXi0_25s,
    /// Histogram panel of Fig. 8: 1.65 ± 0.5 s.
    RegularXi0_5s,
    /// Histogram panel of Fig. 8: 1.65 ± 1 s, the paper's "0.65 < θ < 2.65".
    RegularXi1s,
    /// Histogram panel of Fig. 10: 3 s, no noise.
    OscillatingXi0s,
    /// Histogram panel of Fig. 10: 3 ± 0.5 s.
    OscillatingXi0_5s,
    /// Histogram panel of Fig. 10: 3 ± 1 s.
    OscillatingXi1s,
    /// Histogram panel of Fig. 10: 3 ± 1.5 s, the paper's largest noise.
    OscillatingXi1_5s,
}

/// How long a run is and what it keeps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Length {
    /// The transient, then [`WINDOW_S`] sampled at [`WINDOW_SAMPLE_RATE_HZ`]: a time-series
    /// figure.
    Window,
    /// [`ReproduceSpec::duration_s`], beats only: a regime's statistics.
    Full,
    /// [`ReproduceSpec::histogram_duration_s`], beats only: more beats, smoother histograms.
    Histogram,
}

/// Both delays set to `theta_s` with noise of amplitude `xi_s` on each, s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoisyDelays {
    /// θ_cNa = θ_vNa, s.
    pub theta_s: f64,
    /// ξ̂_cNa = ξ̂_vNa, s (0: deterministic).
    pub xi_s: f64,
    /// When ξ is drawn.
    pub mode: NoiseMode,
}

/// How a run's parameters differ from the preset's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Change {
    /// None.
    Unchanged,
    /// Respiration on.
    Respiration,
    /// ĉ_vNa set to this value (dimensionless).
    CHatVna(f64),
    /// θ_cNa set to this value, s (θ_vNa stays).
    ThetaCnaS(f64),
    /// Both delays and their noise set.
    Delays(NoisyDelays),
}

/// One row of the run table: what a run changes and how long it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Plan {
    /// Length and what is kept.
    pub length: Length,
    /// Parameters, relative to the preset.
    pub change: Change,
}

const fn per_beat(theta_s: f64, xi_s: f64) -> Change {
    Change::Delays(NoisyDelays {
        theta_s,
        xi_s,
        mode: NoiseMode::PerBeat,
    })
}

impl RunName {
    /// Every run, each once.
    pub const ALL: [RunName; 18] = [
        RunName::RespirationWindow,
        RunName::RegularWindow,
        RunName::StochasticRegularWindow,
        RunName::OscillatingWindow,
        RunName::OscillatingStochasticWindow,
        RunName::Regular,
        RunName::Respiration,
        RunName::OriginalCvna,
        RunName::Mayer,
        RunName::PerStep,
        RunName::RegularXi0s,
        RunName::RegularXi0_25s,
        RunName::RegularXi0_5s,
        RunName::RegularXi1s,
        RunName::OscillatingXi0s,
        RunName::OscillatingXi0_5s,
        RunName::OscillatingXi1s,
        RunName::OscillatingXi1_5s,
    ];

    /// The run table.
    pub const fn plan(self) -> Plan {
        use Length::{Full, Histogram, Window};
        let (length, change) = match self {
            RunName::RespirationWindow => (Window, Change::Respiration),
            RunName::RegularWindow => (Window, Change::Unchanged),
            RunName::StochasticRegularWindow => (Window, per_beat(1.65, 1.0)),
            RunName::OscillatingWindow => (Window, per_beat(3.0, 0.0)),
            RunName::OscillatingStochasticWindow => (Window, per_beat(3.0, 1.0)),
            RunName::Regular => (Full, Change::Unchanged),
            RunName::Respiration => (Full, Change::Respiration),
            RunName::OriginalCvna => (Full, Change::CHatVna(10.0)),
            RunName::Mayer => (Full, Change::ThetaCnaS(3.0)),
            RunName::PerStep => (
                Histogram,
                Change::Delays(NoisyDelays {
                    theta_s: 1.65,
                    xi_s: 1.0,
                    mode: NoiseMode::PerStep,
                }),
            ),
            RunName::RegularXi0s => (Histogram, per_beat(1.65, 0.0)),
            RunName::RegularXi0_25s => (Histogram, per_beat(1.65, 0.25)),
            RunName::RegularXi0_5s => (Histogram, per_beat(1.65, 0.5)),
            RunName::RegularXi1s => (Histogram, per_beat(1.65, 1.0)),
            RunName::OscillatingXi0s => (Histogram, per_beat(3.0, 0.0)),
            RunName::OscillatingXi0_5s => (Histogram, per_beat(3.0, 0.5)),
            RunName::OscillatingXi1s => (Histogram, per_beat(3.0, 1.0)),
            RunName::OscillatingXi1_5s => (Histogram, per_beat(3.0, 1.5)),
        };
        Plan { length, change }
    }

    /// This run under `preset`'s parameters `base`, with the lengths and seed of `spec`.
    pub fn spec(self, base: &Params, spec: &ReproduceSpec) -> RunSpec {
        let plan = self.plan();
        let (duration_s, sample_rate_hz) = match plan.length {
            Length::Window => (spec.transient_s + WINDOW_S, Some(WINDOW_SAMPLE_RATE_HZ)),
            Length::Full => (spec.duration_s, None),
            Length::Histogram => (spec.histogram_duration_s, None),
        };
        RunSpec {
            params: plan.change.apply(base),
            seed: spec.seed,
            duration_s,
            transient_s: spec.transient_s,
            sample_rate_hz,
        }
    }
}

impl Change {
    /// `base` with this change.
    pub fn apply(self, base: &Params) -> Params {
        let base = base.clone();
        match self {
            Change::Unchanged => base,
            Change::Respiration => Params {
                respiration: true,
                ..base
            },
            Change::CHatVna(c_hat_vna) => Params { c_hat_vna, ..base },
            Change::ThetaCnaS(theta_cna_s) => Params {
                theta_cna_s,
                ..base
            },
            Change::Delays(d) => Params {
                theta_cna_s: d.theta_s,
                theta_vna_s: d.theta_s,
                xi_cna_s: d.xi_s,
                xi_vna_s: d.xi_s,
                noise_mode: d.mode,
                ..base
            },
        }
    }
}

/// The bifurcation diagrams: θ_cNa swept from 0 to 4 s at a fixed θ_vNa, every beat kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Sweep {
    /// θ_vNa = 1.65 s (Fig. 4).
    ThetaVna1_65s,
    /// θ_vNa = 3 s (Fig. 5).
    ThetaVna3s,
}

impl Sweep {
    /// Both sweeps, in the order they run.
    pub const ALL: [Sweep; 2] = [Sweep::ThetaVna1_65s, Sweep::ThetaVna3s];
    /// Swept θ_cNa range, s.
    pub const THETA_CNA_RANGE_S: (f64, f64) = (0.0, 4.0);

    /// The fixed vascular delay, s.
    pub const fn theta_vna_s(self) -> f64 {
        match self {
            Sweep::ThetaVna1_65s => 1.65,
            Sweep::ThetaVna3s => 3.0,
        }
    }

    /// The sweep under `preset`'s parameters `base`, with the step and lengths of `spec`.
    pub fn spec(self, base: &Params, spec: &ReproduceSpec) -> SweepSpec {
        let (from, to) = Self::THETA_CNA_RANGE_S;
        SweepSpec {
            base: Params {
                theta_vna_s: self.theta_vna_s(),
                ..base.clone()
            },
            seed: spec.seed,
            param: "theta_cna_s".into(),
            from,
            to,
            step: spec.sweep_step_s,
            duration_s: spec.duration_s,
            transient_s: spec.transient_s,
            points: Points::All,
        }
    }
}

/// What one run gave: its beats and samples after the transient, or why it stopped.
#[derive(Debug, Clone, Default)]
pub struct Measured {
    /// Beats after the transient.
    pub beats: Vec<Beat>,
    /// Samples after the transient (only [`Length::Window`] runs keep any).
    pub samples: Vec<Sample>,
    /// Why the run stopped early (model divergence), as text for the report.
    pub failure: Option<String>,
}

impl Measured {
    /// RR intervals, s.
    pub fn rr(&self) -> Vec<f64> {
        self.beats.iter().map(|b| b.rr_interval_s).collect()
    }
    /// Beat instants, s.
    pub fn beat_times_s(&self) -> Vec<f64> {
        self.beats.iter().map(|b| b.t_s).collect()
    }
    /// Statistics of the RR intervals; `None` without beats.
    pub fn summary(&self) -> Option<Summary> {
        Summary::of(&self.rr())
    }
}

fn measure_run(spec: RunSpec) -> Measured {
    match run(&spec, &mut |_| {}) {
        Ok(out) => Measured {
            beats: out.beats,
            samples: out.samples,
            failure: None,
        },
        Err(e) => Measured {
            failure: Some(e.to_string()),
            ..Measured::default()
        },
    }
}

/// What one preset's runs and sweeps measured, by name.
#[derive(Debug, Clone, Default)]
pub struct PresetResults {
    runs: BTreeMap<RunName, Measured>,
    sweeps: BTreeMap<Sweep, Vec<SweepPoint>>,
}

impl PresetResults {
    /// Runs every run of [`RunName::ALL`] (on all cores), then both sweeps. A run that
    /// diverges is kept with its failure (the claims say why); a sweep that cannot start stops
    /// everything.
    pub fn measure(
        spec: &ReproduceSpec,
        preset: Preset,
        progress: &(dyn Fn(&str) + Sync),
    ) -> Result<PresetResults, BatchError> {
        let base = Params::preset(preset);
        progress(&format!("{preset}: {} runs", RunName::ALL.len()));
        let runs = RunName::ALL
            .par_iter()
            .map(|&name| (name, measure_run(name.spec(&base, spec))))
            .collect();
        let mut sweeps = BTreeMap::new();
        for which in Sweep::ALL {
            progress(&format!(
                "{preset}: bifurcation diagram at θ_vNa = {} s",
                which.theta_vna_s()
            ));
            sweeps.insert(which, sweep(&which.spec(&base, spec), &|_, _| {})?);
        }
        Ok(PresetResults { runs, sweeps })
    }

    /// The run called `name`.
    ///
    /// # Panics
    /// If it was not measured: [`PresetResults::measure`] measures every run.
    pub fn run(&self, name: RunName) -> &Measured {
        self.runs
            .get(&name)
            .unwrap_or_else(|| panic!("{name:?} was not measured"))
    }

    /// The points of `which` sweep (empty if it was not run).
    pub fn sweep(&self, which: Sweep) -> &[SweepPoint] {
        self.sweeps.get(&which).map_or(&[], Vec::as_slice)
    }

    /// Results where every run gave nothing and no sweep ran: the base of the fakes that
    /// claim tests build.
    #[cfg(test)]
    pub(crate) fn nothing() -> PresetResults {
        PresetResults {
            runs: RunName::ALL
                .iter()
                .map(|&name| (name, Measured::default()))
                .collect(),
            sweeps: BTreeMap::new(),
        }
    }

    /// These results with run `name` replaced.
    #[cfg(test)]
    pub(crate) fn with_run(mut self, name: RunName, measured: Measured) -> PresetResults {
        self.runs.insert(name, measured);
        self
    }

    /// These results with sweep `which` replaced.
    #[cfg(test)]
    pub(crate) fn with_sweep(mut self, which: Sweep, points: Vec<SweepPoint>) -> PresetResults {
        self.sweeps.insert(which, points);
        self
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_lists_every_run_once_in_declaration_order() {
        for (i, name) in RunName::ALL.iter().enumerate() {
            assert_eq!(*name as usize, i, "{name:?}");
        }
        assert_eq!(
            RunName::ALL.len(),
            RunName::OscillatingXi1_5s as usize + 1,
            "the last variant is the last entry"
        );
    }

    #[test]
    fn a_delay_change_sets_both_delays_and_both_noises() {
        let base = Params::preset(Preset::Printed);
        let p = RunName::OscillatingXi1_5s.plan().change.apply(&base);
        assert_eq!((p.theta_cna_s, p.theta_vna_s), (3.0, 3.0));
        assert_eq!((p.xi_cna_s, p.xi_vna_s), (1.5, 1.5));
        assert_eq!(p.noise_mode, NoiseMode::PerBeat);
        assert_eq!(
            RunName::PerStep.plan().change.apply(&base).noise_mode,
            NoiseMode::PerStep
        );
    }

    #[test]
    fn the_mayer_run_changes_only_the_cardiac_delay() {
        let base = Params::preset(Preset::Printed);
        let p = RunName::Mayer.plan().change.apply(&base);
        assert_eq!(
            p,
            Params {
                theta_cna_s: 3.0,
                ..base.clone()
            }
        );
        assert_eq!(RunName::Regular.plan().change.apply(&base), base);
    }

    #[test]
    fn only_window_runs_keep_samples_and_they_last_the_transient_plus_the_window() {
        let spec = ReproduceSpec {
            out_dir: "unused".into(),
            presets: vec![],
            sweep_step_s: 0.1,
            duration_s: 1000.0,
            transient_s: 500.0,
            histogram_duration_s: 5000.0,
            seed: 7,
            real_rr: vec![],
        };
        let base = Params::preset(Preset::Printed);
        for name in RunName::ALL {
            let run = name.spec(&base, &spec);
            assert_eq!((run.seed, run.transient_s), (7, 500.0), "{name:?}");
            let expected = match name.plan().length {
                Length::Window => (500.0 + WINDOW_S, Some(WINDOW_SAMPLE_RATE_HZ)),
                Length::Full => (1000.0, None),
                Length::Histogram => (5000.0, None),
            };
            assert_eq!((run.duration_s, run.sample_rate_hz), expected, "{name:?}");
        }
    }
}
