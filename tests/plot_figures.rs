//! Every figure kind is written as a real PNG, decoded back and inspected: its size, that the
//! data (not just the frame) was drawn, and that unplottable input is refused with a typed error.

use sh_cardio::plot::{
    histograms_png, histograms_size_px, overlaid_histograms_png, scatter_png, time_series_png,
    time_series_size_px, HistogramPanel, HistogramSeries, PlotError, Scatter, TracePanel,
    OVERLAID_HISTOGRAM_SIZE_PX, SCATTER_SIZE_PX,
};
use std::path::{Path, PathBuf};

/// A pixel counts as ink when a channel is below this: text, axes, data. The light grey mesh
/// lines plotters draws (≈ 204 and 230) stay below the count.
const INK_BELOW: u8 = 180;

fn out(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}

fn decode(path: &Path) -> image::RgbImage {
    image::open(path)
        .unwrap_or_else(|e| panic!("{} is not a readable PNG: {e}", path.display()))
        .to_rgb8()
}

fn is_ink(p: &image::Rgb<u8>) -> bool {
    p.0.iter().any(|c| *c < INK_BELOW)
}

fn ink(img: &image::RgbImage) -> usize {
    img.pixels().filter(|p| is_ink(p)).count()
}

/// Ink in the horizontal band `rows` of the image.
fn ink_in_rows(img: &image::RgbImage, rows: std::ops::Range<u32>) -> usize {
    rows.flat_map(|y| (0..img.width()).map(move |x| (x, y)))
        .filter(|&(x, y)| is_ink(img.get_pixel(x, y)))
        .count()
}

/// Pixels that are clearly coloured (not grey/black/white): only data series are drawn in colour.
fn coloured(img: &image::RgbImage) -> usize {
    img.pixels().filter(|p| saturation(p) > 80).count()
}

fn saturation(p: &image::Rgb<u8>) -> u8 {
    let max = *p.0.iter().max().unwrap();
    let min = *p.0.iter().min().unwrap();
    max - min
}

fn square_cloud(n: usize) -> Vec<(f64, f64)> {
    // Deterministic points filling [0, 1]² (golden-ratio low-discrepancy sequence).
    (0..n)
        .map(|i| {
            let x = (i as f64 * 0.618_033_988_749_895).fract();
            let y = (i as f64 * 0.754_877_666_246_693).fract();
            (x, 0.5 + y)
        })
        .collect()
}

fn scatter(points: &[(f64, f64)]) -> Scatter<'_> {
    Scatter {
        title: "RR intervals against θ_cNa",
        x_label: "θ_cNa [s]",
        y_label: "RR interval [s]",
        points,
    }
}

#[test]
fn scatter_png_is_1200_by_800_and_the_dots_are_drawn() {
    let dir = tempfile::tempdir().unwrap();
    let few = out(&dir, "few.png");
    let many = out(&dir, "many.png");
    scatter_png(&few, &scatter(&square_cloud(3))).unwrap();
    scatter_png(&many, &scatter(&square_cloud(50_000))).unwrap();
    let (few_img, many_img) = (decode(&few), decode(&many));
    assert_eq!(many_img.dimensions(), SCATTER_SIZE_PX);
    assert_eq!(SCATTER_SIZE_PX, (1200, 800));
    // 50 000 well-spread points as 2×2 px dots cover a large part of the plot area.
    assert!(
        coloured(&many_img) > 150_000,
        "dots: {}",
        coloured(&many_img)
    );
    // Three 3×3 dots are coloured and nothing else is.
    assert!(
        (9..=27).contains(&coloured(&few_img)),
        "dots: {}",
        coloured(&few_img)
    );
    // Axes and labels are drawn in both.
    assert!(ink(&few_img) > 2_000, "frame ink: {}", ink(&few_img));
}

