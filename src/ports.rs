//! The ports between the simulation node's decisions and the adapters around it: the types
//! that the driver, the recorder, replay and the ROS adapter all name, kept below every one of
//! them so that none has to import another to talk to it (the recorder does not import the
//! ROS adapter to receive its messages, nor the driver the adapter to log).
//!
//! | module | owns |
//! |---|---|
//! | [`topic`] | [`TopicId`] (the node's topics), [`TopicInfo`] (resolved name and type), [`TopicQos`] |
//! | [`message`] | [`Outgoing`] (a published message, typed) and [`PublishedMessage`] (one publication for a recorder) |
//! | [`sink`] | [`MessageSink`], the recorder hook, with its status and errors, and [`MemorySink`] |
//! | [`outputs`] | [`Outputs`], where the driver's messages go, and [`RunningValues`] (with [`EcgSettings`]) |
//! | [`fan_in`] | [`FanIn`]: many patients' sinks into one recorder (a ward's one MCAP file) |
//! | [`tee`] | [`Tee`]: the recorder and a second consumer (the live view) behind one sink |
//! | [`logger`] | [`Logger`]: stderr plus an optional second writer (`/rosout`) |

pub mod fan_in;
pub mod logger;
pub mod message;
pub mod outputs;
pub mod sink;
pub mod tee;
pub mod topic;

pub use fan_in::{FanIn, FanInHandle};
pub use logger::{LogLevel, LogWriter, Logger};
pub use message::{Outgoing, PublishedMessage};
pub use outputs::{EcgSettings, Outputs, RunningValues, DEFAULT_ECG_BLOCK_S, ECG_BLOCK_RANGE_S};
pub use sink::{
    MemorySink, MemorySinkState, MessageSink, RecordingStatus, SinkError, StartError, StopError,
};
pub use tee::Tee;
pub use topic::{TopicId, TopicInfo, TopicQos};
