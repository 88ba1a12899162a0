//! The node's ROS 2 parameters through the standard `rcl_interfaces` services (what
//! `ros2 param set /sh_cardio theta_cna_s 3.0` calls): declared, validated, applied; refusals
//! carry the reason. ros2-client serves parameters with the Enhanced (Fast DDS) mapping only.
//! Every wait is for a condition (a status showing the change, a number of samples) with a
//! generous deadline; what is asserted does not depend on the machine's speed.
//! Domains 14, 153 and 154.

#[path = "sandbox/mod.rs"]
mod sandbox;
#[path = "node_support/support.rs"]
mod support;

use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, SetParametersRequest, SetParametersResponse,
};
use ros2_client::{Name, Parameter, ParameterValue, ServiceMapping, ServiceTypeName};
use sh_cardio::interfaces::{BloodPressure, SetDelays, SetDelaysRequest, SimulationStatus};
use support::{
    call, collect_until, first_message, setup, wait_for, Peer, TestNode, DATA_TIMEOUT, DEEP,
};

/// Samples the stream must deliver after a change to show that it goes on.
const SAMPLES_AFTER: usize = 50;

fn set(name: &str, value: ParameterValue) -> SetParametersRequest {
    SetParametersRequest {
        parameter: vec![Parameter {
            name: name.into(),
            value,
        }
        .into()],
    }
}

