//! The simulation node as a part of the [`Host`]: for each patient a ROS node with its
//! parameters, entities ([`super::entities`]) and service tasks, and a [`Driver`] stepped by
//! the [`SimPool`]. Everything that changes a model goes through that patient's
//! [`CommandSender`] into the pool, so commands are applied between integration steps and never
//! race with stepping. [`run_node`] is the one-patient node (`sh_cardio node`); the ward
//! (`sh_cardio cohort`) builds many patients the same way on one host.

use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant};

use ros2_client::{NodeOptions, ParameterValue};

use crate::config::node::{NodeConfig, NodeConfigError, ServiceMappingName};
use crate::model::{ParamError, Params, Simulation};
use crate::ports::{Logger, MessageSink, RunningValues};

use super::dds_threads;
use super::driver::{Command, Driver};
use super::entities::{wall_now_ns, Publishing, Servers};
use super::host::{create_err, CreateError, Ending, Host, HostError};
use super::network::{self, NetworkChoice};
use super::parameter_services::ParameterServers;
use super::parameters::{self, SetAction};
use super::realtime::WaitPolicy;
use super::rosout::node_logger;
use super::sim_pool::{CommandSender, Patient, SimPool};
use super::stats::RunReport;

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
    /// The host could not start its participant.
    #[error(transparent)]
    Host(#[from] HostError),
    /// The simulation threads ended without handing the patients back (a panic; the panic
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
    #[error(transparent)]
    Create(#[from] CreateError),
    /// The process may not open the files its patients' DDS endpoints need. Nothing was
    /// started.
    #[error(transparent)]
    OpenFiles(#[from] super::open_files::OpenFilesError),
    /// Another process already serves some of the ward's patients: the ROS graph holds nodes
    /// with their names. Nothing was started.
    #[error(
        "{} of these patients already run elsewhere on domain {domain}: {} (another process \
         hosts an overlapping index range; split a cohort into disjoint ranges, e.g. \
         --patients 0..50 and --patients 50..100, or use another --prefix)",
        nodes.len(),
        nodes.join(", ")
    )]
    AlreadyInGraph {
        /// The DDS domain.
        domain: u16,
        /// The nodes seen, fully qualified.
        nodes: Vec<String>,
    },
}

