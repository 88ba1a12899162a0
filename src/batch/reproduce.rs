//! `sh_cardio reproduce`: every figure of the seed paper that the model can produce, for each
//! preset, and `REPRODUCTION.md`, a table of the paper's claims (as `MODEL.md` lists them) with
//! the value this implementation gives and whether the claim holds. A claim that does not hold
//! is reported as not holding; the thresholds used to decide are printed with the table.
//!
//! Everything is driven by three tables, so that a run, a figure or a claim is named once:
//!
//! | module | owns |
//! |---|---|
//! | [`runs`] | the run table ([`runs::RunName`] → parameters and length), the two sweeps, one preset's results by name |
//! | [`figures`] | [`FIGURES`]: file, title, caption and runs of each per-preset figure, and their drawing |
//! | [`claims`] | [`CLAIMS`]: claim, criterion and verdict function over the named results |
//! | [`healthy`] | the real records of the healthy-subject figure |
//! | [`report`] | `REPRODUCTION.md` from the verdicts and the figure table |

pub mod claims;
pub mod figures;
pub mod healthy;
pub mod report;
pub mod runs;

use std::path::PathBuf;

use crate::model::Preset;

use super::BatchError;

pub use claims::{ClaimRow, Verdict, BIMODAL_BC, CLAIMS, NORMAL_TOLERANCE};
pub use figures::FIGURES;
pub use healthy::HEALTHY_FIGURE;
pub use runs::WINDOW_S;

/// What to reproduce.
#[derive(Debug, Clone)]
pub struct ReproduceSpec {
    /// Output folder (one subfolder per preset, `REPRODUCTION.md` at the top).
    pub out_dir: PathBuf,
    /// Presets to run.
    pub presets: Vec<Preset>,
    /// θ_cNa increment of the bifurcation diagrams, s.
    pub sweep_step_s: f64,
    /// Simulated time of each bifurcation run and time-series run, s (paper: 500 s transient).
    pub duration_s: f64,
    /// Discarded start, s.
    pub transient_s: f64,
    /// Simulated time of each histogram run, s (more beats, smoother histograms).
    pub histogram_duration_s: f64,
    /// Delay-noise seed.
    pub seed: u64,
    /// Real RR files (nsr2db format) for the healthy-subject figure.
    pub real_rr: Vec<PathBuf>,
}

/// Longest run of the reproduction, simulated s: its beats are kept for the figures and
/// claims (18 runs per preset, 96 bytes per beat: about 200 MB per preset at this bound), 20
/// times the default histogram runs.
pub const MAX_RUN_DURATION_S: f64 = 1e5;

impl ReproduceSpec {
    /// Checks every length and both sweeps of every preset before anything runs, so that a
    /// bad number stops the reproduction at once rather than after an hour of work.
    pub fn check(&self) -> Result<(), BatchError> {
        let run_range = (crate::batch::run::MIN_DURATION_S, MAX_RUN_DURATION_S);
        BatchError::check_range("duration_s", self.duration_s, run_range, false)?;
        BatchError::check_range(
            "histogram_duration_s",
            self.histogram_duration_s,
            run_range,
            false,
        )?;
        // Below both lengths: a run that is all transient has nothing to show.
        let shortest_s = self.duration_s.min(self.histogram_duration_s);
        BatchError::check_range("transient_s", self.transient_s, (0.0, shortest_s), false)?;
        if self.transient_s == shortest_s {
            return Err(BatchError::OutOfRange {
                name: "transient_s",
                value: self.transient_s,
                min: 0.0,
                max: shortest_s,
            });
        }
        let theta_span = runs::Sweep::THETA_CNA_RANGE_S;
        BatchError::check_range(
            "sweep_step_s",
            self.sweep_step_s,
            (0.0, theta_span.1 - theta_span.0),
            true,
        )?;
        for &preset in &self.presets {
            for which in runs::Sweep::ALL {
                which
                    .spec(&crate::model::Params::preset(preset), self)
                    .check()?;
            }
        }
        Ok(())
    }
}

/// Runs everything, writes the figures and `REPRODUCTION.md`, returns the claims.
pub fn reproduce(
    spec: &ReproduceSpec,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<ClaimRow>, BatchError> {
    spec.check()?;
    std::fs::create_dir_all(&spec.out_dir).map_err(BatchError::io(&spec.out_dir))?;
    let mut results = Vec::new();
    for &preset in &spec.presets {
        let measured = runs::PresetResults::measure(spec, preset, progress)?;
        figures::draw(&spec.out_dir.join(preset.name()), preset, &measured)?;
        results.push(measured);
    }
    if !spec.real_rr.is_empty() {
        progress("healthy-subject histograms");
    }
    let healthy = healthy::compare(&spec.out_dir, &spec.real_rr)?;
    let rows = claims::judge(&results);
    let path = spec.out_dir.join("REPRODUCTION.md");
    std::fs::write(&path, report::markdown(spec, &rows, &healthy))
        .map_err(BatchError::io(&path))?;
    Ok(rows)
}
