//! The running node: ROS entities, service tasks, and the real-time simulation task that owns
//! the model. Everything that changes the model goes through one channel into that task, so
//! commands are applied between integration steps and never race with stepping.

use std::future::Future;
use std::sync::Arc;
use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use futures::FutureExt;
use ros2_client::ros2::LogLevel;
use ros2_client::{Name, NodeOptions, ParameterValue, Publisher, Server};
use std::sync::mpsc;
use tokio::sync::oneshot;

use crate::interfaces::{
    BloodPressure, NeuralActivity, Reset, SetDelays, SetNoise, StartRecording, StopRecording,
};
use crate::interfaces::{
    Clock, CommandResponse, Heartbeat, ResetRequest, RosInterface, RosService, SetDelaysRequest,
    SetNoiseRequest, SimulationStatus, StartRecordingRequest, StartRecordingResponse,
    StopRecordingRequest, StopRecordingResponse, Time,
};
use crate::model::{ModelError, ParamError, Params, Simulation};

use super::commands;
use super::convert;
use super::dds_threads;
use super::network::{self, NetworkChoice};
use super::node_config::{NodeConfig, NodeConfigError, ServiceMappingName};
use super::pacer::Pacer;
use super::parameter_services::ParameterServers;
use super::parameters::{self, ParameterChange, RunningValues, SetAction};
use super::qos;
use super::realtime::{self, next_on_grid, WaitPolicy, Wake};
use super::sink::{MessageSink, Outgoing, PublishedMessage, TopicInfo};
use super::stats::{cpu_seconds, RunReport, TickStats};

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
    /// ros2-client refused to create an entity (node, topic, publisher, service).
    #[error("cannot create {what}: {reason}")]
    Create {
        /// Which entity.
        what: String,
        /// ros2-client's error.
        reason: String,
    },
}

fn create_err<E: std::fmt::Debug>(what: &str) -> impl FnOnce(E) -> NodeError + '_ {
    move |e| NodeError::Create {
        what: what.to_string(),
        reason: format!("{e:?}"),
    }
}

type Reply<T> = oneshot::Sender<T>;

/// A request to the simulation task.
enum Command {
    SetDelays(SetDelaysRequest, Reply<CommandResponse>),
    SetNoise(SetNoiseRequest, Reply<CommandResponse>),
    Reset(ResetRequest, Reply<CommandResponse>),
    StartRecording(StartRecordingRequest, Reply<StartRecordingResponse>),
    StopRecording(Reply<StopRecordingResponse>),
    Parameter(ParameterChange),
    /// Finish: the node is shutting down.
    Stop,
}

/// Logs to stderr (through `log`) and to `/rosout`.
#[derive(Clone)]
struct Logger {
    rosout: Option<Arc<ros2_client::NodeLoggingHandle>>,
}

impl Logger {
    fn log(&self, level: LogLevel, text: &str) {
        match level {
            LogLevel::Fatal | LogLevel::Error => log::error!("{text}"),
            LogLevel::Warn => log::warn!("{text}"),
            LogLevel::Info => log::info!("{text}"),
            LogLevel::Debug => log::debug!("{text}"),
        }
        if let Some(handle) = &self.rosout {
            ros2_client::rosout!(**handle, level, "{}", text);
        }
    }
    fn info(&self, text: &str) {
        self.log(LogLevel::Info, text);
    }
    fn warn(&self, text: &str) {
        self.log(LogLevel::Warn, text);
    }
    fn error(&self, text: &str) {
        self.log(LogLevel::Error, text);
    }
}

fn wall_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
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

/// Topic indices in the list given to the sink.
const BLOOD_PRESSURE: usize = 0;
const NEURAL_ACTIVITY: usize = 1;
const HEARTBEAT: usize = 2;
const STATUS: usize = 3;
const CLOCK: usize = 4;

struct Publishers {
    blood_pressure: Publisher<BloodPressure>,
    neural_activity: Publisher<NeuralActivity>,
    heartbeat: Publisher<Heartbeat>,
    status: Publisher<SimulationStatus>,
    clock: Publisher<Clock>,
}

