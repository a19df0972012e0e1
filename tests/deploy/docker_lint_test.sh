#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest deploy_docker_lint: lints deploy/docker/Dockerfile and deploy/compose.yaml (lint_docker.js).
#   docker_lint_test.sh MESHADAPT_SERVER_BIN MESHADAPT_LOAD_BIN
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
bash "$here/tools.sh"  # exit 77 (skipped) without the npm packages
node "$here/lint_docker.js" "$root/deploy/docker/Dockerfile" "$root/deploy/compose.yaml" "$1" "$2"
