#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the core and server tests with AddressSanitizer + UndefinedBehaviorSanitizer (gcc) into
# build-asan/ and runs them: any report fails the run. Extra arguments go to cmake's configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g1"
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Release -DMESHADAPT_WERROR=ON -DMESHADAPT_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" "$@" \
  > build-asan-configure.log 2>&1 || { cat build-asan-configure.log; exit 1; }
rm -f build-asan-configure.log
cmake --build build-asan -j "$jobs" --target core_tests server_tests meshadapt meshadapt-server
# gRPC, protobuf and Abseil are not instrumented; their one-time global allocations are not leaks of ours.
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1"
export LSAN_OPTIONS="suppressions=$PWD/deploy/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Tests over ~3 s in Release (5-10x that under ASan) whose code the faster tests cover: left out here.
declare -A skip=(
  [core_tests]="SizeFitTest.RawPlateWithHoleThreshold:SizeFitTest.ExtrudedHexLBracketThreshold:RegionPropertyTest.Hex*:RegionPropertyTest.OctreeTemplate"
  [server_tests]=""
)
status=0
for t in core_tests server_tests; do
  echo "run-sanitizers: $t"
  start=$(date +%s)
  filter=()
  [ -n "${skip[$t]}" ] && filter=(--gtest_filter="-${skip[$t]}")
  build-asan/bin/$t --gtest_brief=1 "${filter[@]}" || status=1
  echo "run-sanitizers: $t took $(($(date +%s) - start)) s"
done
exit $status
