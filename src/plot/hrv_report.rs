//! The HRV report of one recording: four panels a reader checks an analysis with. The
//! tachogram (RR against time, corrected beats marked, the reported window shaded), the power
//! spectrum of that window with the VLF/LF/HF bands shaded and labelled, the Poincaré plot
//! with its SD1/SD2 ellipse, and the DFA log-log fluctuation plot with the α1/α2 fits.
//!
//! Like every figure here it only draws: the caller passes the analysis' own intermediate data
//! (PSD, fluctuation per scale, fitted lines). A panel whose data the window could not give
//! (too short for a PSD, too few beats for DFA) says why in its frame instead of failing the
//! figure; only an empty tachogram fails it.

use super::range::{finite_extent, padded};
use super::{
    drawing_error, fitted_text, prepare_output, text, PlotError, AXIS_LABEL_FONT_PX,
    CAPTION_FONT_PX, SERIES_COLOURS, TICK_FONT_PX, TITLE_FONT_PX,
};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Size of the report figure in pixels (width, height): a 2 × 2 grid of panels.
pub const HRV_REPORT_SIZE_PX: (u32, u32) = (1600, 1200);

/// Radius of the circles marking corrected beats in the tachogram (px).
const MARK_CORRECTED_RADIUS_PX: i32 = 4;
/// The method note in the spectrum panel (px).
const NOTE_FONT_PX: f64 = 15.0;

/// The RR series against time.
#[derive(Debug, Clone, Copy)]
pub struct Tachogram<'a> {
    /// Beat times [s].
    pub time_s: &'a [f64],
    /// RR interval ending at each beat [ms].
    pub rr_ms: &'a [f64],
    /// Indices into `time_s`/`rr_ms` of beats the artefact correction changed.
    pub corrected: &'a [usize],
    /// The window the other panels describe, `(start_s, end_s)`, shaded.
    pub window_s: Option<(f64, f64)>,
}

/// One frequency band of the spectrum panel.
#[derive(Debug, Clone, Copy)]
pub struct Band<'a> {
    /// Label, e.g. `"LF"`.
    pub name: &'a str,
    /// Lower edge [Hz].
    pub lo_hz: f64,
    /// Upper edge [Hz].
    pub hi_hz: f64,
    /// The band power to print beside the name [ms²], if computed.
    pub power_ms2: Option<f64>,
}

/// The power spectral density of the window.
#[derive(Debug, Clone, Copy)]
pub struct Spectrum<'a> {
    /// Frequencies [Hz], ascending.
    pub freq_hz: &'a [f64],
    /// PSD at each frequency [ms²/Hz].
    pub power_ms2_per_hz: &'a [f64],
    /// Bands to shade (VLF, LF, HF).
    pub bands: &'a [Band<'a>],
    /// Method line printed under the caption (estimator, segments), e.g. from `Method::summary`.
    pub note: &'a str,
}

/// The Poincaré plot of the window: RR(n+1) against RR(n).
#[derive(Debug, Clone, Copy)]
pub struct Poincare<'a> {
    /// The window's RR intervals [ms], in order.
    pub rr_ms: &'a [f64],
    /// SD1 [ms] (the ellipse's half-width across the identity line), if computed.
    pub sd1_ms: Option<f64>,
    /// SD2 [ms] (its half-length along the identity line), if computed.
    pub sd2_ms: Option<f64>,
}

/// One straight-line fit of the DFA panel, `log10 F = alpha · log10 n + intercept`.
#[derive(Debug, Clone, Copy)]
pub struct DfaFit<'a> {
    /// Label, e.g. `"α1"`.
    pub name: &'a str,
    /// Slope (the scaling exponent).
    pub alpha: f64,
    /// Intercept of the fit in log10 units.
    pub intercept: f64,
    /// Smallest and largest scale of the fit [beats].
    pub scales: (f64, f64),
}

/// Detrended fluctuation analysis of the window.
#[derive(Debug, Clone, Copy)]
pub struct Dfa<'a> {
    /// Box sizes [beats].
    pub scales: &'a [f64],
    /// Fluctuation F(n) at each scale [ms].
    pub fluctuation: &'a [f64],
    /// The fits to draw (α1, α2).
    pub fits: &'a [DfaFit<'a>],
}

