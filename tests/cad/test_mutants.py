"""Tests written to fail on hand-made mutants that survived the rest of the suite (issue 14).

* every interior edge of an exact shell, diagonals included, carries a G1 mark;
* the CLI's all-or-nothing publish removes staged outputs on KeyboardInterrupt too;
* the printed volume of a solid with a nonzero base is ``integral − base · area``;
* issue 24: the B-spline safety margin, the local cut's window, the exact/B-spline limit, the
  STEP compaction of complex instances, a live process of another user (EPERM).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from OCP.BRep import BRep_Tool
from OCP.GeomAbs import GeomAbs_G1
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp
from OCP.TopoDS import TopoDS
from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape
from trispline_cad import files
from trispline_cad.brep import make_shell
from trispline_cad.cli import main

from trispline_core import TriSpline

from .conftest import random_axis


def test_every_interior_edge_of_an_exact_shell_is_marked_g1():
    rng = np.random.default_rng(3)
    m, n = 4, 3
    x, y = random_axis(rng, m, 0.0, 1.0), random_axis(rng, n, 0.0, 1.5)
    s = TriSpline(x, y, np.sin(2 * x[:, None]) * np.cos(y[None, :]))
    shell = make_shell(s)
    ancestors = TopTools_IndexedDataMapOfShapeListOfShape()
    TopExp.MapShapesAndAncestors_s(shell, TopAbs_EDGE, TopAbs_FACE, ancestors)
    shared = marked = 0
    for index in range(1, ancestors.Extent() + 1):
        faces = list(ancestors.FindFromIndex(index))
        if len(faces) != 2:
            continue
        shared += 1
        edge = TopoDS.Edge_s(ancestors.FindKey(index))
        f1, f2 = TopoDS.Face_s(faces[0]), TopoDS.Face_s(faces[1])
        assert BRep_Tool.HasContinuity_s(edge, f1, f2)
        assert BRep_Tool.Continuity_s(edge, f1, f2).value >= GeomAbs_G1.value
        marked += 1
    # m n diagonals, m (n − 1) horizontal and (m − 1) n vertical interior edges
    assert shared == marked == m * n + m * (n - 1) + (m - 1) * n


@pytest.fixture
def grid(tmp_path):
    x = np.linspace(0.0, 2.0, 7)
    y = np.linspace(0.0, 1.0, 5)
    path = tmp_path / "grid.npz"
    np.savez(path, x=x, y=y, z=1 + x[:, None] ** 2 * y[None, :] + 0.5 * y[None, :] ** 3)
    return path


def test_keyboard_interrupt_in_a_writer_leaves_no_file(tmp_path, monkeypatch, capsys):
    """The demo stages demo.step, then writes demo.stl: a KeyboardInterrupt there must take the
    staged STEP file away too (an ``except Exception`` would leave it)."""

    def interrupted(mesh, tmp, **options):
        tmp.write_bytes(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setitem(files.WRITERS, ".stl", files.WRITERS[".stl"]._replace(write=interrupted))
    outdir = tmp_path / "demo"
    assert main(["demo", "--outdir", str(outdir)]) == 130
    assert "interrupted" in capsys.readouterr().err
    assert list(outdir.iterdir()) == []


def test_keyboard_interrupt_in_build_with_preview_leaves_no_file(tmp_path, grid, monkeypatch, capsys):
    from trispline_cad import preview

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(preview, "render", interrupted)
    out = tmp_path / "out"
    out.mkdir()
    assert main(["build", str(grid), "-o", str(out / "s.step"), "--preview", str(out / "p.png")]) == 130
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("ext, mode", [(".step", "exact"), (".step", "bspline"), (".stl", None)])
def test_printed_volume_with_a_nonzero_base(tmp_path, grid, capsys, ext, mode):
    base = -1.25
    argv = ["build", str(grid), "-o", str(tmp_path / f"v{ext}"), f"--base={base}", "--method", "recursion"]
    if mode:
        argv += ["--surface", mode]
    assert main(argv) == 0
    printed = float(re.search(r"volume ([-+0-9.e]+)", capsys.readouterr().out).group(1))
    data = np.load(grid)
    s = TriSpline(data["x"], data["y"], data["z"])
    x0, x1, y0, y1 = s.bounds
    exact = s.integral() - base * (x1 - x0) * (y1 - y0)
    assert exact > s.integral() + 1  # the base term matters
    # exact and B-spline: from the spline / adaptive integration; mesh: O(h²/samples²)
    assert printed == pytest.approx(exact, rel=1e-8 if ext == ".step" else 1e-2)


# ---------------------------------------------------------------- issue 24 item 6: CAD mutants
def _wavy(m=6, n=5):
    x, y = np.linspace(0, 3, m + 1), np.linspace(0, 2, n + 1)
    z = np.sin(2 * x[:, None]) * np.cos(3 * y[None, :])
    return TriSpline(x, y, z)


def test_a_bspline_face_keeps_a_margin_below_the_tolerance():
    """The B-spline refinement accepts a *sampled* deviation only up to 0.9 tolerance (the sample
    may miss ~1 %).  A tolerance just above the coarsest refinement's sampled deviation must
    therefore refine further (fails with the margin 1.0)."""
    from trispline_cad.brep import bspline

    spline = _wavy()
    tx, ty, coef = bspline._fit(spline, 1, 1)
    coarse = bspline._measure(spline, tx, ty, coef, bspline._SAMPLES_PER_SPAN)
    tolerance = coarse / 0.95
    face = bspline.make_bspline_face(spline, tolerance)
    assert face.deviation <= 0.9 * tolerance
    assert face.deviation < coarse


@pytest.mark.parametrize("lo, hi", [(1.3, 1.7), (1.5, 2.5), (1.95, 2.05), (2.5, 2.5000001), (2.2, 3.0)])
@pytest.mark.parametrize("margin", [1, 2])
def test_the_local_cuts_window_has_its_margin_on_both_sides(lo, hi, margin):
    """cut_solid's cell window covers the tool's box with ``margin`` whole cells each side (fails when
    either end of the window is one cell short)."""
    from trispline_cad.brep.exact import _cell_range

    nodes = np.array([0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0])
    a, b = _cell_range(nodes, lo, hi, margin)
    assert nodes[a + margin] <= lo and nodes[a + margin + 1] > lo  # margin cells below, no more
    assert nodes[b - margin] >= hi and nodes[b - margin - 1] < hi  # margin cells above, no more
    assert _cell_range(nodes, 0.2, 1.0, 1) is None  # the margin would leave the grid


def test_the_surface_choice_keeps_exact_faces_up_to_the_limit(monkeypatch):
    """surface='auto' is exact up to and *including* AUTO_EXACT_FACES faces (fails with ``<``)."""
    import trispline_cad.brep as brep

    spline = _wavy(4, 3)  # 24 faces
    monkeypatch.setattr(brep, "AUTO_EXACT_FACES", 24)
    assert brep.choose_surface(spline)[0] == "exact"
    monkeypatch.setattr(brep, "AUTO_EXACT_FACES", 23)
    assert brep.choose_surface(spline)[0] == "bspline"


def test_step_compaction_merges_only_the_parametric_context():
    """Among complex instances, only the 2-D parametric context is merged: units and the 3-D
    context (each a complex instance) are kept as written (fails when the test forgets the
    parametric context)."""
    from trispline_cad.stepfiles import _mergeable

    assert _mergeable(
        "( GEOMETRIC_REPRESENTATION_CONTEXT(2) PARAMETRIC_REPRESENTATION_CONTEXT() "
        "REPRESENTATION_CONTEXT('2D SPACE','') )"
    )
    assert not _mergeable("( LENGTH_UNIT() NAMED_UNIT(*) SI_UNIT(.MILLI.,.METRE.) )")
    assert not _mergeable(
        "( GEOMETRIC_REPRESENTATION_CONTEXT(3) GLOBAL_UNCERTAINTY_ASSIGNED_CONTEXT((#1)) "
        "GLOBAL_UNIT_ASSIGNED_CONTEXT((#2,#3,#4)) REPRESENTATION_CONTEXT('Context #1','3D') )"
    )


def test_a_part_file_of_another_users_live_process_is_not_stale(monkeypatch):
    """os.kill(pid, 0) raising EPERM means the process exists (another user's): its .part file is
    not removed (fails when that branch answers 'not alive')."""
    from trispline_cad import outputs

    def kill(pid, sig):
        raise PermissionError(1, "Operation not permitted")

    monkeypatch.setattr(outputs.os, "kill", kill)
    assert outputs._alive(12345)

    def gone(pid, sig):
        raise ProcessLookupError(3, "No such process")

    monkeypatch.setattr(outputs.os, "kill", gone)
    assert not outputs._alive(12345)
