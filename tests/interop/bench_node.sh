#!/usr/bin/env bash
# Benchmark of the real-time node (the performance figures of README and NODE.md). Not a test: it prints
# numbers, it asserts nothing. Everything stays on loopback.
#
#   bash tests/interop/bench_node.sh [SECONDS]      (default 60; the drift figure wants 600)
#   NODE_ARGS="--set node.spin_wait_us=500" bash tests/interop/bench_node.sh 60   (extra node flags)
#   PEER_ARGS=--subscribe-all bash tests/interop/bench_node.sh 60   (subscribe to neural_activity too)
#   PEER_ARGS=--subscribe-ecg bash tests/interop/bench_node.sh 60   (subscribe to ecg too)
#   NODE_ARGS="--set node.ecg_enabled=false" bash tests/interop/bench_node.sh 60   (the node without its ECG)
#
# 0. The floor: how late this machine wakes a bare thread that waits the way the node's
#    simulation thread does (`sh_cardio bench --wakeup-s`), for SECONDS/3.
# 1. Real time, default rates, a Cyclone DDS subscriber attached (tests/interop/cyclone_peer.py):
#    CPU % of one core (/usr/bin/time and the node's own /proc/self/stat figure), publication
#    interval jitter p50/p99/max, lateness, drift at the end, latency to Cyclone p50/p99/max,
#    and the stamp-minus-arrival offset at the start and end of the run (constant if no drift).
# 2. time_scale 100 for SECONDS/3 with the same subscriber: achieved factor, late ticks, dropped
#    publications, beats received in order.
# 3. Real time with an rclpy subscriber on Fast DDS (tests/interop/rclpy_peer.py latency) for
#    SECONDS: receive time (rmw's reception timestamp) - header.stamp p50/p99/max, the transport
#    alone (receive - source timestamp), and what the Python callback sees. Needs the ROS 2
#    environment of scripts/setup-ros2-env.sh: ROS2_ENV=DIR, else target/tmp/ros2-bench (made
#    on first use, ~1.5 min, before the namespace below). RCLPY=0 skips this case.
# Needs target/release/sh_cardio (cargo build --release). The Cyclone DDS venv is made on first
# use in target/tmp/py-bench (scripts/setup-venv.sh), or give one with SH_CARDIO_PYTHON=.../python.
#
# Every DDS process of the benchmark runs in a private network namespace with loopback only:
# as root the script re-runs itself under `unshare -n` (no DDS packet can leave the machine);
# otherwise it refuses (scripts/private-network.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
if [ "${RCLPY:-1}" != 0 ] && [ -z "${ROS2_ENV:-}" ]; then
  ROS2_ENV="$ROOT/target/tmp/ros2-bench"
  if [ ! -e "$ROS2_ENV/.ready" ]; then # needs the package index: outside the namespace
    echo "making the ROS 2 environment in $ROS2_ENV (scripts/setup-ros2-env.sh)"
    rm -rf "$ROS2_ENV"
    bash "$ROOT/scripts/setup-ros2-env.sh" "$ROS2_ENV" > "$ROOT/target/tmp/ros2-bench.log" 2>&1 \
      || { tail -n 40 "$ROOT/target/tmp/ros2-bench.log"; exit 1; }
    touch "$ROS2_ENV/.ready"
  fi
fi
if [ -z "${SH_CARDIO_PYTHON:-}" ]; then # the Cyclone DDS venv, also made before the namespace
  PY_ENV="$ROOT/target/tmp/py-bench"
  if [ ! -e "$PY_ENV/.ready" ]; then
    echo "making the Cyclone DDS venv in $PY_ENV (scripts/setup-venv.sh)"
    mkdir -p "$ROOT/target/tmp"
    bash "$ROOT/scripts/setup-venv.sh" "$PY_ENV" > "$ROOT/target/tmp/py-bench.log" 2>&1 \
      || { tail -n 40 "$ROOT/target/tmp/py-bench.log"; exit 1; }
    touch "$PY_ENV/.ready"
  fi
  export SH_CARDIO_PYTHON="$PY_ENV/bin/python"
fi
export ROS2_ENV="${ROS2_ENV:-}"
source "$ROOT/scripts/private-network.sh"
in_private_network "$0" "$@"
BIN="${SH_CARDIO:-$ROOT/target/release/sh_cardio}"
PY="$SH_CARDIO_PYTHON"
SECONDS_RT="${1:-60}"
DOMAIN="${BENCH_DOMAIN:-95}"
OUT="$(mktemp -d)"
export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="127.0.0.1" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
export ROS_LOCALHOST_ONLY=1 ROS_DOMAIN_ID="$DOMAIN"
unset ROS_AUTOMATIC_DISCOVERY_RANGE

cpu_line() { grep '^cpu ' /proc/stat; }
steal_percent() { # "cpu ..." lines before and after: hypervisor steal as % of all CPU time
  echo "$1" "$2" | awk '{ for (i = 2; i <= 11; i++) { a += $i; b += $(i + 11) } print 100 * ($(20) - $(9)) / (b - a) }'
}

