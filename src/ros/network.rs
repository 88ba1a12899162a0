//! Where the node's DDS traffic may go, and the participant built accordingly.
//!
//! Default: loopback only (simulated patient data stays on the machine). The participant is
//! built with RustDDS `DomainParticipantBuilder::new(domain).with_only_networks([127.0.0.1])`,
//! so only the loopback interface is used for multicast and only loopback locators are
//! advertised; same-host peers are found through RustDDS's unicast SPDP announcements to
//! `127.0.0.1` (participant ids 0-11). ros2-client's own `Context::new()` would multicast on
//! every interface, which is why it is not used. `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` or
//! `network: subnet` opens it to the LAN; `ROS_LOCALHOST_ONLY=1` and
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` (or `OFF`) keep it closed whatever the config says.

use std::net::Ipv4Addr;

use super::dds_threads::{self, DdsThreads};
use crate::config::node::{NetworkRange, NodeConfig};

/// Environment variables this module reads (for docs and tests).
pub const ENV_DOMAIN_ID: &str = "ROS_DOMAIN_ID";
/// See [`ENV_DOMAIN_ID`].
pub const ENV_DISCOVERY_RANGE: &str = "ROS_AUTOMATIC_DISCOVERY_RANGE";
/// See [`ENV_DOMAIN_ID`].
pub const ENV_LOCALHOST_ONLY: &str = "ROS_LOCALHOST_ONLY";

/// Where discovery and data go, and why.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct NetworkChoice {
    /// The range in force.
    pub range: NetworkRange,
    /// The DDS domain.
    pub domain_id: u16,
    /// One line for the log: which setting decided.
    pub reason: String,
}

/// Why the network environment could not be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum NetworkError {
    /// `ROS_DOMAIN_ID` is not a number in 0 ..= 232.
    #[error("ROS_DOMAIN_ID = `{value}` is not a domain id: allowed 0 ..= 232")]
    BadDomainId {
        /// The variable's value.
        value: String,
    },
    /// `ROS_AUTOMATIC_DISCOVERY_RANGE` has a value ROS 2 does not define.
    #[error("ROS_AUTOMATIC_DISCOVERY_RANGE = `{value}`: expected SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT")]
    BadDiscoveryRange {
        /// The variable's value.
        value: String,
    },
    /// RustDDS could not create the participant (ports in use, no loopback, ...).
    #[error("cannot create the DDS participant on domain {domain_id}: {reason}")]
    Participant {
        /// Domain.
        domain_id: u16,
        /// RustDDS's error text.
        reason: String,
    },
}

/// Decides range and domain from the config and an environment lookup (pure; `env` is
/// `std::env::var` in the node, a map in tests).
pub fn choose_network(
    config: &NodeConfig,
    env: impl Fn(&str) -> Option<String>,
) -> Result<NetworkChoice, NetworkError> {
    let domain_id = match config.domain_id {
        Some(domain) => domain,
        None => match env(ENV_DOMAIN_ID).filter(|v| !v.trim().is_empty()) {
            Some(value) => match value.trim().parse::<u16>() {
                Ok(domain) if domain <= 232 => domain,
                _ => return Err(NetworkError::BadDomainId { value }),
            },
            None => 0,
        },
    };
    let localhost_only = env(ENV_LOCALHOST_ONLY).is_some_and(|v| v.trim() == "1");
    let range_env = env(ENV_DISCOVERY_RANGE).map(|v| v.trim().to_ascii_uppercase());
    let (range, reason) = match range_env.as_deref() {
        Some("LOCALHOST") | Some("OFF") => (
            NetworkRange::Localhost,
            format!(
                "{ENV_DISCOVERY_RANGE}={}",
                range_env.as_deref().unwrap_or("")
            ),
        ),
        _ if localhost_only => (NetworkRange::Localhost, format!("{ENV_LOCALHOST_ONLY}=1")),
        Some("SUBNET") => (
            NetworkRange::Subnet,
            format!("{ENV_DISCOVERY_RANGE}=SUBNET"),
        ),
        None | Some("") | Some("SYSTEM_DEFAULT") => (
            config.network,
            format!("config node.network = {:?}", config.network).to_lowercase(),
        ),
        Some(other) => {
            return Err(NetworkError::BadDiscoveryRange {
                value: other.to_string(),
            })
        }
    };
    Ok(NetworkChoice {
        range,
        domain_id,
        reason,
    })
}

/// Builds the DDS participant for `choice`.
pub fn build_participant(
    choice: &NetworkChoice,
) -> Result<rustdds::DomainParticipant, NetworkError> {
    let builder = rustdds::DomainParticipantBuilder::new(choice.domain_id);
    let builder = match choice.range {
        NetworkRange::Localhost => builder.with_only_networks([Ipv4Addr::LOCALHOST]),
        NetworkRange::Subnet => builder,
    };
    builder.build().map_err(|e| NetworkError::Participant {
        domain_id: choice.domain_id,
        reason: e.to_string(),
    })
}

/// A ros2-client context on a participant built by [`build_participant`].
pub fn build_context(choice: &NetworkChoice) -> Result<ros2_client::Context, NetworkError> {
    build_watched_context(choice).map(|(context, _)| context)
}

/// [`build_context`], with the participant's threads for [`super::dds_threads::watch`].
pub fn build_watched_context(
    choice: &NetworkChoice,
) -> Result<(ros2_client::Context, DdsThreads), NetworkError> {
    let (participant, threads) = dds_threads::spawned_by(|| build_participant(choice));
    let context = ros2_client::Context::from_domain_participant(participant?).map_err(|e| {
        NetworkError::Participant {
            domain_id: choice.domain_id,
            reason: e.to_string(),
        }
    })?;
    Ok((context, threads))
}

/// A loopback-only context on `domain_id`, ignoring the environment (for tests and tools
/// talking to a local node).
pub fn loopback_context(domain_id: u16) -> Result<ros2_client::Context, NetworkError> {
    build_context(&NetworkChoice {
        range: NetworkRange::Localhost,
        domain_id,
        reason: "loopback context".into(),
    })
}

#[cfg(test)]
mod tests {
    use std::collections::HashMap;

    use super::*;

    fn choose(config: &NodeConfig, vars: &[(&str, &str)]) -> Result<NetworkChoice, NetworkError> {
        let vars: HashMap<String, String> = vars
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect();
        choose_network(config, |name| vars.get(name).cloned())
    }

    #[test]
    fn without_environment_the_default_is_localhost_on_domain_0() {
        let choice = choose(&NodeConfig::default(), &[]).unwrap();
        assert_eq!(choice.range, NetworkRange::Localhost);
        assert_eq!(choice.domain_id, 0);
    }

    #[test]
    fn subnet_is_opened_by_environment_or_config() {
        let choice = choose(&NodeConfig::default(), &[(ENV_DISCOVERY_RANGE, "SUBNET")]).unwrap();
        assert_eq!(choice.range, NetworkRange::Subnet);
        let config = NodeConfig {
            network: NetworkRange::Subnet,
            ..NodeConfig::default()
        };
        assert_eq!(choose(&config, &[]).unwrap().range, NetworkRange::Subnet);
    }

    #[test]
    fn localhost_settings_in_the_environment_win_over_the_config() {
        let config = NodeConfig {
            network: NetworkRange::Subnet,
            ..NodeConfig::default()
        };
        for vars in [
            &[(ENV_LOCALHOST_ONLY, "1")][..],
            &[(ENV_DISCOVERY_RANGE, "LOCALHOST")][..],
            &[(ENV_DISCOVERY_RANGE, "OFF")][..],
            &[(ENV_DISCOVERY_RANGE, "SUBNET"), (ENV_LOCALHOST_ONLY, "1")][..],
        ] {
            assert_eq!(
                choose(&config, vars).unwrap().range,
                NetworkRange::Localhost,
                "{vars:?}"
            );
        }
    }

    #[test]
    fn the_domain_comes_from_config_then_environment() {
        assert_eq!(
            choose(&NodeConfig::default(), &[(ENV_DOMAIN_ID, "42")])
                .unwrap()
                .domain_id,
            42
        );
        let config = NodeConfig {
            domain_id: Some(7),
            ..NodeConfig::default()
        };
        assert_eq!(
            choose(&config, &[(ENV_DOMAIN_ID, "42")]).unwrap().domain_id,
            7
        );
        assert_eq!(
            choose(&NodeConfig::default(), &[(ENV_DOMAIN_ID, "300")]),
            Err(NetworkError::BadDomainId {
                value: "300".into()
            })
        );
    }

    #[test]
    fn an_unknown_discovery_range_is_an_error() {
        assert!(matches!(
            choose(
                &NodeConfig::default(),
                &[(ENV_DISCOVERY_RANGE, "EVERYWHERE")]
            ),
            Err(NetworkError::BadDiscoveryRange { .. })
        ));
    }
}
