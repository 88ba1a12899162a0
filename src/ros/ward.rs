//! The ward: a planned cohort ([`crate::cohort`]) run as patients on one host, one DDS
//! participant, stepped by a small pool of simulation threads. Each patient is a ROS node in
//! its own namespace with every topic, service and parameter of the lone node; all share one
//! time origin (so their stamps share one mapping), one `/clock` (the first patient's node
//! publishes it when `time_scale` ≠ 1), one recorder (a [`FanIn`] into one MCAP file) and one
//! live view beside it (every patient's topics as channels under its namespace).

use std::future::Future;
use std::time::Duration;

use ros2_client::{Name, Node, NodeName, NodeOptions, Publisher};

use crate::cohort::CohortPlan;
use crate::config::node::ClockMode;
use crate::interfaces::{messages::header_at, Cohort, RosInterface};
use crate::model::Simulation;
use crate::ports::{FanIn, MessageSink, TopicQos};

use super::entities::wall_now_ns;
use super::graph::{self, GraphNode};
use super::host::{create_err, CreateError, Ending, Host};
use super::open_files;
use super::realtime::WaitPolicy;
use super::sim_node::{
    network_of, patient_report, start_patient, NodeError, PatientSpec, TimeOrigin,
};
use super::sim_pool::SimPool;
use super::stats::RunReport;

/// How to run a ward.
pub struct WardSetup {
    /// The patients.
    pub plan: CohortPlan,
    /// Simulation threads (at least one).
    pub threads: usize,
    /// The recorder all patients share, if any.
    pub sink: Option<Box<dyn MessageSink>>,
    /// The cohort file's path for `/cohort` (empty when none).
    pub cohort_file: String,
    /// Read the `ROS_*` variables (the command line does; tests do not).
    pub honour_environment: bool,
    /// How long to listen to the ROS graph before starting, s: a process already serving one
    /// of these patients' nodes makes the ward refuse to start. 0: no check.
    pub graph_wait_s: f64,
}

/// What a ward run did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct WardReport {
    /// Each patient's figures (its CPU is not measured apart: see `process_cpu_s`), by index.
    pub patients: Vec<(u32, RunReport)>,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// CPU time of the whole process (every patient, DDS, the runtime), s.
    pub process_cpu_s: Option<f64>,
    /// Late ticks of all patients.
    pub late_ticks: u64,
    /// Publications DDS refused, all patients.
    pub dropped_publications: u64,
}

impl WardReport {
    /// One line for the log.
    pub fn summary(&self) -> String {
        let cpu = match self.process_cpu_s {
            Some(s) if self.wall_s > 0.0 => {
                format!("{s:.2} s = {:.2} % of one core", 100.0 * s / self.wall_s)
            }
            _ => "unknown".into(),
        };
        let beats_s: f64 = self.patients.iter().map(|(_, r)| r.sim_s).sum();
        format!(
            "{} patients, wall {:.1} s, simulated {:.1} s in all, late ticks {}, dropped \
             publications {}, process CPU {cpu}",
            self.patients.len(),
            self.wall_s,
            beats_s,
            self.late_ticks,
            self.dropped_publications,
        )
    }
}

/// QoS of `/cohort`: reliable, transient-local, depth 1, like a latched topic: a subscriber that
/// joins late gets the plan at once.
pub const COHORT_QOS: TopicQos = TopicQos {
    reliable: true,
    transient_local: true,
    depth: 1,
};

/// What the cohort file gave patient `p`, as a YAML flow mapping (`{k_vna: 2.13, ...}`, `{}`
/// for nothing): its entry on `/cohort` and its `status`.
pub fn values_text(p: &crate::cohort::PatientPlan) -> String {
    let entries: Vec<String> = p
        .values
        .iter()
        .map(|v| {
            let text = serde_yaml::to_string(&v.value).unwrap_or_default();
            format!("{}: {}", v.name, text.trim())
        })
        .collect();
    format!("{{{}}}", entries.join(", "))
}

/// The `/cohort` message of `plan`.
pub fn cohort_message(plan: &CohortPlan, cohort_file: &str) -> Cohort {
    let values = values_text;
    Cohort {
        header: header_at(wall_now_ns()),
        cohort_seed: plan.seed,
        namespace_prefix: plan.prefix.clone(),
        cohort_file: cohort_file.to_string(),
        patient_index: plan.patients.iter().map(|p| p.index).collect(),
        patient_namespace: plan.patients.iter().map(|p| p.namespace.clone()).collect(),
        patient_seed: plan.patients.iter().map(|p| p.config.seed).collect(),
        patient_values: plan.patients.iter().map(values).collect(),
    }
}

