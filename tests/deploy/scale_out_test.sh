#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# ctest deploy_scale_out: three meshadapt-server replicas on loopback, meshadapt-load balancing over all
# three addresses (client-side round-robin, as over the Kubernetes headless Service).
#   1. Every replica serves a share: each one's meshadapt_requests_total{method="Coarsen",code="OK"} (from
#      its /metrics) is at least a sixth of the calls, they add up to the calls, and they match the load
#      report's peerDistribution.
#   2. One replica gets SIGTERM mid-run: it drains and exits 0, the load keeps succeeding on the other two
#      (their counters grow after the signal), and the only failed calls are the ones the drained replica
#      refused with UNAVAILABLE (counted from its request log), every one of them UNAVAILABLE.
#   3. A replica added while a long-lived client runs receives calls once connections age out: a client
#      with one channel over a DNS name (a stand-in for the headless Service's DNS, fake_dns.py, answering
#      with one replica's address, then two) calls replica A; replica B is added to the answer. With
#      --max-connection-age 1, A's GOAWAY makes the client re-resolve, and B serves calls while every call
#      keeps succeeding; without it (the control run first), B serves none.
# Bounded: at most 300 small calls and two GetServerInfo runs of at most 10 + 10 + 1 s (66 s in all at load
# average 15 on 2 cores); servers and load stop on their own or at exit.
#   scale_out_test.sh BIN_DIR              (BIN_DIR holds meshadapt-server and meshadapt-load)
#   scale_out_test.sh BIN_DIR --measure    (not a test: requests per second, 1 vs 3 replicas)
set -euo pipefail
bin=$(cd "${1:?usage: scale_out_test.sh BIN_DIR [--measure]}" && pwd)
here=$(cd "$(dirname "$0")" && pwd)
mode=${2:-test}
tmp=$(mktemp -d)
pids=()
cleanup() {
  for pid in "${pids[@]}"; do kill -TERM "$pid" 2> /dev/null || true; done
  for pid in "${pids[@]}"; do wait "$pid" 2> /dev/null || true; done
  rm -rf "$tmp"
}
trap cleanup EXIT
fail() { echo "scale-out: FAIL: $*" >&2; exit 1; }

# start_replica NAME [server flags...]: a server on 127.0.0.1:0 with metrics on 127.0.0.1:0; sets
# port[NAME], metrics_port[NAME], pid[NAME].
declare -A port metrics_port pid
start_replica() {
  local name=$1
  shift
  rm -f "$tmp/$name.port"
  "$bin/meshadapt-server" --listen "${LISTEN:-127.0.0.1:0}" --metrics-listen 127.0.0.1:0 --port-file "$tmp/$name.port" \
    --log-format json "$@" > "$tmp/$name.log" 2>&1 &
  pid[$name]=$!
  pids+=("$!")
  for _ in $(seq 100); do [[ -s "$tmp/$name.port" ]] && break; sleep 0.1; done
  [[ -s "$tmp/$name.port" ]] || fail "replica $name did not start: $(cat "$tmp/$name.log")"
  port[$name]=$(cat "$tmp/$name.port")
  metrics_port[$name]=$(jq -r 'select(.event == "listening") | .metrics_port' "$tmp/$name.log")
}

# scrape NAME [CODE [METHOD]]: the replica's METHOD (default Coarsen) calls finished with CODE (default OK),
# from its /metrics (plain HTTP over bash's /dev/tcp, so no HTTP client is needed).
scrape() {
  local code=${2:-OK} method=${3:-Coarsen} text
  exec 3<> "/dev/tcp/127.0.0.1/${metrics_port[$1]}"
  printf 'GET /metrics HTTP/1.0\r\nHost: 127.0.0.1\r\n\r\n' >&3
  text=$(cat <&3)
  exec 3<&-
  awk -v method="method=\"$method\"" -v code="code=\"$code\"" \
    '/^meshadapt_requests_total\{/ && index($0, method) && index($0, code) { n += $2 } END { printf "%d\n", n }' \
    <<< "$text"
}

# wait_for SECONDS COMMAND: runs COMMAND (a string) every 50 ms until it succeeds (0) or SECONDS pass (1).
wait_for() {
  local end=$((${EPOCHREALTIME/./} + $1 * 1000000))
  until eval "$2"; do
    ((${EPOCHREALTIME/./} < end)) || return 1
    sleep 0.05
  done
}

# load REPORT [meshadapt-load flags...]: runs the load over all started replicas' addresses.
addresses() {
  local list=() name
  for name in "$@"; do list+=("127.0.0.1:${port[$name]}"); done
  (IFS=,; echo "${list[*]}")
}

