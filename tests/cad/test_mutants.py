"""Tests written to fail on hand-made mutants that survived the rest of the suite (issue 14).

* every interior edge of an exact shell, diagonals included, carries a G1 mark;
* the CLI's all-or-nothing publish removes staged outputs on KeyboardInterrupt too;
* the printed volume of a solid with a nonzero base is ``integral − base · area``.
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
    assert exact > s.integral() + 1                       # the base term matters
    # exact and B-spline: from the spline / adaptive integration; mesh: O(h²/samples²)
    assert printed == pytest.approx(exact, rel=1e-8 if ext == ".step" else 1e-2)
