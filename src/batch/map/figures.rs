//! The figures of a merged map: per slice of the third axis (or once without one), a heat map
//! of the regime and one of the RR spread (max − min, s) over the first two axes, with the
//! paper's one-dimensional sweeps (θ_vNa = 1.65 s, its Fig. 4, and θ_vNa = 3 s, Fig. 5)
//! marked when an axis is θ_vNa.

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::plot::{heatmap_png, Colouring, HeatCell, Heatmap, MarkedLine};

use super::error::MapError;
use super::table::MapFile;

/// The paper's sweeps: θ_vNa values at which it swept θ_cNa, with the figure that shows each.
pub const PAPER_SWEEPS: [(f64, &str); 2] = [
    (1.65, "paper Fig. 4: θ_vNa = 1.65 s"),
    (3.0, "paper Fig. 5: θ_vNa = 3 s"),
];

/// Periods up to this get a legend entry each; longer ones share one.
const SEPARATE_PERIODS: i32 = 8;

/// The regime categories in legend order: (label, colour, which `period` values it takes).
fn categories() -> Vec<(String, RGBColor, fn(i32) -> bool)> {
    let mut cats: Vec<(String, RGBColor, fn(i32) -> bool)> =
        vec![("regular".into(), RGBColor(31, 119, 180), |p| p == 1)];
    const PERIODIC: [fn(i32) -> bool; 7] = [
        |p| p == 2,
        |p| p == 3,
        |p| p == 4,
        |p| p == 5,
        |p| p == 6,
        |p| p == 7,
        |p| p == 8,
    ];
    for (k, test) in (2..=SEPARATE_PERIODS).zip(PERIODIC) {
        // light to dark orange as k grows
        let f = f64::from(k - 2) / f64::from(SEPARATE_PERIODS - 2);
        let shade = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
        cats.push((
            format!("periodic-{k}"),
            RGBColor(shade(253.0, 166.0), shade(190.0, 54.0), shade(133.0, 3.0)),
            test,
        ));
    }
    cats.push((
        format!(
            "periodic-{}..{}",
            SEPARATE_PERIODS + 1,
            super::regime::MAX_PERIOD
        ),
        RGBColor(127, 39, 4),
        |p| p > SEPARATE_PERIODS,
    ));
    cats.push(("irregular".into(), RGBColor(214, 39, 40), |p| p == 0));
    cats.push(("invalid (ξ̂ > θ)".into(), RGBColor(210, 210, 210), |p| {
        p == -1
    }));
    cats.push(("diverged".into(), RGBColor(0, 0, 0), |p| p == -2));
    cats.push(("no beats".into(), RGBColor(120, 120, 120), |p| p == -3));
    cats
}

/// An axis label for a parameter name: `theta_cna_s` → `θ_cNa (s)`; parts of `a+b` joined.
pub fn axis_label(name: &str) -> String {
    let symbol = |param: &str| -> String {
        let known = [
            ("theta_cna_s", "θ_cNa (s)"),
            ("theta_vna_s", "θ_vNa (s)"),
            ("theta_p_s", "θ_p (s)"),
            ("xi_cna_s", "ξ̂_cNa (s)"),
            ("xi_vna_s", "ξ̂_vNa (s)"),
        ];
        known
            .iter()
            .find(|(n, _)| *n == param)
            .map_or_else(|| param.to_owned(), |(_, label)| (*label).to_owned())
    };
    name.split('+').map(symbol).collect::<Vec<_>>().join(" = ")
}