/// The simulation task's state.
struct Driver {
    sim: Simulation,
    node_config: NodeConfig,
    preset: String,
    pacer: Pacer,
    /// Where the current run's t = 0 lies on ROS time, in steps since the node started: the
    /// steps of the runs before it, or more if a restart skipped a stretch (so ROS time keeps
    /// going forward and stays on the pacer's mapping).
    steps_before_reset: u64,
    /// ROS time of simulated t = 0 of the first run, ns.
    origin_ns: i64,
    started: Instant,
    publishers: Publishers,
    sink: Option<Box<dyn MessageSink>>,
    logger: Logger,
    /// The running values the parameter validator and set action compare with.
    parameters: SetAction,
    node: Arc<ros2_client::Node>,
    failure_logged: bool,
    stats: TickStats,
    status_prev: (Instant, f64),
    late_ticks: u64,
    dropped_publications: u64,
}

impl Driver {
    fn total_steps(&self) -> u64 {
        self.steps_before_reset + self.sim.steps()
    }

    /// ROS time of simulated instant `t_s` of the current run, ns.
    fn stamp_ns(&self, t_s: f64) -> i64 {
        let before_ns = self.steps_before_reset as i64 * self.pacer.step_ns() as i64;
        self.origin_ns + before_ns + (t_s * 1e9).round() as i64
    }

    fn emit(&mut self, topic_index: usize, stamp_ns: i64, payload: Outgoing) {
        if let Some(sink) = self.sink.as_mut() {
            sink.on_message(PublishedMessage {
                topic_index,
                log_time_ns: wall_now_ns().max(0) as u64,
                publish_time_ns: stamp_ns.max(0) as u64,
                payload,
            });
        }
    }

    fn publish_beat(&mut self, beat: &crate::model::Beat) {
        let stamp = self.stamp_ns(beat.t_s);
        let message = convert::heartbeat(beat, stamp);
        let copy = self.sink.is_some().then(|| message.clone());
        if self.wanted(&self.publishers.heartbeat) {
            if let Err(e) = self.publishers.heartbeat.publish(message) {
                self.dropped_publications += 1;
                log::warn!("heartbeat {} not published: {e:?}", beat.index);
            }
        }
        if let Some(copy) = copy {
            self.emit(HEARTBEAT, stamp, Outgoing::Heartbeat(copy));
        }
    }

    fn publish_samples(&mut self) {
        let sample = self.sim.sample();
        let stamp = self.stamp_ns(sample.t_s);
        let bp = convert::blood_pressure(&sample, stamp);
        let na = convert::neural_activity(&sample, stamp);
        let copies = self.sink.is_some().then(|| (bp.clone(), na.clone()));
        if self.wanted(&self.publishers.blood_pressure)
            && self.publishers.blood_pressure.publish(bp).is_err()
        {
            self.dropped_publications += 1;
        }
        if self.wanted(&self.publishers.neural_activity)
            && self.publishers.neural_activity.publish(na).is_err()
        {
            self.dropped_publications += 1;
        }
        if let Some((bp, na)) = copies {
            self.emit(BLOOD_PRESSURE, stamp, Outgoing::BloodPressure(bp));
            self.emit(NEURAL_ACTIVITY, stamp, Outgoing::NeuralActivity(na));
        }
        if self.node_config.publishes_clock(self.pacer.time_scale()) {
            let clock = Clock {
                clock: Time::from_nanos(stamp),
            };
            let copy = self.sink.is_some().then(|| clock.clone());
            if self.wanted(&self.publishers.clock) {
                let _ = self.publishers.clock.publish(clock);
            }
            if let Some(copy) = copy {
                self.emit(CLOCK, stamp, Outgoing::Clock(copy));
            }
        }
    }

