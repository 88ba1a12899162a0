//! The simulation node's ROS 2 entities: its topics and publishers, its service servers, and
//! the parameter store's mirror. The [`Driver`](super::driver::Driver)
//! decides what to publish and when; [`RosOutputs`] is how that reaches DDS and the recorder.
//!
//! Names: ros2-client turns a relative name under the root namespace into `rt//name`, so every
//! topic and service is created by its resolved absolute name (`<node namespace>/<name>` after
//! `node.remap`): the same resolution ROS 2 gives a relative name, spelled out.

use std::collections::VecDeque;
use std::sync::Arc;
use std::time::{SystemTime, UNIX_EPOCH};

use ros2_client::{Name, Node, Publisher, Server};
use tokio::sync::oneshot;

use crate::interfaces::{
    BloodPressure, Clock, Ecg, Heartbeat, NeuralActivity, Reset, RosInterface, RosService,
    SetDelays, SetNoise, SimulationStatus, StartRecording, StopRecording, StopRecordingRequest,
};

use crate::config::node::{ClockMode, NodeConfig};
use crate::ports::{
    MessageSink, Outgoing, Outputs, PublishedMessage, RunningValues, TopicId, TopicInfo,
};

use super::driver::Command;
use super::host::{create_err, CreateError};
use super::parameters::SetAction;
use super::qos;
use super::sim_pool::CommandSender;

/// Wall-clock time, ns since the Unix epoch.
pub fn wall_now_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

struct Publishers {
    blood_pressure: Publisher<BloodPressure>,
    neural_activity: Publisher<NeuralActivity>,
    heartbeat: Publisher<Heartbeat>,
    status: Publisher<SimulationStatus>,
    /// `None` when the node never publishes `/clock` (`clock: never`; a ward's patients but
    /// the first), so the graph shows one `/clock` publisher per process.
    clock: Option<Publisher<Clock>>,
    /// Created whether or not the ECG is on, so that `ecg_enabled` can switch it at run time.
    ecg: Publisher<Ecg>,
}

/// Where the driver's messages go: the DDS publishers, the recorder, and the parameter store.
pub struct RosOutputs {
    publishers: Publishers,
    sink: Option<Box<dyn MessageSink>>,
    node: Arc<Node>,
    parameters: SetAction,
    skip_unsubscribed: bool,
    /// Heartbeats the writer's reliable send window had no room for, oldest first: a
    /// subscriber stopped acknowledging (stalled, stopped, or slower than the beats). They go
    /// out, in order, as soon as the window has room, tried again on every publish (every
    /// tick); the simulation thread never waits for them (it steps a whole ward).
    deferred: VecDeque<Heartbeat>,
    /// At most this many are kept (the topic's depth); past it the oldest is dropped.
    deferred_max: usize,
    /// Beats dropped since the window last had room (logged once, then counted).
    dropped_while_deferred: u64,
}

/// The node's service servers, before they are served.
pub struct Servers {
    set_delays: Server<<SetDelays as RosService>::Request, <SetDelays as RosService>::Response>,
    set_noise: Server<<SetNoise as RosService>::Request, <SetNoise as RosService>::Response>,
    reset: Server<<Reset as RosService>::Request, <Reset as RosService>::Response>,
    start_recording:
        Server<<StartRecording as RosService>::Request, <StartRecording as RosService>::Response>,
    stop_recording:
        Server<<StopRecording as RosService>::Request, <StopRecording as RosService>::Response>,
}

