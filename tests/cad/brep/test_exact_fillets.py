"""Fillets on the top boundary edges of an exact solid (issue 15): where OCC succeeds, and catching where it does not.

Measured on the README dome (5 mm cells, walls at least 5 mm high): a chain of
top boundary edges fillets validly at any radius up to the wall height, unless it
passes the corners (x_0, y_0) or (x_m, y_n), where the corner cell's diagonal ends
at the corner vertex: there OCC fails below about 0.2 of the cell ("command not
done") and returns an invalid solid, without error, at 0.8 of the cell.  With one face per
cell (``faces="cell"``) there is no diagonal, and every corner fillets.
"""

from __future__ import annotations

import numpy as np
import pytest
from trispline_cad.brep import make_solid
from trispline_cad.brep._validation import check_solid

from trispline_core import TriSpline

cq = pytest.importorskip("cadquery")


@pytest.fixture(scope="module")
def solid():
    x, y = np.linspace(-50, 50, 21), np.linspace(-30, 30, 13)
    s = TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 400))
    return cq.Solid(make_solid(s, -5.0))


def top_boundary(solid, sides):
    tests = {
        "y0": lambda c: abs(c.y + 30) < 1e-9,
        "y1": lambda c: abs(c.y - 30) < 1e-9,
        "x0": lambda c: abs(c.x + 50) < 1e-9,
        "x1": lambda c: abs(c.x - 50) < 1e-9,
    }
    return [e for e in solid.Edges() if e.geomType() == "BEZIER" and any(tests[k](e.Center()) for k in sides)]


@pytest.mark.parametrize("sides", [("y0", "x1"), ("y1", "x0")])  # corners without a diagonal
@pytest.mark.parametrize("radius", [0.5, 2.0, 4.0])
def test_fillet_chains_through_corners_without_a_diagonal(solid, sides, radius):
    edges = top_boundary(solid, sides)
    assert len(edges) == 32
    rounded = solid.fillet(radius, edges)
    check_solid(rounded.wrapped, "fillet")
    assert rounded.Volume() < solid.Volume()


@pytest.fixture(scope="module")
def cell_solid():
    x, y = np.linspace(-50, 50, 21), np.linspace(-30, 30, 13)
    s = TriSpline(x, y, 8 * np.exp(-(x[:, None] ** 2 + y[None, :] ** 2) / 400))
    return cq.Solid(make_solid(s, -5.0, faces="cell"))


@pytest.mark.parametrize("sides", [("y0", "x0"), ("y1", "x1")])  # the corners where triangles have a diagonal
@pytest.mark.parametrize("radius", [0.5, 4.0])
def test_fillet_chains_through_every_corner_with_a_face_per_cell(cell_solid, sides, radius):
    """One face per cell: no diagonal edge ends at a corner, and the chains that fail on triangle
    faces (below 0.2 of the cell: OCC's error; at 0.8: an invalid solid) fillet validly."""
    edges = top_boundary(cell_solid, sides)
    assert len(edges) == 32
    rounded = cell_solid.fillet(radius, edges)
    check_solid(rounded.wrapped, "fillet")
    assert rounded.Volume() < cell_solid.Volume()


def test_check_solid_catches_the_invalid_fillet_at_a_diagonal_corner(solid):
    rounded = solid.fillet(4.0, top_boundary(solid, ("y0", "x0")))  # OCC reports no error
    with pytest.raises(ValueError, match="fillet: OCC built an invalid solid"):
        check_solid(rounded.wrapped, "fillet")


def test_check_solid_catches_a_volume_that_did_not_change(solid):
    with pytest.raises(ValueError, match=r"shell: the solid's volume is .*, expected"):
        check_solid(solid.wrapped, "shell", volume=0.5 * solid.Volume())
