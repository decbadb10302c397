"""Build times of the OCC B-reps of a TriSpline, next to CadQuery's own spline approximation.

Run: ``python benchmarks/bench_occ.py [--sizes 20 50 100] [--tolerance 1e-3] [--check] [--booleans 100]
[--thicken 20] [--step 100]``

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

STEP sizes are printed as written by OCC and after
:func:`trispline_cad.stepfiles.compact_step` (repeated geometry written once), in
bytes per face, with and without pcurves.

``--booleans N`` (default 100, 0 skips) then times three cuts from the exact
``N × N`` solid (a 6 mm through hole, a blind hole, a box pocket), before and after:
CadQuery ``Workplane.cut`` (``clean=True``, the default, and ``clean=False``),
``BRepAlgoAPI_Cut`` with ``SetUseOBB`` / ``SetRunParallel`` / ``SetNonDestructive``, and
:func:`trispline_cad.brep.exact.cut_solid` (building the solid included), with the
removed volumes (they agree).  ``--thicken N`` (default 20, 0 skips) times
:func:`trispline_cad.thicken` and OCC's own ``MakeThickSolid`` on the README dome
trimmed by an elliptic cylinder (where OCC's result is wrong).

``--step N`` (default 100, 0 skips) splits the compact STEP write of the exact ``N × N``
solid (issue 23, item 6) into OCC's transfer, OCC's write and the compaction, for the
two-pass path (OCC writes the file, the regular-expression compaction reads it back and
rewrites it: what ``export`` did before) and the one pass of ``export`` now (OCC writes
into memory, :func:`trispline_cad.stepfiles.compact_step_bytes` compacts it, the file is
written once), wall and CPU seconds, with the ratio and whether the bytes agree.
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
    d = lambda X, Y: (
        5 / 15 * np.cos(X / 15) * np.cos(Y / 12) + 0.01 * Y / 8,
        -5 / 12 * np.sin(X / 15) * np.sin(Y / 12) + 0.01 * X / 8,
        -5 / 180 * np.cos(X / 15) * np.sin(Y / 12) + 0.01 / 8,
    )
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

    points = [
        [cq.Vector(float(xi), float(yj), float(spline.z[i, j])) for j, yj in enumerate(spline.y)]
        for i, xi in enumerate(spline.x)
    ]
    face, seconds = timed(cq.Face.makeSplineApprox, points, tol=tolerance)
    surface = BRep_Tool.Surface_s(face.wrapped)
    u0, u1, v0, v1 = surface.Bounds()
    m, n = spline.cells
    us, vs = np.linspace(u0, u1, 8 * m + 1), np.linspace(v0, v1, 8 * n + 1)
    pts = np.array(
        [[(p.X(), p.Y(), p.Z()) for p in (surface.Value(u, v) for v in vs.tolist())] for u in us.tolist()]
    ).reshape(-1, 3)
    deviation = float(np.abs(pts[:, 2] - spline(pts[:, 0], pts[:, 1], extrapolate=True)).max())
    return face, seconds, deviation


def row(label: str, what: str, faces, seconds: float, deviation: str, step: str = "") -> None:
    print(f"{label:>9} | {what:<26} | {faces:>6} | {seconds:>8.3f} | {timed.cpu:>7.3f} | {deviation:>10} | {step}")


def _raw_step(shape, path, pcurves: bool):
    """trispline's STEP writer without compact_step (what it wrote before): the 'before' rows."""
    from trispline_cad.files import _write_step

    _write_step(shape, path, pcurves=pcurves, compact=False)
    return path


def step_report(shape, folder, name: str, pcurves: bool = True, compact: bool = False) -> str:
    """Write ``shape`` as STEP; '<size> MB in <seconds> s, <bytes> B/face'.  ``compact``: by
    ``trispline_cad.export`` (OCC's writer, then compact_step); else OCC's writer alone (before)."""
    from trispline_cad.files import export

    cpu = getattr(timed, "cpu", 0.0)
    if compact:
        path, t = timed(export, shape, folder / f"{name}.step", pcurves=pcurves)
        note = " (export, compacted)"
    else:
        path, t = timed(_raw_step, shape, folder / f"{name}.step", pcurves)
        note = " (without compact_step)"
    timed.cpu = cpu
    size = path.stat().st_size
    return f"{size / 1e6:.2f} MB in {t:.2f} s{note}, {size / count_faces(shape):.0f} B/face"


