#!/usr/bin/env bash
# Creates the Python virtual environment the interoperability tests use (.venv at the repository
# root): Eclipse Cyclone DDS's Python binding and the independent MCAP readers, at the versions
# pinned in tests/requirements.txt. Needs python3 (≥ 3.10) with venv and a package index.
set -euo pipefail
cd "$(dirname "$0")/.."
python="${PYTHON:-python3}"
if [ ! -x .venv/bin/python ]; then
  "$python" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install --quiet -r tests/requirements.txt
.venv/bin/python - <<'PY'
import importlib
for name in ("cyclonedds", "mcap", "mcap_ros2", "rosbags", "rosidl_adapter", "yaml"):
    try:
        importlib.import_module(name)
        print(f"  {name}: ok")
    except Exception as exc:  # report every missing piece, then fail
        print(f"  {name}: MISSING ({exc})")
        raise SystemExit(1)
PY
echo "venv ready: $(pwd)/.venv"
