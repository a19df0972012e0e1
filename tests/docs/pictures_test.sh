#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest docs_pictures: runs docs/make-pictures.sh into a fresh folder and checks that it makes every picture
# README.md and docs/*.md link to under docs/images/, each a PNG of some size.
#   pictures_test.sh MESHADAPT ROOT WORKDIR
set -euo pipefail
bin=$1 root=$2 work=$3
rm -rf "$work"
mkdir -p "$work"
bash "$root/docs/make-pictures.sh" "$bin" "$work" > "$work/make-pictures.log" 2>&1 || {
  cat "$work/make-pictures.log"; echo "pictures_test: docs/make-pictures.sh failed" >&2; exit 1; }
# The pictures the docs link to: ](images/NAME.png) in docs/*.md, ](docs/images/NAME.png) in README.md.
names=$(cat "$root/README.md" "$root"/docs/*.md | grep -o '](\(docs/\)\?images/[^)]*)' |
  sed 's|.*images/||; s|)$||' | sort -u)
[ -n "$names" ] || { echo "pictures_test: the docs link to no picture under docs/images/" >&2; exit 1; }
status=0
for name in $names; do
  f=$work/$name
  if [ ! -s "$f" ]; then
    echo "pictures_test: make-pictures.sh did not make $name" >&2; status=1; continue
  fi
  if [ "$(head -c 8 "$f" | od -An -tx1 | tr -d ' \n')" != 89504e470d0a1a0a ]; then
    echo "pictures_test: $name is not a PNG" >&2; status=1; continue
  fi
  size=$(stat -c %s "$f")
  if [ "$size" -lt 10000 ]; then
    echo "pictures_test: $name is only $size bytes" >&2; status=1; continue
  fi
  echo "$name: $size bytes"
done
exit $status
