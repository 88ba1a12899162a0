//! The ward: a planned cohort ([`crate::cohort`]) run as patients on one host, one DDS
//! participant, stepped by a small pool of simulation threads. Each patient is a ROS node in
//! its own namespace with every topic, service and parameter of the lone node; all share one
//! time origin (so their stamps share one mapping), one `/clock` (the first patient's node
//! publishes it when `time_scale` ≠ 1) and one recorder (a [`FanIn`] into one MCAP file).

use std::future::Future;
use std::time::Duration;

use crate::cohort::CohortPlan;
use crate::config::node::ClockMode;
use crate::model::Simulation;
use crate::ports::{FanIn, MessageSink};

use super::host::{Ending, Host};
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
    /// Read the `ROS_*` variables (the command line does; tests do not).
    pub honour_environment: bool,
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
        honour_environment,
    } = setup;
    let first = plan.patients.first().ok_or(NodeError::SimulationThread)?;
    let network = network_of(&first.config.node, honour_environment)?;
    let spin = Duration::from_micros(u64::from(first.config.node.spin_wait_us));
    let host = Host::start(network)?;
    let count = plan.patients.len();
    let fan_in = sink.map(|sink| FanIn::new(sink, count));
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
