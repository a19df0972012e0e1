#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Makes every picture in docs/images/ from the bundled examples (deploy/examples/) with `meshadapt render`.
#
#   docs/make-pictures.sh [MESHADAPT [OUTDIR]]
#
# MESHADAPT: the meshadapt executable (default $MESHADAPT, else build/bin/meshadapt); OUTDIR: where the
# pictures go (default docs/images). Intermediate meshes go to a temporary folder that is removed. The
# coarsenings are the documented ones (the quick start's box for the plate), so the pictures show what a
# reader gets by running the same commands. Deterministic: the same binary writes the same PNGs.
# The ctest entry `docs_pictures` (tests/docs/) runs this into a temporary folder and checks that every
# picture the docs link to is made.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bin=${1:-${MESHADAPT:-$root/build/bin/meshadapt}}
out=${2:-$root/docs/images}
examples=$root/deploy/examples
if [ ! -x "$bin" ]; then
  echo "make-pictures: $bin is not an executable (give the meshadapt binary as the first argument)" >&2
  exit 1
fi
# The help text is captured first: with pipefail, grep -q's early exit would fail the pipe (SIGPIPE).
help_text=$("$bin" coarsen --help 2>&1 || true)
if [[ "$help_text" != *--quality-field* ]]; then
  echo "make-pictures: $bin coarsen has no --quality-field (needed to colour by coarsened / quality)" >&2
  exit 1
fi
mkdir -p "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
run() { echo "+ $*"; "$@"; }

# 1. The quick start (deploy/quickstart.sh): the plate's right half, two levels; before / after, the cells
#    the coarsening changed coloured.
run "$bin" convert "$examples/plate_with_hole.msh" "$tmp/plate_with_hole.vtu" --quality-field
run "$bin" coarsen "$examples/plate_with_hole.msh" "$tmp/plate_with_hole_coarse.vtu" \
  --box 2.6,0.1,3.9,1.9 --levels 2 --quality-field --quiet
run "$bin" render "$tmp/plate_with_hole.vtu" "$tmp/plate_with_hole_coarse.vtu" "$out/quickstart.png" \
  --color coarsened --view z --size 1600x600

# 2. The same result coloured by quality (scaled Jacobian).
run "$bin" render "$tmp/plate_with_hole_coarse.vtu" "$out/plate_quality.png" --color quality --view z \
  --size 1000x600

# 3. The hex example: the whole bracket, one level (a region smaller than the mesh does not pay for its
#    pillow on a mesh this coarse); before / after coloured by coarsened, then by block.
run "$bin" convert "$examples/bracket.msh" "$tmp/bracket.vtu" --quality-field
run "$bin" coarsen "$examples/bracket.msh" "$tmp/bracket_coarse.vtu" --box 0,0,0,3,3,1 --quality-field --quiet
run "$bin" render "$tmp/bracket.vtu" "$tmp/bracket_coarse.vtu" "$out/bracket.png" \
  --color coarsened --view iso --size 1600x700
run "$bin" render "$tmp/bracket.vtu" "$tmp/bracket_coarse.vtu" "$out/bracket_blocks.png" --color block \
  --view iso --size 1600x700

echo "make-pictures: wrote quickstart.png plate_quality.png bracket.png bracket_blocks.png to $out"
