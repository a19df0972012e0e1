#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs what is needed, builds with warnings as errors, and runs every test with ctest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
# core/ must stay free of gRPC, protobuf and logging (see docs/architecture.md).
if grep -rnE '#include [<"](grpc|google/protobuf|spdlog)' core/; then
  echo "run-tests: core/ includes gRPC, protobuf or spdlog headers" >&2
  exit 1
fi
# buf (the API linter) comes from npm; without npm the proto_buf_lint test reports itself skipped.
if command -v npm >/dev/null 2>&1; then
  bash proto/lint.sh --install || { echo "run-tests: buf lint failed" >&2; exit 1; }
  # The Dockerfile linters and the Kubernetes schemas of tests/deploy, likewise.
  bash tests/deploy/tools.sh --install
fi
bash deploy/build.sh -DMESHADAPT_WERROR=ON
cd build
ctest --output-on-failure -j "$(nproc 2>/dev/null || echo 2)" --timeout 600
