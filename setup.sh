#!/usr/bin/env bash
# Set-up on a fresh machine (Python 3.11, pip, apt): a virtual environment in .venv with the
# package. Sourced by run.sh and test.sh; safe to run again.
#   bash setup.sh main    the package alone: what `grinding run` needs (run.sh)
#   bash setup.sh tests   also the test and docs extras, Graphviz (`grinding graph`, its tests)
#                         and Chromium (the tests open the Meshcat replay in it) (test.sh;
#                         the default)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"
PYTHON=${PYTHON:-python3}
purpose=${1:-tests}
case "$purpose" in
  main) extras="" ;;
  tests) extras="[test,docs]" ;;
  *) echo "setup.sh: unknown purpose '$purpose' (main or tests)" >&2; exit 2 ;;
esac

# System packages, installed with apt when missing (as root, or through sudo).
missing=()
if [ "$purpose" = tests ]; then
  command -v dot >/dev/null 2>&1 || missing+=(graphviz)
  command -v chromium >/dev/null 2>&1 || missing+=(chromium)
fi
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
# One stamp per purpose; the tests' install holds the main job's too.
stamp=.venv/.installed-$purpose
if [ "$purpose" = main ] && [ -f .venv/.installed-tests ]; then
  stamp=.venv/.installed-tests
fi
if [ ! -f "$stamp" ] || [ pyproject.toml -nt "$stamp" ]; then
  .venv/bin/python -m pip install --quiet --upgrade pip
  .venv/bin/python -m pip install --quiet -e ".$extras"
  # The blocks' compiled kernels, once, into numba's on-disk cache (grinding/compiled.py):
  # their first compilation takes tens of seconds, later processes load them.
  .venv/bin/grinding check --steps 2 >/dev/null
  touch "$stamp"
fi
