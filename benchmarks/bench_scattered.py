"""Scattered points to a surface (issue 22): trispline against scipy and GMT ``surface``, side by side.

Points at random positions of (a) the real DEM (matplotlib's ``jacksboro_fault_dem``, 344 × 403 nodes,
read between its nodes by scipy's bicubic: a continuous, real terrain) and (b) Franke's function on the
unit square; 20 000 and 1 000 000 points (``--sizes``), with and without noise of 1 % of the range.
Each method is fitted to the points and scored by the RMS error at 20 000 other random points against
the noise-free surface (hold-out), and by its time (fit plus evaluation at the hold-out points).

Methods: trispline ``smooth_scattered`` (default spline grid, λ by GCV); scipy
``CloughTocher2DInterpolator`` and ``griddata(method="cubic")`` (they interpolate the noise);
``LSQBivariateSpline`` on a knot grid of about one knot per 25 points and ``SmoothBivariateSpline``
with ``s = N σ²`` (true σ) where FITPACK copes (up to 20 000 points); GMT ``surface`` (tension 0.25,
on a grid of about one point per cell, read by bilinear interpolation) when the ``gmt`` command is
present.  Ratios are to the best peer (RMS) and to the fastest peer (time).

Run: ``python benchmarks/bench_scattered.py`` (``--sizes 20000`` for a quick run).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import warnings

import numpy as np
from scipy.interpolate import (
    CloughTocher2DInterpolator,
    LSQBivariateSpline,
    RectBivariateSpline,
    RegularGridInterpolator,
    SmoothBivariateSpline,
    griddata,
)

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datasets import dem, franke, gmt_surface, have_gmt, rms  # noqa: E402

from trispline_core import smooth_scattered  # noqa: E402

HOLDOUT = 20_000


def surfaces():
    x, y, z = dem()
    truth = RectBivariateSpline(x, y, z)
    yield "DEM", (x[0], x[-1], y[0], y[-1]), lambda a, b: truth.ev(a, b), float(np.ptp(z))
    yield "Franke", (0.0, 1.0, 0.0, 1.0), franke, 1.0


def points(box, n, seed):
    rng = np.random.default_rng(seed)
    return rng.uniform(box[0], box[1], n), rng.uniform(box[2], box[3], n)


def trispline(x, y, z, box, sigma):
    s, report = smooth_scattered(x, y, z)
    # hold-out points may lie a hair outside the fitting points' box, which is the spline grid
    return (lambda a, b: s(a, b, extrapolate=True)), f"{s.cells[0]}×{s.cells[1]} cells, λ={report.smoothing:.3g}"


def clough_tocher(x, y, z, box, sigma):
    f = CloughTocher2DInterpolator(np.c_[x, y], z)
    return (lambda a, b: f(a, b)), ""


def cubic_griddata(x, y, z, box, sigma):
    return (lambda a, b: griddata(np.c_[x, y], z, (a, b), method="cubic")), ""


def lsq_fitpack(x, y, z, box, sigma):
    k = max(4, int(np.sqrt(len(x) / 25)))
    tx = np.linspace(box[0], box[1], k + 2)[1:-1]
    ty = np.linspace(box[2], box[3], k + 2)[1:-1]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f = LSQBivariateSpline(x, y, z, tx, ty, bbox=list(box))
    return (lambda a, b: f.ev(a, b)), f"{k}×{k} interior knots"


def smooth_fitpack(x, y, z, box, sigma):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        f = SmoothBivariateSpline(x, y, z, bbox=list(box), s=len(x) * max(sigma, 1e-12) ** 2)
    return (lambda a, b: f.ev(a, b)), "s = N σ²"


def gmt(x, y, z, box, sigma):
    cells = max(10, int(np.sqrt(len(x))))
    gx, gy = np.linspace(box[0], box[1], cells + 1), np.linspace(box[2], box[3], cells + 1)
    grid = gmt_surface(x, y, z, gx, gy, tension=0.25)
    f = RegularGridInterpolator((gx, gy), grid, bounds_error=False, fill_value=None)
    return (lambda a, b: f(np.c_[a, b])), f"{cells}² grid, -T0.25"


METHODS = {
    "trispline smooth_scattered (GCV)": trispline,
    "scipy CloughTocher2DInterpolator": clough_tocher,
    "scipy griddata cubic": cubic_griddata,
    "scipy LSQBivariateSpline": lsq_fitpack,
    "scipy SmoothBivariateSpline": smooth_fitpack,
    "GMT surface": gmt,
}
LIMITS = {"scipy LSQBivariateSpline": 200_000, "scipy SmoothBivariateSpline": 20_000}


def run(sizes) -> None:
    print(f"# bench_scattered ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores)\n")
    print("| surface | points | noise | method | hold-out RMS | × best peer | seconds | × fastest peer | note |")
    print("|---|---:|---|---|---:|---:|---:|---:|---|")
    for name, box, truth, span in surfaces():
        hx, hy = points(box, HOLDOUT, 99)
        ht = truth(hx, hy)
        for n in sizes:
            x, y = points(box, n, n)
            clean = truth(x, y)
            for noise in (0.0, 0.01):
                sigma = noise * span
                z = clean + sigma * np.random.default_rng(7).standard_normal(n)
                rows = {}
                for method, fit in METHODS.items():
                    if method == "GMT surface" and not have_gmt():
                        continue
                    if n > LIMITS.get(method, np.inf):
                        continue
                    t = time.perf_counter()
                    try:
                        ev, note = fit(x, y, z, box, sigma)
                        err = rms(ev(hx, hy) - ht)
                    except Exception as exc:  # a peer that fails is reported, not fatal
                        rows[method] = (np.nan, time.perf_counter() - t, f"failed: {type(exc).__name__}")
                        continue
                    rows[method] = (err, time.perf_counter() - t, note)
                peers = {k: v for k, v in rows.items() if not k.startswith("trispline") and np.isfinite(v[0])}
                best = min(v[0] for v in peers.values()) if peers else np.nan
                fastest = min(v[1] for v in peers.values()) if peers else np.nan
                for method, (err, sec, note) in rows.items():
                    print(
                        f"| {name} | {n:,} | {100 * noise:g} % | {method} | {err:.4g} | {err / best:.2f} | "
                        f"{sec:.1f} | {sec / fastest:.2f} | {note} |",
                        flush=True,
                    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[20_000, 1_000_000])
    args = parser.parse_args(argv)
    run(args.sizes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
