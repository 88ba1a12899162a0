//! The live view: the node's topics served over the Foxglove WebSocket protocol, so that
//! Foxglove or Lichtblick can show the ECG, the pressure and the heart rate as they happen
//! without a ROS installation (docs/LIVEVIEW.md).
//!
//! Each topic becomes a channel with message encoding `cdr` and a `ros2msg` schema: the same
//! CDR bytes (with their encapsulation header) that DDS carries and the same concatenated
//! definition that the MCAP recorder embeds, so a viewer decodes them as it decodes a ROS 2
//! recording. A message's log time is its stamp on ROS time (the sample's simulated instant),
//! which is what the viewer's time axis then shows. Beside them, each `ecg` topic has a JSON
//! channel `<topic>/trace` with one message per sample ([`trace`]), for the ECG strip.
//!
//! Publishing never waits: a message is serialized only while some client is subscribed to its
//! channel, and the Foxglove SDK hands it to each client's bounded queue with a `try_send`,
//! dropping that client's oldest queued message when its queue is full (a slow viewer loses
//! frames; the simulation thread never blocks on it).
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`bind`] | where the server listens ([`LiveViewBind`]), from the `foxglove_port` and `foxglove_address` settings, loopback unless the user opens it |
//! | [`server`] | [`LiveView`]: one Foxglove WebSocket server per process and its channels ([`LiveChannel`]) |
//! | [`sink`] | [`LiveViewSink`]: the node's [`crate::ports::MessageSink`] into the live view, beside the recorder |
//! | [`trace`] | [`EcgTrace`]: each `ecg` topic again as one JSON message per sample (`<topic>/trace`), so a Plot panel draws the full-rate ECG |

pub mod bind;
pub mod server;
pub mod sink;
pub mod trace;

pub use bind::{BindError, LiveViewBind, DEFAULT_ADDRESS};
pub use server::{ChannelFactory, LiveChannel, LiveView, LiveViewError, SUBPROTOCOLS};
pub use sink::LiveViewSink;
pub use trace::{trace_topic, EcgTrace};
