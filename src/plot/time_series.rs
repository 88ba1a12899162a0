//! Vertically stacked time traces sharing one time axis (the paper's Fig. 3 layout).

use super::range::{finite_extent, padded};
use super::{
    drawing_error, fitted_text, prepare_output, text, PlotError, AXIS_LABEL_FONT_PX,
    SERIES_COLOURS, TICK_FONT_PX, TITLE_FONT_PX, TITLE_HEIGHT_PX,
};
use plotters::prelude::*;
use std::path::Path;

/// Width of a time-series figure in pixels.
const WIDTH_PX: u32 = 1200;
/// Height of one trace panel in pixels (the bottom panel gets [`X_AXIS_EXTRA_PX`] more for the
/// time axis description).
const PANEL_HEIGHT_PX: u32 = 180;
/// Extra height of the bottom panel, holding the shared time-axis description.
const X_AXIS_EXTRA_PX: u32 = 35;
/// Up to this many markers are drawn as 2 px radius circles; more as 1 px radius circles.
const LARGE_MARKERS_UP_TO: usize = 5_000;

/// One trace of [`time_series_png`].
#[derive(Debug, Clone, Copy)]
pub struct TracePanel<'a> {
    /// y-axis description with unit, e.g. `"p [mmHg]"`, `"ν_s(t − θ_cNa) [Hz]"`, `"T [s]"`.
    pub y_label: &'a str,
    /// Sample (or beat) times in seconds, one per value, ascending.
    pub t_s: &'a [f64],
    /// Values in the unit of `y_label`; pairs with a NaN/inf time or value are skipped (a line
    /// is broken there rather than bridged).
    pub values: &'a [f64],
    /// `true`: one marker per value (RR interval per beat); `false`: a continuous line (sampled
    /// signals such as pressure).
    pub points: bool,
}

/// Pixel size (width, height) of a [`time_series_png`] figure with `panels` panels.
pub fn time_series_size_px(panels: usize) -> (u32, u32) {
    (
        WIDTH_PX,
        TITLE_HEIGHT_PX + PANEL_HEIGHT_PX * panels.max(1) as u32 + X_AXIS_EXTRA_PX,
    )
}

/// Writes the panels stacked top to bottom under `title`, all sharing the time range of the
/// finite data (so a beat in one panel lines up with the pressure wave above it); the time axis
/// description `x_label` (e.g. `"t [s]"`) appears once, under the bottom panel.
///
/// Lines with more samples than the panel is wide are reduced per pixel column to the first,
/// minimum, maximum and last sample (M4), which draws the same picture as the full series.
///
/// # Errors
/// [`PlotError::EmptyData`] for no panels or a panel without a finite `(t, value)` pair;
/// [`PlotError::LengthMismatch`] if a panel's `t_s` and `values` differ in length; the output
/// errors of [`super::scatter_png`].
pub fn time_series_png(
    path: &Path,
    title: &str,
    x_label: &str,
    panels: &[TracePanel],
) -> Result<(), PlotError> {
    if panels.is_empty() {
        return Err(PlotError::EmptyData {
            what: format!("time series '{title}' (no panels)"),
        });
    }
    let mut t_extent: Option<(f64, f64)> = None;
    let mut y_extents = Vec::with_capacity(panels.len());
    for (i, panel) in panels.iter().enumerate() {
        let what = || format!("time-series panel {i} '{}'", panel.y_label);
        if panel.t_s.len() != panel.values.len() {
            return Err(PlotError::LengthMismatch {
                what: format!("{}: values (one per time)", what()),
                expected: panel.t_s.len(),
                got: panel.values.len(),
            });
        }
        let t = finite_extent(finite_pairs(panel).map(|p| p.0));
        let y = finite_extent(finite_pairs(panel).map(|p| p.1));
        let (Some(t), Some(y)) = (t, y) else {
            return Err(PlotError::EmptyData { what: what() });
        };
        t_extent = Some(match t_extent {
            None => t,
            Some((lo, hi)) => (lo.min(t.0), hi.max(t.1)),
        });
        y_extents.push(y);
    }
    let (t_lo, t_hi) = t_extent.expect("at least one panel was checked");
    let t_range = if t_hi > t_lo {
        // Lines start and end at the frame, as in the paper; markers get a little room.
        let pad = if panels.iter().any(|p| p.points) {
            0.01 * (t_hi - t_lo)
        } else {
            0.0
        };
        (t_lo - pad)..(t_hi + pad)
    } else {
        padded(t_lo, t_hi)
    };
    prepare_output(path)?;
    let err = drawing_error(path);

    let root = BitMapBackend::new(path, time_series_size_px(panels.len())).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let body = root
        .titled(title, fitted_text(&root, title, TITLE_FONT_PX))
        .map_err(&err)?;
    let breaks: Vec<u32> = (1..panels.len() as u32)
        .map(|i| i * PANEL_HEIGHT_PX)
        .collect();
    let areas = body.split_by_breakpoints([] as [u32; 0], breaks);
    let colour = SERIES_COLOURS[0];
    for (i, ((area, panel), &(y_lo, y_hi))) in areas.iter().zip(panels).zip(&y_extents).enumerate()
    {
        let last = i + 1 == panels.len();
        let mut chart = ChartBuilder::on(area)
            .margin_left(10)
            .margin_right(25)
            .margin_top(8)
            .x_label_area_size(if last { 25 + X_AXIS_EXTRA_PX } else { 25 })
            .y_label_area_size(95)
            .build_cartesian_2d(t_range.clone(), padded(y_lo, y_hi))
            .map_err(&err)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc(panel.y_label)
            .y_labels(5)
            .axis_desc_style(text(AXIS_LABEL_FONT_PX))
            .label_style(text(TICK_FONT_PX));
        if last {
            mesh.x_desc(x_label);
        }
        mesh.draw().map_err(&err)?;

        if panel.points {
            let radius = if panel.t_s.len() <= LARGE_MARKERS_UP_TO {
                2
            } else {
                1
            };
            chart
                .draw_series(finite_pairs(panel).map(|p| Circle::new(p, radius, colour.filled())))
                .map_err(&err)?;
        } else {
            let width_px = chart.plotting_area().dim_in_pixel().0.max(1);
            let px_per_s = f64::from(width_px) / (t_range.end - t_range.start);
            let style = colour.stroke_width(1);
            for run in LineRuns::new(panel, t_range.start, px_per_s) {
                chart
                    .draw_series(std::iter::once(PathElement::new(run, style)))
                    .map_err(&err)?;
            }
        }
    }
    root.present().map_err(&err)?;
    Ok(())
}