#[test]
fn scatter_of_constant_rr_is_drawn_in_a_padded_range() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "constant.png");
    let points: Vec<(f64, f64)> = (0..100).map(|i| (1.0 + i as f64 * 0.01, 0.8)).collect();
    scatter_png(&path, &scatter(&points)).unwrap();
    let img = decode(&path);
    // The dots form one horizontal line in the middle of the plot: 100 dots of 3×3 px,
    // overlapping where consecutive x are closer than 3 px.
    let dots = coloured(&img);
    assert!(dots > 300, "dots: {dots}");
    let rows: Vec<u32> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| saturation(p) > 80)
        .map(|(_, y, _)| y)
        .collect();
    let (lo, hi) = (rows.iter().min().unwrap(), rows.iter().max().unwrap());
    assert!(hi - lo <= 3, "constant data spans rows {lo}..={hi}");
    assert!(
        (300..500).contains(lo),
        "line at row {lo}, expected mid-figure"
    );
}

#[test]
fn scatter_skips_non_finite_points_and_refuses_when_none_remain() {
    let dir = tempfile::tempdir().unwrap();
    let mixed = [
        (f64::NAN, 1.0),
        (1.0, 0.9),
        (2.0, f64::INFINITY),
        (3.0, 1.1),
    ];
    scatter_png(&out(&dir, "mixed.png"), &scatter(&mixed)).unwrap();

    let path = out(&dir, "nan.png");
    let all_bad = [(f64::NAN, 1.0), (1.0, f64::NEG_INFINITY)];
    let e = scatter_png(&path, &scatter(&all_bad)).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
    assert!(!path.exists(), "no file is written for unplottable data");

    let e = scatter_png(&out(&dir, "empty.png"), &scatter(&[])).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
}

/// A bifurcation diagram of 10⁶ points is drawn (how long it takes is what
/// `cargo bench --bench plot` prints): as one-pixel dots, which fill the plot area of a
/// well-spread cloud almost everywhere and nothing beyond it.
#[test]
fn a_million_point_bifurcation_diagram_is_drawn_in_one_pixel_dots() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "million.png");
    let points = square_cloud(1_000_000);
    scatter_png(&path, &scatter(&points)).unwrap();
    let img = decode(&path);
    assert_eq!(img.dimensions(), SCATTER_SIZE_PX);
    // The cloud covers about 510,000 of the plot area's pixels (≈ 1.3 points per pixel, so a
    // few stay white); 2×2 px dots would colour the padding around it too.
    let dots = coloured(&img);
    assert!(
        (450_000..=600_000).contains(&dots),
        "{dots} coloured pixels"
    );
}

#[test]
fn output_path_must_be_png_and_missing_directories_are_created() {
    let dir = tempfile::tempdir().unwrap();
    let points = square_cloud(10);
    let e = scatter_png(&out(&dir, "figure.svg"), &scatter(&points)).unwrap_err();
    assert!(matches!(e, PlotError::NotPng { .. }), "{e:?}");
    let nested = dir.path().join("figs/bifurcation/rr.png");
    scatter_png(&nested, &scatter(&points)).unwrap();
    assert_eq!(decode(&nested).dimensions(), SCATTER_SIZE_PX);
}

/// A discretised normal distribution of RR intervals around `mean_s`, with empty tails.
fn gaussian_bins(mean_s: f64, sd_s: f64) -> (Vec<f64>, Vec<f64>) {
    let edges: Vec<f64> = (0..=60).map(|i| 0.5 + i as f64 * 0.01).collect();
    let mut p: Vec<f64> = edges
        .windows(2)
        .map(|e| {
            let z = (0.5 * (e[0] + e[1]) - mean_s) / sd_s;
            let d = (-0.5 * z * z).exp();
            if d < 1e-4 {
                0.0
            } else {
                d
            }
        })
        .collect();
    let sum: f64 = p.iter().sum();
    p.iter_mut().for_each(|v| *v /= sum);
    (edges, p)
}

