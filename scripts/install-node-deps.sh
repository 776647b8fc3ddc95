#!/usr/bin/env bash
# Installs the npm packages of the browser tests (tests/web: playwright-core,
# @axe-core/playwright) exactly as package-lock.json pins them. Idempotent:
# when node_modules matches the lock file it returns at once, without npm.
set -euo pipefail
cd "$(dirname "$0")/../tests/web"
stamp=node_modules/.gist-lock-sha256
want=$(sha256sum package-lock.json | cut -d' ' -f1)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
echo "install-node-deps: npm ci in tests/web" >&2
npm ci --no-audit --no-fund --loglevel=error >/dev/null
echo "$want" >"$stamp"
