#!/usr/bin/env bash
# Creates the Python virtual environment of the Cyclone DDS and MCAP interoperability tests:
# Eclipse Cyclone DDS's Python binding, the independent MCAP readers, ROS 2's .msg parser and
# PyYAML, NeuroKit2 and pyHRV (the HRV references), pyarrow and polars (the Parquet readers),
# wfdb (the WFDB reader and XQRS), pyedflib and edfio (the EDF+ readers), websockets (the live
# view's Foxglove WebSocket client), at the versions pinned in tests/requirements.txt and
# tests/requirements-nodeps.txt (installed without their declared dependencies; that file says
# why).
#
#   bash scripts/setup-venv.sh [DIR]     (DIR defaults to .venv at the repository root)
#
# The tests call it themselves on first use (tests/sandbox/mod.rs, into target/tmp/test-env/),
# so running it by hand is only needed to use the peers outside the tests. Needs python3
# (>= 3.10, or $PYTHON) with venv and a package index.
set -euo pipefail
cd "$(dirname "$0")/.."
python="${PYTHON:-python3}"
dir="${1:-.venv}"
started=$SECONDS
if [ ! -x "$dir/bin/python" ]; then
  echo "[$((SECONDS - started)) s] python -m venv $dir ($("$python" --version 2>&1))"
  "$python" -m venv "$dir"
fi
echo "[$((SECONDS - started)) s] pip install -r tests/requirements.txt"
"$dir/bin/python" -m pip install --quiet --disable-pip-version-check --upgrade pip
"$dir/bin/python" -m pip install --quiet --disable-pip-version-check -r tests/requirements.txt
echo "[$((SECONDS - started)) s] pip install --no-deps -r tests/requirements-nodeps.txt"
"$dir/bin/python" -m pip install --quiet --disable-pip-version-check --no-deps -r tests/requirements-nodeps.txt
"$dir/bin/python" - <<'PY'
import importlib
for name in ("cyclonedds", "mcap", "mcap_ros2", "rosbags", "rosidl_adapter", "yaml", "neurokit2", "wfdb",
             "pyhrv.time_domain", "pyhrv.frequency_domain", "pyhrv.nonlinear", "pyarrow.parquet",
             "polars", "websockets.sync.client", "pyedflib", "edfio"):
    try:
        importlib.import_module(name)
        print(f"  {name}: ok")
    except Exception as exc:  # report every missing piece, then fail
        print(f"  {name}: MISSING ({exc})")
        raise SystemExit(1)
PY
echo "[$((SECONDS - started)) s] venv ready: $dir"
