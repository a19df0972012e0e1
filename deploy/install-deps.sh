#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Installs every Debian 12 package meshadapt needs to build, test and run. Idempotent: packages already
# installed are skipped, and apt is not touched at all when nothing is missing. Used by the README's quick
# start, by .ci/run and by the container build.
set -euo pipefail

PACKAGES=(
  # toolchain
  g++ make cmake pkg-config
  # core and io (libexodusii-dev: Exodus II, with netCDF)
  libabsl-dev zlib1g-dev libexodusii-dev
  # CGNS files (libcgns-dev, with HDF5) and `meshadapt render` (cairo: PNG, SVG, PDF)
  libcgns-dev libcairo2-dev
  # command-line tool
  libcli11-dev nlohmann-json3-dev
  # gRPC service and client: API code generation, transport, TLS / checksum, logs, metrics
  protobuf-compiler protobuf-compiler-grpc libprotobuf-dev libgrpc++-dev libssl-dev libspdlog-dev
  prometheus-cpp-dev
  # tests and benchmarks (openssl: throwaway certificates for the TLS tests)
  libgtest-dev libgmock-dev libbenchmark-dev openssl
  # the Exodus files we write must open in VTK's (ParaView's) vtkExodusIIReader
  python3-vtk9
  # Python client (stubs from protoc's grpc_python_plugin, in protobuf-compiler-grpc) and its tests; the
  # standard health.proto for the buf curl check
  python3 python3-grpcio python3-protobuf python3-numpy python3-meshio grpc-proto
  # deployment tests (tests/deploy): JSON reports and metrics in the scale-out test
  jq
  # coarsening tests on meshes as users have them: gmsh meshes curved parts in the tests
  gmsh
)
# kubectl renders deploy/k8s (`kubectl kustomize`) for its offline check: Debian's kubernetes-client,
# unless a kubectl is installed already (another package's /usr/bin/kubectl would conflict with it).
if ! command -v kubectl >/dev/null 2>&1; then
  PACKAGES+=(kubernetes-client)
fi
# `install-deps.sh --fuzz`: also clang and libFuzzer, for deploy/run-fuzz.sh.
if [[ "${1:-}" == "--fuzz" ]]; then
  PACKAGES+=(clang libclang-rt-14-dev)
fi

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
