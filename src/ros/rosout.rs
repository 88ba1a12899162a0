//! `/rosout` as the log port's second writer: a [`Logger`] for a ros2-client node.

use std::sync::Arc;

use ros2_client::ros2::LogLevel as RosLevel;
use ros2_client::Node;

use crate::ports::{LogLevel, LogWriter, Logger};

/// Writes log lines to `/rosout` through the node's logging handle.
struct Rosout(ros2_client::NodeLoggingHandle);

impl LogWriter for Rosout {
    fn write(&self, level: LogLevel, text: &str) {
        let level = match level {
            LogLevel::Debug => RosLevel::Debug,
            LogLevel::Info => RosLevel::Info,
            LogLevel::Warn => RosLevel::Warn,
            LogLevel::Error => RosLevel::Error,
        };
        ros2_client::rosout!(self.0, level, "{}", text);
    }
}

/// A logger for `node`: stderr, and `/rosout` too when `rosout` is on.
pub fn node_logger(node: &Node, rosout: bool) -> Logger {
    if rosout {
        Logger::with_writer(Arc::new(Rosout(node.logging_handle())))
    } else {
        Logger::default()
    }
}
