# Shared by the scenario scripts: find the binary, keep DDS on this machine unless asked.
# Source it; then call `run_node ARGS...`.
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
SH_CARDIO="${SH_CARDIO:-$(command -v sh_cardio || echo "$HERE/../target/release/sh_cardio")}"
if [ ! -x "$SH_CARDIO" ]; then
  echo "sh_cardio binary not found at $SH_CARDIO: run \`cargo build --release\` or set SH_CARDIO" >&2
  exit 1
fi
# Loopback only by default (simulated patient data stays here); export
# ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET before running to open it to the LAN.
export ROS_AUTOMATIC_DISCOVERY_RANGE="${ROS_AUTOMATIC_DISCOVERY_RANGE:-LOCALHOST}"
run_node() {
  echo "+ $SH_CARDIO node $*" >&2
  exec "$SH_CARDIO" node "$@"
}
