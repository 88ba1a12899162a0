//! The bifurcation diagram: one panel of many small dots.

use super::range::{finite_extent, padded};
use super::{
    drawing_error, fitted_text, prepare_output, text, PlotError, AXIS_LABEL_FONT_PX,
    SERIES_COLOURS, TICK_FONT_PX, TITLE_FONT_PX,
};
use plotters::prelude::*;
use std::path::Path;

/// Size of a scatter figure in pixels (width, height).
pub const SCATTER_SIZE_PX: (u32, u32) = (1200, 800);

/// Above this many points dots are 1 px, so dense bands stay resolved.
const ONE_PIXEL_DOTS_ABOVE: usize = 200_000;
/// Above this many points (and up to [`ONE_PIXEL_DOTS_ABOVE`]) dots are 2×2 px; fewer get 3×3.
const TWO_PIXEL_DOTS_ABOVE: usize = 20_000;

/// A scatter figure, e.g. the bifurcation diagram "RR interval against θ_cNa": one dot per beat
/// per swept parameter value.
#[derive(Debug, Clone, Copy)]
pub struct Scatter<'a> {
    /// Figure title, e.g. "RR intervals against θ_cNa (θ_vNa = 1.65 s)".
    pub title: &'a str,
    /// x-axis description with unit, e.g. `"θ_cNa [s]"`.
    pub x_label: &'a str,
    /// y-axis description with unit, e.g. `"RR interval [s]"`.
    pub y_label: &'a str,
    /// `(x, y)` in the units of the labels; pairs with a NaN/inf coordinate are skipped.
    pub points: &'a [(f64, f64)],
}

/// Writes `fig` as a [`SCATTER_SIZE_PX`] PNG at `path`.
///
/// Built for bifurcation diagrams with up to ~10⁶ points: the points are rasterised into a
/// pixel-occupancy mask first (one allocation for the whole plot area), and each occupied pixel
/// is painted once, so overlapping beats cost nothing extra. Dot size shrinks as the count grows
/// (3, 2, then 1 px).
///
/// # Errors
/// [`PlotError::EmptyData`] if no point has two finite coordinates; [`PlotError::NotPng`],
/// [`PlotError::Io`], [`PlotError::Drawing`] for the output.
pub fn scatter_png(path: &Path, fig: &Scatter) -> Result<(), PlotError> {
    let finite = || {
        fig.points
            .iter()
            .copied()
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    };
    let count = finite().count();
    let empty = || PlotError::EmptyData {
        what: format!("scatter '{}'", fig.title),
    };
    let (x_lo, x_hi) = finite_extent(finite().map(|p| p.0)).ok_or_else(empty)?;
    let (y_lo, y_hi) = finite_extent(finite().map(|p| p.1)).ok_or_else(empty)?;
    prepare_output(path)?;
    let err = drawing_error(path);

    let root = BitMapBackend::new(path, SCATTER_SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let mut chart = ChartBuilder::on(&root)
        .caption(fig.title, fitted_text(&root, fig.title, TITLE_FONT_PX))
        .margin(20)
        .x_label_area_size(60)
        .y_label_area_size(90)
        .build_cartesian_2d(padded(x_lo, x_hi), padded(y_lo, y_hi))
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc(fig.x_label)
        .y_desc(fig.y_label)
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()
        .map_err(&err)?;

    let (x_px, y_px) = chart.plotting_area().get_pixel_range();
    let width = (x_px.end - x_px.start).max(0) as usize;
    let height = (y_px.end - y_px.start).max(0) as usize;
    let dot = if count > ONE_PIXEL_DOTS_ABOVE {
        1
    } else if count > TWO_PIXEL_DOTS_ABOVE {
        2
    } else {
        3
    };
    let mut occupied = vec![false; width * height];
    for point in finite() {
        let (bx, by) = chart.backend_coord(&point);
        // Top-left corner of the dot, centred on the point, relative to the plot area.
        let x0 = (bx - x_px.start - (dot - 1) / 2) as i64;
        let y0 = (by - y_px.start - (dot - 1) / 2) as i64;
        for dy in 0..dot as i64 {
            let row = y0 + dy;
            if row < 0 || row >= height as i64 {
                continue;
            }
            for dx in 0..dot as i64 {
                let col = x0 + dx;
                if col >= 0 && col < width as i64 {
                    occupied[row as usize * width + col as usize] = true;
                }
            }
        }
    }
    let colour = SERIES_COLOURS[0];
    for (i, _) in occupied.iter().enumerate().filter(|(_, set)| **set) {
        let pixel = (
            x_px.start + (i % width) as i32,
            y_px.start + (i / width) as i32,
        );
        root.draw_pixel(pixel, &colour).map_err(&err)?;
    }
    root.present().map_err(&err)?;
    Ok(())
}
