"""trispline_core.evaluator.geometry: control points, volumes and sampling, checked against the spline itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

from trispline_core import TriSpline, fit, grid_parameters, interpolate
from trispline_core.evaluator.geometry import (
    edge_control_points,
    edge_ordinates,
    enclosed_volume,
    patch_control_points,
    refined_axis,
    solid_volume,
)


def _bernstein(t: np.ndarray) -> np.ndarray:
    """The cubic Bernstein polynomials at ``t``, shape ``t.shape + (4,)``."""
    t = np.asarray(t, dtype=float)[..., None]
    k = np.arange(4)
    return np.array([1, 3, 3, 1]) * t**k * (1 - t) ** (3 - k)


@pytest.fixture
def spline() -> TriSpline:
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.uniform(0.5, 1.5, 6))
    y = np.cumsum(rng.uniform(0.5, 1.5, 5))
    return interpolate(x, y, np.sin(x[:, None]) * np.cos(0.7 * y[None, :]) + 0.1 * x[:, None], method="global")[0]


def test_refined_axis_keeps_every_node_and_cuts_intervals_evenly():
    nodes = np.array([0.0, 0.3, 1.0, 2.5])
    out = refined_axis(nodes, 4)
    assert out.size == 3 * 4 + 1
    np.testing.assert_array_equal(out[::4], nodes)
    np.testing.assert_allclose(np.diff(out).reshape(3, 4), np.repeat(np.diff(nodes)[:, None] / 4, 4, axis=1))
    np.testing.assert_array_equal(refined_axis(nodes, 1), nodes)


@pytest.mark.parametrize("bad, error", [(0, ValueError), (-2, ValueError), (2.0, TypeError), (True, TypeError)])
def test_refined_axis_refuses_bad_samples(bad, error):
    with pytest.raises(error, match="`samples` must be an integer >= 1"):
        refined_axis([0.0, 1.0], bad)


def test_edge_control_points_are_the_spline_along_every_edge(spline):
    horiz, vert, diag = edge_control_points(spline)
    m, n = spline.cells
    t = np.linspace(0, 1, 7)
    b = _bernstein(t)  # (7, 4)
    for poles, shape in ((horiz, (m, n + 1)), (vert, (m + 1, n)), (diag, (m, n))):
        assert poles.shape == shape + (4, 3)
        points = np.einsum("tk,ijkc->ijtc", b, poles)  # (…, 7, 3) along each edge
        values = spline(points[..., 0], points[..., 1], extrapolate=True)  # ends within rounding of the grid
        np.testing.assert_allclose(points[..., 2], values, atol=1e-12)
    # the ends are the nodes; x and y run linearly from node to node
    np.testing.assert_allclose(horiz[:, :, 0, :2], np.stack(np.meshgrid(spline.x[:-1], spline.y, indexing="ij"), -1))
    steps = np.broadcast_to(np.diff(spline.x)[:, None, None] / 3, horiz.shape[:2] + (3,))
    np.testing.assert_allclose(np.diff(horiz[..., 0], axis=-1), steps)


def test_edge_ordinates_of_the_two_triangles_along_an_interior_edge_agree(spline):
    """C⁰: the diagonal's cubic read from triangle I equals it read from triangle II."""
    b = spline.bezier_ordinates()
    _, _, diag = edge_ordinates(b)
    from trispline_core.evaluator.geometry import _EDGE_02  # noqa: PLC0415  (the table under test)

    np.testing.assert_allclose(np.take(b[:, :, 1], _EDGE_02, axis=2), diag, atol=1e-12)


def test_edge_ordinates_carry_vector_values_as_a_last_axis():
    u = np.linspace(0, 1, 4)
    v = np.linspace(0, 1, 3)
    P = np.stack(np.broadcast_arrays(u[:, None], v[None, :], np.add.outer(u**2, v)), axis=-1)
    s = interpolate(u, v, P, method="global")[0]
    hz, vz, dz = edge_ordinates(s.bezier_ordinates())
    assert hz.shape == (3, 3, 4, 3) and vz.shape == (4, 2, 4, 3) and dz.shape == (3, 2, 4, 3)


