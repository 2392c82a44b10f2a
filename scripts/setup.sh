#!/usr/bin/env bash
# Create (or update) .venv in the checkout and install affordance with its dev extra.
# Torch is pinned to the CPU wheel first so that pip never pulls a multi-GB CUDA build;
# see README "GPU" for the CUDA variant.
set -euo pipefail
cd "$(dirname "$0")/.."
PY="${PYTHON:-python3.11}"
command -v "$PY" >/dev/null 2>&1 || PY=python3
if [ ! -x .venv/bin/python ]; then
  "$PY" -m venv .venv
fi
stamp=.venv/.affordance-installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet "torch==${AFFORDANCE_TORCH_VERSION:-2.13.0}"
  .venv/bin/python -m pip install --quiet -e ".[dev]"
  touch "$stamp"
fi
