//! The scenario scripts in `launch_scripts/` start the node with the settings they promise
//! (checked in the node's start-up log line), and stop by themselves with `--duration-s`.
//! Domain 18, one script after the other; the ROS 2 launch file's command (built without a ROS
//! installation by tests/interop/check_launch_file.py) on domain 19.

#[path = "node_support/process.rs"]
mod process;
#[path = "sandbox/mod.rs"]
mod sandbox;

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
    let status = process::wait_with_timeout(&mut child, Duration::from_secs(120), script);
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
    // The run report: simulated time never beyond 50 × its wall time (the pacing's mapping),
    // and beyond the wall time itself (the run is faster than real time as soon as one tick
    // after its first 20 ms ran; how close to 50× a machine gets is a bench figure).
    let figure = |name: &str| -> f64 {
        accelerated
            .split(&format!("{name} "))
            .nth(1)
            .and_then(|rest| rest.split(' ').next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("{name} time in the report: {accelerated}"))
    };
    // (The report prints wall time to a tenth of a second.)
    let (wall, simulated) = (figure("wall"), figure("simulated"));
    assert!(
        simulated > wall + 0.05 && simulated <= 50.0 * (wall + 0.05),
        "simulated {simulated} s in {wall} s of wall time at 50x"
    );
}

#[test]
fn the_launch_file_starts_the_node_with_its_params_file() {
    let params = std::env::temp_dir().join(format!("sh_cardio_params_{}.yaml", std::process::id()));
    std::fs::write(
        &params,
        "/**:\n  ros__parameters:\n    time_scale: 1.0\n    preset: figure-fit\n    theta_cna_s: 2.5\n    xi_cna_s: 0.5\n    noise_mode: per-step\n    respiration: true\n",
    )
    .unwrap();
    let output = Command::new(process::python())
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/tests/interop/check_launch_file.py"
        ))
        .arg(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/launch_scripts/sh_cardio.launch.py"
        ))
        .arg(format!("binary:={}", env!("CARGO_BIN_EXE_sh_cardio")))
        .arg(format!("params_file:={}", params.display()))
        .arg("namespace:=lf")
        .arg("time_scale:=4.0")
        .output()
        .expect("run the launch-file checker");
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let command: Vec<String> = serde_json::from_slice(&output.stdout).expect("command JSON");
    let mut child = process::on_domain(
        Command::new(&command[0])
            .args(&command[1..])
            .args(["--duration-s", "1"]),
        19,
    )
    .stdout(Stdio::null())
    .stderr(Stdio::piped())
    .spawn()
    .expect("start the launch file's command");
    let status = process::wait_with_timeout(&mut child, Duration::from_secs(120), "launch command");
    let stderr = process::stderr_of(&mut child);
    // The node reads the params file itself (`--ros-args --params-file`).
    let _ = std::fs::remove_file(&params);
    assert!(status.success(), "{command:?}: {stderr}");
    assert!(stderr.contains("/lf/sh_cardio on domain 19"), "{stderr}");
    assert!(
        stderr.contains("time_scale 4;"),
        "the launch argument: {stderr}"
    );
    assert!(
        stderr.contains("preset figure-fit, theta_cna_s 2.5 s, theta_vna_s 1.65 s, xi_cna_s 0.5 s"),
        "{stderr}"
    );
    assert!(
        stderr.contains("noise per-step, respiration true"),
        "{stderr}"
    );
}
