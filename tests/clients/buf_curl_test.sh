#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# A third-party client reaches the server: `buf curl` (npm @bufbuild/buf, in proto/.buf like proto/lint.sh)
# against a meshadapt-server on 127.0.0.1:0 (MESHADAPT_SERVER_BIN):
#   GetServerInfo and a dry-run Coarsen with the schema from server reflection;
#   grpc.health.v1.Health/Check with Debian grpc-proto's health.proto as the schema and with the schema from
#   reflection; --list-methods through reflection lists every service.
# Exit 77 (skipped) when buf is not installed and npm is not there to install it.
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
server_bin=${MESHADAPT_SERVER_BIN:-$repo/build/bin/meshadapt-server}
health_proto=/usr/share/grpc-proto/grpc/health/v1/health.proto
python=/usr/bin/python3

buf=$(command -v buf || true)
if [[ -z "$buf" && ! -x "$repo/proto/.buf/node_modules/.bin/buf" ]] && command -v npm >/dev/null 2>&1; then
  npm install --prefix "$repo/proto/.buf" --no-audit --no-fund "@bufbuild/buf@$(cat "$repo/proto/buf.version")" >/dev/null
fi
[[ -n "$buf" ]] || buf="$repo/proto/.buf/node_modules/.bin/buf"
if [[ ! -x "$buf" ]]; then
  echo "buf_curl_test: buf not found and no npm to install it (proto/lint.sh --install); skipped"
  exit 77
fi
if [[ ! -f "$health_proto" ]]; then
  echo "buf_curl_test: $health_proto missing (Debian package grpc-proto: bash deploy/install-deps.sh)" >&2
  exit 1
fi

tmp=$(mktemp -d)
server_pid=""
cleanup() {
  [[ -n "$server_pid" ]] && kill "$server_pid" 2>/dev/null || true
  rm -rf "$tmp"
}
trap cleanup EXIT
"$server_bin" --listen 127.0.0.1:0 --port-file "$tmp/port" --workers 1 --queue 3 > "$tmp/server.log" 2>&1 &
server_pid=$!
for _ in $(seq 150); do [[ -s "$tmp/port" ]] && break; sleep 0.1; done
port=$(cat "$tmp/port")
url="http://127.0.0.1:$port"
echo "buf_curl_test: $("$buf" --version) against meshadapt-server on 127.0.0.1:$port"

passed=0
failed=0
# check NAME EXPECTED_EXIT PYTHON_ASSERTIONS -- BUF_CURL_ARGS...: the responses (JSON documents) are in `docs`.
check() {
  local name=$1 want=$2 assertions=$3
  shift 4
  local rc=0
  "$buf" curl --protocol grpc --http2-prior-knowledge --connect-timeout 10 "$@" > "$tmp/out.json" 2> "$tmp/err" || rc=$?
  if [[ $rc -ne $want ]]; then
    echo "FAIL $name: buf curl exited $rc, expected $want"; cat "$tmp/out.json" "$tmp/err"; failed=$((failed + 1)); return
  fi
  if "$python" - "$tmp/out.json" "$tmp/err" <<EOF
import base64, hashlib, json, struct, sys
text = open(sys.argv[1]).read() + open(sys.argv[2]).read()
docs, i, decoder = [], 0, json.JSONDecoder()
while True:
    while i < len(text) and text[i].isspace():
        i += 1
    if i >= len(text):
        break
    doc, i = decoder.raw_decode(text, i)
    docs.append(doc)
$assertions
EOF
  then
    echo "ok   $name"; passed=$((passed + 1))
  else
    echo "FAIL $name"; cat "$tmp/out.json" "$tmp/err"; failed=$((failed + 1))
  fi
}

