#!/usr/bin/env bash
# The main job: set up (the package alone: no test tools, no browser), then run the paper's
# scenario; figures, metrics and logs go to out/paper.
set -euo pipefail
cd "$(dirname "$0")"
source ./setup.sh main
exec .venv/bin/grinding run --out "${OUT:-out/paper}" "$@"
