//! Where the live view listens: a TCP port (0 = no live view) on one address, loopback unless
//! the configuration says the node's data may leave this machine.
//!
//! The check has no side effects; it runs with the rest of the configuration, so a bad address
//! stops start-up before anything is created.

use std::net::{IpAddr, SocketAddr};

/// The address the live view binds when none is given: this machine only.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1";

/// Where the live view's WebSocket server listens.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiveViewBind {
    /// The address to bind (loopback unless opened explicitly).
    pub address: IpAddr,
    /// The TCP port (1 ..= 65535).
    pub port: u16,
}

/// A live-view setting that cannot be used. The texts name the configuration key; the caller
/// adds the section (`node.`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum BindError {
    /// The address is not an IP address (a host name is not resolved: the address decides
    /// who can connect, so it is given exactly).
    #[error(
        "foxglove_address = `{value}` is not an IP address ({reason}); expected e.g. 127.0.0.1 \
         or ::1"
    )]
    NotAnAddress {
        /// The text given.
        value: String,
        /// The parser's reason.
        reason: String,
    },
    /// A non-loopback address while the node's traffic is kept on this machine: the live view
    /// would serve the simulated patients to the network.
    #[error(
        "foxglove_address = {address} is not a loopback address: the live view would be \
         reachable from other machines; bind 127.0.0.1 (or ::1), or allow it explicitly with \
         network: subnet"
    )]
    NotLoopback {
        /// The address given.
        address: IpAddr,
    },
}

impl BindError {
    /// The configuration key the error is about.
    pub fn field(&self) -> &'static str {
        "foxglove_address"
    }
}

impl LiveViewBind {
    /// The live view `port` and `address` ask for: `None` when `port` is 0 (off). `address` is
    /// checked even then, so that a mistake is found when it is written, not when the view is
    /// first switched on. A non-loopback address needs `allow_remote`.
    pub fn from_settings(
        port: u16,
        address: &str,
        allow_remote: bool,
    ) -> Result<Option<LiveViewBind>, BindError> {
        let parsed: IpAddr = address
            .trim()
            .parse()
            .map_err(|e: std::net::AddrParseError| BindError::NotAnAddress {
                value: address.to_string(),
                reason: e.to_string(),
            })?;
        if !parsed.is_loopback() && !allow_remote {
            return Err(BindError::NotLoopback { address: parsed });
        }
        Ok((port != 0).then_some(LiveViewBind {
            address: parsed,
            port,
        }))
    }

    /// As a socket address.
    pub fn socket_addr(&self) -> SocketAddr {
        SocketAddr::new(self.address, self.port)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn port_zero_is_no_live_view_and_loopback_is_the_default() {
        assert_eq!(
            LiveViewBind::from_settings(0, DEFAULT_ADDRESS, false),
            Ok(None)
        );
        let bind = LiveViewBind::from_settings(8765, DEFAULT_ADDRESS, false)
            .unwrap()
            .unwrap();
        assert_eq!(bind.socket_addr().to_string(), "127.0.0.1:8765");
        let v6 = LiveViewBind::from_settings(8765, "::1", false)
            .unwrap()
            .unwrap();
        assert_eq!(v6.socket_addr().to_string(), "[::1]:8765");
    }

    #[test]
    fn a_non_loopback_address_needs_the_network_opened() {
        let err = LiveViewBind::from_settings(8765, "0.0.0.0", false).unwrap_err();
        assert!(matches!(err, BindError::NotLoopback { .. }), "{err}");
        assert!(err.to_string().contains("network: subnet"), "{err}");
        // Checked even while the view is off.
        assert!(LiveViewBind::from_settings(0, "0.0.0.0", false).is_err());
        let open = LiveViewBind::from_settings(8765, "0.0.0.0", true).unwrap();
        assert_eq!(open.map(|b| b.port), Some(8765));
    }

    #[test]
    fn a_host_name_is_not_an_address() {
        let err = LiveViewBind::from_settings(8765, "localhost", false).unwrap_err();
        assert_eq!(err.field(), "foxglove_address");
        assert!(
            err.to_string()
                .starts_with("foxglove_address = `localhost` is not an IP address"),
            "{err}"
        );
    }
}
