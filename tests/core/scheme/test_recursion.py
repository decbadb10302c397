"""The recursion: compiled marching vs. the theorem as a plain loop; both orders agree."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import TriSpline
from trispline_core.scheme.recursion import march, march_reference

from ..conftest import random_axis


def _case(rng, m, n, scale=1.0):
    x = random_axis(rng, m, start=rng.uniform(-5, 5), span=rng.uniform(0.5, 3))
    y = random_axis(rng, n, start=rng.uniform(-5, 5), span=rng.uniform(0.5, 3))
    z = scale * rng.normal(size=(m + 1, n + 1))
    b = dict(
        sx_bottom=rng.normal(size=m + 1),
        sxy_bottom=rng.normal(size=m + 1),
        sy_left=rng.normal(size=n + 1),
        sxy_left=rng.normal(size=n + 1),
    )
    b["sxy_left"][0] = b["sxy_bottom"][0]
    return x, y, z, b


@pytest.mark.parametrize("m,n", [(1, 1), (1, 7), (6, 1), (9, 13), (20, 5)])
@pytest.mark.parametrize("order", ["columns", "rows"])
def test_fast_march_matches_reference_loop(rng, m, n, order):
    x, y, z, b = _case(rng, m, n)
    args = (b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"])
    fast = march(x, y, z, *args, order=order)
    ref = march_reference(x, y, z, *args)
    for got, want in zip(fast, ref):
        scale = np.abs(want).max()
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * scale)


def test_marching_orders_give_identical_numbers(rng):
    x, y, z, b = _case(rng, 17, 11)
    by_columns = TriSpline(x, y, z, boundary=b, order="columns")
    by_rows = TriSpline(x, y, z, boundary=b, order="rows")
    for name in ("sx", "sy", "sxy"):
        np.testing.assert_array_equal(getattr(by_columns, name), getattr(by_rows, name))


def test_boundary_data_are_kept(rng):
    x, y, z, b = _case(rng, 5, 4)
    s = TriSpline(x, y, z, boundary=b)
    np.testing.assert_array_equal(s.sx[:, 0], b["sx_bottom"])
    np.testing.assert_array_equal(s.sxy[:, 0], b["sxy_bottom"])
    np.testing.assert_array_equal(s.sy[0, :], b["sy_left"])
    np.testing.assert_array_equal(s.sxy[0, :], b["sxy_left"])


def test_conditions_5_6_7_hold_on_the_parameters(rng):
    """The C¹ conditions of the paper, evaluated on the recursion's output."""
    x, y, z, b = _case(rng, 8, 9)
    s = TriSpline(x, y, z, boundary=b)
    h, k = np.diff(x), np.diff(y)
    sx, sy, t = s.sx, s.sy, s.sxy
    r5 = 2 * (sy[1:-1, :-1] - sy[:-2, :-1]) / h[:-1, None] - t[1:-1, :-1] - t[:-2, :-1]
    r6 = 2 * (sx[:-1, 1:-1] - sx[:-1, :-2]) / k[None, :-1] - t[:-1, :-2] - t[:-1, 1:-1]
    r7 = (
        3 * (z[1:, 1:] - z[:-1, 1:] + z[:-1, :-1] - z[1:, :-1]) / np.outer(h, k)
        + (sx[1:, :-1] - sx[1:, 1:]) / k[None, :]
        + (sy[:-1, 1:] - sy[1:, 1:]) / h[:, None]
        - t[:-1, :-1]
    )
    scale = np.abs(t).max()
    for r in (r5, r6, r7):
        assert np.abs(r).max() <= 1e-11 * scale


def test_marginal_stability_is_real(rng):
    """A twist error on the boundary neither grows nor decays (the paper's weak point)."""
    x = y = np.linspace(0, 1, 65)
    z = np.zeros((65, 65))
    b = dict(sx_bottom=np.zeros(65), sxy_bottom=np.zeros(65), sy_left=np.zeros(65), sxy_left=np.zeros(65))
    b["sxy_bottom"][10] = 1.0
    t = TriSpline(x, y, z, boundary=b).sxy
    # the disturbance is still of order one far away from where it entered
    assert 0.1 < np.abs(t[:, -1]).max() < 10


# --------------------------------------------------------------------------- the saved reference kernel
# The marching kernel as it was before it was fused into one pass per grid line (kept verbatim,
# compiled here without the disk cache): the fast path must give its numbers bit for bit.


def _frozen_march_columns():
    import numba as nb

    @nb.njit(inline="always", error_model="numpy")
    def _twist(z, sxy, i, j, h, k):
        return (
            (3.0 * (z[i, j] - z[i - 1, j] + z[i - 1, j - 1] - z[i, j - 1]) / (h * k) - sxy[i - 1, j - 1])
            - 0.5 * sxy[i - 1, j]
        ) - 0.5 * sxy[i, j - 1]

    @nb.njit(error_model="numpy")
    def march_columns(x, y, z, sx, sy, sxy):
        m = x.shape[0] - 1
        n = y.shape[0] - 1
        for i in range(1, m + 1):
            h = x[i] - x[i - 1]
            for j in range(1, n + 1):
                sxy[i, j] = _twist(z, sxy, i, j, h, y[j] - y[j - 1])
            for j in range(n + 1):
                sy[i, j] = sy[i - 1, j] + 0.5 * h * (sxy[i, j] + sxy[i - 1, j])
            for j in range(1, n + 1):
                sx[i - 1, j] = sx[i - 1, j - 1] + 0.5 * (y[j] - y[j - 1]) * (sxy[i - 1, j] + sxy[i - 1, j - 1])
        for j in range(1, n + 1):
            sx[m, j] = sx[m, j - 1] + 0.5 * (y[j] - y[j - 1]) * (sxy[m, j] + sxy[m, j - 1])

    return march_columns


