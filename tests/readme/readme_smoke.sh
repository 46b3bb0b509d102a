#!/usr/bin/env bash
# The README's commands, run as a user would run them, so that the README cannot drift from the
# programs: every command of every ```sh block runs, in the README's order, in one scratch
# folder, in a smoke mode that changes only what makes it quick:
#   - build/release/app/ is the build under test, scripts/ and packaging/ the source tree's,
#     ../shared/ the shared data (a command naming it is skipped, saying so, when it is absent);
#   - drives are at most 3 s: --seconds and --sim above 3 become 3, eval-ground and eval-texture
#     get --seconds 3, scripts/soak.sh drives 5 s and scripts/drive_screenshot.sh a tenth of its
#     minute (DRIVE_TIME_SCALE);
#   - optional parts in [brackets] are given; DRIVE is the recording made above (drive20); the
#     example robot address 10.0.0.7 is a `terrascope-sim serve` started on loopback for that
#     command, writing the robot.toml and robot.key it names;
#   - the application runs under Xvfb as a scripted run: --screenshot (if not given), --speed 8
#     (if not given), --watchdog 120, and live --live-seconds 3;
#   - `terrascope-sim serve` runs in the background while the command after it runs (a client,
#     `live --connect`, finds it there), then gets SIGTERM and must end cleanly; it is stopped
#     before that command when it is another serve or the application's embedded default (which
#     starts its own robot on the same ports);
#   - the set-up commands are checked, not run: install-deps.sh --check (nothing missing), the
#     release preset configured into a scratch folder and its `terrascope` target found, the dev
#     workflow preset listed (it is what runs this test).
# Every command must exit 0 within its timeout and leave the files its options name (--out,
# --json, --export-ply, --pcap, --top-view, --color-mesh-top-view, --crop, --map, --record,
# --screenshot, --profile-out); a map built by `live` or `build` must hold voxels. A README
# command this script does not know how to run fails the test.
#   readme_smoke.sh README SOURCE_DIR BIN_DIR SHARED_DIR OUT_DIR
set -uo pipefail
readme=$1 src=$2 bin=$3 shared=$4 out=$5
rm -rf "$out" && mkdir -p "$out/work" "$out/logs" "$out/cache" "$out/xdg"
chmod 700 "$out/xdg"
export XDG_CACHE_HOME=$out/cache XDG_RUNTIME_DIR=$out/xdg QT_QPA_PLATFORM=xcb
cd "$out/work" || exit 1

failures=0 ran=0 skipped=0
server_pid="" server_line="" server_log="" server_serves_next=0

fail() {
  echo "FAIL README line $1: $2" >&2
  failures=$((failures + 1))
}

# Stops the background robot, if any: it must still be running and end cleanly on SIGTERM.
stop_server() {
  [[ -z $server_pid ]] && return
  if ! kill -0 "$server_pid" 2>/dev/null; then
    wait "$server_pid"
    fail "$server_line" "terrascope-sim serve ended before it was stopped (exit $?): $(tail -3 "$server_log")"
  else
    kill -TERM "$server_pid"
    wait "$server_pid"
    local rc=$?
    ((rc == 0)) || fail "$server_line" "terrascope-sim serve did not end cleanly on SIGTERM (exit $rc): $(tail -3 "$server_log")"
  fi
  server_pid=""
}

start_server() {  # line log argv…
  server_line=$1 server_log=$2
  shift 2
  "$@" >"$server_log" 2>&1 &
  server_pid=$!
  server_serves_next=1
  sleep 2  # its ports bound, its stream listening
}

