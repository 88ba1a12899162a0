//! The ROS side of a replay: one publisher per recorded topic (same name, type and QoS as
//! recorded) on the host's participant (loopback unless the user opted in), the timed loop,
//! and `/clock`. [`run`] hosts it as a part of a [`Host`]; [`play`] is the part's work. With
//! a live view ([`ReplayOptions`]' caller gives [`run`] a bind), every replayed message also goes
//! to it, the recorded CDR and schema unchanged, at its recorded stamp.
//!
//! `/clock`: a recording that has a `/clock` channel (the node publishes one when
//! `time_scale` ≠ 1) replays it like any topic. Otherwise the player publishes
//! `rosgraph_msgs/Clock` itself from the recorded message stamps (`publish_time`, which this
//! project's recorder sets to the header stamp), at most every `clock_period` of recorded time
//! and never backwards within a pass, so `use_sim_time` subscribers follow the replay.

use std::collections::BTreeMap;
use std::future::Future;
use std::time::Duration;

use futures::FutureExt;
use ros2_client::qos::WhenFull;
use ros2_client::{Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher};

use crate::interfaces::{Clock, Ecg, RosInterface, Time};
use crate::live_view::{ChannelFactory, EcgTrace, LiveChannel, LiveViewBind};
use crate::ports::TopicQos;
use crate::record::profile::{QosDurability, QosReliability};
use crate::ros::host::{Ending, Host, Part};
use crate::ros::network::NetworkChoice;

use super::raw::RawCdr;
use super::recording::{Recording, ReplayMessage};
use super::schedule::Schedule;
use super::ReplayError;

/// How to replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayOptions {
    /// Speed relative to the recording (1 = as recorded, 10 = ten times faster).
    pub rate: f64,
    /// Start over after the last message, until shut down.
    pub loop_playback: bool,
    /// Publish `/clock` from the recorded stamps when the recording has no `/clock` topic.
    pub publish_clock: bool,
    /// Recorded-time period of the synthesized `/clock`.
    pub clock_period: Duration,
    /// Before the first message, wait until every replayed topic has a subscriber, at most this
    /// long (`None`: start at once, like `ros2 bag play`).
    pub wait_for_subscribers: Option<Duration>,
    /// Extra pause before the first message (rosbag2's `--delay`).
    pub delay: Duration,
    /// Node name of the player.
    pub node_name: String,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            rate: 1.0,
            loop_playback: false,
            publish_clock: true,
            clock_period: Duration::from_millis(10),
            wait_for_subscribers: None,
            delay: Duration::ZERO,
            node_name: "sh_cardio_replay".into(),
        }
    }
}

/// What a replay did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlayReport {
    /// Messages published per topic (all passes).
    pub published: BTreeMap<String, u64>,
    /// Synthesized `/clock` messages.
    pub clock_messages: u64,
    /// Complete passes over the recording.
    pub passes: u64,
    /// Messages not published: not little-endian CDR, or the writer refused them.
    pub not_published: u64,
    /// Largest delay of a publication behind its due time.
    pub max_lateness: Duration,
}

fn ros_err<E: std::error::Error + Send + Sync + 'static>(
    what: impl Into<String>,
) -> impl FnOnce(E) -> ReplayError {
    let what = what.into();
    move |e| ReplayError::Ros {
        what,
        source: Box::new(e),
    }
}

/// Replays `recording` on a host of its own on `network` until its end (or forever with
/// `loop_playback`), until `shutdown` resolves, or until the participant goes deaf (an error:
/// a deaf player would go on "playing" to nobody). Must be called inside a tokio runtime.
///
/// With `live_view`, the host also serves the replayed topics there (the live view).
pub async fn run(
    network: NetworkChoice,
    live_view: Option<LiveViewBind>,
    recording: Recording,
    options: ReplayOptions,
    shutdown: impl Future<Output = ()>,
) -> Result<PlayReport, ReplayError> {
    let host = Host::start(network, live_view)
        .await
        .map_err(ros_err("the DDS participant or the live view"))?;
    let context = host.context().clone();
    let live = host.live_view().map(|view| view.channels());
    let part = Part::task("replay", move |stop| async move {
        play_with(&context, &recording, &options, live, stop.map(|_| ())).await
    });
    let served = host.serve(vec![part], shutdown).await;
    let report = served
        .reports
        .into_iter()
        .next()
        .flatten()
        .ok_or(ReplayError::Stopped)?;
    match served.ending {
        Ending::Deaf(died) => Err(ReplayError::Deaf(died)),
        Ending::Shutdown | Ending::PartEnded(_) => report,
    }
}

