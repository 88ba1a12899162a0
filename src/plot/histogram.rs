//! Histograms with a log-scale probability axis: a grid of panels, or several series overlaid.

use super::range::{decade_label, log_decades, padded, tick_label};
use super::{
    drawing_error, fitted_text, prepare_output, text, PlotError, AXIS_LABEL_FONT_PX,
    CAPTION_FONT_PX, SERIES_COLOURS, TICK_FONT_PX, TITLE_FONT_PX, TITLE_HEIGHT_PX,
};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::Path;

/// Size of one panel of [`histograms_png`] in pixels (width, height).
pub const HISTOGRAM_PANEL_SIZE_PX: (u32, u32) = (600, 450);

/// Size of an [`overlaid_histograms_png`] figure in pixels (width, height).
pub const OVERLAID_HISTOGRAM_SIZE_PX: (u32, u32) = (1200, 800);

/// One panel of [`histograms_png`], e.g. the RR histogram at one noise level ξ.
#[derive(Debug, Clone, Copy)]
pub struct HistogramPanel<'a> {
    /// Panel caption, e.g. "ξ_cNa = 0.5 s".
    pub title: &'a str,
    /// x-axis description with unit, e.g. `"RR interval [s]"`.
    pub x_label: &'a str,
    /// Bin edges in the unit of `x_label`, finite and strictly increasing (at least two).
    pub bin_edges: &'a [f64],
    /// Probability of each bin (`bin_edges.len() - 1` values, dimensionless, summing to 1).
    /// Zero (and non-finite) bins are not drawn: they have no place on a log axis.
    pub probability: &'a [f64],
    /// Legend entry for the bars (e.g. "model, 10⁵ beats"); `None` draws no legend.
    pub series_label: Option<&'a str>,
}

/// One series of [`overlaid_histograms_png`], e.g. the RR histogram of one healthy subject.
#[derive(Debug, Clone, Copy)]
pub struct HistogramSeries<'a> {
    /// Legend entry, e.g. "subject 3".
    pub label: &'a str,
    /// Bin edges, finite and strictly increasing (at least two); each series may have its own.
    pub bin_edges: &'a [f64],
    /// Probability of each bin (`bin_edges.len() - 1` values, summing to 1); zero bins skipped.
    pub probability: &'a [f64],
}

/// Pixel size (width, height) of a [`histograms_png`] figure with `panels` panels in `columns`
/// columns: `min(columns, panels)` panel widths by `ceil(panels / columns)` panel heights plus
/// the title strip. `columns` of 0 is treated as 1 here (the plot call rejects it).
pub fn histograms_size_px(panels: usize, columns: usize) -> (u32, u32) {
    let columns = columns.max(1).min(panels.max(1));
    let rows = panels.max(1).div_ceil(columns);
    (
        HISTOGRAM_PANEL_SIZE_PX.0 * columns as u32,
        TITLE_HEIGHT_PX + HISTOGRAM_PANEL_SIZE_PX.1 * rows as u32,
    )
}

/// Writes a grid of histogram panels (row by row, `columns` per row) under one figure title,
/// like the paper's 2×2 "histograms of heart period T": filled bars on a log-scale probability
/// axis. Each panel has its own x range (the noise widens the distribution) and its own decade-
/// aligned y range.
///
/// # Errors
/// [`PlotError::BadLayout`] for no panels or zero columns; [`PlotError::LengthMismatch`] if a
/// panel's `probability` is not one shorter than `bin_edges`; [`PlotError::BadRange`] for
/// non-increasing or non-finite edges; [`PlotError::EmptyData`] for a panel without a positive
/// finite probability; the output errors of [`super::scatter_png`].
pub fn histograms_png(
    path: &Path,
    title: &str,
    panels: &[HistogramPanel],
    columns: usize,
) -> Result<(), PlotError> {
    if panels.is_empty() || columns == 0 {
        return Err(PlotError::BadLayout {
            reason: format!(
                "{} histogram panels in {columns} columns (need at least one of each)",
                panels.len()
            ),
        });
    }
    let series: Vec<Bins> = panels
        .iter()
        .map(|p| Bins::checked(&format!("panel '{}'", p.title), p.bin_edges, p.probability))
        .collect::<Result<_, _>>()?;
    prepare_output(path)?;
    let err = drawing_error(path);

    let (width, height) = histograms_size_px(panels.len(), columns);
    let columns = columns.min(panels.len());
    let rows = panels.len().div_ceil(columns);
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let body = root
        .titled(title, fitted_text(&root, title, TITLE_FONT_PX))
        .map_err(&err)?;
    for ((area, panel), bins) in body
        .split_evenly((rows, columns))
        .iter()
        .zip(panels)
        .zip(&series)
    {
        let mut chart = panel_chart(area, panel.title, panel.x_label, std::slice::from_ref(bins))
            .map_err(&err)?;
        let floor = chart.y_range().start;
        let colour = SERIES_COLOURS[0];
        let bars = bins
            .positive()
            .map(|(x0, x1, p)| Rectangle::new([(x0, floor), (x1, p)], colour.mix(0.55).filled()));
        let anno = chart.draw_series(bars).map_err(&err)?;
        if let Some(label) = panel.series_label {
            anno.label(label).legend(move |(x, y)| {
                Rectangle::new([(x, y - 6), (x + 18, y + 6)], colour.mix(0.55).filled())
            });
        }
        // Bar outlines on top, so neighbouring bars stay distinguishable.
        let outlines = bins
            .positive()
            .map(|(x0, x1, p)| Rectangle::new([(x0, floor), (x1, p)], colour.stroke_width(1)));
        chart.draw_series(outlines).map_err(&err)?;
        if panel.series_label.is_some() {
            draw_legend(&mut chart).map_err(&err)?;
        }
    }
    root.present().map_err(&err)?;
    Ok(())
}

