#!/usr/bin/env bash
# Stochastic delays (the paper's experiment): θ = 3 ± 1 s on both branches, a new ξ at every
# beat (NOISE_MODE=per-step for the continuous variant), seeded. Real time.
set -euo pipefail
source "$(dirname "$0")/common.sh"
run_node --preset printed \
  --set model.theta_cna_s=3.0 --set model.theta_vna_s=3.0 \
  --set model.xi_cna_s="${XI_S:-1.0}" --set model.xi_vna_s="${XI_S:-1.0}" \
  --set model.noise_mode="${NOISE_MODE:-per-beat}" --set seed="${SEED:-1}" "$@"
