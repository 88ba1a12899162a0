"""Runs launch_scripts/sh_cardio.launch.py's command construction without a ROS installation:
the `launch` package is replaced by minimal stand-ins that record what the launch file asks
for, then `launch_node` is evaluated with the given launch arguments. Prints the command the
launch file would execute, as JSON.

Usage: python check_launch_file.py LAUNCH_FILE [--function NAME] key:=value ...
(default function launch_node, whose one process's command is printed; with --function, e.g.
launch_hrv, the commands of every process it returns are printed as a list.)
"""

import json
import sys
import types


class _LaunchConfiguration:
    def __init__(self, name):
        self.name = name

    def perform(self, context):
        return context[self.name]


class _Recorder:
    def __init__(self, *args, **kwargs):
        self.args = args
        self.kwargs = kwargs


def _install_stand_ins():
    launch = types.ModuleType("launch")
    launch.LaunchDescription = _Recorder
    actions = types.ModuleType("launch.actions")
    actions.DeclareLaunchArgument = _Recorder
    actions.ExecuteProcess = _Recorder
    actions.OpaqueFunction = _Recorder
    substitutions = types.ModuleType("launch.substitutions")
    substitutions.LaunchConfiguration = _LaunchConfiguration
    sys.modules.update(
        {"launch": launch, "launch.actions": actions, "launch.substitutions": substitutions}
    )


def main():
    _install_stand_ins()
    path = sys.argv[1]
    arguments = sys.argv[2:]
    function = None
    if arguments[:1] == ["--function"]:
        function, arguments = arguments[1], arguments[2:]
    namespace = {"__file__": path, "__name__": "sh_cardio_launch"}
    with open(path, encoding="utf-8") as f:
        exec(compile(f.read(), path, "exec"), namespace)
    description = namespace["generate_launch_description"]()
    # Defaults from the declared arguments, then the command-line overrides.
    context = {}
    for entity in description.args[0]:
        if entity.args and isinstance(entity.args[0], str):
            context[entity.args[0]] = entity.kwargs.get("default_value", "")
    for assignment in arguments:
        key, value = assignment.split(":=", 1)
        context[key] = value
    if function is not None:
        print(json.dumps([p.kwargs["cmd"] for p in namespace[function](context)]))
        return
    (process,) = namespace["launch_node"](context)
    print(json.dumps(process.kwargs["cmd"]))


if __name__ == "__main__":
    main()
