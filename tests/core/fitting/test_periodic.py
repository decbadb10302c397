"""Closed directions (``periodic=``): C¹ across the seam, the data's repeated row checked,
and the limits of the space said plainly (no C¹ interpolant on a doubly closed grid)."""

import numpy as np
import pytest

from trispline_core import ClosedGridWarning, TriSpline, interpolate, smooth

R, r = 3.0, 1.0


def torus(m, n, du=2 * np.pi, dv=2 * np.pi, jitter=0.3, seed=0):
    rng = np.random.default_rng(seed)
    a, c = np.linspace(0, du, m + 1), np.linspace(0, dv, n + 1)
    a[1:-1] += jitter * rng.uniform(-1, 1, m - 1) * (a[1] - a[0])
    c[1:-1] += jitter * rng.uniform(-1, 1, n - 1) * (c[1] - c[0])
    A, C = np.meshgrid(a, c, indexing="ij")
    P = np.stack([(R + r * np.cos(C)) * np.cos(A), (R + r * np.cos(C)) * np.sin(A), r * np.sin(C)], -1)
    return a, c, P


def _seam_jump(s, along_x: bool) -> float:
    """Largest jump of the cross derivative across the seam, relative to the derivative's size."""
    if along_x:
        t = np.linspace(s.y[0], s.y[-1], 301)
        d0 = s(np.full_like(t, s.x[0]), t, nu=(1, 0))
        d1 = s(np.full_like(t, s.x[-1]), t, nu=(1, 0))
    else:
        t = np.linspace(s.x[0], s.x[-1], 301)
        d0 = s(t, np.full_like(t, s.y[0]), nu=(0, 1))
        d1 = s(t, np.full_like(t, s.y[-1]), nu=(0, 1))
    return float(np.abs(d0 - d1).max() / np.abs(d0).max())


@pytest.mark.parametrize("m, n", [(12, 8), (13, 9)])
def test_closed_along_x_interpolates_and_is_c1_across_the_seam(m, n):
    a, c, P = torus(m, n, dv=np.pi)
    P[-1] = P[0]
    s, _ = interpolate(a, c, P, method="global", periodic=(True, False))
    assert s.periodic == (True, False)
    assert np.abs(s(a[:, None], c[None, :]) - P).max() < 1e-12
    assert _seam_jump(s, True) < 1e-12
    # without closing, the same grid creases at the seam
    t, _ = interpolate(a, c, P, method="global")
    assert _seam_jump(t, True) > 1e-3


def test_closed_along_y_is_the_transpose_of_closed_along_x():
    a, c, P = torus(10, 7, dv=np.pi)
    P[-1] = P[0]
    s, _ = interpolate(a, c, P, method="global", periodic=(True, False))
    t, _ = interpolate(c, a, np.swapaxes(P, 0, 1), method="global", periodic=(False, True))
    assert _seam_jump(t, False) < 1e-12
    q = np.random.default_rng(0).uniform(0, 1, (2, 40))
    xq, yq = a[0] + q[0] * (a[-1] - a[0]), c[0] + q[1] * (c[-1] - c[0])
    np.testing.assert_allclose(t(yq, xq), s(xq, yq), rtol=0, atol=1e-8)  # KKT rounding: ~1e-9


def test_both_closed_interpolates_on_even_nodes_and_smooths_on_uneven_ones():
    a, c, P = torus(24, 18, jitter=0.0)
    P[-1] = P[0]
    P[:, -1] = P[:, 0]
    s, _ = interpolate(a, c, P, method="global", periodic=(True, True))
    assert np.abs(s(a[:, None], c[None, :]) - P).max() < 1e-12
    assert _seam_jump(s, True) < 1e-12 and _seam_jump(s, False) < 1e-12
    a, c, P = torus(24, 18)  # uneven nodes
    P[-1] = P[0]
    P[:, -1] = P[:, 0]
    with pytest.warns(ClosedGridWarning, match=r"no exact C¹ interpolant.*m \+ n − 3 = 39.*largest deviation"):
        s, report = interpolate(a, c, P, method="global", periodic=(True, True))
    _check_closed_least_squares(s, report, a, c, P, (True, True))
    s, _ = smooth(a, c, P, periodic=(True, True), smoothing=1e-6)
    assert _seam_jump(s, True) < 1e-11 and _seam_jump(s, False) < 1e-11
    assert np.abs(s(a[:, None], c[None, :]) - P).max() < 2e-3  # least squares, near the points


