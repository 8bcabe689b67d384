#!/usr/bin/env python3
"""Synthesis at industrial size: the 40-node compressor at r = 10 against the default design.

    benchmarks/industrial.py [--build DIR] [--repeat N] [--timeout S] [--out FILE]

Whole `gyrosyn synth --solver fast` processes, one thread, interleaved rounds (A B C D A B C D
…, no warm-up round): the default design (MBC500 stand-in, r = 3, 21 points) is the yardstick;
the compressor (model/rotors/amb_compressor.toml, 320 full-model states) at r = 10 (40 states,
21 points, m = 1970) runs with its deployment checks on the verification model that `auto`
picks (docs/synthesis.md#verification-model) with check 3's full-model poles at the grid speeds
and wherever that model cannot decide (`full_poles = grid`, the default) and at every dense
speed (`--full-poles all`), on the full
model (`--verification-modes full`), and with `--threads 2`; then the same compressor on a mesh
twice as fine (every element split in two: 79 nodes, 632 full-model states) at r = 3, with
`full_poles` grid and all. The figure is the median CPU time (user + sys, wait4) with min–max;
"× default" is the row's median CPU over the default's (the target is ≤ 40×). The table also
gives γ, peak RSS, and the verification model with its measured error from gains.json.
OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1 for every process. Writes
benchmarks/results/industrial.md (or --out) atomically and prints it. About 7 minutes per round.
"""
import json
import os
import re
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


def refine_mesh(text, factor):
    """The rotor file `text` with every shaft element split into `factor` equal ones: each
    segment's `elements` times `factor`, and every node reference (disk and support `node`, the
    unbalance `element`, the bearing and sensor `elements` lists) moved to the same position,
    node i → factor·(i − 1) + 1. The model is the same rotor on a finer mesh."""
    def node(i):
        return factor * (int(i) - 1) + 1
    text = re.sub(r"^elements = (\d+)", lambda m: f"elements = {factor * int(m.group(1))}", text,
                  flags=re.M)
    text = re.sub(r"^(node|element) = (\d+)", lambda m: f"{m.group(1)} = {node(m.group(2))}",
                  text, flags=re.M)
    return re.sub(r"^elements = \[([\d, ]+)\]",
                  lambda m: "elements = [" + ", ".join(
                      str(node(i)) for i in m.group(1).split(",")) + "]", text, flags=re.M)


def main():
    parsed = peers.common_args(sys.argv[1:], "industrial.py", __doc__, repeat=2,
                               timeout=600.0, out_name="industrial.md")
    if not isinstance(parsed, tuple):
        return parsed
    gyrosyn, repeat, timeout, out_path = parsed
    rotor = os.path.join(ROOT, "model", "rotors", "amb_compressor.toml")
    work = tempfile.mkdtemp(prefix="gyrosyn-industrial-")
    try:
        big = ["--rotor", rotor, "--modes-per-plane", "10"]
        fine = os.path.join(work, "amb_compressor_2x.toml")
        with open(rotor) as f, open(fine, "w") as g:
            g.write(refine_mesh(f.read(), 2))
        fine3 = ["--rotor", fine, "--modes-per-plane", "3"]
        cases = [
            ("default design (r = 3), the yardstick", []),
            ("compressor r = 10, verification model auto", big),
            ("compressor r = 10, auto, --full-poles all", big + ["--full-poles", "all"]),
            ("compressor r = 10, --verification-modes full", big + ["--verification-modes", "full"]),
            ("compressor r = 10, auto, --threads 2", big + ["--threads", "2"]),
            ("compressor on a 2× mesh (78 elements) r = 3, auto", fine3),
            ("compressor on a 2× mesh r = 3, auto, --full-poles all", fine3 + ["--full-poles", "all"]),
        ]
        samples = {label: [] for label, _ in cases}
        last = {}
        for rnd in range(repeat):
            for i, (label, extra) in enumerate(cases):
                print(f"industrial.py: round {rnd + 1}/{repeat}: {label}", file=sys.stderr,
                      flush=True)
                out_dir = os.path.join(work, f"case{i}")
                cpu, wall, peak, code, _ = peers.run(
                    [gyrosyn, "synth", "--solver", "fast", "--out", out_dir] + extra, timeout,
                    work)
                samples[label].append((cpu, wall, peak))
                gains = {}
                try:
                    with open(os.path.join(out_dir, "gains.json")) as f:
                        gains = json.load(f)
                except (OSError, ValueError):
                    pass
                last[label] = (code, gains)
        ref = statistics.median(s[0] for s in samples[cases[0][0]])
        commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True).stdout.strip() or "unknown"
        lines = ["# Synthesis at industrial size\n",
                 f"`benchmarks/industrial.py --repeat {repeat}`, "
                 f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit {commit}, "
                 f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} at the start. "
                 f"Whole `gyrosyn synth --solver fast` processes, median of {repeat} interleaved "
                 "runs (min–max), cpu = user + sys s; × default = the row's median cpu over the "
                 "default design's (target ≤ 40×). gyrosyn's BLAS: "
                 f"{peers.blas_of(gyrosyn)}, one thread.\n",
                 "| case | exit | γ | cpu s [min–max] | wall s | peak MiB | × default | "
                 "deployment checks on | check 3: full-model speeds | "
                 "measured error (max Re λ GS / LQ, s⁻¹; peak \\|S\\| GS / LQ) |",
                 "|---|---|---|---|---|---|---|---|---|---|"]
        for label, _ in cases:
            s = samples[label]
            cpu = [x[0] for x in s]
            med = statistics.median(cpu)
            code, gains = last[label]
            vm = gains.get("verification_model", {})
            if vm.get("kind") == "modal":
                on = f"modal, r_v = {vm.get('modes_per_plane')} ({vm.get('states')} of " \
                     f"{vm.get('full_states')} states)"
                err = f"{vm.get('gs_max_real_error', float('nan')):.2g} / " \
                      f"{vm.get('lq_max_real_error', float('nan')):.2g}; " \
                      f"{vm.get('gs_peak_error', float('nan')):.2g} / " \
                      f"{vm.get('lq_peak_error', float('nan')):.2g}"
                exact = f"{vm.get('exact_pole_speeds', '?')} of {vm.get('dense_speeds', '?')} " \
                        f"({vm.get('full_poles', '?')})"
            else:
                on = f"full model ({vm.get('states', '?')} states)" if vm else "—"
                err = "—"
                exact = "all (the full model)" if vm else "—"
            gamma = gains.get("gamma", float("nan"))
            lines.append(
                f"| {label} | {'timeout' if code == -9 else code} | {gamma:.10g} | "
                f"{med:.2f} [{min(cpu):.2f}–{max(cpu):.2f}] | "
                f"{statistics.median(x[1] for x in s):.2f} | "
                f"{max(x[2] for x in s):.0f} | {med / ref:.1f} | {on} | {exact} | {err} |")
        peers.write_table("\n".join(lines) + "\n", out_path)
        return 0
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
