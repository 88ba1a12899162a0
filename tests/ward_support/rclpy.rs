//! The rclpy ward peer (`tests/interop/rclpy_ward_peer.py`) and what it must see of a ward:
//! shared by the loopback ward test and the two-host test.

use std::process::Command;
use std::time::Duration;

use crate::process::{stderr_of, wait_with_timeout};

/// Runs the rclpy ward peer (`tests/interop/rclpy_ward_peer.py BEATS THETA NS...`) through
/// `command` (the ROS 2 environment's interpreter, maybe inside another namespace); returns
/// its JSON.
pub fn run_rclpy_ward_peer(
    mut command: Command,
    domain: u16,
    args: &[String],
) -> serde_json::Value {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/interop/rclpy_ward_peer.py"
    );
    let mut peer = command
        .arg(script)
        .args(args)
        .env("ROS_DOMAIN_ID", domain.to_string())
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("start the rclpy ward peer");
    let status = wait_with_timeout(&mut peer, Duration::from_secs(300), "the rclpy ward peer");
    let mut out = String::new();
    std::io::Read::read_to_string(&mut peer.stdout.take().unwrap(), &mut out).unwrap();
    let err = stderr_of(&mut peer);
    assert!(status.success(), "rclpy ward peer failed: {err}");
    serde_json::from_str(out.trim()).unwrap_or_else(|e| panic!("peer JSON ({e}): {out}\n{err}"))
}

/// What rclpy must see of a ward of `namespaces` whose first patient was given θ = `theta`.
pub fn check_rclpy_view(
    json: &serde_json::Value,
    namespaces: &[&str],
    theta: f64,
    time_scale: f64,
) {
    assert_eq!(json["rmw"], "rmw_fastrtps_cpp", "{json}");
    assert_eq!(json["complete"], true, "{json}");
    let nodes: Vec<(String, String)> = json["nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| (p[0].as_str().unwrap().into(), p[1].as_str().unwrap().into()))
        .collect();
    for ns in namespaces {
        assert!(
            nodes.contains(&(ns.to_string(), "sh_cardio".to_string())),
            "{ns}/sh_cardio in the graph: {nodes:?}"
        );
        for (topic, kind) in [
            ("heartbeat", "sh_cardio_msgs/msg/Heartbeat"),
            ("blood_pressure", "sh_cardio_msgs/msg/BloodPressure"),
            ("neural_activity", "sh_cardio_msgs/msg/NeuralActivity"),
            ("status", "sh_cardio_msgs/msg/SimulationStatus"),
        ] {
            assert_eq!(
                json["topics"][format!("{ns}/{topic}")],
                serde_json::json!([kind]),
                "{ns}/{topic}: {}",
                json["topics"]
            );
        }
        for service in [
            "set_delays",
            "set_noise",
            "reset",
            "start_recording",
            "stop_recording",
        ] {
            assert!(
                json["services"].get(format!("{ns}/{service}")).is_some(),
                "{ns}/{service}: {}",
                json["services"]
            );
        }
    }
    assert_eq!(
        json["cohort"]["namespace"],
        serde_json::json!(namespaces),
        "{json}"
    );
    assert_eq!(json["parameters"]["time_scale"], time_scale, "{json}");
    assert_eq!(json["parameters"]["theta_cna_s"], 1.65, "{json}");
    assert_eq!(json["set_delays"]["success"], true, "{json}");
    let thetas = |ns: &str| -> Vec<f64> {
        json["beats"][ns]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b[1].as_f64().unwrap())
            .collect()
    };
    assert!(
        thetas(namespaces[0]).contains(&theta),
        "the first patient took the new delay"
    );
    for ns in &namespaces[1..] {
        assert!(
            thetas(ns).iter().all(|&t| t == 1.65),
            "{ns} kept its own delay: {:?}",
            thetas(ns)
        );
    }
    for ns in namespaces {
        let indices: Vec<u64> = json["beats"][ns]
            .as_array()
            .unwrap()
            .iter()
            .map(|b| b[0].as_u64().unwrap())
            .collect();
        assert!(
            indices.windows(2).all(|w| w[1] == w[0] + 1),
            "{ns}: every beat in order: {indices:?}"
        );
    }
}
