"""Accuracy and speed of trispline_core beside scipy, in one run, printed as ratios.

    python benchmarks/bench_core.py            # everything (about a minute)
    python benchmarks/bench_core.py accuracy   # Franke convergence table only
    python benchmarks/bench_core.py speed      # build / evaluation timings only
    python benchmarks/bench_core.py memory     # peak memory of a 4001×4001-node spline

Accuracy: Franke's function on uniform grids, max error on a 1001×1001 sample
grid, for the paper's scheme with exact and with 'auto' boundary data, scipy's
RectBivariateSpline (bicubic, s=0) and CloughTocher2DInterpolator.

Speed: best of several runs, numba kernels warmed up first; each trispline timing with
numba's default number of threads and with one (numba.set_num_threads), as wall-clock time
(time.perf_counter), and the one-thread run also as CPU time (time.process_time, beside
scipy's CPU time: scipy's calls are single-threaded), the steadier ratio on a loaded
machine; beside the targets of issue 23 (build ≤ 0.1×, 10^6 evaluations ≤ 0.05× scipy's).
"""

from __future__ import annotations

import os
import platform
import sys
import time

import numpy as np
from scipy.interpolate import CloughTocher2DInterpolator, RectBivariateSpline

from trispline_core import TriSpline


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def franke_derivatives(x, y):
    """Exact (fx, fy, fxy) of Franke's function, written out by hand."""
    a, b = 9 * x, 9 * y
    e1 = 0.75 * np.exp(-((a - 2) ** 2 + (b - 2) ** 2) / 4)
    e2 = 0.75 * np.exp(-((a + 1) ** 2) / 49 - (b + 1) / 10)
    e3 = 0.5 * np.exp(-((a - 7) ** 2 + (b - 3) ** 2) / 4)
    e4 = -0.2 * np.exp(-((a - 4) ** 2) - (b - 7) ** 2)
    gx = [-(a - 2) / 2, -2 * (a + 1) / 49, -(a - 7) / 2, -2 * (a - 4)]
    gy = [-(b - 2) / 2, -0.1 + 0 * b, -(b - 3) / 2, -2 * (b - 7)]
    terms = [e1, e2, e3, e4]
    fx = 9 * sum(e * g for e, g in zip(terms, gx))
    fy = 9 * sum(e * g for e, g in zip(terms, gy))
    fxy = 81 * sum(e * g * h for e, g, h in zip(terms, gx, gy))
    return fx, fy, fxy


def best(func, repeat=5, clock=time.perf_counter):
    times = []
    for _ in range(repeat):
        t = clock()
        func()
        times.append(clock() - t)
    return min(times)


def best_cpu(func, repeat=5):
    """Best CPU time of the process (``time.process_time``): with one thread, the cost of a
    call without the waits a loaded machine adds to its wall-clock time."""
    return best(func, repeat, time.process_time)


def accuracy():
    print("\n## Franke's function: max error on a 1001×1001 grid")
    print(f"{'cells':>6} {'paper exact':>12} {'paper auto':>12} {'bicubic':>12} {'Clough-Tocher':>14}")
    g = np.linspace(0, 1, 1001)
    truth = franke(g[:, None], g[None, :])
    gx, gy = np.meshgrid(g, g, indexing="ij")
    rows = []
    for cells in (16, 32, 64, 128):
        x = np.linspace(0, 1, cells + 1)
        z = franke(x[:, None], x[None, :])
        errs = [np.abs(TriSpline(x, x, z, boundary=b).grid(g, g) - truth).max() for b in (franke_derivatives, "auto")]
        errs.append(np.abs(RectBivariateSpline(x, x, z)(g, g) - truth).max())
        X, Y = np.meshgrid(x, x, indexing="ij")
        ct = CloughTocher2DInterpolator(np.c_[X.ravel(), Y.ravel()], z.ravel())
        errs.append(np.abs(ct(gx, gy) - truth).max())
        rows.append(errs)
        print(f"{cells:>6} " + " ".join(f"{e:>12.3e}" for e in errs[:3]) + f" {errs[3]:>14.3e}")
    orders = np.log2(np.array(rows[-2]) / np.array(rows[-1]))
    print(
        f"{'order':>6} " + " ".join(f"{o:>12.2f}" for o in orders[:3]) + f" {orders[3]:>14.2f}" + "   (64 → 128 cells)"
    )


#: The targets of issue 23 item 0 (trispline / scipy), printed beside the ratios.
BUILD_TARGET = 0.1
EVAL_TARGET = 0.05


def _with_threads(threads, func):
    """``func()`` with numba's parallel kernels on ``threads`` threads (None: the default)."""
    import numba

    before = numba.get_num_threads()
    numba.set_num_threads(threads or numba.config.NUMBA_NUM_THREADS)
    try:
        return func()
    finally:
        numba.set_num_threads(before)


