#!/usr/bin/env bash
# The terrain store's flat-memory soak (outside CI: it takes ~25 minutes): a 30-minute drive of
# the simulated robot built headless into a map file, resident memory sampled every 30 s of
# drive. Prints the RSS series, its growth after minute 2 (the goal: < 64 MB) and the map's
# size per km driven.
#   scripts/soak.sh [SECONDS] [WORK_DIR]     (defaults: 1800, ./soak)
# With SOAK_MAX_GROWTH_MB set it fails when the growth is that or more (ctest long.soak: 64).
set -euo pipefail
seconds=${1:-1800}
work=${2:-soak}
root=$(cd "$(dirname "$0")/.." && pwd)
cli=${TERRASCOPE_CLI:-$root/build/release/app/terrascope-cli}
if [[ ! -x $cli ]]; then
  cmake --preset release >/dev/null && cmake --build --preset release --target terrascope-cli
fi
rm -rf "$work" && mkdir -p "$work"
"$cli" build --sim "$seconds" --map "$work/long.terrain" --out "$work/out" --texture "${TEXTURE:-auto}" -q \
  --rss-every 30 | tee "$work/build.txt"
"$cli" info "$work/long.terrain" --json "$work/info.json" | tee "$work/info.txt"
"$cli" verify "$work/long.terrain"
python3 - "$work" <<'PY'
import json, os, sys
work = sys.argv[1]
summary = json.load(open(f"{work}/out/summary.json"))
info = json.load(open(f"{work}/info.json"))
for s in summary.get("rss_over_time", []):
    print(f"t {s['t_s']:7.0f} s  RSS {s['rss_mb']:7.1f} MB")
growth = summary.get("rss_growth_after_2_min_mb")
km = info["path_length_m"] / 1000
mb = info["bytes"]["file"] / 1e6
if growth is None:
    print("RSS growth after minute 2: none to measure (the drive is not longer than 2 minutes)")
else:
    print(f"RSS growth after minute 2: {growth:.1f} MB (goal < 64 MB)")
print(f"map file {mb:.1f} MB for {km:.2f} km" + (f": {mb / km:.1f} MB/km" if km > 0 else ""))
limit = os.environ.get("SOAK_MAX_GROWTH_MB")
if limit and (growth is None or growth >= float(limit)):
    sys.exit(f"RSS growth {growth} MB is not below {limit} MB")
PY
