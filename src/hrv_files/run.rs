//! The windowed run over a file's beats: the beats go one by one into the same
//! [`BeatWindow`] the live node fills, and the window is analysed every `step_s` of beat time,
//! as the node publishes every `update_period_s`.
//!
//! Window `k` of a run ends at the last beat before `t0 + window_s + k · step_s`, `t0` the
//! first accepted beat; it holds the beats of the `window_s` up to its end. A step in which
//! no beat arrived (a gap) gives no window of its own, so no window is a copy of the one
//! before. A source restart (index back to 0) empties the window and starts the timing
//! again. When the last stretch never filled one window (a recording shorter than `window_s`)
//! it gives one window of all it holds; an earlier stretch that short (reset again within
//! `window_s`) gives none, as it gives the live node none.

use crate::hrv::artefacts::{self, BeatClass};
use crate::hrv::window::{Beat, BeatWindow, Push, StreamCounts, WindowConfig, WindowConfigError};
use crate::hrv::{HrvMetrics, RrSeries};

use super::FileBeat;

/// How to cut and analyse the windows.
#[derive(Debug, Clone, PartialEq)]
pub struct RunConfig {
    /// Window length, and the beat checks ([`WindowConfig`]).
    pub window: WindowConfig,
    /// Beat time between two windows [s] (the live node's `update_period_s`).
    pub step_s: f64,
    /// Correct artefacts ([`artefacts::correct`]) in each window before the analysis.
    pub artefact_correction: bool,
    /// The window whose series is kept for the report: `None` the last, `Some(k)` window `k`.
    pub keep_window: Option<usize>,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            window: WindowConfig::default(),
            step_s: 5.0,
            artefact_correction: false,
            keep_window: None,
        }
    }
}

/// A run parameter that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunConfigError {
    #[error(transparent)]
    Window(#[from] WindowConfigError),
    /// `step_s` is not a positive finite number.
    #[error("step_s = {step_s}: must be a positive number of seconds")]
    Step { step_s: f64 },
}

/// One analysed window.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowRow {
    /// Onset of its first beat [s].
    pub start_s: f64,
    /// Onset of its last beat [s].
    pub end_s: f64,
    /// Beats in the window (before correction).
    pub beats: usize,
    /// Beats lost inside the window (gaps in `beat_index`).
    pub missing: u64,
    /// Beats the artefact correction changed; `None` when correction is off or could not run.
    pub corrected: Option<usize>,
    /// The analysis.
    pub metrics: HrvMetrics,
}

/// The window kept for the report: its series as analysed and which beats were corrected.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptWindow {
    /// Which window (0-based).
    pub index: usize,
    /// The series as it came out of the window (before correction).
    pub raw: RrSeries,
    /// The series analysed (after correction, when on).
    pub analysed: RrSeries,
    /// Onset times [s] of the beats the correction did not class as normal.
    pub corrected_times_s: Vec<f64>,
}

/// Everything a run found.
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// One row per window, in time order.
    pub windows: Vec<WindowRow>,
    /// Accepted, refused per reason, missing and restarts, over the whole input.
    pub counts: StreamCounts,
    /// Windows whose artefact correction could not run (analysed uncorrected), and the first
    /// reason.
    pub correction_failed: (usize, Option<String>),
    /// The window kept for the report, if any window was analysed.
    pub kept: Option<KeptWindow>,
}

/// Runs the windows over `beats`, analysing each with `analyse`; `progress` is called with
/// the number of beats done, now and then.
pub fn run_windows(
    beats: &[FileBeat],
    cfg: &RunConfig,
    mut analyse: impl FnMut(&RrSeries) -> HrvMetrics,
    mut progress: impl FnMut(u64),
) -> Result<RunResult, RunConfigError> {
    if !(cfg.step_s.is_finite() && cfg.step_s > 0.0) {
        return Err(RunConfigError::Step { step_s: cfg.step_s });
    }
    let mut window = BeatWindow::new(cfg.window.clone())?;
    let mut out = RunResult {
        windows: Vec::new(),
        counts: StreamCounts::default(),
        correction_failed: (0, None),
        kept: None,
    };
    // Start of the current stretch's timing, the next window end, and whether the window
    // holds beats no window has reported yet.
    let mut clock: Option<(f64, u64)> = None;
    let mut fresh = false;
    let mut windows_this_stretch = 0usize;
    for (done, b) in beats.iter().enumerate() {
        if let Some((t0, k)) = clock {
            let end_s = t0 + cfg.window.window_s + k as f64 * cfg.step_s;
            if b.time_s > end_s && fresh {
                analyse_window(&window, cfg, &mut analyse, &mut out);
                windows_this_stretch += 1;
                fresh = false;
            }
            if b.time_s > end_s {
                // The first end at or after this beat: skip the steps a gap spans.
                let steps = ((b.time_s - t0 - cfg.window.window_s) / cfg.step_s).ceil();
                clock = Some((t0, (steps.max(0.0) as u64).max(k + 1)));
            }
        }
        let beat = Beat {
            beat_index: b.beat_index,
            time_s: b.time_s,
            rr_s: b.rr_s,
        };
        if let Push::Accepted { restarted, .. } = window.push(beat) {
            if restarted || clock.is_none() {
                clock = Some((b.time_s, 0));
                windows_this_stretch = 0;
            }
            fresh = true;
        }
        if done % 4096 == 4095 {
            progress(done as u64 + 1);
        }
    }
    if fresh && windows_this_stretch == 0 && !window.is_empty() {
        analyse_window(&window, cfg, &mut analyse, &mut out);
    }
    progress(beats.len() as u64);
    out.counts = *window.counts();
    Ok(out)
}

fn analyse_window(
    window: &BeatWindow,
    cfg: &RunConfig,
    analyse: &mut impl FnMut(&RrSeries) -> HrvMetrics,
    out: &mut RunResult,
) {
    let summary = window.summary().expect("a window with beats is analysed");
    let raw = window.series();
    let (analysed, corrected, corrected_times_s) = if cfg.artefact_correction {
        match artefacts::correct(&raw) {
            Ok(c) => {
                let times = c
                    .classes
                    .classes
                    .iter()
                    .zip(&raw.time_s)
                    .filter(|(class, _)| **class != BeatClass::Normal)
                    .map(|(_, t)| *t)
                    .collect();
                (c.series, Some(c.corrected), times)
            }
            Err(e) => {
                out.correction_failed.0 += 1;
                out.correction_failed.1.get_or_insert_with(|| e.to_string());
                (raw.clone(), None, Vec::new())
            }
        }
    } else {
        (raw.clone(), None, Vec::new())
    };
    let metrics = analyse(&analysed);
    let index = out.windows.len();
    out.windows.push(WindowRow {
        start_s: summary.start_s,
        end_s: summary.end_s,
        beats: summary.beats,
        missing: summary.missing,
        corrected,
        metrics,
    });
    if cfg.keep_window.is_none_or(|k| k == index) {
        out.kept = Some(KeptWindow {
            index,
            raw,
            analysed,
            corrected_times_s,
        });
    }
}
