#!/usr/bin/env bash
# Installs every Debian 12 package Terrascope needs to build, test and run.
# Idempotent: when everything is already present it only runs dpkg-query and exits.
#   packaging/install-deps.sh [--check]    (--check: list what is missing, exit 1 if anything is; install nothing)
set -euo pipefail
check_only=0
case ${1:-} in
  "") ;;
  --check) check_only=1 ;;
  *) echo "usage: $0 [--check]" >&2; exit 2 ;;
esac

packages=(
  # toolchain
  build-essential cmake ninja-build ccache pkg-config git
  # core
  libeigen3-dev libopencv-dev libembree-dev libsqlite3-dev libpcap-dev
  libtinygltf-dev nlohmann-json3-dev libcli11-dev libssl-dev libzstd-dev libtomlplusplus-dev
  # peers in the benchmarks
  libpcl-dev liboctomap-dev
  # gpu
  libepoxy-dev libegl-dev libglfw3-dev libgl1-mesa-dri
  # ui
  qt6-base-dev libqt6opengl6-dev qt6-charts-dev libvtk9-dev
  # tests
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth xdotool x11-apps imagemagick
  # scripts (scripts/soak.sh reads its JSON with Python)
  python3
)

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [[ "$status" == "install ok installed" ]] || missing+=("$p")
done

if ((${#missing[@]} == 0)); then
  ((check_only)) && echo "install-deps: all ${#packages[@]} packages are installed"
  exit 0
fi
if ((check_only)); then
  echo "install-deps: ${#missing[@]} package(s) missing: ${missing[*]}" >&2
  exit 1
fi

echo "install-deps: installing ${#missing[@]} missing package(s): ${missing[*]}" >&2
sudo_cmd=()
if [[ $(id -u) -ne 0 ]]; then
  sudo_cmd=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