    /// Whether to hand a sample of a volatile topic to DDS. These topics keep no history for
    /// late joiners, so a sample written while no subscriber is matched reaches nobody; not
    /// writing it saves RustDDS's per-sample work (about 0.3-0.7 % of a core per 100 Hz topic
    /// here). The recorder gets every message regardless (`emit`). `status` is transient-local
    /// and always written.
    fn wanted<M: serde::Serialize>(&self, publisher: &Publisher<M>) -> bool {
        !self.node_config.skip_unsubscribed || publisher.get_subscription_count(&self.node) > 0
    }

    /// One timer tick: advance the model to the wall-clock target, publishing each beat as it
    /// happens, then publish one sample of every sensor topic.
    fn on_tick(&mut self, scheduled: Instant, period: Duration) {
        let now = Instant::now();
        self.late_ticks += realtime::missed_ticks(now.saturating_duration_since(scheduled), period);
        if self.pacer.time_scale() <= 0.0 {
            return;
        }
        if self.sim.failure().is_some() {
            // The model stopped (logged once): publish no stale samples, keep `status` going.
            // The restart (`reset`, `preset`) skips the stretch it could not step.
            return;
        } else {
            let target = self.pacer.target_steps(now);
            let mut done = 0u32;
            while self.total_steps() < target {
                match self.sim.step() {
                    Ok(Some(beat)) => self.publish_beat(&beat),
                    Ok(None) => {}
                    Err(e) => {
                        self.on_model_error(&e);
                        break;
                    }
                }
                done += 1;
                // Never hold the task for more than a period: publish what we have, catch
                // up at the next tick (which is then counted late).
                if done.is_multiple_of(1024) && now.elapsed() > period {
                    break;
                }
            }
        }
        self.publish_samples();
        let published = Instant::now();
        // The stamp just published against the pacer's mapping at this instant: at
        // `time_scale` 1, how far behind the wall clock a subscriber finds it.
        self.stats.record(
            published,
            published.saturating_duration_since(scheduled),
            self.pacer.lag_s(published, self.total_steps()),
        );
    }

    /// The simulation thread's loop: wait for the next tick or status deadline, or for a
    /// command (applied at once, between two steps), until `Stop` or every sender is gone.
    ///
    /// Ticks lie on the grid `start + k × period`. A tick that runs a period or more late is
    /// counted (`late_ticks`) and catches the model up by itself; the grid points it overran are
    /// skipped rather than run in a burst. The status grid is offset by
    /// half a tick so a status publication never delays a tick.
    fn run(&mut self, commands: &mpsc::Receiver<Command>, policy: WaitPolicy) {
        let mut period = Duration::from_secs_f64(1.0 / self.node_config.publish_rate_hz);
        let status_period = Duration::from_secs_f64(1.0 / self.node_config.status_rate_hz);
        let mut tick_grid = Instant::now();
        let status_grid = tick_grid + period / 2;
        let mut next_tick = tick_grid + period;
        let mut next_status = status_grid + status_period;
        loop {
            match policy.wait(commands, next_tick.min(next_status)) {
                Wake::Message(Command::Stop) | Wake::Disconnected => break,
                Wake::Message(command) => {
                    if let Some(rate) = self.apply(command) {
                        period = Duration::from_secs_f64(1.0 / rate);
                        tick_grid = Instant::now();
                        next_tick = tick_grid + period;
                        self.stats.set_period(1.0 / rate);
                    }
                    continue;
                }
                Wake::Deadline => {}
            }
            let now = Instant::now();
            if now >= next_tick {
                self.on_tick(next_tick, period);
                next_tick = next_on_grid(tick_grid, period, Instant::now());
            }
            if now >= next_status {
                self.publish_status();
                next_status = next_on_grid(status_grid, status_period, Instant::now());
            }
        }
    }

    fn on_model_error(&mut self, error: &ModelError) {
        if !self.failure_logged {
            self.failure_logged = true;
            self.logger.error(&format!(
                "the model left its physiological range and stopped: {error}; call the `reset` \
                 service or change parameters to restart"
            ));
        }
    }

