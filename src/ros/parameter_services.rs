//! The six `rcl_interfaces` parameter services (`get_parameters`, `get_parameter_types`,
//! `set_parameters`, `set_parameters_atomically`, `list_parameters`, `describe_parameters`) in
//! the rmw_cyclonedds request/reply format.
//!
//! Why: ros2-client serves them itself, but only in the Enhanced (Fast DDS) format, so with
//! `service_mapping: cyclonedds` `ros2 param` from an rmw_cyclonedds peer found no parameter
//! services it could talk to. With that mapping the node turns ros2-client's own off and serves
//! these instead, on the same parameter store through ros2-client's public `Node` API: values,
//! validation, the set action and the descriptors (`Node::describe_parameter`, from the
//! patched ros2-client) are the ones the Enhanced services use.

use std::sync::Arc;

use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersAtomicallyResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Message, Name, Node, ParameterValue, Server, ServiceMapping, ServiceTypeName};

/// The servers, created before the node is shared and served afterwards.
pub struct ParameterServers {
    get: Server<GetParametersRequest, GetParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomically: Server<SetParametersRequest, SetParametersAtomicallyResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
}

/// Why a parameter server could not be created.
#[derive(Debug, thiserror::Error)]
#[error("cannot create the parameter service {service}: {source}")]
pub struct ParameterServiceError {
    /// Which service.
    pub service: &'static str,
    /// ros2-client's error.
    #[source]
    pub source: Box<dyn std::error::Error + Send + Sync>,
}

impl ParameterServers {
    /// Creates the six servers under `<node>/`, with `mapping`, and the node's service QoS.
    pub fn create(node: &mut Node, mapping: ServiceMapping) -> Result<Self, ParameterServiceError> {
        let qos = super::qos::service();
        let fqn = node.fully_qualified_name();
        macro_rules! server {
            ($service:literal, $type:literal) => {{
                let name = Name::new(&fqn, $service).map_err(|e| ParameterServiceError {
                    service: $service,
                    source: Box::new(e),
                })?;
                node.create_server(
                    mapping,
                    &name,
                    &ServiceTypeName::new("rcl_interfaces", $type),
                    qos.clone(),
                    qos.clone(),
                )
                .map_err(|e| ParameterServiceError {
                    service: $service,
                    source: Box::new(e),
                })?
            }};
        }
        Ok(ParameterServers {
            get: server!("get_parameters", "GetParameters"),
            get_types: server!("get_parameter_types", "GetParameterTypes"),
            set: server!("set_parameters", "SetParameters"),
            set_atomically: server!("set_parameters_atomically", "SetParametersAtomically"),
            list: server!("list_parameters", "ListParameters"),
            describe: server!("describe_parameters", "DescribeParameters"),
        })
    }

    /// Serves every request until the node's runtime stops.
    pub fn spawn(self, node: Arc<Node>) {
        let n = Arc::clone(&node);
        serve(self.get, move |r: GetParametersRequest| {
            GetParametersResponse {
                values: r
                    .names
                    .iter()
                    .map(|name| raw_value(n.get_parameter(name)))
                    .collect(),
            }
        });
        let n = Arc::clone(&node);
        serve(self.get_types, move |r: GetParameterTypesRequest| {
            GetParameterTypesResponse {
                values: r
                    .names
                    .iter()
                    .map(|name| {
                        ParameterValue::to_parameter_type_raw(
                            &n.get_parameter(name).unwrap_or(ParameterValue::NotSet),
                        )
                    })
                    .collect(),
            }
        });
        let n = Arc::clone(&node);
        serve(self.set, move |r: SetParametersRequest| {
            SetParametersResponse {
                results: r
                    .parameter
                    .into_iter()
                    .map(|p| {
                        let p = ros2_client::Parameter::from(p);
                        n.set_parameter(&p.name, p.value).into()
                    })
                    .collect(),
            }
        });
        let n = Arc::clone(&node);
        serve(self.set_atomically, move |r: SetParametersRequest| {
            SetParametersAtomicallyResponse {
                result: set_all_or_nothing(&n, r.parameter).into(),
            }
        });
        let n = Arc::clone(&node);
        serve(self.list, move |r: ListParametersRequest| {
            ListParametersResponse {
                result: list(&n.list_parameters(), &r.prefixes, r.depth),
            }
        });
        let n = node;
        serve(self.describe, move |r: DescribeParametersRequest| {
            DescribeParametersResponse {
                values: r
                    .names
                    .iter()
                    .map(|name| raw::ParameterDescriptor::from(n.describe_parameter(name)))
                    .collect(),
            }
        });
    }
}

