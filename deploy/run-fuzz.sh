#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds a libFuzzer target (clang, ASan, UBSan) into build-fuzz/ and runs it for a bounded time:
# deploy/run-fuzz.sh [SECONDS] [TARGET] (default 60 s, request_fuzzer: request decoding + mesh validation;
# mesh_file_fuzzer: every mesh file reader; mfem_fuzzer, medit_fuzzer, abaqus_fuzzer: one reader each). The
# corpus stays in build-fuzz/corpus (corpus-TARGET for other targets), seeded with valid inputs; crashes land
# in build-fuzz/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
target=${2:-request_fuzzer}
bash deploy/install-deps.sh --fuzz
jobs=$(nproc 2>/dev/null || echo 2)
cmake -S . -B build-fuzz -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_BUILD_TYPE=Release \
  -DMESHADAPT_FUZZ=ON -DMESHADAPT_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g1" \
  > build-fuzz-configure.log 2>&1 || { cat build-fuzz-configure.log; exit 1; }
rm -f build-fuzz-configure.log
cmake --build build-fuzz -j "$jobs" --target "$target"
corpus=corpus
if [ "$target" != request_fuzzer ]; then
  corpus=corpus-$target
  # libnetcdf / libhdf5 leak on files they fail to open and calloc what a garbage header asks for (NULL
  # and an error code in a normal build): neither is ours to find.
  export ASAN_OPTIONS=detect_leaks=0:allocator_may_return_null=1
fi
mkdir -p "build-fuzz/$corpus"
MESHADAPT_FUZZ_SEEDS="build-fuzz/$corpus" "build-fuzz/bin/$target" -runs=0 "build-fuzz/$corpus" > /dev/null 2>&1
cd build-fuzz
exec "bin/$target" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 "$corpus"
