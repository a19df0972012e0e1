#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Runs `buf lint` (default rules, buf.yaml) on the API. Uses buf from PATH, else proto/.buf (npm). Exit 77
# (skipped) when buf is not installed; `proto/lint.sh --install` first installs it there from npm, at the
# version in proto/buf.version (the one the tests ran with).
set -euo pipefail
cd "$(dirname "$0")"
if [[ "${1:-}" == "--install" ]]; then
  npm install --prefix .buf --no-audit --no-fund "@bufbuild/buf@$(cat buf.version)" >/dev/null
fi
buf=""
if command -v buf >/dev/null 2>&1; then
  buf=$(command -v buf)
elif [[ -x .buf/node_modules/.bin/buf ]]; then
  buf=.buf/node_modules/.bin/buf
fi
if [[ -z "$buf" ]]; then
  echo "lint: buf not found (proto/lint.sh --install: npm @bufbuild/buf@$(cat buf.version) into proto/.buf); skipped"
  exit 77
fi
"$buf" lint
echo "lint: buf lint $("$buf" --version) clean"