#[test]
fn histograms_png_draws_a_2x2_grid_of_log_scale_panels() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "hist.png");
    let data: Vec<_> = [0.01, 0.02, 0.04, 0.08]
        .iter()
        .map(|sd| gaussian_bins(0.8, *sd))
        .collect();
    let titles = ["ξ = 0 s", "ξ = 0.1 s", "ξ = 0.2 s", "ξ = 0.4 s"];
    let panels: Vec<HistogramPanel> = data
        .iter()
        .zip(titles)
        .map(|((edges, p), title)| HistogramPanel {
            title,
            x_label: "T [s]",
            bin_edges: edges,
            probability: p,
            series_label: Some("model"),
        })
        .collect();
    histograms_png(&path, "Histograms of heart period T", &panels, 2).unwrap();
    let img = decode(&path);
    assert_eq!(img.dimensions(), histograms_size_px(4, 2));
    assert_eq!(histograms_size_px(4, 2), (1200, 950));
    // Every quadrant holds bars (coloured pixels).
    let (w, h) = img.dimensions();
    for (qx, qy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let bars = (qy * h / 2..(qy + 1) * h / 2)
            .flat_map(|y| (qx * w / 2..(qx + 1) * w / 2).map(move |x| (x, y)))
            .filter(|&(x, y)| saturation(img.get_pixel(x, y)) > 40)
            .count();
        assert!(bars > 2_000, "quadrant ({qx}, {qy}) has {bars} bar pixels");
    }
}

#[test]
fn histograms_refuse_bad_panels_with_typed_errors() {
    let dir = tempfile::tempdir().unwrap();
    let edges = [0.7, 0.8, 0.9];
    let panel = |bin_edges: &'static [f64], probability: &'static [f64]| HistogramPanel {
        title: "T",
        x_label: "T [s]",
        bin_edges,
        probability,
        series_label: None,
    };
    let path = out(&dir, "bad.png");
    let zeros = [panel(&[0.7, 0.8, 0.9], &[0.0, 0.0])];
    let e = histograms_png(&path, "t", &zeros, 2).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
    let nan = [panel(&[0.7, 0.8, 0.9], &[f64::NAN, 0.0])];
    let e = histograms_png(&path, "t", &nan, 2).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
    let short = [panel(&[0.7, 0.8, 0.9], &[1.0])];
    let e = histograms_png(&path, "t", &short, 2).unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::LengthMismatch {
                expected: 2,
                got: 1,
                ..
            }
        ),
        "{e:?}"
    );
    let unsorted = [panel(&[0.7, 0.9, 0.8], &[0.5, 0.5])];
    let e = histograms_png(&path, "t", &unsorted, 2).unwrap_err();
    assert!(
        matches!(e, PlotError::BadRange { low, high, .. } if low == 0.9 && high == 0.8),
        "{e:?}"
    );
    let ok = [HistogramPanel {
        bin_edges: &edges,
        ..panel(&[0.7, 0.8, 0.9], &[0.5, 0.5])
    }];
    let e = histograms_png(&path, "t", &ok, 0).unwrap_err();
    assert!(matches!(e, PlotError::BadLayout { .. }), "{e:?}");
    let e = histograms_png(&path, "t", &[], 2).unwrap_err();
    assert!(matches!(e, PlotError::BadLayout { .. }), "{e:?}");
    assert!(!path.exists());
    // A single bin with probability 1 (constant RR) is fine.
    histograms_png(&path, "t", &[panel(&[0.79, 0.81], &[1.0])], 2).unwrap();
    assert_eq!(decode(&path).dimensions(), histograms_size_px(1, 2));
}

