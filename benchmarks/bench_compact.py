"""The spline's grid chosen for the job (issue 21), against FITPACK, csaps and GMT ``surface``, in one run.

1. ``--compact``: the coarsest evenly spaced spline grid within an RMS of 0.5 %, 1 %, 2 % of the data's
   range (:func:`trispline_core.approximate`) on the real DEM (matplotlib's ``jacksboro_fault_dem``,
   344 × 403 nodes, metres) and on Franke's function (201 × 201): cells, degrees of freedom (node
   elements), exact faces, fit time; against FITPACK ``RectBivariateSpline(s = N·rms²)`` (its
   coefficients, time, RMS reached).  With ``--step``: STEP bytes of the trispline solid (exact when
   it has at most 20 000 faces, and B-spline within a tenth of the tolerance) and of FITPACK's
   surface as one OCC B-spline face.
2. ``--holdout``: the DEM fitted on every second node, RMS at the other nodes: trispline on the data
   grid (GCV), on spline grids 2× and 3× finer with the curvature energy (GCV), scipy's bicubic,
   csaps (``pip install trispline[bench]``), GMT ``surface`` (when the ``gmt`` command is there).
3. ``--voids``: the DEM with a 40 × 40 block of NaN (632 m of relief inside) and with 5 % random void
   nodes: RMS in the voids for trispline (curvature in the voids chosen by held-out blocks, and
   without the term; on the data grid and on a spline grid twice as fine), Clough–Tocher, GMT
   ``surface`` (tension 0 and 0.35); then the time of the same fits against the grid without voids,
   for GCV's λ and λ = 1e-6, 1e-3.

``--picture PATH`` draws the chosen grid at 1 % over the DEM.  Prints markdown tables; ratios are
to the peer named in each table.  Run: ``python benchmarks/bench_compact.py`` (all, about 10 min
on 2 cores) or with the section flags.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
import warnings

import numpy as np
from scipy.interpolate import CloughTocher2DInterpolator, RectBivariateSpline

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from datasets import dem, franke, gmt_surface, have_gmt, rms  # noqa: E402

from trispline_core import TriSpline, approximate, smooth  # noqa: E402


def timed(f, *args, **kwargs):
    t = time.perf_counter()
    out = f(*args, **kwargs)
    return out, time.perf_counter() - t


def fitpack(x, y, z, target):
    """RectBivariateSpline with s = N target²: (spline, coefficients, seconds, RMS reached)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r, sec = timed(RectBivariateSpline, x, y, z, s=z.size * target**2)
    tx, ty, c = r.tck
    return r, len(c), sec, rms(r(x, y) - z), (len(tx), len(ty))


# --------------------------------------------------------------------------- STEP sizes


def _step_bytes(shape) -> int:
    from trispline_cad import export

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "part.step")
        export(shape, path)
        return os.path.getsize(path)


def _brep(spline, base, mode, tolerance, faces="triangle"):
    from trispline_cad.brep import make_brep

    if mode == "bspline":
        return make_brep(spline, base, mode, tolerance)
    return make_brep(spline, base, mode, faces=faces)


