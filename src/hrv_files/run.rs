//! The windowed run over a file's beats: the beats go one by one into the same
//! [`BeatWindow`] the live node fills, and the window is analysed when the same
//! [`UpdateSchedule`] the node follows makes an update due: at the first beat at or after each
//! `step_s` of beat time from the first accepted beat (the node's `update_period_s`), the
//! window then holding the `window_s` up to and including that beat. So the rows of a
//! recording are the messages the node publishes when the recording is replayed to it.
//!
//! By default only full windows are kept: those due at least `window_s` after their stretch
//! began (the first beat, or the beat a source restart began with). With
//! [`RunConfig::partial_windows`] the earlier, shorter ones are kept too, exactly as the node
//! publishes them. A step in which no beat arrived (a gap) gives no window of its own, so no
//! window is a copy of the one before. When a recording's last stretch gave no window (it is
//! shorter than `window_s`) it gives one of all it holds at its end, as `compute_hrv` would.

use rayon::prelude::*;

use crate::hrv::artefacts::{self, BeatClass};
use crate::hrv::schedule::UpdateSchedule;
use crate::hrv::window::{
    Beat, BeatWindow, Push, StreamCounts, WindowConfig, WindowConfigError, WindowSummary,
};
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
    /// Keep the windows due before `window_s` of a stretch had passed (shorter than
    /// `window_s`), as the live node publishes them.
    pub partial_windows: bool,
    /// The window whose series is kept for the report: `None` the last, `Some(k)` window `k`.
    pub keep_window: Option<usize>,
}

impl Default for RunConfig {
    fn default() -> Self {
        Self {
            window: WindowConfig::default(),
            step_s: 5.0,
            artefact_correction: false,
            partial_windows: false,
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

/// Windows waiting for their analysis: their beats and extent, analysed [`BATCH`] at a time
/// on all cores.
#[derive(Debug, Default)]
struct Pending {
    windows: Vec<(WindowSummary, RrSeries)>,
}

/// Windows analysed together: enough to keep every core busy, few enough that their series
/// (a few hundred beats each) stay small.
const BATCH: usize = 64;

/// One window's analysis, as [`analyse_one`] returns it.
struct Analysed {
    metrics: HrvMetrics,
    /// The series analysed (corrected when correction ran).
    analysed: RrSeries,
    corrected: Option<usize>,
    corrected_times_s: Vec<f64>,
    /// Why the correction could not run, when it could not.
    correction_error: Option<String>,
}

/// Runs the windows over `beats`, analysing each with `analyse`; `progress` is called with
/// the number of beats done, now and then. The windows are cut in order and analysed in
/// batches on all cores (rayon); the result does not depend on the number of threads.
pub fn run_windows(
    beats: &[FileBeat],
    cfg: &RunConfig,
    analyse: impl Fn(&RrSeries) -> HrvMetrics + Sync,
    mut progress: impl FnMut(u64),
) -> Result<RunResult, RunConfigError> {
    if !(cfg.step_s.is_finite() && cfg.step_s > 0.0) {
        return Err(RunConfigError::Step { step_s: cfg.step_s });
    }
    let mut window = BeatWindow::new(cfg.window.clone())?;
    let mut schedule = UpdateSchedule::new(cfg.step_s);
    let mut out = RunResult {
        windows: Vec::new(),
        counts: StreamCounts::default(),
        correction_failed: (0, None),
        kept: None,
    };
    let mut pending = Pending::default();
    // Whether the current stretch gave a window yet.
    let mut stretch_reported = false;
    for (done, b) in beats.iter().enumerate() {
        let beat = Beat {
            beat_index: b.beat_index,
            time_s: b.time_s,
            rr_s: b.rr_s,
        };
        if let Push::Accepted { restarted, .. } = window.push(beat) {
            if restarted {
                stretch_reported = false;
            }
            let due = schedule.on_beat(b.time_s, restarted);
            let kept =
                |since_start_s: f64| cfg.partial_windows || since_start_s >= cfg.window.window_s;
            if due.is_some_and(|d| kept(d.since_start_s)) {
                pending.take(&window);
                stretch_reported = true;
                if pending.windows.len() == BATCH {
                    pending.analyse(cfg, &analyse, &mut out);
                }
            }
        }
        if done % 4096 == 4095 {
            progress(done as u64 + 1);
        }
    }
    if !stretch_reported && !window.is_empty() {
        pending.take(&window);
    }
    pending.analyse(cfg, &analyse, &mut out);
    progress(beats.len() as u64);
    out.counts = *window.counts();
    Ok(out)
}

impl Pending {
    /// Queues the window as it is now.
    fn take(&mut self, window: &BeatWindow) {
        let summary = window.summary().expect("a window with beats is analysed");
        self.windows.push((summary, window.series()));
    }

    /// Analyses the queued windows in parallel and appends their rows in order.
    fn analyse(
        &mut self,
        cfg: &RunConfig,
        analyse: &(impl Fn(&RrSeries) -> HrvMetrics + Sync),
        out: &mut RunResult,
    ) {
        let analysed: Vec<Analysed> = self
            .windows
            .par_iter()
            .map(|(_, raw)| analyse_one(raw, cfg.artefact_correction, analyse))
            .collect();
        for ((summary, raw), a) in self.windows.drain(..).zip(analysed) {
            if let Some(e) = a.correction_error {
                out.correction_failed.0 += 1;
                out.correction_failed.1.get_or_insert(e);
            }
            let index = out.windows.len();
            out.windows.push(WindowRow {
                start_s: summary.start_s,
                end_s: summary.end_s,
                beats: summary.beats,
                missing: summary.missing,
                corrected: a.corrected,
                metrics: a.metrics,
            });
            if cfg.keep_window.is_none_or(|k| k == index) {
                out.kept = Some(KeptWindow {
                    index,
                    raw,
                    analysed: a.analysed,
                    corrected_times_s: a.corrected_times_s,
                });
            }
        }
    }
}

/// Corrects `raw` (when `correction` is on) and analyses it.
fn analyse_one(
    raw: &RrSeries,
    correction: bool,
    analyse: &(impl Fn(&RrSeries) -> HrvMetrics + Sync),
) -> Analysed {
    let uncorrected = |correction_error| Analysed {
        metrics: analyse(raw),
        analysed: raw.clone(),
        corrected: None,
        corrected_times_s: Vec::new(),
        correction_error,
    };
    if !correction {
        return uncorrected(None);
    }
    match artefacts::correct(raw) {
        Ok(c) => {
            let corrected_times_s = c
                .classes
                .classes
                .iter()
                .zip(&raw.time_s)
                .filter(|(class, _)| **class != BeatClass::Normal)
                .map(|(_, t)| *t)
                .collect();
            Analysed {
                metrics: analyse(&c.series),
                corrected: Some(c.corrected),
                analysed: c.series,
                corrected_times_s,
                correction_error: None,
            }
        }
        Err(e) => uncorrected(Some(e.to_string())),
    }
}
