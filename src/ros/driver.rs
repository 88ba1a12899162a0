//! The simulation's driver: it owns one [`Simulation`], decides when to step it and what to
//! publish (pacing, catch-up, late ticks, status), and applies commands between two steps. It
//! knows no DDS: messages go to an [`Outputs`] ([`super::entities::RosOutputs`] in the node, a
//! list in the tests), and every instant is passed in, so its timing is tested with synthetic
//! instants and no sleeps.
//!
//! Several simulated patients in one process are several drivers (one per namespace, each with
//! its own `Simulation` and `Outputs`) stepped by the pool of [`super::sim_pool`]: it waits for
//! the earliest [`Driver::next_deadline`] of all, calls [`Driver::on_wake`] on the driver whose
//! deadline passed, and [`Driver::apply`] with a command for the driver it names. Nothing in a
//! driver is global.

use std::time::{Duration, Instant};

use tokio::sync::oneshot;

use crate::ecg::Respiration;
use crate::interfaces::{
    Clock, CommandResponse, ResetRequest, SetDelaysRequest, SetNoiseRequest, SimulationStatus,
    StartRecordingRequest, StartRecordingResponse, StopRecordingResponse, Time,
};
use crate::model::{Beat, ModelError, Simulation};

use crate::config::node::NodeConfig;
use crate::ports::{Logger, MessageSink, Outgoing, Outputs, RunningValues, TopicId};

use super::commands;
use super::convert;
use super::ecg_stream::{EcgBlock, EcgStream};
use super::pacer::Pacer;
use super::parameters::{self, ParameterChange};
use super::realtime::{self, next_on_grid};
use super::stats::TickStats;

type Reply<T> = oneshot::Sender<T>;

/// A request to the driver, answered through its reply channel.
pub enum Command {
    /// The `set_delays` service.
    SetDelays(SetDelaysRequest, Reply<CommandResponse>),
    /// The `set_noise` service.
    SetNoise(SetNoiseRequest, Reply<CommandResponse>),
    /// The `reset` service.
    Reset(ResetRequest, Reply<CommandResponse>),
    /// The `start_recording` service.
    StartRecording(StartRecordingRequest, Reply<StartRecordingResponse>),
    /// The `stop_recording` service.
    StopRecording(Reply<StopRecordingResponse>),
    /// A parameter change the validator accepted.
    Parameter(ParameterChange),
}

/// A command's reply, held until the parameters mirror what the command did ([`Driver::apply`]).
enum Answer {
    Command(Reply<CommandResponse>, CommandResponse),
    StartRecording(Reply<StartRecordingResponse>, StartRecordingResponse),
    StopRecording(Reply<StopRecordingResponse>, StopRecordingResponse),
    None,
}

impl Answer {
    /// Sends the reply; a client that gave up waiting is not an error.
    fn send(self) {
        match self {
            Answer::Command(reply, response) => {
                let _ = reply.send(response);
            }
            Answer::StartRecording(reply, response) => {
                let _ = reply.send(response);
            }
            Answer::StopRecording(reply, response) => {
                let _ = reply.send(response);
            }
            Answer::None => {}
        }
    }
}

/// The tick and status grids: ticks lie on `tick_grid + k × period`, status publications on
/// a grid offset by half a tick so a status publication never delays a tick.
#[derive(Debug, Clone, Copy)]
struct Schedule {
    period: Duration,
    tick_grid: Instant,
    next_tick: Instant,
    status_period: Duration,
    status_grid: Instant,
    next_status: Instant,
}

impl Schedule {
    /// The grids of a run that starts at `started`: its first tick one period later.
    fn from(started: Instant, period: Duration, status_period: Duration) -> Schedule {
        let status_grid = started + period / 2;
        Schedule {
            period,
            tick_grid: started,
            next_tick: started + period,
            status_period,
            status_grid,
            next_status: status_grid + status_period,
        }
    }
}

/// The driver's state.
pub struct Driver {
    sim: Simulation,
    node_config: NodeConfig,
    preset: String,
    /// What a cohort file gave this patient (a YAML flow mapping), for `status`; empty alone.
    cohort_values: String,
    pacer: Pacer,
    schedule: Schedule,
    /// Where the current run's t = 0 lies on ROS time, in steps since the node started: the
    /// steps of the runs before it, or more if a restart skipped a stretch (so ROS time keeps
    /// going forward and stays on the pacer's mapping).
    steps_before_reset: u64,
    /// ROS time of simulated t = 0 of the first run, ns.
    origin_ns: i64,
    started: Instant,
    logger: Logger,
    failure_logged: bool,
    stats: TickStats,
    /// (wall instant, total simulated s) at the previous status, for the real-time factor.
    status_prev: (Instant, f64),
    late_ticks: u64,
    dropped_publications: u64,
    /// Reads the monotonic clock where the driver must know the time after work it did (the
    /// tick's budget, the grid point after a tick that overran); `Instant::now` in the node.
    clock: Box<dyn Fn() -> Instant + Send>,
    /// The live ECG (`None` only if its settings were refused, which a validated
    /// configuration rules out).
    ecg: Option<EcgStream>,
}

