"""B-spline mode solids with OCC's default precision: one B-spline face (the old mode) against faces of <= 15 spans.

Run: ``python benchmarks/bench_bspline.py [--steps 8 6 4] [--tolerance 1] [--sweep 6] [--smooth 20 50 100]``

1. A rough terrain: matplotlib's sample DEM ``jacksboro_fault_dem`` (344 × 403
   nodes, 3 arc-seconds), every ``step``-th node, fitted with ``method="global",
   smoothing="auto"``, solid down to 50 m below the lowest node, B-spline within
   ``--tolerance`` metres.  For the single face (``_spans_per_face=None``) and the
   cut faces (the default): build time, faces, certified deviation, the relative
   error of CadQuery's ``Solid.Volume()`` (``BRepGProp.VolumeProperties_s`` with
   OCC's default precision) against ``s.integral() − base·area``, its time, the
   distance of ``Center()`` from the solid's centroid (trapezoid rule on 16
   samples per cell), whether ``faces("<Z")`` picks the base, and the STEP file;
   then the ratios new / old.
2. ``--sweep STEP``: the same terrain, the volume error and ``Volume()`` time
   against the largest number of knot spans per face (the choice of
   ``SPANS_PER_FACE``); the error is also given against the B-spline's own exact
   volume (``Σ c_ij ∫N_i ∫M_j``), which separates OCC's integration error from
   the approximation's.
3. ``--smooth N ...``: the smooth grids of ``bench_occ.py`` (N × N cells, 1e-3):
   the build time old and new.

Times are wall-clock and CPU seconds of one run; this shared machine varies by
±25 % or more between runs, so compare the ratios of one run.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_measured import dem  # noqa: E402
from bench_occ import make_data  # noqa: E402

from trispline_core import TriSpline, smooth  # noqa: E402


def timed(fn, *args, **kwargs):
    """``(result, wall seconds, cpu seconds)``."""
    start, cpu = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - start, time.process_time() - cpu


def terrain(step: int) -> tuple[TriSpline, float]:
    x, y, z = dem()
    spline, _ = smooth(x[::step], y[::step], z[::step, ::step])
    return spline, float(z.min()) - 50.0


def exact_volume(spline: TriSpline, base: float) -> float:
    x0, x1, y0, y1 = spline.bounds
    return spline.integral() - base * (x1 - x0) * (y1 - y0)


def centroid(spline: TriSpline, base: float, per_cell: int = 16) -> np.ndarray:
    t = np.linspace(0.0, 1.0, per_cell + 1)
    xs = np.unique((spline.x[:-1, None] + np.diff(spline.x)[:, None] * t).ravel())
    ys = np.unique((spline.y[:-1, None] + np.diff(spline.y)[:, None] * t).ravel())
    wx = (np.concatenate([[0], np.diff(xs)]) + np.concatenate([np.diff(xs), [0]])) / 2
    wy = (np.concatenate([[0], np.diff(ys)]) + np.concatenate([np.diff(ys), [0]])) / 2
    h = spline.grid(xs, ys) - base
    w = wx[:, None] * wy[None, :] * h
    return np.array([(w * xs[:, None]).sum(), (w * ys[None, :]).sum(), (w * (h / 2 + base)).sum()]) / w.sum()


def measure(spline, base, tolerance, spans, folder: Path, name: str) -> dict:
    import cadquery as cq
    from trispline_cad.brep import make_bspline_solid
    from trispline_cad.files import export

    solid, wall, cpu = timed(make_bspline_solid, spline, base, tolerance, _spans_per_face=spans)
    deviation = solid.deviation
    part = cq.Solid(solid)
    volume, vwall, _ = timed(part.Volume)
    c = part.Center()
    bottom = cq.Workplane().add(part).faces("<Z").val()
    path, swall, _ = timed(export, solid, folder / f"{name}.step")
    out = dict(
        build=wall,
        cpu=cpu,
        faces=len(part.Faces()),
        deviation=deviation,
        error=volume / exact_volume(spline, base) - 1,
        vtime=vwall,
        centre=float(np.linalg.norm(np.array([c.x, c.y, c.z]) - centroid(spline, base))),
        base_ok=bottom.geomType() == "PLANE" and abs(bottom.Center().z - base) < 1e-6,
        step_mb=path.stat().st_size / 1e6,
        step_s=swall,
    )
    path.unlink()
    return out


def terrain_table(steps, tolerance: float, folder: Path) -> None:
    from trispline_cad.brep.bspline import SPANS_PER_FACE

    print(f"1. jacksboro_fault_dem, B-spline within {tolerance} m, base 50 m below the lowest node")
    head = (
        f"{'nodes':>9} | {'faces':<11} | {'build s (cpu)':>14} | {'deviation':>9} | {'Volume() error':>14} | "
        f"{'Volume() s':>10} | {'Center() off':>12} | {'<Z base':>7} | {'STEP':>17}"
    )
    print(head)
    print("-" * len(head))
    for step in steps:
        spline, base = terrain(step)
        label = "×".join(str(v.size) for v in (spline.x, spline.y))
        rows = {}
        for what, spans in (("one face", None), ("cut", SPANS_PER_FACE)):
            r = rows[what] = measure(spline, base, tolerance, spans, folder, f"{label}_{what.replace(' ', '_')}")
            print(
                f"{label:>9} | {what:<4} {r['faces']:>6} | {r['build']:>6.2f} ({r['cpu']:>5.2f}) | "
                f"{r['deviation']:>9.3g} | {r['error']:>14.2e} | {r['vtime']:>10.2f} | {r['centre']:>10.2f} m | "
                f"{'yes' if r['base_ok'] else 'NO':>7} | {r['step_mb']:>6.1f} MB {r['step_s']:>5.2f} s"
            )
        old, new = rows["one face"], rows["cut"]
        print(
            f"{'':>9} | ratio cut / one face: build {new['build'] / old['build']:.2f} (cpu "
            f"{new['cpu'] / old['cpu']:.2f}), |Volume() error| {abs(new['error']) / abs(old['error']):.1e}, "
            f"Volume() time {new['vtime'] / old['vtime']:.0f}, STEP size {new['step_mb'] / old['step_mb']:.2f}"
        )


def sweep(step: int, tolerance: float, spans_list) -> None:
    import cadquery as cq
    from trispline_cad.brep import bspline, make_bspline_solid

    spline, base = terrain(step)
    tx, ty, coef, _ = bspline._approximate(spline, tolerance)
    wx, wy = (tx[4:] - tx[:-4]) / 4, (ty[4:] - ty[:-4]) / 4
    x0, x1, y0, y1 = spline.bounds
    own = float(wx @ coef @ wy) - base * (x1 - x0) * (y1 - y0)
    exact = exact_volume(spline, base)
    print(
        f"\n2. spans per face, DEM every {step}th node ({spline.x.size}×{spline.y.size} nodes), "
        f"within {tolerance} m: "
        f"{np.unique(tx).size - 1}×{np.unique(ty).size - 1} knot spans; the B-spline's own volume differs from "
        f"the spline's by {own / exact - 1:.1e}"
    )
    head = f"{'spans/face':>10} | {'faces':>6} | {'error vs S':>10} | {'vs own':>9} | {'Volume() s':>10}"
    print(head)
    print("-" * len(head))
    for spans in spans_list:
        solid = make_bspline_solid(spline, base, tolerance, _spans_per_face=spans)
        part = cq.Solid(solid)
        volume, wall, _ = timed(part.Volume)
        print(
            f"{spans if spans else 'all':>10} | {len(part.Faces()):>6} | {volume / exact - 1:>10.2e} | "
            f"{volume / own - 1:>9.2e} | {wall:>10.2f}"
        )


def smooth_table(sizes) -> None:
    import cadquery as cq
    from trispline_cad.brep import make_bspline_solid
    from trispline_cad.brep.bspline import SPANS_PER_FACE

    print("\n3. smooth grids of bench_occ.py, within 1e-3 (build: best of 3)")
    head = (
        f"{'cells':>9} | {'faces old/new':>13} | {'build old s':>11} | {'build new s':>11} | {'ratio':>5} | "
        f"{'Volume() error old / new':>24} | {'Volume() s old / new':>20}"
    )
    print(head)
    print("-" * len(head))
    make_bspline_solid(make_data(3), 0.0, 1e-2)  # warm up
    for size in sizes:
        spline = make_data(size)
        base = float(spline.z.min()) - 5.0
        exact = exact_volume(spline, base)
        best = {}
        for key, spans in (("old", None), ("new", SPANS_PER_FACE)):
            times = []
            for _ in range(3):
                solid, wall, _ = timed(make_bspline_solid, spline, base, 1e-3, _spans_per_face=spans)
                times.append(wall)
            part = cq.Solid(solid)
            volume, vtime, _ = timed(part.Volume)
            best[key] = (min(times), len(part.Faces()), volume / exact - 1, vtime)
        old, new = best["old"], best["new"]
        print(
            f"{f'{size}×{size}':>9} | {f'{old[1]}/{new[1]}':>13} | {old[0]:>11.3f} | {new[0]:>11.3f} | "
            f"{new[0] / old[0]:>5.2f} | {old[2]:>11.1e} / {new[2]:>8.1e} | {old[3]:>9.3f} / {new[3]:>8.3f}"
        )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, nargs="*", default=[8, 6, 4], help="DEM subsampling steps")
    parser.add_argument("--tolerance", type=float, default=1.0, help="B-spline tolerance in metres")
    parser.add_argument("--sweep", type=int, default=6, help="DEM step of the spans-per-face sweep (0: none)")
    parser.add_argument("--smooth", type=int, nargs="*", default=[20, 50, 100], help="smooth grid sizes")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_bspline_") as tmp:
        if args.steps:
            terrain_table(args.steps, args.tolerance, Path(tmp))
    if args.sweep:
        sweep(args.sweep, args.tolerance, [7, 10, 15, 20, 30, 60, None])
    if args.smooth:
        smooth_table(args.smooth)


if __name__ == "__main__":
    main()
