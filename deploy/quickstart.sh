#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Quick start: installs what is needed, builds, and runs meshadapt on the bundled quad and hex examples.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
bash deploy/build.sh
out=build/examples
mkdir -p "$out"
run() { echo; echo "\$ $*"; "$@"; }
for mesh in deploy/examples/plate_with_hole.msh deploy/examples/bracket.msh; do
  name=$(basename "$mesh" .msh)
  run build/bin/meshadapt info "$mesh"
  run build/bin/meshadapt validate "$mesh"
  run build/bin/meshadapt convert "$mesh" "$out/$name.vtu"
  run build/bin/meshadapt convert "$out/$name.vtu" "$out/$name.vtk" --ascii
done
# Coarsen the right half of the plate, two levels.
run build/bin/meshadapt coarsen deploy/examples/plate_with_hole.msh "$out/plate_with_hole_coarse.vtu" \
  --box 2.6,0.1,3.9,1.9 --levels 2 --report "$out/plate_with_hole_coarse.json"
# The same job through the gRPC service: a server on a free loopback port, the CLI with --server, the two
# outputs compared byte for byte, then SIGTERM (the server drains and exits 0).
rm -f "$out/server.port"
build/bin/meshadapt-server --listen 127.0.0.1:0 --port-file "$out/server.port" --workers 1 > "$out/server.log" 2>&1 &
server_pid=$!
trap 'kill "$server_pid" 2>/dev/null || true' EXIT
for _ in $(seq 100); do [ -s "$out/server.port" ] && break; sleep 0.1; done
port=$(cat "$out/server.port")
run build/bin/meshadapt coarsen deploy/examples/plate_with_hole.msh "$out/plate_with_hole_coarse_server.vtu" \
  --box 2.6,0.1,3.9,1.9 --levels 2 --server "127.0.0.1:$port"
run cmp "$out/plate_with_hole_coarse.vtu" "$out/plate_with_hole_coarse_server.vtu"
kill -TERM "$server_pid"
wait "$server_pid"
trap - EXIT
echo
echo "quickstart: done; meshes and the coarsening report are in $out/ (open the .vtu files in ParaView);"
echo "the server's log is $out/server.log"
