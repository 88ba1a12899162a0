//! The ROS 2 adapter: the real-time node on ros2-client + RustDDS + tokio.
//!
//! The node owns one [`crate::model::Simulation`] on a simulation thread of its own, which
//! waits for each tick with one precise timed wait so that simulated time follows wall time ×
//! `time_scale` without drift; beats are published as they happen, sensor samples once per
//! tick. Services and parameter changes (tokio tasks) become commands on a channel into that
//! thread, applied between integration steps after a check that has no side effects. DDS
//! traffic stays on loopback unless the user opts in.
//!
//! | module | owns |
//! |---|---|
//! | [`node_config`] | the `node:` config section ([`NodeConfig`]) and its validation |
//! | [`dds_threads`] | the participant's RustDDS threads, and the watch that stops a deaf node |
//! | [`network`] | discovery range and domain from config + `ROS_*` environment; the loopback participant |
//! | [`qos`] | each topic's QoS and why |
//! | [`parameters`] | the one table of the node's ROS 2 parameters: declaration, descriptors, checks, set action |
//! | [`parameter_services`] | the `rcl_interfaces` parameter services in the Cyclone format |
//! | [`pacer`] | the drift-free wall-time → step-count mapping |
//! | [`ros_args`] | `--ros-args`: remapping, `-p`, `--params-file`, log level |
//! | [`realtime`] | the simulation thread's waits: tick grid, optional spin and `SCHED_FIFO` |
//! | [`commands`] | the model services' requests: checks and application to the model |
//! | [`convert`] | model samples and beats → wire messages |
//! | [`sink`] | the [`MessageSink`] hook for the recorder (every published message, typed) |
//! | [`stats`] | jitter, lateness, drift and CPU figures of a run |
//! | [`driver`] | the [`driver::Driver`]: pacing, what to publish, status, commands; no DDS, the clock passed in |
//! | [`entities`] | topics, publishers, service servers, `/rosout` logger, the parameter mirror |
//! | [`runner`] | orchestration: participant, node, entities, the simulation thread: [`run_node`] |
//! | [`hrv_node`] | the live HRV node (`sh_cardio hrv`): `heartbeat` in, `hrv` out |

pub mod commands;
pub mod convert;
pub mod dds_threads;
pub mod driver;
pub mod entities;
pub mod hrv_node;
pub mod network;
pub mod node_config;
pub mod pacer;
pub mod parameter_services;
pub mod parameters;
pub mod qos;
pub mod realtime;
pub mod ros_args;
pub mod runner;
pub mod sink;
pub mod stats;

pub use node_config::{
    ClockMode, NetworkRange, NodeConfig, NodeConfigError, SensorReliability, ServiceMappingName,
};
pub use runner::{run_node, NodeError, NodeSetup};
pub use sink::{
    MemorySink, MessageSink, Outgoing, PublishedMessage, RecordingStatus, StartError, StopError,
    TopicInfo,
};
pub use stats::RunReport;
