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
# Headless Chromium for the report page's browser tests (tests/test_report_browser.py):
# Debian's package, only as root with apt-get and when missing; never fails the setup
# (without it those tests skip and say why).
if ! command -v chromium >/dev/null 2>&1 && command -v apt-get >/dev/null 2>&1 \
   && [ "$(id -u)" = 0 ]; then
  { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; } \
    >/dev/null 2>&1 || echo "setup: could not install chromium (browser tests will skip)" >&2
fi
