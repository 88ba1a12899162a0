//! The ROS 2 adapter: the real-time nodes on ros2-client + RustDDS + tokio.
//!
//! Every node runs on the [`host::Host`]: one DDS participant per process, the watch on its
//! threads, shutdown and the run's figures, written once. The simulation node is a set of
//! patients (one for `sh_cardio node`, many for a ward) whose [`driver::Driver`]s a small
//! pool of simulation threads steps ([`sim_pool`]), each tick at one precise timed wait so that
//! simulated time follows wall time × `time_scale` without drift; beats are published as they
//! happen, sensor samples once per tick. Services and parameter changes (tokio tasks) become
//! commands to the pool, applied between integration steps after a check that has no side
//! effects. DDS traffic stays on loopback unless the user opts in.
//!
//! | module | owns |
//! |---|---|
//! | [`host`] | the process's participant, the DDS-thread watch, the live view (one Foxglove WebSocket server), shutdown, the parts it runs and their reports |
//! | [`live_bridge`] | topics of other nodes forwarded to the live view (the HRV node's `hrv`) |
//! | [`dds_threads`] | the participant's RustDDS threads, and the watch that stops a deaf node |
//! | [`network`] | discovery range and domain from config + `ROS_*` environment; the loopback participant |
//! | [`open_files`] | the file descriptors a ward's nodes need, and the soft limit raised to them |
//! | [`qos`] | each topic's QoS and why |
//! | [`parameters`] | the one table of the node's ROS 2 parameters: declaration, descriptors, checks, set action |
//! | [`parameter_overrides`] | `-p` and `--params-file` assignments as configuration overrides |
//! | [`parameter_services`] | the `rcl_interfaces` parameter services in the Cyclone format |
//! | [`pacer`] | the drift-free wall-time → step-count mapping |
//! | [`realtime`] | the simulation threads' waits: tick grid, optional spin and `SCHED_FIFO` |
//! | [`commands`] | the model services' requests: checks and application to the model |
//! | [`convert`] | model samples, beats and ECG blocks → wire messages |
//! | [`ecg_stream`] | a patient's live ECG: the synthesiser fed the model's beats, one block per tick |
//! | [`stats`] | jitter, lateness, drift and CPU figures of a run |
//! | [`driver`] | the [`driver::Driver`]: pacing, what to publish, status, commands; no DDS, the clock passed in |
//! | [`sim_pool`] | the simulation threads: patients on one deadline order, commands between steps |
//! | [`entities`] | topics, publishers, service servers, the parameter mirror |
//! | [`rosout`] | `/rosout` as the log port's second writer |
//! | [`sim_node`] | a patient's ROS side on the host, and [`run_node`] (`sh_cardio node`) |
//! | [`ward`] | a planned cohort run as patients on one host (`sh_cardio cohort`) |
//! | [`graph`] | the nodes other participants announce (`ros_discovery_info`): a ward's start-up check |
//! | [`hrv_node`] | the live HRV node (`sh_cardio hrv`): `heartbeat` in, `hrv` out; the ward monitor |
//!
//! The port types the driver, the recorder and replay share are in [`crate::ports`]; the
//! `node:` section is [`crate::config::node`].

pub mod commands;
pub mod convert;
pub mod dds_threads;
pub mod driver;
pub mod ecg_stream;
pub mod entities;
pub mod graph;
pub mod host;
pub mod hrv_node;
pub mod live_bridge;
pub mod network;
pub mod open_files;
pub mod pacer;
pub mod parameter_overrides;
pub mod parameter_services;
pub mod parameters;
pub mod qos;
pub mod realtime;
pub mod rosout;
pub mod sim_node;
pub mod sim_pool;
pub mod stats;
pub mod ward;

pub use crate::config::node::{
    ClockMode, NetworkRange, NodeConfig, NodeConfigError, SensorReliability, ServiceMappingName,
};
pub use sim_node::{run_node, NodeError, NodeSetup};
pub use stats::RunReport;
