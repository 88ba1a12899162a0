//! The one error type of the plotting module.

use std::path::PathBuf;

/// Why a figure could not be written.
///
/// None of these is recoverable by retrying with the same input: `EmptyData`, `BadRange`,
/// `LengthMismatch`, `BadLayout` and `NotPng` mean the caller passed something unplottable;
/// `Io` and `Drawing` mean the file system or the rasteriser refused (disk full, permissions).
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output file's directory could not be created. `reason` is the OS error text.
    #[error("cannot create the directory for {path}: {reason}")]
    Io { path: PathBuf, reason: String },

    /// plotters failed while drawing or encoding/saving the PNG (`reason` is its message).
    #[error("cannot draw {path}: {reason}")]
    Drawing { path: PathBuf, reason: String },

    /// The bundled font `assets/fonts/DejaVuSans.ttf` was rejected by the font parser; this is a
    /// build problem (a corrupt asset), not a data problem.
    #[error("the bundled font could not be loaded: {reason}")]
    Font { reason: String },

    /// Nothing to draw: the slice was empty, or every value was NaN/±inf (or, for a log-scale
    /// histogram, every probability was zero). `what` names the series or panel.
    #[error("nothing to plot in {what}: no finite data (empty, or all NaN/inf/zero)")]
    EmptyData { what: String },

    /// Two values that must be strictly increasing are not (`low` is not below `high`), e.g.
    /// consecutive histogram bin edges, or a non-finite edge.
    #[error("{what}: expected {low} < {high} (values must be finite and strictly increasing)")]
    BadRange { what: String, low: f64, high: f64 },

    /// Two slices that must pair up element by element have different lengths.
    #[error("{what}: expected {expected} values, got {got}")]
    LengthMismatch {
        what: String,
        expected: usize,
        got: usize,
    },

    /// The panel grid is impossible, e.g. zero columns or no panels at all.
    #[error("bad figure layout: {reason}")]
    BadLayout { reason: String },

    /// The output path does not end in `.png`; the encoder picks the format from the extension.
    #[error("{path}: figures are written as PNG, the file name must end in .png")]
    NotPng { path: PathBuf },
}