/// The ward's own node (`/sh_cardio_ward_<first>_<last>`, one per process, so a cohort split
/// over processes has distinct names) and its `/cohort` publisher.
fn publish_plan(host: &Host, message: Cohort) -> Result<(Node, Publisher<Cohort>), CreateError> {
    let (first, last) = (
        message.patient_index.first().copied().unwrap_or(0),
        message.patient_index.last().copied().unwrap_or(0),
    );
    let name = NodeName::new("/", &format!("sh_cardio_ward_{first:03}_{last:03}"))
        .map_err(create_err("the ward's node name"))?;
    let mut node = host.new_node(name, NodeOptions::new().enable_rosout(true))?;
    let profile = COHORT_QOS.profile(ros2_client::qos::WhenFull::DEFAULT);
    let topic = node
        .create_topic(
            &Name::new("/", "cohort").map_err(create_err("/cohort"))?,
            Cohort::TYPE.message_type_name(),
            &profile,
        )
        .map_err(create_err("/cohort"))?;
    let publisher = node
        .create_publisher::<Cohort>(&topic, Some(profile))
        .map_err(create_err("/cohort publisher"))?;
    host.spin(&mut node)?;
    if let Err(e) = publisher.publish(message) {
        log::warn!("/cohort not published: {e:?}");
    }
    Ok((node, publisher))
}

/// Listens to the graph for `listen` and refuses when another participant announces a node
/// with one of `plan`'s patients' names.
async fn refuse_patients_in_graph(
    host: &Host,
    plan: &CohortPlan,
    listen: Duration,
) -> Result<(), NodeError> {
    let ours: Vec<GraphNode> = plan
        .patients
        .iter()
        .map(|p| GraphNode {
            namespace: p.namespace.clone(),
            name: p.config.node.name.clone(),
        })
        .collect();
    let seen = graph::nodes_of_others(host, listen).await?;
    let taken = graph::taken(&seen, &ours);
    if taken.is_empty() {
        log::info!(
            "the ROS graph holds {} other nodes after {:.1} s, none of this ward's",
            seen.len(),
            listen.as_secs_f64()
        );
        return Ok(());
    }
    Err(NodeError::AlreadyInGraph {
        domain: host.network().domain_id,
        nodes: taken.iter().map(|n| n.fully_qualified()).collect(),
    })
}

/// Runs the ward until `shutdown` resolves. Nothing is started unless every patient's ROS
/// side could be created. Must be called inside a multi-threaded tokio runtime.
pub async fn run_ward(
    setup: WardSetup,
    shutdown: impl Future<Output = ()>,
) -> Result<WardReport, NodeError> {
    let WardSetup {
        plan,
        threads,
        sink,
        cohort_file,
        honour_environment,
        graph_wait_s,
    } = setup;
    let first = plan.patients.first().ok_or(NodeError::SimulationThread)?;
    let network = network_of(&first.config.node, honour_environment)?;
    let spin = Duration::from_micros(u64::from(first.config.node.spin_wait_us));
    open_files::reserve(plan.patients.len(), open_files::PER_WARD_PATIENT)?;
    // One live view per process: the first patient's settings serve every patient.
    let host = Host::start(network, first.config.node.live_view()?).await?;
    if graph_wait_s > 0.0 {
        refuse_patients_in_graph(&host, &plan, Duration::from_secs_f64(graph_wait_s)).await?;
    }
    let _ward_node = publish_plan(&host, cohort_message(&plan, &cohort_file))?;
    let count = plan.patients.len();
    let fan_in = host
        .beside_live_view(sink)
        .map(|sink| FanIn::new(sink, count));
    let pool = SimPool::new(count);
    let mut ready = Vec::with_capacity(count);
    let mut indices = Vec::with_capacity(count);
    for (slot, patient) in plan.patients.into_iter().enumerate() {
        let mut node = patient.config.node.clone();
        if slot > 0 {
            node.clock = ClockMode::Never;
        }
        let sim = Simulation::new(patient.config.model.clone(), patient.config.seed)?;
        let spec = PatientSpec {
            config: node,
            sim,
            preset: patient.config.preset.to_string(),
            sink: fan_in
                .as_ref()
                .map(|f| Box::new(f.handle(slot)) as Box<dyn MessageSink>),
            log_prefix: Some(patient.namespace.clone()),
            cohort_values: values_text(&patient),
        };
        ready.push(start_patient(&host, spec, pool.sender(slot))?);
        indices.push(patient.index);
    }
    let origin = TimeOrigin::now();
    for (slot, patient) in ready.into_iter().enumerate() {
        pool.insert(slot, patient.begin(origin));
    }
    let part = pool.start(threads, WaitPolicy { spin })?;
    let served = host.serve(vec![part], shutdown).await;
    let mut patients = served
        .reports
        .into_iter()
        .next()
        .flatten()
        .ok_or(NodeError::SimulationThread)?;
    let mut reports = Vec::with_capacity(patients.len());
    for (index, patient) in indices.iter().zip(patients.iter_mut()) {
        reports.push((*index, patient_report(&patient.driver, served.wall_s, None)));
        if let Some(sink) = patient.outputs.sink() {
            sink.finish();
        }
    }
    let report = WardReport {
        late_ticks: reports.iter().map(|(_, r)| r.late_ticks).sum(),
        dropped_publications: reports.iter().map(|(_, r)| r.dropped_publications).sum(),
        patients: reports,
        wall_s: served.wall_s,
        process_cpu_s: served.process_cpu_s,
    };
    log::info!("ward shutting down: {}", report.summary());
    match served.ending {
        Ending::Deaf(died) => Err(NodeError::DdsThreadsDied(died)),
        Ending::Shutdown | Ending::PartEnded(_) => Ok(report),
    }
}
