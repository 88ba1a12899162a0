//! Heat maps over a two-parameter grid: one coloured cell per grid point, by category (a
//! regime) or by value (the RR spread), with marked lines (the paper's one-dimensional sweeps)
//! and a legend or colour bar beside the plot.

use super::{
    drawing_error, fitted_text, prepare_output, text, PlotError, AXIS_LABEL_FONT_PX, TICK_FONT_PX,
    TITLE_FONT_PX,
};
use plotters::prelude::*;
use std::path::Path;

/// Size of a heat-map figure in pixels (width, height).
pub const HEATMAP_SIZE_PX: (u32, u32) = (1300, 900);

/// Width of the legend or colour-bar strip at the right, px.
const LEGEND_WIDTH_PX: u32 = 300;

/// Colour of a cell without data (a point not computed).
const EMPTY_COLOUR: RGBColor = RGBColor(255, 255, 255);

/// The viridis colour ramp at five stops (perceptually uniform, readable in grey scale and by
/// readers with the common colour-vision deficiencies).
const VIRIDIS: [(f64, RGBColor); 5] = [
    (0.0, RGBColor(68, 1, 84)),
    (0.25, RGBColor(59, 82, 139)),
    (0.5, RGBColor(33, 145, 140)),
    (0.75, RGBColor(94, 201, 98)),
    (1.0, RGBColor(253, 231, 37)),
];

/// What one cell shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum HeatCell {
    /// Category number, an index into [`Colouring::Categories`].
    Category(usize),
    /// A value on the colour ramp of [`Colouring::Values`]; non-finite values are empty.
    Value(f64),
    /// No data.
    Empty,
}

/// How cells are coloured.
#[derive(Debug, Clone, Copy)]
pub enum Colouring<'a> {
    /// One colour per category, listed in the legend as `(label, colour)`.
    Categories(&'a [(&'a str, RGBColor)]),
    /// Values from their minimum to their maximum on the viridis ramp, with a colour bar
    /// titled `label` (with unit).
    Values { label: &'a str },
}

/// A straight line across the plot at `x = value` (`horizontal: false`) or `y = value`.
#[derive(Debug, Clone, Copy)]
pub struct MarkedLine<'a> {
    /// Whether the line is `y = value` (else `x = value`).
    pub horizontal: bool,
    /// Where, in the axis' unit.
    pub value: f64,
    /// Its legend entry, e.g. "paper Fig. 4: θ_vNa = 1.65 s".
    pub label: &'a str,
}

/// A heat map.
#[derive(Debug, Clone, Copy)]
pub struct Heatmap<'a> {
    /// Figure title.
    pub title: &'a str,
    /// x-axis description with unit.
    pub x_label: &'a str,
    /// y-axis description with unit.
    pub y_label: &'a str,
    /// Cell centres along x, strictly increasing.
    pub x_values: &'a [f64],
    /// Cell centres along y, strictly increasing.
    pub y_values: &'a [f64],
    /// `x_values.len() × y_values.len()` cells, x fastest.
    pub cells: &'a [HeatCell],
    /// Categories or a value ramp.
    pub colouring: Colouring<'a>,
    /// Lines to mark.
    pub lines: &'a [MarkedLine<'a>],
}

