#!/usr/bin/env bash
# Installs the Debian packages slidelink needs (when missing) and builds it
# into build/. Extra CMake arguments pass through: tools/setup.sh -DSLIDELINK_RENDER=OFF
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake ninja-build g++ libeigen3-dev nlohmann-json3-dev doctest-dev libcli11-dev)
# Render stack (render/, issue 3).
PACKAGES+=(libosmesa6-dev libimgui-dev libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
           libpng-dev libstb-dev fonts-dejavu-core pkg-config)
PACKAGES+=(libsundials-dev)  # CVODE baselines (sundials/, issue 4); -DSLIDELINK_SUNDIALS=OFF builds without

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  echo "setup: installing ${missing[*]}" >&2
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

BUILD_DIR=${BUILD_DIR:-build}
# A unity build (batches of 8 sources) parses Eigen once per batch: a fresh
# build takes 0.65x the time (docs/performance-notes.md). SLIDELINK_UNITY=OFF
# for editing one file at a time.
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_UNITY_BUILD="${SLIDELINK_UNITY:-ON}" ${SLIDELINK_CMAKE_ARGS:-} "$@" >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)"
