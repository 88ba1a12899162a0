//! The summary `sh_cardio hrv --input` prints: what was read, what was refused and why, how
//! many windows, the median of each metric over the windows that computed it, and the method
//! (so a reader knows what the numbers mean).

use std::fmt::Write;

use crate::hrv::metrics::FIELDS;
use crate::hrv::window::RefusalCounts;

use super::run::{RunConfig, RunResult};
use super::BeatFile;

/// The refusal reasons with their counts, in a fixed order (codes of
/// [`crate::hrv::window::Refusal::code`]).
pub fn refusals(r: &RefusalCounts) -> [(&'static str, u64); 6] {
    [
        ("non_finite", r.non_finite),
        ("non_positive_rr", r.non_positive_rr),
        ("rr_out_of_range", r.rr_out_of_range),
        ("duplicate_index", r.duplicate_index),
        ("out_of_order_index", r.out_of_order_index),
        ("time_not_increasing", r.time_not_increasing),
    ]
}

/// The median of the finite `values` (the mean of the middle two for an even count); `None`
/// when there are none.
pub fn median(values: &mut [f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    values.sort_by(f64::total_cmp);
    let n = values.len();
    Some(if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    })
}

/// The median over windows of the metric named `name` and the number of windows that
/// computed it.
pub fn metric_median(result: &RunResult, name: &str) -> Option<(f64, usize)> {
    let field = FIELDS.iter().find(|f| f.name == name)?;
    let mut values: Vec<f64> = result
        .windows
        .iter()
        .filter_map(|w| (field.get)(&w.metrics).ok())
        .collect();
    let n = values.len();
    median(&mut values).map(|m| (m, n))
}

/// The summary text (several lines, ending in a newline).
pub fn summary(
    input: &str,
    file: &BeatFile,
    cfg: &RunConfig,
    result: &RunResult,
    method: &str,
) -> String {
    let mut s = String::new();
    let c = &result.counts;
    let source = file
        .source
        .as_deref()
        .map_or(String::new(), |t| format!(", topic {t}"));
    let _ = writeln!(s, "input: {input} ({}{source})", file.format.name());
    let _ = writeln!(s, "beats read: {}", file.beats.len());
    if file.undecodable > 0 {
        let _ = writeln!(s, "records not decodable as beats: {}", file.undecodable);
    }
    if let Some(why) = &file.stopped_early {
        let _ = writeln!(s, "input damaged, read up to the damage: {why}");
    }
    let _ = writeln!(s, "beats accepted: {}", c.accepted);
    let reasons: Vec<String> = refusals(&c.refused)
        .iter()
        .filter(|(_, n)| *n > 0)
        .map(|(code, n)| format!("{code} {n}"))
        .collect();
    let reasons = if reasons.is_empty() {
        "none".into()
    } else {
        reasons.join(", ")
    };
    let _ = writeln!(s, "beats refused: {} ({reasons})", c.refused.total());
    let _ = writeln!(
        s,
        "beats missing (index gaps): {}, restarts: {}",
        c.missing, c.restarts
    );
    let _ = writeln!(
        s,
        "windows: {} ({} s long, every {} s)",
        result.windows.len(),
        cfg.window.window_s,
        cfg.step_s
    );
    if cfg.artefact_correction {
        let corrected: usize = result.windows.iter().filter_map(|w| w.corrected).sum();
        let _ = writeln!(
            s,
            "artefact correction: on ({corrected} beat corrections summed over windows)"
        );
        if let (n @ 1.., Some(why)) = &result.correction_failed {
            let _ = writeln!(
                s,
                "  not possible in {n} windows, analysed uncorrected (first: {why})"
            );
        }
    } else {
        let _ = writeln!(s, "artefact correction: off");
    }
    let _ = writeln!(s, "method: {method}");
    let _ = writeln!(s, "median over windows (windows with a value / all):");
    let total = result.windows.len();
    for f in FIELDS {
        match metric_median(result, f.name) {
            Some((m, n)) => {
                let _ = writeln!(
                    s,
                    "  {:<16} {:>12.4} {:<6} ({n}/{total})",
                    f.name, m, f.unit
                );
            }
            None => {
                let _ = writeln!(s, "  {:<16} {:>12} {:<6} (0/{total})", f.name, "-", f.unit);
            }
        }
    }
    s
}
