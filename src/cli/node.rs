//! `sh_cardio node`: parse the flags, load the configuration, run the real-time ROS 2 node
//! until SIGINT/SIGTERM (or `--duration-s`), print the run's figures.

use std::path::PathBuf;

use anyhow::Context as _;
use serde_yaml::Value;
use sh_cardio::config::ros_args::{self, RosArgs};
use sh_cardio::config::{labelled_sets, Config, LateLayer, NodeIdentity, Origin, Override};
use sh_cardio::ports::MessageSink;
use sh_cardio::ros::parameter_overrides::parameter_overrides;
use sh_cardio::ros::{run_node, NodeSetup, ServiceMappingName};

use super::limits;

/// Arguments of `sh_cardio node`. Flags override the configuration file; `ROS_DOMAIN_ID`,
/// `ROS_AUTOMATIC_DISCOVERY_RANGE` and `ROS_LOCALHOST_ONLY` come from the environment.
#[derive(Debug, clap::Args)]
pub struct NodeArgs {
    /// Configuration file (default: the built-in copy of config/default.yaml).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Parameter preset: printed, original-cvna, figure-fit.
    #[arg(long, value_name = "P")]
    preset: Option<String>,
    /// Override one configuration value, e.g. `--set model.theta_cna_s=3.0`,
    /// `--set node.publish_rate_hz=200` (repeatable, applied in order).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// ROS namespace of the node (topics and services are relative and move with it).
    #[arg(long, value_name = "NS")]
    namespace: Option<String>,
    /// ROS node name.
    #[arg(long, value_name = "NAME")]
    name: Option<String>,
    // Checked with the configuration (as `node.time_scale` from any layer is), so the error
    // is the configuration's, naming this flag: exit status 1.
    #[arg(long, value_name = "X", allow_negative_numbers = true,
        help = limits::TIME_SCALE.help("Simulated seconds per wall second (1 = real time, 0 = paused)."))]
    time_scale: Option<f64>,
    #[arg(long, value_name = "HZ", allow_negative_numbers = true,
        help = limits::PUBLISH_RATE_HZ.help("Rate of blood_pressure and neural_activity, wall-clock Hz."))]
    publish_rate_hz: Option<f64>,
    /// Service request/reply format: fastdds (ROS 2 default RMW) or cyclonedds.
    #[arg(long, value_name = "MAPPING")]
    service_mapping: Option<ServiceMappingName>,
    #[arg(long, value_name = "S", value_parser = limits::WALL_DURATION_S,
        help = limits::WALL_DURATION_S.help("Stop by itself after this many wall seconds (benchmarks, scripts)."))]
    duration_s: Option<f64>,
    /// Write the run's figures (jitter, drift, CPU) as JSON to this file at shutdown.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Record every published topic (or `record.topics`) to this MCAP file from the start
    /// (sets `record.path`); see docs/RECORDING.md.
    #[arg(long, value_name = "FILE")]
    record: Option<PathBuf>,
    #[arg(long, value_name = "PORT", value_parser = limits::FOXGLOVE_PORT,
        help = limits::FOXGLOVE_PORT.help("Serve the topics over the Foxglove WebSocket protocol on this port, on 127.0.0.1 (sets node.foxglove_port; 0 = off, the default; see docs/LIVEVIEW.md)."))]
    foxglove_port: Option<u16>,
}

/// The configuration in layers, each over the one before: the file (or built-in default) and
/// `--preset`, `--set`, the flags, then the ROS arguments (`-p`, `--params-file`, `-r __node`,
/// `-r __ns`, topic remaps, rosout switches). Every layer is validated with the file's rules,
/// and an error names the layer that set the bad value. The params files' sections are chosen
/// by the node's name and namespace the layers below give, after `-r __node` / `-r __ns`.
fn load_config(args: &NodeArgs, ros: &RosArgs) -> anyhow::Result<Config> {
    let mut overrides = labelled_sets(&args.sets)?;
    let flag = |flag: &'static str, key: &str, value: Value| Override {
        origin: Origin::Flag(flag),
        key: key.into(),
        value,
    };
    if let Some(scale) = args.time_scale {
        overrides.push(flag("time-scale", "node.time_scale", Value::from(scale)));
    }
    if let Some(rate) = args.publish_rate_hz {
        overrides.push(flag(
            "publish-rate-hz",
            "node.publish_rate_hz",
            Value::from(rate),
        ));
    }
    if let Some(port) = args.foxglove_port {
        overrides.push(flag(
            "foxglove-port",
            "node.foxglove_port",
            Value::from(port),
        ));
    }
    if let Some(name) = &args.name {
        overrides.push(flag("name", "node.name", Value::from(name.as_str())));
    }
    if let Some(namespace) = &args.namespace {
        overrides.push(flag(
            "namespace",
            "node.namespace",
            Value::from(namespace.as_str()),
        ));
    }
    // The node's name before and after `-r __node` / `-r __ns` (remap rules name the former).
    let mut identity = None;
    let mut config = Config::load_in_layers(
        args.config.as_deref(),
        args.preset.as_deref(),
        &overrides,
        |before: &NodeIdentity| -> anyhow::Result<LateLayer> {
            let (name, namespace) = ros.node_identity(&before.name, &before.namespace);
            let fully_qualified = ros_args::resolve(&namespace, &name);
            let parameters = parameter_overrides(&ros.assignments(&fully_qualified)?)?;
            for ignored in &parameters.ignored {
                log::info!(
                    "ROS parameter {ignored} accepted and ignored: this node is its own clock"
                );
            }
            identity = Some((before.name.clone(), name, namespace));
            Ok(parameters.layer)
        },
    )?;
    let (original_name, name, namespace) =
        identity.context("the configuration's last layer was not loaded")?;
    config.node.name = name;
    config.node.namespace = namespace;
    for (from, to) in ros.name_remaps(&original_name) {
        config.node.remap.insert(from, to);
    }
    if let Some(mapping) = args.service_mapping {
        config.node.service_mapping = mapping;
    }
    if let Some(rosout) = ros.rosout {
        config.node.rosout = rosout;
    }
    config.node.validate()?;
    Ok(config)
}