if [[ "$mode" == --measure ]]; then
  # Requests per second of the same closed-loop load against one replica and against three, on this machine.
  mesh=${MESH:-quad:200x200}
  requests=${REQUESTS:-120}
  for workers in 1 2; do
    start_replica m1 --workers "$workers"
    start_replica m2 --workers "$workers"
    start_replica m3 --workers "$workers"
    for set in "m1" "m1 m2 m3"; do
      # shellcheck disable=SC2086
      "$bin/meshadapt-load" --server "$(addresses $set)" --generate "$mesh" --concurrency 6 --requests "$requests" \
        --timeout 120 --report "$tmp/measure.json" > /dev/null 2>&1
      printf '%s, %d worker(s) per replica, %d replica(s): %.1f rps, mean %.0f ms, %s\n' "$mesh" "$workers" \
        "$(wc -w <<< "$set")" "$(jq .rps "$tmp/measure.json")" "$(jq '.average / 1e6' "$tmp/measure.json")" \
        "$(jq -c .peerDistribution "$tmp/measure.json")"
    done
    for name in m1 m2 m3; do kill -TERM "${pid[$name]}"; wait "${pid[$name]}"; done
    pids=()
  done
  exit 0
fi

start_replica r1 --workers 1
start_replica r2 --workers 1
start_replica r3 --workers 1
servers=$(addresses r1 r2 r3)
echo "scale-out: replicas on $servers"

# 1. Shares.
calls=90
"$bin/meshadapt-load" --server "$servers" --generate quad:60x60 --concurrency 3 --requests "$calls" --timeout 20 \
  --report "$tmp/phase1.json" > "$tmp/phase1.out" 2>&1 || fail "load failed: $(cat "$tmp/phase1.out")"
ok=$(jq '.statusCodeDistribution.OK // 0' "$tmp/phase1.json")
[[ "$ok" == "$calls" ]] || fail "phase 1: $ok of $calls calls OK: $(jq -c .statusCodeDistribution "$tmp/phase1.json")"
sum=0
for name in r1 r2 r3; do
  served=$(scrape "$name")
  reported=$(jq --arg p "ipv4:127.0.0.1:${port[$name]}" '.peerDistribution[$p] // 0' "$tmp/phase1.json")
  echo "scale-out: replica $name (port ${port[$name]}) served $served of $calls (load report: $reported)"
  ((served * 6 >= calls)) || fail "replica $name served $served of $calls, under a sixth"
  [[ "$served" == "$reported" ]] || fail "replica $name: metrics say $served, the load report $reported"
  sum=$((sum + served))
done
((sum == calls)) || fail "the replicas served $sum calls in all, not $calls"
echo "scale-out: phase 1 rps $(jq '.rps | floor' "$tmp/phase1.json") over 3 replicas"

# 2. SIGTERM one replica mid-run.
declare -A before
for name in r1 r2 r3; do before[$name]=$(scrape "$name"); done
calls=200
"$bin/meshadapt-load" --server "$servers" --generate quad:60x60 --concurrency 4 --rps 40 --requests "$calls" \
  --timeout 20 --max-duration 30 --report "$tmp/phase2.json" > "$tmp/phase2.out" 2>&1 &
load_pid=$!
pids+=("$load_pid")
# Mid-run: once the replica to stop has served 10 calls of this run (at 40 calls/s over three, about 1 s).
for _ in $(seq 200); do (($(scrape r2) >= before[r2] + 10)) && break; sleep 0.05; done
declare -A at_signal
for name in r1 r2 r3; do at_signal[$name]=$(scrape "$name"); done
((at_signal[r2] >= before[r2] + 10)) || fail "replica r2 served $((at_signal[r2] - before[r2])) calls in 10 s"
kill -TERM "${pid[r2]}"
drain_rc=0
wait "${pid[r2]}" || drain_rc=$?
((drain_rc == 0)) || fail "the drained replica exited $drain_rc"
jq -e 'select(.event == "stopped") | .clean' "$tmp/r2.log" > /dev/null || fail "the drained replica did not stop cleanly"
load_rc=0
wait "$load_pid" || load_rc=$?
echo "scale-out: load exit $load_rc: $(grep -E 'Count|Requests/sec' "$tmp/phase2.out" | tr -s ' ' | tr '\n' ' ')"

refused=$(jq -s '[.[] | select(.event == "request" and .method == "Coarsen" and .code == "UNAVAILABLE")] | length' \
  "$tmp/r2.log")
served_r2=$(($(jq -s '[.[] | select(.event == "request" and .method == "Coarsen" and .code == "OK")] | length' \
  "$tmp/r2.log") - before[r2]))
