#!/usr/bin/env bash
# The ward's scaling table (docs/WARD.md, "Scale"): `sh_cardio cohort` with N patients at real
# time and default rates, one Cyclone DDS subscriber (tests/interop/ward_bench_peer.py) on every
# sample topic of every patient. Not a test: it prints figures and asserts nothing.
#
#   bash scripts/bench-ward.sh [SECONDS] [N...]      (default 30 s; N = 1 10 50 100 200 500)
#   COHORT_ARGS="--set node.ecg_enabled=false" bash scripts/bench-ward.sh 30 100
#   PEER_NICE=19 bash scripts/bench-ward.sh 30 100     (the subscriber at a lower CPU priority)
#   BENCH_KEEP=/tmp/ward-bench bash scripts/bench-ward.sh 30 100   (keep reports and logs)
#
# Per N: time until every reader matched (discovery), process CPU of the ward (its own report:
# getrusage of the whole process) as % of one core, per patient and per published sample; the
# same over the measured window alone (`steady_*`: the subscriber reads the ward's
# /proc/PID/stat when every reader has matched and again at the end); late ticks and dropped
# publications (the ward's report); beats lost at the subscriber (gaps in beat_index); the
# ward's peak RSS (VmHWM) per patient; the hypervisor's steal over the run
# (`/proc/stat`, % of all cores' time: a virtual CPU that the host did not run, the stalls behind
# late ticks on a VM); what the subscriber took.
# The whole-run figures (`cpu_%`, `us/message`) include start-up and discovery (the ward runs
# SECONDS after the subscriber matched; the report's CPU and wall are the whole run), which at
# N = 100 is a large part of a 40-s run: the `steady_*` columns are the ward at work.
#
# Every DDS process runs in a private network namespace with loopback only: as root the script
# re-runs itself under `unshare -n`; otherwise it refuses (no DDS traffic may reach the network).
set -euo pipefail
ROOT="$(cd "$(dirname "$0")/.." && pwd)"
SECONDS_RUN="${1:-30}"
shift || true
NS=("$@")
[ ${#NS[@]} -gt 0 ] || NS=(1 10 50 100 200 500)
if [ -z "${SH_CARDIO_PYTHON:-}" ]; then # the Cyclone DDS venv, made before the namespace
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
source "$ROOT/scripts/private-network.sh"
in_private_network "$0" "$SECONDS_RUN" "${NS[@]}"
BIN="${SH_CARDIO:-$ROOT/target/release/sh_cardio}"
PY="$SH_CARDIO_PYTHON"
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-57}" ROS_LOCALHOST_ONLY=1 RUST_LOG=sh_cardio=warn
export CYCLONEDDS_URI='<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface address="127.0.0.1" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>'
ECG_FLAG=""
if grep -q "class Ecg_" "$ROOT/tests/interop/cyclone_peer.py" && ! echo "${COHORT_ARGS:-}" | grep -q "ecg_enabled=false"; then
  ECG_FLAG="--ecg"
fi
# ecg messages per patient per second: one block per ecg_block_s (default 0.05 s), or one per
# 100-Hz tick with ecg_block_s 0
ECG_BLOCK_S="$(echo "${COHORT_ARGS:-}" | sed -n 's/.*node\.ecg_block_s=\([0-9.]*\).*/\1/p')"
ECG_BLOCK_S="${ECG_BLOCK_S:-0.05}"
TMP="$(mktemp -d)"
# BENCH_KEEP=DIR keeps the ward's reports and logs and the subscriber's output there
trap 'if [ -n "${BENCH_KEEP:-}" ]; then mkdir -p "$BENCH_KEEP" && cp -r "$TMP"/. "$BENCH_KEEP"/; fi; rm -rf "$TMP"' EXIT
printf '%s\n' "ward scaling, ${SECONDS_RUN} s per N after discovery, $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), ecg_block_s ${ECG_BLOCK_S}, subscriber nice ${PEER_NICE:-0}"
printf '%-5s %-12s %-10s %-12s %-14s %-12s %-13s %-10s %-9s %-11s %-12s %-8s %s\n' N discovery_s cpu_% cpu_%/pat us/message steady_cpu_% steady_us/msg late_ticks dropped beats_lost RSS_MB/pat steal_% taken
# "steal total" of every core from /proc/stat's first line, in clock ticks
cpu_ticks() { awk '/^cpu / {t = 0; for (i = 2; i <= NF; i++) t += $i; print $9, t; exit}' /proc/stat; }
for N in "${NS[@]}"; do
  REPORT="$TMP/report-$N.json"
  read -r STEAL0 TOTAL0 < <(cpu_ticks)
  # shellcheck disable=SC2086
  "$BIN" cohort --patients "$N" --graph-wait-s 0 --report "$REPORT" ${COHORT_ARGS:-} 2> "$TMP/ward-$N.err" &
  WARD=$!
  nice -n "${PEER_NICE:-0}" "$PY" "$ROOT/tests/interop/ward_bench_peer.py" "$ROS_DOMAIN_ID" "$N" "$SECONDS_RUN" $ECG_FLAG --watch-pid "$WARD" > "$TMP/peer-$N.out" 2> "$TMP/peer-$N.err" || true
  HWM_KB=$(awk '/VmHWM/ {print $2}' "/proc/$WARD/status" 2> /dev/null || echo 0)
  kill -INT "$WARD" 2> /dev/null || true
  wait "$WARD" || true
  read -r STEAL1 TOTAL1 < <(cpu_ticks)
  STEAL_PCT=$(awk -v s=$((STEAL1 - STEAL0)) -v t=$((TOTAL1 - TOTAL0)) 'BEGIN {printf "%.2f", (t > 0) ? 100 * s / t : 0}')
  if [ ! -s "$REPORT" ] || ! tail -n1 "$TMP/peer-$N.out" | grep -q '^{'; then
    echo "N=$N: no figures"; tail -n 5 "$TMP/ward-$N.err" "$TMP/peer-$N.err"; continue
  fi
  tail -n1 "$TMP/peer-$N.out" > "$TMP/peer-$N.json"
  python3 - "$N" "$REPORT" "$TMP/peer-$N.json" "$HWM_KB" "$ECG_BLOCK_S" "$STEAL_PCT" << 'EOF'
import json, sys
n, report, peer, hwm_kb = int(sys.argv[1]), json.load(open(sys.argv[2])), json.load(open(sys.argv[3])), int(sys.argv[4])
block_s, steal_pct = float(sys.argv[5]), float(sys.argv[6])
wall, cpu = report["wall_s"], report["process_cpu_s"] or 0.0
# Messages published per second at default rates: blood_pressure and neural_activity at 100 Hz,
# ecg (when on) one block per ecg_block_s (100/s at 0), heartbeat about 1.2 Hz, status 1 Hz, per patient.
ecg_rate = (1.0 / block_s if block_s > 0 else 100.0) if "ecg" in peer["samples"] else 0.0
rate = 100 + 100 + 1.2 + 1 + ecg_rate
per_sample_us = cpu / (rate * n * wall) * 1e6 if wall else float("nan")
# the steady state: the ward's CPU over the measured window alone (every reader matched)
window_s, window_cpu = peer["seconds"], peer.get("watched_cpu_s") or 0.0
steady_us = window_cpu / (rate * n * window_s) * 1e6 if window_s else float("nan")
taken = " ".join(f"{k}={v}" for k, v in peer["samples"].items())
print(f"{n:<5} {peer['discovery_s']:<12.1f} {100*cpu/wall:<10.1f} {100*cpu/wall/n:<12.3f} {per_sample_us:<14.1f} "
      f"{100*window_cpu/window_s:<12.1f} {steady_us:<13.1f} "
      f"{report['late_ticks']:<10} {report['dropped_publications']:<9} {peer['beats_lost']:<11} {hwm_kb/1024/n:<12.2f} {steal_pct:<8.2f} {taken}")
EOF
done