/// Writes the figures of `map` into `dir`; returns their paths.
pub fn write_figures(map: &MapFile, dir: &Path) -> Result<Vec<PathBuf>, MapError> {
    let axes = &map.spec.grid.axes;
    let (x, y) = (&axes[0], &axes[1]);
    let slices: Vec<Option<(String, f64)>> = match axes.get(2) {
        Some(z) => z.values.iter().map(|&v| Some((z.name(), v))).collect(),
        None => vec![None],
    };
    let lines = paper_lines(&x.name(), &y.name());
    let cats = categories();
    let legend: Vec<(&str, RGBColor)> = cats.iter().map(|(l, c, _)| (l.as_str(), *c)).collect();
    let per_slice = x.len() * y.len();
    let mut written = Vec::new();
    for (k, slice) in slices.iter().enumerate() {
        let rows = &map.rows[k * per_slice..(k + 1) * per_slice];
        let suffix = slice
            .as_ref()
            .map_or(String::new(), |(n, v)| format!("_{n}_{v}"));
        let context = slice
            .as_ref()
            .map_or(String::new(), |(n, v)| format!(", {} = {v}", axis_label(n)));
        let setting = format!(
            "{}, {} s per run after {} s, {} seed(s) per point{context}",
            map.spec.preset,
            map.spec.duration_s - map.spec.transient_s,
            map.spec.transient_s,
            map.spec.seeds_per_point
        );
        let regime_cells: Vec<HeatCell> = rows
            .iter()
            .map(|r| {
                cats.iter()
                    .position(|(_, _, t)| t(r.period))
                    .map_or(HeatCell::Empty, HeatCell::Category)
            })
            .collect();
        let spread_cells: Vec<HeatCell> = rows
            .iter()
            .map(|r| HeatCell::Value(r.rr_max_s - r.rr_min_s))
            .collect();
        let (x_label, y_label) = (axis_label(&x.name()), axis_label(&y.name()));
        let figures = [
            (
                format!("regime{suffix}.png"),
                format!("Regime ({setting})"),
                regime_cells,
                Colouring::Categories(&legend),
            ),
            (
                format!("rr_spread{suffix}.png"),
                format!("RR spread max − min ({setting})"),
                spread_cells,
                Colouring::Values {
                    label: "RR max − min (s)",
                },
            ),
        ];
        for (name, title, cells, colouring) in figures {
            let path = dir.join(name);
            let marked: Vec<MarkedLine> = lines
                .iter()
                .map(|(h, v, l)| MarkedLine {
                    horizontal: *h,
                    value: *v,
                    label: l,
                })
                .collect();
            heatmap_png(
                &path,
                &Heatmap {
                    title: &title,
                    x_label: &x_label,
                    y_label: &y_label,
                    x_values: &x.values,
                    y_values: &y.values,
                    cells: &cells,
                    colouring,
                    lines: &marked,
                },
            )?;
            written.push(path);
        }
    }
    Ok(written)
}

/// The paper's sweep lines that fall on this map: horizontal when y is θ_vNa, vertical when x
/// is, only within the axis' range.
fn paper_lines(x: &str, y: &str) -> Vec<(bool, f64, &'static str)> {
    PAPER_SWEEPS
        .iter()
        .flat_map(|&(v, label)| {
            [(y == "theta_vna_s", true), (x == "theta_vna_s", false)]
                .into_iter()
                .filter(|(on, _)| *on)
                .map(move |(_, horizontal)| (horizontal, v, label))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_period_has_exactly_one_category() {
        let cats = categories();
        for period in -3..=super::super::regime::MAX_PERIOD as i32 {
            let n = cats.iter().filter(|(_, _, t)| t(period)).count();
            assert_eq!(n, 1, "period {period}");
        }
    }

    #[test]
    fn the_paper_lines_follow_the_theta_vna_axis() {
        assert_eq!(paper_lines("theta_cna_s", "theta_vna_s").len(), 2);
        assert!(paper_lines("theta_vna_s", "theta_cna_s")
            .iter()
            .all(|l| !l.0));
        assert!(paper_lines("theta_cna_s", "k_vna").is_empty());
        assert_eq!(axis_label("xi_cna_s+xi_vna_s"), "ξ̂_cNa (s) = ξ̂_vNa (s)");
    }
}
