#!/usr/bin/env bash
# Times the README's test command as CI runs it: a clean clone of HEAD with CI=true, ../shared
# beside it when this checkout has one (so the real-data tests run, as in CI), an empty ccache (a
# fresh machine's cold build), each step of the workflow timed alone. Outside CI; the machine
# should be otherwise idle. docs/measurements.md ("CI time budget") has the figures.
#   scripts/ci_time.sh [WORK_DIR]     (default: a new folder under /tmp)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d /tmp/terrascope-ci-time.XXXXXX)}
mkdir -p "$work"
rm -rf "$work/main" "$work/ccache"
git clone -q "$root" "$work/main"
if [[ -d $root/../shared && ! -e $work/shared ]]; then ln -s "$(cd "$root/../shared" && pwd)" "$work/shared"; fi
cd "$work/main"
export CI=true CCACHE_DIR=$work/ccache
step() {  # NAME COMMAND…: runs it, its output to NAME.log, and prints its wall time
  local name=$1 start end
  shift
  start=$(date +%s)
  "$@" > "$work/$name.log" 2>&1 || { echo "$name failed (rc $?): see $work/$name.log" >&2; exit 1; }
  end=$(date +%s)
  echo "$name $((end - start)) s"
}
echo "commit $(git rev-parse --short HEAD), in $work"
total_start=$(date +%s)
step deps ./packaging/install-deps.sh
step configure cmake --preset dev
step build cmake --build --preset dev
step tests ctest --preset dev
echo "total $(($(date +%s) - total_start)) s"
tail -3 "$work/tests.log"
