"""surface='auto': exact up to AUTO_EXACT_FACES faces, B-spline beyond, never a surface that is refused."""

import numpy as np
import pytest
from trispline_cad import brep

from trispline_core import TriSpline


def _spline(cells=6):
    x = np.linspace(0, 10, cells + 1)
    y = np.linspace(0, 8, cells + 1)
    return TriSpline(x, y, 2 + np.sin(x[:, None] / 3) * np.cos(y[None, :] / 4))


def test_auto_is_exact_up_to_the_threshold_and_bspline_beyond(monkeypatch):
    s = _spline(6)  # 72 faces
    assert brep.choose_surface(s) == ("exact", "72 faces <= 5000")
    assert brep.choose_surface(s, "bspline")[0] == "bspline"
    monkeypatch.setattr(brep, "AUTO_EXACT_FACES", 71)
    surface, why = brep.choose_surface(s)
    assert surface == "bspline" and "72 exact faces would be more than 71" in why
    shape = brep.make_brep(s, 0.0)  # the default surface is 'auto'
    assert shape.deviation is not None and shape.deviation <= brep.DEFAULT_TOLERANCE


def test_auto_never_picks_an_exact_b_rep_that_would_be_refused(monkeypatch):
    monkeypatch.setattr(brep.exact, "MAX_EXACT_FACES", 50)
    surface, why = brep.choose_surface(_spline(6))
    assert surface == "bspline" and "more than 50" in why


def test_unknown_surface_lists_auto():
    with pytest.raises(ValueError, match="choose one of 'auto', 'exact', 'bspline'"):
        brep.choose_surface(_spline(), "mesh")
