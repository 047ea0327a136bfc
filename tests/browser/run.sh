#!/usr/bin/env bash
# The browser test of slidelink serve (serve.test.mjs), or a skip (exit 77)
# with the reason when node, Chromium or puppeteer-core is missing on a
# developer's machine. With SLIDELINK_REQUIRE_BROWSER=1 (CI) a missing piece fails.
# Usage: run.sh SLIDELINK CASE.json ARTIFACTS_DIR
set -u
here=$(cd "$(dirname "$0")" && pwd)
chromium=${CHROMIUM:-/usr/bin/chromium}
missing=""
command -v node >/dev/null 2>&1 || missing="node (Debian: nodejs)"
[ -x "$chromium" ] || missing="${missing:+$missing, }$chromium (Debian: chromium)"
[ -d "$here/node_modules/puppeteer-core" ] || missing="${missing:+$missing, }puppeteer-core (npm ci in tests/browser)"
if [ -n "$missing" ]; then
  if [ -n "${SLIDELINK_REQUIRE_BROWSER:-}" ]; then
    echo "FAIL: the browser test needs $missing; tools/test.sh installs them"
    exit 1
  fi
  echo "SKIP: the browser test needs $missing; tools/test.sh installs them"
  exit 77
fi
CHROMIUM=$chromium exec node "$here/serve.test.mjs" "$@"
