//! `hrv_windows.csv`: one row per analysed window. The columns are the window's extent and
//! counts ([`WINDOW_COLUMNS`]), then one per metric named by [`crate::hrv::metrics::FIELDS`]
//! (empty when not computed), then `not_computed`: the metrics without a value as
//! `field:reason` pairs separated by `;` (reason codes of [`crate::hrv::NotComputed::code`]).
//! Numbers are in Rust's shortest round-trip form.

use std::io::Write;
use std::path::Path;

use crate::hrv::metrics::{not_computed, FIELDS};

use super::run::WindowRow;

/// The default file name in `--output-dir`.
pub const FILE_NAME: &str = "hrv_windows.csv";

/// The columns before the metrics, with their meaning (for the docs).
pub const WINDOW_COLUMNS: &[(&str, &str)] = &[
    ("window", "window number, from 0"),
    ("start_s", "onset of the window's first beat [s]"),
    ("end_s", "onset of its last beat [s]"),
    ("beats", "beats in the window (before correction)"),
    (
        "beats_missing",
        "beats lost inside the window (gaps in the beat index)",
    ),
    (
        "beats_corrected",
        "beats the artefact correction changed (empty: correction off or not possible)",
    ),
];

/// The last column.
pub const NOT_COMPUTED_COLUMN: &str = "not_computed";

/// The header line (no newline).
pub fn header() -> String {
    let names = WINDOW_COLUMNS
        .iter()
        .map(|(name, _)| *name)
        .chain(FIELDS.iter().map(|f| f.name))
        .chain([NOT_COMPUTED_COLUMN]);
    names.collect::<Vec<_>>().join(",")
}

/// One row (no newline).
pub fn row(index: usize, w: &WindowRow) -> String {
    let mut cells = vec![
        index.to_string(),
        w.start_s.to_string(),
        w.end_s.to_string(),
        w.beats.to_string(),
        w.missing.to_string(),
        w.corrected.map_or(String::new(), |c| c.to_string()),
    ];
    cells.extend(FIELDS.iter().map(|f| match (f.get)(&w.metrics) {
        Ok(v) => v.to_string(),
        Err(_) => String::new(),
    }));
    cells.push(
        not_computed(&w.metrics)
            .iter()
            .map(|(name, why)| format!("{name}:{}", why.code()))
            .collect::<Vec<_>>()
            .join(";"),
    );
    cells.join(",")
}

/// Writes `windows` to `path` (parent directories created), replacing what was there.
pub fn write(path: &Path, windows: &[WindowRow]) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    writeln!(out, "{}", header())?;
    for (i, w) in windows.iter().enumerate() {
        writeln!(out, "{}", row(i, w))?;
    }
    out.flush()
}
