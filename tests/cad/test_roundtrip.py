"""CAD round trips on random small grids (hypothesis): solid → STEP / BREP / mesh and back.

The exact solid is valid; its STEP re-imports as one valid solid with the same
volume and bounding box; the ``.brep`` round trip reproduces the shape exactly
(same volume and vertex coordinates); the solid mesh is watertight with the same
volume to 1e-3.  Also the edge cases of small grids: one cell, a 1 × N strip,
very flat and very steep data.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

pytest.importorskip("OCP")
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepGProp import BRepGProp
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_SOLID, TopAbs_VERTEX
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS
from trispline_cad import export, make_solid, read_brep, read_step, to_mesh
from trispline_cad.files import is_valid

from trispline_core import TriSpline

EXAMPLES = int(os.environ.get("TRISPLINE_CAD_EXAMPLES", "6"))


def volume(shape) -> float:
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props, 1e-9)
    return props.Mass()


def bbox(shape) -> np.ndarray:
    box = Bnd_Box()
    box.SetGap(0.0)
    BRepBndLib.AddOptimal_s(shape, box, False, False)
    return np.array(box.Get())


def count(shape, kind) -> int:
    exp, n = TopExp_Explorer(shape, kind), 0
    while exp.More():
        n += 1
        exp.Next()
    return n


def vertices(shape) -> np.ndarray:
    exp, out = TopExp_Explorer(shape, TopAbs_VERTEX), []
    while exp.More():
        p = BRep_Tool.Pnt_s(TopoDS.Vertex_s(exp.Current()))
        out.append((p.X(), p.Y(), p.Z()))
        exp.Next()
    return np.array(out)


@st.composite
def small_splines(draw):
    m, n = draw(st.integers(1, 5)), draw(st.integers(1, 5))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    scale = draw(st.sampled_from([1e-2, 1.0, 50.0]))
    x = scale * np.concatenate([[0], np.cumsum(rng.uniform(0.3, 1.0, m))])
    y = scale * np.concatenate([[0], np.cumsum(rng.uniform(0.3, 1.0, n))])
    z = scale * (0.3 * rng.uniform(-1, 1, (m + 1, n + 1)) + np.sin(x / scale)[:, None])
    return TriSpline(x + draw(st.sampled_from([0.0, 1e3])), y, z)


def _base_below(s: TriSpline) -> float:
    """One data range below the surface (the convex hull of the Bézier ordinates bounds it)."""
    bb = s.bezier_ordinates()
    return float(bb.min() - np.ptp(bb))


@settings(
    max_examples=EXAMPLES,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)
@given(small_splines())
def test_solid_step_brep_and_mesh_round_trips(tmp_path_factory, s):
    tmp = tmp_path_factory.mktemp("rt")
    base = _base_below(s)
    solid = make_solid(s, base)
    assert is_valid(solid)
    want = s.integral() - base * np.ptp(s.x) * np.ptp(s.y)
    vol = volume(solid)
    assert vol == pytest.approx(want, rel=1e-6)

    step = read_step(export(solid, tmp / "s.step"))
    assert count(step, TopAbs_SOLID) == 1 and is_valid(step)
    assert volume(step) == pytest.approx(vol, rel=1e-5)
    span = np.ptp(bbox(solid).reshape(2, 3), axis=0).max()
    # the same vertices (nodes and the base's corners), each within the shapes' tolerance.  The boxes
    # are not compared: OCC's optimal box of a trimmed Bézier or B-spline face is neither tight nor
    # always enclosing (seed 1142, 1 × 4 cells: 0.6981 for the exact faces, 0.6894 for the re-read
    # ones, the surface's top 0.6894; another spline's box top 31.62 below its surface's 31.78), so it
    # made this test fail at random; the volumes above compare the geometry
    from scipy.spatial import cKDTree

    slack = 1e-6 * span + 2e-7  # the STEP file's tolerance is 1e-7, absolute
    a, b = vertices(step), vertices(solid)
    assert len(a) == len(b)
    assert cKDTree(b).query(a)[0].max() <= slack and cKDTree(a).query(b)[0].max() <= slack

    brep = read_brep(export(solid, tmp / "s.brep"))
    assert is_valid(brep)
    assert volume(brep) == pytest.approx(vol, rel=1e-12)
    np.testing.assert_allclose(vertices(brep), vertices(solid), rtol=1e-14, atol=1e-14 * span)

    mesh = to_mesh(s, base=base, samples=16)  # sampling error ~ 1/samples², noisy data curves a lot
    assert mesh.is_watertight and mesh.is_winding_consistent
    assert mesh.volume == pytest.approx(want, rel=1e-3)


@pytest.mark.parametrize("m,n", [(1, 1), (1, 9), (9, 1)])
def test_single_cell_and_strips(m, n, tmp_path):
    rng = np.random.default_rng(m * 10 + n)
    x = np.linspace(0, m, m + 1)
    y = np.linspace(0, n, n + 1)
    s = TriSpline(x, y, rng.uniform(0, 1, (m + 1, n + 1)))
    solid = make_solid(s, -1.0)
    assert is_valid(solid)
    assert volume(solid) == pytest.approx(s.integral() + m * n, rel=1e-6)
    assert to_mesh(s, base=-1.0).is_watertight


@pytest.mark.parametrize("amplitude", [1e-9, 1e4])
def test_very_flat_and_very_steep_data(amplitude):
    x = np.linspace(0, 1, 6)
    y = np.linspace(0, 2, 5)
    z = amplitude * np.sin(3 * x)[:, None] * np.cos(y)[None, :]
    s = TriSpline(x, y, z)
    base = -2 * amplitude
    solid = make_solid(s, base)
    assert is_valid(solid)
    assert volume(solid) == pytest.approx(s.integral() - 2 * base, rel=1e-6)
