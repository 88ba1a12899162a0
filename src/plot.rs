//! PNG figures for the batch experiments: the paper's time-series panels, bifurcation scatter
//! plots ("RR against θ_cNa") and log-scale RR histograms.
//!
//! Everything is drawn with plotters' bitmap backend and the bundled DejaVu Sans font
//! (`assets/fonts/DejaVuSans.ttf`, compiled into the binary and registered under the family name
//! `"sans-serif"` on first use), so figures look the same on every machine and need no system
//! fonts. The module owns only drawing: the caller computes the data (beats, bin probabilities)
//! and passes plain slices in the units of its labels.
//!
//! ## Layout
//! | item | figure |
//! |---|---|
//! | [`scatter_png`] | one scatter panel of many small dots (bifurcation diagram, up to ~10⁶ points) |
//! | [`histograms_png`] | a grid of histogram panels (e.g. 2×2) with a log-scale probability axis |
//! | [`overlaid_histograms_png`] | several histograms in one panel as coloured step lines with a legend |
//! | [`time_series_png`] | vertically stacked traces sharing the time axis (the paper's Fig. 3) |
//! | [`ecg_strip_png`] | an ECG strip with the model's beats, the marked R peaks and wave labels |
//! | [`heatmap_png`] | one cell per grid point coloured by category or value, with marked lines (regime maps) |
//! | [`hrv_report_png`] | the HRV report: tachogram, PSD with bands, Poincaré plot, DFA fit (2×2) |
//!
//! Common rules: non-finite values (NaN, ±inf) are skipped; if nothing finite remains the call
//! fails with [`PlotError::EmptyData`] and writes no file. Linear axes get a 5 % margin and
//! constant data is padded (see [`range`]). Missing parent directories of the output path are
//! created. The path must end in `.png`.
//!
//! ```no_run
//! use sh_cardio::plot::{scatter_png, Scatter};
//! # fn main() -> Result<(), sh_cardio::plot::PlotError> {
//! // One (θ_cNa, RR) pair per beat of every swept delay.
//! let points = vec![(1.5, 0.81), (1.5, 0.79), (2.0, 0.92), (2.0, 0.71)];
//! scatter_png(
//!     std::path::Path::new("out/bifurcation_theta_vna_1.65.png"),
//!     &Scatter {
//!         title: "RR intervals against θ_cNa (θ_vNa = 1.65 s)",
//!         x_label: "θ_cNa [s]",
//!         y_label: "RR interval [s]",
//!         points: &points,
//!     },
//! )?;
//! # Ok(())
//! # }
//! ```

mod ecg_strip;
mod error;
mod heatmap;
mod histogram;
mod hrv_report;
pub mod range;
mod scatter;
mod time_series;

pub use ecg_strip::{ecg_strip_png, EcgStrip, ECG_STRIP_SIZE_PX};
pub use error::PlotError;
pub use heatmap::{
    heatmap_png, viridis, Colouring, HeatCell, Heatmap, MarkedLine, HEATMAP_SIZE_PX,
};
pub use histogram::{
    histograms_png, histograms_size_px, overlaid_histograms_png, HistogramPanel, HistogramSeries,
    HISTOGRAM_PANEL_SIZE_PX, OVERLAID_HISTOGRAM_SIZE_PX,
};
pub use hrv_report::{
    hrv_report_png, Band, Dfa, DfaFit, HrvReport, Poincare, Spectrum, Tachogram, HRV_REPORT_SIZE_PX,
};
pub use scatter::{scatter_png, Scatter, SCATTER_SIZE_PX};
pub use time_series::{time_series_png, time_series_size_px, TracePanel};

use plotters::coord::CoordTranslate;
use plotters::drawing::DrawingArea;
use plotters::prelude::DrawingBackend;
use plotters::style::{FontStyle, RGBColor, TextStyle};
use std::path::Path;
use std::sync::OnceLock;

/// Font family name every text element uses; the bundled DejaVu Sans is registered under it.
pub(crate) const FONT: &str = "sans-serif";

/// The bundled font, compiled in so rendering needs no system font lookup.
static FONT_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/assets/fonts/DejaVuSans.ttf"
));