def _volume(shape) -> float:
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    return props.Mass()


def _occ_cut(solid, tool, *, obb=False, parallel=False, non_destructive=False):
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.TopTools import TopTools_ListOfShape

    op = BRepAlgoAPI_Cut()
    args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(solid)
    tools.Append(tool)
    op.SetArguments(args)
    op.SetTools(tools)
    op.SetUseOBB(obb)
    op.SetRunParallel(parallel)
    op.SetNonDestructive(non_destructive)
    op.Build()
    return op.Shape()


def booleans(size: int) -> None:
    """Cuts from the exact ``size²`` solid: CadQuery, OCC options, and the local cut (issue 16, item 2)."""
    import cadquery as cq
    from trispline_cad.brep import make_solid
    from trispline_cad.brep.exact import cut_solid

    spline = make_data(size)
    base = float(spline.z.min()) - 5.0
    x0, x1, y0, y1 = spline.bounds
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    tools = {
        "through hole 6 mm": cq.Workplane("XY").workplane(offset=base - 1).center(cx, cy).circle(3).extrude(100),
        "blind hole 6 mm x 6": cq.Workplane("XY")
        .workplane(offset=base - 1)
        .center(cx - 20, cy - 20)
        .circle(3)
        .extrude(7),
        "box pocket 8 x 6": cq.Workplane("XY").box(8, 6, 100).translate((cx + 20, cy + 10, 0)),
    }
    solid, t_build = timed(make_solid, spline, base)
    v0 = _volume(solid)
    print(
        f"\nbooleans on the exact {size}x{size} solid ({2 * size * size + 5} faces, built in {t_build:.2f} s); "
        "seconds, removed volume"
    )
    print(
        f"{'tool':<22} | {'cq clean=True':>14} | {'cq clean=False':>14} | {'OCC plain':>10} | "
        f"{'OBB':>7} | {'parallel':>8} | {'non-destr.':>10} | {'cut_solid*':>10} | removed"
    )
    work = cq.Workplane(obj=cq.Solid(solid))
    for name, tool in tools.items():
        wrapped = tool.val().wrapped
        times = []
        for clean in (True, False):
            _, t = timed(lambda: work.cut(tool, clean=clean).val())
            times.append(t)
        for options in ({}, {"obb": True}, {"parallel": True}, {"non_destructive": True}):
            _, t = timed(_occ_cut, solid, wrapped, **options)
            times.append(t)
        result, t = timed(cut_solid, spline, base, wrapped)
        times.append(t)
        cells = " | ".join(f"{t:>{w}.2f}" for t, w in zip(times, (14, 14, 10, 7, 8, 10, 10)))
        print(f"{name:<22} | {cells} | {v0 - _volume(result):.4f}")
    print("* cut_solid includes building the exact solid from the spline (the others start from it)")


