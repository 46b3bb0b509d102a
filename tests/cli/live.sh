#!/usr/bin/env bash
# The live link end to end on loopback: terrascope-sim serve streams a drive (Velodyne UDP,
# navigation, the TCP stream with profile and JPEG frames) and `terrascope-cli live` maps it.
#   live.sh CLI SIM OUT SCENARIO PORT_BASE
# Scenarios:
#   loopback  20 s, no faults: the voxel count is within 2 % of `build` on a recording of the
#             same drive, and nothing is lost; what live recorded (--record) maps alike.
#   loss      20 % of the datagrams lost: no crash, the loss shown (10–30 %), the map verifies
#             (no duplicate voxel keys).
#   reorder   5 % reordered, 5 % duplicated: the duplicates refused as replayed, the map verifies.
#   outage    the link down for 5 s: the stream is made again by itself, mapping goes on after.
#   restart   the robot restarts (its software down 1.5 s): reconnected, mapping goes on.
#   replay    `terrascope-sim replay` sends a capture's packets at their recorded timing (a bare
#             Velodyne, no robot stream: the operator's profile, $GPRMC for navigation): every
#             packet arrives, every sweep but the capture's tail becomes a batch.
set -euo pipefail
cli=$1 sim=$2 out=$3 scenario=$4 base=$5
rm -rf "$out" && mkdir -p "$out" && cd "$out"
ports=(--lidar-port "$base" --position-port $((base + 1)) --nav-port $((base + 2)) --stream-port $((base + 3)))
fail() { echo "FAIL ($scenario): $*" >&2; exit 1; }

seconds=20 faults=() map=() idle=4 record=()
case $scenario in
  loopback) record=(--record linkrec) ;;
  loss) faults=(--loss 0.2) map=(--map live.terrain) ;;
  reorder) faults=(--reorder 0.05 --duplicate 0.05) map=(--map live.terrain) ;;
  outage) faults=(--outage-at 5 --outage 5) idle=8 ;;
  restart) faults=(--restart-at 6) ;;
  replay) ;;
  *) fail "unknown scenario" ;;
esac

if [[ $scenario == replay ]]; then
  "$sim" record --seconds 8 --camera-rate 0 --out rec --pcap drive.pcap > rec.txt
  cat > robot.toml <<'TOML'
[robot]
name = "a bare HDL-32E"
[link]
host = "127.0.0.1"
[lidar]
model = "HDL-32E"
sensor_address = "127.0.0.1"
[lidar.T_imu_lidar]
translation_m = [0.0, 0.0, 0.0]
rotation = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
TOML
  "$cli" live --connect 127.0.0.1 "${ports[@]}" --profile robot.toml --idle-end 3 --wait 60 --out liveout \
    --texture off -q > live.txt 2>&1 &
  live_pid=$!
  sleep 1  # its sockets bound (the simulator takes that long to build its world; a replay does not)
  timeout 60 "$sim" replay drive.pcap --lidar-port "$base" --position-port $((base + 1)) > replay.txt 2>&1 ||
    fail "replay failed: $(cat replay.txt)"
  wait $live_pid || fail "live failed: $(cat live.txt)"
  cat replay.txt live.txt
  data=$(grep -oE '[0-9]+ data and' replay.txt | grep -oE '^[0-9]+')
  position=$(grep -oE '[0-9]+ position packets over' replay.txt | grep -oE '^[0-9]+')
  received=$(grep -E '^ +lidar ' live.txt | grep -oE '[0-9]+ received' | grep -oE '^[0-9]+')
  lost=$(grep -E '^ +lidar ' live.txt | grep -oE '[0-9]+ lost' | grep -oE '^[0-9]+')
  fixes=$(grep -E '^ +position ' live.txt | grep -oE '[0-9]+ received' | grep -oE '^[0-9]+')
  frames=$(grep -oE '[0-9]+ frames over' live.txt | grep -oE '^[0-9]+')
  voxels=$(grep -oE '[0-9]+ voxels registered' live.txt | grep -oE '^[0-9]+')
  [[ $received -eq $data && $fixes -eq $position && $lost -eq 0 ]] ||
    fail "sent $data data and $position position packets; received $received ($lost lost) and $fixes"
  (( frames >= 79 )) || fail "$frames batches from an 8 s capture (80 sweeps)"
  (( voxels > 100000 )) || fail "only $voxels voxels: the \$GPRMC navigation did not register the sweeps"
  grep -q 'LiDAR an unauthenticated sensor' live.txt || fail "the bare sensor is not marked unauthenticated"
  echo "PASS ($scenario)"
  exit 0
fi

# The robot's link key, then the operator's end (it waits for the robot), then the robot.
"$sim" key robot.key > key.txt
"$cli" live --connect 127.0.0.1 --key robot.key --seconds $seconds "${ports[@]}" --idle-end $idle --wait 60 --out liveout --texture off -q "${map[@]}" "${record[@]}" \
  > live.txt 2>&1 &
