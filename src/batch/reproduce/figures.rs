//! The per-preset figures: one table ([`FIGURES`]) of file name, title, caption and the runs each
//! is drawn from. The plots, the report's figure list and the CLI test all read it.

use std::path::Path;

use crate::batch::histogram::Histogram;
use crate::batch::stats::Summary;
use crate::batch::sweep::SweepPoint;
use crate::batch::BatchError;
use crate::model::{Preset, Sample};
use crate::plot::{self, HistogramPanel, Scatter, TracePanel};

use super::runs::{Change, Measured, PresetResults, RunName, Sweep};

/// One figure in each preset's folder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Figure {
    /// File name inside the preset's folder.
    pub file: &'static str,
    /// Title drawn on the figure; `{preset}` stands for the preset's name.
    pub title: &'static str,
    /// What it shows, with the paper's figure number: the report's caption.
    pub caption: &'static str,
    /// The runs it is drawn from.
    pub shows: Shows,
}

/// What a figure is drawn from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Shows {
    /// Every sampled signal and the RR tachogram of one [`super::runs::Length::Window`] run.
    TimeSeries(RunName),
    /// RR intervals against θ_cNa of one sweep.
    Bifurcation(Sweep),
    /// One RR histogram per run (each with noisy delays), on a shared x range, in this order.
    NoiseHistograms(&'static [RunName]),
}

/// Every per-preset figure, in the paper's order (the report lists them so).
pub const FIGURES: [Figure; 9] = [
    Figure {
        file: "ts_respiration.png",
        title: "SH model ({preset}): θ_cNa = θ_vNa = 1.65 s, respiration on (RSA)",
        caption: "Time series, θ = 1.65/1.65 s, respiration on (paper Fig. 3a)",
        shows: Shows::TimeSeries(RunName::RespirationWindow),
    },
    Figure {
        file: "ts_no_respiration.png",
        title: "SH model ({preset}): θ_cNa = θ_vNa = 1.65 s, respiration replaced by its mean",
        caption: "Time series, respiration replaced by its mean (Fig. 3b)",
        shows: Shows::TimeSeries(RunName::RegularWindow),
    },
    Figure {
        file: "bifurcation_vna_1.65.png",
        title: "RR intervals vs θ_cNa at θ_vNa = 1.65 s ({preset}; all beats after the transient)",
        caption: "RR against θ_cNa at θ_vNa = 1.65 s (Fig. 4)",
        shows: Shows::Bifurcation(Sweep::ThetaVna1_65s),
    },
    Figure {
        file: "bifurcation_vna_3.png",
        title: "RR intervals vs θ_cNa at θ_vNa = 3 s ({preset}; all beats after the transient)",
        caption: "RR against θ_cNa at θ_vNa = 3 s (Fig. 5)",
        shows: Shows::Bifurcation(Sweep::ThetaVna3s),
    },
    Figure {
        file: "ts_stochastic_regular.png",
        title: "SH model ({preset}): stochastic delays 1.65 ± 1 s (per beat), regular case",
        caption: "Stochastic delays 1.65 ± 1 s, regular case (Fig. 7)",
        shows: Shows::TimeSeries(RunName::StochasticRegularWindow),
    },
    Figure {
        file: "hist_regular.png",
        title: "Histograms of the heart period T ({preset}), growing delay noise",
        caption: "Histograms of T, 1.65 s with growing noise (Fig. 8)",
        shows: Shows::NoiseHistograms(&[
            RunName::RegularXi0s,
            RunName::RegularXi0_25s,
            RunName::RegularXi0_5s,
            RunName::RegularXi1s,
        ]),
    },
    Figure {
        file: "ts_oscillating.png",
        title: "SH model ({preset}): θ_cNa = θ_vNa = 3 s, deterministic (oscillating case)",
        caption: "3/3 s without noise (Fig. 9a)",
        shows: Shows::TimeSeries(RunName::OscillatingWindow),
    },
    Figure {
        file: "ts_oscillating_stochastic.png",
        title: "SH model ({preset}): stochastic delays 3 ± 1 s (per beat), oscillating case",
        caption: "3 ± 1 s (Fig. 9b)",
        shows: Shows::TimeSeries(RunName::OscillatingStochasticWindow),
    },
    Figure {
        file: "hist_oscillating.png",
        title: "Histograms of the heart period T ({preset}), growing delay noise",
        caption: "Histograms of T, 3 s with growing noise (Fig. 10)",
        shows: Shows::NoiseHistograms(&[
            RunName::OscillatingXi0s,
            RunName::OscillatingXi0_5s,
            RunName::OscillatingXi1s,
            RunName::OscillatingXi1_5s,
        ]),
    },
];

