//! The upstream ROS 2 types the `sh_cardio_msgs` interfaces use: `builtin_interfaces/Time`,
//! `std_msgs/Header` and `rosgraph_msgs/Clock` (for `/clock`). Mirrors of the upstream `.msg`
//! files, which are embedded (in `upstream/`) so the MCAP schema can carry them.

use serde::{Deserialize, Serialize};

use super::{Dependency, RosInterface, TypeName};

/// `builtin_interfaces/Time`: a point on the ROS time line as seconds + nanoseconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Time {
    /// Whole seconds [s] (since the Unix epoch for wall/ROS time).
    pub sec: i32,
    /// Sub-second part [ns], in `0..1_000_000_000`.
    pub nanosec: u32,
}

impl Time {
    /// Converts nanoseconds since the epoch; saturates at the `i32` seconds range.
    pub fn from_nanos(nanos: i64) -> Time {
        let sec = nanos.div_euclid(1_000_000_000);
        let nanosec = nanos.rem_euclid(1_000_000_000) as u32;
        match i32::try_from(sec) {
            Ok(sec) => Time { sec, nanosec },
            Err(_) if sec < 0 => Time {
                sec: i32::MIN,
                nanosec: 0,
            },
            Err(_) => Time {
                sec: i32::MAX,
                nanosec: 999_999_999,
            },
        }
    }

    /// Nanoseconds since the epoch.
    pub fn to_nanos(self) -> i64 {
        i64::from(self.sec) * 1_000_000_000 + i64::from(self.nanosec)
    }
}

/// `std_msgs/Header`: stamp and coordinate frame of stamped data.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// When the data was valid (here: the simulated instant, on ROS time).
    pub stamp: Time,
    /// Coordinate frame; the node leaves it empty (its data has no geometry).
    pub frame_id: String,
}

/// `rosgraph_msgs/Clock`: the current ROS time, published on `/clock` for `use_sim_time` peers.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Clock {
    /// The current simulated ROS time.
    pub clock: Time,
}

impl ros2_client::Message for Time {}
impl ros2_client::Message for Header {}
impl ros2_client::Message for Clock {}

impl RosInterface for Time {
    const TYPE: TypeName = TypeName::msg("builtin_interfaces", "Time");
    const DEPENDENCIES: &'static [Dependency] = &[];
    const DEFINITION: &'static str = include_str!("upstream/builtin_interfaces_Time.msg");
}

impl RosInterface for Header {
    const TYPE: TypeName = TypeName::msg("std_msgs", "Header");
    const DEPENDENCIES: &'static [Dependency] = &[Dependency::of::<Time>()];
    const DEFINITION: &'static str = include_str!("upstream/std_msgs_Header.msg");
}

impl RosInterface for Clock {
    const TYPE: TypeName = TypeName::msg("rosgraph_msgs", "Clock");
    const DEPENDENCIES: &'static [Dependency] = &[Dependency::of::<Time>()];
    const DEFINITION: &'static str = include_str!("upstream/rosgraph_msgs_Clock.msg");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_round_trips_through_nanoseconds_including_negative_values() {
        for nanos in [0, 1, 999_999_999, 1_700_000_000_123_456_789, -1_700_000_000] {
            assert_eq!(Time::from_nanos(nanos).to_nanos(), nanos);
        }
        assert_eq!(
            Time::from_nanos(-1_700_000_000),
            Time {
                sec: -2,
                nanosec: 300_000_000
            }
        );
    }
}
