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

Run: ``python benchmarks/bench_scattered.py`` (``--sizes 20000`` for a quick run; ``--plot PNG`` also draws the
DEM case as error maps).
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


def picture(path: str, n: int = 20_000, noise: float = 0.01) -> None:
    """The DEM case as maps: the points, and the error of trispline, Clough–Tocher and GMT ``surface``
    on a 200² grid (same colour scale), reduced to a palette."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    name, box, truth, span = next(surfaces())
    x, y = points(box, n, n)
    z = truth(x, y) + noise * span * np.random.default_rng(7).standard_normal(n)
    gx, gy = np.linspace(box[0], box[1], 200), np.linspace(box[2], box[3], 200)
    GX, GY = np.meshgrid(gx, gy, indexing="ij")
    exact = truth(GX.ravel(), GY.ravel()).reshape(GX.shape)
    maps = {}
    for label, method in (
        ("trispline smooth_scattered", trispline),
        ("scipy Clough–Tocher", clough_tocher),
        ("GMT surface -T0.25", gmt if have_gmt() else None),
    ):
        if method is None:
            continue
        ev, _ = method(x, y, z, box, noise * span)
        err = np.asarray(ev(GX.ravel(), GY.ravel()), dtype=float).reshape(GX.shape) - exact
        maps[label] = err
    lim = float(np.nanpercentile(np.abs(np.concatenate([e.ravel() for e in maps.values()])), 99))
    extent = (box[0] / 1e3, box[1] / 1e3, box[2] / 1e3, box[3] / 1e3)
    fig, axes = plt.subplots(1, 1 + len(maps), figsize=(3.3 * (1 + len(maps)), 3.6), dpi=90)
    axes[0].imshow(exact.T, origin="lower", extent=extent, cmap="terrain", aspect="equal")
    axes[0].plot(x[:4000] / 1e3, y[:4000] / 1e3, ",", color="k", alpha=0.5)
    axes[0].set_title(f"DEM, {n:,} points ({noise:.0%} noise;\n4,000 drawn)", fontsize=8)
    for ax, (label, err) in zip(axes[1:], maps.items()):
        im = ax.imshow(err.T, origin="lower", extent=extent, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="equal")
        ax.set_title(f"{label}\nerror, RMS {np.sqrt(np.nanmean(err**2)):.1f} m", fontsize=8)
    for ax in axes:
        ax.set_xticks([])
        ax.set_yticks([])
    fig.colorbar(im, ax=list(axes[1:]), shrink=0.8, label="m")
    fig.savefig(path, bbox_inches="tight")
    plt.close(fig)
    with Image.open(path) as image:
        rgb = image.convert("RGB")
    rgb.quantize(colors=48, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    print(f"{path}: the DEM's points and the errors ({os.path.getsize(path) / 1024:.0f} KiB)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sizes", type=int, nargs="+", help="point counts (default 20000 1000000; none with --plot)")
    parser.add_argument("--plot", metavar="PNG", help="draw the DEM case as error maps (20 000 noisy points)")
    args = parser.parse_args(argv)
    if args.plot:
        picture(args.plot)
    sizes = args.sizes if args.sizes is not None else ([] if args.plot else [20_000, 1_000_000])
    if sizes:
        run(sizes)
    return 0


if __name__ == "__main__":
    sys.exit(main())
