//! `sh_cardio hrv`: heart-rate variability. Live (the default): a ROS 2 node that subscribes
//! `heartbeat` and publishes `hrv` until SIGINT/SIGTERM (or `--duration-s`); see docs/HRV.md.

use std::path::PathBuf;

use anyhow::Context as _;
use sh_cardio::ros::hrv_node::config::HrvNodeConfig;
use sh_cardio::ros::hrv_node::live_window::LiveWindow;
use sh_cardio::ros::hrv_node::panel::Panel;
use sh_cardio::ros::hrv_node::{run_hrv_node, HrvNodeSetup};
use sh_cardio::ros::ros_args::RosArgs;
use sh_cardio::ros::ServiceMappingName;

/// Arguments of `sh_cardio hrv`.
#[derive(Debug, clap::Args)]
pub struct HrvArgs {
    /// The live node's flags.
    #[command(flatten)]
    live: LiveArgs,
}

/// Flags of the live node. `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE` and
/// `ROS_LOCALHOST_ONLY` come from the environment; `--ros-args` as for `sh_cardio node`
/// (`-p window_s:=60`, `--params-file`, `-r __ns:=/patient_a`, `-r heartbeat:=...`).
#[derive(Debug, clap::Args)]
pub struct LiveArgs {
    /// Live node configuration (default: the built-in copy of config/hrv.yaml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// ROS namespace of the node: `heartbeat` and `hrv` are relative, so this selects the
    /// patient (the sim node started with the same --namespace).
    #[arg(long, value_name = "NS")]
    namespace: Option<String>,
    /// ROS node name (default hrv).
    #[arg(long, value_name = "NAME")]
    name: Option<String>,
    /// Service request/reply format: fastdds (ROS 2 default RMW) or cyclonedds.
    #[arg(long, value_name = "MAPPING")]
    service_mapping: Option<ServiceMappingName>,
    /// Stop by itself after this many wall seconds (benchmarks, scripts).
    #[arg(long, value_name = "S")]
    duration_s: Option<f64>,
    /// Write the run's figures (counts, beat→hrv latency) as JSON to this file at shutdown.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
}

pub fn run(args: HrvArgs, ros_tokens: &[String]) -> anyhow::Result<()> {
    run_live(args.live, ros_tokens)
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
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the tokio runtime")?;
    let shutdown = super::node::shutdown_signal(args.duration_s);
    let report = runtime.block_on(run_hrv_node(setup, LiveWindow::new(), Panel, shutdown))?;
    eprintln!("sh_cardio hrv: {}", report.summary());
    if let Some(path) = args.report {
        let json = serde_json::to_string_pretty(&report)?;
        std::fs::write(&path, json + "\n")
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    runtime.shutdown_timeout(std::time::Duration::from_secs(2));
    Ok(())
}