live_pid=$!
sleep 1  # its sockets bound before the first packet
timeout 120 "$sim" serve --seconds $seconds --drive route --camera-rate 1 --key robot.key "${ports[@]}" \
  --command-port $((base + 4)) "${faults[@]}" > serve.txt 2>&1 || fail "serve failed: $(cat serve.txt)"
wait $live_pid || fail "live failed: $(cat live.txt)"
cat serve.txt live.txt

voxels=$(grep -oE '[0-9]+ voxels registered' live.txt | grep -oE '^[0-9]+')
frames=$(grep -oE '[0-9]+ frames over' live.txt | grep -oE '^[0-9]+')
connects=$(grep -oE 'stream connections [0-9]+' live.txt | grep -oE '[0-9]+$')
lidar_line=$(grep -E '^ +lidar ' live.txt)
received=$(echo "$lidar_line" | grep -oE '[0-9]+ received' | grep -oE '^[0-9]+')
lost=$(echo "$lidar_line" | grep -oE '[0-9]+ lost' | grep -oE '^[0-9]+')
refused=$(echo "$lidar_line" | grep -oE '[0-9]+ refused' | grep -oE '^[0-9]+')
trust_line=$(grep -E '^ +trust: ' live.txt)
replayed=$(echo "$trust_line" | grep -oE '[0-9]+ replayed' | grep -oE '^[0-9]+')
forged=$(echo "$trust_line" | grep -oE '[0-9]+ forged,' | grep -oE '^[0-9]+')
echo "$trust_line" | grep -q '"terrascope-sim" authenticated' || fail "the robot was not authenticated: $trust_line"
sent=$(grep -oE '[0-9]+ packets,' serve.txt | tail -1 | grep -oE '^[0-9]+')
echo "live: $frames batches, $voxels voxels; lidar $received received, $lost lost, $refused refused; served $sent packets; $connects stream connections"

case $scenario in
  loopback)
    [[ $lost -eq 0 && $refused -eq 0 ]] || fail "packets lost ($lost) or refused ($refused) at the default rate"
    [[ $forged -eq 0 && $replayed -eq 0 ]] || fail "the genuine robot's datagrams refused: $trust_line"
    [[ $received -eq $sent ]] || fail "received $received of the $sent packets sent"
    "$sim" record --seconds $seconds --camera-rate 1 --out rec > rec.txt
    "$cli" build rec --out recout --texture off -q > build.txt 2>&1 || fail "build failed: $(cat build.txt)"
    expected=$(grep -oE '[0-9]+ voxels registered' build.txt | grep -oE '^[0-9]+')
    echo "recording: $expected voxels"
    diff=$(( voxels > expected ? voxels - expected : expected - voxels ))
    (( diff * 50 <= expected )) || fail "live $voxels voxels, the recording $expected: more than 2 % apart"
    # What the live session recorded plays back as it mapped live.
    "$cli" build linkrec --out linkrecout --texture off -q > replay.txt 2>&1 || fail "build of the link recording: $(cat replay.txt)"
    replayed=$(grep -oE '[0-9]+ voxels registered' replay.txt | grep -oE '^[0-9]+')
    echo "link recording played back: $replayed voxels"
    # Exactly, unless the live pipeline dropped batches it could not keep up with (the recording
    # has them all).
    dropped=$(grep -oE 'dropped [0-9]+, empty' live.txt | grep -oE '[0-9]+')
    if (( dropped == 0 )); then
      [[ $replayed -eq $voxels ]] || fail "the link recording maps to $replayed voxels, live mapped $voxels"
    else
      (( replayed >= voxels )) || fail "the link recording maps to $replayed voxels, fewer than live's $voxels"
      echo "(live dropped $dropped batches)"
    fi
    ;;
  loss)
    (( lost * 10 >= (received + lost) && lost * 10 <= 3 * (received + lost) )) ||
      fail "20 % loss injected, $lost of $((received + lost)) counted lost"
    grep -q 'nav .* [1-9][0-9]* lost' live.txt || fail "no navigation loss shown"
    "$cli" verify live.terrain || fail "the map does not verify"
    ;;
  reorder)
    # Duplicates are refused by their seals' counters (replayed) before the decoder sees them.
    (( replayed > 0 )) || fail "duplicated packets were not refused: $trust_line"
    "$cli" verify live.terrain || fail "the map does not verify"
    ;;
  outage|restart)
    (( connects >= 2 )) || fail "the stream was not made again ($connects connections)"
    # Batches after the link came back: a 20 s drive with 5 s (1.5 s) down still gives more than
    # the 5 s (6 s) before it.
    (( frames > 100 )) || fail "only $frames batches: mapping did not go on after the link came back"
    ;;
esac
echo "PASS ($scenario)"
