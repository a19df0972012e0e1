#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest deploy_docker_build_stage: runs the container's build stage on the host, as CI can (Docker cannot
# run here): deploy/docker/build-stage.sh into a scratch prefix, reusing BUILD_DIR (already built), which
# checks runtime-packages.txt against the executables. Then a server from that prefix, configured only by
# the image's ENV lines (addresses moved to loopback port 0), must answer the image's HEALTHCHECK command.
#   docker_build_stage_test.sh BUILD_DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
build_dir=$1
tmp=$(mktemp -d)
server_pid=""
cleanup() {
  [[ -n "$server_pid" ]] && kill -TERM "$server_pid" 2> /dev/null && wait "$server_pid" 2> /dev/null
  rm -rf "$tmp"
}
trap cleanup EXIT
bash "$root/deploy/docker/build-stage.sh" "$tmp/prefix" "$build_dir"

# The runtime stage's ENV (KEY=VALUE words, continuation lines included) and HEALTHCHECK CMD (JSON array).
dockerfile="$root/deploy/docker/Dockerfile"
mapfile -t env < <(sed -n '/^ENV /,/[^\\]$/p' "$dockerfile" | grep -o 'MESHADAPT_[A-Z_]*=[^ \\]*')
((${#env[@]} > 0)) || { echo "build-stage test: no ENV MESHADAPT_* in the Dockerfile" >&2; exit 1; }
health=$(sed -n '/^HEALTHCHECK /,/[^\\]$/p' "$dockerfile" | grep -o 'CMD \[.*\]' | sed 's/^CMD //')
mapfile -t health_cmd < <(jq -r '.[]' <<< "$health")
[[ "${health_cmd[0]}" == meshadapt ]] || { echo "build-stage test: unexpected HEALTHCHECK $health" >&2; exit 1; }

env "${env[@]}" MESHADAPT_LISTEN=127.0.0.1:0 MESHADAPT_METRICS_LISTEN=127.0.0.1:0 \
  MESHADAPT_PORT_FILE="$tmp/port" "$tmp/prefix/bin/meshadapt-server" > "$tmp/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 100); do [[ -s "$tmp/port" ]] && break; sleep 0.1; done
port=$(cat "$tmp/port")
# The image's log format came from ENV: the first line is a JSON object.
head -1 "$tmp/server.log" | jq -e '.event == "listening"' > /dev/null ||
  { echo "build-stage test: the server did not take MESHADAPT_LOG_FORMAT from the environment" >&2; cat "$tmp/server.log" >&2; exit 1; }
# The health check as the image runs it, the port swapped for the test's.
PATH="$tmp/prefix/bin:$PATH" "${health_cmd[@]/127.0.0.1:50051/127.0.0.1:$port}"
echo "build-stage test: HEALTHCHECK (${health_cmd[*]}) passed against the staged server on port $port"
kill -TERM "$server_pid"
wait "$server_pid"
server_pid=""
echo "build-stage test: passed"