fn raw_value(value: Option<ParameterValue>) -> raw::ParameterValue {
    raw::ParameterValue::from(value.unwrap_or(ParameterValue::NotSet))
}

/// `set_parameters_atomically` without access to ros2-client's private transaction: every
/// name must exist before anything is set, and on a refusal the values already set are put
/// back, so the store ends as it was.
fn set_all_or_nothing(node: &Node, parameters: Vec<raw::Parameter>) -> Result<(), String> {
    let parameters: Vec<ros2_client::Parameter> = parameters
        .into_iter()
        .map(ros2_client::Parameter::from)
        .collect();
    if let Some(unknown) = parameters.iter().find(|p| !node.has_parameter(&p.name)) {
        return Err(format!("parameter {} is not declared", unknown.name));
    }
    let mut done: Vec<(String, ParameterValue)> = Vec::new();
    for p in parameters {
        let before = node
            .get_parameter(&p.name)
            .unwrap_or(ParameterValue::NotSet);
        if let Err(reason) = node.set_parameter(&p.name, p.value) {
            for (name, value) in done.into_iter().rev() {
                let _ = node.set_parameter(&name, value);
            }
            return Err(format!("{}: {reason}", p.name));
        }
        done.push((p.name, before));
    }
    Ok(())
}

/// rclcpp's `list_parameters`: with no prefixes, names with fewer than `depth` dots (0 =
/// unlimited); otherwise names equal to a prefix or under `prefix.` within `depth` levels.
pub fn list(names: &[String], prefixes: &[String], depth: u64) -> ListParametersResult {
    let within_depth = |s: &str| depth == 0 || (s.matches('.').count() as u64) < depth;
    let mut result = ListParametersResult {
        names: vec![],
        prefixes: vec![],
    };
    let mut sorted = names.to_vec();
    sorted.sort();
    for name in sorted {
        let all = prefixes.is_empty() && within_depth(&name);
        let under = prefixes.iter().any(|prefix| {
            name == *prefix
                || name
                    .strip_prefix(prefix.as_str())
                    .and_then(|rest| rest.strip_prefix('.'))
                    .is_some_and(|rest| within_depth(&format!(".{rest}")))
        });
        if all || under {
            if let Some((namespace, _)) = name.rsplit_once('.') {
                if !result.prefixes.iter().any(|p| p == namespace) {
                    result.prefixes.push(namespace.to_string());
                }
            }
            result.names.push(name);
        }
    }
    result
}

fn serve<Req, Resp, F>(server: Server<Req, Resp>, handle: F)
where
    Req: Message + Send + Sync + 'static,
    Resp: Message + Send + Sync + 'static,
    F: Fn(Req) -> Resp + Send + 'static,
{
    tokio::spawn(async move {
        loop {
            match server.async_receive_request().await {
                Ok((id, request)) => {
                    let response = handle(request);
                    if let Err(e) = server.async_send_response(id, response).await {
                        log::warn!("parameter service response not sent: {e:?}");
                    }
                }
                Err(e) => log::warn!("parameter service request not read: {e:?}"),
            }
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn listing_follows_rclcpp() {
        let names: Vec<String> = ["time_scale", "theta_cna_s", "a.b", "a.b.c"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let all = list(&names, &[], 0);
        assert_eq!(all.names, ["a.b", "a.b.c", "theta_cna_s", "time_scale"]);
        assert_eq!(all.prefixes, ["a", "a.b"]);
        let top = list(&names, &[], 1);
        assert_eq!(top.names, ["theta_cna_s", "time_scale"]);
        let under_a = list(&names, &["a".to_string()], 2);
        assert_eq!(under_a.names, ["a.b"]);
    }
}
