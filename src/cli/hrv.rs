//! `sh_cardio hrv`: heart-rate variability, two modes with the same analysis (docs/HRV.md).
//!
//! - Live (no `--input`): a ROS 2 node that subscribes `heartbeat` and publishes `hrv` until
//!   SIGINT/SIGTERM (or `--duration-s`): [`run_live`]. With `--patients` or `--cohort` it is
//!   the ward monitor: one such node per patient of a cohort, and `/hrv_summary`.
//! - Offline (`--input FILE`): read the beats of a `beats.csv`, an RR text file or an MCAP
//!   recording, analyse a sliding window every `--step-s`, write `hrv_windows.csv`, print a
//!   summary and optionally draw the PNG report: [`run_offline`].

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use sh_cardio::cohort::{self, CohortFile, PatientRange};
use sh_cardio::config::ros_args::RosArgs;
use sh_cardio::hrv::window::WindowConfig;
use sh_cardio::hrv::{self, Method};
use sh_cardio::hrv_files::{self, report, run, summary, table, InputFormat};
use sh_cardio::ros::hrv_node::config::HrvNodeConfig;
use sh_cardio::ros::hrv_node::live_window::LiveWindow;
use sh_cardio::ros::hrv_node::panel::Panel;
use sh_cardio::ros::hrv_node::{run_hrv_node, run_hrv_ward, HrvNodeSetup, HrvWard};
use sh_cardio::ros::ServiceMappingName;

use super::limits;
use super::model_args::progress_bar;

/// Arguments of `sh_cardio hrv`.
#[derive(Debug, clap::Args)]
pub struct HrvArgs {
    /// Analyse this file offline instead of running the live node: `beats.csv` (from
    /// `sh_cardio simulate`), RR text in seconds (PhysioNet style: an offset line then one
    /// interval per line, or `time rr` columns) or an MCAP recording with a `heartbeat` topic.
    #[arg(long, value_name = "FILE")]
    input: Option<PathBuf>,
    #[command(flatten)]
    offline: OfflineArgs,
    /// The live node's flags.
    #[command(flatten)]
    live: LiveArgs,
}

pub fn run(args: HrvArgs, ros_tokens: &[String]) -> anyhow::Result<()> {
    match &args.input {
        Some(input) => {
            if !ros_tokens.is_empty() {
                anyhow::bail!("--ros-args is for the live node; with --input use the flags");
            }
            run_offline(input, &args.offline)
        }
        None => run_live(args.live, ros_tokens),
    }
}

/// Offline window length [s]: the Task Force short-term length, as the live node's default.
const DEFAULT_WINDOW_S: f64 = 300.0;
/// Offline step between windows [s], the live node's default update period.
const DEFAULT_STEP_S: f64 = 5.0;

/// The options of the offline command (`--input`).
#[derive(Debug, clap::Args)]
struct OfflineArgs {
    /// Input format; default: detected from the content and the extension.
    #[arg(long, value_enum, requires = "input")]
    format: Option<InputFormat>,
    /// The heartbeat topic of a recording with several (e.g. `/patient1/heartbeat`).
    #[arg(long, requires = "input")]
    topic: Option<String>,
    #[arg(long, value_name = "S", requires = "input", value_parser = limits::HRV_WINDOW_S,
        help = limits::HRV_WINDOW_S.help("Window length [s] (default 300; the live node takes `window_s` from its config, in the same range)."))]
    window_s: Option<f64>,
    #[arg(long, value_name = "S", requires = "input", value_parser = limits::HRV_STEP_S,
        help = limits::HRV_STEP_S.help("Beat time between two windows [s] (default 5; the live node's update_period_s, in the same range)."))]
    step_s: Option<f64>,
    /// How the metrics are computed: `neurokit2` (default: NeuroKit2 0.3.0's defaults) or
    /// `task_force`.
    #[arg(long, requires = "input")]
    method: Option<String>,
    /// Detect and correct ectopic, missed and extra beats in each window (Lipponen & Tarvainen).
    #[arg(long, requires = "input")]
    artefact_correction: bool,
    /// Also write the windows due before the first `window_s` of beats had passed (shorter than
    /// `window_s`): then the rows are exactly the messages the live node publishes.
    #[arg(long, requires = "input")]
    partial_windows: bool,
    /// Directory for `hrv_windows.csv` (created if missing).
    #[arg(long, value_name = "DIR", requires = "input")]
    output_dir: Option<PathBuf>,
    /// Write the windowed metrics to this CSV file (instead of, or besides, `--output-dir`).
    #[arg(long, value_name = "FILE", requires = "input")]
    csv: Option<PathBuf>,
    /// Draw the PNG report (tachogram, PSD, Poincaré, DFA) of one window to this file.
    #[arg(long, value_name = "FILE.png", requires = "input")]
    plot: Option<PathBuf>,
    #[arg(long, value_name = "N", requires = "plot", value_parser = limits::PLOT_WINDOW,
        help = limits::PLOT_WINDOW.help("The window the PNG report shows (0-based; default: the last; past the last is refused after the run)."))]
    plot_window: Option<usize>,
}

