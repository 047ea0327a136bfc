#!/usr/bin/env bash
# Builds (installing what is missing) and runs every test through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
tools/setup.sh "$@"
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j"$(nproc)" ${CTEST_ARGS:-}
