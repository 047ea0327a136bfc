#!/usr/bin/env bash
# Installs the Debian packages slidelink needs (when missing) and builds it
# into build/. Extra CMake arguments pass through: tools/setup.sh -DSLIDELINK_RENDER=OFF
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake ninja-build g++ libeigen3-dev nlohmann-json3-dev doctest-dev libcli11-dev)
# Render stack (render/, issue 3).
PACKAGES+=(libosmesa6-dev libimgui-dev libx264-dev libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
           libpng-dev libdeflate-dev libstb-dev fonts-dejavu-core pkg-config)
PACKAGES+=(libsundials-dev)  # CVODE baselines (sundials/, issue 4); -DSLIDELINK_SUNDIALS=OFF builds without
PACKAGES+=(libcpp-httplib-dev libturbojpeg0-dev)  # slidelink serve (serve/, issue 15)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# The browser test's (tests/browser, issue 15) when tools/test.sh asks, by
# command: Node.js may come from elsewhere than Debian. Optional on a
# developer's machine (the test is then skipped), required in CI.
optional=0
if [ -n "${SLIDELINK_BROWSER:-}" ]; then
  n=${#missing[@]}
  command -v node >/dev/null 2>&1 || missing+=(nodejs)
  command -v npm >/dev/null 2>&1 || missing+=(npm)
  [ -x /usr/bin/chromium ] || missing+=(chromium)
  [ -n "${SLIDELINK_REQUIRE_BROWSER:-}" ] || optional=$(( ${#missing[@]} - n ))
fi
# The sweep's cluster tests' (tests/sweep, issue 17) when tools/test.sh asks:
# GNU parallel, and Slurm with munge for a single-node cluster the test starts.
# Optional on a developer's machine (those tests then skip), required in CI.
if [ -n "${SLIDELINK_CLUSTER:-}" ]; then
  n=${#missing[@]}
  for p in parallel slurm-wlm munge; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ -n "${SLIDELINK_REQUIRE_CLUSTER:-}" ] || optional=$(( optional + ${#missing[@]} - n ))
fi
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  echo "setup: installing ${missing[*]}" >&2
  if ! { $SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null; }; then
    [ "$optional" = ${#missing[@]} ] || exit 1
    echo "setup: could not install ${missing[*]}; the browser and cluster tests will be skipped" >&2
  fi
fi

BUILD_DIR=${BUILD_DIR:-build}
# A unity build (batches of 8 sources) parses Eigen once per batch: a fresh
# build takes 0.65x the time (docs/performance-notes.md). SLIDELINK_UNITY=OFF
# for editing one file at a time.
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_UNITY_BUILD="${SLIDELINK_UNITY:-ON}" ${SLIDELINK_CMAKE_ARGS:-} "$@" >/dev/null
cmake --build "$BUILD_DIR" -j"$(nproc)"
