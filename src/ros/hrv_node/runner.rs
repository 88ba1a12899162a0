//! The HRV node as a part of the [`Host`]: the `heartbeat` subscription (a tokio task that
//! only hands beats on), the driver thread (window, analysis, `hrv` publisher), the
//! `compute_hrv` service and the parameters. Everything that changes the driver is a
//! [`Command`] on one channel into its thread.
//!
//! The ward monitor ([`run_hrv_ward`]) is the same shell with one such node per patient, in
//! the patient's namespace, all on the one participant and the one driver thread (an update
//! costs milliseconds every few seconds per patient), plus the `/hrv_summary` of them all.

use std::future::Future;
use std::sync::{mpsc, Arc, Mutex};
use std::time::Instant;

use ros2_client::{Name, NodeOptions, ParameterValue, Publisher};
use tokio::sync::oneshot;

use crate::cohort::{self, PatientRange};
use crate::config::node::{NodeConfig, ServiceMappingName};
use crate::interfaces::{
    ComputeHrv, ComputeHrvResponse, Heartbeat, HrvMetrics as HrvMetricsMessage, HrvSummary,
    RosInterface, RosService, Time,
};
use crate::ports::{Logger, TopicQos};
use crate::ros::dds_threads::DdsThreadsDied;
use crate::ros::entities::wall_now_ns;
use crate::ros::host::{create_err, CreateError, Ending, Host, HostError, Part};
use crate::ros::network::{self, NetworkError};
use crate::ros::parameter_services::ParameterServers;
use crate::ros::qos;
use crate::ros::rosout::node_logger;
use crate::ros::stats::Quantiles;

use super::config::HrvNodeConfig;
use super::driver::{Analyser, BeatStore, DriverCounts, HrvDriver, StoreCounts};
use super::settings::{self, SettingChange, PARAMETERS};
use super::summary::WardSummary;

/// QoS of `hrv` ([`crate::ros::qos::HRV`]: the live view's bridge subscribes with it too).
pub const HRV_QOS: TopicQos = crate::ros::qos::HRV;

/// Everything the HRV node needs to start.
#[derive(Debug, Clone)]
pub struct HrvNodeSetup {
    /// Configuration after every override.
    pub config: HrvNodeConfig,
    /// Read `ROS_DOMAIN_ID` and the discovery-range variables (the command line does; tests
    /// pass `false` so that a stray variable cannot open them to the network).
    pub honour_environment: bool,
}

/// QoS of `/hrv_summary`: reliable, transient-local, depth 1, like a latched topic: a display
/// that joins late gets the current picture at once.
pub const SUMMARY_QOS: TopicQos = TopicQos {
    reliable: true,
    transient_local: true,
    depth: 1,
};

/// The patients a ward monitor follows: `/<prefix><i:03>` for every `i` of `patients`, the
/// namespaces `sh_cardio cohort` gives them.
#[derive(Debug, Clone)]
pub struct HrvWard {
    /// The namespace prefix.
    pub prefix: String,
    /// The patients, by index.
    pub patients: PatientRange,
    /// Wall time between two `/hrv_summary` messages, s.
    pub summary_period_s: f64,
}

/// What a ward monitor did, reported at shutdown.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HrvWardReport {
    /// Each patient's figures, by namespace.
    pub patients: Vec<(String, HrvRunReport)>,
    /// `/hrv_summary` messages published.
    pub summaries_published: u64,
}