    fn publish_status(&mut self) {
        let now = Instant::now();
        let sim_total_s = self.total_steps() as f64 * self.pacer.step_ns() as f64 * 1e-9;
        let (prev_wall, prev_sim) = self.status_prev;
        let dt = now.saturating_duration_since(prev_wall).as_secs_f64();
        let rtf = if dt > 0.0 {
            (sim_total_s - prev_sim) / dt
        } else {
            0.0
        };
        self.status_prev = (now, sim_total_s);
        let recording = self.sink.as_ref().map(|s| s.status()).unwrap_or_default();
        let p = self.sim.params();
        let stamp = self.stamp_ns(self.sim.time_s());
        let status = SimulationStatus {
            header: crate::interfaces::messages::header_at(stamp),
            sim_time_s: self.sim.time_s(),
            wall_time_s: now.saturating_duration_since(self.started).as_secs_f64(),
            time_scale: self.pacer.time_scale(),
            real_time_factor: rtf,
            steps: self.sim.steps(),
            late_ticks: self.late_ticks,
            beats: self.sim.beats(),
            publish_rate_hz: self.node_config.publish_rate_hz,
            theta_cna_s: p.theta_cna_s,
            theta_vna_s: p.theta_vna_s,
            xi_cna_s: p.xi_cna_s,
            xi_vna_s: p.xi_vna_s,
            noise_mode: p.noise_mode.to_string(),
            respiration: p.respiration,
            preset: self.preset.clone(),
            seed: self.sim.seed(),
            recording: recording.recording,
            recording_path: recording.path,
            recorded_messages: recording.recorded_messages,
            recording_dropped_messages: recording.dropped_messages,
            recording_error: recording.error,
            stamp_lag_s: self.stats.last_lag_s(),
        };
        let copy = self.sink.is_some().then(|| status.clone());
        if self.publishers.status.publish(status).is_err() {
            self.dropped_publications += 1;
        }
        if let Some(copy) = copy {
            self.emit(STATUS, stamp, Outgoing::Status(copy));
        }
    }

    /// The values in force, as the parameters read them.
    fn running_values(&self) -> RunningValues {
        RunningValues {
            params: self.sim.params().clone(),
            time_scale: self.pacer.time_scale(),
            publish_rate_hz: self.node_config.publish_rate_hz,
            preset: self.preset.clone(),
            seed: self.sim.seed(),
        }
    }

    /// Hands the running values to the validator and set action, and mirrors them into the
    /// parameter store where it differs (a service changed them, a change was refused by the
    /// model). The set action finds each mirrored value holding already, so nothing is sent
    /// back.
    fn sync_parameters(&mut self) {
        let running = self.running_values();
        let declarations = running.declarations();
        self.parameters.sync(running);
        for (name, value) in declarations {
            if self.node.get_parameter(name).as_ref() != Some(&value) {
                if let Err(e) = self.node.set_parameter(name, value) {
                    log::warn!("parameter {name} not mirrored: {e}");
                }
            }
        }
    }

    fn restart_run(&mut self, sim: Simulation) {
        let steps_of_old_run = self.sim.steps();
        self.sim = sim;
        self.start_new_run_now(steps_of_old_run);
    }

    /// Book-keeping after the model was put back to t = 0 (`reset`, `preset`), having made
    /// `steps_of_old_run` steps: the new run's t = 0 is placed at the pacer's current point,
    /// so ROS time goes on from where the mapping is now and the stamps stay on it (see
    /// [`Pacer::steps_at_restart`]).
    fn start_new_run_now(&mut self, steps_of_old_run: u64) {
        self.steps_before_reset = self
            .pacer
            .steps_at_restart(Instant::now(), self.steps_before_reset + steps_of_old_run);
        self.failure_logged = false;
    }