/// The topics (in [`TopicId::ALL`] order, as the recorder is told) and their publishers.
fn create_publishers(
    node: &mut Node,
    config: &NodeConfig,
) -> Result<(Publishers, Vec<TopicInfo>), CreateError> {
    let sensor = qos::sensor(config);
    let heartbeat = qos::heartbeat(config);
    let ecg = qos::ecg(config);
    let mut topics = Vec::new();
    let mut infos = Vec::new();
    for id in TopicId::ALL {
        let (type_name, topic_qos) = match id {
            TopicId::BloodPressure => (BloodPressure::TYPE, sensor),
            TopicId::NeuralActivity => (NeuralActivity::TYPE, sensor),
            TopicId::Heartbeat => (Heartbeat::TYPE, heartbeat),
            TopicId::Status => (SimulationStatus::TYPE, qos::STATUS),
            TopicId::Clock => (Clock::TYPE, qos::CLOCK),
            TopicId::Ecg => (Ecg::TYPE, ecg),
        };
        let resolved = config.resolved_name(id.name());
        let ros_name = Name::parse(&resolved).map_err(create_err(id.name()))?;
        let profile = topic_qos.profile(ros2_client::qos::WhenFull::DEFAULT);
        let topic = node
            .create_topic(&ros_name, type_name.message_type_name(), &profile)
            .map_err(create_err(id.name()))?;
        topics.push(topic);
        infos.push(TopicInfo {
            topic: resolved,
            type_name,
            qos: topic_qos,
        });
    }
    let topic = |id: TopicId| &topics[id.index()];
    let publishers = Publishers {
        blood_pressure: node
            .create_publisher(
                topic(TopicId::BloodPressure),
                Some(sensor.profile(qos::SENSOR_WHEN_FULL)),
            )
            .map_err(create_err("blood_pressure publisher"))?,
        neural_activity: node
            .create_publisher(
                topic(TopicId::NeuralActivity),
                Some(sensor.profile(qos::SENSOR_WHEN_FULL)),
            )
            .map_err(create_err("neural_activity publisher"))?,
        heartbeat: node
            .create_publisher(
                topic(TopicId::Heartbeat),
                Some(heartbeat.profile(qos::HEARTBEAT_WHEN_FULL)),
            )
            .map_err(create_err("heartbeat publisher"))?,
        status: node
            .create_publisher(
                topic(TopicId::Status),
                Some(qos::STATUS.profile(qos::SENSOR_WHEN_FULL)),
            )
            .map_err(create_err("status publisher"))?,
        clock: match config.clock {
            ClockMode::Never => None,
            ClockMode::Auto | ClockMode::Always => Some(
                node.create_publisher(topic(TopicId::Clock), None)
                    .map_err(create_err("/clock publisher"))?,
            ),
        },
        ecg: node
            .create_publisher(
                topic(TopicId::Ecg),
                Some(ecg.profile(qos::SENSOR_WHEN_FULL)),
            )
            .map_err(create_err("ecg publisher"))?,
    };
    Ok((publishers, infos))
}

impl Servers {
    /// Creates the five service servers under their resolved names.
    pub fn create(node: &mut Node, config: &NodeConfig) -> Result<Servers, CreateError> {
        let mapping = config.service_mapping.mapping();
        macro_rules! server {
            ($service:ty, $name:literal) => {
                node.create_server::<<$service as RosService>::Request, <$service as RosService>::Response>(
                    mapping,
                    &Name::parse(&config.resolved_name($name)).map_err(create_err($name))?,
                    &<$service>::service_type_name(),
                    qos::service(),
                    qos::service(),
                )
                .map_err(create_err(concat!("service ", $name)))?
            };
        }
        Ok(Servers {
            set_delays: server!(SetDelays, "set_delays"),
            set_noise: server!(SetNoise, "set_noise"),
            reset: server!(Reset, "reset"),
            start_recording: server!(StartRecording, "start_recording"),
            stop_recording: server!(StopRecording, "stop_recording"),
        })
    }