def _check_closed_least_squares(s, report, a, c, P, periodic):
    """interpolate()'s answer on a closed grid without a C¹ interpolant: the least-squares fit of
    smooth(smoothing=CLOSED_LEAST_SQUARES_SMOOTHING), exactly C¹ across the seams, its largest
    deviation at the points measured and named in the report (issue 24 item 4)."""
    from trispline_core.fitting.functions import CLOSED_LEAST_SQUARES_SMOOTHING

    assert report.method == "smoothing" and "no exact C¹ interpolant" in report.fallback
    # the cause (ConstraintError.cause) without the solver's own advice, which this fit has followed
    assert "smoothing=1e-6" not in report.fallback and "prescribe fewer slopes" not in report.fallback
    t, _ = smooth(a, c, P, periodic=periodic, smoothing=CLOSED_LEAST_SQUARES_SMOOTHING)
    np.testing.assert_array_equal(s.z, t.z)
    for closed, along_x in zip(periodic, (True, False)):
        if closed:
            assert _seam_jump(s, along_x) < 1e-10
    deviation = np.linalg.norm(s(a[:, None], c[None, :]) - P, axis=-1).max()
    assert deviation == pytest.approx(report.max_deviation, rel=1e-9)
    assert f"largest deviation {report.max_deviation:.3g} at the points" in report.fallback
    assert 0 < deviation < 1e-3 * np.ptp(P.reshape(-1, 3), axis=0).max()  # near the points


def test_functions_constant_along_the_closed_direction_are_reproduced():
    x = np.linspace(0, 1, 9)
    y = np.linspace(-1, 2, 7)
    z = np.broadcast_to(1 + 2 * y - 0.5 * y**2, (9, 7)).copy()
    s, _ = interpolate(x, y, z, method="global", periodic=(True, False))
    xq, yq = np.meshgrid(np.linspace(0, 1, 17), np.linspace(-1, 2, 13), indexing="ij")
    np.testing.assert_allclose(s(xq, yq), 1 + 2 * yq - 0.5 * yq**2, rtol=0, atol=1e-12)


def test_closed_data_errors_name_the_fix():
    x = np.linspace(0, 1, 6)
    y = np.linspace(0, 1, 5)
    z = np.cos(2 * np.pi * x)[:, None] + y[None, :]
    bad = z.copy()
    bad[-1, 2] += 0.1
    with pytest.raises(
        ValueError,
        match=r"periodic along x needs the last node row to repeat the first.*"
        r"z\[-1, 2\]",
    ):
        interpolate(x, y, bad, method="global", periodic=(True, False))
    with pytest.raises(ValueError, match="periodic.*needs method='global'"):
        interpolate(x, y, z, periodic=(True, False))
    with pytest.raises(ValueError, match="periodic.*needs method='global'"):
        TriSpline(x, y, z, periodic=(True, False))  # the shorthand of interpolate()
    with pytest.raises(ValueError, match="a pair of bools"):
        interpolate(x, y, z, method="global", periodic=(1, 0))
    with pytest.raises(ValueError, match="at least 3 cells; `y` has 2"):
        interpolate(x, y[::2], z[:, ::2], method="global", periodic=(False, True))
    with pytest.raises(ValueError, match=r"'sx_left' names a side that the closed direction turns into a seam"):
        interpolate(x, y, z, method="global", periodic=(True, False), slopes=dict(sx_left=np.zeros(5)))
    with pytest.raises(ValueError, match="solved directly"):
        interpolate(x, y, z, method="global", periodic=(True, False), solver="iterative")


def test_closed_smoothing_counts_the_repeated_row_once():
    """A repeated row that counted twice would pull the fit towards the seam's data."""
    rng = np.random.default_rng(4)
    x = np.linspace(0, 1, 13)
    y = np.linspace(0, 1, 9)
    z = np.cos(2 * np.pi * x)[:, None] * (1 + y[None, :]) + 0.1 * rng.standard_normal((13, 9))
    z[-1] = z[0]
    s, _ = smooth(x, y, z, periodic=(True, False), smoothing=1.0)
    # shifting the seam by whole cells gives the same fit, shifted
    k = 5
    x2 = x.copy()
    z2 = np.vstack([z[k:-1], z[: k + 1]])
    t, _ = smooth(x2, y, z2, periodic=(True, False), smoothing=1.0)
    np.testing.assert_allclose(t.z[:-1], np.vstack([s.z[k:-1], s.z[:k]]), rtol=0, atol=1e-9)