/// One publisher per recorded channel (`None` where the type is not `pkg/msg/Type`), with
/// the recorded name and QoS.
fn channel_publishers(
    node: &mut Node,
    recording: &Recording,
) -> Result<Vec<Option<Publisher<RawCdr>>>, ReplayError> {
    let mut publishers = Vec::with_capacity(recording.channels.len());
    for channel in &recording.channels {
        let Some((package, type_name)) = channel.package_and_type() else {
            log::warn!(
                "{}: type {:?} is not pkg/msg/Type; not replayed",
                channel.topic,
                channel.type_name
            );
            publishers.push(None);
            continue;
        };
        let name = Name::parse(&channel.topic)
            .map_err(ros_err(format!("topic name {}", channel.topic)))?;
        let qos = TopicQos {
            reliable: channel.qos.reliability == QosReliability::Reliable,
            transient_local: channel.qos.durability == QosDurability::TransientLocal,
            depth: channel.qos.depth.unwrap_or(1000) as usize,
        }
        .profile(WhenFull::Wait(Duration::from_millis(5)));
        let topic = node
            .create_topic(&name, MessageTypeName::new(package, type_name), &qos)
            .map_err(ros_err(format!("topic {}", channel.topic)))?;
        let publisher = node
            .create_publisher::<RawCdr>(&topic, Some(qos))
            .map_err(ros_err(format!("publisher {}", channel.topic)))?;
        publishers.push(Some(publisher));
    }
    Ok(publishers)
}

/// The player's own `/clock` publisher, when it synthesizes one (asked for, and the recording
/// has no `/clock` messages of its own).
fn clock_publisher(
    node: &mut Node,
    recording: &Recording,
    options: &ReplayOptions,
) -> Result<Option<Publisher<Clock>>, ReplayError> {
    let recorded_clock = recording
        .channel_index("/clock")
        .is_some_and(|i| recording.channels[i].messages > 0);
    if !options.publish_clock || recorded_clock {
        return Ok(None);
    }
    let name = Name::new("/", "clock").expect("valid name");
    let qos = TopicQos {
        reliable: true,
        transient_local: false,
        depth: 10,
    }
    .profile(WhenFull::Fail);
    let topic = node
        .create_topic(&name, Clock::TYPE.message_type_name(), &qos)
        .map_err(ros_err("topic /clock"))?;
    let publisher = node
        .create_publisher::<Clock>(&topic, Some(qos))
        .map_err(ros_err("publisher /clock"))?;
    Ok(Some(publisher))
}

/// The live view's channel of each recorded channel (`None` where the SDK refused one,
/// logged), when the replay serves a live view.
fn live_channels(live: &ChannelFactory, recording: &Recording) -> Vec<Option<LiveChannel>> {
    recording
        .channels
        .iter()
        .map(|channel| {
            live.channel_with_schema(
                &channel.topic,
                &channel.type_name,
                &channel.schema_encoding,
                channel.schema_data.clone(),
            )
            .map_err(|e| log::warn!("live view: {}", crate::error_text::one_line(&e)))
            .ok()
        })
        .collect()
}

/// The live view's ECG trace of each recorded `ecg` channel (`None` for the others).
fn ecg_traces(live: &ChannelFactory, recording: &Recording) -> Vec<Option<EcgTrace>> {
    recording
        .channels
        .iter()
        // every replayed channel is CDR (`Recording` refuses the others)
        .map(|channel| EcgTrace::for_topic(live, &channel.topic, &channel.type_name))
        .collect()
}

/// The player's node and publishers.
struct Player {
    node: Node,
    publishers: Vec<Option<Publisher<RawCdr>>>,
    clock: Option<Publisher<Clock>>,
    /// The live view's channels, by recorded channel; empty without a live view.
    live: Vec<Option<LiveChannel>>,
    /// The live view's ECG trace of each recorded `ecg` channel (CDR), by recorded channel.
    traces: Vec<Option<EcgTrace>>,
}

impl Player {
    /// Waits until every replayed topic has a subscriber, at most `limit`; `false` if
    /// `shutdown` came first.
    async fn wait_for_subscribers(
        &self,
        limit: Duration,
        shutdown: &mut (impl Future<Output = ()> + Unpin),
    ) -> bool {
        let deadline = tokio::time::Instant::now() + limit;
        loop {
            let all = self
                .publishers
                .iter()
                .flatten()
                .all(|p| p.get_subscription_count(&self.node) > 0);
            if all || tokio::time::Instant::now() >= deadline {
                if !all {
                    log::warn!(
                        "not every topic has a subscriber after {limit:?}; replaying anyway"
                    );
                }
                return true;
            }
            tokio::select! {
                _ = tokio::time::sleep(Duration::from_millis(20)) => {}
                _ = &mut *shutdown => return false,
            }
        }
    }

    /// Publishes the synthesized `/clock` for `message` if a period of recorded time has
    /// passed since the last one.
    fn tick_clock(
        &self,
        message: &ReplayMessage,
        period_ns: u64,
        last: &mut Option<u64>,
        report: &mut PlayReport,
    ) {
        let Some(clock) = &self.clock else { return };
        let stamp = if message.publish_time_ns > 0 {
            message.publish_time_ns
        } else {
            message.log_time_ns
        };
        if last.is_some_and(|prev| stamp < prev.saturating_add(period_ns)) {
            return;
        }
        let msg = Clock {
            clock: Time::from_nanos(stamp as i64),
        };
        match clock.publish(msg) {
            Ok(()) => report.clock_messages += 1,
            Err(e) => log::debug!("/clock publish failed: {e:?}"),
        }
        *last = Some(stamp);
    }