fn finite_pairs<'a>(panel: &'a TracePanel) -> impl Iterator<Item = (f64, f64)> + 'a {
    panel
        .t_s
        .iter()
        .zip(panel.values)
        .map(|(t, v)| (*t, *v))
        .filter(|(t, v)| t.is_finite() && v.is_finite())
}

/// The polylines of a line panel: one per run of finite samples (a NaN breaks the line), each
/// reduced per pixel column to at most first/min/max/last sample (M4 decimation).
struct LineRuns<'a> {
    t_s: &'a [f64],
    values: &'a [f64],
    next: usize,
    t0_s: f64,
    px_per_s: f64,
}

impl<'a> LineRuns<'a> {
    fn new(panel: &TracePanel<'a>, t0_s: f64, px_per_s: f64) -> Self {
        Self {
            t_s: panel.t_s,
            values: panel.values,
            next: 0,
            t0_s,
            px_per_s,
        }
    }

    fn column(&self, t_s: f64) -> i64 {
        ((t_s - self.t0_s) * self.px_per_s).floor() as i64
    }
}

impl Iterator for LineRuns<'_> {
    type Item = Vec<(f64, f64)>;

    fn next(&mut self) -> Option<Self::Item> {
        let finite = |i: usize| self.t_s[i].is_finite() && self.values[i].is_finite();
        let n = self.t_s.len();
        while self.next < n && !finite(self.next) {
            self.next += 1;
        }
        if self.next >= n {
            return None;
        }
        let mut run = Vec::new();
        // Indices of first, min, max, last sample of the current pixel column.
        let mut bucket: Option<(i64, [usize; 4])> = None;
        let flush = |run: &mut Vec<(f64, f64)>, idx: [usize; 4]| {
            let mut idx = idx;
            idx.sort_unstable();
            let mut previous = None;
            for i in idx {
                if previous != Some(i) {
                    run.push((self.t_s[i], self.values[i]));
                    previous = Some(i);
                }
            }
        };
        while self.next < n && finite(self.next) {
            let i = self.next;
            let column = self.column(self.t_s[i]);
            match &mut bucket {
                Some((c, idx)) if *c == column => {
                    if self.values[i] < self.values[idx[1]] {
                        idx[1] = i;
                    }
                    if self.values[i] > self.values[idx[2]] {
                        idx[2] = i;
                    }
                    idx[3] = i;
                }
                _ => {
                    if let Some((_, idx)) = bucket {
                        flush(&mut run, idx);
                    }
                    bucket = Some((column, [i; 4]));
                }
            }
            self.next += 1;
        }
        if let Some((_, idx)) = bucket {
            flush(&mut run, idx);
        }
        Some(run)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn runs(t_s: &[f64], values: &[f64], px_per_s: f64) -> Vec<Vec<(f64, f64)>> {
        let panel = TracePanel {
            y_label: "x",
            t_s,
            values,
            points: false,
        };
        LineRuns::new(&panel, 0.0, px_per_s).collect()
    }

    #[test]
    fn a_nan_breaks_the_line_instead_of_bridging_it() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0];
        let v = [1.0, 2.0, f64::NAN, 4.0, 5.0];
        let r = runs(&t, &v, 100.0);
        assert_eq!(
            r,
            vec![vec![(0.0, 1.0), (1.0, 2.0)], vec![(3.0, 4.0), (4.0, 5.0)]]
        );
    }

    #[test]
    fn sparse_samples_are_kept_exactly() {
        let t: Vec<f64> = (0..50).map(f64::from).collect();
        let v: Vec<f64> = t.iter().map(|t| t * t).collect();
        let r = runs(&t, &v, 10.0); // 10 px per sample: one sample per column
        assert_eq!(r.len(), 1);
        assert_eq!(
            r[0],
            t.iter().copied().zip(v.iter().copied()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn dense_samples_keep_first_min_max_last_of_each_pixel_column() {
        // 1000 samples over 10 px: each column keeps at most 4, and the extremes survive.
        let t: Vec<f64> = (0..1000).map(|i| f64::from(i) * 0.01).collect();
        let v: Vec<f64> = t.iter().map(|t| (t * 7.0).sin()).collect();
        let r = runs(&t, &v, 1.0);
        assert_eq!(r.len(), 1);
        let kept = &r[0];
        assert!(kept.len() <= 4 * 10, "kept {}", kept.len());
        let max = kept.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = kept.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        let true_max = v.iter().copied().fold(f64::MIN, f64::max);
        let true_min = v.iter().copied().fold(f64::MAX, f64::min);
        assert_eq!((min, max), (true_min, true_max));
        assert_eq!(kept[0], (t[0], v[0]));
        assert_eq!(kept[kept.len() - 1], (t[999], v[999]));
        assert!(
            kept.windows(2).all(|w| w[0].0 <= w[1].0),
            "kept in time order"
        );
    }
}
