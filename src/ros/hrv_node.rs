//! The live HRV node (`sh_cardio hrv`): subscribes `heartbeat`, keeps a sliding window of
//! beats, and publishes the HRV panel on `hrv` (`sh_cardio_msgs/msg/HrvMetrics`) every
//! `update_period_s` of the source's time and on request (service `compute_hrv`).
//!
//! Both names are relative, so the node's namespace (`--namespace`, `-r __ns:=/patient_a`) or a
//! remap (`-r heartbeat:=/patient_a/heartbeat`) selects the patient. Heartbeats are read on a
//! tokio task that only moves them onto a channel; the window and the analysis run on a
//! thread of their own, so a slow update never holds up reading DDS, and a burst of beats
//! waits in the channel instead of the subscription's history.
//!
//! | module | owns |
//! |---|---|
//! | [`settings`] | the analysis settings and their ROS parameters: one table, one check |
//! | [`config`] | `config/hrv.yaml` and the command-line overrides over it |
//! | [`driver`] | the pure part: beats in, a message out when due (source time) |
//! | [`live_window`] | the window the node uses: [`crate::hrv::window::BeatWindow`] cut to `window_s` |
//! | [`message`] | an analysis result as the wire message's metric fields and `not_computed` |
//! | [`summary`] | the ward monitor's picture of every patient: regimes, refusals, `/hrv_summary` |
//! | [`runner`] | ROS entities, the heartbeat reader, the driver thread: [`run_hrv_node`], and the ward monitor [`run_hrv_ward`] |

pub mod config;
pub mod driver;
pub mod live_window;
pub mod message;
pub mod panel;
pub mod runner;
pub mod settings;
pub mod summary;

pub use runner::{
    run_hrv_node, run_hrv_ward, HrvNodeError, HrvNodeSetup, HrvRunReport, HrvWard, HrvWardReport,
};