def _exact_row(spline, base, faces) -> str:
    """STEP size, CPU seconds to build and write it, and CPU seconds of a hole through the middle
    (a cylinder of a fifth of the x extent, OCC's boolean)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    t = time.process_time()
    solid = _brep(spline, base, "exact", None, faces=faces)
    size = _step_bytes(solid)
    write = time.process_time() - t
    x0, x1, y0, y1 = spline.bounds
    axis = gp_Ax2(gp_Pnt((x0 + x1) / 2, (y0 + y1) / 2, base - 1.0), gp_Dir(0, 0, 1))
    tool = BRepPrimAPI_MakeCylinder(axis, 0.1 * (x1 - x0), float(spline.z.max() - base) + 2.0).Shape()
    t = time.process_time()
    BRepAlgoAPI_Cut(solid, tool).Shape()
    return f"{size / 1e6:.1f} MB, {write:.1f} s, hole {time.process_time() - t:.1f} s"


def fitpack_face(r):
    """FITPACK's bicubic as one OCC B-spline face (x, y linear in the parameters: poles at the Greville abscissae)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt
    from OCP.TColgp import TColgp_Array2OfPnt
    from OCP.TColStd import TColStd_Array1OfInteger, TColStd_Array1OfReal

    tx, ty, c = r.tck
    nu, nv = len(tx) - 4, len(ty) - 4
    gx = np.array([(tx[i + 1] + tx[i + 2] + tx[i + 3]) / 3 for i in range(nu)])
    gy = np.array([(ty[j + 1] + ty[j + 2] + ty[j + 3]) / 3 for j in range(nv)])
    poles = TColgp_Array2OfPnt(1, nu, 1, nv)
    cc = c.reshape(nu, nv)
    for i in range(nu):
        for j in range(nv):
            poles.SetValue(i + 1, j + 1, gp_Pnt(gx[i], gy[j], cc[i, j]))

    def knots(t):
        values, counts = np.unique(t, return_counts=True)
        k = TColStd_Array1OfReal(1, len(values))
        mlt = TColStd_Array1OfInteger(1, len(values))
        for a, (v, n) in enumerate(zip(values, counts)):
            k.SetValue(a + 1, float(v))
            mlt.SetValue(a + 1, int(n))
        return k, mlt

    ku, mu = knots(tx)
    kv, mv = knots(ty)
    surface = Geom_BSplineSurface(poles, ku, kv, mu, mv, 3, 3)
    return BRepBuilderAPI_MakeFace(surface, 1e-6).Face()


# --------------------------------------------------------------------------- 1. compact


