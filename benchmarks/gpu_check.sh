#!/usr/bin/env bash
# The GPU check as one command (see benchmarks/gpu_check.py): from the repository root,
#   benchmarks/gpu_check.sh            on a CUDA machine (installs requirements-gpu.lock)
#   benchmarks/gpu_check.sh --smoke    tiny sizes on Warp's CPU device (no install)
# Python: $PY, else .venv/bin/python (created with python3.11 when missing).
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PY:-.venv/bin/python}"
if [ ! -x "$PY" ]; then
  python3.11 -m venv .venv
  PY=.venv/bin/python
fi
exec "$PY" -m benchmarks.gpu_check "$@"
