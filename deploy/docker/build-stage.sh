#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# The container's build stage (deploy/docker/Dockerfile), also run on the host by CI
# (tests/deploy/docker_build_stage_test.sh): builds meshadapt-server, meshadapt and meshadapt-load (Release),
# installs them into PREFIX/bin, checks that the shared libraries they load come from exactly the Debian
# packages in runtime-packages.txt (what the slim runtime stage installs), and runs each once.
#   build-stage.sh PREFIX [BUILD_DIR]
# BUILD_DIR (default build/) is configured without tests and benchmarks unless it is configured already.
set -euo pipefail
cd "$(dirname "$0")/../.."
prefix=${1:?usage: build-stage.sh PREFIX [BUILD_DIR]}
build_dir=${2:-build}
targets=(meshadapt-server meshadapt meshadapt-load)

if [[ ! -f "$build_dir/CMakeCache.txt" ]]; then
  cmake -S . -B "$build_dir" -DCMAKE_BUILD_TYPE=Release -DMESHADAPT_WERROR=ON \
    -DMESHADAPT_BUILD_TESTS=OFF -DMESHADAPT_BUILD_BENCH=OFF
fi
cmake --build "$build_dir" -j "$(nproc 2>/dev/null || echo 2)" --target "${targets[@]}"
mkdir -p "$prefix/bin"
for t in "${targets[@]}"; do
  install -m 0755 "$build_dir/bin/$t" "$prefix/bin/$t"
done

# Packages owning the libraries the executables link directly (their NEEDED entries, resolved by ldd); apt
# brings what those depend on.
needed=$(
  for t in "${targets[@]}"; do
    readelf -d "$prefix/bin/$t" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | while read -r so; do
      lib=$(ldd "$prefix/bin/$t" | awk -v so="$so" '$1 == so && $2 == "=>" { print $3 }')
      # Debian 12 is merged-/usr: ldd may say /lib/... where dpkg knows /usr/lib/... (or the reverse).
      dpkg -S "$lib" 2>/dev/null || dpkg -S "/usr$lib" 2>/dev/null || dpkg -S "${lib#/usr}" 2>/dev/null ||
        { echo "build-stage: no package owns $so (${lib:-not found})" >&2; echo "?$so:"; }
    done
  done | cut -d: -f1 | sort -u
)
listed=$(sed -e 's/#.*//' deploy/docker/runtime-packages.txt | tr -s ' \t' '\n' | sed '/^$/d' | sort -u)
if [[ "$needed" != "$listed" ]]; then
  echo "build-stage: deploy/docker/runtime-packages.txt does not match the libraries linked" >&2
  diff <(echo "$listed") <(echo "$needed") | sed -n 's/^< /  listed, not needed: /p; s/^> /  needed, not listed: /p' >&2
  exit 1
fi
echo "build-stage: $(echo "$needed" | wc -l) runtime packages, as listed"

"$prefix/bin/meshadapt-server" --version
"$prefix/bin/meshadapt" --version
"$prefix/bin/meshadapt-load" --help > /dev/null
echo "build-stage: installed ${targets[*]} into $prefix/bin"