/// What a run did, for the report.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriverFigures {
    /// Integration steps of all runs.
    pub total_steps: u64,
    /// Simulated time of all runs, s.
    pub simulated_s: f64,
    /// Ticks that ran a period or more late, counted per period overrun.
    pub late_ticks: u64,
    /// Publications DDS refused.
    pub dropped_publications: u64,
}

impl Driver {
    /// Shows `values` (what a cohort file gave this patient) on every `status`.
    pub fn set_cohort_values(&mut self, values: String) {
        self.cohort_values = values;
    }

    /// A driver of `sim` whose first run starts at `started` (ROS time `origin_ns`), with its
    /// first tick one period later.
    pub fn new(
        sim: Simulation,
        node_config: NodeConfig,
        preset: String,
        started: Instant,
        origin_ns: i64,
        logger: Logger,
    ) -> Driver {
        let period = Duration::from_secs_f64(1.0 / node_config.publish_rate_hz);
        let status_period = Duration::from_secs_f64(1.0 / node_config.status_rate_hz);
        let ecg = match EcgStream::new(
            node_config.ecg_settings(),
            sim.seed(),
            Respiration::of(sim.params()),
        ) {
            Ok(stream) => Some(stream),
            Err(e) => {
                logger.error(&format!("no ecg topic: {e}"));
                None
            }
        };
        Driver {
            pacer: Pacer::new(sim.params().step_s, node_config.time_scale, started, 0),
            schedule: Schedule::from(started, period, status_period),
            stats: TickStats::new(1.0 / node_config.publish_rate_hz),
            sim,
            node_config,
            preset,
            steps_before_reset: 0,
            origin_ns,
            started,
            logger,
            failure_logged: false,
            status_prev: (started, 0.0),
            cohort_values: String::new(),
            late_ticks: 0,
            dropped_publications: 0,
            clock: Box::new(Instant::now),
            ecg,
        }
    }

    /// Moves the first run's start to `started` (ROS time `origin_ns`), its first tick one
    /// period later, as if the driver had been made then. Building a driver takes a while (its
    /// ECG synthesiser, the model's state); a process that hosts many builds them all first and
    /// then anchors each at one origin taken after the last, so that none starts out late by
    /// the time the others took. Only meaningful before the first tick.
    pub fn anchor(&mut self, started: Instant, origin_ns: i64) {
        self.pacer = Pacer::new(
            self.sim.params().step_s,
            self.pacer.time_scale(),
            started,
            0,
        );
        self.schedule = Schedule::from(started, self.schedule.period, self.schedule.status_period);
        self.started = started;
        self.origin_ns = origin_ns;
        self.status_prev = (started, 0.0);
    }

    /// Reads the time from `clock` instead of `Instant::now` (tests: a synthetic clock).
    pub fn with_clock(mut self, clock: impl Fn() -> Instant + Send + 'static) -> Driver {
        self.clock = Box::new(clock);
        self
    }

    /// Steps of all runs so far.
    pub fn total_steps(&self) -> u64 {
        self.steps_before_reset + self.sim.steps()
    }

    /// The figures of the run so far.
    pub fn figures(&self) -> DriverFigures {
        DriverFigures {
            total_steps: self.total_steps(),
            simulated_s: self.total_steps() as f64 * self.pacer.step_ns() as f64 * 1e-9,
            late_ticks: self.late_ticks,
            dropped_publications: self.dropped_publications,
        }
    }

    /// The jitter and lateness figures.
    pub fn stats(&self) -> &TickStats {
        &self.stats
    }

    /// The logger (for the last words at shutdown).
    pub fn logger(&self) -> &Logger {
        &self.logger
    }

    /// The values in force, as the parameters read them.
    pub fn running_values(&self) -> RunningValues {
        RunningValues {
            params: self.sim.params().clone(),
            time_scale: self.pacer.time_scale(),
            publish_rate_hz: self.node_config.publish_rate_hz,
            preset: self.preset.clone(),
            seed: self.sim.seed(),
            ecg: match &self.ecg {
                Some(stream) => stream.settings(),
                None => self.node_config.ecg_settings(),
            },
        }
    }

    /// When the driver next has something to do (a tick or a status publication).
    pub fn next_deadline(&self) -> Instant {
        self.schedule.next_tick.min(self.schedule.next_status)
    }