    /// Publishes one recorded message on its channel's publisher (and hands it, as recorded,
    /// to the live view's channel, logged at its stamp).
    fn publish(&self, recording: &Recording, message: &ReplayMessage, report: &mut PlayReport) {
        let channel = &recording.channels[message.channel];
        let stamp = if message.publish_time_ns > 0 {
            message.publish_time_ns
        } else {
            message.log_time_ns
        };
        if let Some(live) = self.live.get(message.channel).and_then(Option::as_ref) {
            if live.is_watched() {
                live.log_cdr(&message.payload, stamp);
            }
        }
        if let Some(trace) = self.traces.get(message.channel).and_then(Option::as_ref) {
            if trace.is_watched() {
                match crate::interfaces::from_cdr::<Ecg>(&message.payload) {
                    Ok(block) => trace.log(&block, stamp),
                    Err(e) => log::debug!("live view: an ecg message does not decode: {e}"),
                }
            }
        }
        let (Some(publisher), Some(raw)) = (
            &self.publishers[message.channel],
            RawCdr::from_payload(&message.payload),
        ) else {
            report.not_published += 1;
            return;
        };
        match publisher.publish(raw) {
            Ok(()) => *report.published.entry(channel.topic.clone()).or_insert(0) += 1,
            Err(e) => {
                report.not_published += 1;
                log::warn!("{}: publish failed: {e:?}", channel.topic);
            }
        }
    }

    /// Every pass over the recording on `schedule` from `start`, until the last pass or
    /// `shutdown`.
    async fn passes(
        &self,
        recording: &Recording,
        options: &ReplayOptions,
        shutdown: &mut (impl Future<Output = ()> + Unpin),
        report: &mut PlayReport,
    ) {
        let first = recording
            .messages
            .first()
            .expect("load() refuses empty recordings");
        let last = recording.messages.last().expect("non-empty");
        let schedule = Schedule::new(
            first.log_time_ns,
            last.log_time_ns,
            recording.messages.len(),
            options.rate,
        );
        let start = tokio::time::Instant::now() + options.delay;
        let clock_period_ns = options.clock_period.as_nanos() as u64;
        for pass in 0.. {
            let mut last_clock_ns: Option<u64> = None;
            for message in &recording.messages {
                let due = start + schedule.due(message.log_time_ns, pass);
                tokio::select! {
                    biased;
                    _ = &mut *shutdown => return,
                    _ = tokio::time::sleep_until(due) => {}
                }
                let now = tokio::time::Instant::now();
                report.max_lateness = report.max_lateness.max(now.saturating_duration_since(due));
                self.tick_clock(message, clock_period_ns, &mut last_clock_ns, report);
                self.publish(recording, message, report);
            }
            report.passes += 1;
            if !options.loop_playback {
                return;
            }
        }
    }
}

/// Replays `recording` on `context` until its end (or forever with `loop_playback`) or until
/// `shutdown` resolves.
pub async fn play(
    context: &Context,
    recording: &Recording,
    options: &ReplayOptions,
    shutdown: impl Future<Output = ()>,
) -> Result<PlayReport, ReplayError> {
    play_with(context, recording, options, None, shutdown).await
}

/// [`play`], every message also to the live view's channels made by `live`.
async fn play_with(
    context: &Context,
    recording: &Recording,
    options: &ReplayOptions,
    live: Option<ChannelFactory>,
    shutdown: impl Future<Output = ()>,
) -> Result<PlayReport, ReplayError> {
    if !(super::RATE_RANGE.0..=super::RATE_RANGE.1).contains(&options.rate) {
        return Err(ReplayError::BadRate(options.rate));
    }
    let node_name =
        NodeName::new("/", &options.node_name).map_err(ros_err("the player's node name"))?;
    let mut node = context
        .new_node(node_name, NodeOptions::new().enable_rosout(true))
        .map_err(ros_err("the player node"))?;
    let publishers = channel_publishers(&mut node, recording)?;
    let clock = clock_publisher(&mut node, recording, options)?;
    let spinner = node.spinner().map_err(ros_err("the player's spinner"))?;
    let spin = tokio::spawn(async move {
        if let Err(e) = spinner.spin().await {
            log::error!("replay spinner stopped: {e:?}");
        }
    });
    let player = Player {
        node,
        publishers,
        clock,
        live: live
            .as_ref()
            .map(|factory| live_channels(factory, recording))
            .unwrap_or_default(),
        traces: live
            .as_ref()
            .map(|factory| ecg_traces(factory, recording))
            .unwrap_or_default(),
    };
    let shutdown = shutdown.fuse();
    futures::pin_mut!(shutdown);
    let mut report = PlayReport::default();
    let go = match options.wait_for_subscribers {
        Some(limit) => player.wait_for_subscribers(limit, &mut shutdown).await,
        None => true,
    };
    if go {
        player
            .passes(recording, options, &mut shutdown, &mut report)
            .await;
    }
    // Let reliable writers hand over their last samples before the participant goes away.
    tokio::time::sleep(Duration::from_millis(200)).await;
    spin.abort();
    Ok(report)
}