/// Writes several histograms overlaid in one [`OVERLAID_HISTOGRAM_SIZE_PX`] panel as step
/// outlines in distinct colours with a legend — the paper's "histograms of RR intervals from
/// healthy subjects" figure (five subjects, log-scale probability).
///
/// # Errors
/// [`PlotError::EmptyData`] for no series or a series without a positive finite probability;
/// otherwise as [`histograms_png`].
pub fn overlaid_histograms_png(
    path: &Path,
    title: &str,
    x_label: &str,
    series: &[HistogramSeries],
) -> Result<(), PlotError> {
    if series.is_empty() {
        return Err(PlotError::EmptyData {
            what: format!("overlaid histograms '{title}' (no series)"),
        });
    }
    let bins: Vec<Bins> = series
        .iter()
        .map(|s| Bins::checked(&format!("series '{}'", s.label), s.bin_edges, s.probability))
        .collect::<Result<_, _>>()?;
    prepare_output(path)?;
    let err = drawing_error(path);

    let root = BitMapBackend::new(path, OVERLAID_HISTOGRAM_SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let body = root
        .titled(title, fitted_text(&root, title, TITLE_FONT_PX))
        .map_err(&err)?;
    let mut chart = panel_chart(&body, "", x_label, &bins).map_err(&err)?;
    let floor = chart.y_range().start;
    for (i, (s, b)) in series.iter().zip(&bins).enumerate() {
        let style = SERIES_COLOURS[i % SERIES_COLOURS.len()].stroke_width(2);
        let anno = chart
            .draw_series(b.step_runs(floor).map(|run| PathElement::new(run, style)))
            .map_err(&err)?;
        anno.label(s.label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
    }
    draw_legend(&mut chart).map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

/// A panel with a linear x axis and a log-scale y axis.
type LogChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, LogCoord<f64>>>;

/// What plotters returns when drawing on the bitmap backend fails.
type DrawError<'b> = DrawingAreaErrorKind<<BitMapBackend<'b> as DrawingBackend>::ErrorType>;

/// A chart on `area` whose x range covers every series' edges (with margin) and whose log y
/// range covers every positive probability in whole decades; mesh and labels drawn.
fn panel_chart<'a, 'b>(
    area: &'a DrawingArea<BitMapBackend<'b>, plotters::coord::Shift>,
    caption: &str,
    x_label: &str,
    bins: &[Bins],
) -> Result<LogChart<'a, 'b>, DrawError<'b>> {
    let x_lo = bins
        .iter()
        .map(|b| b.edges[0])
        .fold(f64::INFINITY, f64::min);
    let x_hi = bins
        .iter()
        .map(|b| b.edges[b.edges.len() - 1])
        .fold(f64::NEG_INFINITY, f64::max);
    let p_min = bins
        .iter()
        .map(|b| b.min_positive)
        .fold(f64::INFINITY, f64::min);
    let p_max = bins.iter().map(|b| b.max).fold(0.0, f64::max);
    let mut builder = ChartBuilder::on(area);
    builder
        .margin(15)
        .x_label_area_size(55)
        .y_label_area_size(75);
    if !caption.is_empty() {
        builder.caption(caption, fitted_text(area, caption, CAPTION_FONT_PX));
    }
    let mut chart =
        builder.build_cartesian_2d(padded(x_lo, x_hi), log_decades(p_min, p_max).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("probability (log scale)")
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .x_labels(HISTOGRAM_X_TICKS)
        .x_label_formatter(&|v| tick_label(*v, x_hi - x_lo, HISTOGRAM_X_TICKS))
        .y_label_formatter(&|v| decade_label(*v))
        .draw()?;
    Ok(chart)
}

/// Tick labels on a histogram's x axis: few enough that a narrow panel never runs them together.
const HISTOGRAM_X_TICKS: usize = 6;

fn draw_legend<'a, 'b: 'a>(chart: &mut LogChart<'a, 'b>) -> Result<(), DrawError<'b>> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.5))
        .label_font(text(TICK_FONT_PX))
        .draw()
}

