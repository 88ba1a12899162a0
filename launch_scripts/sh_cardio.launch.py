"""ROS 2 launch file for the sh_cardio node (and, with hrv:=true, the live HRV node beside it).

sh_cardio is a plain Rust binary (no ROS package to `ros2 run`), so this launch file starts it
with ExecuteProcess, passing the namespace and the params file as ROS arguments
(`--ros-args -r __ns:=/NS --params-file FILE --`), which the node reads like any ROS 2 node:
the params file is in the usual `/**: ros__parameters:` form (see sh_cardio_params.yaml), and
its values are validated exactly like the config file's (a bad one stops start-up, naming the
file and key).

    ros2 launch launch_scripts/sh_cardio.launch.py
    ros2 launch launch_scripts/sh_cardio.launch.py params_file:=my_params.yaml namespace:=patient1
    ros2 launch launch_scripts/sh_cardio.launch.py time_scale:=10.0 service_mapping:=cyclonedds

    ros2 launch launch_scripts/sh_cardio.launch.py hrv:=true namespace:=patient1 hrv_window_s:=60

Arguments: binary (default: `sh_cardio` on PATH, else target/release/sh_cardio next to this
directory), config (YAML config file, optional), params_file, namespace, time_scale,
service_mapping (fastdds | cyclonedds); hrv (true: also start `sh_cardio hrv` in the same
namespace, so it reads this node's heartbeat and publishes hrv there), hrv_config
(config/hrv.yaml-style file), hrv_params_file (its own params file: the node's params file
sets the simulator's parameters, which the hrv node does not have), hrv_window_s,
hrv_update_period_s, hrv_method.
"""

import os
import shutil

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess, OpaqueFunction
from launch.substitutions import LaunchConfiguration

HERE = os.path.dirname(os.path.abspath(__file__))


def default_binary():
    on_path = shutil.which("sh_cardio")
    if on_path:
        return on_path
    return os.path.join(HERE, "..", "target", "release", "sh_cardio")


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
    if mapping:
        command += ["--service-mapping", mapping]
    # The ROS arguments, as `ros2 launch` passes them to any node; `--` ends the section.
    command += ["--ros-args"]
    if namespace:
        command += ["-r", "__ns:=" + (namespace if namespace.startswith("/") else "/" + namespace)]
    if params_file:
        command += ["--params-file", params_file]
    if time_scale:
        # After the params file, so the launch argument wins over the file's time_scale.
        command += ["-p", "time_scale:=" + time_scale]
    command += ["--"]
    return [ExecuteProcess(cmd=command, output="screen", sigterm_timeout="10")]


def launch_hrv(context):
    """The `sh_cardio hrv` process when hrv:=true (none otherwise)."""
    if LaunchConfiguration("hrv").perform(context).lower() not in ("true", "1", "yes"):
        return []
    binary = LaunchConfiguration("binary").perform(context)
    config = LaunchConfiguration("hrv_config").perform(context)
    params_file = LaunchConfiguration("hrv_params_file").perform(context)
    namespace = LaunchConfiguration("namespace").perform(context)
    mapping = LaunchConfiguration("service_mapping").perform(context)
    command = [binary, "hrv"]
    if config:
        command += ["--config", config]
    if mapping:
        command += ["--service-mapping", mapping]
    command += ["--ros-args"]
    if namespace:
        command += ["-r", "__ns:=" + (namespace if namespace.startswith("/") else "/" + namespace)]
    if params_file:
        command += ["--params-file", params_file]
    for name in ("window_s", "update_period_s", "method"):
        value = LaunchConfiguration("hrv_" + name).perform(context)
        if value:
            command += ["-p", f"{name}:={value}"]
    command += ["--"]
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
            DeclareLaunchArgument("hrv", default_value="false"),
            DeclareLaunchArgument("hrv_config", default_value=""),
            DeclareLaunchArgument("hrv_params_file", default_value=""),
            DeclareLaunchArgument("hrv_window_s", default_value=""),
            DeclareLaunchArgument("hrv_update_period_s", default_value=""),
            DeclareLaunchArgument("hrv_method", default_value=""),
            OpaqueFunction(function=launch_node),
            OpaqueFunction(function=launch_hrv),
        ]
    )
