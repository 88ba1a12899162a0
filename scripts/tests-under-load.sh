#!/usr/bin/env bash
# Runs tests ROUNDS times in a row with one CPU hog per core busy throughout: the check that the
# suite's assertions are counts, orders and exact values, not wall-time figures that load can
# break (issue 16, "Tests that cannot fail by chance"). Not run by CI; prints each round's results
# and the load average, and exits non-zero if any round failed.
#
#   bash scripts/tests-under-load.sh [ROUNDS] [CARGO TEST ARGS...]
#   bash scripts/tests-under-load.sh 3 --test node_topics --test record_node   # what the issue named
#   bash scripts/tests-under-load.sh 1                                         # the whole suite once
#
# The tests put every DDS process in a private network namespace themselves (tests/sandbox).
set -uo pipefail
cd "$(dirname "$0")/.."
ROUNDS="${1:-3}"
shift || true
HOGS=()
for _ in $(seq "$(nproc)"); do
  sh -c 'while :; do :; done' &
  HOGS+=($!)
done
trap 'kill "${HOGS[@]}" 2> /dev/null' EXIT
failed=0
for round in $(seq "$ROUNDS"); do
  echo "== round $round of $ROUNDS, $(date +%T), load $(cut -d' ' -f1-3 /proc/loadavg), ${#HOGS[@]} hogs"
  log="$(mktemp)"
  cargo test --release "$@" > "$log" 2>&1
  status=$?
  grep -E '^     Running|^test result|FAILED|panicked' "$log"
  awk '/^test result/ {p += $4; f += $6} END {printf "round total: %d passed, %d failed\n", p, f}' "$log"
  if [ "$status" -ne 0 ]; then
    failed=1
    echo "round $round: cargo test exit $status (log kept: $log)"
  else
    rm -f "$log"
  fi
done
echo "== end $(date +%T), load $(cut -d' ' -f1-3 /proc/loadavg)"
exit "$failed"
