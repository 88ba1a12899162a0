#!/usr/bin/env bash
# Oscillating regime: θ_cNa = 3 s (θ_vNa = 1.65 s) gives Mayer-like waves of the RR interval with a
# period of roughly 10 s. Real time. Extra arguments go to `sh_cardio node`.
set -euo pipefail
source "$(dirname "$0")/common.sh"
run_node --preset printed \
  --set model.theta_cna_s=3.0 --set model.theta_vna_s=1.65 \
  --set model.xi_cna_s=0 --set model.xi_vna_s=0 "$@"
