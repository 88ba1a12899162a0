//! [`LiveViewSink`]: the node's messages into the live view, through the same
//! [`MessageSink`] port the recorder takes them from, so the live view sees exactly what is
//! published (every patient's topics in a ward, through its fan-in).

use crate::interfaces::schema_by_ros_name;
use crate::ports::{MessageSink, Outgoing, PublishedMessage, TopicInfo};

use super::server::{ChannelFactory, LiveChannel, LiveView};
use super::trace::EcgTrace;

/// A [`MessageSink`] that serves each advertised topic as a live-view channel.
pub struct LiveViewSink {
    /// Where channels are created.
    channels: ChannelFactory,
    /// Each advertised topic's channel, by the index the node publishes it under; `None` for
    /// a type without a schema (never the case for the node's own types) or a channel the SDK
    /// refused (logged).
    topics: Vec<Option<LiveChannel>>,
    /// The trace of each advertised `ecg` topic, by the same index; `None` for other types.
    traces: Vec<Option<EcgTrace>>,
}

impl LiveViewSink {
    /// A sink whose channels go to `view`.
    pub fn new(view: &LiveView) -> LiveViewSink {
        LiveViewSink {
            channels: view.channels(),
            topics: Vec::new(),
            traces: Vec::new(),
        }
    }

    /// The channel of `info`, if it can be served.
    fn open(&self, info: &TopicInfo) -> Option<LiveChannel> {
        let ros_name = info.type_name.ros_name();
        let Some(schema) = schema_by_ros_name(&ros_name) else {
            log::warn!(
                "live view: no schema for {ros_name}; {} is not served",
                info.topic
            );
            return None;
        };
        self.channels
            .channel(&info.topic, &schema)
            .map_err(|e| log::warn!("live view: {}", crate::error_text::one_line(&e)))
            .ok()
    }

    fn channel(&self, topic_index: usize) -> Option<&LiveChannel> {
        self.topics.get(topic_index).and_then(Option::as_ref)
    }

    fn trace(&self, topic_index: usize) -> Option<&EcgTrace> {
        self.traces.get(topic_index).and_then(Option::as_ref)
    }
}

impl MessageSink for LiveViewSink {
    fn advertise(&mut self, topics: &[TopicInfo]) {
        self.topics = topics.iter().map(|info| self.open(info)).collect();
        self.traces = topics
            .iter()
            .map(|info| {
                EcgTrace::for_topic(&self.channels, &info.topic, &info.type_name.ros_name())
            })
            .collect();
    }

    /// Serializes and sends the message while a client watches its topic; its log time is
    /// its stamp (`publish_time_ns`), the sample's instant on ROS time.
    fn on_message(&mut self, message: PublishedMessage) {
        if let (Some(trace), Outgoing::Ecg(block)) =
            (self.trace(message.topic_index), &message.payload)
        {
            trace.log(block, message.publish_time_ns);
        }
        let Some(channel) = self.channel(message.topic_index) else {
            return;
        };
        if !channel.is_watched() {
            return;
        }
        match message.payload.to_cdr() {
            Ok(cdr) => channel.log_cdr(&cdr, message.publish_time_ns),
            Err(e) => log::warn!(
                "live view: cannot serialize a message on {}: {e}",
                channel.topic()
            ),
        }
    }

    fn wants(&self, topic_index: usize) -> bool {
        self.channel(topic_index)
            .is_some_and(LiveChannel::is_watched)
            || self.trace(topic_index).is_some_and(EcgTrace::is_watched)
    }
}
