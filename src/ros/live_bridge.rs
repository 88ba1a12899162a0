//! The live view's window onto the ROS graph: a topic that another node publishes and that a
//! viewer wants beside the simulation's own, today the HRV node's `hrv` (the layout's HRV
//! panel). Foxglove and Lichtblick show one connection at a time, so the process the viewer is
//! connected to carries it: the host subscribes on DDS and forwards each message to the live
//! view, logged at its stamp.
//!
//! A forwarded message is the one DDS delivered, serialized again by this program's CDR writer
//! (little-endian, as the node's own topics): the same values, and the same bytes whenever the
//! publisher wrote little-endian CDR without trailing padding, as this program's `hrv` node
//! does.

use ros2_client::{Name, Node};

use crate::interfaces::{Header, HrvMetrics, RosInterface};
use crate::live_view::LiveView;
use crate::ports::TopicQos;

use super::host::{create_err, CreateError};

/// A message whose stamp is its log time in the live view.
pub trait Stamped {
    /// Its header.
    fn header(&self) -> &Header;
}

impl Stamped for HrvMetrics {
    fn header(&self) -> &Header {
        &self.header
    }
}

/// Subscribes `node` to `topic` (type `T`, QoS `qos`) and forwards every message to `view`
/// on a channel of the same name, from a tokio task. Must be called inside a tokio runtime,
/// before `node`'s spinner starts.
pub fn forward<T: RosInterface + Stamped + Sync>(
    view: &LiveView,
    node: &mut Node,
    topic: &str,
    qos: TopicQos,
) -> Result<(), CreateError> {
    let channel = view
        .channels()
        .channel_of::<T>(topic)
        .map_err(create_err(topic))?;
    let profile = qos.profile(ros2_client::qos::WhenFull::DEFAULT);
    let ros_topic = node
        .create_topic(
            &Name::parse(topic).map_err(create_err(topic))?,
            T::TYPE.message_type_name(),
            &profile,
        )
        .map_err(create_err(topic))?;
    let subscription = node
        .create_subscription::<T>(&ros_topic, Some(profile))
        .map_err(create_err(topic))?;
    let name = topic.to_string();
    tokio::spawn(async move {
        loop {
            match subscription.async_take().await {
                Ok((message, _info)) => {
                    let stamp_ns = message.header().stamp.to_nanos().max(0) as u64;
                    if let Err(e) = channel.log(&message, stamp_ns) {
                        log::warn!("live view: {name} not forwarded: {e}");
                    }
                }
                Err(e) => log::warn!("live view: {name} not read: {e:?}"),
            }
        }
    });
    Ok(())
}

/// The HRV node's `hrv` for the patient whose topics resolve by `resolve` (its namespace and
/// remapping), forwarded to `view`.
pub fn forward_hrv(
    view: &LiveView,
    node: &mut Node,
    resolve: impl Fn(&str) -> String,
) -> Result<(), CreateError> {
    forward::<HrvMetrics>(view, node, &resolve("hrv"), super::qos::HRV)
}
