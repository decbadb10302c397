"""Noisy-data benchmark: recursion vs global vs smoothing='auto' vs scipy.

Usage: python benchmarks/bench_noisy.py [plot.png] [--big] [--huge] [--iterative]
Prints max errors on a fine grid (Franke, Franke + 1 % noise, a sharp diagonal
step; 32² and 64² cells), a hold-out RMS test, and with --big the build time of
the global method on growing grids: the direct (SuperLU) solve up to 150² cells,
the iterative null-space solve (CG iterations, seconds) on 100², 300² nodes and,
with --huge, 1000² nodes, with prescribed slopes on 300² (1000² with --huge); and the
noisy-data accuracy of the iterative path next
to the direct one on 64² cells.  ``--iterative`` runs only that last section.
Writes a plot (default docs/img/noisy.png).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.interpolate import CloughTocher2DInterpolator, RectBivariateSpline

from trispline_core import TriSpline, interpolate, smooth


def franke(x, y):
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


def step(x, y):
    return np.tanh(50 * (x + y - 1))


def methods(x, y, z, sigma):
    X, Y = np.meshgrid(x, y, indexing="ij")
    ct = CloughTocher2DInterpolator(np.c_[X.ravel(), Y.ravel()], z.ravel())
    out = {
        "recursion": TriSpline(x, y, z).grid,
        "global": interpolate(x, y, z, method="global")[0].grid,
        "global auto": smooth(x, y, z)[0].grid,
        "RBS s=0": RectBivariateSpline(x, y, z, s=0),
        "RBS s=N σ²": RectBivariateSpline(x, y, z, s=z.size * sigma**2),
        "CloughTocher": lambda a, b: ct(a[:, None], b[None, :]),
    }
    return out


def big_iterative(rng, huge: bool):
    """CG iterations and seconds of the iterative null-space solve; its accuracy vs direct."""
    print("\nglobal, iterative null-space solve (interpolation, Franke + 1 % noise)")
    warm = np.linspace(0, 1, 9)
    interpolate(warm, warm, np.sin(warm)[:, None] * warm[None, :], method="global", solver="iterative")  # kernels
    for nodes in (101, 301) + ((1001,) if huge else ()):
        x = y = np.linspace(0, 1, nodes)
        F = franke(*np.meshgrid(x, y, indexing="ij"))
        z = F + 0.01 * np.ptp(F) * rng.standard_normal(F.shape)
        t0 = time.perf_counter()
        _, info = interpolate(x, y, z, method="global", solver="iterative")
        print(
            f"  {nodes:5d}² nodes: {time.perf_counter() - t0:7.2f} s, {info.iterations} CG iterations "
            f"({info.free} free values, relative residual {info.residual_norm:.1e})",
            flush=True,
        )
    # meeting a neighbour tangentially along the left side (both derivatives) and the bottom
    # (cross derivative), on the iterative path
    nodes = 1001 if huge else 301
    x = y = np.linspace(0, 1, nodes)
    X, Y = np.meshgrid(x, y, indexing="ij")
    F = franke(X, Y)
    z = F + 0.01 * np.ptp(F) * rng.standard_normal(F.shape)
    fx = np.gradient(F, x, axis=0)
    fy = np.gradient(F, y, axis=1)
    slopes = {"sx_left": fx[0], "sy_left": fy[0], "sy_bottom": fy[:, 0]}
    t0 = time.perf_counter()
    fit, info = interpolate(x, y, z, method="global", slopes=slopes, solver="iterative")
    miss = max(np.abs(fit.sx[0] - fx[0]).max(), np.abs(fit.sy[0] - fy[0]).max(), np.abs(fit.sy[:, 0] - fy[:, 0]).max())
    print(
        f"  {nodes:5d}² nodes with slopes sx_left, sy_left, sy_bottom: {time.perf_counter() - t0:7.2f} s, "
        f"{info.iterations} CG iterations, largest slope miss {miss:.1e}",
        flush=True,
    )
    x = y = np.linspace(0, 1, 65)
    X, Y = np.meshgrid(x, y, indexing="ij")
    F = franke(X, Y)
    xe = np.linspace(0, 1, 301)
    fe = franke(xe[:, None], xe[None, :])
    print("  64² cells, Franke + 1 % noise, max error on 301²:")
    z = F + 0.01 * np.ptp(F) * rng.standard_normal(F.shape)
    grids = {}
    for solver in ("direct", "iterative"):
        t0 = time.perf_counter()
        fit, info = interpolate(x, y, z, method="global", solver=solver)
        grids[solver] = fit.grid(xe, xe)
        print(
            f"    {solver:9s} {np.abs(grids[solver] - fe).max():.4e}  "
            f"({time.perf_counter() - t0:.2f} s, {info.iterations} iterations)"
        )
    print(
        f"    max |direct − iterative| / range(z) = "
        f"{np.abs(grids['direct'] - grids['iterative']).max() / np.ptp(z):.2e}"
    )


def main(argv):
    plot = Path(next((a for a in argv if not a.startswith("--")), "docs/img/noisy.png"))
    rng = np.random.default_rng(0)
    if "--iterative" in argv:
        big_iterative(rng, "--huge" in argv)
        return
    xe = np.linspace(0, 1, 301)
    rows, table = [], {}
    for cells in (32, 64):
        x = y = np.linspace(0, 1, cells + 1)
        X, Y = np.meshgrid(x, y, indexing="ij")
        for name, f, noise in (("franke", franke, 0.0), ("franke 1%", franke, 0.01), ("step", step, 0.0)):
            F = f(X, Y)
            sigma = noise * np.ptp(F)
            z = F + sigma * rng.standard_normal(F.shape)
            fe = f(xe[:, None], xe[None, :])
            for meth, ev in methods(x, y, z, sigma).items():
                err = float(np.nanmax(np.abs(ev(xe, xe) - fe)))
                table[(cells, name, meth)] = err
                rows.append(f"{cells:4d}² {name:10s} {meth:14s} {err:10.3e}")
    print("max error on a 301² grid\n" + "\n".join(rows))
    # hold-out: fit on every second node of a noisy terrain, RMS on the others
    x = y = np.linspace(0, 1, 65)
    X, Y = np.meshgrid(x, y, indexing="ij")
    terrain = np.sin(5 * X) * np.cos(4 * Y) + 0.5 * np.sin(13 * X + 7 * Y) + 0.3 * X * Y
    noisy = terrain + 0.02 * np.ptp(terrain) * rng.standard_normal(X.shape)
    xs, ys, zs = x[::2], y[::2], noisy[::2, ::2]
    held = np.ones(X.shape, bool)
    held[::2, ::2] = False
    print("\nhold-out RMS (fit on every second node, error vs the noise-free terrain at the others)")
    for meth, ev in methods(xs, ys, zs, 0.02 * np.ptp(terrain)).items():
        fit = ev(x, y)
        print(f"  {meth:14s} {np.sqrt(np.mean((fit - terrain)[held] ** 2)):.4e}")
    if "--big" in argv:
        print("\nglobal build time (interpolation)")
        sizes, times = (25, 50, 100, 150), []
        for cells in sizes:
            x = y = np.linspace(0, 1, cells + 1)
            z = franke(*np.meshgrid(x, y, indexing="ij"))
            t0 = time.perf_counter()
            TriSpline(x, y, z, method="global", solver="direct")
            times.append(time.perf_counter() - t0)
            print(f"  {cells:5d}² cells, direct: {times[-1]:7.2f} s")
        slope = np.polyfit(np.log(np.square(sizes[1:])), np.log(times[1:]), 1)[0]
        print(f"  direct time ~ N^{slope:.2f} (benchmarks/bench_direct.py has the details)")
        big_iterative(rng, "--huge" in argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4))
    names = ["recursion", "global", "global auto", "RBS s=0", "RBS s=N σ²", "CloughTocher"]
    cases = [(c, n) for c in (32, 64) for n in ("franke", "franke 1%", "step")]
    for k, meth in enumerate(names):
        ax.bar(np.arange(len(cases)) + 0.13 * k, [table[(c, n, meth)] for c, n in cases], 0.13, label=meth)
    ax.set_yscale("log")
    ax.set_xticks(np.arange(len(cases)) + 0.33, [f"{n}\n{c}²" for c, n in cases])
    ax.set_ylabel("max error")
    ax.legend(fontsize=7)
    plot.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(plot, dpi=120)
    print(f"\nplot written to {plot}")


if __name__ == "__main__":
    main(sys.argv[1:])
