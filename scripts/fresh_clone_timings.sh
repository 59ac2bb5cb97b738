#!/usr/bin/env bash
# The timings a newcomer sees: a fresh clone of this checkout's HEAD in a temporary folder,
# then `bash run.sh` and `bash test.sh` there, each timed as a whole (install included), with
# the machine's cores and load beside them. Usage: bash scripts/fresh_clone_timings.sh
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
git clone --quiet "$repo" "$work/grinding"
cd "$work/grinding"
echo "fresh clone of $(git -C "$repo" describe --always --dirty) on $(nproc) cores"
for command in run.sh test.sh; do
  load=$(cut -d' ' -f1 /proc/loadavg)
  start=$(date +%s)
  status=0
  bash "$command" >"$work/$command.log" 2>&1 || status=$?
  seconds=$(( $(date +%s) - start ))
  printf 'bash %-8s exit %d in %d min %02d s (load average %s at the start)\n' \
    "$command" "$status" $((seconds / 60)) $((seconds % 60)) "$load"
  [ "$status" -eq 0 ] || { tail -n 20 "$work/$command.log"; exit "$status"; }
done
tail -n 1 "$work/test.sh.log"
