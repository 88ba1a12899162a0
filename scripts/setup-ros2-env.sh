#!/usr/bin/env bash
# Creates a ROS 2 environment for rclpy peers of the node, from nothing but python3 (>= 3.10,
# with its headers), gcc/g++ and the package index:
#
#   bash scripts/setup-ros2-env.sh DIR
#
#   DIR/venv   a venv with ROS 2 Kilted's rclpy on Fast DDS and the build tools, from the PyPI
#              wheels pinned in tests/requirements-ros2.txt (no ROS installation needed)
#   DIR/ws     a colcon workspace with msg/ built as the package sh_cardio_msgs, exactly as a
#              ROS user builds it
#
# Then, to use it:
#   source DIR/ws/install/setup.bash
#   DIR/venv/bin/python tests/interop/rclpy_peer.py graph
#
# The interpreter is $PYTHON, else python3 from PATH. Each stage prints its name and the seconds
# since start; a failing stage prints the failing tool's output and the script exits non-zero.
# Running it again on the same DIR reuses the venv and rebuilds the workspace.
# It starts no DDS participant (nothing here talks to the network except pip).
set -euo pipefail

if [ $# -ne 1 ]; then
  echo "usage: bash scripts/setup-ros2-env.sh DIR" >&2
  exit 2
fi
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
mkdir -p "$1"
DIR="$(cd "$1" && pwd)"
VENV="$DIR/venv"
WS="$DIR/ws"
LOG="$DIR/logs"
mkdir -p "$LOG"
START_NS=$(date +%s%N)

stage() { # name: one progress line with the elapsed seconds
  local tenths=$((($(date +%s%N) - START_NS) / 100000000))
  printf '[setup-ros2-env %4d.%d s] %s\n' $((tenths / 10)) $((tenths % 10)) "$1"
}

run_logged() { # log-name command...: runs the command, its output to DIR/logs/NAME.log; on failure prints it
  local name="$1"
  shift
  if ! "$@" > "$LOG/$name.log" 2>&1; then
    echo "setup-ros2-env: FAILED at '$name': $*" >&2
    echo "----- output ($LOG/$name.log) -----" >&2
    tail -n 200 "$LOG/$name.log" >&2
    exit 1
  fi
}

# --- 1. the interpreter --------------------------------------------------------------------
PY="${PYTHON:-python3}"
command -v "$PY" > /dev/null || { echo "setup-ros2-env: no $PY on PATH (set PYTHON)" >&2; exit 1; }
"$PY" - <<'EOF' || exit 1
import sys, sysconfig, os
if sys.version_info < (3, 10):
    sys.exit(f"setup-ros2-env: Python >= 3.10 needed, {sys.executable} is {sys.version.split()[0]}")
include = sysconfig.get_paths()["include"]
if not os.path.exists(os.path.join(include, "Python.h")):
    sys.exit(f"setup-ros2-env: no Python.h in {include}: install the interpreter's headers (Debian: python3-dev)")
EOF
command -v gcc > /dev/null && command -v g++ > /dev/null \
  || { echo "setup-ros2-env: gcc and g++ are needed to build msg/ (Debian: build-essential)" >&2; exit 1; }
stage "python: $("$PY" -c 'import sys; print(sys.executable, sys.version.split()[0])')"

# --- 2. the venv ---------------------------------------------------------------------------
if [ ! -x "$VENV/bin/python" ]; then
  run_logged venv "$PY" -m venv "$VENV"
fi
stage "venv created: $VENV"
run_logged pip-install "$VENV/bin/python" -m pip install --disable-pip-version-check \
  --progress-bar off -r "$ROOT/tests/requirements-ros2.txt"
stage "wheels installed ($(grep -c '==' "$ROOT/tests/requirements-ros2.txt") pins)"

# --- 3. fix-ups for the wheels' build-container paths --------------------------------------
# The message wheels' exported CMake targets (share/*/cmake/*__rosidl_generator_pyExport.cmake)
# name the include dirs of the container the wheels were built in (/opt/python/cpXY-cpXY/...):
# CMake stops with "includes non-existent path". Point them at this venv's interpreter and
# numpy headers. Idempotent: only entries that do not exist are rewritten.
run_logged fixups "$VENV/bin/python" - "$VENV" <<'EOF'
import glob, os, re, sys, sysconfig
import numpy

venv = sys.argv[1]
python_include = sysconfig.get_paths()["include"]
numpy_include = numpy.get_include()
pattern = re.compile(r'(INTERFACE_INCLUDE_DIRECTORIES\s+")([^"]*)(")')

def replace_entry(entry):
    if os.path.exists(entry):
        return entry
    if "numpy" in entry:
        return numpy_include
    if re.search(r"/include/python3\.\d+$", entry):
        return python_include
    raise SystemExit(f"unexpected missing include dir {entry!r}: extend this fix-up")

changed = 0
files = glob.glob(os.path.join(venv, "share", "*", "cmake", "*__rosidl_generator_pyExport.cmake"))
if not files:
    raise SystemExit("no *__rosidl_generator_pyExport.cmake files: did the message wheels install?")
for path in files:
    text = open(path).read()
    new = pattern.sub(
        lambda m: m.group(1) + ";".join(replace_entry(e) for e in m.group(2).split(";") if e) + m.group(3),
        text,
    )
    if new != text:
        open(path, "w").write(new)
        changed += 1
print(f"rewrote include dirs in {changed} of {len(files)} files -> {python_include}, {numpy_include}")
EOF
stage "fix-ups: $(tail -n 1 "$LOG/fixups.log")"

# --- 4. colcon build of msg/ as a ROS user does --------------------------------------------
rm -rf "$WS"
mkdir -p "$WS/src"
cp -r "$ROOT/msg" "$WS/src/sh_cardio_msgs"
build() (
  cd "$WS"
  # The wheels' install prefix is the venv: CMake finds ament and the rosidl generators there.
  PATH="$VENV/bin:$PATH" AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV" \
    "$VENV/bin/colcon" build --packages-select sh_cardio_msgs \
    --event-handlers console_direct+ \
    --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$VENV/bin/python3"
)
run_logged colcon-build build
stage "colcon build of sh_cardio_msgs done: $WS/install"

# --- 5. check: the workspace sourced, rclpy and the package's types load -------------------
# Loads the type supports and the RMW library; creates no node, so no DDS participant.
check() (
  set +u # colcon's setup.bash reads unset variables
  # shellcheck disable=SC1091
  source "$WS/install/setup.bash"
  RMW_IMPLEMENTATION=rmw_fastrtps_cpp "$VENV/bin/python" -c '
import rclpy
from rclpy.type_support import check_for_type_support
from sh_cardio_msgs.msg import BloodPressure, Heartbeat, NeuralActivity, SimulationStatus
from sh_cardio_msgs.srv import Reset, SetDelays, SetNoise, StartRecording, StopRecording
from rcl_interfaces.msg import Log, ParameterEvent
from rosgraph_msgs.msg import Clock
from rclpy.parameter_client import AsyncParameterClient
for t in (BloodPressure, Heartbeat, NeuralActivity, SimulationStatus, Reset, SetDelays, SetNoise,
          StartRecording, StopRecording, Log, ParameterEvent, Clock):
    check_for_type_support(t)
print("rclpy", rclpy.__file__, "rmw", rclpy.get_rmw_implementation_identifier())
'
)
run_logged check check
stage "check: $(tail -n 1 "$LOG/check.log")"
stage "ready: source $WS/install/setup.bash; python $VENV/bin/python"
