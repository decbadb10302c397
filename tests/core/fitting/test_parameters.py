"""grid_parameters: the averaged chord-length family, its invariances and its errors."""

import numpy as np
import pytest

from trispline_core import grid_parameters


def _sheet(m=6, n=4, seed=0):
    rng = np.random.default_rng(seed)
    a = np.cumsum(rng.uniform(0.5, 2, m + 1))
    b = np.cumsum(rng.uniform(0.5, 2, n + 1))
    A, B = np.meshgrid(a, b, indexing="ij")
    return np.stack([A, B, 0.1 * A * B], axis=-1)


def test_chord_length_of_a_straight_line_is_its_arc_length():
    s = np.array([0.0, 1.0, 1.5, 4.0])
    P = np.stack(np.broadcast_arrays(s[:, None], np.array([0.0, 2.0, 3.0])[None, :], 0.0), axis=-1)
    u, v = grid_parameters(P)
    np.testing.assert_allclose(u, s / 4.0)
    np.testing.assert_allclose(v, [0, 2 / 3, 1])
    uc, _ = grid_parameters(P, "centripetal")
    steps = np.sqrt(np.diff(s))
    np.testing.assert_allclose(uc, np.r_[0, np.cumsum(steps)] / steps.sum())
    uu, vu = grid_parameters(P, "uniform")
    np.testing.assert_allclose(uu, np.linspace(0, 1, 4))


@pytest.mark.parametrize("kind", ["chord", "centripetal", "uniform"])
def test_parameters_ignore_scale_rotation_and_translation(kind):
    P = _sheet()
    q, _ = np.linalg.qr(np.random.default_rng(1).standard_normal((3, 3)))
    u, v = grid_parameters(P, kind)
    u2, v2 = grid_parameters(7.5 * P @ q.T + [1, -2, 3], kind)
    np.testing.assert_allclose(u2, u, atol=1e-14)
    np.testing.assert_allclose(v2, v, atol=1e-14)
    assert u[0] == 0 and u[-1] == 1 and np.all(np.diff(u) > 0) and np.all(np.diff(v) > 0)


def test_coincident_points_are_named_and_a_pole_is_left_out():
    P = _sheet()
    bad = P.copy()
    bad[3, 2] = bad[2, 2]
    with pytest.raises(ValueError, match=r"`points\[2, 2\]` and `points\[3, 2\]` coincide"):
        grid_parameters(bad)
    pole = P.copy()
    pole[:, 0] = pole[0, 0]  # column 0 collapses to one point: no u there
    u, _ = grid_parameters(pole)
    u_rest, _ = grid_parameters(P[:, 1:])
    np.testing.assert_allclose(u, u_rest)
    with pytest.raises(ValueError, match="must have shape"):
        grid_parameters(P[..., 0])
    with pytest.raises(ValueError, match="unknown `kind`"):
        grid_parameters(P, "chordal")
