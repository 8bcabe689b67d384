#!/usr/bin/env python3
"""gyrosyn against CSDP, SDPA, DSDP and CVXOPT, whole processes, side by side, one thread.

    benchmarks/peers.py [--build DIR] [--repeat N] [--warmup 0|1] [--out FILE] [--quick]
                        [--timeout S]

Every solver is run as the program a user would start, on the same SDPA file: `gyrosyn sdp F
--solver fast|newton|ipopt`, `csdp F`, `sdpa -ds F` (epsilonStar = 1e-8), `dsdp5 F -gaptol
1e-8`, and CVXOPT's solvers.sdp through benchmarks/cvxopt_sdpa.py (reltol = feastol = 1e-8);
gyrosyn and CSDP use their defaults (relative gap 1e-8). The problems: SDPLIB control5–7 (from
tests/data/sdplib) and the synthesis LMIs `gyrosyn synth --export-sdpa` writes for the default
design (r = 3, 21 points) and for r = 6 with 41 points. The whole `gyrosyn synth` process
(solve, observer, LQ baseline, verification, deployment checks, files) is timed against CSDP
solving its export, and `--threads 2` against 1.

Runs are interleaved (A B C … A B C …, N rounds, after one warm-up round) so that a drift of
the shared machine's speed hits every solver alike; the figure is the median CPU time (user +
sys of the process and the children it waited for, from wait4) with min–max. "× CSDP" is CSDP's
median CPU time over the solver's. OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1 for every
process; the BLAS column says which library each program's BLAS calls resolve to (ldd, and
the update-alternatives link), so that nobody is compared on the reference BLAS.
Writes benchmarks/results/peers.md (or --out) atomically and prints it.
"""
import json
import os
import re
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def blas_of(path):
    """Which BLAS a binary (or shared object) uses: resolved through ldd and the alternatives."""
    try:
        out = subprocess.run(["ldd", path], capture_output=True, text=True, timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    libs = {}
    for line in out.splitlines():
        m = re.match(r"\s*(\S+)\s+=>\s+(\S+)", line)
        if m:
            libs[m.group(1)] = os.path.realpath(m.group(2))
    names = []
    for key in ("libopenblas.so.0", "libblas.so.3"):
        if key in libs:
            names.append(libs[key])
    if not names:
        try:
            with open(path, "rb") as f:
                if b"OpenBLAS" in f.read():
                    return "OpenBLAS (linked statically)"
        except OSError:
            pass
        return "none found"
    real = names[-1]
    if "openblas" in real:
        m = re.search(r"openblas(?:p)?-r([0-9.]+)", real)
        version = m.group(1) if m else ""
        variant = "pthread" if "pthread" in real else ("serial" if "serial" in real else "")
        return f"OpenBLAS {version} ({variant} build, 1 thread)".replace("  ", " ")
    if "/blas/" in real:
        return "reference BLAS (netlib)"
    if "atlas" in real:
        return "ATLAS"
    if "mkl" in real:
        return "MKL"
    return os.path.basename(real)


def write_table(text, out_path):
    """Writes a results table atomically (a temporary file renamed into place) and prints it."""
    os.makedirs(os.path.dirname(os.path.abspath(out_path)), exist_ok=True)
    tmp = out_path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, out_path)
    print(text)


def common_args(argv, name, doc, repeat, timeout, out_name):
    """--build, --repeat, --timeout, --out (and --help) of the single-table synth benchmarks.

    Returns (gyrosyn path, repeat, timeout, out path), or an exit code: 0 after --help, 2 with
    the reason on stderr for a bad argument or a gyrosyn that is not built.
    """
    build = os.path.join(ROOT, "build")
    out_path = os.path.join(ROOT, "benchmarks", "results", out_name)
    k = 0
    while k < len(argv):
        a = argv[k]
        if a in ("-h", "--help"):
            print(doc.strip())
            return 0
        if a not in ("--build", "--repeat", "--timeout", "--out"):
            print(f"{name}: unknown argument '{a}' (see --help)", file=sys.stderr)
            return 2
        if k + 1 >= len(argv):
            print(f"{name}: {a} needs a value (see --help)", file=sys.stderr)
            return 2
        value = argv[k + 1]
        try:
            if a == "--build":
                # Absolute: the programs run in a scratch folder.
                build = os.path.abspath(value)
            elif a == "--repeat":
                repeat = max(1, int(value))
            elif a == "--timeout":
                timeout = float(value)
            else:
                out_path = value
        except ValueError:
            print(f"{name}: {a}: not a number: '{value}'", file=sys.stderr)
            return 2
        k += 2
    gyrosyn = os.path.join(build, "gyrosyn")
    if not os.access(gyrosyn, os.X_OK):
        print(f"{name}: {gyrosyn}: not built (cmake --build {build})", file=sys.stderr)
        return 2
    return gyrosyn, repeat, timeout, out_path


