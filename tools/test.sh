#!/usr/bin/env bash
# Builds (installing what is missing) and runs every test through ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
SLIDELINK_BROWSER=1 SLIDELINK_CLUSTER=1 tools/setup.sh "$@"
# puppeteer-core for the browser test, pinned by tests/browser/package-lock.json
# (it drives Debian's chromium; no browser is downloaded).
if command -v npm >/dev/null 2>&1 && [ ! tests/browser/node_modules/.package-lock.json -nt tests/browser/package-lock.json ]; then
  (cd tests/browser && npm ci --no-audit --no-fund --ignore-scripts --loglevel=error) || [ -z "${SLIDELINK_REQUIRE_BROWSER:-}" ]
fi
ctest --test-dir "${BUILD_DIR:-build}" --output-on-failure -j"$(nproc)" ${CTEST_ARGS:-}