# The value after option $1 in the words $2…, or nothing.
option_value() {
  local want=$1
  shift
  while (($#)); do
    if [[ $1 == "$want" && $# -ge 2 ]]; then
      echo "$2"
      return
    fi
    shift
  done
}

has_word() {
  local want=$1
  shift
  local w
  for w in "$@"; do [[ $w == "$want" ]] && return 0; done
  return 1
}

# The files the command's options name must be there after it.
check_outputs() {  # line argv…
  local line=$1
  shift
  local opt path
  for opt in --out --json --export-ply --pcap --top-view --color-mesh-top-view --crop --map --record \
    --screenshot --profile-out; do
    path=$(option_value "$opt" "$@")
    [[ -n $path && ! -e $path ]] && fail "$line" "$opt $path was not written"
  done
  if has_word live "$@" || has_word build "$@"; then
    local folder
    folder=$(option_value --out "$@")
    if [[ -n $folder ]]; then
      local voxels
      voxels=$(grep -o '"voxels_registered": *[0-9]*' "$folder/summary.json" 2>/dev/null | grep -o '[0-9]*$')
      [[ ${voxels:-0} -gt 0 ]] || fail "$line" "$folder/summary.json holds no voxels"
    fi
  fi
}

# Runs one command in the foreground with a timeout; checks exit 0 and its outputs.
run_checked() {  # line log timeout argv…
  local line=$1 log=$2 limit=$3
  shift 3
  timeout --kill-after=10 "$limit" "$@" >"$log" 2>&1
  local rc=$?
  if ((rc != 0)); then
    local why="exit $rc"
    ((rc == 124 || rc == 137)) && why="no end within $limit s (it hung)"
    fail "$line" "$why: $*"$'\n'"$(tail -15 "$log")"
    return 1
  fi
  check_outputs "$line" "$@"
}

# The set-up commands of the README's first block, checked rather than run.
smoke_setup() {  # line log words…
  local line=$1 log=$2
  shift 2
  case "$*" in
    ./packaging/install-deps.sh)
      run_checked "$line" "$log" 60 "$src/packaging/install-deps.sh" --check ;;
    "cmake --preset release")
      run_checked "$line" "$log" 300 bash -c 'cd "$0" && cmake --preset release -B "$1"' "$src" "$out/release" ;;
    "cmake --build --preset release --target terrascope")
      run_checked "$line" "$log" 60 bash -c \
        'cd "$0" && cmake --build --list-presets | grep -q "\"release\"" && ninja -C "$1" -t query "$2"' \
        "$src" "$out/release" terrascope ;;
    "cmake --workflow --preset dev")
      run_checked "$line" "$log" 60 bash -c 'cd "$0" && cmake --workflow --list-presets | grep -q "\"dev\""' "$src" ;;
    *)
      fail "$line" "a set-up command the smoke test does not know: $*" ;;
  esac
}

