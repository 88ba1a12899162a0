//! The running node, as orchestration: the DDS participant, the ROS node with its parameters,
//! the entities ([`super::entities`]), the service tasks, and the simulation thread that runs
//! the [`Driver`]. Everything that changes the model goes through one channel into that
//! thread, so commands are applied between integration steps and never race with stepping.

use std::future::Future;
use std::sync::mpsc;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures::FutureExt;
use ros2_client::{NodeOptions, ParameterValue};
use tokio::sync::oneshot;

use crate::model::{ParamError, Params, Simulation};

use super::dds_threads;
use super::driver::{Command, Driver};
use super::entities::{create_err, wall_now_ns, Logger, Publishing, RosOutputs, Servers};
use super::network::{self, NetworkChoice};
use super::node_config::{NodeConfig, NodeConfigError, ServiceMappingName};
use super::parameter_services::ParameterServers;
use super::parameters::{self, RunningValues, SetAction};
use super::realtime::{self, WaitPolicy};
use super::sink::MessageSink;
use super::stats::{cpu_seconds, RunReport};

/// Everything the node needs to start.
#[derive(Debug, Clone)]
pub struct NodeSetup {
    /// The `node:` section.
    pub node: NodeConfig,
    /// Model parameters (already overridden by config and `--set`).
    pub params: Params,
    /// Seed of the delay-noise generator.
    pub seed: u64,
    /// Name of the preset `params` started from.
    pub preset: String,
    /// Read `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`, `ROS_LOCALHOST_ONLY` (the
    /// command line does); `false` uses the config alone (in-process tests, which must not be
    /// opened to the network by a stray variable).
    pub honour_environment: bool,
}

