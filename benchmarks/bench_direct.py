"""Time and peak memory of the direct (SuperLU) global solve: COLAMD vs nested dissection.

    python benchmarks/bench_direct.py                  # default table (about 25 minutes)
    python benchmarks/bench_direct.py --sizes 51 101   # chosen grid sizes (nodes per side)
    python benchmarks/bench_direct.py --old-up-to 151  # run the COLAMD column only up to 151²
    python benchmarks/bench_direct.py --timeout 300    # give up on a case after 300 s

Every case runs in a fresh subprocess (``--case``) so that the peak resident set
(``ru_maxrss``, which sees SuperLU's C allocations) belongs to that case alone;
"MB" is the peak minus the resident set just before the fit.  The old column is
``fit_direct(..., order='colamd')`` (SuperLU's COLAMD column order with partial
pivoting, the method before ``trispline_core/fitting/ordering.py``), the new one
``order='nested'``, the nested-dissection order with diagonal pivots.
:func:`trispline_core.fitting.direct.fit_direct` checks no size limits, so every
size can be measured.  Both fit Franke's function plus 1 % noise on a
mildly nonuniform grid with ``solver='direct'``; "agree" is the largest
``max|new − old| / max|old|`` over z, sx, sy, sxy where both ran.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

MODES = ("interp", "smooth", "auto")


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def problem(n: int):
    rng = np.random.default_rng(n)
    axes = []
    for _ in range(2):
        steps = rng.uniform(1.0, 1.5, n - 1)
        axes.append(np.r_[0.0, np.cumsum(steps)] / steps.sum())
    X, Y = np.meshgrid(*axes, indexing="ij")
    F = franke(X, Y)
    return axes[0], axes[1], F + 0.01 * np.ptp(F) * rng.standard_normal(F.shape)


def run_case(n: int, mode: str, order: str, out: str) -> None:
    """One fit in this process; writes timings, memory and the node parameters to ``out``."""
    from trispline_core.fitting.direct import fit_direct  # no size limits: measure beyond them

    x, y, z = problem(n)
    smoothing = {"interp": None, "smooth": 1e-6, "auto": "auto"}[mode]
    rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with open("/proc/self/statm") as fh:
        now = int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") // 1024
    start = time.perf_counter()
    fit = fit_direct(x, y, z, smoothing=smoothing, order=order)
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    np.savez(out, z=fit.z, sx=fit.sx, sy=fit.sy, sxy=fit.sxy)
    with open(out + ".json", "w") as fh:
        json.dump({"seconds": seconds, "mb": (peak - min(now, rss0)) / 1024, "lam": fit.smoothing}, fh)


def measure(n, mode, order, timeout, tmp):
    out = os.path.join(tmp, f"{n}_{mode}_{order}")
    try:
        subprocess.run(
            [sys.executable, __file__, "--case", str(n), mode, order, out],
            check=True,
            timeout=timeout,
            capture_output=True,
        )
    except subprocess.TimeoutExpired:
        return None, f"> {timeout:.0f} s"
    except subprocess.CalledProcessError as exc:
        return None, "failed: " + exc.stderr.decode().strip().splitlines()[-1][:60]
    with open(out + ".json") as fh:
        info = json.load(fh)
    return out, info


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", nargs=4, help=argparse.SUPPRESS)
    ap.add_argument("--sizes", type=int, nargs="+", default=[51, 101, 151, 201, 301])
    ap.add_argument("--auto-sizes", type=int, nargs="*", default=[65, 101])
    ap.add_argument("--old-up-to", type=int, default=201, help="largest size for the COLAMD column")
    ap.add_argument("--timeout", type=float, default=600.0)
    args = ap.parse_args(argv)
    if args.case:
        n, mode, order, out = args.case
        run_case(int(n), mode, order, out)
        return
    print(f"direct global solve, {os.cpu_count()} cores, numpy {np.__version__}")
    print(
        f"{'nodes':>9} {'mode':>7} | {'COLAMD s':>9} {'MB':>7} | {'nested s':>9} {'MB':>7} | "
        f"{'speed-up':>8} {'agree':>8}"
    )
    cases = [(n, m) for n in args.sizes for m in ("interp", "smooth")]
    cases += [(n, "auto") for n in args.auto_sizes]
    with tempfile.TemporaryDirectory() as tmp:
        for n, mode in cases:
            row = {}
            for order in ("colamd", "nested"):
                if order == "colamd" and n > args.old_up_to:
                    row[order] = (None, "skipped")
                    continue
                row[order] = measure(n, mode, order, args.timeout, tmp)
            cells = []
            for order in ("colamd", "nested"):
                out, info = row[order]
                cells.append(f"{info['seconds']:9.2f} {info['mb']:7.0f}" if out else f"{info:>17}")
            (o_out, o_info), (n_out, n_info) = row["colamd"], row["nested"]
            speed = agree = ""
            if o_out and n_out:
                speed = f"{o_info['seconds'] / n_info['seconds']:7.1f}x"
                a, b = np.load(o_out + ".npz"), np.load(n_out + ".npz")
                agree = f"{max(np.abs(b[k] - a[k]).max() / np.abs(a[k]).max() for k in a.files):8.1e}"
            print(f"{n:>5}²{'':3} {mode:>7} | {cells[0]} | {cells[1]} | {speed:>8} {agree:>8}", flush=True)


if __name__ == "__main__":
    main()