/// A report figure: a panel's `Err` is the reason its data is not available, printed in it.
#[derive(Debug, Clone, Copy)]
pub struct HrvReport<'a> {
    /// Figure title (recording name, window, method).
    pub title: &'a str,
    pub tachogram: Tachogram<'a>,
    pub spectrum: Result<Spectrum<'a>, &'a str>,
    pub poincare: Result<Poincare<'a>, &'a str>,
    pub dfa: Result<Dfa<'a>, &'a str>,
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Writes `report` as a [`HRV_REPORT_SIZE_PX`] PNG at `path`.
///
/// # Errors
/// [`PlotError::EmptyData`] when the tachogram has no finite beat; [`PlotError::LengthMismatch`]
/// when paired slices differ in length; the output errors of [`super::scatter_png`].
pub fn hrv_report_png(path: &Path, report: &HrvReport) -> Result<(), PlotError> {
    check_lengths(report)?;
    let tacho = report.tachogram;
    let pairs = || finite_pairs(tacho.time_s, tacho.rr_ms);
    let empty = || PlotError::EmptyData {
        what: format!("tachogram of '{}'", report.title),
    };
    let t_extent = finite_extent(pairs().map(|p| p.0)).ok_or_else(empty)?;
    let rr_extent = finite_extent(pairs().map(|p| p.1)).ok_or_else(empty)?;
    prepare_output(path)?;
    let err = drawing_error(path);
    let root = BitMapBackend::new(path, HRV_REPORT_SIZE_PX).into_drawing_area();
    root.fill(&WHITE).map_err(&err)?;
    let body = root
        .titled(
            report.title,
            fitted_text(&root, report.title, TITLE_FONT_PX),
        )
        .map_err(&err)?;
    let panels = body.split_evenly((2, 2));
    draw_tachogram(&panels[0], &tacho, t_extent, rr_extent).map_err(&err)?;
    match report.spectrum {
        Ok(s) => draw_spectrum(&panels[1], &s),
        Err(why) => unavailable(&panels[1], "Power spectrum", why),
    }
    .map_err(&err)?;
    match report.poincare {
        Ok(p) => draw_poincare(&panels[2], &p),
        Err(why) => unavailable(&panels[2], "Poincaré plot", why),
    }
    .map_err(&err)?;
    match report.dfa {
        Ok(d) => draw_dfa(&panels[3], &d),
        Err(why) => unavailable(&panels[3], "DFA", why),
    }
    .map_err(&err)?;
    root.present().map_err(&err)?;
    Ok(())
}

fn check_lengths(report: &HrvReport) -> Result<(), PlotError> {
    let same = |what: &str, expected: usize, got: usize| {
        if expected == got {
            Ok(())
        } else {
            Err(PlotError::LengthMismatch {
                what: what.to_string(),
                expected,
                got,
            })
        }
    };
    let t = report.tachogram;
    same(
        "tachogram rr_ms (one per beat time)",
        t.time_s.len(),
        t.rr_ms.len(),
    )?;
    if let Ok(s) = report.spectrum {
        let (f, p) = (s.freq_hz.len(), s.power_ms2_per_hz.len());
        same("spectrum power (one per frequency)", f, p)?;
    }
    if let Ok(d) = report.dfa {
        let (n, f) = (d.scales.len(), d.fluctuation.len());
        same("DFA fluctuation (one per scale)", n, f)?;
    }
    Ok(())
}

fn finite_pairs<'a>(x: &'a [f64], y: &'a [f64]) -> impl Iterator<Item = (f64, f64)> + 'a {
    x.iter()
        .zip(y)
        .map(|(a, b)| (*a, *b))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
}

type DrawResult =
    Result<(), DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

/// The series legend of a panel at `position`, in the report's one style.
fn legend<'a, 'b: 'a, X, Y>(
    chart: &mut ChartContext<'a, BitMapBackend<'b>, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
) -> DrawResult
where
    X: plotters::coord::ranged1d::Ranged,
    Y: plotters::coord::ranged1d::Ranged,
{
    chart
        .configure_series_labels()
        .position(position)
        .label_font(text(TICK_FONT_PX))
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
}

/// A panel frame with its caption and the reason it has no data.
fn unavailable(area: &Area, caption: &str, why: &str) -> DrawResult {
    let inner = area.margin(10, 10, 10, 10);
    inner.draw(&Rectangle::new(
        [(0, 0), {
            let (w, h) = inner.dim_in_pixel();
            (w as i32 - 1, h as i32 - 1)
        }],
        BLACK.stroke_width(1),
    ))?;
    inner.draw_text(caption, &text(CAPTION_FONT_PX), (20, 15))?;
    let message = format!("not available: {why}");
    inner.draw_text(
        &message,
        &fitted_text(&inner, &message, AXIS_LABEL_FONT_PX),
        (20, 60),
    )?;
    Ok(())
}