def speed():
    """Build and evaluation beside scipy, with numba's default threads and with one thread."""
    import numba

    rng = np.random.default_rng(0)
    threads = numba.config.NUMBA_NUM_THREADS
    print(
        f"\n## Speed (best of 5, seconds; ratio = trispline / scipy; numba {numba.__version__}, "
        f"threading layer chosen at the first launch)"
    )
    n = 2001
    x = np.linspace(0, 1, n)
    z = franke(x[:, None], x[None, :])
    b = dict(zip(("sx_bottom", "sxy_bottom"), franke_derivatives(x, 0 * x)[::2]))
    fx, fy, fxy = franke_derivatives(0 * x, x)
    b.update(sy_left=fy, sxy_left=fxy)
    b["sxy_left"][0] = b["sxy_bottom"][0]
    TriSpline(x[:50], x[:50], z[:50, :50])  # compile / load the kernels
    s = TriSpline(x, x, z, boundary=b)
    r = RectBivariateSpline(x, x, z)
    xq, yq = rng.uniform(0, 1, 10**6), rng.uniform(0, 1, 10**6)
    s(xq[:10], yq[:10])
    s.value_and_gradient(xq[:10], yq[:10])
    g = np.linspace(0, 1, 1000)
    s.grid(g[:10], g[:10])
    print(f"layer: {numba.threading_layer()}")

    rows = [  # (what, scipy, trispline, target)
        (
            f"build {n}×{n}, given boundary",
            "RectBivariateSpline",
            lambda: RectBivariateSpline(x, x, z),
            lambda: TriSpline(x, x, z, boundary=b),
            BUILD_TARGET,
        ),
        (f"build {n}×{n}, 'auto' boundary", "RectBivariateSpline", None, lambda: TriSpline(x, x, z), BUILD_TARGET),
        ("10^6 scattered values", "RBS.ev", lambda: r.ev(xq, yq), lambda: s(xq, yq), EVAL_TARGET),
        (
            "10^6 values + gradient",
            "RBS.ev ×3",
            lambda: (r.ev(xq, yq), r.ev(xq, yq, dx=1), r.ev(xq, yq, dy=1)),
            lambda: s.value_and_gradient(xq, yq),
            None,
        ),
        ("1000×1000 tensor grid", "RBS(x, y)", lambda: r(g, g), lambda: s.grid(g, g), None),
    ]
    print(
        f"{'':33}{'scipy, wall':>30}  {f'trispline, {threads} threads':>20}  {'trispline, 1 thread':>20}"
        f"  {'scipy, CPU':>10}  {'trispline, 1 thread':>20}  target"
    )
    print(
        f"{'':33}{'':>30}  {'wall s':>10}{'ratio':>10}  {'wall s':>10}{'ratio':>10}"
        f"  {'':>10}  {'CPU s':>10}{'ratio':>10}"
    )
    t_scipy = c_scipy = None
    for what, name, scipy_call, ours, target in rows:
        if scipy_call is not None:
            repeat = 3 if what.startswith("build") else 5
            t_scipy = best(scipy_call, repeat)
            c_scipy = best_cpu(scipy_call, repeat)
        t_default = _with_threads(None, lambda: best(ours))
        t_one = _with_threads(1, lambda: best(ours))
        c_one = _with_threads(1, lambda: best_cpu(ours))

        def ratio(t, base):
            mark = "" if not target else (" ok" if t / base <= target else "  !")
            return f"{t:>10.4f}{t / base:>7.3f}{mark:3}"

        print(
            f"{what:33}{name:>20}{t_scipy:>10.4f}  {ratio(t_default, t_scipy)}  {ratio(t_one, t_scipy)}  "
            f"{c_scipy:>10.4f}  {ratio(c_one, c_scipy)}  {f'≤ {target:g}' if target else ''}"
        )
    fresh = TriSpline(x, x, z, boundary=b)

    def first_call():
        t = time.process_time()
        fresh(xq, yq)
        return time.process_time() - t

    first = _with_threads(1, first_call)
    print(
        f"(a spline's first big scattered evaluation also packs its parameters per node, once: the first "
        f"10^6 values of a fresh spline took {first:.4f} s CPU on 1 thread; best-of-5 timings above leave it out)"
    )


def memory():
    """Peak traced memory (tracemalloc: numpy reports its buffers) of building and
    evaluating a 4001×4001-node spline, beside the size of its parameter arrays."""
    import tracemalloc

    n = 4001
    x = np.linspace(0, 1, n)
    z = np.sin(7 * x)[:, None] * np.cos(5 * x)[None, :]
    TriSpline(x[:9], x[:9], z[:9, :9])
    tracemalloc.start()
    s = TriSpline(x, x, z)
    _, peak_build = tracemalloc.get_traced_memory()
    s(np.random.default_rng(0).uniform(0, 1, 10**6), 0.5)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    params = 3 * s.sx.nbytes
    mib = 2.0**20
    print("\n## Memory, 4001×4001 nodes (tracemalloc peak; the caller's z is not counted)")
    print(
        f"parameter arrays sx, sy, sxy: {params / mib:.0f} MiB;  peak while building: {peak_build / mib:.0f} MiB "
        f"= {peak_build / params:.2f}×;  with 10^6 evaluations: {peak / mib:.0f} MiB = {peak / params:.2f}×  "
        "(the spline keeps its own copy of z)"
    )


def main(argv):
    print(
        f"# trispline_core benchmark — {time.strftime('%Y-%m-%d')}, {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores (load average {os.getloadavg()[0]:.1f}), Python {platform.python_version()}, "
        f"numpy {np.__version__}"
    )
    parts = argv[1:] or ["accuracy", "speed", "memory"]
    for part in parts:
        {"accuracy": accuracy, "speed": speed, "memory": memory}[part]()


if __name__ == "__main__":
    main(sys.argv)
