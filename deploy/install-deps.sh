#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs every Debian 12 package meshadapt needs to build, test and run. Idempotent: packages already
# installed are skipped, and apt is not touched at all when nothing is missing. Used by the README's quick
# start, by .ci/run and by the container build.
set -euo pipefail

PACKAGES=(
  # toolchain
  g++ make cmake pkg-config
  # core and io
  libabsl-dev zlib1g-dev
  # command-line tool
  libcli11-dev nlohmann-json3-dev
  # gRPC service and client: API code generation, transport, TLS / checksum, logs, metrics
  protobuf-compiler protobuf-compiler-grpc libprotobuf-dev libgrpc++-dev libssl-dev libspdlog-dev
  prometheus-cpp-dev
  # tests and benchmarks (openssl: throwaway certificates for the TLS tests)
  libgtest-dev libgmock-dev libbenchmark-dev openssl
)
# `install-deps.sh --fuzz`: also clang and libFuzzer, for deploy/run-fuzz.sh.
if [[ "${1:-}" == "--fuzz" ]]; then
  PACKAGES+=(clang libclang-rt-14-dev)
fi
# Optional, only to regenerate test and example meshes: gmsh python3-meshio (not installed here).

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