    /// Applies one command between steps. Returns a new publish rate if it changed.
    fn apply(&mut self, command: Command) -> Option<f64> {
        let mut new_rate = None;
        match command {
            Command::SetDelays(request, reply) => {
                let response = commands::set_delays(&mut self.sim, &request);
                self.report("set_delays", &response);
                let _ = reply.send(response);
            }
            Command::SetNoise(request, reply) => {
                let response = commands::set_noise(&mut self.sim, &request);
                self.report("set_noise", &response);
                let _ = reply.send(response);
            }
            Command::Reset(request, reply) => {
                let steps_of_old_run = self.sim.steps();
                let response = commands::reset(&mut self.sim, &request);
                self.start_new_run_now(steps_of_old_run);
                self.report("reset", &response);
                let _ = reply.send(response);
            }
            Command::StartRecording(request, reply) => {
                let path = (!request.path.is_empty()).then_some(request.path.as_str());
                let response = match self.sink.as_mut() {
                    Some(sink) => match sink.start(path) {
                        Ok(path) => StartRecordingResponse {
                            success: true,
                            message: format!("recording to {path}"),
                            path,
                        },
                        Err(e) => StartRecordingResponse {
                            success: false,
                            message: e,
                            path: String::new(),
                        },
                    },
                    None => StartRecordingResponse {
                        success: false,
                        message: "this node was started without a recorder".into(),
                        path: String::new(),
                    },
                };
                self.logger
                    .info(&format!("start_recording: {}", response.message));
                let _ = reply.send(response);
            }
            Command::StopRecording(reply) => {
                let response = match self.sink.as_mut().map(|s| s.stop()) {
                    Some(Ok((path, message_count))) => StopRecordingResponse {
                        success: true,
                        message: format!("finished {path} with {message_count} messages"),
                        path,
                        message_count,
                    },
                    Some(Err(e)) => StopRecordingResponse {
                        success: false,
                        message: e,
                        ..Default::default()
                    },
                    None => StopRecordingResponse {
                        success: false,
                        message: "this node was started without a recorder".into(),
                        ..Default::default()
                    },
                };
                self.logger
                    .info(&format!("stop_recording: {}", response.message));
                let _ = reply.send(response);
            }
            Command::Parameter(change) => {
                new_rate = self.apply_parameter(change);
            }
            // `run` ends the loop on `Stop` before it gets here.
            Command::Stop => return None,
        }
        self.sync_parameters();
        new_rate
    }

    fn apply_parameter(&mut self, change: ParameterChange) -> Option<f64> {
        let result: Result<String, String> = match change.clone() {
            ParameterChange::Delays(c, v) => self
                .sim
                .set_delays(c, v)
                .map(|()| format!("theta_cna_s = {c} s, theta_vna_s = {v} s"))
                .map_err(|e| e.to_string()),
            ParameterChange::Noise(c, v, mode) => self
                .sim
                .set_noise(c, v, mode, None)
                .map(|()| format!("xi_cna_s = {c} s, xi_vna_s = {v} s, noise_mode = {mode}"))
                .map_err(|e| e.to_string()),
            ParameterChange::Respiration(on) => {
                self.sim.set_respiration(on);
                Ok(format!("respiration = {on}"))
            }
            ParameterChange::TimeScale(scale) => {
                self.pacer.set_time_scale(scale, Instant::now());
                self.node_config.time_scale = scale;
                Ok(format!("time_scale = {scale}"))
            }
            ParameterChange::PublishRate(rate) => {
                self.node_config.publish_rate_hz = rate;
                Ok(format!("publish_rate_hz = {rate}"))
            }
            ParameterChange::Preset(preset) => {
                let params = parameters::preset_params(preset, self.sim.params());
                match Simulation::new(params, self.sim.seed()) {
                    Ok(sim) => {
                        self.restart_run(sim);
                        self.preset = preset.to_string();
                        Ok(format!("preset = {preset}: model restarted at t = 0"))
                    }
                    Err(e) => Err(e.to_string()),
                }
            }
            ParameterChange::Seed(seed) => {
                let p = self.sim.params();
                let (xi_cna_s, xi_vna_s, mode) = (p.xi_cna_s, p.xi_vna_s, p.noise_mode);
                self.sim
                    .set_noise(xi_cna_s, xi_vna_s, mode, Some(seed))
                    .map(|()| format!("seed = {seed}: the delay noise reseeded"))
                    .map_err(|e| e.to_string())
            }
        };
        match result {
            Ok(text) => self.logger.info(&format!("parameter set: {text}")),
            Err(e) => self
                .logger
                .warn(&format!("parameter change {change:?} not applied: {e}")),
        }
        match change {
            ParameterChange::PublishRate(rate) => Some(rate),
            _ => None,
        }
    }

