#!/bin/bash
# The libFuzzer campaign, outside CI: every fuzz target of the fuzz preset (clang; the core
# libraries instrumented with coverage, AddressSanitizer and UBSan, no recovery) for SECONDS
# each, PARALLEL at a time, from the seed corpora in tests/fuzz/corpus. What it finds new goes
# into build/fuzz/campaign/<target>/corpus (the seeds in the repository stay as they are); a
# crash, leak, timeout or sanitizer report leaves its input in build/fuzz/campaign/<target>/
# and is counted. Prints one row per target: executions, exec/s, coverage (edges, features),
# corpus, peak memory, crashes; the table goes into docs/measurements.md.
#   scripts/fuzz_campaign.sh [SECONDS=600] [TARGET...]
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
seconds=${1:-600}
shift || true
parallel=${PARALLEL:-2}
if [ ! -x build/fuzz/tests/fuzz/fuzz_pcap ]; then
  cmake --preset fuzz > /dev/null && cmake --build --preset fuzz || exit 1
fi
targets=("$@")
if [ ${#targets[@]} -eq 0 ]; then
  for d in tests/fuzz/corpus/*/; do targets+=("$(basename "$d")"); done
fi
out=build/fuzz/campaign
mkdir -p "$out"

run_one() {
  local t=$1 dir=$out/$1
  mkdir -p "$dir/corpus"
  # -close_fd_mask=3: the targets' own output (libjpeg's warnings) is not wanted; libFuzzer's
  # and the sanitizers' reports still come through.
  nice -n 5 build/fuzz/tests/fuzz/fuzz_$t "$dir/corpus" "tests/fuzz/corpus/$t" \
    -max_total_time="$seconds" -timeout=30 -rss_limit_mb=4096 -close_fd_mask=3 -print_final_stats=1 \
    -artifact_prefix="$dir/" > "$dir/log.txt" 2>&1
  echo $? > "$dir/rc"
}

running=0
for t in "${targets[@]}"; do
  run_one "$t" &
  running=$((running + 1))
  if [ "$running" -ge "$parallel" ]; then
    wait -n
    running=$((running - 1))
  fi
done
wait

printf '%-16s %8s %11s %8s %7s %8s %7s %8s %7s\n' target seconds executions exec/s cov ft corpus rss_MB crashes
for t in "${targets[@]}"; do
  dir=$out/$t log=$out/$t/log.txt
  done_line=$(grep -E '^#[0-9]+\s+DONE' "$log" | tail -1)
  [ -n "$done_line" ] || done_line=$(grep -E '^#[0-9]+' "$log" | tail -1)
  stat() { grep -E "^stat::$1:" "$log" | awk '{print $2}' | tail -1; }
  cov=$(sed -nE 's/.* cov: ([0-9]+).*/\1/p' <<< "$done_line")
  ft=$(sed -nE 's/.* ft: ([0-9]+).*/\1/p' <<< "$done_line")
  corp=$(sed -nE 's/.* corp: ([0-9]+).*/\1/p' <<< "$done_line")
  took=$(sed -nE 's/^Done [0-9]+ runs in ([0-9]+) second.*/\1/p' "$log" | tail -1)
  crashes=$(find "$dir" -maxdepth 1 \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
  printf '%-16s %8s %11s %8s %7s %8s %7s %8s %7s\n' "$t" "${took:-?}" "$(stat number_of_executed_units)" \
    "$(stat average_exec_per_sec)" "${cov:-?}" "${ft:-?}" "${corp:-?}" "$(stat peak_rss_mb)" "$crashes"
  [ "$(cat "$dir/rc")" = 0 ] || echo "  $t: libFuzzer exited with $(cat "$dir/rc"): see $log"
done