/// Resolves when SIGINT, SIGTERM or SIGHUP arrives, or after `duration_s`. SIGHUP (the
/// terminal closing, `nohup`-less ssh logout) stops the node as SIGTERM does, so a recording
/// is finished rather than cut.
///
/// The handlers are installed here, at once, not when the future is first polled: a signal
/// that arrives while a node (or a ward of hundreds) is still being set up is then kept and
/// stops it cleanly as soon as it runs, instead of killing the process with the default
/// action halfway through creating its entities or its recording.
pub(super) fn shutdown_signal(
    runtime: &tokio::runtime::Runtime,
    duration_s: Option<f64>,
) -> impl std::future::Future<Output = ()> {
    use tokio::signal::unix::SignalKind;
    let _inside = runtime.enter();
    let interrupt = listen(SignalKind::interrupt(), "SIGINT");
    let terminate = listen(SignalKind::terminate(), "SIGTERM");
    let hangup = listen(SignalKind::hangup(), "SIGHUP");
    async move {
        let deadline = async {
            match duration_s {
                // In range: the flag's parser bounds it (`limits::WALL_DURATION_S`).
                Some(s) => tokio::time::sleep(std::time::Duration::from_secs_f64(s)).await,
                None => std::future::pending().await,
            }
        };
        tokio::select! {
            _ = received(interrupt) => log::info!("SIGINT received"),
            _ = received(terminate) => log::info!("SIGTERM received"),
            _ = received(hangup) => log::info!("SIGHUP received"),
            _ = deadline => log::info!("--duration-s elapsed"),
        }
    }
}

/// The handler for `kind`, or `None` (with a warning) when it cannot be installed.
fn listen(
    kind: tokio::signal::unix::SignalKind,
    name: &str,
) -> Option<tokio::signal::unix::Signal> {
    tokio::signal::unix::signal(kind)
        .map_err(|e| log::warn!("cannot listen for {name}: {e}"))
        .ok()
}

/// Resolves when `signal` arrives; never without a handler.
async fn received(signal: Option<tokio::signal::unix::Signal>) {
    match signal {
        Some(mut signal) => {
            signal.recv().await;
        }
        None => std::future::pending::<()>().await,
    }
}

/// Puts the process under `SCHED_FIFO` at `priority` (`node.realtime_priority`; 0 leaves the
/// normal scheduler). Called before any thread exists, so the runtime, DDS and simulation
/// threads inherit it; a refusal (no root, `CAP_SYS_NICE` or `rtprio` limit) is a warning,
/// not a failure, as the key's documentation says.
pub(super) fn apply_realtime_priority(priority: u8) {
    if priority == 0 {
        return;
    }
    match sh_cardio::ros::realtime::set_fifo_priority(priority) {
        Ok(()) => log::info!("running under SCHED_FIFO priority {priority}"),
        Err(e) => log::warn!("node.realtime_priority not applied: {e}; running normally"),
    }
}

pub fn run(args: NodeArgs, ros_tokens: &[String]) -> anyhow::Result<()> {
    let ros = RosArgs::parse(ros_tokens)?;
    let level = ros.log_level.unwrap_or(log::LevelFilter::Info);
    env_logger::Builder::from_env(
        env_logger::Env::default().default_filter_or(format!("sh_cardio={level}")),
    )
    .init();
    let mut config = load_config(&args, &ros)?;

    // The recorder, from `config.record` and `--record`.
    if let Some(path) = args.record {
        config.record.path = Some(path);
    }
    config.record.check()?;
    if let Some(path) = &config.record.path {
        // The operator's own path: refused at start-up, before anything runs, rather than
        // found out from the log of a node that "records" nothing.
        sh_cardio::record::output::check_free(path, config.record.overwrite)
            .context("--record / record.path")?;
    }
    // Always present, so `start_recording` works even when nothing is recorded at start.
    let sink: Option<Box<dyn MessageSink>> =
        Some(Box::new(sh_cardio::record::sink::McapSink::new(
            config.record.clone(),
            sh_cardio::config::run_metadata(&config),
        )));

    let setup = NodeSetup {
        node: config.node.clone(),
        params: config.model.clone(),
        seed: config.seed,
        preset: config.preset.to_string(),
        honour_environment: true,
    };
    apply_realtime_priority(config.node.realtime_priority);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the tokio runtime")?;
    let report = runtime.block_on(run_node(
        setup,
        sink,
        shutdown_signal(&runtime, args.duration_s),
    ))?;
    eprintln!("sh_cardio node: {}", report.summary());
    if let Some(path) = args.report {
        let json = serde_json::to_string_pretty(&report)?;
        std::fs::write(&path, json + "\n")
            .with_context(|| format!("cannot write the report to {}", path.display()))?;
    }
    // RustDDS threads may linger a moment; the node is done.
    runtime.shutdown_timeout(std::time::Duration::from_secs(2));
    Ok(())
}