/// Height in pixels of the figure title strip above the panels.
pub(crate) const TITLE_HEIGHT_PX: u32 = 50;

/// Figure title size (px).
pub(crate) const TITLE_FONT_PX: f64 = 28.0;
/// Panel caption size (px).
pub(crate) const CAPTION_FONT_PX: f64 = 22.0;
/// Axis description size (px).
pub(crate) const AXIS_LABEL_FONT_PX: f64 = 20.0;
/// Tick label and legend size (px).
pub(crate) const TICK_FONT_PX: f64 = 16.0;

/// Colours of successive series (matplotlib's "tab10"): distinct for readers with the common
/// colour-vision deficiencies and on grey-scale print.
pub(crate) const SERIES_COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Registers the bundled font once per process; later calls return the first outcome.
fn ensure_font() -> Result<(), PlotError> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES)
                .map_err(|_| "DejaVuSans.ttf is not a valid TrueType/OpenType font".to_string())
        })
        .clone()
        .map_err(|reason| PlotError::Font { reason })
}

/// Checks the output path (must end in `.png`), creates its parent directories and makes sure
/// the font is registered: everything that can fail before drawing starts.
pub(crate) fn prepare_output(path: &Path) -> Result<(), PlotError> {
    let is_png = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !is_png {
        return Err(PlotError::NotPng {
            path: path.to_path_buf(),
        });
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent).map_err(|e| PlotError::Io {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
    }
    ensure_font()
}

/// Maps a plotters error to [`PlotError::Drawing`] for `path`.
pub(crate) fn drawing_error<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> PlotError + '_ {
    move |e| PlotError::Drawing {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Text style of the given pixel size in the bundled font.
pub(crate) fn text(size_px: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size_px))
}

/// Smallest size a title or caption is shrunk to before it is allowed to overflow (px).
const MIN_TITLE_FONT_PX: f64 = 12.0;

/// The largest text style from `size_px` down to [`MIN_TITLE_FONT_PX`] in which `label` fits
/// the width of `area` (less a small inset), so long, informative titles stay readable instead
/// of being cut at the figure edge.
pub(crate) fn fitted_text<DB: DrawingBackend, CT: CoordTranslate>(
    area: &DrawingArea<DB, CT>,
    label: &str,
    size_px: f64,
) -> TextStyle<'static> {
    let available = area.dim_in_pixel().0.saturating_sub(20);
    let mut size = size_px;
    while size > MIN_TITLE_FONT_PX {
        match area.estimate_text_size(label, &text(size)) {
            Ok((width, _)) if width > available => size -= 1.0,
            _ => break,
        }
    }
    text(size)
}

#[cfg(test)]
mod tests {
    use super::*;
    use plotters::prelude::{BitMapBackend, IntoDrawingArea};

    #[test]
    fn long_titles_shrink_to_fit_and_short_ones_keep_their_size() {
        ensure_font().unwrap();
        let mut buffer = vec![0u8; 600 * 100 * 3];
        let area = BitMapBackend::with_buffer(&mut buffer, (600, 100)).into_drawing_area();
        let short = fitted_text(&area, "RR histogram", TITLE_FONT_PX);
        assert_eq!(short.font.get_size(), TITLE_FONT_PX);
        let long = "RR intervals vs θ_cNa at θ_vNa = 1.65 s (printed preset; all beats after the transient)";
        let fitted = fitted_text(&area, long, TITLE_FONT_PX);
        assert!(fitted.font.get_size() < TITLE_FONT_PX);
        let (width, _) = area.estimate_text_size(long, &fitted).unwrap();
        assert!(
            width <= 580 || fitted.font.get_size() == MIN_TITLE_FONT_PX,
            "width {width} at {} px",
            fitted.font.get_size()
        );
    }

    #[test]
    fn only_png_paths_are_accepted() {
        assert!(matches!(
            prepare_output(Path::new("fig.svg")),
            Err(PlotError::NotPng { .. })
        ));
        assert!(matches!(
            prepare_output(Path::new("fig")),
            Err(PlotError::NotPng { .. })
        ));
    }
}