# One command of the README, as written (words), in smoke mode.
smoke() {  # line words…
  local line=$1
  shift
  local log=$out/logs/line$line-$ran.txt
  ran=$((ran + 1))
  # A robot started in the background serves the one command after it.
  ((server_serves_next)) || stop_server
  server_serves_next=0
  echo "README line $line: $*"
  if [[ $1 == ./packaging/* || $1 == cmake ]]; then
    smoke_setup "$line" "$log" "$@"
    return
  fi
  local words=() w prev="" needs_robot=0 uses_shared=0
  for w in "$@"; do
    w=${w//[\[\]]/}
    [[ $w == ../shared/* ]] && uses_shared=1 && w=$shared/${w#../shared/}
    [[ $w == DRIVE ]] && w=drive20
    [[ $w == 10.0.0.7 ]] && w=127.0.0.1 && needs_robot=1
    if [[ ($prev == --seconds || $prev == --sim) && $w =~ ^[0-9.]+$ ]] && awk "BEGIN{exit !($w > 3)}"; then
      w=3
    fi
    words+=("$w")
    prev=$w
  done
  if ((uses_shared)) && [[ ! -d $shared ]]; then
    echo "  skipped: $shared is absent (a fresh clone has no ../shared)"
    skipped=$((skipped + 1))
    return
  fi
  local program=${words[0]}
  case $program in
    build/release/app/terrascope)
      words[0]=$bin/terrascope
      has_word --screenshot "${words[@]}" || words+=(--screenshot "smoke-line$line.png")
      has_word --speed "${words[@]}" || words+=(--speed 8)
      words+=(--watchdog 120)
      local live=1
      [[ ${#words[@]} -gt 1 && ${words[1]} != --* ]] && live=0
      has_word --sim "${words[@]}" && live=0
      ((live)) && ! has_word --live-seconds "${words[@]}" && words+=(--live-seconds 3)
      ((live)) && ! has_word --connect "${words[@]}" && stop_server
      if ((needs_robot)); then
        stop_server
        start_server "$line" "$out/logs/line$line-robot.txt" "$bin/terrascope-sim" serve --drive route \
          --profile-out "$(option_value --profile "${words[@]}")" --key "$(option_value --key "${words[@]}")"
      fi
      run_checked "$line" "$log" 300 xvfb-run -a -s "-screen 0 1280x800x24" "${words[@]}"
      ;;
    build/release/app/terrascope-cli)
      words[0]=$bin/terrascope-cli
      if [[ ${words[1]} == eval-ground || ${words[1]} == eval-texture ]] && ! has_word --seconds "${words[@]}"; then
        words+=(--seconds 3)
      fi
      run_checked "$line" "$log" 300 "${words[@]}"
      ;;
    build/release/app/terrascope-sim)
      words[0]=$bin/terrascope-sim
      if [[ ${words[1]} == serve ]]; then
        stop_server
        start_server "$line" "$log" "${words[@]}"
        return
      fi
      run_checked "$line" "$log" 300 "${words[@]}"
      ;;
    scripts/soak.sh)
      TERRASCOPE_CLI=$bin/terrascope-cli run_checked "$line" "$log" 300 "$src/${words[0]}" 5 soak
      ;;
    scripts/drive_screenshot.sh)
      stop_server
      DRIVE_TIME_SCALE=0.1 run_checked "$line" "$log" 300 "$src/${words[0]}" "${words[1]}" "$bin/terrascope" &&
        { [[ -s ${words[1]} ]] || fail "$line" "no screenshot ${words[1]}"; }
      ;;
    *)
      fail "$line" "a command the smoke test does not know how to run: $*"
      ;;
  esac
  return 0
}

# The commands of the ```sh blocks: continuation lines joined, comments dropped, && chains split.
in_block=0 pending="" pending_line=0 n=0 commands=0
while IFS= read -r text || [[ -n $text ]]; do
  n=$((n + 1))
  if [[ $text == '```sh' ]]; then in_block=1 && continue; fi
  if [[ $text == '```'* ]]; then
    in_block=0
    stop_server
    continue
  fi
  ((in_block)) || continue
  text=$(sed -E 's/(^|[[:space:]])#.*$//' <<<"$text")
  [[ -z $pending ]] && pending_line=$n
  if [[ $text =~ \\[[:space:]]*$ ]]; then
    pending+="${text%\\*} "
    continue
  fi
  command="$pending$text"
  pending=""
  [[ -z ${command// /} ]] && continue
  if [[ $command == *[\"\'\$\`\|\;\<\>]* ]]; then
    fail "$pending_line" "quotes, variables, pipes or redirections the smoke test does not parse: $command"
    continue
  fi
  while [[ -n $command ]]; do
    part=${command%% && *}
    [[ $part == "$command" ]] && command="" || command=${command#* && }
    read -ra words <<<"$part"
    started=$SECONDS
    ((${#words[@]})) && smoke "$pending_line" "${words[@]}"
    echo "  ($((SECONDS - started)) s)"
    commands=$((commands + 1))
  done
done <"$readme"
stop_server

echo "README smoke: $commands commands, $((ran - skipped)) run, $skipped skipped, $failures failed (logs: $out/logs)"
((commands > 0)) || { echo "FAIL: no command found in $readme's sh blocks" >&2; exit 1; }
((failures == 0))