run_case() { # name time_scale node_seconds listen_seconds
  local name="$1" scale="$2" secs="$3" listen="$4"
  local before; before="$(cpu_line)"
  /usr/bin/time -f "%U %S %e" -o "$OUT/$name.time" \
    "$BIN" node --time-scale "$scale" --duration-s "$secs" --report "$OUT/$name.json" ${NODE_ARGS:-} 2> "$OUT/$name.log" &
  local node_pid=$!
  sleep 1
  "$PY" "$ROOT/tests/interop/cyclone_peer.py" "$DOMAIN" "$listen" --no-service ${PEER_ARGS:-} > "$OUT/$name.peer.json"
  wait "$node_pid"
  echo "== $name: hypervisor steal $(steal_percent "$before" "$(cpu_line)") % of CPU time, load $(cut -d' ' -f1-3 /proc/loadavg)"
  "$PY" - "$OUT/$name" "$name" <<'PY'
import json, sys
base, name = sys.argv[1], sys.argv[2]
r = json.load(open(base + ".json"))
p = json.load(open(base + ".peer.json"))
user, system, wall = map(float, open(base + ".time").read().split()[-3:])
beats = [b["beat_index"] for b in p["heartbeat"]]
in_order = all(b2 == b1 + 1 for b1, b2 in zip(beats, beats[1:]))
print(f"== {name}: wall {r['wall_s']:.1f} s, simulated {r['sim_s']:.1f} s (factor {r['sim_s']/r['wall_s']:.2f})")
print(f"   CPU /usr/bin/time: {100*(user+system)/wall:.2f} % of one core (user {user} s, sys {system} s, incl. start-up)")
print(f"   CPU node (/proc, run only): {r['cpu_percent_of_one_core']:.2f} %")
print(f"   interval jitter p50/p99/max: {r['interval_jitter']['p50_us']}/{r['interval_jitter']['p99_us']}/{r['interval_jitter']['max_us']} us over {r['ticks']} ticks")
print(f"   publish lateness p50/p99/max: {r['publish_lateness']['p50_us']}/{r['publish_lateness']['p99_us']}/{r['publish_lateness']['max_us']} us")
print(f"   late ticks {r['late_ticks']}, dropped publications {r['dropped_publications']}")
print(f"   drift at last tick {1e3*r['drift_at_last_tick_s']:.3f} ms (max lag after a tick {1e3*r['max_lag_s']:.3f} ms)")
print(f"   Cyclone: {len(p['blood_pressure'])} blood_pressure, {p['neural_activity_count']} neural_activity, {len(beats)} beats (in order: {in_order}), {p['ecg_sample_count']} ecg samples in {p['ecg_block_count']} blocks")
print(f"   latency to Cyclone p50/p99/max: {p['latency_us_p50']:.0f}/{p['latency_us_p99']:.0f}/{p['latency_us_max']:.0f} us")
print(f"   stamp - arrival, first/last tenth median: {p['offset_us_first_tenth_median']:.0f}/{p['offset_us_last_tenth_median']:.0f} us")
PY
}

rclpy_case() { # seconds: the node at real time, an rclpy (Fast DDS) subscriber on blood_pressure
  local secs="$1" before; before="$(cpu_line)"
  "$BIN" node --duration-s "$((secs + 15))" ${NODE_ARGS:-} 2> "$OUT/rclpy.log" &
  local node_pid=$!
  (
    set +u # colcon's setup.bash reads unset variables
    # shellcheck disable=SC1091
    source "$ROS2_ENV/ws/install/setup.bash"
    env -u ROS_LOCALHOST_ONLY RMW_IMPLEMENTATION=rmw_fastrtps_cpp ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \
      "$ROS2_ENV/venv/bin/python" "$ROOT/tests/interop/rclpy_peer.py" latency --seconds "$secs" > "$OUT/rclpy.peer.json"
  )
  kill -TERM "$node_pid"
  wait "$node_pid" || true
  echo "== rclpy: hypervisor steal $(steal_percent "$before" "$(cpu_line)") % of CPU time, load $(cut -d' ' -f1-3 /proc/loadavg)"
  "$ROS2_ENV/venv/bin/python" - "$OUT/rclpy.peer.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
def fig(name):
    s = p[name]
    return f"{s['p50']:.0f}/{s['p99']:.0f}/{s['max']:.0f} us" if s["count"] else "none"
print(f"== rclpy (Fast DDS, {p['rmw']}): {p['count']} blood_pressure samples in {p['seconds']:.1f} s ({p['rate_hz']:.1f} Hz)")
print(f"   latency to rclpy, receive - header.stamp p50/p99/max: {fig('receive_minus_stamp_us')}")
print(f"   transport, receive - source timestamp p50/p99/max: {fig('receive_minus_source_us')}")
print(f"   Python callback - header.stamp p50/p99/max: {fig('callback_minus_stamp_us')}")
PY
}

echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg); node args: ${NODE_ARGS:-none}; peer args: ${PEER_ARGS:-none}"
"$BIN" bench --skip-model --skip-sweep --wakeup-s "$((SECONDS_RT / 3 > 10 ? SECONDS_RT / 3 : 10))"
run_case realtime 1 "$SECONDS_RT" "$((SECONDS_RT - 5))"
FAST=$((SECONDS_RT / 3 > 10 ? SECONDS_RT / 3 : 10))
run_case scale100 100 "$FAST" "$((FAST - 5))"
if [ "${RCLPY:-1}" != 0 ]; then
  rclpy_case "$SECONDS_RT"
fi
rm -rf "$OUT"