def test_patch_control_points_evaluate_to_the_spline_on_their_triangles(spline):
    poles = patch_control_points(spline)
    m, n = spline.cells
    assert poles.shape == (m, n, 2, 4, 4, 3)
    rng = np.random.default_rng(0)
    for i, j, tri in ((0, 0, 0), (m - 1, n - 1, 1), (2, 1, 0), (3, 2, 1)):
        a, c = rng.uniform(0, 1, (2, 20))
        u, v = (np.minimum(a, c), np.maximum(a, c)) if tri == 0 else (np.maximum(a, c), np.minimum(a, c))
        point = np.einsum("tp,tq,pqc->tc", _bernstein(u), _bernstein(v), poles[i, j, tri])
        np.testing.assert_allclose(point[:, 2], spline(point[:, 0], point[:, 1], extrapolate=True), atol=1e-12)
        np.testing.assert_allclose(point[:, 0], spline.x[i] + u * (spline.x[i + 1] - spline.x[i]))


def test_solid_volume_of_a_plane_is_its_prism():
    x = np.linspace(0.0, 2.0, 5)
    y = np.linspace(-1.0, 1.0, 4)
    s = TriSpline(x, y, 3 + 0.5 * x[:, None] - 0.25 * y[None, :])
    # mean height 3 + 0.5 * 1 - 0.25 * 0 over an area of 4, base at -1
    assert solid_volume(s, -1.0) == pytest.approx(4 * (3.5 + 1.0), rel=1e-14)
    assert solid_volume(s, -1.0) == s.integral() + 1.0 * 4


def test_solid_volume_refuses_vector_splines_by_the_volume_that_fits():
    u = np.linspace(0, 1, 3)
    P = np.stack(np.broadcast_arrays(u[:, None], u[None, :], 0.0), axis=-1)
    s = interpolate(u, u, P, method="global")[0]
    with pytest.raises(ValueError, match="vector values.*use enclosed_volume"):
        solid_volume(s, 0.0)
    with pytest.raises(TypeError, match="`spline` must be a TriSpline"):
        solid_volume(np.zeros((3, 3)), 0.0)


def _torus(m: int, n: int, R: float = 3.0, r: float = 1.0) -> TriSpline:
    a, b = np.meshgrid(np.linspace(0, 2 * np.pi, m + 1), np.linspace(0, 2 * np.pi, n + 1), indexing="ij")
    P = np.stack([(R + r * np.cos(b)) * np.cos(a), (R + r * np.cos(b)) * np.sin(a), r * np.sin(b)], axis=-1)
    u, v = grid_parameters(P, "uniform")
    return fit(u, v, P, method="global", periodic=(True, True))[0]


def test_enclosed_volume_of_a_torus_converges_to_2_pi_squared_R_r_squared():
    exact = 2 * math.pi**2 * 3.0 * 1.0**2
    coarse, fine = (abs(enclosed_volume(_torus(m, n))) for m, n in ((12, 8), (24, 16)))
    assert abs(fine - exact) < abs(coarse - exact) / 8  # a fourth-order surface: about 16 times closer
    assert abs(fine - exact) < 2e-3 * exact


def test_enclosed_volume_changes_sign_with_the_orientation():
    s = _torus(12, 8)
    flipped = TriSpline(
        s.y,
        s.x,
        np.swapaxes(s.z, 0, 1),
        np.swapaxes(s.sy, 0, 1),
        np.swapaxes(s.sx, 0, 1),
        np.swapaxes(s.sxy, 0, 1),
        periodic=(True, True),
    )
    assert enclosed_volume(flipped) == pytest.approx(-enclosed_volume(s), rel=1e-12)


def test_enclosed_volume_needs_a_closed_vector_spline():
    u = np.linspace(0, 1, 4)
    P = np.stack(np.broadcast_arrays(u[:, None], u[None, :], np.add.outer(u, u)), axis=-1)
    open_sheet = interpolate(u, u, P, method="global")[0]
    with pytest.raises(ValueError, match=r"closed in both directions; this one has periodic=\(False, False\)"):
        enclosed_volume(open_sheet)
    with pytest.raises(ValueError, match="3 components.*solid_volume"):
        enclosed_volume(TriSpline(u, u, np.add.outer(u, u)))