    /// ROS time of simulated instant `t_s` of the current run, ns.
    fn stamp_ns(&self, t_s: f64) -> i64 {
        let before_ns = self.steps_before_reset as i64 * self.pacer.step_ns() as i64;
        self.origin_ns + before_ns + (t_s * 1e9).round() as i64
    }

    fn publish(&mut self, out: &mut dyn Outputs, topic: TopicId, stamp_ns: i64, m: Outgoing) {
        if !out.publish(topic, stamp_ns, m) {
            self.dropped_publications += 1;
        }
    }

    fn publish_beat(&mut self, out: &mut dyn Outputs, beat: &Beat) {
        let stamp = self.stamp_ns(beat.t_s);
        let message = Outgoing::Heartbeat(convert::heartbeat(beat, stamp));
        self.publish(out, TopicId::Heartbeat, stamp, message);
    }

    /// A beat for the ECG stream as well as for `heartbeat`.
    fn on_beat(&mut self, out: &mut dyn Outputs, beat: &Beat) {
        self.publish_beat(out, beat);
        if let Some(Err(e)) = self.ecg.as_mut().map(|ecg| ecg.on_beat(beat)) {
            self.logger.warn(&format!("ecg: {e}"));
        }
    }

    /// The ECG samples the model's progress made final, as one `ecg` message.
    fn publish_ecg(&mut self, out: &mut dyn Outputs) {
        let now_s = self.sim.time_s();
        if let Some(block) = self.ecg.as_mut().and_then(|ecg| ecg.take_block(now_s)) {
            self.publish_ecg_block(out, block);
        }
    }

    fn publish_ecg_block(&mut self, out: &mut dyn Outputs, block: EcgBlock) {
        let stamp = self.stamp_ns(block.first_t_s);
        let latency_s = self.ecg.as_ref().map_or(0.0, EcgStream::latency_s);
        let message = Outgoing::Ecg(convert::ecg(block, stamp, latency_s));
        self.publish(out, TopicId::Ecg, stamp, message);
    }

    fn publish_samples(&mut self, out: &mut dyn Outputs) {
        let sample = self.sim.sample();
        let stamp = self.stamp_ns(sample.t_s);
        let bp = Outgoing::BloodPressure(convert::blood_pressure(&sample, stamp));
        let na = Outgoing::NeuralActivity(convert::neural_activity(&sample, stamp));
        self.publish(out, TopicId::BloodPressure, stamp, bp);
        self.publish(out, TopicId::NeuralActivity, stamp, na);
        if self.node_config.publishes_clock(self.pacer.time_scale()) {
            let clock = Outgoing::Clock(Clock {
                clock: Time::from_nanos(stamp),
            });
            self.publish(out, TopicId::Clock, stamp, clock);
        }
    }

    /// Whatever is due at `now`: the tick (if its grid point passed) and the status
    /// publication (if its grid point passed). A tick that runs a period or more late is
    /// counted (`late_ticks`) and catches the model up by itself; the grid points it overran
    /// are skipped rather than run in a burst.
    pub fn on_wake(&mut self, now: Instant, out: &mut dyn Outputs) {
        if now >= self.schedule.next_tick {
            let scheduled = self.schedule.next_tick;
            self.on_tick(scheduled, now, out);
            self.schedule.next_tick = next_on_grid(
                self.schedule.tick_grid,
                self.schedule.period,
                (self.clock)(),
            );
        }
        if now >= self.schedule.next_status {
            self.publish_status((self.clock)(), out);
            self.schedule.next_status = next_on_grid(
                self.schedule.status_grid,
                self.schedule.status_period,
                (self.clock)(),
            );
        }
    }