check "GetServerInfo through reflection" 0 '
(info,) = docs
assert info["api"] == "meshadapt.v1", info
assert info["version"], info
assert info["supportedCellTypes"] == ["CELL_TYPE_QUAD4", "CELL_TYPE_HEX8"], info
assert info["workers"] == 1 and info["queue"] == 3 and info["maxLevels"] == 64, info
assert int(info["maxCells"]) == 20000000 and int(info["maxMessageBytes"]) == 4 << 20, info
' -- "$url/meshadapt.v1.MeshAdaptService/GetServerInfo"

for service in "" meshadapt.v1.MeshAdaptService; do
  check "Health/Check \"$service\" with grpc-proto's health.proto" 0 '
assert docs == [{"status": "SERVING"}], docs
' -- --schema "$health_proto" -d "{\"service\": \"$service\"}" "$url/grpc.health.v1.Health/Check"
done

# Reflection describes every service it lists: `buf curl --list-methods` loads them all.
rc=0
"$buf" curl --protocol grpc --http2-prior-knowledge --connect-timeout 10 --list-methods "$url" > "$tmp/methods" 2> "$tmp/err" || rc=$?
if [[ $rc -eq 0 ]] && grep -qx "grpc.health.v1.Health/Check" "$tmp/methods" && grep -qx "grpc.health.v1.Health/Watch" "$tmp/methods" \
    && grep -qx "meshadapt.v1.MeshAdaptService/Coarsen" "$tmp/methods" && grep -qx "meshadapt.v1.MeshAdaptService/GetServerInfo" "$tmp/methods"; then
  echo "ok   --list-methods through reflection lists every service"; passed=$((passed + 1))
else
  echo "FAIL --list-methods through reflection (exit $rc)"; cat "$tmp/methods" "$tmp/err"; failed=$((failed + 1))
fi
check "Health/Check with the schema from reflection" 0 '
assert docs == [{"status": "SERVING"}], docs
' -- -d '{"service": ""}' "$url/grpc.health.v1.Health/Check"

# An unknown service: NOT_FOUND (5); buf curl exits with the code shifted left by three.
check "Health/Check of an unknown service is NOT_FOUND" 40 '
assert docs[-1]["code"] == "not_found", docs
' -- --schema "$health_proto" -d '{"service": "no.such.Service"}' "$url/grpc.health.v1.Health/Check"

# The streaming call too: a one-quad mesh, dry run; the summary's SHA-256 is the canonical bytes' one.
check "Coarsen (dry run, streaming) through reflection" 0 '
events = [next(iter(d)) for d in docs]
assert events[0] == "progress" and events[-1] == "summary", events
assert events.count("diagnostics") == 1 and events.count("outputMesh") == 1, events
summary = docs[-1]["summary"]
assert summary["requestId"] == "buf-curl" and summary["dryRun"] and summary["unchanged"], summary
chunk = next(d["outputChunk"] for d in docs if "outputChunk" in d)
assert chunk["connectivity"] == [0, 1, 2, 3] and chunk["blockIds"] == [7], chunk
canonical = struct.pack("<BQQ", 1, 4, 1) + struct.pack("<12d", 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0) \
    + struct.pack("<4I", 0, 1, 2, 3) + struct.pack("<i", 7)
assert base64.b64decode(summary["outputSha256"]) == hashlib.sha256(canonical).digest(), summary
' -- -d '{"header": {"mesh": {"cellType": "CELL_TYPE_QUAD4", "nodeCount": 4, "cellCount": 1},
              "options": {"dryRun": true}, "requestId": "buf-curl"}}
        {"chunk": {"sequence": 0, "coordinates": [0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0],
                   "connectivity": [0, 1, 2, 3], "blockIds": [7]}}' \
  "$url/meshadapt.v1.MeshAdaptService/Coarsen"

kill -TERM "$server_pid"
rc=0
wait "$server_pid" || rc=$?
server_pid=""
if [[ $rc -eq 0 ]]; then
  echo "ok   server drained and exited 0 on SIGTERM"; passed=$((passed + 1))
else
  echo "FAIL server exited $rc on SIGTERM"; cat "$tmp/server.log"; failed=$((failed + 1))
fi
echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
