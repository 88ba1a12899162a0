//! Replay: republishes a recording's messages on their topics with their original timing
//! (scaled by a rate), and `/clock` from the recorded stamps, so that downstream nodes cannot
//! tell the replay from the live node.
//!
//! It reads MCAP written by this project and by rosbag2 (or any ROS 2 profile writer) for any
//! type: payloads are republished as the recorded CDR bytes, under the DDS type name derived
//! from the schema name (`pkg/msg/Type` → `pkg::msg::dds_::Type_`), with the recorded QoS.
//!
//! ## Layout
//! | module | owns |
//! |---|---|
//! | [`recording`] | loading a file: channels (topic, type, QoS) and messages in log-time order |
//! | [`schedule`] | the pure timing rule: when each message is due for a given rate, across loops |
//! | [`raw`] | [`raw::RawCdr`], a payload that serializes to exactly its recorded CDR body |
//! | [`player`] | the ROS side: publishers on the host's participant, the timed loop, `/clock`; [`run`] hosts it |

pub mod player;
pub mod raw;
pub mod recording;
pub mod schedule;

pub use player::{play, run, PlayReport, ReplayOptions};
pub use recording::{load, Recording, ReplayChannel};

/// Replay rates accepted (speed relative to the recording). At the slowest, a recording's
/// whole span of u64 nanoseconds stretched by 1000 still fits a [`std::time::Duration`]; at
/// the fastest every message of a real recording is due at once anyway.
pub const RATE_RANGE: (f64, f64) = (1e-3, 1e6);

/// Why a replay could not run.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    /// The file could not be read as MCAP.
    #[error("reading {path}: {reason}")]
    Read {
        path: std::path::PathBuf,
        reason: String,
    },
    /// The rate is outside [`RATE_RANGE`] (or not a number).
    #[error("replay rate {0}: expected a number in {min} ..= {max} (1 = recorded speed)", min = RATE_RANGE.0, max = RATE_RANGE.1)]
    BadRate(f64),
    /// No message of the file is on a selected, replayable topic.
    #[error("nothing to replay in {path}: {reason}")]
    Empty {
        path: std::path::PathBuf,
        reason: String,
    },
    /// Creating a ROS entity failed.
    #[error("creating {what}")]
    Ros {
        what: String,
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The participant's threads ended: nothing could be published any more, so the replay
    /// stopped. Run it again.
    #[error("replay stopped")]
    Deaf(#[from] crate::ros::dds_threads::DdsThreadsDied),
    /// The replay task ended without a report (it panicked; the message is on stderr).
    #[error("the replay task stopped unexpectedly")]
    Stopped,
}