/// Why the node could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// A `node:` value is invalid. Fix the config.
    #[error(transparent)]
    Config(#[from] NodeConfigError),
    /// The model parameters are invalid. Fix the config.
    #[error("model parameters: {0}")]
    Params(#[from] ParamError),
    /// The environment or the DDS participant (see [`network`]).
    #[error(transparent)]
    Network(#[from] network::NetworkError),
    /// The simulation thread ended without handing its state back (it panicked; the panic
    /// message is on stderr).
    #[error("the simulation thread stopped unexpectedly")]
    SimulationThread,
    /// The DDS participant's threads ended while the node ran (see [`dds_threads`]): it could
    /// no longer publish or be discovered, so it stopped. Any recording was finished first.
    /// Restart the node.
    #[error(transparent)]
    DdsThreadsDied(#[from] dds_threads::DdsThreadsDied),
    /// ros2-client refused to create an entity (node, topic, publisher, service), or the
    /// simulation thread could not be started.
    #[error("cannot create {what}: {source}")]
    Create {
        /// Which entity.
        what: String,
        /// ros2-client's (or the operating system's) error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// The monotonic clock and the wall clock (ns since the Unix epoch) read at the same instant.
/// Stamps are the wall-clock origin plus simulated time paced from the monotonic instant, so
/// any time between the two readings would shift every stamp by as much: on a loaded machine
/// the thread can be descheduled there for milliseconds (stamps were seen 5-12 ms ahead of the
/// wall clock). Reads again when the pair was not taken within a few µs, keeping the
/// tightest pair.
fn read_clocks_together() -> (Instant, i64) {
    const TIGHT: Duration = Duration::from_micros(20);
    let mut best: Option<(Instant, i64, Duration)> = None;
    for _ in 0..5 {
        let monotonic = Instant::now();
        let wall_ns = wall_now_ns();
        let gap = monotonic.elapsed();
        if best.is_none_or(|(_, _, best_gap)| gap < best_gap) {
            best = Some((monotonic, wall_ns, gap));
        }
        if gap <= TIGHT {
            break;
        }
    }
    let (monotonic, wall_ns, _) = best.expect("at least one reading");
    (monotonic, wall_ns)
}

/// The ros2-client node options: the parameters (declared from `running`, described by the
/// table, checked and applied through `set_action`, changes sent on `commands`), rosout, and
/// which parameter services ros2-client serves itself.
fn node_options(
    config: &NodeConfig,
    running: &RunningValues,
    set_action: &SetAction,
    commands: mpsc::Sender<Command>,
) -> NodeOptions {
    let mut options = NodeOptions::new()
        .enable_rosout(config.rosout)
        // ros2-client's own parameter services speak the Enhanced format only; for Cyclone
        // peers the node serves them itself (see `parameter_services`).
        .start_parameter_services(config.service_mapping == ServiceMappingName::Fastdds);
    for (name, value) in running.declarations() {
        options = options.declare_parameter(name, value);
    }
    // What `describe_parameters` answers, in both service mappings (the Cyclone-format
    // services ask the node for the same descriptors).
    for parameter in &parameters::PARAMETERS {
        options = options.parameter_descriptor(parameter.descriptor());
    }
    // ros2-client's callbacks speak `Result<(), String>`: the refusal becomes its text here.
    let validator = set_action.clone();
    options = options.parameter_validator(Box::new(move |name: &str, value: &ParameterValue| {
        validator.validate(name, value).map_err(|e| e.to_string())
    }));
    let action = set_action.clone();
    options.parameter_set_action(Box::new(
        move |name: &str, value: &ParameterValue| match action
            .change(name, value)
            .map_err(|e| e.to_string())?
        {
            Some(change) => commands
                .send(Command::Parameter(change))
                .map_err(|_| "the simulation task has stopped".to_string()),
            None => Ok(()),
        },
    ))
}

/// The start-up line: where the node is and what it runs.
fn startup_line(
    config: &NodeConfig,
    node_name: &ros2_client::NodeName,
    choice: &NetworkChoice,
    preset: &str,
    sim: &Simulation,
) -> String {
    let p = sim.params();
    format!(
        "{} on domain {} ({}; discovery range {:?}), services {:?} mapping, {} Hz sensors, \
         time_scale {}; preset {}, theta_cna_s {} s, theta_vna_s {} s, xi_cna_s {} s, \
         xi_vna_s {} s, noise {}, respiration {}, seed {}",
        node_name.fully_qualified_name(),
        choice.domain_id,
        choice.reason,
        choice.range,
        config.service_mapping,
        config.publish_rate_hz,
        config.time_scale,
        preset,
        p.theta_cna_s,
        p.theta_vna_s,
        p.xi_cna_s,
        p.xi_vna_s,
        p.noise_mode,
        p.respiration,
        sim.seed()
    )
}

/// The node's ROS side, created and served: the shared node, its logger, the outputs the
/// driver publishes through, and the sender that stops the driver.
struct RosSide {
    node_name: ros2_client::NodeName,
    logger: Logger,
    outputs: RosOutputs,
    stop: mpsc::Sender<Command>,
}

/// Creates the node with its parameters, topics, publishers and services on `context`, and
/// starts serving them (each request a command on `commands`).
fn start_ros(
    context: &ros2_client::Context,
    config: &NodeConfig,
    running: &RunningValues,
    sink: Option<Box<dyn MessageSink>>,
    commands: mpsc::Sender<Command>,
) -> Result<RosSide, NodeError> {
    let set_action = SetAction::new(running.clone());
    let options = node_options(config, running, &set_action, commands.clone());
    let node_name = config.node_name()?;
    let mut node = context
        .new_node(node_name.clone(), options)
        .map_err(create_err("the ROS 2 node"))?;
    let publishing = Publishing::create(&mut node, config, sink)?;
    let servers = Servers::create(&mut node, config)?;
    let parameter_servers = match config.service_mapping {
        ServiceMappingName::Fastdds => None,
        ServiceMappingName::Cyclonedds => Some(
            ParameterServers::create(&mut node, config.service_mapping.mapping())
                .map_err(create_err("parameter services"))?,
        ),
    };
    let spinner = node.spinner().map_err(create_err("the node spinner"))?;
    tokio::spawn(async move {
        if let Err(e) = spinner.spin().await {
            log::error!("ROS 2 spinner stopped: {e}");
        }
    });
    servers.spawn(&commands);
    let node = Arc::new(node);
    if let Some(servers) = parameter_servers {
        servers.spawn(Arc::clone(&node));
    }
    Ok(RosSide {
        node_name,
        logger: Logger::new(&node, config.rosout),
        outputs: publishing.outputs(node, set_action),
        stop: commands,
    })
}

/// Runs the node until `shutdown` resolves, then finishes the sink and reports what happened.
/// Must be called inside a tokio runtime (multi-threaded recommended).
pub async fn run_node(
    setup: NodeSetup,
    sink: Option<Box<dyn MessageSink>>,
    shutdown: impl Future<Output = ()>,
) -> Result<RunReport, NodeError> {
    let config = setup.node.clone();
    config.validate()?;
    let sim = Simulation::new(setup.params.clone(), setup.seed)?;
    let honour = setup.honour_environment;
    let choice: NetworkChoice =
        network::choose_network(&config, |k| honour.then(|| std::env::var(k).ok()).flatten())?;
    let (context, dds_threads) = network::build_watched_context(&choice)?;
    let running = RunningValues {
        params: sim.params().clone(),
        time_scale: config.time_scale,
        publish_rate_hz: config.publish_rate_hz,
        preset: setup.preset.clone(),
        seed: sim.seed(),
    };
    let (command_tx, command_rx) = mpsc::channel::<Command>();
    let ros = start_ros(&context, &config, &running, sink, command_tx)?;
    let logger = ros.logger.clone();
    logger.info(&startup_line(
        &config,
        &ros.node_name,
        &choice,
        &setup.preset,
        &sim,
    ));
    if !config.remap.is_empty() {
        let rules: Vec<String> = config
            .remap
            .keys()
            .map(|from| format!("{from} → {}", config.resolved_name(from)))
            .collect();
        logger.info(&format!("remapped: {}", rules.join(", ")));
    }
    let (started, origin_ns) = read_clocks_together();
    let cpu_start = cpu_seconds();
    let mut driver = Driver::new(
        sim,
        config.clone(),
        setup.preset,
        started,
        origin_ns,
        logger,
    );
    let policy = WaitPolicy {
        spin: Duration::from_micros(u64::from(config.spin_wait_us)),
    };
    let (done_tx, done_rx) = oneshot::channel::<(Driver, RosOutputs)>();
    let mut outputs = ros.outputs;
    std::thread::Builder::new()
        .name("sh_cardio-sim".into())
        .spawn(move || {
            if let Err(e) = realtime::tighten_timer_slack() {
                log::debug!("timer slack left at the default: {e}");
            }
            driver.run(&command_rx, policy, &mut outputs);
            let _ = done_tx.send((driver, outputs));
        })
        .map_err(create_err("the simulation thread"))?;

    let (ended, deaf) = until_stopped(shutdown, dds_threads, &ros.stop, done_rx, &ros.logger).await;
    let (driver, mut outputs) = ended.map_err(|_| NodeError::SimulationThread)?;
    let figures = driver.figures();
    let report = RunReport::new(
        driver.stats(),
        Instant::now()
            .saturating_duration_since(started)
            .as_secs_f64(),
        figures.simulated_s,
        figures.total_steps,
        figures.late_ticks,
        figures.dropped_publications,
        cpu_start.zip(cpu_seconds()).map(|(a, b)| b - a),
    );
    driver
        .logger()
        .info(&format!("shutting down: {}", report.summary()));
    outputs.finish();
    match deaf {
        Some(died) => Err(NodeError::DdsThreadsDied(died)),
        None => Ok(report),
    }
}

type Ended = Result<(Driver, RosOutputs), oneshot::error::RecvError>;

/// Waits for `shutdown`, for the DDS threads to die (the node could no longer be heard), or
/// for the simulation thread to end, and has the simulation thread stop; returns what it
/// handed back and, if that was the reason, the DDS threads' death.
async fn until_stopped(
    shutdown: impl Future<Output = ()>,
    dds_threads: dds_threads::DdsThreads,
    stop: &mpsc::Sender<Command>,
    mut done: oneshot::Receiver<(Driver, RosOutputs)>,
    logger: &Logger,
) -> (Ended, Option<dds_threads::DdsThreadsDied>) {
    let shutdown = shutdown.fuse();
    futures::pin_mut!(shutdown);
    let watch = dds_threads::watch(dds_threads, dds_threads::WATCH_PERIOD).fuse();
    futures::pin_mut!(watch);
    tokio::select! {
        _ = &mut shutdown => {
            let _ = stop.send(Command::Stop);
            (done.await, None)
        }
        died = &mut watch => {
            logger.error(&died.to_string());
            let _ = stop.send(Command::Stop);
            (done.await, Some(died))
        }
        ended = &mut done => (ended, None),
    }
}