/// Validated histogram data: edges finite and increasing, one probability per bin, at least one
/// positive finite probability.
struct Bins<'a> {
    edges: &'a [f64],
    probability: &'a [f64],
    min_positive: f64,
    max: f64,
}

impl<'a> Bins<'a> {
    fn checked(what: &str, edges: &'a [f64], probability: &'a [f64]) -> Result<Self, PlotError> {
        if edges.len() < 2 {
            return Err(PlotError::EmptyData {
                what: format!("{what} (fewer than two bin edges)"),
            });
        }
        if probability.len() != edges.len() - 1 {
            return Err(PlotError::LengthMismatch {
                what: format!("{what}: probabilities (one per bin, bin_edges.len() - 1)"),
                expected: edges.len() - 1,
                got: probability.len(),
            });
        }
        for (i, pair) in edges.windows(2).enumerate() {
            let increasing = pair[0].is_finite() && pair[1].is_finite() && pair[0] < pair[1];
            if !increasing {
                return Err(PlotError::BadRange {
                    what: format!("{what}: bin edges {i} and {}", i + 1),
                    low: pair[0],
                    high: pair[1],
                });
            }
        }
        let positive = probability
            .iter()
            .copied()
            .filter(|p| p.is_finite() && *p > 0.0);
        let min_positive = positive.clone().fold(f64::INFINITY, f64::min);
        let max = positive.fold(0.0, f64::max);
        if max <= 0.0 {
            return Err(PlotError::EmptyData {
                what: format!("{what} (no bin with a positive probability)"),
            });
        }
        Ok(Self {
            edges,
            probability,
            min_positive,
            max,
        })
    }

    /// `(left edge, right edge, probability)` of every bin that can be drawn on a log axis.
    fn positive(&self) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        self.edges
            .windows(2)
            .zip(self.probability)
            .filter(|(_, p)| p.is_finite() && **p > 0.0)
            .map(|(e, p)| (e[0], e[1], *p))
    }

    /// The histogram outline as polylines, one per run of consecutive drawable bins, each
    /// starting and ending on the axis floor (zero bins cannot be drawn on a log axis, so the
    /// outline drops to the floor around them).
    fn step_runs(&self, floor: f64) -> impl Iterator<Item = Vec<(f64, f64)>> + '_ {
        let mut i = 0;
        let n = self.probability.len();
        let drawable = |p: f64| p.is_finite() && p > 0.0;
        std::iter::from_fn(move || {
            while i < n && !drawable(self.probability[i]) {
                i += 1;
            }
            if i >= n {
                return None;
            }
            let mut run = vec![(self.edges[i], floor)];
            while i < n && drawable(self.probability[i]) {
                let p = self.probability[i];
                run.push((self.edges[i], p));
                run.push((self.edges[i + 1], p));
                i += 1;
            }
            run.push((self.edges[i], floor));
            Some(run)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_outline_drops_to_the_floor_around_zero_bins() {
        let edges = [0.0, 1.0, 2.0, 3.0, 4.0];
        let p = [0.5, 0.0, 0.3, 0.2];
        let bins = Bins::checked("t", &edges, &p).unwrap();
        let runs: Vec<_> = bins.step_runs(0.01).collect();
        assert_eq!(
            runs,
            vec![
                vec![(0.0, 0.01), (0.0, 0.5), (1.0, 0.5), (1.0, 0.01)],
                vec![
                    (2.0, 0.01),
                    (2.0, 0.3),
                    (3.0, 0.3),
                    (3.0, 0.2),
                    (4.0, 0.2),
                    (4.0, 0.01)
                ],
            ]
        );
        assert_eq!(bins.positive().count(), 3);
        assert_eq!((bins.min_positive, bins.max), (0.2, 0.5));
    }

    #[test]
    fn a_nan_edge_is_a_bad_range() {
        let e = Bins::checked("t", &[0.0, f64::NAN, 2.0], &[0.5, 0.5]).err();
        assert!(matches!(e, Some(PlotError::BadRange { .. })), "{e:?}");
    }

    #[test]
    fn size_follows_the_grid() {
        assert_eq!(histograms_size_px(4, 2), (1200, 950));
        assert_eq!(histograms_size_px(3, 2), (1200, 950));
        assert_eq!(histograms_size_px(1, 2), (600, 500));
        assert_eq!(histograms_size_px(6, 3), (1800, 950));
    }
}
