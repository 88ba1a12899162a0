#!/usr/bin/env bash
# One shard of a regime map per Slurm array task: `sh_cardio map` takes its shard from
# SLURM_ARRAY_TASK_ID / SLURM_ARRAY_TASK_COUNT (every N-th point) and writes OUT_DIR/shard-K-of-N.parquet.
#
#   sbatch --array=0-99 launch_scripts/map.sbatch OUT_DIR --x theta_cna_s=0:4:0.02 \
#       --y theta_vna_s=0:4:0.02 --seeds 10 --xi-cna 1 --xi-vna 1
#   sh_cardio map merge OUT_DIR        # after the array: checks, lists missing shards, merges
#
# Resubmitting the same command (or only the missing tasks, e.g. --array=3,17) recomputes only
# the shards whose files are missing: a complete shard is skipped. Every task must get the same
# map arguments. $SH_CARDIO names the binary (default: sh_cardio on PATH); threads follow
# --cpus-per-task. Guide: docs/MAP.md.
#SBATCH --job-name=sh_cardio-map
#SBATCH --cpus-per-task=1
#SBATCH --output=slurm-map-%A_%a.out
set -euo pipefail
out="${1:?usage: sbatch --array=0-N map.sbatch OUT_DIR MAP_ARGUMENTS...}"
shift
exec "${SH_CARDIO:-sh_cardio}" map --out "$out" --threads "${SLURM_CPUS_PER_TASK:-1}" "$@"