#[test]
fn parameters_are_declared_validated_and_applied() {
    let node = TestNode::start(setup(14));
    let mut peer = Peer::new(&node.runtime, 14, "param_client");
    let status = peer.subscribe::<SimulationStatus>("/status", 10);
    let pressure = peer.subscribe::<BloodPressure>("/blood_pressure", DEEP);
    let qos = sh_cardio::ros::qos::service();
    let set_client = peer
        .node
        .create_client::<SetParametersRequest, SetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/sh_cardio", "set_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            qos.clone(),
            qos.clone(),
        )
        .expect("set_parameters client");
    let get_client = peer
        .node
        .create_client::<GetParametersRequest, GetParametersResponse>(
            ServiceMapping::Enhanced,
            &Name::new("/sh_cardio", "get_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
            qos.clone(),
            qos,
        )
        .expect("get_parameters client");
    // Every client now, not before its first call: a reply is lost if the node has not yet
    // matched the client's reply reader (the client's wait sees only its own side), and
    // discovery matches these while the parameter calls run. Neither is ever sent twice.
    let set_delays = peer.client::<SetDelays>("/set_delays", ServiceMapping::Enhanced);
    let reset = peer.client::<sh_cardio::interfaces::Reset>("/reset", ServiceMapping::Enhanced);
    first_message(&node.runtime, &status, "status");

    let got = call(
        &node.runtime,
        &peer,
        &get_client,
        GetParametersRequest {
            names: vec!["theta_cna_s".into(), "noise_mode".into(), "preset".into()],
        },
    );
    let values: Vec<ParameterValue> = got.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(
        values,
        vec![
            ParameterValue::Double(1.65),
            ParameterValue::String("per-beat".into()),
            ParameterValue::String("printed".into()),
        ]
    );

    let result = call(
        &node.runtime,
        &peer,
        &set_client,
        set("theta_cna_s", ParameterValue::Double(3.0)),
    );
    assert!(result.results[0].successful, "{}", result.results[0].reason);
    wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "θ_cNa = 3 in status",
        |s| s.theta_cna_s == 3.0,
    );

    let refusals = [
        (
            "publish_rate_hz",
            ParameterValue::Double(5000.0),
            "1 ..= 1000",
        ),
        (
            "theta_vna_s",
            ParameterValue::Double(-2.0),
            "theta_vna_s = -2",
        ),
        ("xi_cna_s", ParameterValue::Double(3.5), "xi_cna_s"),
        (
            "noise_mode",
            ParameterValue::String("sometimes".into()),
            "per-step",
        ),
        (
            "preset",
            ParameterValue::String("best".into()),
            "figure-fit",
        ),
        ("theta_cna_s", ParameterValue::Integer(3), "Integer"),
    ];
    for (name, value, word) in refusals {
        let result = call(&node.runtime, &peer, &set_client, set(name, value.clone()));
        let result = &result.results[0];
        assert!(!result.successful, "{name} = {value:?} must be refused");
        assert!(
            result.reason.contains(word),
            "`{}` lacks `{word}`",
            result.reason
        );
    }

    // A refused value leaves the running node as it was; the stream never stopped.
    let s = wait_for(&node.runtime, &status, DATA_TIMEOUT, "status", |_| true);
    assert_eq!((s.theta_cna_s, s.theta_vna_s, s.xi_cna_s), (3.0, 1.65, 0.0));
    assert_eq!(s.publish_rate_hz, 100.0);
    samples_after(&node, &pressure, s.sim_time_s, "after the refusals");

    // Rate and time scale are applied live.
    let result = call(
        &node.runtime,
        &peer,
        &set_client,
        set("publish_rate_hz", ParameterValue::Double(200.0)),
    );
    assert!(result.results[0].successful, "{}", result.results[0].reason);
    let result = call(
        &node.runtime,
        &peer,
        &set_client,
        set("time_scale", ParameterValue::Double(5.0)),
    );
    assert!(result.results[0].successful, "{}", result.results[0].reason);
    // At time_scale 1 simulated time never runs ahead of the node's wall time; a second ahead
    // proves it runs faster than real time, however slowly the machine runs it.
    let fast = wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "time_scale 5 in status, simulated time a second ahead of wall time",
        |s| s.time_scale == 5.0 && s.sim_time_s > s.wall_time_s + 1.0,
    );
    assert_eq!(fast.publish_rate_hz, 200.0);
    samples_after(&node, &pressure, fast.sim_time_s, "after the change");

    // A service change is mirrored into the parameters before it is answered.
    let response = call(
        &node.runtime,
        &peer,
        &set_delays,
        SetDelaysRequest {
            theta_cna_s: 3.0,
            theta_vna_s: 2.0,
        },
    );
    assert!(response.success, "{}", response.message);
    let got = call(
        &node.runtime,
        &peer,
        &get_client,
        GetParametersRequest {
            names: vec![
                "time_scale".into(),
                "theta_cna_s".into(),
                "theta_vna_s".into(),
            ],
        },
    );
    let values: Vec<ParameterValue> = got.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(
        values,
        vec![
            ParameterValue::Double(5.0),
            ParameterValue::Double(3.0),
            ParameterValue::Double(2.0)
        ]
    );

    // `seed` is a parameter: setting it reseeds the noise, and a service's reseed is mirrored.
    let result = call(
        &node.runtime,
        &peer,
        &set_client,
        set("seed", ParameterValue::Integer(7)),
    );
    assert!(result.results[0].successful, "{}", result.results[0].reason);
    wait_for(
        &node.runtime,
        &status,
        DATA_TIMEOUT,
        "seed 7 in status",
        |s| s.seed == 7,
    );
    let result = call(
        &node.runtime,
        &peer,
        &set_client,
        set("seed", ParameterValue::Integer(-3)),
    );
    assert!(!result.results[0].successful, "a negative seed is refused");
    assert!(
        result.results[0].reason.contains("seed = -3"),
        "{}",
        result.results[0].reason
    );
    let response = call(
        &node.runtime,
        &peer,
        &reset,
        sh_cardio::interfaces::ResetRequest {
            reseed: true,
            seed: 42,
        },
    );
    assert!(response.success, "{}", response.message);
    let got = call(
        &node.runtime,
        &peer,
        &get_client,
        GetParametersRequest {
            names: vec!["seed".into()],
        },
    );
    let values: Vec<ParameterValue> = got.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(values, vec![ParameterValue::Integer(42)]);
    node.stop();
}

/// The first [`SAMPLES_AFTER`] samples on `pressure` simulated after `since_s`, in order.
fn samples_after(
    node: &TestNode,
    pressure: &ros2_client::Subscription<BloodPressure>,
    since_s: f64,
    what: &str,
) -> Vec<BloodPressure> {
    let samples: Vec<BloodPressure> = collect_until(
        &node.runtime,
        pressure,
        &format!("{SAMPLES_AFTER} blood_pressure samples {what}"),
        |got| got.iter().filter(|m| m.sim_time_s > since_s).count() >= SAMPLES_AFTER,
    )
    .into_iter()
    .filter(|m| m.sim_time_s > since_s)
    .collect();
    assert!(
        samples
            .windows(2)
            .all(|w| w[1].sim_time_s > w[0].sim_time_s),
        "blood_pressure {what} in order"
    );
    samples
}