/// Bins of each noise histogram panel.
const HISTOGRAM_BINS: usize = 80;
/// Columns of the noise histogram grid.
const HISTOGRAM_COLUMNS: usize = 2;

/// One sampled signal of a time-series figure.
struct Trace {
    /// Axis label, with the unit where the signal has one.
    y_label: &'static str,
    /// The signal's value in a sample.
    signal: fn(&Sample) -> f64,
}

/// The sampled signals of a time-series figure, top to bottom (the RR tachogram follows them).
const TRACES: [Trace; 7] = [
    Trace {
        y_label: "p (mmHg)",
        signal: |s| s.pressure_mmhg,
    },
    Trace {
        y_label: "ν_b",
        signal: |s| s.nu_b,
    },
    Trace {
        y_label: "ν_p",
        signal: |s| s.nu_p,
    },
    Trace {
        y_label: "ν_s(t − θ_cNa)",
        signal: |s| s.nu_s_delayed_cna,
    },
    Trace {
        y_label: "c_cNa",
        signal: |s| s.c_cna,
    },
    Trace {
        y_label: "c_vNa",
        signal: |s| s.c_vna,
    },
    Trace {
        y_label: "φ",
        signal: |s| s.phi,
    },
];

impl Figure {
    /// The title drawn for `preset`.
    pub fn title_for(&self, preset: Preset) -> String {
        self.title.replace("{preset}", preset.name())
    }
}

/// Draws every figure of [`FIGURES`] into `dir`. A figure whose runs gave nothing is skipped:
/// the report says it was not produced and the claims say why.
pub fn draw(dir: &Path, preset: Preset, results: &PresetResults) -> Result<(), BatchError> {
    for fig in &FIGURES {
        let path = dir.join(fig.file);
        let title = fig.title_for(preset);
        match fig.shows {
            Shows::TimeSeries(name) => time_series_png(&path, &title, results.run(name))?,
            Shows::Bifurcation(which) => bifurcation_png(&path, &title, results.sweep(which))?,
            Shows::NoiseHistograms(rungs) => noise_histograms_png(&path, &title, rungs, results)?,
        }
    }
    Ok(())
}

fn time_series_png(path: &Path, title: &str, m: &Measured) -> Result<(), BatchError> {
    if m.samples.is_empty() {
        return Ok(());
    }
    let t: Vec<f64> = m.samples.iter().map(|s| s.t_s).collect();
    let traces: Vec<(&str, Vec<f64>)> = TRACES
        .iter()
        .map(|trace| (trace.y_label, m.samples.iter().map(trace.signal).collect()))
        .collect();
    let (beat_t, rr) = (m.beat_times_s(), m.rr());
    let mut panels: Vec<TracePanel> = traces
        .iter()
        .map(|(y_label, values)| TracePanel {
            y_label,
            t_s: &t,
            values,
            points: false,
        })
        .collect();
    panels.push(TracePanel {
        y_label: "T (s)",
        t_s: &beat_t,
        values: &rr,
        points: true,
    });
    plot::time_series_png(path, title, "time t (s)", &panels)?;
    Ok(())
}