    fn report(&self, service: &str, response: &CommandResponse) {
        if response.success {
            self.logger
                .info(&format!("{service}: {}", response.message));
        } else {
            self.logger
                .warn(&format!("{service}: {}", response.message));
        }
    }
}

// Names: ros2-client turns a relative name under the root namespace into `rt//name`, so
// every topic and service is created by its resolved absolute name (`<node namespace>/<name>`
// after `node.remap`): the same resolution ROS 2 gives a relative name, spelled out.

/// Serves one service: each request becomes a command to the simulation task, whose answer
/// is the response.
fn spawn_service<S, F>(
    server: Server<S::Request, S::Response>,
    commands: mpsc::Sender<Command>,
    make: F,
) where
    S: RosService,
    F: Fn(S::Request, Reply<S::Response>) -> Command + Send + 'static,
{
    tokio::spawn(async move {
        loop {
            match server.async_receive_request().await {
                Ok((id, request)) => {
                    let (tx, rx) = oneshot::channel();
                    if commands.send(make(request, tx)).is_err() {
                        break;
                    }
                    let Ok(response) = rx.await else { break };
                    if let Err(e) = server.async_send_response(id, response).await {
                        log::warn!("{} response not sent: {e:?}", S::NAME);
                    }
                }
                Err(e) => log::warn!("{} request not read: {e:?}", S::NAME),
            }
        }
    });
}