fn draw_tachogram(
    area: &Area,
    tacho: &Tachogram,
    (t_lo, t_hi): (f64, f64),
    (rr_lo, rr_hi): (f64, f64),
) -> DrawResult {
    let to_min = |t: f64| (t - t_lo) / 60.0;
    let x_range = padded(0.0, to_min(t_hi));
    let y_range = padded(rr_lo, rr_hi);
    let mut chart = ChartBuilder::on(area)
        .caption("Tachogram", text(CAPTION_FONT_PX))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(x_range, y_range.clone())?;
    chart
        .configure_mesh()
        .x_desc(format!(
            "time since first beat [min] (first beat at {t_lo:.1} s)"
        ))
        .y_desc("RR [ms]")
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()?;
    if let Some((start_s, end_s)) = tacho.window_s {
        let shade = SERIES_COLOURS[2].mix(0.2).filled();
        chart.draw_series(std::iter::once(Rectangle::new(
            [
                (to_min(start_s), y_range.start),
                (to_min(end_s), y_range.end),
            ],
            shade,
        )))?;
    }
    let line: Vec<(f64, f64)> = finite_pairs(tacho.time_s, tacho.rr_ms)
        .map(|(t, rr)| (to_min(t), rr))
        .collect();
    chart.draw_series(std::iter::once(PathElement::new(
        line,
        SERIES_COLOURS[0].stroke_width(1),
    )))?;
    let marked = tacho
        .corrected
        .iter()
        .filter_map(|&i| Some((*tacho.time_s.get(i)?, *tacho.rr_ms.get(i)?)))
        .filter(|(t, rr)| t.is_finite() && rr.is_finite())
        .map(|(t, rr)| {
            Circle::new(
                (to_min(t), rr),
                MARK_CORRECTED_RADIUS_PX,
                SERIES_COLOURS[3].stroke_width(2),
            )
        });
    chart
        .draw_series(marked)?
        .label(format!("corrected beats ({})", tacho.corrected.len()))
        .legend(|(x, y)| {
            Circle::new(
                (x + 10, y),
                MARK_CORRECTED_RADIUS_PX,
                SERIES_COLOURS[3].stroke_width(2),
            )
        });
    legend(&mut chart, SeriesLabelPosition::LowerRight)?;
    Ok(())
}

