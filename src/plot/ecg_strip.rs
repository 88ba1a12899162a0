//! An ECG strip: the trace, the model's beat times as vertical lines, the samples that carry a
//! model R peak as dots, and wave labels (P, Q, R, S, T) placed by the caller.

use super::range::{finite_extent, padded};
use super::{
    drawing_error, fitted_text, prepare_output, text, PlotError, AXIS_LABEL_FONT_PX,
    CAPTION_FONT_PX, SERIES_COLOURS, TICK_FONT_PX, TITLE_FONT_PX,
};
use plotters::prelude::*;
use std::path::Path;

/// Pixel size of an ECG strip.
pub const ECG_STRIP_SIZE_PX: (u32, u32) = (1500, 500);

/// What [`ecg_strip_png`] draws.
#[derive(Debug, Clone, Copy)]
pub struct EcgStrip<'a> {
    pub title: &'a str,
    /// Sample times, s.
    pub t_s: &'a [f64],
    /// The ECG, mV, one value per time.
    pub ecg_mv: &'a [f64],
    /// The model's beat times, s (drawn as vertical lines).
    pub beat_times_s: &'a [f64],
    /// (time s, mV) of the samples marked as a model R peak.
    pub r_peaks: &'a [(f64, f64)],
    /// (time s, mV, label) of wave labels.
    pub labels: &'a [(f64, f64, &'a str)],
}

/// Writes the strip.
///
/// # Errors
/// [`PlotError::LengthMismatch`] if `t_s` and `ecg_mv` differ in length,
/// [`PlotError::EmptyData`] without a finite sample, and the output errors of the other figures.
pub fn ecg_strip_png(path: &Path, strip: &EcgStrip) -> Result<(), PlotError> {
    if strip.t_s.len() != strip.ecg_mv.len() {
        return Err(PlotError::LengthMismatch {
            what: "ECG strip: values (one per time)".to_string(),
            expected: strip.t_s.len(),
            got: strip.ecg_mv.len(),
        });
    }
    let pairs = || {
        strip
            .t_s
            .iter()
            .zip(strip.ecg_mv)
            .map(|(&t, &v)| (t, v))
            .filter(|(t, v)| t.is_finite() && v.is_finite())
    };
    let (Some((t_lo, t_hi)), Some((y_lo, y_hi))) = (
        finite_extent(pairs().map(|p| p.0)),
        finite_extent(pairs().map(|p| p.1)),
    ) else {
        return Err(PlotError::EmptyData {
            what: "ECG strip".to_string(),
        });
    };
    prepare_output(path)?;
    let err = drawing_error(path);
    let root = BitMapBackend::new(path, ECG_STRIP_SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let body = root
        .titled(strip.title, fitted_text(&root, strip.title, TITLE_FONT_PX))
        .map_err(&err)?;
    let y_range = padded(y_lo, y_hi + 0.15 * (y_hi - y_lo));
    let mut chart = ChartBuilder::on(&body)
        .margin_left(10)
        .margin_right(25)
        .margin_top(8)
        .x_label_area_size(60)
        .y_label_area_size(80)
        .build_cartesian_2d(t_lo..t_hi, y_range.clone())
        .map_err(&err)?;
    chart
        .configure_mesh()
        .x_desc("t [s] (model time)")
        .y_desc("ECG [mV]")
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()
        .map_err(&err)?;
    let beat_colour = SERIES_COLOURS[2];
    for &t in strip
        .beat_times_s
        .iter()
        .filter(|t| (t_lo..=t_hi).contains(*t))
    {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(t, y_range.start), (t, y_range.end)],
                beat_colour.stroke_width(1),
            )))
            .map_err(&err)?;
    }
    chart
        .draw_series(LineSeries::new(pairs(), SERIES_COLOURS[0].stroke_width(2)))
        .map_err(&err)?;
    let peak_colour = SERIES_COLOURS[1];
    chart
        .draw_series(
            strip
                .r_peaks
                .iter()
                .map(|&p| Circle::new(p, 5, peak_colour.filled())),
        )
        .map_err(&err)?;
    for &(t, v, label) in strip.labels {
        chart
            .draw_series(std::iter::once(Text::new(
                label.to_string(),
                (t, v + 0.04 * (y_hi - y_lo)),
                text(CAPTION_FONT_PX),
            )))
            .map_err(&err)?;
    }
    Ok(())
}
