//! The healthy-subject comparison (paper Fig. 6): real RR records read, summarized and drawn as
//! overlaid histograms beside the presets' folders.

use std::path::{Path, PathBuf};

use crate::batch::histogram::{read_real_rr, Histogram};
use crate::batch::stats::Summary;
use crate::batch::BatchError;
use crate::plot::{self, HistogramSeries};

/// File name of the healthy-subject figure, in the output folder.
pub const HEALTHY_FIGURE: &str = "healthy_rr_histograms.png";
/// Bins of each subject's histogram.
const BINS: usize = 80;
/// Shared x range of the histograms, s: covers resting heart periods.
const RANGE_S: (f64, f64) = (0.3, 1.4);

/// One real record, as the report's table shows it.
#[derive(Debug, Clone, PartialEq)]
pub struct Subject {
    /// The record's file stem (e.g. `nsr001_rr_secs`).
    pub name: String,
    /// Statistics of the kept intervals; `None` if none were kept.
    pub summary: Option<Summary>,
    /// Intervals dropped as implausible.
    pub dropped: usize,
}

/// Reads every record of `paths` and draws [`HEALTHY_FIGURE`] into `out_dir`. Nothing is drawn
/// (and nothing returned) without records.
pub fn compare(out_dir: &Path, paths: &[PathBuf]) -> Result<Vec<Subject>, BatchError> {
    if paths.is_empty() {
        return Ok(Vec::new());
    }
    let mut subjects = Vec::new();
    let mut histograms = Vec::new();
    for path in paths {
        let real = read_real_rr(path)?;
        let name = path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        histograms.push(Histogram::of(&real.rr_s, BINS, Some(RANGE_S))?);
        subjects.push(Subject {
            name,
            summary: Summary::of(&real.rr_s),
            dropped: real.dropped,
        });
    }
    let series: Vec<HistogramSeries> = subjects
        .iter()
        .zip(&histograms)
        .map(|(subject, h)| HistogramSeries {
            label: &subject.name,
            bin_edges: &h.bin_edges,
            probability: &h.probability,
        })
        .collect();
    plot::overlaid_histograms_png(
        &out_dir.join(HEALTHY_FIGURE),
        "RR-interval histograms of healthy subjects (PhysioNet nsr2db)",
        "RR interval T (s)",
        &series,
    )?;
    Ok(subjects)
}
