# Sourced by the bench scripts (scripts/bench-*.sh, tests/interop/bench_*.sh): every DDS process
# of a benchmark runs in a private network namespace whose only interface is loopback, so no DDS
# packet can reach the machine's network. As root (with unshare and ip) the calling script is
# run again inside a new namespace (`unshare -n`, loopback up with multicast, the multicast
# route on lo); otherwise it refuses: there is no second-best confinement by settings.
#
#   source "$ROOT/scripts/private-network.sh"
#   in_private_network "$0" ARGS...       (returns at once inside the namespace)
in_private_network() {
  if [ -n "${BENCH_IN_NAMESPACE:-}" ]; then
    return 0
  fi
  if [ "$(id -u)" = 0 ] && command -v unshare > /dev/null && command -v ip > /dev/null; then
    export BENCH_IN_NAMESPACE=1
    exec unshare -n bash -c 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec bash "$0" "$@"' "$@"
  fi
  echo "refusing: $(basename "$1") needs a private network namespace (run it as root, with unshare and ip), so that no DDS traffic reaches the network" >&2
  exit 1
}
