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
# Coarsen the right half of the plate, two levels (hexahedral coarsening is not implemented yet).
run build/bin/meshadapt coarsen deploy/examples/plate_with_hole.msh "$out/plate_with_hole_coarse.vtu" \
  --box 2.6,0.1,3.9,1.9 --levels 2 --report "$out/plate_with_hole_coarse.json"
echo
echo "quickstart: done; meshes and the coarsening report are in $out/ (open the .vtu files in ParaView)"