@pytest.mark.parametrize("m, n", [(6, 4), (7, 5), (8, 6)])
def test_doubly_closed_c1_conditions_constrain_the_values_on_uneven_nodes_only(m, n):
    """The rank argument quoted in the refusal: for closed data z, rank [A_z A_s] − rank A_s is
    0 on even nodes (any closed data interpolate) and m + n − 3 on uneven ones; 0 closed once."""

    from trispline_core.fitting.energy import Layout, c1_rows, seam_rows, twist_map

    def deficit(xa, ya, periodic):
        lay = Layout(xa, ya, periodic)
        N = lay.N
        P = seam_rows(lay).toarray()
        moving = np.abs(P[:, N:]).sum(axis=1) > 0  # leave out z's identity rows: closed data
        A = np.vstack([(c1_rows(lay) @ twist_map(lay)).toarray(), P[moving]])
        I, J = np.meshgrid(np.arange(m + 1), np.arange(n + 1), indexing="ij")
        canon = ((I % m if periodic[0] else I) * (n + 1) + (J % n if periodic[1] else J)).ravel()
        first = np.unique(canon)
        Z = np.zeros((N, first.size))
        Z[np.arange(N), np.searchsorted(first, canon)] = 1.0
        return np.linalg.matrix_rank(np.hstack([A[:, :N] @ Z, A[:, N:]])) - np.linalg.matrix_rank(A[:, N:])

    rng = np.random.default_rng(1)
    xj = np.cumsum(np.r_[0, rng.uniform(0.5, 1.5, m)])
    yj = np.cumsum(np.r_[0, rng.uniform(0.5, 1.5, n)])
    assert deficit(np.arange(m + 1.0), 0.7 * np.arange(n + 1.0), (True, True)) == 0
    assert deficit(xj, yj, (True, True)) == m + n - 3
    assert deficit(xj, yj, (True, False)) == 0


def test_a_void_in_the_first_copy_of_the_repeated_row_takes_the_last_copy():
    x = np.linspace(0, 1, 9)
    y = np.linspace(0, 1, 6)
    z = np.cos(2 * np.pi * x)[:, None] + y[None, :] ** 2
    holed = z.copy()
    holed[0, 3] = np.nan  # the other copy, holed[-1, 3], is there
    s, _ = smooth(x, y, holed, periodic=(True, False), smoothing=1e-4)
    t, _ = smooth(x, y, z, periodic=(True, False), smoothing=1e-4)
    np.testing.assert_allclose(s.z, t.z, rtol=0, atol=1e-12)


def test_closing_is_checked_per_component_of_vector_data():
    a, c, P = torus(8, 5, dv=np.pi)
    P[-1] = P[0]
    Q = np.stack([P[..., 0], 1e-3 * P[..., 1], 1e7 + 0 * P[..., 2]], axis=-1)
    Q[-1, :, 1] += 1e-3  # 100 % of the small component
    with pytest.raises(ValueError, match="last node row to repeat the first"):
        interpolate(a, c, Q, method="global", periodic=(True, False))


def test_a_closed_grid_without_a_usable_interpolant_is_fitted_in_least_squares_and_says_so():
    """8 cells around, 11 along, chord parameters: the closed C¹ conditions come near a resonance
    (a dense least-squares solve misses them by 5.6e-6); before, the fit returned a seam jump of 1.7e-5."""
    from trispline_core import grid_parameters

    th = np.linspace(0, 2 * np.pi, 9)
    zz = np.linspace(0, 2, 12)
    T, ZZ = np.meshgrid(th, zz, indexing="ij")
    r = 1 + 0.4 * np.cos(T) + 0.2 * np.sin(2 * T)
    P = np.stack([r * np.cos(T) * (1 + 0.2 * ZZ), r * np.sin(T), ZZ + 0.1 * np.sin(T)], -1)
    P[-1] = P[0]
    u, v = grid_parameters(P)
    with pytest.warns(ClosedGridWarning, match="C¹ conditions are missed by .* largest deviation"):
        s, report = interpolate(u, v, P, method="global", periodic=(True, False))
    _check_closed_least_squares(s, report, u, v, P, (True, False))
    s, _ = smooth(u, v, P, periodic=(True, False), smoothing=1e-6)
    assert _seam_jump(s, True) < 1e-10
