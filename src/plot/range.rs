//! Axis ranges: finite-only extents with a margin, constant data padded, decade-aligned log ranges.

use std::ops::Range;

/// Fraction of the data span added on each side of a linear axis, so extreme points do not sit
/// on the frame.
pub const MARGIN_FRACTION: f64 = 0.05;

/// Half-width added around constant data, relative to its magnitude (all RR = 0.8 s gives
/// 0.76 … 0.84 s).
pub const CONSTANT_PAD_FRACTION: f64 = 0.05;

/// Half-width used when constant data is exactly zero (no magnitude to scale by).
pub const ZERO_PAD: f64 = 1.0;

/// Minimum and maximum of the finite values, or `None` if there are none.
pub fn finite_extent(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc, v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// A linear axis range around `[lo, hi]` with [`MARGIN_FRACTION`] on each side; a zero-width
/// extent (constant data) is widened by [`CONSTANT_PAD_FRACTION`] of its magnitude, or
/// [`ZERO_PAD`] around zero, so the axis still has ticks.
pub fn padded(lo: f64, hi: f64) -> Range<f64> {
    let span = hi - lo;
    let magnitude = lo.abs().max(hi.abs());
    // A span below a few ulps of the magnitude is rounding noise: treat the data as constant.
    if span <= magnitude * 1e-12 || span == 0.0 {
        let mid = 0.5 * (lo + hi);
        let pad = if mid == 0.0 {
            ZERO_PAD
        } else {
            mid.abs() * CONSTANT_PAD_FRACTION
        };
        return (mid - pad)..(mid + pad);
    }
    let pad = span * MARGIN_FRACTION;
    (lo - pad)..(hi + pad)
}

/// A decade-aligned log range covering the positive values `[min_pos, max]`: from the power of
/// ten at or below `min_pos` to the power of ten at or above `max` (at least one decade), so the
/// log axis always shows labelled decade ticks.
pub fn log_decades(min_pos: f64, max: f64) -> Range<f64> {
    debug_assert!(min_pos > 0.0 && max >= min_pos);
    let lo_exp = min_pos.log10().floor();
    let mut hi_exp = max.log10().ceil();
    if hi_exp <= lo_exp {
        hi_exp = lo_exp + 1.0;
    }
    // Widen by a hair: plotters places log ticks from `ceil(ln(start) / ln(10))` and stops at
    // `val <= end`, and rounding would otherwise drop the bottom or top decade's label.
    10f64.powf(lo_exp) * (1.0 - LOG_RANGE_SLACK)..10f64.powf(hi_exp) * (1.0 + LOG_RANGE_SLACK)
}

/// Relative widening of a decade-aligned log range so both end decades keep their tick.
const LOG_RANGE_SLACK: f64 = 1e-9;

/// Tick label for a log axis: decades as `10⁻³` (superscripts are in DejaVu Sans), `1` for 10⁰,
/// `10` for 10¹; the intermediate (2…9 × decade) ticks stay unlabelled to avoid clutter.
pub fn decade_label(value: f64) -> String {
    if value.is_nan() || value <= 0.0 {
        return String::new();
    }
    let exp = value.log10();
    let rounded = exp.round();
    if (exp - rounded).abs() > 1e-6 {
        return String::new();
    }
    match rounded as i32 {
        0 => "1".to_string(),
        1 => "10".to_string(),
        e => format!("10{}", superscript(e)),
    }
}

fn superscript(e: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut s = String::new();
    if e < 0 {
        s.push('⁻');
    }
    for c in e.unsigned_abs().to_string().chars() {
        s.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    s
}

/// A tick label for `value` on an axis spanning `span` with about `ticks` labels: just enough
/// decimals to tell neighbouring ticks apart (a histogram of a nearly constant RR series spans
/// a millisecond, and "0.9323" must not come out as "0.93").
pub fn tick_label(value: f64, span: f64, ticks: usize) -> String {
    let step = (span / ticks.max(1) as f64).abs();
    let decimals = if step > 0.0 && step.is_finite() {
        (-step.log10().floor()).clamp(0.0, 9.0) as usize
    } else {
        3
    };
    format!("{value:.decimals$}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finite_extent_ignores_nan_and_infinities() {
        let e = finite_extent([f64::NAN, 2.0, f64::INFINITY, -1.0, f64::NEG_INFINITY]);
        assert_eq!(e, Some((-1.0, 2.0)));
        assert_eq!(finite_extent([f64::NAN, f64::INFINITY]), None);
        assert_eq!(finite_extent(std::iter::empty()), None);
    }

    #[test]
    fn constant_data_gets_a_range_around_its_value() {
        let r = padded(0.8, 0.8);
        assert!(
            (r.start - 0.76).abs() < 1e-12 && (r.end - 0.84).abs() < 1e-12,
            "{r:?}"
        );
        let z = padded(0.0, 0.0);
        assert_eq!(z, -1.0..1.0);
    }

    #[test]
    fn linear_range_has_a_five_percent_margin() {
        let r = padded(0.0, 10.0);
        assert!(
            (r.start + 0.5).abs() < 1e-12 && (r.end - 10.5).abs() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn log_range_is_decade_aligned_and_at_least_one_decade() {
        let r = log_decades(3e-4, 0.2);
        assert!(
            (r.start / 1e-4 - 1.0).abs() < 1e-6 && (r.end - 1.0).abs() < 1e-6,
            "{r:?}"
        );
        assert!(r.start <= 1e-4 && r.end >= 1.0, "end decades inside: {r:?}");
        let one = log_decades(0.5, 0.5);
        assert!(
            (one.start / 0.1 - 1.0).abs() < 1e-6 && (one.end - 1.0).abs() < 1e-6,
            "{one:?}"
        );
    }

    #[test]
    fn only_decades_are_labelled() {
        assert_eq!(decade_label(1e-3), "10⁻³");
        assert_eq!(decade_label(1.0), "1");
        assert_eq!(decade_label(10.0), "10");
        assert_eq!(decade_label(1e-12), "10⁻¹²");
        assert_eq!(decade_label(2e-3), "");
        assert_eq!(decade_label(0.0), "");
    }

    #[test]
    fn tick_labels_keep_enough_decimals_for_narrow_spans() {
        assert_eq!(tick_label(0.932_34, 0.001, 6), "0.9323");
        assert_eq!(tick_label(0.75, 0.5, 6), "0.75");
        assert_eq!(tick_label(120.0, 100.0, 5), "120");
    }
}
