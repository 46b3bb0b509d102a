#!/usr/bin/env bash
# Drives the simulated robot for a minute in the application under Xvfb with scripted key
# presses (xdotool), then saves a screenshot: the by-eye check of live teleoperation.
#   scripts/drive_screenshot.sh OUT.png [TERRASCOPE]
# Without TERRASCOPE: the release build (the README's first command), else the dev build.
# DRIVE_TIME_SCALE (default 1) scales every wait and key hold: 0.1 drives for six seconds (the
# README smoke test).
set -euo pipefail
if (($# < 1)); then
  echo "usage: $0 OUT.png [TERRASCOPE]" >&2
  exit 2
fi
out=$1
root=$(cd "$(dirname "$0")/.." && pwd)
app=${2:-}
if [[ -z $app ]]; then
  for build in release dev; do
    if [[ -x $root/build/$build/app/terrascope ]]; then
      app=$root/build/$build/app/terrascope
      break
    fi
  done
fi
if [[ -z $app || ! -x $app ]]; then
  echo "$0: no terrascope to run (${app:-neither build/release nor build/dev has one}): run the README's first command" >&2
  exit 1
fi
export XDG_RUNTIME_DIR=${XDG_RUNTIME_DIR:-/tmp/xdg-$UID}
mkdir -p "$XDG_RUNTIME_DIR" && chmod 700 "$XDG_RUNTIME_DIR"
scale=${DRIVE_TIME_SCALE:-1}
if ! awk "BEGIN{exit !($scale > 0)}" 2>/dev/null; then
  echo "$0: DRIVE_TIME_SCALE must be a positive number, not '$scale'" >&2
  exit 2
fi
xvfb-run -a -s '-screen 0 1280x800x24' bash -c '
  scale=$2
  scaled() { awk "BEGIN{print $1 * $scale}"; }
  sleep() { command sleep "$(scaled "$1")"; }
  "$0" --screenshot "$1" --live-seconds "$(scaled 72)" &
  app=$!
  sleep 8                                        # the robot comes up, the link connects
  win=$(xdotool search --sync --onlyvisible --name "Terrascope" | head -1)
  xdotool windowfocus --sync "$win"    # no window manager: focus it directly
  hold() { xdotool keydown "$1"; sleep "$2"; xdotool keyup "$1"; }
  hold w 16                                      # down the street at 2 m/s
  hold s 1.5                                     # brake
  sleep 1
  hold s 10                                      # back up
  hold w 1.5                                     # brake
  sleep 1
  hold w 20                                      # and down the street again
  xdotool keydown w; hold a 0.6; xdotool keyup w  # a touch left
  hold w 4
  hold s 1.5                                     # brake
  sleep 3                                        # released: standing, the link still streaming
  wait $app
' "$app" "$out" "$scale"