fn draw_spectrum(area: &Area, spectrum: &Spectrum) -> DrawResult {
    let f_hi = spectrum
        .bands
        .iter()
        .map(|b| b.hi_hz)
        .fold(0.5_f64, f64::max);
    let shown = || {
        finite_pairs(spectrum.freq_hz, spectrum.power_ms2_per_hz).filter(move |(f, _)| *f <= f_hi)
    };
    let p_hi = shown().map(|p| p.1).fold(0.0_f64, f64::max);
    let p_hi = if p_hi > 0.0 { p_hi * 1.15 } else { 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption("Power spectrum of the window", text(CAPTION_FONT_PX))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(90)
        .build_cartesian_2d(0.0..f_hi, 0.0..p_hi)?;
    chart
        .configure_mesh()
        .x_desc("frequency [Hz]")
        .y_desc("PSD [ms²/Hz]")
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()?;
    for (i, band) in spectrum.bands.iter().enumerate() {
        let colour = SERIES_COLOURS[(i + 1) % SERIES_COLOURS.len()];
        chart.draw_series(std::iter::once(Rectangle::new(
            [(band.lo_hz, 0.0), (band.hi_hz, p_hi)],
            colour.mix(0.18).filled(),
        )))?;
        let label = match band.power_ms2 {
            Some(p) => format!("{} {p:.0} ms²", band.name),
            None => band.name.to_string(),
        };
        chart.draw_series(std::iter::once(Text::new(
            label,
            (band.lo_hz, p_hi * (0.97 - 0.06 * i as f64)),
            text(TICK_FONT_PX).color(&colour.mix(1.0)),
        )))?;
    }
    chart.draw_series(std::iter::once(PathElement::new(
        shown().collect::<Vec<_>>(),
        BLACK.stroke_width(2),
    )))?;
    // The method line, split at its clauses, in the quiet upper right of the spectrum.
    let note_style = text(NOTE_FONT_PX).color(&RGBColor(60, 60, 60));
    let lines = spectrum.note.split(", ");
    for (i, line) in lines.enumerate() {
        chart.draw_series(std::iter::once(Text::new(
            line.to_string(),
            (0.42 * f_hi, p_hi * (0.9 - 0.06 * i as f64)),
            note_style.clone(),
        )))?;
    }
    Ok(())
}

fn draw_poincare(area: &Area, p: &Poincare) -> DrawResult {
    let points: Vec<(f64, f64)> = p
        .rr_ms
        .windows(2)
        .map(|w| (w[0], w[1]))
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .collect();
    let (lo, hi) = finite_extent(points.iter().flat_map(|q| [q.0, q.1])).unwrap_or((0.0, 1.0));
    let range = padded(lo, hi);
    let mut chart = ChartBuilder::on(area)
        .caption("Poincaré plot of the window", text(CAPTION_FONT_PX))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(range.clone(), range.clone())?;
    chart
        .configure_mesh()
        .x_desc("RR(n) [ms]")
        .y_desc("RR(n+1) [ms]")
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()?;
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(range.start, range.start), (range.end, range.end)],
        RGBColor(150, 150, 150).stroke_width(1),
    )))?;
    chart.draw_series(
        points
            .iter()
            .map(|&q| Circle::new(q, 2, SERIES_COLOURS[0].mix(0.5).filled())),
    )?;
    if let (Some(sd1), Some(sd2)) = (p.sd1_ms, p.sd2_ms) {
        let n = points.len().max(1) as f64;
        let centre = points.iter().map(|q| q.0).sum::<f64>() / n;
        let r = std::f64::consts::FRAC_1_SQRT_2;
        let ellipse: Vec<(f64, f64)> = (0..=360)
            .map(|k| (k as f64).to_radians())
            .map(|a| {
                let (along, across) = (sd2 * a.cos(), sd1 * a.sin());
                (centre + r * (along - across), centre + r * (along + across))
            })
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                ellipse,
                SERIES_COLOURS[3].stroke_width(3),
            )))?
            .label(format!("SD1 {sd1:.1} ms, SD2 {sd2:.1} ms"))
            .legend(|(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], SERIES_COLOURS[3].stroke_width(3))
            });
        legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    }
    Ok(())
}

fn draw_dfa(area: &Area, dfa: &Dfa) -> DrawResult {
    let points: Vec<(f64, f64)> = finite_pairs(dfa.scales, dfa.fluctuation)
        .filter(|(n, f)| *n > 0.0 && *f > 0.0)
        .map(|(n, f)| (n.log10(), f.log10()))
        .collect();
    let (x_lo, x_hi) = finite_extent(points.iter().map(|q| q.0)).unwrap_or((0.0, 1.0));
    let (y_lo, y_hi) = finite_extent(points.iter().map(|q| q.1)).unwrap_or((0.0, 1.0));
    let mut chart = ChartBuilder::on(area)
        .caption("Detrended fluctuation analysis", text(CAPTION_FONT_PX))
        .margin(12)
        .x_label_area_size(50)
        .y_label_area_size(75)
        .build_cartesian_2d(padded(x_lo, x_hi), padded(y_lo, y_hi))?;
    chart
        .configure_mesh()
        .x_desc("log₁₀ n [beats]")
        .y_desc("log₁₀ F(n) [ms]")
        .axis_desc_style(text(AXIS_LABEL_FONT_PX))
        .label_style(text(TICK_FONT_PX))
        .draw()?;
    chart.draw_series(
        points
            .iter()
            .map(|&q| Circle::new(q, 4, SERIES_COLOURS[0].filled())),
    )?;
    for (i, fit) in dfa.fits.iter().enumerate() {
        let colour = SERIES_COLOURS[(i + 3) % SERIES_COLOURS.len()];
        let (a, b) = (fit.scales.0.log10(), fit.scales.1.log10());
        let line = vec![
            (a, fit.alpha * a + fit.intercept),
            (b, fit.alpha * b + fit.intercept),
        ];
        chart
            .draw_series(std::iter::once(PathElement::new(
                line,
                colour.stroke_width(3),
            )))?
            .label(format!(
                "{} = {:.3} (n {:.0}-{:.0})",
                fit.name, fit.alpha, fit.scales.0, fit.scales.1
            ))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(3))
            });
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft)?;
    Ok(())
}