def thickening(cells: int) -> None:
    """The README dome trimmed by an elliptic cylinder, hollowed 2 mm: OCC's shell against thicken (issue 15)."""
    import cadquery as cq
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
    from OCP.BRepCheck import BRepCheck_Analyzer
    from trispline_cad import make_offset_solid, thicken
    from trispline_cad.brep import make_solid

    x, y = np.linspace(-50, 50, cells + 1), np.linspace(-30, 30, cells + 1)
    spline = TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 400))
    base, wall, a, b = -2.0, 2.0, 30.0, 20.0

    def prism(inset=0.0):
        profile = cq.Workplane("XY").workplane(offset=base - 10).ellipse(a, b)
        if inset:
            profile = profile.offset2D(-inset)
        wire = cq.Wire(BRepBuilderAPI_NurbsConvert(profile.val().wrapped, True).Shape())
        return cq.Workplane(obj=cq.Solid.extrudeLinear(cq.Face.makeFromWires(wire), cq.Vector(0, 0, 100)))

    cylinder = cq.Workplane("XY").workplane(offset=base - 10).ellipse(a, b).extrude(100)
    part = cq.Workplane(obj=cq.Solid(make_solid(spline, base))).intersect(cylinder)
    print(
        f"\nhollowing the {cells}x{cells}-cell dome ∩ elliptic cylinder {a:g} x {b:g} by {wall:g} mm "
        f"(trimmed volume {part.val().Volume():.1f})"
    )
    try:
        shelled, t = timed(lambda: part.faces("<Z").shell(-wall).val())
        print(
            f"  CadQuery shell(-{wall:g}) (OCC MakeThickSolid)   {t:7.2f} s  valid={shelled.isValid()}  "
            f"volume {shelled.Volume():.1f}"
        )
    except Exception as error:  # OCC: StdFail_NotDone
        print(f"  CadQuery shell(-{wall:g}) (OCC MakeThickSolid)   failed: {error}")

    def hollow():
        core = make_offset_solid(spline, wall, base - 1.0)
        cavity = cq.Workplane(obj=cq.Solid(core)).intersect(prism(wall))
        return part.cut(cavity).val()

    hollowed, t = timed(hollow)
    print(
        f"  make_offset_solid ∩ inset prism, cut           {t:7.2f} s  valid={hollowed.isValid()}  "
        f"volume {hollowed.Volume():.1f}"
    )
    sheet, t = timed(thicken, spline, wall)
    dev = sheet.deviation
    print(
        f"  thicken(spline, {wall:g}) (the whole sheet)         {t:7.2f} s  "
        f"valid={BRepCheck_Analyzer(sheet).IsValid()}  volume {_volume(sheet):.1f}, offset deviation {dev:.1e}"
    )


def _step_paths(solid, folder):
    """Both STEP paths on ``solid``, step by step: {path: [(step, wall s, cpu s), ...]}, and the two files' bytes."""
    import io
    import re

    from OCP.Interface import Interface_Static
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Controller, STEPControl_Writer
    from trispline_cad.files import _quiet_occ
    from trispline_cad.stepfiles import _compact_text, compact_step_bytes

    STEPControl_Controller.Init_s()
    Interface_Static.SetCVal_s("write.step.schema", "AP214IS")  # as files._write_step
    Interface_Static.SetIVal_s("write.surfacecurve.mode", 1)
    compact_step_bytes(b"ISO-10303-21;\nDATA;\n#1=CARTESIAN_POINT('',(0.));\nENDSEC;\n")  # compiled (cached)
    steps, files = {}, {}
    for name in ("two passes (before)", "one pass (export now)"):
        out, rows = folder / f"split_{len(files)}.step", []
        with _quiet_occ():
            writer, t = timed(lambda: STEPControl_Writer())
            _, t = timed(writer.Transfer, solid, STEPControl_AsIs)
            rows.append(("OCC transfer", t, timed.cpu))
            if name.startswith("two"):
                _, t = timed(writer.Write, str(out))
                rows.append(("OCC write (file)", t, timed.cpu))
            else:
                stream = io.BytesIO()
                _, t = timed(writer.WriteStream, stream)
                rows.append(("OCC write (memory)", t, timed.cpu))
        if name.startswith("two"):

            def compact():
                text = _compact_text(out.read_text(encoding="latin-1"))
                with open(out, "w", encoding="latin-1", newline="\n") as handle:
                    handle.write(text)

            _, t = timed(compact)
            rows.append(("read, compact, rewrite", t, timed.cpu))
        else:

            def compact():
                data = compact_step_bytes(stream.getvalue())
                with open(out, "wb") as handle:
                    handle.write(data)

            _, t = timed(compact)
            rows.append(("compact, write once", t, timed.cpu))
        steps[name] = rows
        stamp = re.compile(rb"'\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d'|(?<=STEP translator )[\d.]+ \d+")
        files[name] = stamp.sub(b"", out.read_bytes())
        out.unlink()
    return steps, files