    /// Serves each on a tokio task: a request becomes a command to the driver, whose answer is
    /// the response.
    pub fn spawn(self, commands: &CommandSender) {
        spawn_service::<SetDelays, _>(self.set_delays, commands.clone(), Command::SetDelays);
        spawn_service::<SetNoise, _>(self.set_noise, commands.clone(), Command::SetNoise);
        spawn_service::<Reset, _>(self.reset, commands.clone(), Command::Reset);
        spawn_service::<StartRecording, _>(
            self.start_recording,
            commands.clone(),
            Command::StartRecording,
        );
        spawn_service::<StopRecording, _>(
            self.stop_recording,
            commands.clone(),
            |_: StopRecordingRequest, reply| Command::StopRecording(reply),
        );
    }
}

fn spawn_service<S, F>(server: Server<S::Request, S::Response>, commands: CommandSender, make: F)
where
    S: RosService,
    F: Fn(S::Request, oneshot::Sender<S::Response>) -> Command + Send + 'static,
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

/// The publishers and the recorder, before the node is shared.
pub struct Publishing {
    publishers: Publishers,
    sink: Option<Box<dyn MessageSink>>,
    skip_unsubscribed: bool,
    deferred_max: usize,
}

impl Publishing {
    /// Creates the topics and publishers on `node`, and tells `sink` about the topics.
    pub fn create(
        node: &mut Node,
        config: &NodeConfig,
        mut sink: Option<Box<dyn MessageSink>>,
    ) -> Result<Publishing, CreateError> {
        let (publishers, topics) = create_publishers(node, config)?;
        if let Some(sink) = sink.as_mut() {
            sink.advertise(&topics);
        }
        Ok(Publishing {
            publishers,
            sink,
            skip_unsubscribed: config.skip_unsubscribed,
            deferred_max: config.heartbeat_depth.max(1),
        })
    }

    /// With the node, once it is shared (subscription counts, the parameter store), and the
    /// validator's and set action's running values.
    pub fn outputs(self, node: Arc<Node>, parameters: SetAction) -> RosOutputs {
        RosOutputs {
            publishers: self.publishers,
            sink: self.sink,
            node,
            parameters,
            skip_unsubscribed: self.skip_unsubscribed,
            deferred: VecDeque::new(),
            deferred_max: self.deferred_max,
            dropped_while_deferred: 0,
        }
    }
}

impl RosOutputs {
    /// Whether to hand a sample of a volatile topic to DDS. These topics keep no history for
    /// late joiners, so a sample written while no subscriber is matched reaches nobody; not
    /// writing it saves RustDDS's per-sample work (about 0.3-0.7 % of a core per 100 Hz topic
    /// here). The recorder gets every message regardless. `status` is transient-local and
    /// always written.
    fn wanted<M: serde::Serialize>(&self, publisher: &Publisher<M>) -> bool {
        !self.skip_unsubscribed || publisher.get_subscription_count(&self.node) > 0
    }

    /// Sends the deferred heartbeats the window has room for now, oldest first.
    fn send_deferred(&mut self) {
        while let Some(beat) = self.deferred.pop_front() {
            let index = beat.beat_index;
            match self.publishers.heartbeat.publish(beat) {
                Ok(()) => {
                    if self.deferred.is_empty() {
                        log::info!(
                            "{}: heartbeat {index} sent: every deferred beat is out ({} dropped \
                             meanwhile)",
                            self.node.fully_qualified_name(),
                            self.dropped_while_deferred
                        );
                        self.dropped_while_deferred = 0;
                    }
                }
                Err(ros2_client::WriteError::WouldBlock { data }) => {
                    self.deferred.push_front(data);
                    return;
                }
                Err(e) => log::warn!(
                    "{}: deferred heartbeat {index} not published: {e}",
                    self.node.fully_qualified_name()
                ),
            }
        }
    }

