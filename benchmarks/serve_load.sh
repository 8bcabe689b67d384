#!/bin/sh
# Throughput and latency of `gyrosyn serve` for small jobs with 1 and 2 workers (issue 7).
# Starts a server per worker count on a free loopback port with a fresh jobs folder, runs
# serve_load_bench against it (bounded: JOBS jobs, TIMEOUT seconds), stops the server.
#   benchmarks/serve_load.sh BUILD_DIR [JOBS] [CLIENTS] [TIMEOUT]
set -eu
BUILD=${1:?usage: serve_load.sh BUILD_DIR [JOBS] [CLIENTS] [TIMEOUT]}
JOBS=${2:-40}
CLIENTS=${3:-4}
TIMEOUT=${4:-300}
GYROSYN=$BUILD/gyrosyn
LOAD=$BUILD/benchmarks/serve_load_bench
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
for WORKERS in 1 2; do
  "$GYROSYN" serve --listen 127.0.0.1:0 --jobs-dir "$TMP/jobs$WORKERS" --workers "$WORKERS" \
    --max-queue 100000 >"$TMP/out$WORKERS" 2>"$TMP/log$WORKERS" &
  PID=$!
  PORT=
  for _ in $(seq 100); do
    PORT=$(sed -n 's/.*127\.0\.0\.1:\([0-9]*\).*/\1/p' "$TMP/out$WORKERS")
    [ -n "$PORT" ] && break
    sleep 0.1
  done
  if [ -z "$PORT" ]; then echo "server did not start" >&2; kill "$PID"; exit 1; fi
  "$LOAD" --port "$PORT" --jobs "$JOBS" --clients "$CLIENTS" --timeout "$TIMEOUT" || true
  kill -TERM "$PID"
  wait "$PID" || true
done