/// Runs the node until `shutdown` resolves, then finishes the sink and reports what happened.
/// Must be called inside a tokio runtime (multi-threaded recommended).
pub async fn run_node(
    setup: NodeSetup,
    mut sink: Option<Box<dyn MessageSink>>,
    shutdown: impl Future<Output = ()>,
) -> Result<RunReport, NodeError> {
    let node_config = setup.node.clone();
    node_config.validate()?;
    let sim = Simulation::new(setup.params.clone(), setup.seed)?;
    let honour = setup.honour_environment;
    let choice: NetworkChoice = network::choose_network(&node_config, |k| {
        honour.then(|| std::env::var(k).ok()).flatten()
    })?;
    let (context, dds_threads) = network::build_watched_context(&choice)?;

    let running = RunningValues {
        params: sim.params().clone(),
        time_scale: node_config.time_scale,
        publish_rate_hz: node_config.publish_rate_hz,
        preset: setup.preset.clone(),
        seed: sim.seed(),
    };
    let declarations = running.declarations();
    let set_action = SetAction::new(running);
    let (command_tx, command_rx) = mpsc::channel::<Command>();

    let mut options = NodeOptions::new()
        .enable_rosout(node_config.rosout)
        // ros2-client's own parameter services speak the Enhanced format only; for Cyclone
        // peers the node serves them itself (see `parameter_services`).
        .start_parameter_services(node_config.service_mapping == ServiceMappingName::Fastdds);
    for (name, value) in declarations {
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
    let action_tx = command_tx.clone();
    options =
        options.parameter_set_action(Box::new(
            move |name: &str, value: &ParameterValue| match action
                .change(name, value)
                .map_err(|e| e.to_string())?
            {
                Some(change) => action_tx
                    .send(Command::Parameter(change))
                    .map_err(|_| "the simulation task has stopped".to_string()),
                None => Ok(()),
            },
        ));

    let node_name = node_config.node_name()?;
    let mut node = context
        .new_node(node_name.clone(), options)
        .map_err(create_err("the ROS 2 node"))?;

    let topic = |node: &ros2_client::Node,
                 name: &str,
                 type_name: crate::interfaces::TypeName,
                 qos: qos::TopicQos|
     -> Result<(rustdds::Topic, TopicInfo), NodeError> {
        let resolved = node_config.resolved_name(name);
        let ros_name = Name::parse(&resolved).map_err(create_err(name))?;
        let profile = qos.profile(ros2_client::qos::WhenFull::DEFAULT);
        let topic = node
            .create_topic(&ros_name, type_name.message_type_name(), &profile)
            .map_err(create_err(name))?;
        Ok((
            topic,
            TopicInfo {
                topic: resolved,
                type_name,
                qos,
            },
        ))
    };
    let sensor_qos = qos::sensor(&node_config);
    let heartbeat_qos = qos::heartbeat(&node_config);
    let (bp_topic, bp_info) = topic(&node, "blood_pressure", BloodPressure::TYPE, sensor_qos)?;
    let (na_topic, na_info) = topic(&node, "neural_activity", NeuralActivity::TYPE, sensor_qos)?;
    let (hb_topic, hb_info) = topic(&node, "heartbeat", Heartbeat::TYPE, heartbeat_qos)?;
    let (st_topic, st_info) = topic(&node, "status", SimulationStatus::TYPE, qos::STATUS)?;
    let (clock_topic, clock_info) = topic(&node, "/clock", Clock::TYPE, qos::CLOCK)?;
    let publishers = Publishers {
        blood_pressure: node
            .create_publisher(&bp_topic, Some(sensor_qos.profile(qos::SENSOR_WHEN_FULL)))
            .map_err(create_err("blood_pressure publisher"))?,
        neural_activity: node
            .create_publisher(&na_topic, Some(sensor_qos.profile(qos::SENSOR_WHEN_FULL)))
            .map_err(create_err("neural_activity publisher"))?,
        heartbeat: node
            .create_publisher(
                &hb_topic,
                Some(heartbeat_qos.profile(qos::HEARTBEAT_WHEN_FULL)),
            )
            .map_err(create_err("heartbeat publisher"))?,
        status: node
            .create_publisher(&st_topic, Some(qos::STATUS.profile(qos::SENSOR_WHEN_FULL)))
            .map_err(create_err("status publisher"))?,
        clock: node
            .create_publisher(&clock_topic, None)
            .map_err(create_err("/clock publisher"))?,
    };
    let topics = vec![bp_info, na_info, hb_info, st_info, clock_info];
    if let Some(sink) = sink.as_mut() {
        sink.advertise(&topics);
    }

    let mapping = node_config.service_mapping.mapping();
    macro_rules! server {
        ($service:ty, $name:literal) => {
            node.create_server::<<$service as RosService>::Request, <$service as RosService>::Response>(
                mapping,
                &Name::parse(&node_config.resolved_name($name)).map_err(create_err($name))?,
                &<$service>::service_type_name(),
                qos::service(),
                qos::service(),
            )
            .map_err(create_err(concat!("service ", $name)))?
        };
    }
    let set_delays_server = server!(SetDelays, "set_delays");
    let set_noise_server = server!(SetNoise, "set_noise");
    let reset_server = server!(Reset, "reset");
    let start_recording_server = server!(StartRecording, "start_recording");
    let stop_recording_server = server!(StopRecording, "stop_recording");
    let parameter_servers = match node_config.service_mapping {
        ServiceMappingName::Fastdds => None,
        ServiceMappingName::Cyclonedds => Some(
            ParameterServers::create(&mut node, mapping)
                .map_err(create_err("parameter services"))?,
        ),
    };

    let spinner = node.spinner().map_err(create_err("the node spinner"))?;
    tokio::spawn(async move {
        if let Err(e) = spinner.spin().await {
            log::error!("ROS 2 spinner stopped: {e:?}");
        }
    });

    spawn_service::<SetDelays, _>(set_delays_server, command_tx.clone(), Command::SetDelays);
    spawn_service::<SetNoise, _>(set_noise_server, command_tx.clone(), Command::SetNoise);
    spawn_service::<Reset, _>(reset_server, command_tx.clone(), Command::Reset);
    spawn_service::<StartRecording, _>(
        start_recording_server,
        command_tx.clone(),
        Command::StartRecording,
    );
    spawn_service::<StopRecording, _>(
        stop_recording_server,
        command_tx.clone(),
        |_: StopRecordingRequest, reply| Command::StopRecording(reply),
    );
    let stop_tx = command_tx.clone();
    drop(command_tx);

    let node = Arc::new(node);
    if let Some(servers) = parameter_servers {
        servers.spawn(Arc::clone(&node));
    }
    let logger = Logger {
        rosout: node_config.rosout.then(|| Arc::new(node.logging_handle())),
    };
    let p = sim.params();
    logger.info(&format!(
        "{} on domain {} ({}; discovery range {:?}), services {:?} mapping, {} Hz sensors, \
         time_scale {}; preset {}, theta_cna_s {} s, theta_vna_s {} s, xi_cna_s {} s, \
         xi_vna_s {} s, noise {}, respiration {}, seed {}",
        node_name.fully_qualified_name(),
        choice.domain_id,
        choice.reason,
        choice.range,
        node_config.service_mapping,
        node_config.publish_rate_hz,
        node_config.time_scale,
        setup.preset,
        p.theta_cna_s,
        p.theta_vna_s,
        p.xi_cna_s,
        p.xi_vna_s,
        p.noise_mode,
        p.respiration,
        sim.seed()
    ));

    if !node_config.remap.is_empty() {
        let rules: Vec<String> = node_config
            .remap
            .keys()
            .map(|from| format!("{from} → {}", node_config.resolved_name(from)))
            .collect();
        logger.info(&format!("remapped: {}", rules.join(", ")));
    }
    let (started, origin_ns) = read_clocks_together();
    let cpu_start = cpu_seconds();
    let mut driver = Driver {
        pacer: Pacer::new(sim.params().step_s, node_config.time_scale, started, 0),
        sim,
        node_config: node_config.clone(),
        preset: setup.preset.clone(),
        steps_before_reset: 0,
        origin_ns,
        started,
        publishers,
        sink,
        logger: logger.clone(),
        parameters: set_action,
        node: Arc::clone(&node),
        failure_logged: false,
        stats: TickStats::new(1.0 / node_config.publish_rate_hz),
        status_prev: (started, 0.0),
        late_ticks: 0,
        dropped_publications: 0,
    };

    let policy = WaitPolicy {
        spin: Duration::from_micros(u64::from(node_config.spin_wait_us)),
    };
    let (done_tx, mut done_rx) = oneshot::channel::<Driver>();
    std::thread::Builder::new()
        .name("sh_cardio-sim".into())
        .spawn(move || {
            if let Err(e) = realtime::tighten_timer_slack() {
                log::debug!("timer slack left at the default: {e}");
            }
            driver.run(&command_rx, policy);
            let _ = done_tx.send(driver);
        })
        .map_err(create_err("the simulation thread"))?;
    let shutdown = shutdown.fuse();
    futures::pin_mut!(shutdown);
    let watch = dds_threads::watch(dds_threads, dds_threads::WATCH_PERIOD).fuse();
    futures::pin_mut!(watch);
    let mut deaf = None;
    let mut driver = tokio::select! {
        _ = &mut shutdown => {
            let _ = stop_tx.send(Command::Stop);
            done_rx.await
        }
        died = &mut watch => {
            logger.error(&died.to_string());
            deaf = Some(died);
            let _ = stop_tx.send(Command::Stop);
            done_rx.await
        }
        ended = &mut done_rx => ended,
    }
    .map_err(|_| NodeError::SimulationThread)?;

    let ended = Instant::now();
    let report = RunReport::new(
        &driver.stats,
        ended.saturating_duration_since(started).as_secs_f64(),
        driver.total_steps() as f64 * driver.pacer.step_ns() as f64 * 1e-9,
        driver.total_steps(),
        driver.late_ticks,
        driver.dropped_publications,
        cpu_start.zip(cpu_seconds()).map(|(a, b)| b - a),
    );
    driver
        .logger
        .info(&format!("shutting down: {}", report.summary()));
    if let Some(sink) = driver.sink.as_mut() {
        sink.finish();
    }
    match deaf {
        Some(died) => Err(NodeError::DdsThreadsDied(died)),
        None => Ok(report),
    }
}
