//! The scenario scripts in `launch_scripts/` start the node with the settings they promise
//! (checked in the node's start-up log line), and stop by themselves with `--duration-s`.
//! Domain 18, one script after the other.

#[path = "node_support/process.rs"]
mod process;

use std::process::{Command, Stdio};
use std::time::Duration;

fn run_script(script: &str, env: &[(&str, &str)]) -> String {
    let path = format!("{}/launch_scripts/{script}", env!("CARGO_MANIFEST_DIR"));
    let mut command = Command::new("bash");
    command
        .arg(&path)
        .env("SH_CARDIO", env!("CARGO_BIN_EXE_sh_cardio"))
        .env("ROS_DOMAIN_ID", "18")
        .env("ROS_LOCALHOST_ONLY", "1")
        .env_remove("ROS_AUTOMATIC_DISCOVERY_RANGE")
        .env("RUST_LOG", "sh_cardio=info")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    for (k, v) in env {
        command.env(k, v);
    }
    if !env.iter().any(|(k, _)| *k == "DURATION_S") {
        command.args(["--duration-s", "1"]);
    }
    let mut child = command.spawn().expect("run the script");
    let status = process::wait_with_timeout(&mut child, Duration::from_secs(30), script);
    let stderr = process::stderr_of(&mut child);
    assert!(status.success(), "{script}: {stderr}");
    assert!(stderr.contains("shutting down"), "{script}: {stderr}");
    stderr
}

#[test]
fn each_scenario_script_runs_the_scenario_it_names() {
    let regular = run_script("regular.sh", &[]);
    assert!(
        regular.contains("theta_cna_s 1.65 s, theta_vna_s 1.65 s, xi_cna_s 0 s, xi_vna_s 0 s"),
        "{regular}"
    );
    assert!(regular.contains("respiration false"), "{regular}");

    let oscillating = run_script("oscillating.sh", &[]);
    assert!(
        oscillating.contains("theta_cna_s 3 s, theta_vna_s 1.65 s"),
        "{oscillating}"
    );

    let stochastic = run_script(
        "stochastic.sh",
        &[("NOISE_MODE", "per-step"), ("SEED", "7")],
    );
    assert!(
        stochastic.contains(
            "theta_cna_s 3 s, theta_vna_s 3 s, xi_cna_s 1 s, xi_vna_s 1 s, noise per-step"
        ),
        "{stochastic}"
    );
    assert!(stochastic.contains("seed 7"), "{stochastic}");

    let accelerated = run_script(
        "accelerated.sh",
        &[("TIME_SCALE", "50"), ("DURATION_S", "1")],
    );
    assert!(accelerated.contains("time_scale 50;"), "{accelerated}");
    // One wall second at 50x is about 50 simulated seconds.
    let simulated: f64 = accelerated
        .split("simulated ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .expect("simulated time in the report");
    assert!(
        (40.0..=60.0).contains(&simulated),
        "simulated {simulated} s"
    );
}