    /// One tick scheduled at `scheduled`, running at `now`: advance the model to the wall-clock
    /// target, publishing each beat as it happens, then publish one sample of every sensor
    /// topic.
    fn on_tick(&mut self, scheduled: Instant, now: Instant, out: &mut dyn Outputs) {
        let period = self.schedule.period;
        self.late_ticks += realtime::missed_ticks(now.saturating_duration_since(scheduled), period);
        if self.pacer.time_scale() <= 0.0 {
            return;
        }
        if self.sim.failure().is_some() {
            // The model stopped (logged once): publish no stale samples, keep `status` going.
            // The restart (`reset`, `preset`) skips the stretch it could not step.
            return;
        }
        let target = self.pacer.target_steps(now);
        let mut done = 0u32;
        while self.total_steps() < target {
            match self.sim.step() {
                Ok(Some(beat)) => self.on_beat(out, &beat),
                Ok(None) => {}
                Err(e) => {
                    self.on_model_error(&e);
                    break;
                }
            }
            done += 1;
            // Never hold the thread for more than a period: publish what we have, catch up at
            // the next tick (which is then counted late).
            if done.is_multiple_of(1024) && (self.clock)().saturating_duration_since(now) > period {
                break;
            }
        }
        self.publish_samples(out);
        self.publish_ecg(out);
        let published = (self.clock)();
        // The stamp just published against the pacer's mapping at this instant: at
        // `time_scale` 1, how far behind the wall clock a subscriber finds it.
        self.stats.record(
            published,
            published.saturating_duration_since(scheduled),
            self.pacer.lag_s(published, self.total_steps()),
        );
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

    fn publish_status(&mut self, now: Instant, out: &mut dyn Outputs) {
        let sim_total_s = self.figures().simulated_s;
        let (prev_wall, prev_sim) = self.status_prev;
        let dt = now.saturating_duration_since(prev_wall).as_secs_f64();
        let rtf = if dt > 0.0 {
            (sim_total_s - prev_sim) / dt
        } else {
            0.0
        };
        self.status_prev = (now, sim_total_s);
        let recording = out.sink().map(|s| s.status()).unwrap_or_default();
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
            cohort_values: self.cohort_values.clone(),
        };
        self.publish(out, TopicId::Status, stamp, Outgoing::Status(status));
    }

    /// Puts the model back to t = 0 (`reset`, `preset`) with `restart`, then places the new
    /// run's t = 0 at the pacer's current point, so ROS time goes on from where the mapping is
    /// at `now` and the stamps stay on it (see [`Pacer::steps_at_restart`]). The old run's
    /// last ECG samples go out first, on the old run's stamps; the new run's ECG starts at 0.
    fn restart<R>(
        &mut self,
        now: Instant,
        out: &mut dyn Outputs,
        restart: impl FnOnce(&mut Simulation) -> R,
    ) -> R {
        let end_s = self.sim.time_s();
        if let Some(block) = self.ecg.as_mut().and_then(|ecg| ecg.finish_run(end_s)) {
            self.publish_ecg_block(out, block);
        }
        let steps_of_old_run = self.sim.steps();
        let result = restart(&mut self.sim);
        self.steps_before_reset = self
            .pacer
            .steps_at_restart(now, self.steps_before_reset + steps_of_old_run);
        self.failure_logged = false;
        let (seed, respiration) = (self.sim.seed(), Respiration::of(self.sim.params()));
        if let Some(ecg) = self.ecg.as_mut() {
            ecg.restart(seed, respiration);
        }
        result
    }

    /// Applies one command at `now`, between two steps, mirrors the running values into the
    /// parameters, and then answers it: a client that reads the parameters after its reply
    /// (`set_delays`, then `get_parameters`) sees the values the reply announced.
    pub fn apply(&mut self, command: Command, now: Instant, out: &mut dyn Outputs) {
        let applied_change = matches!(command, Command::Parameter(_));
        let answer = match command {
            Command::SetDelays(request, reply) => {
                let response = commands::set_delays(&mut self.sim, &request);
                self.report("set_delays", &response);
                Answer::Command(reply, response)
            }
            Command::SetNoise(request, reply) => {
                let response = commands::set_noise(&mut self.sim, &request);
                self.report("set_noise", &response);
                Answer::Command(reply, response)
            }
            Command::Reset(request, reply) => {
                let response = self.restart(now, out, |sim| commands::reset(sim, &request));
                self.report("reset", &response);
                Answer::Command(reply, response)
            }
            Command::StartRecording(request, reply) => {
                let response = start_recording(out.sink(), &request);
                self.logger
                    .info(&format!("start_recording: {}", response.message));
                Answer::StartRecording(reply, response)
            }
            Command::StopRecording(reply) => {
                let response = stop_recording(out.sink());
                self.logger
                    .info(&format!("stop_recording: {}", response.message));
                Answer::StopRecording(reply, response)
            }
            Command::Parameter(change) => {
                self.apply_parameter(change, now, out);
                Answer::None
            }
        };
        out.parameters_changed(self.running_values(), applied_change);
        answer.send();
    }

