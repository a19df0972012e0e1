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
echo
echo "quickstart: done; converted meshes are in $out/ (open the .vtu files in ParaView)"