/// `ros2 param describe`: every parameter has a description (with its unit, for a number), and
/// every double its range, the one the node's checks apply; in both service mappings (ros2-client
/// serves the Enhanced one, the node itself the Cyclone one).
fn describe_parameters_gives_descriptions_and_ranges(domain: u16, mapping: ServiceMapping) {
    use ros2_client::rcl_interfaces::{DescribeParametersRequest, DescribeParametersResponse};
    use sh_cardio::config::node::{PUBLISH_RATE_RANGE_HZ, TIME_SCALE_RANGE};
    use sh_cardio::model::params::DELAY_RANGE_S;
    let mut s = setup(domain);
    if mapping == ServiceMapping::Cyclone {
        s.node.service_mapping = sh_cardio::config::node::ServiceMappingName::Cyclonedds;
    }
    let node = TestNode::start(s);
    let mut peer = Peer::new(&node.runtime, domain, "param_describer");
    let qos = sh_cardio::ros::qos::service();
    let describe = peer
        .node
        .create_client::<DescribeParametersRequest, DescribeParametersResponse>(
            mapping,
            &Name::new("/sh_cardio", "describe_parameters").unwrap(),
            &ServiceTypeName::new("rcl_interfaces", "DescribeParameters"),
            qos.clone(),
            qos,
        )
        .expect("describe_parameters client");
    /// Name, ROS `ParameterType` code, unit the description names, range.
    type Expected = (&'static str, u8, Option<&'static str>, Option<(f64, f64)>);
    let expected: [Expected; 10] = [
        ("theta_cna_s", 3, Some("[s]"), Some(DELAY_RANGE_S)),
        ("theta_vna_s", 3, Some("[s]"), Some(DELAY_RANGE_S)),
        ("xi_cna_s", 3, Some("[s]"), Some(DELAY_RANGE_S)),
        ("xi_vna_s", 3, Some("[s]"), Some(DELAY_RANGE_S)),
        ("noise_mode", 4, None, None),
        ("respiration", 1, None, None),
        ("time_scale", 3, Some("[s/s]"), Some(TIME_SCALE_RANGE)),
        (
            "publish_rate_hz",
            3,
            Some("[Hz]"),
            Some(PUBLISH_RATE_RANGE_HZ),
        ),
        ("preset", 4, None, None),
        ("use_sim_time", 1, None, None),
    ];
    let response = call(
        &node.runtime,
        &peer,
        &describe,
        DescribeParametersRequest {
            names: expected.iter().map(|(n, ..)| n.to_string()).collect(),
        },
    );
    assert_eq!(response.values.len(), expected.len());
    for (d, (name, type_code, unit, range)) in response.values.iter().zip(expected) {
        assert_eq!(d.name, name);
        assert_eq!(d.r#type, type_code, "{name}: {d:?}");
        assert!(
            !d.description.is_empty() && !d.description.contains("not implemented"),
            "{name}: {d:?}"
        );
        if let Some(unit) = unit {
            assert!(d.description.contains(unit), "{name} names its unit: {d:?}");
        }
        let ranges: Vec<(f64, f64)> = d
            .floating_point_range
            .iter()
            .map(|r| (r.from_value, r.to_value))
            .collect();
        assert_eq!(
            ranges,
            range.into_iter().collect::<Vec<_>>(),
            "{name}: {d:?}"
        );
        assert!(d.integer_range.is_empty(), "{name}: {d:?}");
        assert!(!d.read_only, "{name}");
    }
    // The one integer: the seed, 0 ..= i64::MAX (ROS 2 integers are signed).
    let response = call(
        &node.runtime,
        &peer,
        &describe,
        DescribeParametersRequest {
            names: vec!["seed".into()],
        },
    );
    let seed = &response.values[0];
    assert_eq!(seed.r#type, 2, "{seed:?}");
    let ranges: Vec<(i64, i64)> = seed
        .integer_range
        .iter()
        .map(|r| (r.from_value, r.to_value))
        .collect();
    assert_eq!(ranges, vec![(0, i64::MAX)], "{seed:?}");
    assert!(seed.floating_point_range.is_empty(), "{seed:?}");
    node.stop();
}

#[test]
fn describe_parameters_gives_descriptions_and_ranges_fastdds() {
    describe_parameters_gives_descriptions_and_ranges(153, ServiceMapping::Enhanced);
}

#[test]
fn describe_parameters_gives_descriptions_and_ranges_cyclonedds() {
    describe_parameters_gives_descriptions_and_ranges(154, ServiceMapping::Cyclone);
}