fn bifurcation_png(path: &Path, title: &str, points: &[SweepPoint]) -> Result<(), BatchError> {
    let rows: Vec<(f64, f64)> = points
        .iter()
        .flat_map(|p| p.rr_s.iter().map(move |&rr| (p.value, rr)))
        .collect();
    if rows.is_empty() {
        return Ok(());
    }
    plot::scatter_png(
        path,
        &Scatter {
            title,
            x_label: "θ_cNa (s)",
            y_label: "RR interval T (s)",
            points: &rows,
        },
    )?;
    Ok(())
}

/// A histogram panel's title: the run's delay and noise.
fn rung_title(name: RunName) -> String {
    match name.plan().change {
        Change::Delays(d) if d.xi_s == 0.0 => format!("θ = {} s, unperturbed", d.theta_s),
        Change::Delays(d) => format!("θ = {} ± {} s", d.theta_s, d.xi_s),
        other => format!("{name:?}: {other:?}"),
    }
}

fn noise_histograms_png(
    path: &Path,
    title: &str,
    rungs: &[RunName],
    results: &PresetResults,
) -> Result<(), BatchError> {
    // one x range for all panels, as in the paper, so the unperturbed case shows as the single
    // line it is rather than blown up to the panel's width
    let all: Vec<f64> = rungs.iter().flat_map(|&n| results.run(n).rr()).collect();
    let Some(extent) = Summary::of(&all) else {
        return Ok(());
    };
    let mut hists = Vec::new();
    for &name in rungs {
        let rr = results.run(name).rr();
        if !rr.is_empty() {
            let range = Some((extent.min, extent.max));
            hists.push((rung_title(name), Histogram::of(&rr, HISTOGRAM_BINS, range)?));
        }
    }
    let panels: Vec<HistogramPanel> = hists
        .iter()
        .map(|(title, h)| HistogramPanel {
            title,
            x_label: "RR interval T (s)",
            bin_edges: &h.bin_edges,
            probability: &h.probability,
            series_label: None,
        })
        .collect();
    plot::histograms_png(path, title, &panels, HISTOGRAM_COLUMNS)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn figure_files_are_distinct_pngs() {
        let mut files: Vec<&str> = FIGURES.iter().map(|f| f.file).collect();
        assert!(files.iter().all(|f| f.ends_with(".png")));
        files.sort_unstable();
        files.dedup();
        assert_eq!(files.len(), FIGURES.len());
    }

    #[test]
    fn every_figure_title_names_its_preset() {
        for fig in &FIGURES {
            assert!(
                fig.title_for(Preset::FigureFit).contains("(figure-fit"),
                "{}",
                fig.file
            );
        }
    }

    #[test]
    fn time_series_figures_show_window_runs() {
        for fig in &FIGURES {
            if let Shows::TimeSeries(name) = fig.shows {
                assert_eq!(
                    name.plan().length,
                    super::super::runs::Length::Window,
                    "{}",
                    fig.file
                );
            }
        }
    }

    #[test]
    fn bifurcation_titles_state_the_swept_runs_vascular_delay() {
        for fig in &FIGURES {
            if let Shows::Bifurcation(which) = fig.shows {
                let delay = format!("θ_vNa = {} s", which.theta_vna_s());
                assert!(fig.title.contains(&delay), "{}", fig.file);
                assert!(fig.caption.contains(&delay), "{}", fig.file);
            }
        }
    }

    #[test]
    fn histogram_panels_are_titled_by_their_delay_noise() {
        assert_eq!(rung_title(RunName::RegularXi0s), "θ = 1.65 s, unperturbed");
        assert_eq!(rung_title(RunName::RegularXi0_25s), "θ = 1.65 ± 0.25 s");
        assert_eq!(rung_title(RunName::OscillatingXi1_5s), "θ = 3 ± 1.5 s");
        for fig in &FIGURES {
            if let Shows::NoiseHistograms(rungs) = fig.shows {
                for &name in rungs {
                    assert!(
                        matches!(name.plan().change, Change::Delays(_)),
                        "{}: {name:?}",
                        fig.file
                    );
                }
            }
        }
    }
}
