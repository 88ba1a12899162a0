#!/usr/bin/env bash
# The simulator and the live HRV node side by side: `sh_cardio node ARGS...` and `sh_cardio hrv`
# in the same namespace (NAMESPACE, default the root), so the hrv node reads this simulator's
# heartbeat and publishes hrv beside it. Extra arguments go to `sh_cardio node`; HRV_ARGS (one
# string, split on spaces) to `sh_cardio hrv`, e.g.
#   HRV_ARGS="--ros-args -p window_s:=60 --" launch_scripts/with_hrv.sh --time-scale 10
# Ctrl-C (or SIGTERM) stops both; when either ends, the other is stopped too.
set -euo pipefail
source "$(dirname "$0")/common.sh"
NS=()
if [ -n "${NAMESPACE:-}" ]; then NS=(--namespace "$NAMESPACE"); fi
read -r -a HRV_EXTRA <<< "${HRV_ARGS:-}"
echo "+ $SH_CARDIO node ${NS[*]} $* & $SH_CARDIO hrv ${NS[*]} ${HRV_EXTRA[*]}" >&2
"$SH_CARDIO" node "${NS[@]}" "$@" &
SIM=$!
"$SH_CARDIO" hrv "${NS[@]}" "${HRV_EXTRA[@]}" &
HRV=$!
stop() { kill -TERM "$SIM" "$HRV" 2>/dev/null || true; }
trap stop INT TERM
status=0
wait -n "$SIM" "$HRV" || status=$?
stop
wait "$SIM" 2>/dev/null || true
wait "$HRV" 2>/dev/null || true
exit "$status"
