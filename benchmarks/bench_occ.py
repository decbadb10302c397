"""Build times of the OCC B-reps of a TriSpline, next to CadQuery's own spline approximation.

Run: ``python benchmarks/bench_occ.py [--sizes 20 50 100] [--tolerance 1e-3] [--check]``

For each grid of ``N × N`` cells (random nonuniform spacing, smooth data with
exact boundary derivatives) it times

* ``make_shell``          (exact: 2 N² trimmed bicubic Bézier faces),
* ``make_solid``          (exact shell + 4 walls + base),
* ``make_bspline_solid``  (one B-spline face within ``--tolerance``, + walls + base),
* ``cq.Face.makeSplineApprox`` on the same node data (CadQuery's
  GeomAPI_PointsToBSplineSurface, tol = ``--tolerance``),

and prints faces, wall-clock and CPU seconds (CPU time is the steadier number
on a shared machine) and the max vertical deviation |B − S|.  The deviation of the
CadQuery surface is measured the same way as the module's (a lattice of 8
samples per cell side, nodes, edges and diagonals included), but since that
surface is not parametrised by (x, y) its points are taken on a parameter
lattice and compared with S at their own (x, y).  ``--check`` also times
``BRepCheck_Analyzer`` on the exact solid.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from trispline_core import TriSpline


def make_data(cells: int, seed: int = 0) -> TriSpline:
    rng = np.random.default_rng(seed)

    def axis(lo, hi):
        steps = rng.uniform(0.5, 1.0, cells)
        return lo + (hi - lo) * np.concatenate([[0.0], np.cumsum(steps) / steps.sum()])

    x, y = axis(0.0, 100.0), axis(0.0, 80.0)
    f = lambda X, Y: 5 * np.sin(X / 15) * np.cos(Y / 12) + 0.01 * X * Y / 8 + 10
    d = lambda X, Y: (5 / 15 * np.cos(X / 15) * np.cos(Y / 12) + 0.01 * Y / 8,
                      -5 / 12 * np.sin(X / 15) * np.sin(Y / 12) + 0.01 * X / 8,
                      -5 / 180 * np.cos(X / 15) * np.sin(Y / 12) + 0.01 / 8)
    return TriSpline(x, y, f(x[:, None], y[None, :]), boundary=d)


def timed(fn, *args, **kwargs):
    """``(result, wall seconds)``; the CPU seconds of the last call go to ``timed.cpu``."""
    start, cpu = time.perf_counter(), time.process_time()
    out = fn(*args, **kwargs)
    timed.cpu = time.process_time() - cpu
    return out, time.perf_counter() - start


def count_faces(shape) -> int:
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    exp, n = TopExp_Explorer(shape, TopAbs_FACE), 0
    while exp.More():
        n += 1
        exp.Next()
    return n


def cadquery_approx(spline: TriSpline, tolerance: float):
    """CadQuery's spline approximation through the node data; returns (face, seconds, deviation)."""
    import cadquery as cq
    from OCP.BRep import BRep_Tool

    points = [[cq.Vector(float(xi), float(yj), float(spline.z[i, j])) for j, yj in enumerate(spline.y)]
              for i, xi in enumerate(spline.x)]
    face, seconds = timed(cq.Face.makeSplineApprox, points, tol=tolerance)
    surface = BRep_Tool.Surface_s(face.wrapped)
    u0, u1, v0, v1 = surface.Bounds()
    m, n = spline.cells
    us, vs = np.linspace(u0, u1, 8 * m + 1), np.linspace(v0, v1, 8 * n + 1)
    pts = np.array([[(p.X(), p.Y(), p.Z()) for p in (surface.Value(u, v) for v in vs.tolist())]
                    for u in us.tolist()]).reshape(-1, 3)
    deviation = float(np.abs(pts[:, 2] - spline(pts[:, 0], pts[:, 1], extrapolate=True)).max())
    return face, seconds, deviation


def row(label: str, what: str, faces, seconds: float, deviation: str, step: str = "") -> None:
    print(f"{label:>9} | {what:<26} | {faces:>6} | {seconds:>8.3f} | {timed.cpu:>7.3f} | {deviation:>10} | {step}")


def step_report(shape, folder, name: str, pcurves: bool = True) -> str:
    """Write ``shape`` as STEP; '<size> MB in <seconds> s'."""
    from trispline_cad.files import export
    path, t = timed(export, shape, folder / f"{name}.step", pcurves=pcurves)
    return f"{path.stat().st_size / 1e6:.2f} MB in {t:.2f} s"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100])
    parser.add_argument("--tolerance", type=float, default=1e-3)
    parser.add_argument("--check", action="store_true", help="also time BRepCheck on the exact solid")
    args = parser.parse_args(argv)

    from trispline_cad.brep import make_bspline_solid, make_shell, make_solid

    make_shell(make_data(2))          # warm up numba and OCC
    header = (f"{'cells':>9} | {'what':<26} | {'faces':>6} | {'wall s':>8} | {'cpu s':>7} | {'max |dev|':>10} "
              "| STEP written")
    print(header)
    print("-" * len(header))
    import tempfile
    from pathlib import Path
    folder = Path(tempfile.mkdtemp(prefix="bench_occ_"))
    for size in args.sizes:
        spline = make_data(size)
        base = float(spline.z.min()) - 5.0
        label = f"{size}x{size}"
        shell, t = timed(make_shell, spline)
        row(label, "exact shell", count_faces(shell), t, "0 (exact)")
        solid, t = timed(make_solid, spline, base)
        cpu = timed.cpu
        step = step_report(solid, folder, label)
        timed.cpu = cpu
        row(label, "exact solid", count_faces(solid), t, "0 (exact)", step)
        row(label, "  exact solid, no pcurves", "", 0.0, "", step_report(solid, folder, label, False))
        if args.check:
            from OCP.BRepCheck import BRepCheck_Analyzer
            valid, t = timed(lambda s: BRepCheck_Analyzer(s).IsValid(), solid)
            row(label, f"  BRepCheck (valid={valid})", "", t, "")
        (bsolid, dev), t = timed(make_bspline_solid, spline, base, args.tolerance)
        cpu = timed.cpu
        step = step_report(bsolid, folder, label + "_bspline")
        timed.cpu = cpu
        row(label, "bspline solid", count_faces(bsolid), t, f"{dev:.2e}", step)
        face, t, dev = cadquery_approx(spline, args.tolerance)
        row(label, "cq.Face.makeSplineApprox", 1, t, f"{dev:.2e}", step_report(face.wrapped, folder, label + "_cq"))
    for path in folder.iterdir():
        path.unlink()
    folder.rmdir()


if __name__ == "__main__":
    main()
