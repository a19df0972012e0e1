#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Node.js client tests (ctest node_client_tests): installs the npm dependencies from package-lock.json when
# node_modules does not match it, then runs node's test runner. Exit 77 (skipped) without node or npm.
set -euo pipefail
cd "$(dirname "$0")"
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then
  echo "node_client_tests: node or npm not found; skipped"
  exit 77
fi
# A stamp of the lock file's hash: `npm ci` (which wipes node_modules) runs only when it changed.
lock=$(sha256sum package-lock.json | cut -d' ' -f1)
if [[ "$(cat node_modules/.meshadapt-lock 2>/dev/null || true)" != "$lock" ]]; then
  npm ci --no-audit --no-fund --loglevel=error
  echo "$lock" > node_modules/.meshadapt-lock
fi
exec node --test test/client.test.js
