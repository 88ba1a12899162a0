//! [`LiveView`]: the process's one Foxglove WebSocket server, on a Foxglove SDK context of its
//! own (not the SDK's global one, so that nothing else in the process can log into it), and
//! [`LiveChannel`], one topic on it.

use std::net::SocketAddr;
use std::sync::Arc;

use foxglove::{
    Context, FoxgloveError, PartialMetadata, RawChannel, Schema, WebSocketServerHandle,
};

use crate::interfaces::{to_cdr, CdrError, RosInterface, SchemaInfo};

use super::bind::LiveViewBind;

/// The WebSocket subprotocols the server accepts (the Foxglove SDK 0.30 handshake; it picks the
/// newest one a client offers). `foxglove.websocket.v1`, the subprotocol of the older
/// `ws-protocol` servers, is refused.
pub const SUBPROTOCOLS: [&str; 2] = ["foxglove.sdk.v1", "foxglove.sdk.v1.1"];

/// Why the live view could not start or take a channel. Nothing was served.
#[derive(Debug, thiserror::Error)]
pub enum LiveViewError {
    /// The address could not be bound: the port is taken, the address is not on this machine,
    /// or a port below 1024 without the privilege. Choose another port or address.
    #[error("cannot serve the live view on {address}")]
    Bind {
        /// What was asked for.
        address: SocketAddr,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
    /// The Foxglove SDK refused to start the server (not a bind failure).
    #[error("cannot start the live view on {address}")]
    Start {
        /// What was asked for.
        address: SocketAddr,
        /// The SDK's reason.
        #[source]
        source: FoxgloveError,
    },
    /// The SDK refused a channel.
    #[error("cannot create the live view channel {topic}")]
    Channel {
        /// The topic.
        topic: String,
        /// The SDK's reason.
        #[source]
        source: FoxgloveError,
    },
}

/// The running server.
pub struct LiveView {
    channels: ChannelFactory,
    server: WebSocketServerHandle,
    local: SocketAddr,
}

/// Makes channels on a live view; cheap to clone, so sinks keep one after start-up.
#[derive(Clone)]
pub struct ChannelFactory {
    context: Arc<Context>,
}

impl std::fmt::Debug for LiveView {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveView")
            .field("local", &self.local)
            .finish_non_exhaustive()
    }
}

impl LiveView {
    /// Binds `bind` and serves, on the current tokio runtime, as `name` (what a viewer shows
    /// for the connection). Must be called inside a tokio runtime.
    pub async fn start(bind: LiveViewBind, name: &str) -> Result<LiveView, LiveViewError> {
        let address = bind.socket_addr();
        let context = Context::new();
        // `bind` takes a host text that the SDK joins with ":port": an IPv6 address needs
        // its brackets there.
        let host = match bind.address {
            std::net::IpAddr::V4(v4) => v4.to_string(),
            std::net::IpAddr::V6(v6) => format!("[{v6}]"),
        };
        let server = context
            .websocket_server()
            .name(name)
            .bind(host, bind.port)
            .start()
            .await
            .map_err(|e| match e {
                FoxgloveError::Bind(source) => LiveViewError::Bind { address, source },
                source => LiveViewError::Start { address, source },
            })?;
        let local = SocketAddr::new(bind.address, server.port());
        Ok(LiveView {
            channels: ChannelFactory { context },
            server,
            local,
        })
    }

    /// The address served.
    pub fn local_addr(&self) -> SocketAddr {
        self.local
    }

    /// The URL a viewer opens, `ws://127.0.0.1:8765`.
    pub fn url(&self) -> String {
        format!("ws://{}", self.local)
    }

    /// Where this view's channels are made.
    pub fn channels(&self) -> ChannelFactory {
        self.channels.clone()
    }

    /// Disconnects every client and waits for the server's tasks to end.
    pub async fn stop(self) {
        self.server.stop().wait().await;
    }
}

impl ChannelFactory {
    /// A channel for `topic` carrying `schema`'s type as CDR. A topic is advertised to every
    /// client at once, and to each client that connects later.
    pub fn channel(&self, topic: &str, schema: &SchemaInfo) -> Result<LiveChannel, LiveViewError> {
        self.channel_with_schema(
            topic,
            &schema.ros_name,
            "ros2msg",
            schema.ros2msg.clone().into_bytes(),
        )
    }

    /// A CDR channel for `topic` with the schema given as a recording holds it (name,
    /// encoding, data): what a replay serves.
    pub fn channel_with_schema(
        &self,
        topic: &str,
        schema_name: &str,
        schema_encoding: &str,
        schema_data: Vec<u8>,
    ) -> Result<LiveChannel, LiveViewError> {
        self.raw_channel(
            topic,
            "cdr",
            Schema::new(schema_name, schema_encoding, schema_data),
        )
    }

    /// A JSON channel for `topic` whose messages follow the JSON Schema `json_schema` (named
    /// `schema_name`): for what the live view adds beside the ROS topics (the ECG trace).
    pub fn json_channel(
        &self,
        topic: &str,
        schema_name: &str,
        json_schema: Vec<u8>,
    ) -> Result<LiveChannel, LiveViewError> {
        self.raw_channel(
            topic,
            "json",
            Schema::new(schema_name, "jsonschema", json_schema),
        )
    }

    fn raw_channel(
        &self,
        topic: &str,
        message_encoding: &str,
        schema: Schema,
    ) -> Result<LiveChannel, LiveViewError> {
        let raw = self
            .context
            .channel_builder(topic)
            .message_encoding(message_encoding)
            .schema(schema)
            .build_raw()
            .map_err(|source| LiveViewError::Channel {
                topic: topic.to_string(),
                source,
            })?;
        Ok(LiveChannel { raw })
    }

    /// A channel for `topic` of type `T`.
    pub fn channel_of<T: RosInterface>(&self, topic: &str) -> Result<LiveChannel, LiveViewError> {
        self.channel(topic, &SchemaInfo::of::<T>())
    }
}

/// One topic of the live view.
#[derive(Clone)]
pub struct LiveChannel {
    raw: Arc<RawChannel>,
}

impl LiveChannel {
    /// Whether a client is subscribed (a lock-free `ArcSwap` load in the SDK): serialize only
    /// then.
    pub fn is_watched(&self) -> bool {
        self.raw.has_sinks()
    }

    /// The topic.
    pub fn topic(&self) -> &str {
        self.raw.topic()
    }

    /// Sends `cdr` (a complete CDR payload with its encapsulation header) to the subscribed
    /// clients, logged at `log_time_ns` (ns since the Unix epoch: the message's stamp). Never
    /// waits: a client whose queue is full loses its oldest queued message.
    pub fn log_cdr(&self, cdr: &[u8], log_time_ns: u64) {
        self.log_bytes(cdr, log_time_ns);
    }

    /// Sends one message of the channel's encoding, as [`Self::log_cdr`] does.
    pub fn log_bytes(&self, message: &[u8], log_time_ns: u64) {
        self.raw
            .log_with_meta(message, PartialMetadata::with_log_time(log_time_ns));
    }

    /// Serializes `message` to CDR and sends it, when a client is subscribed.
    pub fn log<T: serde::Serialize>(&self, message: &T, log_time_ns: u64) -> Result<(), CdrError> {
        if self.is_watched() {
            self.log_cdr(&to_cdr(message)?, log_time_ns);
        }
        Ok(())
    }
}
