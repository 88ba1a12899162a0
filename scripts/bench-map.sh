#!/usr/bin/env bash
# Speed of `sh_cardio map` (a benchmark, not a test): prints the figures docs/MAP.md quotes.
#
#   bash scripts/bench-map.sh [BINARY]     (default target/release/sh_cardio; build it first)
#
# 1. Throughput and parallel efficiency: a 10 × 4 map of 1000-s runs (500 s discarded, the
#    paper's settings, 40 runs) with --threads 1 and with --threads 2; points per CPU-second from
#    user + system time. Parallel efficiency two ways: from wall time, (wall₁ / wall₂) / 2, which
#    on a machine shared with other work measures the contention as much as the program; and from
#    CPU time, (points per CPU-s at 2 threads) / (at 1 thread), the cost of running in parallel
#    on cores one has to oneself (a cluster's allocation).
# 2. Shard overhead: the same 100-point shard twice, with 1000-s runs and with 0.001-s runs (no
#    beat: what is left is start-up, grid checks, the Parquet write, fsync and rename).
# 3. Projection: a 200 × 200 map with 10 seeds per point (400 000 runs of 1000 s) on 100 cores,
#    from the measured points per CPU-second and each efficiency.
set -euo pipefail
cd "$(dirname "$0")/.."
bin="${1:-target/release/sh_cardio}"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# wall user sys of one map run
timed() {
  /usr/bin/time -f "%e %U %S" -o "$work/time" "$bin" map "$@" > /dev/null
  cat "$work/time"
}

grid=(--x theta_cna_s=0.5:5:0.5 --y theta_vna_s=1,1.65,2.5,3)
read -r wall1 user1 sys1 < <(timed "${grid[@]}" --threads 1 --out "$work/t1")
read -r wall2 user2 sys2 < <(timed "${grid[@]}" --threads 2 --out "$work/t2")
cmp -s "$work/t1/map.parquet" "$work/t2/map.parquet" && same=yes || same=NO
hundred=(--x theta_cna_s=0.5:5:0.5 --y theta_vna_s=0.5:5:0.5 --threads 1 --shard 0/1)
read -r wall_c user_c sys_c < <(timed "${hundred[@]}" --out "$work/c")
read -r wall_o user_o sys_o < <(timed "${hundred[@]}" --duration-s 0.001 --transient-s 0 --out "$work/o")

python3 - "$wall1" "$user1" "$sys1" "$wall2" "$user2" "$sys2" "$wall_c" "$wall_o" "$same" <<'PY'
import sys
w1, u1, s1, w2, u2, s2, wc, wo = map(float, sys.argv[1:9])
same = sys.argv[9]
runs = 40
per_cpu_s_1 = runs / (u1 + s1)
per_cpu_s_2 = runs / (u2 + s2)
eff = (w1 / w2) / 2
eff_cpu = min(per_cpu_s_2 / per_cpu_s_1, 1.0)
sim_s_per_cpu_s = per_cpu_s_1 * 1000
overhead = wo / (wc - wo)
total_runs = 200 * 200 * 10
cores = 100
wall_h = total_runs / (per_cpu_s_1 * cores * eff) / 3600
wall_h_cpu = total_runs / (per_cpu_s_1 * cores * eff_cpu) / 3600
print("| measured | value |")
print("|---|---|")
print(f"| 40 runs of 1000 s, 1 thread: wall / CPU | {w1:.1f} s / {u1 + s1:.1f} s |")
print(f"| 40 runs of 1000 s, 2 threads: wall / CPU | {w2:.1f} s / {u2 + s2:.1f} s |")
print(f"| points (1000-s runs) per CPU-second, 1 / 2 threads | {per_cpu_s_1:.2f} / {per_cpu_s_2:.2f} (≈ {sim_s_per_cpu_s:.0f} simulated s per CPU-s) |")
print(f"| parallel efficiency on 2 cores from wall time, (wall₁ / wall₂) / 2 | {eff:.2f} |")
print(f"| parallel efficiency from CPU time, points per CPU-s at 2 / at 1 thread (capped at 1) | {eff_cpu:.2f} |")
print(f"| map.parquet at 1 and 2 threads identical | {same} |")
print(f"| 100-point shard (1 thread): with 1000-s runs / with 0.001-s runs | {wc:.1f} s / {wo:.2f} s wall |")
print(f"| shard overhead (start-up + Parquet write) / compute, 100 points | {100 * overhead:.2f} % |")
print(f"| projected 200 × 200 × 10 seeds (4·10⁵ runs of 1000 s) on 100 dedicated cores | {60 * wall_h_cpu:.0f} min wall (= 4·10⁵ / ({per_cpu_s_1:.2f} × 100 × {eff_cpu:.2f})), plus the shard overhead above |")
print(f"| … with the wall-time efficiency measured here instead | {60 * wall_h:.0f} min wall (× {eff:.2f}) |")
PY
