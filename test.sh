#!/usr/bin/env bash
# The tests: set up (with the test and docs extras, Graphviz and Chromium), then run the
# whole suite.
set -euo pipefail
cd "$(dirname "$0")"
source ./setup.sh tests
# One worker per core; a test module's tests stay on one worker (tests/conftest.py), so a
# closed-loop run that several tests share (module-scoped fixtures) is made once.
exec .venv/bin/python -m pytest -q -n auto --dist loadgroup "$@"