#[test]
fn overlaid_histograms_draw_five_subjects_in_distinct_colours() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "healthy.png");
    let data: Vec<_> = (0..5)
        .map(|i| gaussian_bins(0.7 + 0.05 * i as f64, 0.03))
        .collect();
    let labels = [
        "subject 1",
        "subject 2",
        "subject 3",
        "subject 4",
        "subject 5",
    ];
    let series: Vec<HistogramSeries> = data
        .iter()
        .zip(labels)
        .map(|((edges, p), label)| HistogramSeries {
            label,
            bin_edges: edges,
            probability: p,
        })
        .collect();
    overlaid_histograms_png(
        &path,
        "RR histograms of healthy subjects",
        "RR [s]",
        &series,
    )
    .unwrap();
    let img = decode(&path);
    assert_eq!(img.dimensions(), OVERLAID_HISTOGRAM_SIZE_PX);
    // Distinct hues, quantised coarsely so anti-aliasing shades fall together; each hue must
    // cover enough pixels to be a line, not a stray edge pixel.
    let mut counts = std::collections::HashMap::new();
    for p in img.pixels().filter(|p| saturation(p) > 80) {
        *counts.entry(p.0.map(|c| c / 64)).or_insert(0usize) += 1;
    }
    let hues = counts.values().filter(|n| **n > 200).count();
    assert!(hues >= 5, "distinct series colours: {counts:?}");

    let e = overlaid_histograms_png(&path, "t", "RR [s]", &[]).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
}

#[test]
fn time_series_stacks_panels_on_a_shared_time_axis() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "ts.png");
    let t: Vec<f64> = (0..20_000).map(|i| i as f64 * 0.001).collect();
    let pressure: Vec<f64> = t
        .iter()
        .map(|t| 100.0 + 20.0 * (2.0 * std::f64::consts::PI * t / 0.8).sin())
        .collect();
    let mut phi: Vec<f64> = t.iter().map(|t| (t / 0.8).fract()).collect();
    phi[5_000] = f64::NAN; // a gap, not a failure
    let beats_t: Vec<f64> = (1..25).map(|i| i as f64 * 0.8).collect();
    let rr = vec![0.8; beats_t.len()]; // constant: padded range
    let panels = [
        TracePanel {
            y_label: "p [mmHg]",
            t_s: &t,
            values: &pressure,
            points: false,
        },
        TracePanel {
            y_label: "φ",
            t_s: &t,
            values: &phi,
            points: false,
        },
        TracePanel {
            y_label: "T [s]",
            t_s: &beats_t,
            values: &rr,
            points: true,
        },
    ];
    time_series_png(&path, "SH model, θ_cNa = θ_vNa = 1.65 s", "t [s]", &panels).unwrap();
    let img = decode(&path);
    assert_eq!(img.dimensions(), time_series_size_px(3));
    // Each 180 px panel band (below the 50 px title) holds a drawn trace in the series colour.
    for i in 0..3u32 {
        let band = 50 + i * 180..50 + (i + 1) * 180;
        let trace = band
            .clone()
            .flat_map(|y| (0..img.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| saturation(img.get_pixel(x, y)) > 80)
            .count();
        assert!(trace > 500, "panel {i} has {trace} trace pixels");
        assert!(
            ink_in_rows(&img, band) > trace,
            "panel {i} has axes and labels"
        );
    }
}

#[test]
fn time_series_refuse_empty_and_mismatched_panels() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "bad.png");
    let e = time_series_png(&path, "t", "t [s]", &[]).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
    let t = [0.0, 1.0, 2.0];
    let nan = [f64::NAN; 3];
    let all_nan = [TracePanel {
        y_label: "p [mmHg]",
        t_s: &t,
        values: &nan,
        points: false,
    }];
    let e = time_series_png(&path, "t", "t [s]", &all_nan).unwrap_err();
    assert!(matches!(e, PlotError::EmptyData { .. }), "{e:?}");
    let short = [TracePanel {
        y_label: "p [mmHg]",
        t_s: &t,
        values: &[1.0, 2.0],
        points: true,
    }];
    let e = time_series_png(&path, "t", "t [s]", &short).unwrap_err();
    assert!(
        matches!(
            e,
            PlotError::LengthMismatch {
                expected: 3,
                got: 2,
                ..
            }
        ),
        "{e:?}"
    );
    assert!(!path.exists());
}

/// Number of series-coloured pixels in each pixel column of `rows`.
fn coloured_per_column(img: &image::RgbImage, rows: std::ops::Range<u32>) -> Vec<usize> {
    (0..img.width())
        .map(|x| {
            rows.clone()
                .filter(|&y| saturation(img.get_pixel(x, y)) > 40)
                .count()
        })
        .collect()
}