/// The offline command: read, run the windows, write the CSV and report, print the summary.
fn run_offline(input: &Path, args: &OfflineArgs) -> anyhow::Result<()> {
    let method = Method::from_name(args.method.as_deref().unwrap_or("neurokit2"))?;
    let cfg = run::RunConfig {
        window: WindowConfig {
            window_s: args.window_s.unwrap_or(DEFAULT_WINDOW_S),
            ..WindowConfig::default()
        },
        step_s: args.step_s.unwrap_or(DEFAULT_STEP_S),
        artefact_correction: args.artefact_correction,
        partial_windows: args.partial_windows,
        keep_window: args.plot_window,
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
    if let Some(path) = &args.plot {
        if let (Some(k), None) = (args.plot_window, &result.kept) {
            anyhow::bail!(
                "--plot-window {k}: the run has {} windows",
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
    for path in csv_paths.iter().chain(&args.plot) {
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

/// Flags of the live node. `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE` and
/// `ROS_LOCALHOST_ONLY` come from the environment; `--ros-args` as for `sh_cardio node`
/// (`-p window_s:=60`, `--params-file`, `-r __ns:=/patient_a`, `-r heartbeat:=...`).
#[derive(Debug, clap::Args)]
pub struct LiveArgs {
    /// Live node configuration (default: the built-in copy of config/hrv.yaml).
    #[arg(long, value_name = "FILE", conflicts_with = "input")]
    config: Option<PathBuf>,
    /// ROS namespace of the node: `heartbeat` and `hrv` are relative, so this selects the
    /// patient (the sim node started with the same --namespace).
    #[arg(long, value_name = "NS", conflicts_with = "input")]
    namespace: Option<String>,
    /// ROS node name (default hrv).
    #[arg(long, value_name = "NAME", conflicts_with = "input")]
    name: Option<String>,
    /// Ward monitor: follow these patients of a cohort (`sh_cardio cohort`), a count N
    /// (patients 0..N) or an index range A..B, one HRV node in each patient's namespace
    /// (/<prefix>007/hrv), all in this one process, plus `/hrv_summary`. Allowed: [1, 500]
    /// patients per process, indices below 1000000.
    #[arg(long, value_name = "N|A..B", conflicts_with_all = ["input", "namespace"])]
    patients: Option<String>,
    /// Ward monitor: follow the patients of this cohort file (its `patients` and
    /// `namespace_prefix`; --patients and --prefix override them).
    #[arg(long = "cohort", value_name = "FILE", conflicts_with_all = ["input", "namespace"])]
    cohort_file: Option<PathBuf>,
    /// Ward monitor: the cohort's namespace prefix (default `patient_`, or the cohort file's).
    #[arg(long, value_name = "PREFIX", conflicts_with_all = ["input", "namespace"])]
    prefix: Option<String>,
    #[arg(long, value_name = "S", conflicts_with = "input", value_parser = limits::SUMMARY_PERIOD_S,
        help = limits::SUMMARY_PERIOD_S.help("Ward monitor: wall time between two /hrv_summary messages (default 1 s)."))]
    summary_period_s: Option<f64>,
    /// Service request/reply format: fastdds (ROS 2 default RMW) or cyclonedds.
    #[arg(long, value_name = "MAPPING", conflicts_with = "input")]
    service_mapping: Option<ServiceMappingName>,
    #[arg(long, value_name = "S", conflicts_with = "input", value_parser = limits::WALL_DURATION_S,
        help = limits::WALL_DURATION_S.help("Stop by itself after this many wall seconds (benchmarks, scripts)."))]
    duration_s: Option<f64>,
    /// Write the run's figures (counts, beat→hrv latency) as JSON to this file at shutdown.
    #[arg(long, value_name = "FILE", conflicts_with = "input")]
    report: Option<PathBuf>,
}

/// The configuration in layers: the file (or built-in default), the flags, then the ROS
/// arguments; each value is checked as it is set and an error names who set it.
fn load_live_config(args: &LiveArgs, ros: &RosArgs) -> anyhow::Result<HrvNodeConfig> {
    let mut config = HrvNodeConfig::load(args.config.as_deref())?;
    let flag = |name: &'static str| sh_cardio::config::Origin::Flag(name);
    if let Some(namespace) = &args.namespace {
        config.set(
            "node.namespace",
            &serde_yaml::Value::from(namespace.as_str()),
            &flag("namespace"),
        )?;
    }
    if let Some(name) = &args.name {
        config.set(
            "node.name",
            &serde_yaml::Value::from(name.as_str()),
            &flag("name"),
        )?;
    }
    if let Some(mapping) = args.service_mapping {
        config.node.service_mapping = mapping;
    }
    config.apply_ros_args(ros)?;
    Ok(config)
}

fn run_live(args: LiveArgs, ros_tokens: &[String]) -> anyhow::Result<()> {
    let ros = RosArgs::parse(ros_tokens)?;
    let level = ros.log_level.unwrap_or(log::LevelFilter::Info);
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or(format!("sh_cardio={level}")),
    )
    .init();
    let config = load_live_config(&args, &ros)?;
    let setup = HrvNodeSetup {
        config,
        honour_environment: true,
    };
    let ward = ward_of(&args)?;
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the tokio runtime")?;
    let shutdown = super::node::shutdown_signal(&runtime, args.duration_s);
    let json = match ward {
        None => {
            let report =
                runtime.block_on(run_hrv_node(setup, LiveWindow::new(), Panel, shutdown))?;
            eprintln!("sh_cardio hrv: {}", report.summary());
            serde_json::to_string_pretty(&report)?
        }
        Some(ward) => {
            let report = runtime.block_on(run_hrv_ward(
                setup,
                ward,
                LiveWindow::new(),
                Panel,
                shutdown,
            ))?;
            for (namespace, patient) in &report.patients {
                eprintln!("sh_cardio hrv: {namespace}: {}", patient.summary());
            }
            eprintln!(
                "sh_cardio hrv: {} patients followed, {} summaries published",
                report.patients.len(),
                report.summaries_published
            );
            serde_json::to_string_pretty(&report)?
        }
    };
    if let Some(path) = args.report {
        std::fs::write(&path, json + "\n")
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    runtime.shutdown_timeout(std::time::Duration::from_secs(2));
    Ok(())
}

/// The ward the monitor follows, if any: `--patients`, `--prefix` and `--cohort` (whose
/// `patients` and `namespace_prefix` the flags override); `None` for the lone node.
fn ward_of(args: &LiveArgs) -> anyhow::Result<Option<HrvWard>> {
    if args.patients.is_none() && args.cohort_file.is_none() {
        if args.prefix.is_some() || args.summary_period_s.is_some() {
            anyhow::bail!("--prefix and --summary-period-s are for the ward monitor: add --patients or --cohort");
        }
        return Ok(None);
    }
    let file = args
        .cohort_file
        .as_deref()
        .map(CohortFile::read)
        .transpose()?;
    let patients = match (&args.patients, file.as_ref().and_then(|f| f.patients)) {
        (Some(text), _) => PatientRange::parse(text)?,
        (None, Some(n)) => PatientRange::new(0, n)?,
        (None, None) => anyhow::bail!(
            "--cohort {}: the file gives no `patients`; say which with --patients",
            args.cohort_file
                .as_deref()
                .unwrap_or(Path::new(""))
                .display()
        ),
    };
    let prefix = match (&args.prefix, &file) {
        (Some(prefix), _) => prefix.clone(),
        (None, Some(file)) => file.namespace_prefix.clone(),
        (None, None) => cohort::DEFAULT_PREFIX.to_string(),
    };
    cohort::check_prefix(&prefix)?;
    Ok(Some(HrvWard {
        prefix,
        patients,
        summary_period_s: args.summary_period_s.unwrap_or(1.0),
    }))
}