/// Why the HRV node could not start or had to stop.
#[derive(Debug, thiserror::Error)]
pub enum HrvNodeError {
    /// The settings are invalid. Fix the config or the `-p`.
    #[error(transparent)]
    Settings(#[from] settings::SettingError),
    /// The environment or the DDS participant.
    #[error(transparent)]
    Network(#[from] NetworkError),
    /// The host could not start its participant.
    #[error(transparent)]
    Host(#[from] HostError),
    /// The participant's threads ended: the node was deaf and stopped. Restart it.
    #[error(transparent)]
    DdsThreadsDied(#[from] DdsThreadsDied),
    /// The driver thread ended without handing back its figures (it panicked; see stderr).
    #[error("the HRV driver thread stopped unexpectedly")]
    DriverThread,
    /// ros2-client refused to create an entity.
    #[error(transparent)]
    Create(#[from] CreateError),
    /// The process may not open the files its patients' DDS endpoints need. Nothing was
    /// started.
    #[error(transparent)]
    OpenFiles(#[from] crate::ros::open_files::OpenFilesError),
}

/// What the HRV node did, reported at shutdown.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct HrvRunReport {
    /// Heartbeat messages received.
    pub received: u64,
    /// Accepted by the window.
    pub accepted: u64,
    /// Updates computed (periodic and on request).
    pub updates: u64,
    /// Updates DDS refused to send.
    pub publish_failures: u64,
    /// Beats lost (gaps in `beat_index`).
    pub missing: u64,
    /// Beats refused by the window.
    pub refused: u64,
    /// Source restarts.
    pub restarts: u32,
    /// From a beat read off DDS to its update published (periodic updates only), µs.
    pub beat_to_publish: Quantiles,
    /// The analysis alone, of the same updates, µs.
    pub analysis: Quantiles,
}

impl HrvRunReport {
    /// One line for the log.
    pub fn summary(&self) -> String {
        format!(
            "{} heartbeats received ({} accepted, {} refused, {} missing, {} restarts), {} updates \
             ({} not sent); beat→hrv published p50 {} µs, p99 {} µs, max {} µs (analysis p50 {} µs, \
             p99 {} µs)",
            self.received,
            self.accepted,
            self.refused,
            self.missing,
            self.restarts,
            self.updates,
            self.publish_failures,
            self.beat_to_publish.p50_us,
            self.beat_to_publish.p99_us,
            self.beat_to_publish.max_us,
            self.analysis.p50_us,
            self.analysis.p99_us,
        )
    }
}

type Reply<T> = oneshot::Sender<T>;

/// A request to the driver thread. `slot` is the patient's position in the monitor's list (0
/// for the lone node).
enum Command {
    /// A heartbeat, with the instant it was read off DDS.
    Beat(usize, Box<Heartbeat>, Instant),
    /// `compute_hrv`.
    Compute(usize, Reply<ComputeHrvResponse>),
    /// A checked parameter change.
    Set(usize, SettingChange),
    /// Publish `/hrv_summary` (the ward monitor's timer).
    Summary,
    /// Finish.
    Stop,
}

/// One followed patient on the driver thread: its driver, its `hrv` publisher, its figures.
struct Monitor<S, A> {
    driver: HrvDriver<S, A>,
    publisher: Publisher<HrvMetricsMessage>,
    publish_failures: u64,
    beat_to_publish_us: Vec<u32>,
    analysis_us: Vec<u32>,
    /// stderr (prefixed with the namespace in a ward) and `/rosout`.
    logger: Logger,
}

impl<S: BeatStore, A: Analyser> Monitor<S, A> {
    fn publish(&mut self, message: HrvMetricsMessage) {
        if let Err(e) = self.publisher.publish(message) {
            self.publish_failures += 1;
            self.logger.warn(&format!("hrv not published: {e:?}"));
        }
    }

    /// Takes one beat; returns the update it made, if any.
    fn on_beat(&mut self, beat: &Heartbeat, received: Instant) -> Option<HrvMetricsMessage> {
        let started = Instant::now();
        let restarts = self.driver.store_counts().restarts;
        let update = self.driver.on_heartbeat(beat);
        if self.driver.store_counts().restarts > restarts {
            self.logger.info(&format!(
                "the source restarted (beat_index {} at {} s): window emptied, update grid \
                 restarted",
                beat.beat_index, beat.beat_time_s
            ));
        }
        let message = update?;
        let analysed = started.elapsed();
        self.publish(message.clone());
        self.beat_to_publish_us.push(micros(received.elapsed()));
        self.analysis_us.push(micros(analysed));
        Some(message)
    }

    fn compute(&mut self) -> (ComputeHrvResponse, Option<HrvMetricsMessage>) {
        match self.driver.compute() {
            Ok(message) => {
                self.publish(message.clone());
                let response = ComputeHrvResponse {
                    success: true,
                    message: format!(
                        "computed from {} beats and published on hrv",
                        message.beats_used
                    ),
                    metrics: message.clone(),
                };
                (response, Some(message))
            }
            Err(e) => (
                ComputeHrvResponse {
                    success: false,
                    message: e.to_string(),
                    metrics: HrvMetricsMessage::default(),
                },
                None,
            ),
        }
    }

    fn report(&self) -> HrvRunReport {
        let DriverCounts {
            received,
            accepted,
            updates,
        } = self.driver.counts();
        let StoreCounts {
            missing,
            refused,
            restarts,
        } = self.driver.store_counts();
        HrvRunReport {
            received,
            accepted,
            updates,
            publish_failures: self.publish_failures,
            missing,
            refused,
            restarts,
            beat_to_publish: Quantiles::of(&self.beat_to_publish_us),
            analysis: Quantiles::of(&self.analysis_us),
        }
    }
}

fn micros(d: std::time::Duration) -> u32 {
    u32::try_from(d.as_micros()).unwrap_or(u32::MAX)
}

/// The ward monitor's summary and where it goes.
struct SummaryOut {
    summary: WardSummary,
    publisher: Publisher<HrvSummary>,
    /// The last headline logged: a new one is logged only when it changes.
    headline: String,
    published: u64,
    logger: Logger,
}

/// The driver thread's state: every followed patient, and the summary in a ward.
struct Worker<S, A> {
    monitors: Vec<Monitor<S, A>>,
    summary: Option<SummaryOut>,
}

impl<S: BeatStore, A: Analyser> Worker<S, A> {
    fn note(&mut self, slot: usize, update: Option<&HrvMetricsMessage>) {
        let Some(out) = &mut self.summary else { return };
        let driver = &self.monitors[slot].driver;
        out.summary
            .on_counts(slot, driver.counts(), driver.store_counts());
        if let (Some(message), Some(facts)) = (update, driver.latest_window()) {
            out.summary.on_update(slot, message, facts);
        }
    }

    fn run(&mut self, commands: &mpsc::Receiver<Command>) {
        while let Ok(command) = commands.recv() {
            match command {
                Command::Beat(slot, beat, received) => {
                    let update = self.monitors[slot].on_beat(&beat, received);
                    self.note(slot, update.as_ref());
                }
                Command::Compute(slot, reply) => {
                    let (response, update) = self.monitors[slot].compute();
                    self.note(slot, update.as_ref());
                    let _ = reply.send(response);
                }
                Command::Set(slot, change) => {
                    let monitor = &mut self.monitors[slot];
                    monitor.logger.info(&format!("parameter change: {change}"));
                    monitor.driver.apply(&change);
                }
                Command::Summary => self.publish_summary(),
                Command::Stop => break,
            }
        }
    }

    fn publish_summary(&mut self) {
        let Some(out) = &mut self.summary else { return };
        let message = out.summary.message(Time::from_nanos(wall_now_ns()));
        match out.publisher.publish(message) {
            Ok(()) => out.published += 1,
            Err(e) => out
                .logger
                .warn(&format!("/hrv_summary not published: {e:?}")),
        }
        let headline = out.summary.headline();
        if headline != out.headline {
            out.logger.info(&format!("ward: {headline}"));
            out.headline = headline;
        }
    }

    fn report(&self) -> (Vec<HrvRunReport>, u64) {
        (
            self.monitors.iter().map(Monitor::report).collect(),
            self.summary.as_ref().map_or(0, |s| s.published),
        )
    }
}

/// The parameter options: declarations with descriptors, a validator and a set action that
/// sends the checked change to the driver thread, for patient `slot`.
fn parameter_options(
    config: &HrvNodeConfig,
    slot: usize,
    commands: mpsc::Sender<Command>,
) -> NodeOptions {
    let mut options = NodeOptions::new()
        .enable_rosout(config.node.rosout)
        .start_parameter_services(config.node.service_mapping == ServiceMappingName::Fastdds);
    for (name, value) in config.settings.declarations() {
        options = options.declare_parameter(name, value);
    }
    for parameter in &PARAMETERS {
        options = options.parameter_descriptor(parameter.descriptor());
    }
    options = options.parameter_validator(Box::new(|name: &str, value: &ParameterValue| {
        settings::check(name, value)
            .map(|_| ())
            .map_err(|e| e.to_string())
    }));
    let commands = Mutex::new(commands);
    options.parameter_set_action(Box::new(move |name: &str, value: &ParameterValue| {
        let change = settings::check(name, value).map_err(|e| e.to_string())?;
        commands
            .lock()
            .expect("command channel lock")
            .send(Command::Set(slot, change))
            .map_err(|_| "the HRV driver has stopped".to_string())
    }))
}

/// Reads heartbeats off DDS as fast as they come and hands them to the driver thread.
fn spawn_heartbeat_reader(
    subscription: ros2_client::Subscription<Heartbeat>,
    slot: usize,
    commands: mpsc::Sender<Command>,
) {
    tokio::spawn(async move {
        loop {
            match subscription.async_take().await {
                Ok((beat, _info)) => {
                    let received = Instant::now();
                    if commands
                        .send(Command::Beat(slot, Box::new(beat), received))
                        .is_err()
                    {
                        break;
                    }
                }
                Err(e) => log::warn!("heartbeat not read: {e:?}"),
            }
        }
    });
}

/// Serves `compute_hrv`: each request becomes a command, its answer the response.
fn spawn_compute_service(
    server: ros2_client::Server<
        <ComputeHrv as RosService>::Request,
        <ComputeHrv as RosService>::Response,
    >,
    slot: usize,
    commands: mpsc::Sender<Command>,
) {
    tokio::spawn(async move {
        loop {
            match server.async_receive_request().await {
                Ok((id, _request)) => {
                    let (tx, rx) = oneshot::channel();
                    if commands.send(Command::Compute(slot, tx)).is_err() {
                        break;
                    }
                    let Ok(response) = rx.await else { break };
                    if let Err(e) = server.async_send_response(id, response).await {
                        log::warn!("compute_hrv response not sent: {e:?}");
                    }
                }
                Err(e) => log::warn!("compute_hrv request not read: {e:?}"),
            }
        }
    });
}

/// The HRV node's entities, created on a host and not yet served.
struct HrvEntities {
    node: ros2_client::Node,
    subscription: ros2_client::Subscription<Heartbeat>,
    publisher: Publisher<HrvMetricsMessage>,
    server: ros2_client::Server<
        <ComputeHrv as RosService>::Request,
        <ComputeHrv as RosService>::Response,
    >,
    parameter_servers: Option<ParameterServers>,
}

/// Creates the node, its topics, the `heartbeat` subscription, the `hrv` publisher, the
/// `compute_hrv` service and (Cyclone mapping) the parameter services on `host`.
fn create_entities(
    host: &Host,
    config: &HrvNodeConfig,
    slot: usize,
    commands: mpsc::Sender<Command>,
) -> Result<HrvEntities, HrvNodeError> {
    let options = parameter_options(config, slot, commands);
    let node_name = ros2_client::NodeName::new(&config.node.namespace, &config.node.name)
        .map_err(create_err("the node name"))?;
    let mut node = host.new_node(node_name, options)?;
    let heartbeat_qos = TopicQos {
        reliable: true,
        transient_local: false,
        depth: config.node.heartbeat_depth,
    };
    let topic = |node: &ros2_client::Node, name: &str, type_name, qos: TopicQos| {
        node.create_topic(
            &Name::parse(name).map_err(create_err(name))?,
            type_name,
            &qos.profile(ros2_client::qos::WhenFull::DEFAULT),
        )
        .map_err(create_err(name))
    };
    let heartbeat_name = config.node.resolved_name("heartbeat");
    let heartbeat_type = Heartbeat::TYPE.message_type_name();
    let heartbeat_topic = topic(&node, &heartbeat_name, heartbeat_type, heartbeat_qos)?;
    let hrv_name = config.node.resolved_name("hrv");
    let hrv_topic = topic(
        &node,
        &hrv_name,
        HrvMetricsMessage::TYPE.message_type_name(),
        HRV_QOS,
    )?;
    let subscription = node
        .create_subscription::<Heartbeat>(
            &heartbeat_topic,
            Some(heartbeat_qos.profile(ros2_client::qos::WhenFull::DEFAULT)),
        )
        .map_err(create_err("heartbeat subscription"))?;
    let publisher = node
        .create_publisher::<HrvMetricsMessage>(
            &hrv_topic,
            Some(HRV_QOS.profile(qos::HEARTBEAT_WHEN_FULL)),
        )
        .map_err(create_err("hrv publisher"))?;
    let mapping = config.node.service_mapping.mapping();
    let compute_name = config.node.resolved_name("compute_hrv");
    let server = node
        .create_server::<<ComputeHrv as RosService>::Request, <ComputeHrv as RosService>::Response>(
            mapping,
            &Name::parse(&compute_name).map_err(create_err("compute_hrv"))?,
            &ComputeHrv::service_type_name(),
            qos::service(),
            qos::service(),
        )
        .map_err(create_err("service compute_hrv"))?;
    let parameter_servers = match config.node.service_mapping {
        ServiceMappingName::Fastdds => None,
        ServiceMappingName::Cyclonedds => Some(
            ParameterServers::create(&mut node, mapping)
                .map_err(create_err("parameter services"))?,
        ),
    };
    Ok(HrvEntities {
        node,
        subscription,
        publisher,
        server,
        parameter_servers,
    })
}

/// The start-up line.
fn startup_line(config: &HrvNodeConfig, node: &ros2_client::Node, host: &Host) -> String {
    let s = &config.settings;
    format!(
        "{} on domain {} ({}): {} → {}, window {} s, update every {} s of source time, method {}, \
         artefact correction {}",
        node.fully_qualified_name(),
        host.network().domain_id,
        host.network().reason,
        config.node.resolved_name("heartbeat"),
        config.node.resolved_name("hrv"),
        s.window_s,
        s.update_period_s,
        s.method,
        s.artefact_correction
    )
}

/// The ward monitor's own node (`/sh_cardio_hrv_ward_<first>_<last>`, one per process, so a
/// ward followed by several monitor processes has distinct names) and its `/hrv_summary`
/// publisher.
fn summary_publisher(
    host: &Host,
    ward: &HrvWard,
) -> Result<(ros2_client::Node, Publisher<HrvSummary>), HrvNodeError> {
    let range = &ward.patients.0;
    let name = ros2_client::NodeName::new(
        "/",
        &format!("sh_cardio_hrv_ward_{:03}_{:03}", range.start, range.end - 1),
    )
    .map_err(create_err("the ward monitor's node name"))?;
    let mut node = host.new_node(name, NodeOptions::new().enable_rosout(true))?;
    let profile = SUMMARY_QOS.profile(ros2_client::qos::WhenFull::DEFAULT);
    let topic = node
        .create_topic(
            &Name::new("/", "hrv_summary").map_err(create_err("/hrv_summary"))?,
            HrvSummary::TYPE.message_type_name(),
            &profile,
        )
        .map_err(create_err("/hrv_summary"))?;
    let publisher = node
        .create_publisher::<HrvSummary>(&topic, Some(profile))
        .map_err(create_err("/hrv_summary publisher"))?;
    host.spin(&mut node)?;
    Ok((node, publisher))
}

/// Sends [`Command::Summary`] every `period_s` of wall time until the driver stops.
fn spawn_summary_timer(period_s: f64, commands: mpsc::Sender<Command>) {
    tokio::spawn(async move {
        let mut ticks = tokio::time::interval(std::time::Duration::from_secs_f64(period_s));
        ticks.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            ticks.tick().await;
            if commands.send(Command::Summary).is_err() {
                break;
            }
        }
    });
}

/// Runs the HRV node with `store` and `analyser` until `shutdown` resolves; returns what it
/// did. Must be called inside a multi-threaded tokio runtime.
pub async fn run_hrv_node<S, A>(
    setup: HrvNodeSetup,
    store: S,
    analyser: A,
    shutdown: impl Future<Output = ()>,
) -> Result<HrvRunReport, HrvNodeError>
where
    S: BeatStore + Clone + Send + 'static,
    A: Analyser + Clone + Send + 'static,
{
    let namespaces = vec![setup.config.node.namespace.clone()];
    let (reports, _) = serve(setup, None, namespaces, store, analyser, shutdown).await?;
    reports.into_iter().next().ok_or(HrvNodeError::DriverThread)
}

/// Runs the ward monitor: one HRV node per patient of `ward`, in its namespace, all on one
/// participant and one driver thread, and the `/hrv_summary` of them all, until `shutdown`
/// resolves. Must be called inside a multi-threaded tokio runtime.
pub async fn run_hrv_ward<S, A>(
    setup: HrvNodeSetup,
    ward: HrvWard,
    store: S,
    analyser: A,
    shutdown: impl Future<Output = ()>,
) -> Result<HrvWardReport, HrvNodeError>
where
    S: BeatStore + Clone + Send + 'static,
    A: Analyser + Clone + Send + 'static,
{
    let namespaces: Vec<String> = ward
        .patients
        .0
        .clone()
        .map(|i| cohort::namespace(&ward.prefix, i))
        .collect();
    crate::ros::open_files::reserve(
        namespaces.len(),
        crate::ros::open_files::PER_MONITOR_PATIENT,
    )?;
    let (reports, summaries) = serve(
        setup,
        Some(ward),
        namespaces.clone(),
        store,
        analyser,
        shutdown,
    )
    .await?;
    Ok(HrvWardReport {
        patients: namespaces.into_iter().zip(reports).collect(),
        summaries_published: summaries,
    })
}

/// The one shell of the lone node and the ward monitor: a host, a node per namespace, one
/// driver thread for all of them.
async fn serve<S, A>(
    setup: HrvNodeSetup,
    ward: Option<HrvWard>,
    namespaces: Vec<String>,
    store: S,
    analyser: A,
    shutdown: impl Future<Output = ()>,
) -> Result<(Vec<HrvRunReport>, u64), HrvNodeError>
where
    S: BeatStore + Clone + Send + 'static,
    A: Analyser + Clone + Send + 'static,
{
    let config = setup.config;
    config.settings.validate()?;
    let honour = setup.honour_environment;
    let transport = NodeConfig {
        network: config.node.network,
        domain_id: config.node.domain_id,
        ..NodeConfig::default()
    };
    let choice = network::choose_network(&transport, |k| {
        honour.then(|| std::env::var(k).ok()).flatten()
    })?;
    let host = Host::start(choice, None).await?;
    let (command_tx, command_rx) = mpsc::channel::<Command>();
    let mut monitors = Vec::with_capacity(namespaces.len());
    let mut nodes = Vec::with_capacity(namespaces.len());
    for (slot, namespace) in namespaces.iter().enumerate() {
        let mut patient = config.clone();
        patient.node.namespace = namespace.clone();
        let mut entities = create_entities(&host, &patient, slot, command_tx.clone())?;
        host.spin(&mut entities.node)?;
        let mut logger = node_logger(&entities.node, patient.node.rosout);
        if ward.is_some() {
            logger = logger.prefixed(namespace);
            log::debug!("{}", startup_line(&patient, &entities.node, &host));
        } else {
            logger.info(&startup_line(&patient, &entities.node, &host));
        }
        let node = Arc::new(entities.node);
        if let Some(servers) = entities.parameter_servers {
            servers.spawn(Arc::clone(&node));
        }
        spawn_heartbeat_reader(entities.subscription, slot, command_tx.clone());
        spawn_compute_service(entities.server, slot, command_tx.clone());
        let driver = HrvDriver::new(config.settings.clone(), store.clone(), analyser.clone());
        monitors.push(Monitor {
            driver,
            publisher: entities.publisher,
            publish_failures: 0,
            beat_to_publish_us: Vec::new(),
            analysis_us: Vec::new(),
            logger,
        });
        nodes.push(node);
    }
    let mut ward_node = None;
    let summary = match &ward {
        Some(w) => {
            let (node, publisher) = summary_publisher(&host, w)?;
            let logger = node_logger(&node, true);
            logger.info(&format!(
                "ward monitor on domain {} ({}; discovery range {:?}): {} patients {}..{} \
                 (/{}NNN/heartbeat → hrv), /hrv_summary every {} s; window {} s, update every {} \
                 s of source time, method {}",
                host.network().domain_id,
                host.network().reason,
                host.network().range,
                namespaces.len(),
                namespaces.first().map_or("", String::as_str),
                namespaces.last().map_or("", String::as_str),
                w.prefix,
                w.summary_period_s,
                config.settings.window_s,
                config.settings.update_period_s,
                config.settings.method,
            ));
            spawn_summary_timer(w.summary_period_s, command_tx.clone());
            ward_node = Some(node);
            Some(SummaryOut {
                summary: WardSummary::new(namespaces.iter().cloned()),
                publisher,
                headline: String::new(),
                published: 0,
                logger,
            })
        }
        None => None,
    };
    let mut worker = Worker { monitors, summary };
    let part = Part::thread(
        "sh_cardio-hrv",
        move || {
            let _ = command_tx.send(Command::Stop);
        },
        move || {
            worker.run(&command_rx);
            worker.report()
        },
    )?;
    let served = host.serve(vec![part], shutdown).await;
    let (reports, summaries) = served
        .reports
        .into_iter()
        .next()
        .flatten()
        .ok_or(HrvNodeError::DriverThread)?;
    for ((namespace, report), node) in namespaces.iter().zip(&reports).zip(&nodes) {
        let logger = node_logger(node, config.node.rosout);
        let logger = if ward.is_some() {
            logger.prefixed(namespace)
        } else {
            logger
        };
        logger.info(&format!("shutting down: {}", report.summary()));
    }
    drop(nodes);
    drop(ward_node);
    match served.ending {
        Ending::Deaf(died) => Err(HrvNodeError::DdsThreadsDied(died)),
        Ending::Shutdown | Ending::PartEnded(_) => Ok((reports, summaries)),
    }
}