#[test]
fn histogram_bars_are_drawn_on_a_logarithmic_probability_axis() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "log.png");
    // Axis: 10⁻² … 1 (two decades). A bar of 0.9 reaches log10(0.9 / 0.01) = 1.954 decades,
    // one of 0.09 reaches 0.954 decades: height ratio 0.488 on a log axis, 0.1 on a linear one.
    // The zero bin is skipped, not an error.
    let panel = HistogramPanel {
        title: "two decades",
        x_label: "T [s]",
        bin_edges: &[0.0, 1.0, 2.0, 3.0, 4.0],
        probability: &[0.9, 0.09, 0.01, 0.0],
        series_label: None,
    };
    histograms_png(&path, "log axis", &[panel], 1).unwrap();
    let img = decode(&path);
    let heights = coloured_per_column(&img, 0..img.height());
    let tallest = *heights.iter().max().unwrap();
    let second = *heights
        .iter()
        .filter(|h| (**h as f64) < 0.8 * tallest as f64)
        .max()
        .unwrap();
    let ratio = second as f64 / tallest as f64;
    const LOG_RATIO: f64 = 0.954 / 1.954;
    const PIXEL_TOLERANCE: f64 = 0.03;
    assert!(
        (ratio - LOG_RATIO).abs() < PIXEL_TOLERANCE,
        "bar heights {second} / {tallest} = {ratio:.3}, expected {LOG_RATIO:.3} (log scale)"
    );
}

#[test]
fn stacked_panels_share_one_time_axis() {
    let dir = tempfile::tempdir().unwrap();
    let path = out(&dir, "shared.png");
    // The line covers 0 … 10 s; the markers only 5 … 10 s. On a shared axis the markers start
    // half-way along the line, whatever each panel's own data range is.
    let t_line: Vec<f64> = (0..=1000).map(|i| i as f64 * 0.01).collect();
    let line = vec![100.0; t_line.len()];
    let t_beats: Vec<f64> = (0..=10).map(|i| 5.0 + i as f64 * 0.5).collect();
    let rr: Vec<f64> = t_beats.iter().map(|t| 0.8 + 0.01 * t).collect();
    let panels = [
        TracePanel {
            y_label: "p [mmHg]",
            t_s: &t_line,
            values: &line,
            points: false,
        },
        TracePanel {
            y_label: "T [s]",
            t_s: &t_beats,
            values: &rr,
            points: true,
        },
    ];
    time_series_png(&path, "shared axis", "t [s]", &panels).unwrap();
    let img = decode(&path);
    let columns_with_ink = |rows: std::ops::Range<u32>| -> Vec<usize> {
        let cols = coloured_per_column(&img, rows);
        (0..cols.len()).filter(|x| cols[*x] > 0).collect()
    };
    let line = columns_with_ink(50..230);
    let (line_start, line_end) = (line[0] as f64, line[line.len() - 1] as f64);
    // Marker centres: middle of the first and of the last run of inked columns.
    let beats = columns_with_ink(230..img.height());
    let run_end = beats.windows(2).position(|w| w[1] > w[0] + 1).unwrap();
    let run_start = beats.len()
        - 1
        - beats
            .windows(2)
            .rev()
            .position(|w| w[1] > w[0] + 1)
            .unwrap();
    let first_marker = 0.5 * (beats[0] + beats[run_end]) as f64;
    let last_marker = 0.5 * (beats[run_start] + beats[beats.len() - 1]) as f64;
    let middle = 0.5 * (line_start + line_end);
    const PIXEL_TOLERANCE: f64 = 2.0;
    assert!(
        (first_marker - middle).abs() <= PIXEL_TOLERANCE,
        "first marker at column {first_marker}, line middle is {middle}"
    );
    assert!(
        (last_marker - line_end).abs() <= PIXEL_TOLERANCE,
        "last marker at column {last_marker}, line ends at {line_end}"
    );
}
