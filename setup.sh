#!/usr/bin/env bash
# Set-up on a fresh machine (Python 3.11, pip, apt): a virtual environment in .venv with
# the package and its test extra. Sourced by run.sh and test.sh; safe to run again.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
PYTHON=${PYTHON:-python3}

# System packages: Graphviz's dot renders the diagram, Chromium opens the Meshcat replay
# in the tests. Installed with apt when missing (as root, or through sudo).
missing=()
command -v dot >/dev/null 2>&1 || missing+=(graphviz)
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
if [ ${#missing[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  echo "setup: installing ${missing[*]} with apt-get" >&2
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
    "${missing[@]}" >/dev/null
fi
if [ ! -x .venv/bin/python ]; then
  "$PYTHON" -m venv .venv
fi
stamp=.venv/.installed
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -e ".[test]"
  # The blocks' compiled kernels, once, into numba's on-disk cache (grinding/compiled.py):
  # their first compilation takes tens of seconds, later processes load them.
  .venv/bin/grinding check --steps 2 >/dev/null
  touch "$stamp"
fi
