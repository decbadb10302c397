"""Hollowing trispline parts: the frameworks' own shell/offset against the plugin's (issue 24, item 3).

Run: ``python benchmarks/bench_shell.py [--cases dome dem] [--surfaces exact exact-cell bspline]
[--methods cq b123d plugin]``

Parts (each untrimmed, and trimmed by a vertical prism), bottom opened, wall ``t``:

* ``dome``: the README dome ``8 exp(-(x² + y²)/400)`` on 20 × 20 cells over
  [-50, 50] × [-30, 30], base -2, ``t = 2``; trimmed by the elliptic cylinder 30 × 20;
* ``dem``: the packaged DEM plaque ``trispline_cad/data/demo_grid.npz`` (24 × 16 cells,
  100 × 60 mm, heights 6.6–24.6), base 3, ``t = 1.5``; trimmed by a cylinder of radius 25.

for the exact surface (trimmed Bézier patches; ``exact-cell``: one trimmed B-spline face per cell,
``faces='cell'``) and the B-spline one (``surface='bspline'``),
with

* ``cq``: CadQuery ``part.faces("<Z").shell(-t)`` (OCC ``MakeThickSolidByJoin``, arc joins);
* ``b123d``: build123d ``offset(part, -t, openings=bottom)`` (``Solid.offset_3d``:
  the same OCC call with ``RemoveIntEdges``);
* ``plugin``: ``part.faces("<Z").trishell(-t)`` (``trispline_cad.brep.hollow``).

Columns: whether the call returned, BRepCheck validity, the STEP file written by the
plugin and re-read valid, the volume against the expected one (the part's volume minus
the cavity ``∫∫ (g − base)`` over the footprint inset by ``t``, ``g`` the offset surface of
:func:`~trispline_cad.brep.thicken.offset_heights`, midpoint rule), whether a cavity is
there, what ``check_solid(result, shelled_from=part, thickness=t)`` says, and seconds.
"""

from __future__ import annotations

import argparse
import datetime
import time
from pathlib import Path

import numpy as np


def _cases():
    from trispline_core import TriSpline

    x, y = np.linspace(-50, 50, 21), np.linspace(-30, 30, 21)
    dome = TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 400))
    data = np.load(Path(__file__).resolve().parents[1] / "plugin" / "trispline_cad" / "data" / "demo_grid.npz")
    dem = TriSpline(data["x"], data["y"], data["z"])
    return {
        "dome": dict(spline=dome, base=-2.0, t=2.0, trim=("ellipse", 0.0, 0.0, 30.0, 20.0)),
        "dem": dict(spline=dem, base=3.0, t=1.5, trim=("circle", 50.0, 30.0, 25.0, 25.0)),
    }


def _tool(cq, trim, z0):
    _, cx, cy, a, b = trim
    wp = cq.Workplane("XY").workplane(offset=z0).center(cx, cy)
    return (wp.ellipse(a, b) if a != b else wp.circle(a)).extrude(200)


def _inside(trim, t, X, Y, bounds):
    if trim is None:
        x0, x1, y0, y1 = bounds
        return (X > x0 + t) & (X < x1 - t) & (Y > y0 + t) & (Y < y1 - t)
    _, cx, cy, a, b = trim
    if a == b:
        return np.hypot(X - cx, Y - cy) < a - t
    from scipy.spatial import cKDTree

    rim = np.linspace(0, 2 * np.pi, 40001)
    tree = cKDTree(np.stack([cx + a * np.cos(rim), cy + b * np.sin(rim)], axis=-1))
    d, _ = tree.query(np.stack([X.ravel(), Y.ravel()], axis=-1))
    return (((X - cx) / a) ** 2 + ((Y - cy) / b) ** 2 < 1) & (d.reshape(X.shape) >= t)


def expected_volume(spline, base, t, trim, part_volume, nx=1000, ny=600):
    """The part's volume minus the cavity ``∫∫_{inset footprint} (g − base)`` (midpoint rule)."""
    from trispline_cad.brep.thicken import offset_heights

    x0, x1, y0, y1 = spline.bounds
    gx, gy = np.linspace(x0, x1, nx + 1), np.linspace(y0, y1, ny + 1)
    mx, my = (gx[1:] + gx[:-1]) / 2, (gy[1:] + gy[:-1]) / 2
    X, Y = np.meshgrid(mx, my, indexing="ij")
    inside = _inside(trim, t, X, Y, spline.bounds)
    g = offset_heights(spline, t, X[inside], Y[inside])
    return part_volume - float(np.maximum(g - base, 0.0).sum()) * (gx[1] - gx[0]) * (gy[1] - gy[0])