    /// Publishes `beat` without waiting: after any deferred ones, or deferred itself when the
    /// send window is full. False when a beat had to be dropped (the deferred queue was full,
    /// or DDS refused it for another reason).
    fn publish_heartbeat(&mut self, beat: Heartbeat) -> bool {
        let index = beat.beat_index;
        if self.deferred.is_empty() {
            match self.publishers.heartbeat.publish(beat) {
                Ok(()) => return true,
                Err(ros2_client::WriteError::WouldBlock { data }) => {
                    log::warn!(
                        "{}: heartbeat {index} deferred: the reliable send window is full (a \
                         subscriber is not acknowledging); beats are held, in order, and sent \
                         as it frees",
                        self.node.fully_qualified_name()
                    );
                    self.deferred.push_back(data);
                    return true;
                }
                Err(e) => {
                    log::warn!(
                        "{}: heartbeat {index} not published: {e}",
                        self.node.fully_qualified_name()
                    );
                    return false;
                }
            }
        }
        self.deferred.push_back(beat);
        if self.deferred.len() > self.deferred_max {
            if let Some(lost) = self.deferred.pop_front() {
                if self.dropped_while_deferred == 0 {
                    log::warn!(
                        "{}: heartbeat {} dropped: {} beats are held (heartbeat_depth); the \
                         oldest are dropped until the window frees",
                        self.node.fully_qualified_name(),
                        lost.beat_index,
                        self.deferred_max
                    );
                }
                self.dropped_while_deferred += 1;
            }
            return false;
        }
        true
    }

    /// Finishes the recording, if any (at shutdown).
    pub fn finish(&mut self) {
        if let Some(sink) = self.sink.as_mut() {
            sink.finish();
        }
    }
}

impl Outputs for RosOutputs {
    fn publish(&mut self, topic: TopicId, stamp_ns: i64, message: Outgoing) -> bool {
        let copy = self.sink.is_some().then(|| message.clone());
        if !self.deferred.is_empty() {
            self.send_deferred();
        }
        let p = &self.publishers;
        let written = match message {
            Outgoing::BloodPressure(m) => {
                !self.wanted(&p.blood_pressure) || p.blood_pressure.publish(m).is_ok()
            }
            Outgoing::NeuralActivity(m) => {
                !self.wanted(&p.neural_activity) || p.neural_activity.publish(m).is_ok()
            }
            Outgoing::Heartbeat(m) => {
                !self.wanted(&self.publishers.heartbeat) || self.publish_heartbeat(m)
            }
            Outgoing::Status(m) => p.status.publish(m).is_ok(),
            Outgoing::Ecg(m) => !self.wanted(&p.ecg) || p.ecg.publish(m).is_ok(),
            // A `/clock` sample that is not written is superseded by the next one.
            Outgoing::Clock(m) => {
                if let Some(clock) = p.clock.as_ref().filter(|c| self.wanted(c)) {
                    let _ = clock.publish(m);
                }
                true
            }
        };
        if let (Some(sink), Some(payload)) = (self.sink.as_mut(), copy) {
            sink.on_message(PublishedMessage {
                topic_index: topic.index(),
                log_time_ns: wall_now_ns().max(0) as u64,
                publish_time_ns: stamp_ns.max(0) as u64,
                payload,
            });
        }
        written
    }

    fn sink(&mut self) -> Option<&mut (dyn MessageSink + 'static)> {
        self.sink.as_deref_mut()
    }

    /// Hands the running values to the validator and set action, and mirrors them into the
    /// parameter store where it differs (a service changed them, a change was refused by the
    /// model). The writes run as the mirror ([`SetAction::mirror`]): nothing is sent back, and
    /// a user's change that arrived meanwhile is not overwritten.
    fn parameters_changed(&mut self, running: RunningValues, applied_change: bool) {
        let declarations = running.declarations();
        if !self.parameters.sync(running, applied_change) {
            return;
        }
        let node = &self.node;
        self.parameters.mirror(|| {
            for (name, value) in declarations {
                if node.get_parameter(name).as_ref() != Some(&value) {
                    if let Err(e) = node.set_parameter(name, value) {
                        // Superseded: a user's newer change landed first and mirrors itself.
                        log::debug!("parameter {name} not mirrored: {e}");
                    }
                }
            }
        });
    }
}