    fn apply_parameter(&mut self, change: ParameterChange, now: Instant, out: &mut dyn Outputs) {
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
                let (now_s, respiration) = (self.sim.time_s(), Respiration::of(self.sim.params()));
                if let Some(Err(e)) = self
                    .ecg
                    .as_mut()
                    .map(|ecg| ecg.set_respiration(now_s, respiration))
                {
                    self.logger.warn(&format!("ecg: {e}"));
                }
                Ok(format!("respiration = {on}"))
            }
            ParameterChange::TimeScale(scale) => {
                self.pacer.set_time_scale(scale, now);
                self.node_config.time_scale = scale;
                Ok(format!("time_scale = {scale}"))
            }
            ParameterChange::PublishRate(rate) => {
                self.set_publish_rate(rate, now);
                Ok(format!("publish_rate_hz = {rate}"))
            }
            ParameterChange::Preset(preset) => {
                let params = parameters::preset_params(preset, self.sim.params());
                match Simulation::new(params, self.sim.seed()) {
                    Ok(sim) => {
                        self.restart(now, out, |old| *old = sim);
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
            ParameterChange::EcgEnabled(enabled) => self.apply_ecg(|s| s.enabled = enabled),
            ParameterChange::Ecg(config) => self.apply_ecg(|s| s.config = config),
            ParameterChange::EcgBlock(block_s) => self.apply_ecg(|s| s.block_s = block_s),
        };
        match result {
            Ok(text) => self.logger.info(&format!("parameter set: {text}")),
            Err(e) => self
                .logger
                .warn(&format!("parameter change {change:?} not applied: {e}")),
        }
    }

    /// Changes the ECG's settings with `edit`; the text for the log.
    fn apply_ecg(
        &mut self,
        edit: impl FnOnce(&mut crate::ports::EcgSettings),
    ) -> Result<String, String> {
        let Some(ecg) = self.ecg.as_mut() else {
            return Err("this node has no ecg stream".into());
        };
        let mut settings = ecg.settings();
        edit(&mut settings);
        ecg.apply(settings).map_err(|e| e.to_string())?;
        let c = settings.config;
        Ok(format!(
            "ecg_enabled = {}, ecg_rate_hz = {} Hz, ecg_noise_mv = {} mV, ecg_wander_mv = {} mV, \
             ecg_mains_mv = {} mV at {} Hz, ecg_block_s = {} s",
            settings.enabled,
            c.sample_rate_hz,
            c.noise_mv,
            c.wander_mv,
            c.mains_mv,
            c.mains_hz,
            settings.block_s
        ))
    }

    /// A new sensor rate re-anchors the tick grid at `now`: the next tick is one new period
    /// from the change.
    fn set_publish_rate(&mut self, rate_hz: f64, now: Instant) {
        self.node_config.publish_rate_hz = rate_hz;
        let period = Duration::from_secs_f64(1.0 / rate_hz);
        self.schedule.period = period;
        self.schedule.tick_grid = now;
        self.schedule.next_tick = now + period;
        self.stats.set_period(1.0 / rate_hz);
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

const NO_RECORDER: &str = "this node was started without a recorder";

fn start_recording(
    sink: Option<&mut (dyn MessageSink + 'static)>,
    request: &StartRecordingRequest,
) -> StartRecordingResponse {
    let path = (!request.path.is_empty()).then_some(request.path.as_str());
    match sink.map(|sink| sink.start(path)) {
        Some(Ok(path)) => StartRecordingResponse {
            success: true,
            message: format!("recording to {path}"),
            path,
        },
        Some(Err(e)) => StartRecordingResponse {
            success: false,
            message: e.to_string(),
            path: String::new(),
        },
        None => StartRecordingResponse {
            success: false,
            message: NO_RECORDER.into(),
            path: String::new(),
        },
    }
}

fn stop_recording(sink: Option<&mut (dyn MessageSink + 'static)>) -> StopRecordingResponse {
    match sink.map(|s| s.stop()) {
        Some(Ok((path, message_count))) => StopRecordingResponse {
            success: true,
            message: format!("finished {path} with {message_count} messages"),
            path,
            message_count,
        },
        Some(Err(e)) => StopRecordingResponse {
            success: false,
            message: e.to_string(),
            ..Default::default()
        },
        None => StopRecordingResponse {
            success: false,
            message: NO_RECORDER.into(),
            ..Default::default()
        },
    }
}

#[cfg(test)]
mod tests {
    use std::sync::{Arc, Mutex};

    use super::*;
    use crate::model::{Params, Preset};

    const STEP_NS: i64 = 1_000_000;
    const ORIGIN_NS: i64 = 1_700_000_000_000_000_000;

    /// What the driver published, by topic and stamp; the parameters it mirrored.
    #[derive(Default)]
    struct Recorded {
        published: Vec<(TopicId, i64)>,
        mirrored: Vec<RunningValues>,
        ecg: Vec<crate::interfaces::Ecg>,
        /// A reply the test waits for, and whether it was still unsent at each mirror.
        reply: Option<oneshot::Receiver<CommandResponse>>,
        reply_unsent_at_mirror: Vec<bool>,
    }

    impl Recorded {
        fn stamps(&self, topic: TopicId) -> Vec<i64> {
            self.published
                .iter()
                .filter(|(t, _)| *t == topic)
                .map(|(_, stamp)| *stamp)
                .collect()
        }
    }

    impl Outputs for Recorded {
        fn publish(&mut self, topic: TopicId, stamp_ns: i64, message: Outgoing) -> bool {
            self.published.push((topic, stamp_ns));
            if let Outgoing::Ecg(block) = message {
                self.ecg.push(block);
            }
            true
        }
        fn sink(&mut self) -> Option<&mut (dyn MessageSink + 'static)> {
            None
        }
        fn parameters_changed(&mut self, running: RunningValues, _: bool) {
            self.mirrored.push(running);
            if let Some(reply) = self.reply.as_mut() {
                let unsent = matches!(reply.try_recv(), Err(oneshot::error::TryRecvError::Empty));
                self.reply_unsent_at_mirror.push(unsent);
            }
        }
    }

    /// A driver at 100 Hz whose clock is `clock` (set by the test), started at `t0`.
    struct Bench {
        driver: Driver,
        t0: Instant,
        clock: Arc<Mutex<Instant>>,
        out: Recorded,
    }

    impl Bench {
        fn new(time_scale: f64) -> Bench {
            let t0 = Instant::now();
            let clock = Arc::new(Mutex::new(t0));
            let config = NodeConfig {
                time_scale,
                ..NodeConfig::default()
            };
            let sim = Simulation::new(Params::preset(Preset::Printed), 1).unwrap();
            let read = Arc::clone(&clock);
            let driver = Driver::new(
                sim,
                config,
                "printed".into(),
                t0,
                ORIGIN_NS,
                Logger::default(),
            )
            .with_clock(move || *read.lock().unwrap());
            Bench {
                driver,
                t0,
                clock,
                out: Recorded::default(),
            }
        }

        /// Wakes the driver at `t0 + at` (the clock reads that instant throughout).
        fn wake(&mut self, at: Duration) {
            let now = self.t0 + at;
            *self.clock.lock().unwrap() = now;
            self.driver.on_wake(now, &mut self.out);
        }

        /// Wakes it at every deadline up to `t0 + until`, as the simulation thread would.
        fn run_until(&mut self, until: Duration) {
            while self.driver.next_deadline() <= self.t0 + until {
                let at = self.driver.next_deadline() - self.t0;
                self.wake(at);
            }
        }

        fn apply(&mut self, at: Duration, command: Command) {
            let now = self.t0 + at;
            *self.clock.lock().unwrap() = now;
            self.driver.apply(command, now, &mut self.out);
        }
    }

    fn ms(ms: u64) -> Duration {
        Duration::from_millis(ms)
    }

    #[test]
    fn each_tick_steps_the_model_to_the_wall_clock_and_publishes_one_sample() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(500));
        assert_eq!(bench.driver.total_steps(), 500);
        let stamps = bench.out.stamps(TopicId::BloodPressure);
        assert_eq!(stamps.len(), 50);
        // Each sample is stamped with the wall time of its tick, on the first run's origin.
        for (k, stamp) in stamps.iter().enumerate() {
            assert_eq!(
                *stamp,
                ORIGIN_NS + (k as i64 + 1) * 10 * STEP_NS,
                "tick {k}"
            );
        }
        assert_eq!(bench.out.stamps(TopicId::NeuralActivity).len(), 50);
        assert_eq!(bench.out.stamps(TopicId::Clock).len(), 0, "time_scale 1");
        assert_eq!(bench.driver.figures().late_ticks, 0);
    }

    #[test]
    fn an_anchored_driver_runs_from_its_anchor_not_from_when_it_was_built() {
        let mut bench = Bench::new(1.0);
        // Built at t0; the other patients of a ward took 100 ms more to build, and then every
        // driver is anchored at one origin.
        let anchor = bench.t0 + ms(100);
        bench.driver.anchor(anchor, ORIGIN_NS + 100 * STEP_NS);
        assert_eq!(bench.driver.next_deadline(), anchor + ms(10));
        bench.run_until(ms(600));
        assert_eq!(
            bench.driver.figures().late_ticks,
            0,
            "no tick owed before the anchor"
        );
        assert_eq!(bench.driver.total_steps(), 500);
        let stamps = bench.out.stamps(TopicId::BloodPressure);
        assert_eq!(stamps.len(), 50);
        for (k, stamp) in stamps.iter().enumerate() {
            assert_eq!(*stamp, ORIGIN_NS + (100 + (k as i64 + 1) * 10) * STEP_NS);
        }
    }

    #[test]
    fn a_late_tick_catches_up_counts_the_periods_it_overran_and_skips_their_grid_points() {
        let mut bench = Bench::new(1.0);
        // The tick of 10 ms runs at 35 ms: 2.5 periods late.
        bench.wake(ms(35));
        assert_eq!(bench.driver.total_steps(), 35, "caught up in one tick");
        assert_eq!(bench.out.stamps(TopicId::BloodPressure).len(), 1);
        assert_eq!(bench.driver.figures().late_ticks, 2);
        // The 20 and 30 ms ticks are skipped, not run in a burst.
        assert_eq!(bench.driver.next_deadline(), bench.t0 + ms(40));
        bench.wake(ms(40));
        assert_eq!(bench.driver.total_steps(), 40);
        assert_eq!(bench.driver.figures().late_ticks, 2, "on time again");
    }

    #[test]
    fn a_five_second_stall_counts_five_hundred_late_ticks() {
        let mut bench = Bench::new(1.0);
        bench.wake(ms(10) + Duration::from_secs(5));
        assert_eq!(bench.driver.figures().late_ticks, 500);
        assert_eq!(bench.driver.total_steps(), 5010);
    }

    #[test]
    fn a_time_scale_change_between_ticks_continues_the_mapping_from_that_instant() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(10));
        bench.apply(ms(15), Command::Parameter(ParameterChange::TimeScale(10.0)));
        bench.wake(ms(20));
        // 15 ms at scale 1, then 5 ms at scale 10.
        assert_eq!(bench.driver.total_steps(), 15 + 50);
        assert_eq!(bench.out.mirrored.last().unwrap().time_scale, 10.0);
        // `/clock` is published once the scale is not 1.
        assert_eq!(bench.out.stamps(TopicId::Clock).len(), 1);
        bench.apply(ms(25), Command::Parameter(ParameterChange::TimeScale(0.0)));
        bench.run_until(ms(100));
        // Paused ticks neither step nor publish; the mapping stands at 25 ms (115 steps).
        assert_eq!(bench.driver.total_steps(), 65, "no steps while paused");
        assert_eq!(
            bench.out.stamps(TopicId::BloodPressure).len(),
            2,
            "none paused"
        );
        bench.apply(ms(100), Command::Parameter(ParameterChange::TimeScale(1.0)));
        bench.wake(ms(110));
        assert_eq!(
            bench.driver.total_steps(),
            115 + 10,
            "resumed from the mapping"
        );
    }

    #[test]
    fn a_publish_rate_change_re_anchors_the_tick_grid_at_the_change() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(10));
        bench.apply(
            ms(13),
            Command::Parameter(ParameterChange::PublishRate(50.0)),
        );
        assert_eq!(bench.driver.next_deadline(), bench.t0 + ms(33));
        bench.run_until(ms(93));
        assert_eq!(bench.out.stamps(TopicId::BloodPressure).len(), 1 + 4);
        assert_eq!(bench.driver.total_steps(), 93);
    }

    #[test]
    fn reset_and_preset_start_a_new_run_whose_stamps_go_on_from_the_mapping() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(100));
        let (tx, mut rx) = oneshot::channel();
        bench.apply(ms(104), Command::Reset(ResetRequest::default(), tx));
        assert!(rx.try_recv().unwrap().success);
        bench.run_until(ms(110));
        // The new run's t = 0 lies at 104 ms: its first sample (t = 6 ms) is stamped 110 ms.
        let stamps = bench.out.stamps(TopicId::BloodPressure);
        assert_eq!(*stamps.last().unwrap(), ORIGIN_NS + 110 * STEP_NS);
        assert_eq!(bench.driver.total_steps(), 110);
        bench.apply(
            ms(117),
            Command::Parameter(ParameterChange::Preset(Preset::FigureFit)),
        );
        assert_eq!(bench.out.mirrored.last().unwrap().preset, "figure-fit");
        bench.run_until(ms(120));
        let stamps = bench.out.stamps(TopicId::BloodPressure);
        assert_eq!(*stamps.last().unwrap(), ORIGIN_NS + 120 * STEP_NS);
        assert!(stamps.windows(2).all(|w| w[0] < w[1]), "{stamps:?}");
    }

    #[test]
    fn ecg_blocks_carry_every_sample_once_stamped_at_its_true_time_half_a_second_behind() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(2000));
        let blocks = &bench.out.ecg;
        // from the tick at 0.55 s on, one block of 50 ms (25 samples) every fifth tick, each
        // starting where the last ended
        assert_eq!(blocks.len(), 30);
        let mut next = 0;
        for block in blocks {
            assert_eq!(block.samples_mv.len(), 25);
            assert_eq!(block.first_sample_index, next);
            assert_eq!(block.sim_time_s, next as f64 / 500.0);
            let stamp = block.header.stamp.sec as i64 * 1_000_000_000
                + i64::from(block.header.stamp.nanosec);
            assert_eq!(stamp, ORIGIN_NS + next as i64 * 2 * STEP_NS);
            assert_eq!((block.lead.as_str(), block.unit.as_str()), ("ECG", "mV"));
            assert_eq!(block.latency_s, 0.5);
            next += block.samples_mv.len() as u64;
        }
        assert_eq!(
            next, 750,
            "the whole blocks up to 1.5 s: 2 s less the latency"
        );
        let stamps = bench.out.stamps(TopicId::Ecg);
        assert_eq!(stamps.len(), blocks.len());
        // ecg_block_s = 0: one block per tick with every final sample
        bench.apply(ms(2000), Command::Parameter(ParameterChange::EcgBlock(0.0)));
        assert_eq!(bench.out.mirrored.last().unwrap().ecg.block_s, 0.0);
        bench.run_until(ms(2500));
        let per_tick = &bench.out.ecg[30..];
        assert_eq!(
            per_tick.len(),
            50,
            "one block per tick from 2.01 s to 2.5 s"
        );
        for block in per_tick {
            assert_eq!(block.first_sample_index, next);
            next += block.samples_mv.len() as u64;
        }
        assert_eq!(next, 1001, "samples up to 2.0 s");
    }

    #[test]
    fn a_reset_flushes_the_old_runs_ecg_and_the_new_run_starts_at_sample_zero() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(1000));
        let (tx, _rx) = oneshot::channel();
        bench.apply(ms(1004), Command::Reset(ResetRequest::default(), tx));
        let flushed = bench.out.ecg.len();
        let last = bench.out.ecg.last().unwrap();
        let end = last.first_sample_index + last.samples_mv.len() as u64;
        assert_eq!(end, 501, "the old run's samples up to its end, 1.0 s");
        bench.run_until(ms(1600));
        let first_of_new_run = &bench.out.ecg[flushed];
        assert_eq!(first_of_new_run.first_sample_index, 0);
        let stamp = first_of_new_run.header.stamp.sec as i64 * 1_000_000_000
            + i64::from(first_of_new_run.header.stamp.nanosec);
        assert_eq!(stamp, ORIGIN_NS + 1004 * STEP_NS, "t = 0 of the new run");
    }

    #[test]
    fn ecg_parameters_switch_the_topic_and_change_the_rate_between_ticks() {
        let mut bench = Bench::new(1.0);
        bench.run_until(ms(1000));
        let mut settings = bench.driver.running_values().ecg;
        settings.enabled = false;
        bench.apply(
            ms(1001),
            Command::Parameter(ParameterChange::EcgEnabled(false)),
        );
        assert_eq!(bench.out.mirrored.last().unwrap().ecg, settings);
        let before = bench.out.ecg.len();
        bench.run_until(ms(1500));
        assert_eq!(bench.out.ecg.len(), before, "off: nothing published");
        bench.apply(
            ms(1501),
            Command::Parameter(ParameterChange::EcgEnabled(true)),
        );
        settings.enabled = true;
        settings.config.sample_rate_hz = 250.0;
        bench.apply(
            ms(1502),
            Command::Parameter(ParameterChange::Ecg(settings.config)),
        );
        bench.run_until(ms(2000));
        let last = bench.out.ecg.last().unwrap();
        assert_eq!(last.sample_rate_hz, 250.0);
        assert_eq!(bench.out.mirrored.last().unwrap().ecg, settings);
    }

    #[test]
    fn status_is_published_on_its_own_grid_half_a_tick_off() {
        let mut bench = Bench::new(1.0);
        bench.run_until(Duration::from_millis(2100));
        let status = bench.out.stamps(TopicId::Status);
        assert_eq!(status.len(), 2, "1 Hz: at 1.005 s and 2.005 s");
        assert_eq!(bench.out.stamps(TopicId::BloodPressure).len(), 210);
    }

    #[test]
    fn a_service_command_is_mirrored_into_the_parameters_before_it_is_answered() {
        let mut bench = Bench::new(1.0);
        let (tx, rx) = oneshot::channel();
        bench.out.reply = Some(rx);
        bench.apply(
            ms(5),
            Command::SetDelays(
                SetDelaysRequest {
                    theta_cna_s: 3.0,
                    theta_vna_s: 2.0,
                },
                tx,
            ),
        );
        // A client that reads the parameters after its reply sees what the reply announced.
        assert_eq!(bench.out.reply_unsent_at_mirror, [true]);
        assert!(bench.out.reply.take().unwrap().try_recv().unwrap().success);
        let mirrored = bench.out.mirrored.last().unwrap();
        assert_eq!(
            (mirrored.params.theta_cna_s, mirrored.params.theta_vna_s),
            (3.0, 2.0)
        );
        let (tx, mut rx) = oneshot::channel();
        bench.apply(ms(6), Command::StopRecording(tx));
        let response = rx.try_recv().unwrap();
        assert!(!response.success);
        assert_eq!(response.message, NO_RECORDER);
    }
}
