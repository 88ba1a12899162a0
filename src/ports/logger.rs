//! The log port: every line goes to stderr (through `log`) and, when the node has one, to a
//! second writer (`/rosout` in the ROS adapter). The driver logs through it without knowing
//! ROS; a ward gives each patient's logger its namespace, so stderr says whose line it is.

use std::sync::Arc;

/// Severity of a line, as ROS 2's `rcl_interfaces/msg/Log` levels (debug to error).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogLevel {
    /// Details for debugging.
    Debug,
    /// Normal operation.
    Info,
    /// Something was refused or degraded; the node goes on.
    Warn,
    /// Something failed.
    Error,
}

/// A second destination of log lines (the adapter's `/rosout` publisher).
pub trait LogWriter: Send + Sync {
    /// Writes `text` at `level`. Must not block for long: it runs on the simulation thread.
    fn write(&self, level: LogLevel, text: &str);
}

/// Logs to stderr (through `log`) and to an optional [`LogWriter`].
#[derive(Clone, Default)]
pub struct Logger {
    writer: Option<Arc<dyn LogWriter>>,
    /// Put before each stderr line (a ward's patient namespace); the writer gets the bare
    /// text, because `/rosout` already names the node.
    prefix: Option<Arc<str>>,
}

impl std::fmt::Debug for Logger {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Logger")
            .field("writer", &self.writer.is_some())
            .field("prefix", &self.prefix)
            .finish()
    }
}

impl Logger {
    /// Also to `writer`.
    pub fn with_writer(writer: Arc<dyn LogWriter>) -> Logger {
        Logger {
            writer: Some(writer),
            prefix: None,
        }
    }

    /// The same logger, its stderr lines starting with `[prefix] `.
    pub fn prefixed(mut self, prefix: &str) -> Logger {
        self.prefix = Some(Arc::from(prefix));
        self
    }

    /// Logs `text` at `level`.
    pub fn log(&self, level: LogLevel, text: &str) {
        let line = match &self.prefix {
            Some(prefix) => format!("[{prefix}] {text}"),
            None => text.to_string(),
        };
        match level {
            LogLevel::Error => log::error!("{line}"),
            LogLevel::Warn => log::warn!("{line}"),
            LogLevel::Info => log::info!("{line}"),
            LogLevel::Debug => log::debug!("{line}"),
        }
        if let Some(writer) = &self.writer {
            writer.write(level, text);
        }
    }
    /// At info.
    pub fn info(&self, text: &str) {
        self.log(LogLevel::Info, text);
    }
    /// At warn.
    pub fn warn(&self, text: &str) {
        self.log(LogLevel::Warn, text);
    }
    /// At error.
    pub fn error(&self, text: &str) {
        self.log(LogLevel::Error, text);
    }
}
