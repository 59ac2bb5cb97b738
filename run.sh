#!/usr/bin/env bash
# The main job: set up, then run the paper's scenario; figures and metrics go to out/paper.
set -euo pipefail
cd "$(dirname "$0")"
source ./setup.sh
exec .venv/bin/grinding run --out "${OUT:-out/paper}" "$@"
