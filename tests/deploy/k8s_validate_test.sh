#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest deploy_k8s_validate: renders deploy/k8s with `kubectl kustomize` (offline: no cluster needed) and
# checks the objects (validate_k8s.js). `kubectl apply --dry-run=client` is not used: it needs an API server
# for its type discovery and OpenAPI download.
#   k8s_validate_test.sh MESHADAPT_SERVER_BIN
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
if ! command -v kubectl > /dev/null 2>&1; then
  echo "k8s: kubectl not found (deploy/install-deps.sh installs kubernetes-client); skipped"
  exit 77
fi
bash "$here/tools.sh"  # exit 77 (skipped) without the npm packages
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
kubectl kustomize "$root/deploy/k8s" > "$tmp/rendered.yaml"
node "$here/validate_k8s.js" "$tmp/rendered.yaml" "$1" "$root/deploy/docker/Dockerfile"
