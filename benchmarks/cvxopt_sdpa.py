#!/usr/bin/env python3
"""Solve an SDPA sparse file (.dat-s) with CVXOPT's solvers.sdp; print one JSON line.

    benchmarks/cvxopt_sdpa.py FILE [--tolerance 1e-8] [--max-iterations 100]

The SDPA problem  min c'x  s.t.  sum_i x_i F_i - F_0 >= 0  (block diagonal; a negative block
size is a diagonal, i.e. LP, block) is handed to CVXOPT as  G x + s = h, s in the cone, with
G_i = -vec(F_i), h = -vec(F_0): LP blocks as the 'l' cone, the others as 's' cones, all G
sparse. Output: {"status", "objective", "dual_objective", "iterations", "seconds", "blas"};
exit 0 when CVXOPT says 'optimal', 1 otherwise, 2 on a file it cannot read.
It is the peer a Python user would reach for; benchmarks/peers.py times it as a whole process
(interpreter start and file reading included, as for the other programs).
"""
import json
import re
import sys
import time


def read_sdpa(path):
    with open(path) as f:
        text = f.read()
    lines = [ln for ln in text.splitlines() if ln.strip() and ln.lstrip()[0] not in '"*']
    tokens = re.split(r"[\s,{}()]+", "\n".join(lines).strip())
    # Keep the numbers: SDPA headers may carry comments after them ("1970 =mdim").
    number = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eEdD][-+]?\d+)?$")
    tokens = [t.replace("D", "e").replace("d", "e") for t in tokens if number.match(t)]
    pos = 0

    def take():
        nonlocal pos
        pos += 1
        return tokens[pos - 1]

    m = int(take())
    nblocks = int(take())
    sizes = [int(take()) for _ in range(nblocks)]
    c = [float(take()) for _ in range(m)]
    entries = []
    while pos + 5 <= len(tokens):
        mat, blk, i, j, v = int(take()), int(take()), int(take()), int(take()), float(take())
        entries.append((mat, blk - 1, i - 1, j - 1, v))
    return m, sizes, c, entries


def main():
    args = sys.argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if args else 2
    path = args[0]
    tol, max_it = 1e-8, 100
    k = 1
    while k < len(args):
        if args[k] == "--tolerance":
            tol = float(args[k + 1])
            k += 2
        elif args[k] == "--max-iterations":
            max_it = int(args[k + 1])
            k += 2
        else:
            print(f"cvxopt_sdpa.py: unknown argument '{args[k]}'", file=sys.stderr)
            return 2
    try:
        m, sizes, c, entries = read_sdpa(path)
    except (OSError, ValueError, IndexError) as e:
        print(f"cvxopt_sdpa.py: {path}: cannot read SDPA sparse data: {e}", file=sys.stderr)
        return 2
    from cvxopt import matrix, spmatrix, solvers

    # Row offsets: LP blocks first (one 'l' cone), then each SDP block (column-major vec).
    lp_offset, lp_total = {}, 0
    sd_blocks = []
    for b, n in enumerate(sizes):
        if n < 0:
            lp_offset[b] = lp_total
            lp_total += -n
        else:
            sd_blocks.append(b)
    sd_index = {b: k for k, b in enumerate(sd_blocks)}
    Gl = ([], [], [])
    Gs = [([], [], []) for _ in sd_blocks]
    hl = [0.0] * lp_total
    hs = [[0.0] * (sizes[b] * sizes[b]) for b in sd_blocks]
    for mat, b, i, j, v in entries:
        sign = -1.0  # G_i = -F_i, h = -F_0
        if sizes[b] < 0:
            if i != j:
                continue
            row = lp_offset[b] + i
            if mat == 0:
                hl[row] += sign * v
            else:
                Gl[0].append(sign * v), Gl[1].append(row), Gl[2].append(mat - 1)
            continue
        n = sizes[b]
        k = sd_index[b]
        pairs = {(i, j), (j, i)}
        for a, bb in pairs:
            row = a + bb * n
            if mat == 0:
                hs[k][row] += sign * v
            else:
                Gs[k][0].append(sign * v), Gs[k][1].append(row), Gs[k][2].append(mat - 1)
    kwargs = {}
    if lp_total:
        kwargs["Gl"] = spmatrix(Gl[0], Gl[1], Gl[2], (lp_total, m))
        kwargs["hl"] = matrix(hl)
    kwargs["Gs"] = [
        spmatrix(g[0], g[1], g[2], (sizes[b] * sizes[b], m)) for g, b in zip(Gs, sd_blocks)
    ]
    kwargs["hs"] = [matrix(h, (sizes[b], sizes[b])) for h, b in zip(hs, sd_blocks)]
    solvers.options.update(
        {"show_progress": False, "abstol": 1e-12, "reltol": tol, "feastol": tol,
         "maxiters": max_it})
    start = time.process_time()
    sol = solvers.sdp(matrix(c), **kwargs)
    seconds = time.process_time() - start
    out = {
        "status": sol["status"],
        "objective": sol["primal objective"],
        "dual_objective": sol["dual objective"],
        "iterations": sol["iterations"],
        "seconds": seconds,
    }
    print(json.dumps(out))
    return 0 if sol["status"] == "optimal" else 1


if __name__ == "__main__":
    sys.exit(main())
