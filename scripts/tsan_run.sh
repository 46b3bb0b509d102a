#!/bin/bash
# ThreadSanitizer over the threaded parts: the terrain pipeline (its stages and the terrain
# store's writer), the robot link (sockets, stream, assembler threads), the simulated robot,
# the bounded queues, and the playback session under the application's window (GUI tests under
# Xvfb). Builds the tsan preset (build/tsan) and runs those tests with every race fatal.
# Outside CI (ctest --preset long runs it as long.tsan); numbers in docs/measurements.md.
#   scripts/tsan_run.sh            all of it
#   TSAN_GUI=0 scripts/tsan_run.sh without the GUI tests; TSAN_CORE=0 only them
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
jobs=${TSAN_JOBS:-$(nproc)}
cmake --preset tsan > build-tsan-configure.log 2>&1 || { cat build-tsan-configure.log; exit 1; }
rm -f build-tsan-configure.log
targets=(terrascope_core_tests terrascope_store_tests)
[ "${TSAN_GUI:-1}" = 1 ] && targets+=(terrascope_gui_tests)
cmake --build --preset tsan -j "$jobs" --target "${targets[@]}"

# Debian's Qt, Mesa and their dependencies are not instrumented: the suppressions name only
# their libraries (tests/tsan.supp). Anything in our code stops the run with its report.
# ignore_noninstrumented_modules: the interceptors (free, memcpy…) called from those libraries
# are not checked either — without it, Embree's frees of its own memory make TSan look up a
# suppressed race for each, and the store's texture-paging test did not end in 50 minutes (3.5 min with it).
export TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 history_size=7 ignore_noninstrumented_modules=1 suppressions=$root/tests/tsan.supp ${TSAN_OPTIONS:-}"
core_filter='TerrainPipeline.*:RobotLink.*:SimRobot.*:LiveBatchAssembler.*:LinkRecording.*'
core_filter+=':UdpSocket.*:BoundedQueue.*:PlaybackPacer.*:MapStore.*:LinkAttack.*:DriveCommand.*'
# The store's tests (the pager's and the writer's threads; the CLI killed mid-write), but the two
# long paging drives (3.5 and 1.5 minutes as it is, ten times that under TSan): the shorter
# paging tests run the same threads.
# The full-disk case kills its build after 300 s, which the build under TSan needs more than.
store_filter='-TerrainPaging.ResidencyIsBoundedByThePagingRulesOnAThreeMinuteDrive'
store_filter+=':TerrainPaging.ThreeLoopsOfTheSameStreetsAddNoDuplicateVoxels'
store_filter+=':CrashSafety.AFullDiskStopsTheBuildWithAClearErrorAndKeepsTheMap'
# The GUI tests that run a session's threads under the window's timers — live (the robot driven
# by keys), a capture, the speed box, left-over session maps — not the playbacks of a whole log,
# whose waits (two minutes) the session under TSan does not keep.
gui_filter='GuiPlayback.TheSimulatedRobotDrivesByKeysAndStopsOnTheEmergencyStop'
gui_filter+=':GuiPlayback.AVelodyneCaptureWithoutNavigationPlaysAsSensorFrameSweeps'
gui_filter+=':GuiPlayback.TheSpeedBoxShowsTheSpeedAskedFor'
gui_filter+=':GuiPlayback.SessionMapsThatAKilledRunLeftAreRemovedAtTheNextStart'
gui_filter+=':GuiPlayback.AFrozenWindowStopsTheRobotByItsDeadMan'
if [ "${TSAN_CORE:-1}" = 1 ]; then
  start=$(date +%s)
  build/tsan/tests/terrascope_core_tests --gtest_filter="$core_filter" --gtest_brief=1
  build/tsan/tests/terrascope_store_tests --gtest_filter="$store_filter" --gtest_brief=1
  echo "tsan: core and store tests clean in $(( $(date +%s) - start )) s"
fi
if [ "${TSAN_GUI:-1}" = 1 ]; then
  start=$(date +%s)
  mkdir -p build/tsan/tests/gui_out/xdg && chmod 700 build/tsan/tests/gui_out/xdg
  # Skipped tests (no ../shared data) say so in gtest's own output.
  XDG_RUNTIME_DIR=$root/build/tsan/tests/gui_out/xdg QT_QPA_PLATFORM=xcb \
    xvfb-run -a -s "-screen 0 1280x800x24" build/tsan/tests/terrascope_gui_tests --gtest_filter="$gui_filter" --gtest_brief=1
  echo "tsan: GUI tests clean in $(( $(date +%s) - start )) s"
fi
