#!/bin/sh
# The benchmark suite: one command prints every table and writes it to benchmarks/results/,
# together with a description of the machine (benchmarks/results/machine.md), then copies the
# latest tables into README.md between the "benchmarks:begin/end" markers.
#
#   benchmarks/run_all.sh [--quick] [build-dir]
#   benchmarks/run_all.sh --readme-only     # only copy the stored tables into README.md
#
# Tables (each also runnable on its own, see the README):
#   peers.md       whole processes against CSDP, SDPA, DSDP, CVXOPT on OpenBLAS    peers.py
#   industrial.md  40-state compressor synthesis against the default design          industrial.py
#   stages.md      where a synthesis spends its time (gains.json stage_seconds)      stages.py
#   sdplib.md      SDP solvers on SDPLIB (ipopt, newton vs CSDP, SDPA, DSDP)      run_sdplib.sh
#   sparse_newton.md  newton's CHOLMOD path vs dense and CSDP on sparse chain SDPs sparse_newton_bench
#   synthesis.md   solvers on the gain-scheduling LMIs, r = 2…6, grids 11/21/41   synthesis_bench
#   reduction.md   proposed plane reductions vs conventional, band errors, time  reduction_bench
#   simulation.md  run-up simulation and frozen-speed response wall time          simulation_bench
#   serve.md       job service throughput/latency, 1 and 2 workers                serve_load.sh
# --quick runs reduced sets (minutes instead of about an hour) for a smoke check.
# Single threaded BLAS (OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1), as the SDPLIB baselines.
set -e
here=$(cd "$(dirname "$0")/.." && pwd)
quick=0
readme_only=0
if [ "${1:-}" = "--quick" ]; then quick=1; shift; fi
if [ "${1:-}" = "--readme-only" ]; then readme_only=1; shift; fi
build=${1:-$here/build}
results=$here/benchmarks/results
[ $quick = 1 ] && results=$here/benchmarks/results/quick   # never overwrite the full tables
mkdir -p "$results"
export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1

update_readme() {
  readme=$here/README.md
  if grep -q '<!-- benchmarks:begin -->' "$readme" && grep -q '<!-- benchmarks:end -->' "$readme"; then
    tmp=$readme.tmp.$$
    {
      sed -n '1,/<!-- benchmarks:begin -->/p' "$readme"
      echo
      for f in machine peers stages industrial sdplib sparse_newton synthesis reduction simulation serve; do
        [ -f "$results/$f.md" ] || continue
        # Demote the tables' headings by two levels so they nest under the README's section.
        sed 's/^# /### /; s/^## /#### /' "$results/$f.md"
        echo
      done
      sed -n '/<!-- benchmarks:end -->/,$p' "$readme"
    } >"$tmp"
    mv "$tmp" "$readme"
    echo "updated the benchmark section of $readme"
  fi
}
if [ $readme_only = 1 ]; then update_readme; exit 0; fi

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$here" -B "$build" -DCMAKE_BUILD_TYPE=Release
fi
cmake --build "$build" -j"$(nproc)" --target sdplib_bench synthesis_bench reduction_bench \
  simulation_bench serve_load_bench sparse_newton_bench gyrosyn

# --- machine description -------------------------------------------------------------------
machine=$results/machine.md
{
  echo "# Machine of the latest benchmark run"
  echo
  echo "- date: $(date -u '+%Y-%m-%d %H:%M UTC')"
  echo "- commit: $(git -C "$here" rev-parse --short HEAD 2>/dev/null || echo unknown)$(git -C "$here" diff --quiet 2>/dev/null || echo ' (with local changes)')"
  echo "- cpu: $(grep -m1 'model name' /proc/cpuinfo | sed 's/.*: //') — $(nproc) hardware threads"
  echo "- memory: $(awk '/MemTotal/ {printf "%.1f GiB", $2 / 1048576}' /proc/meminfo)"
  echo "- os: $(. /etc/os-release && echo "$PRETTY_NAME"), kernel $(uname -r)"
  echo "- compiler: $(c++ --version | head -1)"
  echo "- load average at start: $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "- BLAS threads: 1 (OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1)"
  echo "- mode: $([ $quick = 1 ] && echo 'quick (reduced sets)' || echo full)"
} >"$machine"
cat "$machine"

# --- tables -----------------------------------------------------------------------------------
if [ $quick = 1 ]; then
  "$here/benchmarks/run_sdplib.sh" "$build" control1 control2 control3 truss1 theta1 \
    --out "$results/sdplib.md"
  "$build/benchmarks/synthesis_bench" --orders 2,3 --grids 11,21 --solvers fast,newton,csdp \
    --time-limit 120 --out "$results/synthesis.md"
  "$build/benchmarks/reduction_bench" --orders 2,3,4 --repeat 3 --out "$results/reduction.md"
  "$build/benchmarks/simulation_bench" --repeat 1 --out "$results/simulation.md"
  "$build/benchmarks/sparse_newton_bench" --nodes 100,333 --out "$results/sparse_newton.md"
  python3 "$here/benchmarks/peers.py" --build "$build" --quick --repeat 1 --warmup 0 \
    --timeout 60 --out "$results/peers.md"
  python3 "$here/benchmarks/stages.py" --build "$build" --repeat 1 --out "$results/stages.md"
else
  python3 "$here/benchmarks/peers.py" --build "$build" --repeat 2 --warmup 0 --timeout 60 \
    --out "$results/peers.md"
  python3 "$here/benchmarks/industrial.py" --build "$build" --repeat 2 \
    --out "$results/industrial.md"
  python3 "$here/benchmarks/stages.py" --build "$build" --repeat 3 --out "$results/stages.md"
  "$here/benchmarks/run_sdplib.sh" "$build" --out "$results/sdplib.md"
  "$build/benchmarks/synthesis_bench" --orders 2,3,4,5,6 --grids 11,21,41 --time-limit 600 \
    --out "$results/synthesis.md"
  "$build/benchmarks/reduction_bench" --out "$results/reduction.md"
  "$build/benchmarks/simulation_bench" --out "$results/simulation.md"
  "$build/benchmarks/sparse_newton_bench" --nodes 100,333,1000 --out "$results/sparse_newton.md"
fi
# Service throughput/latency: small jobs, 1 and 2 workers (bounded: 40 jobs, 300 s).
{
  echo "# Job service throughput (gyrosyn serve)"
  echo
  echo "Command: \`benchmarks/serve_load.sh BUILD 40 4 300\` (small jobs: r = 2, grid 5, solver fast;"
  echo "4 client threads; loopback)."
  echo
  "$here/benchmarks/serve_load.sh" "$build" 40 4 300
} >"$results/serve.md.tmp" && mv "$results/serve.md.tmp" "$results/serve.md"
cat "$results/serve.md"

# --- README: the latest tables between the markers -------------------------------------------
[ $quick = 0 ] && update_readme
echo "tables written to $results"
