//! `sh_cardio hrv`: heart-rate variability. With `--input FILE` the offline command (this
//! file's [`run_offline`]): read the beats of a `beats.csv`, an RR text file or an MCAP
//! recording, analyse a sliding window every `--step-s`, write `hrv_windows.csv`, print a
//! summary and optionally draw the PNG report (docs/HRV.md, "Offline command").

use std::path::{Path, PathBuf};

use anyhow::Context;
use sh_cardio::hrv::window::WindowConfig;
use sh_cardio::hrv::{self, Method};
use sh_cardio::hrv_files::{self, report, run, summary, table, InputFormat};

use super::model_args::progress_bar;

/// Arguments of `sh_cardio hrv`.
#[derive(Debug, clap::Args)]
pub struct HrvArgs {
    /// Analyse this file offline: `beats.csv` (from `sh_cardio simulate`), RR text in seconds
    /// (PhysioNet style: an offset line then one interval per line, or `time rr` columns) or
    /// an MCAP recording with a `heartbeat` topic.
    #[arg(long, value_name = "FILE")]
    input: Option<PathBuf>,
    #[command(flatten)]
    offline: OfflineArgs,
}

/// The options of the offline command (`--input`).
#[derive(Debug, clap::Args)]
struct OfflineArgs {
    /// Input format; default: detected from the content and the extension.
    #[arg(long, value_enum, requires = "input")]
    format: Option<InputFormat>,
    /// The heartbeat topic of a recording with several (e.g. `/patient1/heartbeat`).
    #[arg(long, requires = "input")]
    topic: Option<String>,
    /// Window length [s].
    #[arg(long, default_value_t = 300.0)]
    window_s: f64,
    /// Beat time between two windows [s] (the live node's update period).
    #[arg(long, default_value_t = 5.0)]
    step_s: f64,
    /// How the metrics are computed: `neurokit2` (NeuroKit2 0.3.0's defaults) or `task_force`.
    #[arg(long, default_value = "neurokit2")]
    method: String,
    /// Detect and correct ectopic, missed and extra beats in each window (Lipponen & Tarvainen).
    #[arg(long)]
    artefact_correction: bool,
    /// Directory for `hrv_windows.csv` (created if missing).
    #[arg(long, value_name = "DIR", requires = "input")]
    output_dir: Option<PathBuf>,
    /// Write the windowed metrics to this CSV file (instead of, or besides, `--output-dir`).
    #[arg(long, value_name = "FILE", requires = "input")]
    csv: Option<PathBuf>,
    /// Draw the PNG report (tachogram, PSD, Poincaré, DFA) of one window to this file.
    #[arg(long, value_name = "FILE.png", requires = "input")]
    report: Option<PathBuf>,
    /// The window the report shows (0-based; default: the last).
    #[arg(long, value_name = "N", requires = "report")]
    report_window: Option<usize>,
}

pub fn run(args: HrvArgs) -> anyhow::Result<()> {
    match &args.input {
        Some(input) => run_offline(input, &args.offline),
        None => anyhow::bail!(
            "sh_cardio hrv needs --input FILE here: this build has only the offline command"
        ),
    }
}

/// The offline command: read, run the windows, write the CSV and report, print the summary.
fn run_offline(input: &Path, args: &OfflineArgs) -> anyhow::Result<()> {
    let method = Method::from_name(&args.method)?;
    let cfg = run::RunConfig {
        window: WindowConfig {
            window_s: args.window_s,
            ..WindowConfig::default()
        },
        step_s: args.step_s,
        artefact_correction: args.artefact_correction,
        keep_window: args.report_window,
    };
    let file = hrv_files::read(input, args.format, args.topic.as_deref())?;
    let bar = progress_bar(file.beats.len() as u64, "beats");
    let result = run::run_windows(
        &file.beats,
        &cfg,
        |series| hrv::analyse(series, &method),
        |done| bar.set_position(done),
    )?;
    bar.finish_and_clear();
    let mut csv_paths: Vec<PathBuf> = args.csv.iter().cloned().collect();
    if let Some(dir) = &args.output_dir {
        csv_paths.push(dir.join(table::FILE_NAME));
    }
    for path in &csv_paths {
        table::write(path, &result.windows)
            .with_context(|| format!("writing {}", path.display()))?;
    }
    if let Some(path) = &args.report {
        if let (Some(k), None) = (args.report_window, &result.kept) {
            anyhow::bail!(
                "--report-window {k}: the run has {} windows",
                result.windows.len()
            );
        }
        let title = report_title(input, &result, &method);
        report::write_report(path, &title, &file.beats, &cfg.window, &result, &method)?;
    }
    print!(
        "{}",
        summary::summary(
            &input.display().to_string(),
            &file,
            &cfg,
            &result,
            &method.summary()
        )
    );
    for path in csv_paths.iter().chain(&args.report) {
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn report_title(input: &Path, result: &run::RunResult, method: &Method) -> String {
    let name = input.file_name().map_or_else(
        || input.display().to_string(),
        |n| n.to_string_lossy().into(),
    );
    match &result.kept {
        Some(k) => {
            let w = &result.windows[k.index];
            format!(
                "{name}: window {} ({:.0}-{:.0} s, {} beats), method {}",
                k.index, w.start_s, w.end_s, w.beats, method.name
            )
        }
        None => format!("{name}: no window analysed"),
    }
}