/// The monotonic clock and the wall clock (ns since the Unix epoch) read at the same instant.
/// Stamps are the wall-clock origin plus simulated time paced from the monotonic instant, so
/// any time between the two readings would shift every stamp by as much: on a loaded machine
/// the thread can be descheduled there for milliseconds (stamps were seen 5-12 ms ahead of the
/// wall clock). Reads again when the pair was not taken within a few µs, keeping the
/// tightest pair.
pub fn read_clocks_together() -> (Instant, i64) {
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
    commands: CommandSender,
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
pub fn startup_line(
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

/// One patient's place on the ROS graph and in time, before its ROS side exists.
pub struct PatientSpec {
    /// The patient's `node:` section (its own namespace; validated).
    pub config: NodeConfig,
    /// The model, at t = 0.
    pub sim: Simulation,
    /// Name of the preset its parameters started from.
    pub preset: String,
    /// The recorder its messages go to, if any.
    pub sink: Option<Box<dyn MessageSink>>,
    /// Where its stderr lines are labelled (a ward's patients); `None` for the lone node.
    pub log_prefix: Option<String>,
    /// What the cohort file gave it, a YAML flow mapping (`{k_vna: 2.13}`), shown on its
    /// `status`; empty for the lone node.
    pub cohort_values: String,
}

/// Where every patient's time starts: the monotonic instant of simulated t = 0 and its ROS
/// time, ns. One origin for all patients of a process, so their stamps share one mapping and
/// one `/clock` describes them all.
#[derive(Debug, Clone, Copy)]
pub struct TimeOrigin {
    /// Monotonic instant of t = 0.
    pub started: Instant,
    /// ROS time of t = 0, ns since the Unix epoch.
    pub origin_ns: i64,
}

impl TimeOrigin {
    /// Now, on both clocks read together.
    pub fn now() -> TimeOrigin {
        let (started, origin_ns) = read_clocks_together();
        TimeOrigin { started, origin_ns }
    }
}

/// A patient whose ROS side exists and is served, and whose driver is built, waiting for its
/// time origin: the origin is taken once every patient of the process exists, so that none
/// starts out late by the time the others took to create (a patient's driver, with its ECG
/// synthesiser, is built here, not at [`Self::begin`], so the origin falls after that too).
pub struct ReadyPatient {
    driver: Driver,
    outputs: super::entities::RosOutputs,
}

impl ReadyPatient {
    /// The patient, its first run starting at `origin`.
    pub fn begin(mut self, origin: TimeOrigin) -> Patient {
        self.driver.anchor(origin.started, origin.origin_ns);
        Patient {
            driver: self.driver,
            outputs: Box::new(self.outputs),
        }
    }

    /// Its logger (stderr and `/rosout`).
    pub fn logger(&self) -> &Logger {
        self.driver.logger()
    }
}

/// Creates patient `spec`'s ROS node on `host` with its parameters, topics, publishers and
/// services, and serves them (each request a command on `commands`).
pub fn start_patient(
    host: &Host,
    spec: PatientSpec,
    commands: CommandSender,
) -> Result<ReadyPatient, NodeError> {
    let PatientSpec {
        config,
        sim,
        preset,
        sink,
        log_prefix,
        cohort_values,
    } = spec;
    config.validate()?;
    let running = RunningValues {
        params: sim.params().clone(),
        time_scale: config.time_scale,
        publish_rate_hz: config.publish_rate_hz,
        preset: preset.clone(),
        seed: sim.seed(),
        ecg: config.ecg_settings(),
    };
    let set_action = SetAction::new(running.clone());
    let options = node_options(&config, &running, &set_action, commands.clone());
    let node_name = config.node_name()?;
    let mut node = host.new_node(node_name.clone(), options)?;
    let publishing = Publishing::create(&mut node, &config, sink)?;
    let servers = Servers::create(&mut node, &config)?;
    let parameter_servers = match config.service_mapping {
        ServiceMappingName::Fastdds => None,
        ServiceMappingName::Cyclonedds => Some(
            ParameterServers::create(&mut node, config.service_mapping.mapping())
                .map_err(create_err("parameter services"))?,
        ),
    };
    if let Some(view) = host.live_view() {
        // The HRV node's updates for this patient, for the live view's HRV panel.
        super::live_bridge::forward_hrv(view, &mut node, |name| config.resolved_name(name))?;
    }
    host.spin(&mut node)?;
    servers.spawn(&commands);
    let logger = node_logger(&node, config.rosout);
    let logger = match &log_prefix {
        Some(prefix) => logger.prefixed(prefix),
        None => logger,
    };
    let node = Arc::new(node);
    if let Some(servers) = parameter_servers {
        servers.spawn(Arc::clone(&node));
    }
    logger.info(&startup_line(
        &config,
        &node_name,
        host.network(),
        &preset,
        &sim,
    ));
    log_remaps(&config, &logger);
    // Anchored again at `begin`; built now so the origin falls after the work.
    let provisional = TimeOrigin::now();
    let mut driver = Driver::new(
        sim,
        config,
        preset,
        provisional.started,
        provisional.origin_ns,
        logger,
    );
    driver.set_cohort_values(cohort_values);
    Ok(ReadyPatient {
        driver,
        outputs: publishing.outputs(node, set_action),
    })
}

fn log_remaps(config: &NodeConfig, logger: &Logger) {
    if !config.remap.is_empty() {
        let rules: Vec<String> = config
            .remap
            .keys()
            .map(|from| format!("{from} → {}", config.resolved_name(from)))
            .collect();
        logger.info(&format!("remapped: {}", rules.join(", ")));
    }
}

/// The network a node setup asks for: its `node:` section, and the environment when
/// `honour_environment`.
pub fn network_of(
    config: &NodeConfig,
    honour_environment: bool,
) -> Result<NetworkChoice, NodeError> {
    let env = |k: &str| honour_environment.then(|| std::env::var(k).ok()).flatten();
    Ok(network::choose_network(config, env)?)
}

/// The figures of one patient's run.
pub fn patient_report(driver: &Driver, wall_s: f64, cpu_s: Option<f64>) -> RunReport {
    let figures = driver.figures();
    RunReport::new(
        driver.stats(),
        wall_s,
        figures.simulated_s,
        figures.total_steps,
        figures.late_ticks,
        figures.dropped_publications,
        cpu_s,
    )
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
    let host = Host::start(
        network_of(&config, setup.honour_environment)?,
        config.live_view()?,
    )
    .await?;
    let sink = host.beside_live_view(sink);
    let pool = SimPool::new(1);
    let spin = Duration::from_micros(u64::from(config.spin_wait_us));
    let spec = PatientSpec {
        config,
        sim,
        preset: setup.preset,
        sink,
        log_prefix: None,
        cohort_values: String::new(),
    };
    let ready = start_patient(&host, spec, pool.sender(0))?;
    let logger = ready.logger().clone();
    pool.insert(0, ready.begin(TimeOrigin::now()));
    let part = pool.start(1, WaitPolicy { spin })?;
    let served = host.serve(vec![part], shutdown).await;
    let mut patients = served
        .reports
        .into_iter()
        .next()
        .flatten()
        .ok_or(NodeError::SimulationThread)?;
    let mut patient = patients.pop().ok_or(NodeError::SimulationThread)?;
    let report = patient_report(&patient.driver, served.wall_s, served.process_cpu_s);
    logger.info(&format!("shutting down: {}", report.summary()));
    if let Some(sink) = patient.outputs.sink() {
        sink.finish();
    }
    match served.ending {
        Ending::Deaf(died) => Err(NodeError::DdsThreadsDied(died)),
        Ending::Shutdown | Ending::PartEnded(_) => Ok(report),
    }
}