def step_split(size: int) -> None:
    """The compact STEP write of the exact ``size²`` solid, step by step: two passes against one (issue 23.6)."""
    import tempfile
    from pathlib import Path

    from trispline_cad.brep import make_solid

    spline = make_data(size)
    solid = make_solid(spline, float(spline.z.min()) - 5.0)
    folder = Path(tempfile.mkdtemp(prefix="bench_step_"))
    try:
        steps, files = _step_paths(solid, folder)
    finally:
        for path in folder.iterdir():
            path.unlink()
        folder.rmdir()
    (old, old_rows), (new, new_rows) = steps.items()
    print(
        f"\ncompact STEP of the exact {size}x{size} solid ({2 * size * size + 5} faces, pcurves): "
        f"{len(files[new]) / 1e6:.1f} MB, same bytes: {files[old] == files[new]} (time stamp masked)"
    )
    print(
        "before: OCC writes the file, the regex compaction reads it back and rewrites it; "
        "now: OCC writes into memory, compact_step_bytes, one write"
    )
    print(
        f"{'step':<12} | {'before wall':>11} | {'before cpu':>10} | {'now wall':>8} | {'now cpu':>7} | cpu now/before"
    )
    for label, (_, wa, ca), (_, wb, cb) in zip(("transfer", "write", "compaction"), old_rows, new_rows):
        print(f"{label:<12} | {wa:>11.2f} | {ca:>10.2f} | {wb:>8.2f} | {cb:>7.2f} | {cb / ca:.2f}")
    wo, co = sum(r[1] for r in old_rows), sum(r[2] for r in old_rows)
    wn, cn = sum(r[1] for r in new_rows), sum(r[2] for r in new_rows)
    occ = sum(r[2] for r in new_rows[:2])
    print(
        f"{'total':<12} | {wo:>11.2f} | {co:>10.2f} | {wn:>8.2f} | {cn:>7.2f} | {cn / co:.2f} "
        f"(wall {wn / wo:.2f}); now / OCC's transfer + write alone (cpu): {cn / occ:.2f}"
    )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[20, 50, 100])
    parser.add_argument("--tolerance", type=float, default=1e-3)
    parser.add_argument("--check", action="store_true", help="also time BRepCheck on the exact solid")
    parser.add_argument("--booleans", type=int, default=100, help="cells per side of the boolean test (0: skip)")
    parser.add_argument("--thicken", type=int, default=20, help="cells per side of the hollowing test (0: skip)")
    parser.add_argument("--step", type=int, default=100, help="cells per side of the STEP write split (0: skip)")
    args = parser.parse_args(argv)

    from trispline_cad.brep import make_bspline_solid, make_shell, make_solid

    make_shell(make_data(2))  # warm up numba and OCC
    header = (
        f"{'cells':>9} | {'what':<26} | {'faces':>6} | {'wall s':>8} | {'cpu s':>7} | {'max |dev|':>10} | STEP written"
    )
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
        row(label, "  exact solid, compacted", "", 0.0, "", step_report(solid, folder, label + "_c", compact=True))
        row(
            label,
            "  compacted, no pcurves",
            "",
            0.0,
            "",
            step_report(solid, folder, label + "_cn", False, compact=True),
        )
        if args.check:
            from OCP.BRepCheck import BRepCheck_Analyzer

            valid, t = timed(lambda s: BRepCheck_Analyzer(s).IsValid(), solid)
            row(label, f"  BRepCheck (valid={valid})", "", t, "")
        bsolid, t = timed(make_bspline_solid, spline, base, args.tolerance)
        dev = bsolid.deviation
        cpu = timed.cpu
        step = step_report(bsolid, folder, label + "_bspline")
        timed.cpu = cpu
        row(label, "bspline solid", count_faces(bsolid), t, f"{dev:.2e}", step)
        face, t, dev = cadquery_approx(spline, args.tolerance)
        row(label, "cq.Face.makeSplineApprox", 1, t, f"{dev:.2e}", step_report(face.wrapped, folder, label + "_cq"))
    for path in folder.iterdir():
        path.unlink()
    folder.rmdir()
    if args.booleans:
        booleans(args.booleans)
    if args.thicken:
        thickening(args.thicken)
    if args.step:
        step_split(args.step)


if __name__ == "__main__":
    main()
