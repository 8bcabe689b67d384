#!/bin/sh
# `gyrosyn serve` under load (benchmarks/results/serve.md).
#
#   benchmarks/serve_load.sh BUILD_DIR [JOBS] [CLIENTS] [TIMEOUT]
#     throughput and latency for small jobs with 1 and 2 workers: a server per worker count on
#     a free loopback port with a fresh jobs folder, serve_load_bench against it (bounded: JOBS
#     jobs, TIMEOUT seconds).
#
#   benchmarks/serve_load.sh BUILD_DIR slow [SLOW] [FLOOD] [DURATION] [BIG]
#     hostile clients: SLOW (50) clients sending a request head one line every 3 s, FLOOD (8)
#     clients sending requests as fast as they can, BIG (2) clients streaming 60 MB chunked
#     bodies, for DURATION (30) seconds, while GET /v1/health is probed every 100 ms. Prints
#     the health latency percentiles and the server's peak memory (VmHWM). Exit 1 when a probe
#     failed or took 1 s or more.
set -eu
BUILD=${1:?usage: serve_load.sh BUILD_DIR [JOBS] [CLIENTS] [TIMEOUT] | BUILD_DIR slow [SLOW] [FLOOD] [DURATION] [BIG]}
GYROSYN=$BUILD/gyrosyn
LOAD=$BUILD/benchmarks/serve_load_bench
TMP=$(mktemp -d)
PID=
cleanup() {
  if [ -n "$PID" ]; then kill -TERM "$PID" 2>/dev/null || true; fi
  rm -rf "$TMP"
}
trap cleanup EXIT

# start_server NAME ARGS…: starts `gyrosyn serve` on a free port; sets PID and PORT.
start_server() {
  NAME=$1
  shift
  "$GYROSYN" serve --listen 127.0.0.1:0 --jobs-dir "$TMP/jobs$NAME" "$@" \
    >"$TMP/out$NAME" 2>"$TMP/log$NAME" &
  PID=$!
  PORT=
  for _ in $(seq 100); do
    PORT=$(sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p' "$TMP/out$NAME")
    [ -n "$PORT" ] && break
    sleep 0.1
  done
  if [ -z "$PORT" ]; then echo "server did not start" >&2; exit 1; fi
}

stop_server() {
  kill -TERM "$PID"
  wait "$PID" || true
  PID=
}

if [ "${2:-}" = "slow" ]; then
  SLOW=${3:-50}
  FLOOD=${4:-8}
  DURATION=${5:-30}
  BIG=${6:-2}
  start_server slow --workers 1
  STATUS=0
  "$LOAD" --port "$PORT" --slow-clients "$SLOW" --flood-clients "$FLOOD" --big-bodies "$BIG" \
    --duration "$DURATION" --slow-interval 3 || STATUS=$?
  echo "server peak memory: $(sed -n 's/^VmHWM:[[:space:]]*//p' /proc/"$PID"/status)"
  stop_server
  exit "$STATUS"
fi

JOBS=${2:-40}
CLIENTS=${3:-4}
TIMEOUT=${4:-300}
for WORKERS in 1 2; do
  start_server "$WORKERS" --workers "$WORKERS" --max-queue 100000
  "$LOAD" --port "$PORT" --jobs "$JOBS" --clients "$CLIENTS" --timeout "$TIMEOUT" || true
  stop_server
done