@pytest.mark.parametrize(
    "m,n,scale", [(1, 1, 1.0), (1, 9, 1e-3), (7, 1, 1e3), (13, 8, 1.0), (120, 97, 1e-6), (40, 300, 1e6)]
)
@pytest.mark.parametrize("order", ["columns", "rows"])
def test_march_is_bit_identical_to_the_saved_reference_kernel(rng, m, n, scale, order):
    from trispline_core.scheme.recursion import _start

    x, y, z, b = _case(rng, m, n, scale)
    args = (b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"])
    want = _start(x, y, *args)
    _frozen_march_columns()(x, y, z, *want)
    got = march(x, y, z, *args, order=order)
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)
        assert np.array_equal(g.view(np.uint64), w.view(np.uint64))  # bits, not just values (±0)


def test_march_reports_non_finite_parameters(rng):
    from trispline_core.scheme.recursion import _march

    x, y, z, b = _case(rng, 6, 5)
    args = (b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"])
    for order in ("columns", "rows"):
        assert _march(x, y, z, *args, order)[3] is True
        for where in [(0, 0), (3, 2), (6, 5), (0, 5), (6, 0)]:
            for bad in (np.inf, -np.inf, np.nan):
                zz = z.copy()
                zz[where] = bad
                assert _march(x, y, zz, *args, order)[3] is False
        huge = np.full_like(z, 1e308)
        huge[::2] *= -1
        assert _march(x, y, huge, *args, order)[3] is False  # overflow inside the march


def test_a_non_finite_fit_still_names_the_array(rng):
    """The kernel's finiteness flag replaces the check's passes, not its message."""
    from trispline_core.fitting import functions as F

    x, y, z, b = _case(rng, 6, 5)
    z = z.copy()
    z[2, 3] = np.nan
    with pytest.raises(ValueError, match=r"\(`z` is not finite\)"):
        F._recursion(x, y, z, b, None, warn=False)
    z = np.where(np.arange(6 + 1)[:, None] % 2, -1.0, 1.0) * np.full((7, 6), 1e308)
    with pytest.raises(ValueError, match=r"\(`sx` is not finite\)|\(`sy` is not finite\)|\(`sxy` is not finite\)"):
        F._recursion(x, y, z, b, None, warn=False)


@pytest.mark.parametrize("m,n", [(1, 1), (1, 7), (6, 1), (9, 13), (40, 300)])
@pytest.mark.parametrize("order", ["columns", "rows"])
def test_the_march_row_statistics_are_the_rows_extremes(rng, m, n, order):
    """The statistics the march folds in (for the ringing check) equal numpy's reductions
    of the finished arrays, row by row, exactly: each is a min, max or largest magnitude."""
    from trispline_core.scheme.recursion import ROW_STATS, _march

    x, y, z, b = _case(rng, m, n, scale=10.0 ** rng.uniform(-3, 3))
    sx, sy, sxy, finite, stats = _march(x, y, z, b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"], order)
    assert finite is True and stats.shape == (len(ROW_STATS), m + 1)
    want = (z.min(axis=1), z.max(axis=1), np.abs(sx).max(axis=1), np.abs(sy).max(axis=1), np.abs(sxy).max(axis=1))
    for name, got, expected in zip(ROW_STATS, stats, want):
        np.testing.assert_array_equal(got, expected, err_msg=name)


def test_the_march_reports_non_finite_boundary_data_in_any_row(rng):
    """A non-finite value in any parameter row, the first and last included, clears the flag
    (the flag comes from the rows' largest magnitudes, found on the floats' bits)."""
    from trispline_core.scheme.recursion import _march

    m, n = 6, 5
    x, y, z, b = _case(rng, m, n)
    for key, size in (("sx_bottom", m + 1), ("sxy_bottom", m + 1), ("sy_left", n + 1), ("sxy_left", n + 1)):
        for where in (0, size // 2, size - 1):
            if (key, where) == ("sxy_bottom", 0):
                continue  # the corner twist is sxy_left[0] (they must agree)
            for bad in (np.inf, -np.inf, np.nan):
                data = {k: v.copy() for k, v in b.items()}
                data[key][where] = bad
                for order in ("columns", "rows"):
                    args = (data["sx_bottom"], data["sxy_bottom"], data["sy_left"], data["sxy_left"])
                    assert _march(x, y, z, *args, order)[3] is False, (key, where, bad, order)
    assert _march(x, y, z, b["sx_bottom"], b["sxy_bottom"], b["sy_left"], b["sxy_left"], "columns")[3] is True
