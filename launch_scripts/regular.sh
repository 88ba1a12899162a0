#!/usr/bin/env bash
# Regular heart rate: delays 1.65/1.65 s, respiration off, no noise — a constant RR interval
# (about 0.95 s with the printed parameters). Real time. Extra arguments go to `sh_cardio node`.
set -euo pipefail
source "$(dirname "$0")/common.sh"
run_node --preset printed \
  --set model.theta_cna_s=1.65 --set model.theta_vna_s=1.65 \
  --set model.xi_cna_s=0 --set model.xi_vna_s=0 --set model.respiration=false "$@"
