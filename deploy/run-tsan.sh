#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Builds the server tests with ThreadSanitizer (gcc) into build-tsan/ and runs them; exit 0 only if TSan
# reported nothing. Not part of .ci/run: with Debian's gRPC, Abseil and protobuf (not instrumented) it is
# not clean, and cannot be made clean by suppressing third-party frames only (docs/service.md "Checks":
# what it reports and why). It prints a summary: the number of reports, and those whose top frame is our code
# (server/, clients/, core/, proto/, tests/), the ones worth reading. GTEST_FILTER=... picks tests; extra
# arguments go to cmake's configure step.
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
# The process tests run the server and CLI binaries: instrumented too (their reports go to their logs).
cmake --build build-tsan -j "$jobs" --target server_tests meshadapt meshadapt-server
echo "run-tsan: build took $(($(date +%s) - start)) s"
# ignore_noninstrumented_modules: libc calls made from the uninstrumented libraries are not checked.
export TSAN_OPTIONS="suppressions=$PWD/deploy/tsan.supp:ignore_noninstrumented_modules=1:halt_on_error=0:exitcode=66:history_size=4"
start=$(date +%s)
status=0
build-tsan/bin/server_tests --gtest_brief=1 2> build-tsan/tsan.log || status=$?
echo "run-tsan: server_tests took $(($(date +%s) - start)) s (exit $status; 66: TSan reported)"
echo "run-tsan: $(grep -c 'WARNING: ThreadSanitizer' build-tsan/tsan.log || true) reports (build-tsan/tsan.log);" \
  "top frames in our code:"
grep -A2 'WARNING: ThreadSanitizer' build-tsan/tsan.log | grep -E '^ +#0 ' |
  grep -E '\.\./(server|clients|core|proto|tests)/' | sed -E 's/^ +#0 //; s/ \(.*//' | sort | uniq -c | sort -rn | head -20
exit $status
