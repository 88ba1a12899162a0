"""ROS 2 launch file for the sh_cardio node.

sh_cardio is a plain Rust binary (no ROS package to `ros2 run`), so this launch file starts it
with ExecuteProcess. The ROS 2 parameters of the node (theta_cna_s, ..., time_scale) can be
given in a params file in the usual `/**: ros__parameters:` form (see sh_cardio_params.yaml);
they are translated into the node's `--set` overrides, so they are validated exactly like the
config file.

    ros2 launch launch_scripts/sh_cardio.launch.py
    ros2 launch launch_scripts/sh_cardio.launch.py params_file:=my_params.yaml namespace:=patient1
    ros2 launch launch_scripts/sh_cardio.launch.py time_scale:=10.0 service_mapping:=cyclonedds

Arguments: binary (default: `sh_cardio` on PATH, else target/release/sh_cardio next to this
directory), config (YAML config file, optional), params_file, namespace, time_scale,
service_mapping (fastdds | cyclonedds).
"""

import os
import shutil

import yaml
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))

# ROS 2 parameter name -> config key of `sh_cardio node --set`.
PARAMETER_KEYS = {
    "theta_cna_s": "model.theta_cna_s",
    "theta_vna_s": "model.theta_vna_s",
    "xi_cna_s": "model.xi_cna_s",
    "xi_vna_s": "model.xi_vna_s",
    "noise_mode": "model.noise_mode",
    "respiration": "model.respiration",
    "time_scale": "node.time_scale",
    "publish_rate_hz": "node.publish_rate_hz",
    "seed": "seed",
}


def default_binary():
    on_path = shutil.which("sh_cardio")
    if on_path:
        return on_path
    return os.path.join(HERE, "..", "target", "release", "sh_cardio")


def parameters_to_sets(params_file):
    """The `--set` arguments for the ros__parameters of a params file."""
    if not params_file:
        return [], None
    with open(params_file, encoding="utf-8") as f:
        document = yaml.safe_load(f) or {}
    sets, preset = [], None
    for section in document.values():
        parameters = (section or {}).get("ros__parameters", {})
        for name, value in parameters.items():
            if name == "preset":
                preset = str(value)
            elif name in PARAMETER_KEYS:
                if isinstance(value, bool):
                    value = "true" if value else "false"
                sets += ["--set", f"{PARAMETER_KEYS[name]}={value}"]
            else:
                raise RuntimeError(f"{params_file}: unknown sh_cardio parameter `{name}`")
    return sets, preset


def launch_node(context):
    binary = LaunchConfiguration("binary").perform(context)
    config = LaunchConfiguration("config").perform(context)
    params_file = LaunchConfiguration("params_file").perform(context)
    namespace = LaunchConfiguration("namespace").perform(context)
    time_scale = LaunchConfiguration("time_scale").perform(context)
    mapping = LaunchConfiguration("service_mapping").perform(context)

    command = [binary, "node"]
    if config:
        command += ["--config", config]
    sets, preset = parameters_to_sets(params_file)
    if preset:
        command += ["--preset", preset]
    command += sets
    if namespace:
        command += ["--namespace", namespace]
    if time_scale:
        command += ["--time-scale", time_scale]
    if mapping:
        command += ["--service-mapping", mapping]
    return [ExecuteProcess(cmd=command, output="screen", sigterm_timeout="10")]


def generate_launch_description():
    return LaunchDescription(
        [
            DeclareLaunchArgument("binary", default_value=default_binary()),
            DeclareLaunchArgument("config", default_value=""),
            DeclareLaunchArgument(
                "params_file", default_value=os.path.join(HERE, "sh_cardio_params.yaml")
            ),
            DeclareLaunchArgument("namespace", default_value=""),
            DeclareLaunchArgument("time_scale", default_value=""),
            DeclareLaunchArgument("service_mapping", default_value=""),
            OpaqueFunction(function=launch_node),
        ]
    )
