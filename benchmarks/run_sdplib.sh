#!/bin/sh
# SDPLIB benchmark, single thread: builds sdplib_bench and writes benchmarks/results/sdplib.md.
#   benchmarks/run_sdplib.sh [build-dir] [extra sdplib_bench arguments...]
set -e
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build}
[ $# -gt 0 ] && shift
cmake --build "$build" --target sdplib_bench
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1
exec "$build/benchmarks/sdplib_bench" "$@"
