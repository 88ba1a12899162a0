//! The figures of a merged map: per slice of the third axis (or once without one), a heat map
//! of the regime and one of the RR spread (max − min, s) over the first two axes, with the
//! paper's one-dimensional sweeps (θ_vNa = 1.65 s, its Fig. 4, and θ_vNa = 3 s, Fig. 5)
//! marked when an axis is θ_vNa.

use std::path::{Path, PathBuf};

use plotters::style::RGBColor;

use crate::plot::{heatmap_png, Colouring, HeatCell, Heatmap, MarkedLine};

use super::error::MapError;
use super::point::PointResult;
use super::regime::MAX_PERIOD;
use super::table::MapFile;

/// The paper's sweeps: θ_vNa values at which it swept θ_cNa, with the figure that shows each.
pub const PAPER_SWEEPS: [(f64, &str); 2] = [
    (1.65, "paper Fig. 4: θ_vNa = 1.65 s"),
    (3.0, "paper Fig. 5: θ_vNa = 3 s"),
];

/// Periods up to this get a legend entry each; longer ones share one.
const SEPARATE_PERIODS: i32 = 8;

/// The regime categories in legend order, with their colours: regular (blue), periodic-2 to
/// periodic-8 from light to dark orange, longer periods together (brown), irregular (red), and
/// the points that did not run (grey, black).
fn categories() -> Vec<(String, RGBColor)> {
    let mut cats = vec![("regular".to_owned(), RGBColor(31, 119, 180))];
    for k in 2..=SEPARATE_PERIODS {
        let f = f64::from(k - 2) / f64::from(SEPARATE_PERIODS - 2);
        let shade = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
        let colour = RGBColor(shade(253.0, 166.0), shade(190.0, 54.0), shade(133.0, 3.0));
        cats.push((format!("periodic-{k}"), colour));
    }
    let longer = format!("periodic-{}..{}", SEPARATE_PERIODS + 1, MAX_PERIOD);
    cats.push((longer, RGBColor(127, 39, 4)));
    cats.push(("irregular".into(), RGBColor(214, 39, 40)));
    cats.push(("invalid (ξ̂ > θ)".into(), RGBColor(210, 210, 210)));
    cats.push(("diverged".into(), RGBColor(0, 0, 0)));
    cats.push(("no beats".into(), RGBColor(120, 120, 120)));
    cats
}

/// The index in [`categories`] of a row's `period` (see [`super::point::PointResult::period`]).
fn category(period: i32) -> usize {
    let separate = SEPARATE_PERIODS as usize;
    match period {
        1 => 0,
        k @ 2..=SEPARATE_PERIODS => k as usize - 1,
        k if k > SEPARATE_PERIODS => separate,
        0 => separate + 1,
        -1 => separate + 2,
        -2 => separate + 3,
        _ => separate + 4,
    }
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

/// Writes the figures of `map` into `dir`, a regime map and an RR-spread map per slice of the
/// third axis (or one of each); returns their paths.
pub fn write_figures(map: &MapFile, dir: &Path) -> Result<Vec<PathBuf>, MapError> {
    let axes = &map.spec.grid.axes;
    let slices: Vec<Option<(String, f64)>> = match axes.get(2) {
        Some(z) => z.values.iter().map(|&v| Some((z.name(), v))).collect(),
        None => vec![None],
    };
    let per_slice = axes[0].len() * axes[1].len();
    let mut written = Vec::new();
    for (k, slice) in slices.iter().enumerate() {
        let rows = &map.rows[k * per_slice..(k + 1) * per_slice];
        written.extend(slice_figures(map, rows, slice.as_ref(), dir)?);
    }
    Ok(written)
}

/// The two figures of one slice (`rows` in point order).
fn slice_figures(
    map: &MapFile,
    rows: &[PointResult],
    slice: Option<&(String, f64)>,
    dir: &Path,
) -> Result<Vec<PathBuf>, MapError> {
    let spec = &map.spec;
    let (x, y) = (&spec.grid.axes[0], &spec.grid.axes[1]);
    let suffix = slice.map_or(String::new(), |(n, v)| format!("_{n}_{v}"));
    let context = slice.map_or(String::new(), |(n, v)| format!(", {} = {v}", axis_label(n)));
    let setting = format!(
        "{}, {} s per run after {} s, {} seed(s) per point{context}",
        spec.preset,
        spec.duration_s - spec.transient_s,
        spec.transient_s,
        spec.seeds_per_point
    );
    let cats = categories();
    let legend: Vec<(&str, RGBColor)> = cats.iter().map(|(l, c)| (l.as_str(), *c)).collect();
    let regime_cells: Vec<HeatCell> = rows
        .iter()
        .map(|r| HeatCell::Category(category(r.period)))
        .collect();
    let spread_cells: Vec<HeatCell> = rows
        .iter()
        .map(|r| HeatCell::Value(r.rr_max_s - r.rr_min_s))
        .collect();
    let lines = paper_lines(&x.name(), &y.name());
    let marked: Vec<MarkedLine> = lines
        .iter()
        .map(|&(horizontal, value, label)| MarkedLine {
            horizontal,
            value,
            label,
        })
        .collect();
    let (x_label, y_label) = (axis_label(&x.name()), axis_label(&y.name()));
    let figures = [
        (
            "regime",
            format!("Regime ({setting})"),
            regime_cells,
            Colouring::Categories(&legend),
        ),
        (
            "rr_spread",
            format!("RR spread max − min ({setting})"),
            spread_cells,
            Colouring::Values {
                label: "RR max − min (s)",
            },
        ),
    ];
    let mut written = Vec::new();
    for (name, title, cells, colouring) in figures {
        let path = dir.join(format!("{name}{suffix}.png"));
        let fig = Heatmap {
            title: &title,
            x_label: &x_label,
            y_label: &y_label,
            x_values: &x.values,
            y_values: &y.values,
            cells: &cells,
            colouring,
            lines: &marked,
        };
        heatmap_png(&path, &fig)?;
        written.push(path);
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
    fn every_period_has_the_category_of_its_label() {
        let cats = categories();
        assert_eq!(cats[category(1)].0, "regular");
        assert_eq!(cats[category(5)].0, "periodic-5");
        assert_eq!(cats[category(20)].0, "periodic-9..24");
        assert_eq!(cats[category(0)].0, "irregular");
        assert!(cats[category(-1)].0.starts_with("invalid"));
        assert_eq!(cats[category(-2)].0, "diverged");
        assert_eq!(cats[category(-3)].0, "no beats");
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
