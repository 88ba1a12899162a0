//! `sh_cardio histogram`: RR-interval histograms with a log-scale probability axis, of model
//! runs (`beats.csv`) and/or real RR series (nsr2db format).

use std::path::PathBuf;

use sh_cardio::batch::{csv, histogram, stats::Summary};
use sh_cardio::plot::{self, HistogramPanel, HistogramSeries};

use super::limits;

/// Arguments of `sh_cardio histogram`.
#[derive(Debug, clap::Args)]
pub struct HistogramArgs {
    /// A beats.csv written by `simulate` (its rr_interval_s column); repeatable.
    #[arg(long, value_name = "FILE")]
    beats: Vec<PathBuf>,
    /// A real RR series, one value per line in seconds, first line an offset (the nsr2db
    /// format); intervals outside 0.3-2 s are dropped. Repeatable.
    #[arg(long, value_name = "FILE")]
    real_rr: Vec<PathBuf>,
    /// PNG output.
    #[arg(long, value_name = "FILE")]
    plot: PathBuf,
    #[arg(long, value_name = "N", default_value_t = 60, value_parser = limits::BINS,
        help = limits::BINS.help("Bins per histogram."))]
    bins: usize,
    /// Draw every series in one panel (as the paper's healthy-subject figure) instead of one
    /// panel each.
    #[arg(long)]
    overlay: bool,
    #[arg(long, value_name = "N", default_value_t = 2, value_parser = limits::COLUMNS,
        help = limits::COLUMNS.help("Panels per row."))]
    columns: usize,
    /// Figure title.
    #[arg(long, value_name = "TEXT", default_value = "RR-interval histograms")]
    title: String,
}

pub fn run(args: HistogramArgs) -> anyhow::Result<()> {
    let mut inputs: Vec<(String, Vec<f64>)> = Vec::new();
    for path in &args.beats {
        inputs.push((label(path), csv::read_column(path, "rr_interval_s")?));
    }
    for path in &args.real_rr {
        let real = histogram::read_real_rr(path)?;
        if real.dropped > 0 {
            println!(
                "{}: dropped {} intervals outside 0.3-2 s",
                path.display(),
                real.dropped
            );
        }
        inputs.push((label(path), real.rr_s));
    }
    anyhow::ensure!(
        !inputs.is_empty(),
        "nothing to plot: give at least one --beats or --real-rr file"
    );
    let mut hists = Vec::new();
    for (name, rr) in &inputs {
        let h = histogram::Histogram::of(rr, args.bins, None)
            .map_err(|e| anyhow::anyhow!("{name}: {e}"))?;
        if let Some(s) = Summary::of(rr) {
            println!(
                "{name}: {} intervals, mean {:.4} s, sd {:.4} s, min {:.4}, max {:.4}, skewness {:.2}, kurtosis {:.2}",
                s.count, s.mean, s.sd, s.min, s.max, s.skewness, s.kurtosis
            );
        }
        hists.push(h);
    }
    if args.overlay {
        let series: Vec<HistogramSeries> = inputs
            .iter()
            .zip(&hists)
            .map(|((name, _), h)| HistogramSeries {
                label: name,
                bin_edges: &h.bin_edges,
                probability: &h.probability,
            })
            .collect();
        plot::overlaid_histograms_png(&args.plot, &args.title, "RR interval T (s)", &series)?;
    } else {
        let panels: Vec<HistogramPanel> = inputs
            .iter()
            .zip(&hists)
            .map(|((name, _), h)| HistogramPanel {
                title: name,
                x_label: "RR interval T (s)",
                bin_edges: &h.bin_edges,
                probability: &h.probability,
                series_label: None,
            })
            .collect();
        plot::histograms_png(&args.plot, &args.title, &panels, args.columns.max(1))?;
    }
    println!("plot → {}", args.plot.display());
    Ok(())
}

fn label(path: &std::path::Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}
