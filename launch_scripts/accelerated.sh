#!/usr/bin/env bash
# Accelerated run: TIME_SCALE (default 100) simulated seconds per wall second, publishing /clock
# so `use_sim_time` subscribers follow; every beat is still published on heartbeat. Stops after
# DURATION_S wall seconds if set. Extra arguments go to `sh_cardio node`.
set -euo pipefail
source "$(dirname "$0")/common.sh"
args=(--time-scale "${TIME_SCALE:-100}")
if [ -n "${DURATION_S:-}" ]; then args+=(--duration-s "$DURATION_S"); fi
run_node "${args[@]}" "$@"
