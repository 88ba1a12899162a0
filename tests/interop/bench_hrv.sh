#!/usr/bin/env bash
# Benchmark of the live HRV node (the figures of docs/HRV.md, "Live node"). Not a test: it prints
# numbers, it asserts nothing. Everything stays on loopback, in a private network namespace.
#
#   bash tests/interop/bench_hrv.sh [SECONDS]       (default 60 per case)
#
# The simulator (`sh_cardio node`, stochastic delays with respiration) feeds `sh_cardio hrv`
# (300 s window, NeuroKit2 method) over DDS; the hrv node's shutdown report (--report) gives,
# over every update a beat made due, the time from the beat read off DDS to its hrv message
# published (p50/p99/max), and the analysis alone. Cases:
#   1. time_scale 20, update_period_s 0.5: almost every beat triggers an update of a full
#      window (about 20 updates per wall second);
#   2. time_scale 100, update_period_s 5 (the default): a fast stream, 20 updates per wall s;
#   3. time_scale 1, the defaults: what a real patient gives (few updates: SECONDS/5).
# Needs target/release/sh_cardio (cargo build --release).
#
# As root the script re-runs itself under `unshare -n` (no DDS packet can leave the machine);
# otherwise it refuses (scripts/private-network.sh).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/../.." && pwd)"
source "$ROOT/scripts/private-network.sh"
in_private_network "$0" "$@"
BIN="${SH_CARDIO:-$ROOT/target/release/sh_cardio}"
SECONDS_CASE="${1:-60}"
OUT="$(mktemp -d)"
export ROS_LOCALHOST_ONLY=1 ROS_DOMAIN_ID="${BENCH_DOMAIN:-96}"
unset ROS_AUTOMATIC_DISCOVERY_RANGE
SOURCE=(--set model.theta_cna_s=3.0 --set model.theta_vna_s=3.0 --set model.xi_cna_s=1.0
  --set model.xi_vna_s=1.0 --set model.respiration=true)

hrv_case() { # name time_scale update_period_s
  local name="$1" scale="$2" period="$3"
  "$BIN" hrv --duration-s "$((SECONDS_CASE + 2))" --report "$OUT/$name.json" \
    --ros-args -p "update_period_s:=$period" -- 2> "$OUT/$name.hrv.log" &
  local hrv_pid=$!
  sleep 1
  "$BIN" node "${SOURCE[@]}" --time-scale "$scale" --duration-s "$SECONDS_CASE" 2> "$OUT/$name.node.log"
  wait "$hrv_pid"
  echo "== $name: time_scale $scale, update_period_s $period, load $(cut -d' ' -f1-3 /proc/loadavg)"
  python3 - "$OUT/$name.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
b, a = r["beat_to_publish"], r["analysis"]
print(f"   {r['received']} heartbeats ({r['accepted']} accepted, {r['refused']} refused, {r['missing']} missing), {r['updates']} updates, {r['publish_failures']} not sent")
print(f"   beat read -> hrv published p50/p99/max: {b['p50_us']}/{b['p99_us']}/{b['max_us']} us")
print(f"   analysis alone p50/p99/max:            {a['p50_us']}/{a['p99_us']}/{a['max_us']} us")
PY
}

echo "machine: $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
hrv_case dense 20 0.5
hrv_case scale100 100 5
hrv_case realtime 1 5
rm -rf "$OUT"
