#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the server tests with ThreadSanitizer (gcc) into build-tsan/ and runs them: any report fails the
# run. gRPC, protobuf and Abseil come from Debian, not instrumented: their own accesses are invisible to
# TSan, and the reports they cause are suppressed by deploy/tsan.supp (third-party frames only, never
# ours). Extra arguments go to cmake's configure step.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
jobs=$(nproc 2>/dev/null || echo 2)
flags="-fsanitize=thread -fno-omit-frame-pointer -g1"
start=$(date +%s)
cmake -S . -B build-tsan -DCMAKE_BUILD_TYPE=Release -DMESHADAPT_WERROR=ON -DMESHADAPT_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" "$@" \
  > build-tsan-configure.log 2>&1 || { cat build-tsan-configure.log; exit 1; }
rm -f build-tsan-configure.log
# The process tests run the server and CLI binaries: instrumented too.
cmake --build build-tsan -j "$jobs" --target server_tests meshadapt meshadapt-server
echo "run-tsan: build took $(($(date +%s) - start)) s"
# halt_on_error: the first report fails the run (exit 66), with its stacks on stderr.
export TSAN_OPTIONS="suppressions=$PWD/deploy/tsan.supp:halt_on_error=1:exitcode=66:second_deadlock_stack=1:history_size=4:print_suppressions=0"
start=$(date +%s)
status=0
build-tsan/bin/server_tests --gtest_brief=1 || status=$?  # GTEST_FILTER=... picks tests
echo "run-tsan: server_tests took $(($(date +%s) - start)) s (exit $status)"
exit $status