def _step_valid(shape) -> tuple[bool, float]:
    import tempfile

    from OCP.BRepCheck import BRepCheck_Analyzer
    from trispline_cad.brep.hollow import _volume
    from trispline_cad.files import export, read_step

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "shell.step"
        export(shape, path)
        back = read_step(path)
        return BRepCheck_Analyzer(back).IsValid(), _volume(back)


def run(case: str, surface: str, trimmed: bool, method: str, spec: dict) -> dict:
    import cadquery as cq
    import trispline_cad

    spline, base, t, trim = spec["spline"], spec["base"], spec["t"], spec["trim"] if trimmed else None
    if surface == "exact-cell":  # exact faces one per cell
        part = cq.Workplane().trispline(spline, base=base, surface="exact", faces="cell")
    else:
        part = cq.Workplane().trispline(spline, base=base, surface=surface)
    if trim is not None:
        part = part.intersect(_tool(cq, trim, base - 10))
    part_volume = part.val().Volume()
    expected = expected_volume(spline, base, t, trim, part_volume)
    row = dict(case=case, surface=surface, trimmed="yes" if trimmed else "no", method=method)
    start = time.perf_counter()
    try:
        if method == "cq":
            result = part.faces("<Z").shell(-t).val()
        elif method == "b123d":
            import build123d as bd

            solid = bd.Solid(part.val().wrapped)
            result = bd.offset(solid, -t, openings=solid.faces().sort_by(bd.Axis.Z)[0])
            result = cq.Shape.cast(result.wrapped)
        else:
            result = part.faces("<Z").trishell(-t).val()
    except Exception as error:  # OCC: StdFail_NotDone, Standard_ConstructionError …
        row.update(ok=f"no: {type(error).__name__}", seconds=time.perf_counter() - start)
        return row
    row["seconds"] = time.perf_counter() - start
    volume = result.Volume()
    step_valid, step_volume = _step_valid(result.wrapped)
    try:
        trispline_cad.check_solid(result, "shell", shelled_from=part, thickness=t)
        verdict = "passes"
    except ValueError as error:
        verdict = "caught: " + str(error).split(": ", 1)[1].split(";")[0][:48]
    row.update(
        ok="yes",
        valid=result.isValid(),
        step=step_valid and abs(step_volume - volume) < 1e-6 * volume,
        ratio=volume / expected,
        cavity=volume < 0.99 * part_volume,
        check=verdict,
    )
    return row


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", default=["dome", "dem"], choices=["dome", "dem"])
    parser.add_argument(
        "--surfaces", nargs="+", default=["exact", "exact-cell", "bspline"], choices=["exact", "exact-cell", "bspline"]
    )
    parser.add_argument("--methods", nargs="+", default=["cq", "b123d", "plugin"], choices=["cq", "b123d", "plugin"])
    parser.add_argument("--trims", nargs="+", default=["no", "yes"], choices=["no", "yes"])
    args = parser.parse_args(argv)
    import cadquery as cq
    import OCP
    import trispline_cad  # noqa: F401  (registers Workplane.trispline / trishell)

    print(f"{datetime.date.today()}  cadquery {cq.__version__}, OCP {getattr(OCP, '__version__', '?')}")
    print(
        "| part | surface | trimmed | method | returned | OCC valid | STEP re-read valid | V / V_expected "
        "| cavity | check_solid | s |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    cases = _cases()
    for case in args.cases:
        for surface in args.surfaces:
            for trimmed in args.trims:
                for method in args.methods:
                    r = run(case, surface, trimmed == "yes", method, cases[case])
                    if r["ok"] != "yes":
                        print(
                            f"| {case} | {surface} | {r['trimmed']} | {method} | {r['ok']} | – | – | – | – | – "
                            f"| {r['seconds']:.1f} |",
                            flush=True,
                        )
                        continue
                    print(
                        f"| {case} | {surface} | {r['trimmed']} | {method} | yes | {r['valid']} | {r['step']} "
                        f"| {r['ratio']:.4f} | {r['cavity']} | {r['check']} | {r['seconds']:.1f} |",
                        flush=True,
                    )


if __name__ == "__main__":
    main()
