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

/// Runs everything, writes the figures and `REPRODUCTION.md`, returns the claims.
pub fn reproduce(
    spec: &ReproduceSpec,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<Vec<ClaimRow>, BatchError> {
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
