#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The npm packages the deployment checks use (Kubernetes JSON-schema validation, YAML, two Dockerfile
# linters), pinned, in tests/deploy/.npm. `tools.sh --install` installs them (idempotent; deploy/run-tests.sh
# runs it when npm is there). Then, and without --install: exit 0 if they are installed, 77 (ctest: skipped)
# if not.
set -euo pipefail
cd "$(dirname "$0")"
PACKAGES=(kubernetes-models@4.5.1 yaml@2.9.1 dockerfile-utils@0.16.3 dockerfile-ast@0.7.1 dockerfilelint@1.8.0)
stamp=.npm/installed.txt
if [[ "${1:-}" == "--install" && "$(cat "$stamp" 2>/dev/null)" != "${PACKAGES[*]}" ]]; then
  npm install --prefix .npm --no-audit --no-fund "${PACKAGES[@]}" > /dev/null
  echo "${PACKAGES[*]}" > "$stamp"
fi
if [[ "$(cat "$stamp" 2>/dev/null)" != "${PACKAGES[*]}" ]] || ! command -v node > /dev/null; then
  echo "tools: npm packages not installed (bash tests/deploy/tools.sh --install); skipped"
  exit 77
fi