/// Cell edges around `centres`: half-way between neighbours, and half a spacing beyond the
/// ends (± 0.5 for a single value).
fn edges(centres: &[f64]) -> Vec<f64> {
    let n = centres.len();
    if n == 1 {
        return vec![centres[0] - 0.5, centres[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(centres[0] - (centres[1] - centres[0]) / 2.0);
    e.extend(centres.windows(2).map(|w| (w[0] + w[1]) / 2.0));
    e.push(centres[n - 1] + (centres[n - 1] - centres[n - 2]) / 2.0);
    e
}

/// The viridis colour at `t` in [0, 1].
pub fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let upper = VIRIDIS
        .iter()
        .position(|(s, _)| *s >= t)
        .unwrap_or(4)
        .max(1);
    let ((s0, c0), (s1, c1)) = (VIRIDIS[upper - 1], VIRIDIS[upper]);
    let f = (t - s0) / (s1 - s0);
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    RGBColor(mix(c0.0, c1.0), mix(c0.1, c1.1), mix(c0.2, c1.2))
}

fn check(fig: &Heatmap) -> Result<(), PlotError> {
    for (what, values) in [("x values", fig.x_values), ("y values", fig.y_values)] {
        if values.is_empty() {
            return Err(PlotError::EmptyData {
                what: format!("heat map '{}' {what}", fig.title),
            });
        }
        if let Some(w) = values
            .windows(2)
            .find(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less))
        {
            return Err(PlotError::BadRange {
                what: format!("heat map {what}"),
                low: w[0],
                high: w[1],
            });
        }
    }
    let expected = fig.x_values.len() * fig.y_values.len();
    if fig.cells.len() != expected {
        return Err(PlotError::LengthMismatch {
            what: "heat map cells".into(),
            expected,
            got: fig.cells.len(),
        });
    }
    Ok(())
}

/// Writes `fig` as a [`HEATMAP_SIZE_PX`] PNG at `path`.
///
/// # Errors
/// [`PlotError::EmptyData`] for an axis without values, [`PlotError::BadRange`] for axis values
/// that do not increase, [`PlotError::LengthMismatch`] for a wrong number of cells; the output
/// errors of [`super::scatter_png`].
pub fn heatmap_png(path: &Path, fig: &Heatmap) -> Result<(), PlotError> {
    check(fig)?;
    prepare_output(path)?;
    let err = drawing_error(path);
    let root = BitMapBackend::new(path, HEATMAP_SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let (plot_area, legend_area) = root.split_horizontally(HEATMAP_SIZE_PX.0 - LEGEND_WIDTH_PX);
    let (xe, ye) = (edges(fig.x_values), edges(fig.y_values));
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(fig.title, fitted_text(&plot_area, fig.title, TITLE_FONT_PX))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(xe[0]..xe[xe.len() - 1], ye[0]..ye[ye.len() - 1])
        .map_err(&err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(fig.x_label)
        .y_desc(fig.y_label)
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()
        .map_err(&err)?;
    let finite = fig.cells.iter().filter_map(|c| match c {
        HeatCell::Value(v) if v.is_finite() => Some(*v),
        _ => None,
    });
    let (lo, hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    let colour_of = |cell: &HeatCell| match (cell, fig.colouring) {
        (HeatCell::Category(k), Colouring::Categories(cats)) => {
            cats.get(*k).map_or(EMPTY_COLOUR, |c| c.1)
        }
        (HeatCell::Value(v), Colouring::Values { .. }) if v.is_finite() => {
            viridis(if hi > lo { (v - lo) / (hi - lo) } else { 0.5 })
        }
        _ => EMPTY_COLOUR,
    };
    let nx = fig.x_values.len();
    let rects = fig.cells.iter().enumerate().map(|(i, cell)| {
        let (ix, iy) = (i % nx, i / nx);
        Rectangle::new(
            [(xe[ix], ye[iy]), (xe[ix + 1], ye[iy + 1])],
            colour_of(cell).filled(),
        )
    });
    chart.draw_series(rects).map_err(&err)?;
    for (k, line) in fig.lines.iter().enumerate() {
        let points = if line.horizontal {
            vec![(xe[0], line.value), (xe[xe.len() - 1], line.value)]
        } else {
            vec![(line.value, ye[0]), (line.value, ye[ye.len() - 1])]
        };
        let style = if k % 2 == 0 { WHITE } else { BLACK }.stroke_width(3);
        chart
            .draw_series(LineSeries::new(points, style))
            .map_err(&err)?;
    }
    draw_legend(&legend_area, fig, (lo, hi)).map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>;

/// The legend strip: categories or the colour bar, then the marked lines.
fn draw_legend<'b>(
    area: &Area<'b>,
    fig: &Heatmap,
    (lo, hi): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<<BitMapBackend<'b> as DrawingBackend>::ErrorType>> {
    let style = text(TICK_FONT_PX);
    let mut y = 90;
    match fig.colouring {
        Colouring::Categories(cats) => {
            for (label, colour) in cats {
                area.draw(&Rectangle::new([(10, y), (34, y + 20)], colour.filled()))?;
                area.draw(&Rectangle::new(
                    [(10, y), (34, y + 20)],
                    BLACK.stroke_width(1),
                ))?;
                area.draw_text(label, &style, (44, y + 2))?;
                y += 30;
            }
        }
        Colouring::Values { label } => {
            area.draw_text(label, &style, (10, y - 30))?;
            let height = 400;
            for step in 0..height {
                let t = 1.0 - f64::from(step) / f64::from(height - 1);
                area.draw(&Rectangle::new(
                    [(10, y + step), (40, y + step + 1)],
                    viridis(t).filled(),
                ))?;
            }
            if lo.is_finite() {
                for (t, v) in [(0.0, hi), (0.5, (lo + hi) / 2.0), (1.0, lo)] {
                    let py = y + (t * f64::from(height - 1)) as i32;
                    area.draw_text(&format!("{v:.3}"), &style, (50, py - 8))?;
                }
            }
            y += height + 30;
        }
    }
    for (k, line) in fig.lines.iter().enumerate() {
        let colour = if k % 2 == 0 {
            RGBColor(200, 200, 200)
        } else {
            BLACK
        };
        area.draw(&PathElement::new(
            vec![(10, y + 10), (34, y + 10)],
            colour.stroke_width(3),
        ))?;
        area.draw_text(line.label, &style, (44, y + 2))?;
        y += 30;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edges_lie_half_way_and_the_ramp_spans_viridis() {
        assert_eq!(edges(&[0.0, 1.0, 3.0]), vec![-0.5, 0.5, 2.0, 4.0]);
        assert_eq!(edges(&[2.0]), vec![1.5, 2.5]);
        assert_eq!(viridis(0.0), VIRIDIS[0].1);
        assert_eq!(viridis(1.0), VIRIDIS[4].1);
        assert_eq!(viridis(0.5), VIRIDIS[2].1);
    }

    #[test]
    fn a_wrong_cell_count_is_refused_before_any_file_is_made() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("m.png");
        let fig = Heatmap {
            title: "t",
            x_label: "x",
            y_label: "y",
            x_values: &[0.0, 1.0],
            y_values: &[0.0],
            cells: &[HeatCell::Value(1.0)],
            colouring: Colouring::Values { label: "v" },
            lines: &[],
        };
        assert!(matches!(
            heatmap_png(&path, &fig),
            Err(PlotError::LengthMismatch { .. })
        ));
        assert!(!path.exists());
    }
}
