#!/usr/bin/env bash
# Fresh service clients' first calls (rustdds change 5, patches/rustdds/PATCH.md): how long a
# `ros2 service call`-style client (rclpy on Fast DDS: wait_for_service, one call, no resend)
# waits for the node's reply. Not a test: it prints figures and asserts nothing.
#
#   bash scripts/bench-first-calls.sh [PROCESSES] [CLIENTS]     (default 20 and 30)
#
# Starts the node at default settings, then PROCESSES fresh rclpy processes one after the
# other, each with one client and one call (tests/interop/first_call_peer.py 1), then one
# process with CLIENTS fresh clients in turn; prints for each group the calls, the replies
# within 10 s, how many took over 1 s, the median and the worst reply time.
# Needs target/release/sh_cardio and the ROS 2 environment of scripts/setup-ros2-env.sh
# (ROS2_ENV=DIR, else target/tmp/ros2-bench, made on first use before the namespace).
#
# Every DDS process runs in a private network namespace with loopback only: as root the script
# re-runs itself under `unshare -n`; otherwise it refuses (no DDS traffic may reach the network).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
PROCESSES="${1:-20}"
CLIENTS="${2:-30}"
if [ -z "${ROS2_ENV:-}" ]; then
  ROS2_ENV="$ROOT/target/tmp/ros2-bench"
  if [ ! -e "$ROS2_ENV/.ready" ]; then # needs the package index: outside the namespace
    echo "making the ROS 2 environment in $ROS2_ENV (scripts/setup-ros2-env.sh)"
    rm -rf "$ROS2_ENV"
    mkdir -p "$ROOT/target/tmp"
    bash "$ROOT/scripts/setup-ros2-env.sh" "$ROS2_ENV" > "$ROOT/target/tmp/ros2-bench.log" 2>&1 \
      || { tail -n 40 "$ROOT/target/tmp/ros2-bench.log"; exit 1; }
    touch "$ROS2_ENV/.ready"
  fi
fi
export ROS2_ENV
source "$ROOT/scripts/private-network.sh"
in_private_network "$0" "$PROCESSES" "$CLIENTS"
BIN="${SH_CARDIO:-$ROOT/target/release/sh_cardio}"
OUT="$(mktemp -d)"
trap 'rm -rf "$OUT"' EXIT
export ROS_DOMAIN_ID="${BENCH_DOMAIN:-94}"
"$BIN" node --duration-s 3600 2> "$OUT/node.log" &
NODE=$!
set +u # colcon's setup.bash reads unset variables
# shellcheck disable=SC1091
source "$ROS2_ENV/ws/install/setup.bash"
set -u
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
PEER=("$ROS2_ENV/venv/bin/python" "$ROOT/tests/interop/first_call_peer.py")
echo "first calls of fresh rclpy clients, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
for _ in $(seq "$PROCESSES"); do
  "${PEER[@]}" 1 2> /dev/null | tail -n 1 >> "$OUT/processes.jsonl" || true
done
"${PEER[@]}" "$CLIENTS" 2> /dev/null | tail -n 1 > "$OUT/clients.jsonl" || true
kill -INT "$NODE"
wait "$NODE" || true
"$ROS2_ENV/venv/bin/python" - "$OUT/processes.jsonl" "$OUT/clients.jsonl" << 'PY'
import json, statistics, sys
for label, path in (("a fresh process each", sys.argv[1]), ("fresh clients in one process", sys.argv[2])):
    replies = [r for line in open(path) if line.startswith("{") for r in json.loads(line)["reply_s"]]
    got = [r for r in replies if r is not None]
    slow = sum(1 for r in got if r > 1.0)
    median = statistics.median(got) * 1e3 if got else float("nan")
    worst = max(got) * 1e3 if got else float("nan")
    print(f"{label}: {len(replies)} calls, {len(got)} replies, {slow} over 1 s, median {median:.1f} ms, worst {worst:.1f} ms")
PY
