#!/usr/bin/env bash
# The tests: set up, then run the whole suite.
set -euo pipefail
cd "$(dirname "$0")"
source ./setup.sh
exec .venv/bin/python -m pytest -q "$@"