def compact(step: bool, datasets) -> dict:
    rows = {}
    print("\n## 1. The coarsest spline grid within an RMS at the data, against FITPACK\n")
    print(
        "| data | RMS target | trispline grid | DOF | exact faces | fit (s) | RMS | FITPACK coefficients | "
        "FITPACK (s) | RMS | DOF ratio | time ratio |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    f = np.linspace(0, 1, 41)
    approximate(f, f, np.add.outer(f, f**3), rms=1e-3)  # numba's kernels compiled (or loaded) before timing
    for name, (x, y, z) in datasets.items():
        span = float(np.ptp(z))
        for frac in (0.005, 0.01, 0.02):
            target = frac * span
            (s, report), sec = timed(approximate, x, y, z, rms=target)
            m, n = s.cells
            dof = (m + 2) * (n + 2)
            r, coef, fsec, frms, nk = fitpack(x, y, z, target)
            rows[(name, frac)] = dict(spline=s, report=report, sec=sec, dof=dof, fitpack=r, coef=coef, fsec=fsec)
            print(
                f"| {name} | {100 * frac:g} % = {target:.3g} | {m}×{n} | {dof:,} | {2 * m * n:,} | {sec:.2f} | "
                f"{report.rms:.3g} | {coef:,} ({nk[0]}×{nk[1]} knots) | {fsec:.2f} | {frms:.3g} | "
                f"{dof / coef:.2f} | {sec / fsec:.2f} |",
                flush=True,
            )
    if step:
        print("\n### STEP files (solid down to 5 % below the lowest node; B-spline within a tenth of the tolerance)\n")
        print(
            "Exact faces one per triangle (`faces='triangle'`, the default) and one per cell (`faces='cell'`):"
            " file size, seconds of CPU to build the solid and write it, and of a hole through its middle"
            " (a cylinder of a fifth of the x extent, `BRepAlgoAPI_Cut`).\n"
        )
        print(
            "| data | RMS target | exact faces | exact STEP | exact faces per cell | exact STEP (cell) | "
            "B-spline STEP | B-spline faces | FITPACK face STEP |"
        )
        print("|---|---|---:|---:|---:|---:|---:|---:|---:|")
        for (name, frac), row in rows.items():
            if frac == 0.005:
                continue
            s = row["spline"]
            x, y, z = datasets[name]
            base = float(z.min() - 0.05 * np.ptp(z))
            m, n = s.cells
            exact = cells = "–"
            if 2 * m * n <= 30_000:
                exact = _exact_row(s, base, "triangle")
            if m * n <= 30_000:
                cells = _exact_row(s, base, "cell")
            solid = _brep(s, base, "bspline", 0.1 * frac * float(np.ptp(z)))
            from trispline_cad.cli import _face_count

            bs = f"{_step_bytes(solid) / 1e6:.2f} MB"
            fp = f"{_step_bytes(fitpack_face(row['fitpack'])) / 1e6:.2f} MB"
            print(
                f"| {name} | {100 * frac:g} % | {2 * m * n:,} | {exact} | {m * n:,} | {cells} | {bs} | "
                f"{_face_count(solid)} | {fp} |",
                flush=True,
            )
    return rows


# --------------------------------------------------------------------------- 2. hold-out


def holdout() -> dict:
    x, y, z = dem()
    x, y, z = x[:343], y[:403], z[:343, :403]  # odd sizes: the subsample spans the grid
    xs, ys, zs = x[::2], y[::2], z[::2, ::2]
    held = np.ones(z.shape, bool)
    held[::2, ::2] = False
    print(
        f"\n## 2. Hold-out on the DEM: fit on z[::2, ::2] ({zs.shape[0]}×{zs.shape[1]}), RMS at the other "
        f"{held.sum()} nodes\n"
    )
    fits = {}
    fits["trispline, data grid (GCV)"] = timed(lambda: smooth(xs, ys, zs)[0].grid)
    for r, c in ((2, 30), (3, 6)):
        fits[f"trispline, knots={r}, curvature={c} (GCV)"] = timed(
            lambda r=r, c=c: smooth(xs, ys, zs, knots=r, curvature=c)[0].grid
        )
    fits["scipy RectBivariateSpline s=0 (bicubic)"] = timed(lambda: RectBivariateSpline(xs, ys, zs))
    try:
        from csaps import NdGridCubicSmoothingSpline

        fits["csaps NdGridCubicSmoothingSpline (auto)"] = timed(
            lambda: (lambda sp: lambda a, b: sp([a, b]))(NdGridCubicSmoothingSpline([xs, ys], zs))
        )
    except ImportError:
        print("(csaps not installed: pip install trispline[bench])")
    if have_gmt():
        XS, YS = np.meshgrid(xs, ys, indexing="ij")
        for t in (0.0, 0.25, 0.35):

            def run(t=t):
                grid = gmt_surface(XS.ravel(), YS.ravel(), zs.ravel(), x, y, tension=t)
                return lambda a, b: grid

            fits[f"GMT surface -T{t:g}"] = timed(run)
    else:
        print("(GMT not installed: apt install gmt)")
    ref = None
    out = {}
    print("| method | hold-out RMS (m) | ratio to bicubic | seconds |")
    print("|---|---:|---:|---:|")
    for name, (ev, sec) in fits.items():
        err = rms((ev(x, y) - z)[held])
        out[name] = (err, sec)
    ref = out["scipy RectBivariateSpline s=0 (bicubic)"][0]
    for name, (err, sec) in out.items():
        print(f"| {name} | {err:.4f} | {err / ref:.4f} | {sec:.1f} |")
    return out


# --------------------------------------------------------------------------- 3. voids


def voids() -> dict:
    from trispline_core.fitting.data_term import DataTerm, SplineGrid
    from trispline_core.fitting.least_squares import solve_least_squares

    x, y, z = dem()
    X, Y = np.meshgrid(x, y, indexing="ij")
    out = {}
    rng = np.random.default_rng(0)
    random = rng.uniform(size=z.shape) < 0.05
    block = np.zeros(z.shape, bool)
    block[150:190, 180:220] = True
    print(
        f"\n## 3. Voids in the DEM: RMS (m) of the fill at the void nodes\n\n40 × 40 block: {np.ptp(z[block]):.0f} m "
        f"of relief inside; random: {random.sum()} single nodes (5 %)\n"
    )
    print("| method | 40×40 block | ratio | seconds | 5 % random | ratio | seconds |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    results = {}
    for label, hole in (("block", block), ("random", random)):
        zv = np.where(hole, np.nan, z)
        (s, report), sec = timed(smooth, x, y, zv)
        results.setdefault("trispline smooth (GCV; curvature in the voids by held-out blocks)", {})[label] = (
            rms((s.grid(x, y) - z)[hole]),
            sec,
        )
        (s2, _), sec = timed(smooth, x, y, zv, knots=2)
        results.setdefault("trispline smooth, knots=2 (a spline grid twice as fine; GCV)", {})[label] = (
            rms((s2.grid(x, y) - z)[hole]),
            sec,
        )
        grid = SplineGrid.from_axes(x, y)
        w = (~hole).ravel().astype(float)
        t0 = time.perf_counter()
        term = DataTerm(grid).add(X.ravel(), Y.ravel(), np.where(hole, 0, z).ravel(), w * (z.size / w.sum()))
        fit = solve_least_squares(term, report.smoothing, void_curvature=0.0)
        t = TriSpline(fit.x, fit.y, fit.z, fit.sx, fit.sy, fit.sxy)
        results.setdefault("trispline, the same λ, no curvature term (the energy alone)", {})[label] = (
            rms((t.grid(x, y) - z)[hole]),
            time.perf_counter() - t0,
        )
        pts = np.c_[X[~hole], Y[~hole]]
        (ct, sec) = timed(CloughTocher2DInterpolator, pts, z[~hole])
        results.setdefault("scipy CloughTocher2DInterpolator", {})[label] = (rms(ct(X[hole], Y[hole]) - z[hole]), sec)
        if have_gmt():
            for tension in (0.0, 0.35):
                g, sec = timed(gmt_surface, X[~hole], Y[~hole], z[~hole], x, y, tension)
                results.setdefault(f"GMT surface -T{tension:g}", {})[label] = (rms(g[hole] - z[hole]), sec)
    best = {
        label: min(v[label][0] for k, v in results.items() if not k.startswith("trispline"))
        for label in ("block", "random")
    }
    for name, r in results.items():
        b, rnd = r["block"], r["random"]
        print(
            f"| {name} | {b[0]:.1f} | {b[0] / best['block']:.2f} | {b[1]:.1f} | {rnd[0]:.2f} | "
            f"{rnd[0] / best['random']:.2f} | {rnd[1]:.1f} |"
        )
    print("\n(ratios to the best peer)")
    out.update(results)
    return out


def void_pace(lams=("auto", 1e-6, 1e-3)) -> None:
    """The time of ``smooth`` on the DEM with the voids of :func:`voids` against the same grid without
    voids, for GCV's λ and given ones (issue 23: within 2×, no ConvergenceError for λ >= 1e-6)."""
    from trispline_core import ConvergenceError

    x, y, z = dem()
    random = np.random.default_rng(0).uniform(size=z.shape) < 0.05
    block = np.zeros(z.shape, bool)
    block[150:190, 180:220] = True
    smooth(x[:40], y[:40], z[:40, :40])  # compile / load the kernels
    print("\n## Voids at pace: smooth on the DEM, seconds (CG iterations), ratio to the grid without voids\n")
    print("| smoothing | no voids | 40×40 block | ratio | 5 % random | ratio |")
    print("|---|---:|---:|---:|---:|---:|")
    for lam in lams:
        cells = []
        base = None
        for hole in (np.zeros(z.shape, bool), block, random):
            t0 = time.perf_counter()
            try:
                _, report = smooth(x, y, np.where(hole, np.nan, z), smoothing=lam)
                sec = time.perf_counter() - t0
                base = sec if base is None else base
                cells.append(f"{sec:.2f} ({report.iterations})")
                if hole.any():
                    cells.append(f"{sec / base:.1f}")
            except ConvergenceError:
                cells += [f"ConvergenceError after {time.perf_counter() - t0:.0f} s", "–"]
        print(f"| {lam} | " + " | ".join(cells) + " |")


def uneven(rounds: int = 4) -> None:
    """Would uneven grid lines (FITPACK-style) help on the DEM?  The roughness profile of each axis
    (mean squared third differences over tenths of it), then the 1 % grid's lines moved to
    equidistribute its residual (density ∝ (residual / h⁷)^(1/7) per interval, the L² optimum of a
    third-order space), refitted ``rounds`` times on the same number of cells."""
    from trispline_core.fitting.functions import _least_squares, _points_of_grid

    x, y, z = dem()
    print("\n## Uneven grid lines on the DEM\n")
    for axis, name in ((0, "x"), (1, "y")):
        d3 = np.mean(np.diff(z, 3, axis=axis) ** 2, axis=1 - axis)
        tenth = len(d3) // 10
        blocks = d3[: 10 * tenth].reshape(10, tenth).mean(axis=1)
        print(f"roughness along {name} by tenths (relative to the mean): {np.round(blocks / blocks.mean(), 2)}")
    xp, yp, zp, wp = _points_of_grid(x, y, z, None)
    s, report = approximate(x, y, z, rms=0.01 * float(np.ptp(z)))
    X, Y = s.x, s.y

    def moved(t, data, r2):
        cells = len(t) - 1
        idx = np.clip(np.searchsorted(t, data, side="right") - 1, 0, cells - 1)
        h = np.diff(t)
        rho = (np.bincount(idx, weights=r2, minlength=cells) / h**7 + 1e-300) ** (1 / 7)
        F = np.r_[0.0, np.cumsum(rho * h)]
        return np.interp(np.linspace(0, 1, cells + 1), F / F[-1], t)

    print(f"\nevenly spaced {s.cells[0]}×{s.cells[1]} cells: RMS {report.rms:.3f}")
    for k in range(rounds):
        r2 = np.where(np.isfinite(report.residuals), report.residuals, 0.0) ** 2
        X, Y = moved(X, x, r2.sum(axis=1)), moved(Y, y, r2.sum(axis=0))
        _, report = _least_squares(X, Y, xp, yp, zp, wp, 1e-6, "auto", None, why="", values_shape=z.shape)
        hx, hy = np.diff(X), np.diff(Y)
        print(
            f"round {k + 1}: RMS {report.rms:.3f} (steps vary by {hx.max() / hx.min():.2f}× in x, "
            f"{hy.max() / hy.min():.2f}× in y)"
        )


def picture(path: str, x, y, z) -> None:
    """Two panels: the spline grid chosen within RMS 2 % of the range over the DEM, and the
    residual of the fit within 1 % (where the grid spends its cells), reduced to a palette."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from PIL import Image

    span = float(np.ptp(z))
    coarse, _ = approximate(x, y, z, rms=0.02 * span)
    fine, report = approximate(x, y, z, rms=0.01 * span)
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 4.4), dpi=90)
    extent = (x[0] / 1e3, x[-1] / 1e3, y[0] / 1e3, y[-1] / 1e3)
    ax = axes[0]
    ax.imshow(z.T, origin="lower", extent=extent, cmap="terrain", aspect="equal")
    for xi in coarse.x:
        ax.axvline(xi / 1e3, color="k", lw=0.3, alpha=0.55)
    for yj in coarse.y:
        ax.axhline(yj / 1e3, color="k", lw=0.3, alpha=0.55)
    m, n = coarse.cells
    ax.set_title(f"RMS 2 % of the range: {m}×{n} cells, {m * n:,} exact faces per cell", fontsize=9)
    ax = axes[1]
    res = fine.grid(x, y) - z
    lim = float(np.percentile(np.abs(res), 99))
    im = ax.imshow(res.T, origin="lower", extent=extent, cmap="RdBu_r", vmin=-lim, vmax=lim, aspect="equal")
    m, n = fine.cells
    ax.set_title(f"RMS 1 %: {m}×{n} cells; spline − data (RMS {report.rms:.1f} m)", fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8, label="m")
    for ax in axes:
        ax.set_xlabel("x (km)")
    axes[0].set_ylabel(f"y (km); data {z.shape[0]}×{z.shape[1]} nodes")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    with Image.open(path) as image:
        rgb = image.convert("RGB")
    rgb.quantize(colors=48, method=Image.Quantize.MEDIANCUT).save(path, optimize=True)
    print(f"\n{path}: the chosen grids over the DEM ({os.path.getsize(path) / 1024:.0f} KiB)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--compact", action="store_true")
    parser.add_argument("--step", action="store_true", help="with --compact: STEP file sizes")
    parser.add_argument("--holdout", action="store_true")
    parser.add_argument("--voids", action="store_true")
    parser.add_argument("--picture", metavar="PNG")
    parser.add_argument("--uneven", action="store_true", help="uneven grid lines on the DEM (FITPACK-style)")
    args = parser.parse_args(argv)
    every = not (args.compact or args.holdout or args.voids or args.uneven)
    print(f"# bench_compact ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores)")
    x, y, z = dem()
    f = np.linspace(0, 1, 201)
    datasets = {"DEM 344×403": (x, y, z), "Franke 201²": (f, f, franke(f[:, None], f[None, :]))}
    if every or args.compact:
        compact(args.step or every, datasets)
    if args.picture:
        picture(args.picture, x, y, z)
    if every or args.holdout:
        holdout()
    if every or args.voids:
        voids()
        void_pace()
    if every or args.uneven:
        uneven()
    return 0


if __name__ == "__main__":
    sys.exit(main())
