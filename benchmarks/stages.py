#!/usr/bin/env python3
"""Where a synthesis spends its time: the stages of whole `gyrosyn synth` processes.

    benchmarks/stages.py [--build DIR] [--repeat N] [--timeout S] [--out FILE]

Runs each case N times (default 3) in interleaved rounds, one thread
(OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1), and reads the stage timings every synth writes
to gains.json → stage_seconds (docs/formats.md): reduction, solve, lower bound, observers, LQ
baseline, nominal loops, verification and deployment checks, in wall seconds. "outside" is the
process's wall time minus their sum (process start, reading, writing gains.{json,mat,csv,h}
and rendering the plots). Every figure is the median over the rounds; cpu = user + sys of the
whole process (wait4). Cases: the default design (MBC500 stand-in, r = 3, 21 points) with
`fast`, with `ipopt` (the default backend) and with `fast` without the bearing-constant box
(`--perturb-ki 0 --perturb-kx 0`); r = 6 with 41 points with `fast`, `ipopt` and
`fast --threads 2`. Writes benchmarks/results/stages.md (or --out) atomically and prints it.
About 30 s per round.
"""
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import peers  # noqa: E402  (common_args, run, blas_of, write_table: as for the peer table)

STAGES = ["reduction", "solve", "lower_bound", "observers", "lq", "nominal_loops",
          "verification", "deployment"]
HEADERS = ["reduction", "solve", "lower bound", "observers", "LQ", "nominal loops",
           "verification", "deployment checks"]


def main():
    parsed = peers.common_args(sys.argv[1:], "stages.py", __doc__, repeat=3,
                               timeout=300.0, out_name="stages.md")
    if not isinstance(parsed, tuple):
        return parsed
    gyrosyn, repeat, timeout, out_path = parsed
    r6 = ["--modes-per-plane", "6", "--grid", "41"]
    cases = [
        ("default, fast", ["--solver", "fast"]),
        ("default, ipopt (the default backend)", ["--solver", "ipopt"]),
        ("default, fast, no bearing box", ["--solver", "fast", "--perturb-ki", "0",
                                           "--perturb-kx", "0"]),
        ("r = 6, 41 points, fast", ["--solver", "fast"] + r6),
        ("r = 6, 41 points, ipopt", ["--solver", "ipopt"] + r6),
        ("r = 6, 41 points, fast, --threads 2", ["--solver", "fast", "--threads", "2"] + r6),
    ]
    work = tempfile.mkdtemp(prefix="gyrosyn-stages-")
    try:
        samples = {label: [] for label, _ in cases}
        for rnd in range(repeat):
            for i, (label, extra) in enumerate(cases):
                print(f"stages.py: round {rnd + 1}/{repeat}: {label}", file=sys.stderr,
                      flush=True)
                out_dir = os.path.join(work, f"case{i}")
                cpu, wall, _, code, _ = peers.run(
                    [gyrosyn, "synth", "--out", out_dir] + extra, timeout, work)
                stages = {}
                if code == 0:
                    try:
                        with open(os.path.join(out_dir, "gains.json")) as f:
                            stages = json.load(f).get("stage_seconds", {})
                    except (OSError, ValueError):
                        stages = {}
                samples[label].append((code, cpu, wall, stages))
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True).stdout.strip() or "unknown"
        lines = ["# Where a synthesis spends its time\n",
                 f"`benchmarks/stages.py --repeat {repeat}`, "
                 f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit {commit}, "
                 f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start. "
                 f"Whole `gyrosyn synth` processes, median of {repeat} interleaved runs; the "
                 "stages are gains.json → stage_seconds (wall s), \"outside\" = process wall − "
                 "their sum (start, files, plots). gyrosyn's BLAS: "
                 f"{peers.blas_of(gyrosyn)}, one thread unless `--threads 2`.\n",
                 "| case | exit | cpu s | wall s | " + " | ".join(HEADERS) + " | outside |",
                 "|---|---|---|---|" + "---|" * (len(HEADERS) + 1)]
        for label, _ in cases:
            runs = samples[label]
            codes = sorted({r[0] for r in runs})
            ok = [r for r in runs if r[0] == 0 and all(s in r[3] for s in STAGES)]
            cpu = statistics.median(r[1] for r in runs)
            wall = statistics.median(r[2] for r in runs)
            cells = []
            for s in STAGES:
                cells.append(f"{statistics.median(r[3][s] for r in ok):.3f}" if ok else "—")
            outside = (f"{statistics.median(r[2] - r[3]['total'] for r in ok):.3f}"
                       if ok and all("total" in r[3] for r in ok) else "—")
            lines.append(f"| {label} | {','.join('timeout' if c == -9 else str(c) for c in codes)}"
                         f" | {cpu:.3f} | {wall:.3f} | " + " | ".join(cells) + f" | {outside} |")
        peers.write_table("\n".join(lines) + "\n", out_path)
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