def run(cmd, timeout, cwd=None):
    """(cpu s, wall s, peak MiB, exit code, stdout) of one whole process.

    The command runs under GNU time, whose %M is the peak resident set of the program itself
    (a child forked from this Python would start with the interpreter's pages counted); the
    CPU time is that of the time process and its child, from wait4.
    """
    env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    start = time.monotonic()
    fd, peak_file = tempfile.mkstemp(prefix="peers-rss-")
    os.close(fd)
    cmd = ["/usr/bin/time", "-f", "%M", "-o", peak_file] + list(cmd)
    with tempfile.TemporaryFile() as out:
        # Own process group: a timeout kills the program, not only the time wrapper.
        proc = subprocess.Popen(cmd, stdout=out, stderr=subprocess.DEVNULL, cwd=cwd, env=env,
                                start_new_session=True)
        deadline = start + timeout
        status, usage = 0, None
        while True:
            pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
            if pid != 0:
                break
            if time.monotonic() > deadline:
                try:
                    os.killpg(proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                pid, status, usage = os.wait4(proc.pid, 0)
                status = -9
                break
            time.sleep(0.002)
        wall = time.monotonic() - start
        out.seek(0)
        text = out.read().decode(errors="replace")
    code = -9 if status == -9 else os.waitstatus_to_exitcode(status)
    peak = float("nan")
    try:
        with open(peak_file) as f:
            last = [ln for ln in f.read().split() if ln.isdigit()]
            peak = int(last[-1]) / 1024.0 if last else peak
    except OSError:
        pass
    os.unlink(peak_file)
    return usage.ru_utime + usage.ru_stime, wall, peak, code, text


def parse(kind, text, workdir):
    """(status, objective, iterations) from a program's output."""
    try:
        if kind == "gyrosyn":
            j = json.loads(text)
            return j.get("status", "?"), float(j.get("objective", "nan")), j.get("iterations", "")
        if kind == "cvxopt":
            j = json.loads(text.strip().splitlines()[-1])
            return j["status"], float(j["objective"]), j["iterations"]
        if kind == "csdp":
            m = re.search(r"Primal objective value:\s*(\S+)", text)
            it = re.findall(r"Iter:\s*(\d+)", text)
            ok = "Success: SDP solved" in text
            partial = "Partial Success" in text
            return ("optimal" if ok else "partial" if partial else "failed",
                    float(m.group(1)) if m else float("nan"), it[-1] if it else "")
        if kind == "sdpa":
            with open(os.path.join(workdir, "sdpa.out")) as f:
                t = f.read()
            m = re.search(r"objValPrimal\s*=\s*(\S+)", t)
            ph = re.search(r"phase\.value\s*=\s*(\S+)", t)
            it = re.search(r"Iteration\s*=\s*(\d+)", t)
            return (ph.group(1) if ph else "?", float(m.group(1)) if m else float("nan"),
                    it.group(1) if it else "")
        if kind == "dsdp":
            m = re.search(r"P Objective\s*:\s*(\S+)", text)
            it = re.findall(r"^\s*(\d+)\s+[-+0-9.e]+\s+[-+0-9.e]+", text, re.M)
            ok = "DSDP Converged" in text
            # DSDP maximises the SDPA dual: its objective is the negative of c'x.
            return ("optimal" if ok else "failed", -float(m.group(1)) if m else float("nan"),
                    it[-1] if it else "")
    except (ValueError, KeyError, OSError, IndexError):
        pass
    return "unreadable output", float("nan"), ""


def main():
    args = sys.argv[1:]
    build = os.path.join(ROOT, "build")
    repeat, quick, timeout, warmup = 3, False, 900.0, 1
    out_path = os.path.join(ROOT, "benchmarks", "results", "peers.md")
    k = 0
    while k < len(args):
        a = args[k]
        if a in ("-h", "--help"):
            print(__doc__.strip())
            return 0
        if a == "--build":
            # Absolute: the programs run in a scratch folder, where a relative path means nothing.
            build = os.path.abspath(args[k + 1])
            k += 2
        elif a == "--repeat":
            repeat = max(1, int(args[k + 1]))
            k += 2
        elif a == "--out":
            out_path = args[k + 1]
            k += 2
        elif a == "--timeout":
            timeout = float(args[k + 1])
            k += 2
        elif a == "--warmup":
            warmup = max(0, min(1, int(args[k + 1])))
            k += 2
        elif a == "--quick":
            quick = True
            k += 1
        else:
            print(f"peers.py: unknown argument '{a}' (see --help)", file=sys.stderr)
            return 2
    gyrosyn = os.path.join(build, "gyrosyn")
    if not os.access(gyrosyn, os.X_OK):
        print(f"peers.py: {gyrosyn}: not built (cmake --build {build})", file=sys.stderr)
        return 2
    programs = {"csdp": shutil.which("csdp"), "sdpa": shutil.which("sdpa"),
                "dsdp5": shutil.which("dsdp5")}
    for name, path in programs.items():
        if path is None:
            print(f"peers.py: {name} is not installed (.ci/install-deps)", file=sys.stderr)
            return 2
    try:
        import cvxopt.base  # noqa: F401
        cvxopt_so = sys.modules["cvxopt.base"].__file__
        cvxopt_python = sys.executable
    except ImportError:
        cvxopt_so, cvxopt_python = None, None
        if os.path.exists("/usr/bin/python3"):
            probe = subprocess.run(["/usr/bin/python3", "-c",
                                    "import cvxopt.base as b; print(b.__file__)"],
                                   capture_output=True, text=True)
            if probe.returncode == 0:
                cvxopt_so, cvxopt_python = probe.stdout.strip(), "/usr/bin/python3"
    work = tempfile.mkdtemp(prefix="gyrosyn-peers-")
    try:
        return bench(gyrosyn, programs, cvxopt_python, cvxopt_so, work, repeat, quick, timeout,
                     out_path, warmup)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def bench(gyrosyn, programs, cvxopt_python, cvxopt_so, work, repeat, quick, timeout, out_path,
          warmup):
    blas = {
        "gyrosyn": blas_of(gyrosyn),
        "csdp": blas_of(programs["csdp"]),
        "sdpa": blas_of(programs["sdpa"]),
        "dsdp": blas_of(programs["dsdp5"]),
        "cvxopt": blas_of(cvxopt_so) if cvxopt_so else "not installed",
    }
    with open(os.path.join(work, "param.sdpa"), "w") as f:
        f.write("100\tunsigned int maxIteration;\n1.0E-8\tdouble 0.0 < epsilonStar;\n"
                "1.0E2\tdouble 0.0 < lambdaStar;\n2.0\tdouble 1.0 < omegaStar;\n"
                "-1.0E12\tdouble lowerBound;\n1.0E12\tdouble upperBound;\n"
                "0.1\tdouble 0.0 <= betaStar < 1.0;\n0.2\tdouble 0.0 <= betaBar < 1.0;\n"
                "0.9\tdouble 0.0 < gammaStar < 1.0;\n1.0E-8\tdouble 0.0 < epsilonDash;\n"
                "%+8.3e\tchar*  xPrint\n%+8.3e\tchar*  XPrint\n%+8.3e\tchar*  YPrint\n"
                "%+10.16e\tchar*  infPrint\n")

    # The synthesis exports (and the whole-process commands behind them).
    designs = [("synthesis r=3, 21 points (default)", []),
               ("synthesis r=6, 41 points", ["--modes-per-plane", "6", "--grid", "41"])]
    problems = []
    for p in (["control5"] if quick else ["control5", "control6", "control7"]):
        problems.append((f"SDPLIB {p}", os.path.join(ROOT, "tests", "data", "sdplib",
                                                      p + ".dat-s"), None))
    for label, extra in designs:
        path = os.path.join(work, re.sub(r"[^a-z0-9]+", "_", label) + ".dat-s")
        out_dir = os.path.join(work, "export_" + os.path.basename(path))
        r = subprocess.run([gyrosyn, "synth", "--solver", "fast", "--out", out_dir,
                            "--export-sdpa", path] + extra, capture_output=True, text=True,
                           env=dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1"))
        if r.returncode not in (0, 1) or not os.path.exists(path):
            print(f"peers.py: export of {label} failed:\n{r.stderr}", file=sys.stderr)
            return 1
        problems.append((label, path, extra))

    lines = []
    commit = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip() or "unknown"
    cpu = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            m = re.search(r"model name\s*:\s*(.+)", f.read())
            cpu = m.group(1).strip() if m else cpu
    except OSError:
        pass
    load = os.getloadavg()[0]
    lines.append("# gyrosyn against its peers, whole processes, one thread\n")
    lines.append(f"`benchmarks/peers.py --repeat {repeat}`{' --quick' if quick else ''}, "
                 f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, commit {commit}, "
                 f"{os.cpu_count()} × {cpu}, load average {load:.2f} at the start. "
                 f"Median of {repeat} interleaved runs"
                 f"{' after a warm-up round' if warmup else ' (no warm-up round)'} (min–max in "
                 "brackets); a run over the time bound is killed and shown as a timeout; "
                 "cpu = user + sys seconds of the whole process (file reading, interpreter "
                 "start for CVXOPT, everything); × CSDP = CSDP's median cpu / the solver's "
                 "(> 1: faster than CSDP). OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1.\n")
    lines.append("| program | BLAS it calls |\n|---|---|")
    for name in ("gyrosyn", "csdp", "sdpa", "dsdp", "cvxopt"):
        lines.append(f"| {name} | {blas[name]} |")
    lines.append("")

    def table(title, commands, reference_label="csdp"):
        """commands: list of (label, kind, argv, cwd). Interleaved rounds; returns rows."""
        print(f"peers.py: {title}", file=sys.stderr, flush=True)
        samples = {c[0]: [] for c in commands}
        last = {}
        for rnd in range(repeat + warmup):
            for label, kind, argv, cwd in commands:
                if label in last and last[label][3] == -9:
                    continue  # timed out once: not run again
                cpu_s, wall, peak, code, text = run(argv, timeout, cwd)
                if rnd >= warmup or code == -9:
                    samples[label].append((cpu_s, wall, peak))
                last[label] = (cpu_s, wall, peak, code, text, kind, cwd)
        ref = statistics.median(s[0] for s in samples[reference_label]) \
            if samples.get(reference_label) else float("nan")
        rows = []
        for label, kind, argv, cwd in commands:
            s = samples[label]
            cpu_s = [x[0] for x in s]
            med = statistics.median(cpu_s)
            code = last[label][3]
            status, obj, it = parse(kind, last[label][4], cwd) if code != -9 else \
                (f"timeout {timeout:.0f} s", float("nan"), "")
            rows.append(dict(label=label, kind=kind, status=status, objective=obj, iterations=it,
                             cpu=med, cpu_min=min(cpu_s), cpu_max=max(cpu_s),
                             wall=statistics.median(x[1] for x in s),
                             peak=max((x[2] for x in s if x[2] == x[2]), default=float("nan")),
                             ratio=ref / med if med > 0 else
                             float("nan"), code=code))
        return rows

    def fmt_rows(rows, ref_obj):
        out = ["| solver | BLAS | status | objective | rel. diff to CSDP | iterations | cpu s "
               "[min–max] | wall s | peak MiB | × CSDP |",
               "|---|---|---|---|---|---|---|---|---|---|"]
        for r in rows:
            diff = abs(r["objective"] - ref_obj) / max(1.0, abs(ref_obj)) \
                if r["objective"] == r["objective"] and ref_obj == ref_obj else float("nan")
            b = blas["gyrosyn"] if r["kind"] in ("gyrosyn", "synth") else blas.get(r["kind"], "")
            if r["code"] == -9:  # killed at the time bound: no CPU figure, no ratio
                out.append(f"| {r['label']} | {b} | {r['status']} | — | — | — | > {timeout:.0f} | "
                           f"{r['wall']:.3f} | — | — |")
                continue
            out.append(f"| {r['label']} | {b} | {r['status']} | {r['objective']:.10g} | "
                       f"{diff:.1e} | {r['iterations']} | {r['cpu']:.3f} [{r['cpu_min']:.3f}–"
                       f"{r['cpu_max']:.3f}] | {r['wall']:.3f} | {r['peak']:.0f} | "
                       f"{r['ratio']:.2f} |")
        return out

    for label, path, extra in problems:
        d = os.path.join(work, "run_" + os.path.basename(path))
        os.makedirs(d, exist_ok=True)
        cmds = [
            ("gyrosyn fast", "gyrosyn", [gyrosyn, "sdp", path, "--solver", "fast", "--json"], d),
            ("gyrosyn newton", "gyrosyn", [gyrosyn, "sdp", path, "--solver", "newton", "--json"],
             d),
            ("gyrosyn ipopt", "gyrosyn", [gyrosyn, "sdp", path, "--solver", "ipopt", "--json"],
             d),
            ("csdp", "csdp", [programs["csdp"], path], d),
            ("sdpa", "sdpa", [programs["sdpa"], "-ds", path, "-o", os.path.join(d, "sdpa.out"),
                              "-p", os.path.join(work, "param.sdpa")], d),
            ("dsdp", "dsdp", [programs["dsdp5"], path, "-gaptol", "1e-8"], d),
        ]
        if cvxopt_python:
            cmds.append(("cvxopt", "cvxopt", [cvxopt_python, os.path.join(HERE, "cvxopt_sdpa.py"),
                                              path], d))
        rows = table(label, cmds)
        ref_obj = next(r["objective"] for r in rows if r["label"] == "csdp")
        m = re.search(r"^\s*(\d+)\s*=?mdim|^\s*(\d+)\s*$", open(path).read(4096), re.M)
        lines.append(f"## {label}\n")
        lines.append(f"`{os.path.relpath(path, ROOT) if path.startswith(ROOT) else os.path.basename(path)}`"
                     + (f" (m = {m.group(1) or m.group(2)})" if m else "") + "\n")
        lines.extend(fmt_rows(rows, ref_obj))
        lines.append("")

        if extra is not None:
            # Whole synthesis processes against CSDP on the export; threads 2 vs 1.
            sd = os.path.join(work, "synth_" + os.path.basename(path))
            out_dirs = {"synth --solver fast": sd + "_f", "synth (ipopt, the default)": sd + "_i",
                        "synth --solver fast --threads 2": sd + "_t"}
            cmds = [
                ("synth --solver fast", "synth",
                 [gyrosyn, "synth", "--solver", "fast", "--out", out_dirs["synth --solver fast"]]
                 + extra, d),
                ("synth (ipopt, the default)", "synth",
                 [gyrosyn, "synth", "--out", out_dirs["synth (ipopt, the default)"]] + extra, d),
                ("synth --solver fast --threads 2", "synth",
                 [gyrosyn, "synth", "--solver", "fast", "--threads", "2", "--out",
                  out_dirs["synth --solver fast --threads 2"]] + extra, d),
                ("sdp --solver fast --threads 2", "gyrosyn",
                 [gyrosyn, "sdp", path, "--solver", "fast", "--threads", "2", "--json"], d),
                ("csdp", "csdp", [programs["csdp"], path], d),
            ]
            rows = table(label + ": whole synth process", cmds)
            for r in rows:
                if r["kind"] == "synth":
                    r["status"] = {0: "written", 1: "written (verdict: unstable)"}.get(
                        r["code"], f"exit {r['code']}")
                    try:
                        with open(os.path.join(out_dirs[r["label"]], "gains.json")) as f:
                            g = json.load(f)
                        r["objective"] = float(g["gamma"])
                        r["iterations"] = g.get("solver", {}).get("iterations", "")
                    except (OSError, ValueError, KeyError, TypeError):
                        r["objective"] = float("nan")
            lines.append(f"### {label}: the whole `gyrosyn synth` process against CSDP on its "
                         "export\n")
            lines.append("objective = γ from gains.json for the synth rows; `--threads 2` "
                         "counts both threads' CPU, so its gain shows in the wall column.\n")
            lines.extend(fmt_rows(rows, ref_obj))
            lines.append("")
            one = next(x for x in rows if x["label"] == "synth --solver fast")
            two = next(x for x in rows if x["label"] == "synth --solver fast --threads 2")
            lines.append(f"Threads: `synth --solver fast` wall {one['wall']:.3f} s with 1 "
                         f"thread, {two['wall']:.3f} s with 2 ({one['wall'] / two['wall']:.2f}×)."
                         "\n")

    write_table("\n".join(lines) + "\n", out_path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