codes=$(jq -c .statusCodeDistribution "$tmp/phase2.json")
total=$(jq '[.statusCodeDistribution[]] | add' "$tmp/phase2.json")
ok=$(jq '.statusCodeDistribution.OK // 0' "$tmp/phase2.json")
unavailable=$(jq '.statusCodeDistribution.UNAVAILABLE // 0' "$tmp/phase2.json")
echo "scale-out: phase 2: codes $codes; the drained replica served $served_r2 ($((served_r2 - at_signal[r2] + before[r2])) of them after the signal, while draining) and refused $refused (UNAVAILABLE)"
((total == calls)) || fail "phase 2 finished $total of $calls calls"
((ok + unavailable == total)) || fail "phase 2 has failures other than UNAVAILABLE: $codes $(jq -c .errorDistribution "$tmp/phase2.json")"
((unavailable == refused)) || fail "phase 2: $unavailable UNAVAILABLE calls, but the drained replica refused $refused"
for name in r1 r3; do
  after=$(scrape "$name")
  echo "scale-out: replica $name served $((at_signal[$name] - before[$name])) before the signal, $((after - at_signal[$name])) after"
  ((after > at_signal[$name])) || fail "replica $name served nothing after the signal"
done

# 3. A replica added while a long-lived client runs.
python=${PYTHON:-/usr/bin/python3}  # Debian's, where python3-grpcio is
: > "$tmp/dns.addresses"
"$python" "$here/fake_dns.py" meshadapt.test "$tmp/dns.addresses" "$tmp/dns.port" > "$tmp/dns.log" 2>&1 &
pids+=("$!")
for _ in $(seq 100); do [[ -s "$tmp/dns.port" ]] && break; sleep 0.1; done
[[ -s "$tmp/dns.port" ]] || fail "the DNS stand-in did not start: $(cat "$tmp/dns.log")"
dns="127.0.0.1:$(cat "$tmp/dns.port")"
for age in 0 1; do
  # A on 127.0.0.1, B on 127.0.0.2 (loopback too), the same port: the DNS answer carries addresses only.
  start_replica "a$age" --workers 1 --max-connection-age "$age"
  echo 127.0.0.1 > "$tmp/dns.addresses"
  rm -f "$tmp/stop$age"
  "$python" "$here/long_lived_client.py" "dns://$dns/meshadapt.test:${port[a$age]}" "$tmp/stop$age" \
    > "$tmp/client$age.json" 2>&1 &
  client_pid=$!
  pids+=("$client_pid")
  # shellcheck disable=SC2016  # evaluated by wait_for, at each try
  wait_for 10 '(($(scrape "a$age" OK GetServerInfo) >= 10))' || fail "age $age: the client's calls did not reach replica A"
  LISTEN="127.0.0.2:${port[a$age]}" start_replica "b$age" --workers 1 --max-connection-age "$age"
  echo 127.0.0.2 >> "$tmp/dns.addresses"
  # Connections age out after 0.9-1.1 s, the client then re-resolves (at most every 0.2 s) and connects
  # to both: B serves within about 2 s. The control waits 3 s (three ages) for what never comes.
  # shellcheck disable=SC2016
  wait_for $((age ? 10 : 3)) '(($(scrape "b$age" OK GetServerInfo) >= 20))' || true
  a_before=$(scrape "a$age" OK GetServerInfo)
  sleep 1  # both serve now (round_robin), or A alone (control)
  touch "$tmp/stop$age"
  wait "$client_pid" || fail "age $age: the long-lived client failed: $(cat "$tmp/client$age.json")"
  served_a=$(scrape "a$age" OK GetServerInfo)
  served_b=$(scrape "b$age" OK GetServerInfo)
  echo "scale-out: phase 3, --max-connection-age $age: replica A served $served_a, replica B (added later)" \
    "$served_b; the client: $(cat "$tmp/client$age.json")"
  ((served_a + served_b == $(jq .ok "$tmp/client$age.json"))) || fail "age $age: the replicas' counts do not add up"
  (($(jq .failed "$tmp/client$age.json") == 0)) || fail "age $age: calls failed: $(cat "$tmp/client$age.json")"
  if ((age == 0)); then
    ((served_b == 0)) || fail "control: replica B served $served_b calls without connection aging"
  else
    ((served_b >= 20)) || fail "replica B, added while the client ran, served $served_b calls (want >= 20)"
    ((served_a > a_before)) || fail "replica A served nothing once B was there (not round-robin)"
  fi
  for name in "a$age" "b$age"; do kill -TERM "${pid[$name]}"; wait "${pid[$name]}" || true; done
done
echo "scale-out: passed"
