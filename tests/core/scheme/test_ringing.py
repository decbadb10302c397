"""The recursion's ringing: the exact Bézier bound, TriSpline.overshoot(), the warning."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from trispline_core import RecursionRingingWarning, TriSpline, interpolate
from trispline_core.scheme.ringing import RINGING_THRESHOLD, overshoot, surface_range

from ..conftest import franke, random_axis

ADVICE = 'method="global", smoothing="auto"'


def _franke(n, noise=0.0, seed=0):
    g = np.linspace(0.0, 1.0, n)
    f = franke(g[:, None], g[None, :])
    return g, g, f + noise * np.ptp(f) * np.random.default_rng(seed).standard_normal(f.shape)


def _silent(x, y, z, **options) -> TriSpline:
    """The fit, failing the test on any RecursionRingingWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecursionRingingWarning)
        return TriSpline(x, y, z, **options)


def _sampled_overshoot(s: TriSpline, per_cell: int = 6) -> float:
    m, n = s.cells
    S = s.grid(np.linspace(s.x[0], s.x[-1], per_cell * m + 1), np.linspace(s.y[0], s.y[-1], per_cell * n + 1))
    return max(s.z.min() - S.min(), S.max() - s.z.max(), 0.0) / np.ptp(s.z)


def test_surface_range_is_the_extreme_bezier_ordinates(rng):
    x, y = random_axis(rng, 11, start=-2.0, span=3.0), random_axis(rng, 7, start=1.0, span=0.5)
    z = rng.normal(size=(12, 8))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecursionRingingWarning)
        s = TriSpline(x, y, z)
    b = s.bezier_ordinates()
    lo, hi = surface_range(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    assert lo == pytest.approx(b.min(), rel=1e-13) and hi == pytest.approx(b.max(), rel=1e-13)
    assert s.overshoot() == overshoot(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    assert s.overshoot() == pytest.approx(max(z.min() - b.min(), b.max() - z.max()) / np.ptp(z), rel=1e-12)


@pytest.mark.parametrize("n,noise", [(17, 0.0), (33, 0.0), (33, 0.01), (65, 0.003)])
def test_overshoot_bounds_the_sampled_overshoot_from_above(n, noise):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecursionRingingWarning)
        s = TriSpline(*_franke(n, noise))
    sampled = _sampled_overshoot(s)
    assert sampled <= s.overshoot() <= 3 * sampled + 1e-3


def test_overshoot_is_zero_for_reproduced_polynomials_and_constants():
    x = np.linspace(-1.0, 2.0, 9)
    y = np.linspace(0.0, 1.0, 6)
    X, Y = x[:, None], y[None, :]
    for z in (0 * X + 0 * Y + 3.0, 1 + 2 * X - Y + 0 * Y, (X + 1) ** 2 + Y**2):  # extrema on nodes
        assert _silent(x, y, z).overshoot() <= 1e-12


@pytest.mark.parametrize("n", [33, 65, 129, 257])
def test_silent_on_franke(n):
    s = _silent(*_franke(n))
    assert s.overshoot() < RINGING_THRESHOLD / 5


@pytest.mark.parametrize("case", ["sincos", "sincos-fast", "cubic", "quartic", "gauss", "nonuniform-franke"])
@pytest.mark.parametrize("n", [33, 65, 129])
def test_silent_on_smooth_data(case, n, rng):
    x = np.linspace(0.0, 3.0, n)
    y = np.linspace(-1.0, 1.0, n + 6)
    X, Y = x[:, None], y[None, :]
    z = {
        "sincos": lambda: np.sin(2 * X) * np.cos(3 * Y),
        "sincos-fast": lambda: np.sin(5 * X) * np.cos(6 * Y),
        "cubic": lambda: 1 + X - 2 * Y + X * X * Y - 0.5 * Y**3 + X**3,
        "quartic": lambda: X**4 - Y**4 + X * X * Y * Y,
        "gauss": lambda: np.exp(-4 * ((X - 1.5) ** 2 + Y**2)),
    }.get(case)
    if z is None:  # Franke on a nonuniform grid
        x, y = random_axis(rng, n - 1), random_axis(rng, n + 5)
        z = lambda: franke(x[:, None], y[None, :])
    assert _silent(x, y, z()).overshoot() < RINGING_THRESHOLD


@pytest.mark.parametrize("data", ["franke-65-1%", "franke-33-1%", "franke-129-0.3%", "random-9", "random-40"])
def test_warns_on_ringing_data_and_names_the_remedy(data):
    if data.startswith("franke"):
        _, n, noise = data.split("-")
        x, y, z = _franke(int(n), float(noise.rstrip("%")) / 100)
    else:
        n = int(data.split("-")[1])
        x = y = np.linspace(0.0, 1.0, n)
        z = np.random.default_rng(n).normal(size=(n, n))
    with pytest.warns(RecursionRingingWarning, match=r"method=\"global\", smoothing=\"auto\"") as caught:
        s = TriSpline(x, y, z)
    assert len(caught) == 1
    w = caught[0]
    assert w.filename == __file__  # points at the user's TriSpline(...) call
    assert s.overshoot() > RINGING_THRESHOLD
    assert f"{s.overshoot():.1%}" in str(w.message)
    assert ADVICE in str(w.message)


def test_noisy_franke_65_rings_by_far_more_than_the_threshold():
    with pytest.warns(RecursionRingingWarning):
        s = TriSpline(*_franke(65, 0.01))
    assert s.overshoot() > 5 * RINGING_THRESHOLD  # measured 53 %
    assert _sampled_overshoot(s) > 5 * RINGING_THRESHOLD


def test_the_global_method_does_not_warn_and_overshoot_uses_the_data():
    x, y, z = _franke(17, 0.01)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecursionRingingWarning)
        s, report = interpolate(x, y, z, method="global")
    value = report.overshoot
    assert 0 <= value < 1
    lo, hi = surface_range(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    assert value == pytest.approx(max(z.min() - lo, hi - z.max(), 0) / np.ptp(z), abs=1e-15)
    assert s.overshoot(z) == value


def test_from_parameters_has_an_overshoot_and_does_not_warn():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecursionRingingWarning)
        s = TriSpline(*_franke(33, 0.01))
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecursionRingingWarning)
        t = TriSpline(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    assert t.overshoot() == s.overshoot()


# --------------------------------------------------------------------------- the pruned pass
# ``overshoot`` computes the Bézier ordinates only where a cheap bound says they may leave the
# data's range.  The reference below is the full pass it replaced (every triangle's ten
# ordinates, the same sums in the same order): the numbers must agree bit for bit.

import numba as nb  # noqa: E402

from trispline_core.scheme import ringing as _r  # noqa: E402
from trispline_core.scheme.patches import fill_local_data  # noqa: E402


@nb.njit(cache=False)
def _full_range(x, y, z, sx, sy, sxy, L):
    lo, hi = np.inf, -np.inf
    d = np.empty(10)
    for i in range(x.shape[0] - 1):
        h = x[i + 1] - x[i]
        for j in range(y.shape[0] - 1):
            k = y[j + 1] - y[j]
            for tri in range(2):
                fill_local_data(z, sx, sy, sxy, i, j, h, k, tri, d)
                for r in range(10):
                    b = 0.0
                    for q in range(10):
                        b += L[r, q] * d[q]
                    if b < lo:
                        lo = b
                    if b > hi:
                        hi = b
    return lo, hi


def _old_overshoot(x, y, z, sx, sy, sxy, data=None):
    """``overshoot`` as it was: the extremes of every triangle's ordinates."""
    data = z if data is None else data
    dmin, dmax = float(np.nanmin(data)), float(np.nanmax(data))
    lo, hi = _full_range(*(np.ascontiguousarray(a, dtype=np.float64) for a in (x, y, z, sx, sy, sxy)), _r._ORDINATES)
    excess = max(dmin - float(lo), float(hi) - dmax, 0.0)
    span = dmax - dmin
    if span > 0:
        return excess / span
    return 0.0 if excess <= 1e-12 * max(abs(dmax), 1e-300) else np.inf


def _grids():
    """Recursion fits that ring and that do not, uniform and uneven, tall and wide."""
    rng = np.random.default_rng(7)
    g = np.linspace(0.0, 1.0, 201)
    out = {
        "franke-201": (g, g, franke(g[:, None], g[None, :])),
        "franke-17": _franke(17),
        "franke-33-1%": _franke(33, 0.01),
        "franke-65-0.3%": _franke(65, 0.003),
        "franke-129-1%": _franke(129, 0.01),
    }
    x, y = np.linspace(0, 3, 40), np.linspace(-1, 1, 23)
    out["sin5cos6-17"] = (
        np.linspace(0, 3, 17),
        np.linspace(-1, 1, 17),
        np.sin(5 * np.linspace(0, 3, 17))[:, None] * np.cos(6 * np.linspace(-1, 1, 17))[None, :],
    )
    out["sin-y-plateau"] = (x, y, 0 * x[:, None] + np.sin(np.pi * y / 2)[None, :])  # max along a whole side
    out["cubic"] = (x, y, 1 + x[:, None] - 2 * y[None, :] + x[:, None] ** 3)
    out["constant"] = (x, y, np.full((40, 23), 2.5))
    xu, yu = random_axis(rng, 30, start=-5.0, span=2.0), random_axis(rng, 51, start=1e3, span=7.0)
    out["uneven-franke"] = (xu, yu, 1e4 * franke((xu[:, None] + 5) / 2, (yu[None, :] - 1e3) / 7))
    out["random-12x5"] = (np.linspace(0, 1, 12), np.linspace(0, 2, 5), rng.normal(size=(12, 5)))
    out["random-3x3"] = (np.linspace(0, 1, 3), np.linspace(0, 1, 3), rng.normal(size=(3, 3)))
    out["tall"] = (
        np.linspace(0, 1, 300),
        np.linspace(0, 1, 4),
        franke(np.linspace(0, 1, 300)[:, None], np.linspace(0, 1, 4)[None, :]),
    )
    return out


def _fit(x, y, z):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecursionRingingWarning)
        return TriSpline(x, y, z)


@pytest.mark.parametrize("name", list(_grids()))
def test_overshoot_is_bit_identical_to_the_full_pass(name):
    x, y, z = _grids()[name]
    s = _fit(x, y, z)
    params = (s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    assert overshoot(*params) == _old_overshoot(*params)
    b = s.bezier_ordinates()
    lo, hi = surface_range(*params)
    assert (lo, hi) == _full_range(*params, _r._ORDINATES)  # the full pass, parallel
    assert lo == pytest.approx(b.min(), rel=1e-13, abs=1e-300) and hi == pytest.approx(b.max(), rel=1e-13)
    # other data ranges (the smoothing fits' and the part's use): inside, around, shifted, one-sided
    zmin, zmax = float(np.min(z)), float(np.max(z))
    span = max(zmax - zmin, 1.0)
    for data in (
        [zmin + 0.3 * span, zmax - 0.3 * span],
        [zmin - span, zmax + span],
        [zmin + 0.1 * span, zmax + 1],
        [lo, hi],
        [lo, zmax],
        [zmin, hi],
        [np.nextafter(lo, np.inf), np.nextafter(hi, -np.inf)],
        [zmin, np.nan, zmax],
    ):
        data = np.array(data)
        assert overshoot(*params, data=data) == _old_overshoot(*params, data=data), data


def test_the_pruned_extremes_equal_the_full_ones_beyond_any_thresholds(rng):
    """For thresholds anywhere in the surface's range, the extremes beyond them are the full pass's."""
    s = _fit(*_franke(33, 0.01))
    args = _r._contiguous((s.x, s.y, s.z, s.sx, s.sy, s.sxy))
    lo, hi = _full_range(*args, _r._ORDINATES)
    for q in np.linspace(0.0, 1.0, 41):
        t = lo + q * (hi - lo)
        plo, phi = _r._range_pruned(*args, _r._ORDINATES, t, t, _r._A_B, _r._C, _r._SLACK)
        assert plo == lo and phi == hi  # both extremes lie beyond t (or on it)
        plo, phi = _r._range_pruned(*args, _r._ORDINATES, lo, hi, _r._A_B, _r._C, _r._SLACK)
        assert plo >= lo and phi <= hi


def _cell_ordinate_ranges(s):
    b = s.bezier_ordinates()  # (m, n, 2, 10)
    return b.min(axis=(2, 3)), b.max(axis=(2, 3))


@pytest.mark.parametrize("seed", range(6))
def test_the_cheap_bound_holds_on_every_cell(seed):
    """Every cell whose ordinates leave [tlo, thi] is counted and marked (the bound is a bound);
    a bound made a little too tight is caught by the same check."""
    rng = np.random.default_rng(seed)
    m, n = 9 + seed, 14 - seed
    x, y = random_axis(rng, m - 1, span=rng.uniform(0.01, 100)), random_axis(rng, n - 1, start=-3.0)
    z = rng.normal(size=(m, n)) * 10.0 ** rng.uniform(-3, 3)
    s = _fit(x, y, z)
    args = _r._contiguous((s.x, s.y, s.z, s.sx, s.sy, s.sxy))
    cmin, cmax = _cell_ordinate_ranges(s)
    h, k = np.diff(s.x), np.diff(s.y)
    caught_tight = False
    for q in np.linspace(0.02, 0.98, 25):
        tlo = np.quantile(cmin, q)
        thi = np.quantile(cmax, 1 - q)
        need = (cmin < tlo) | (cmax > thi)
        marks = np.array(
            [
                [
                    _r._cell_may_cross(*args[2:], i, j, h[i], k[j], tlo, thi, _r._A_B, _r._C, _r._SLACK)
                    for j in range(n - 1)
                ]
                for i in range(m - 1)
            ]
        )
        assert marks[need].all()
        counts = _r._rows_to_check(*args, tlo, thi, _r._A_B, _r._C, _r._SLACK)
        assert np.array_equal(counts, marks.sum(axis=1))
        tight = np.array(
            [
                [
                    _r._cell_may_cross(*args[2:], i, j, h[i], k[j], tlo, thi, 0.5 * _r._A_B, 0.0, 0.0)
                    for j in range(n - 1)
                ]
                for i in range(m - 1)
            ]
        )
        caught_tight |= not tight[need].all()
    assert caught_tight  # the check can fail


def test_the_cheap_bound_sends_nan_cells_to_the_exact_pass():
    x = y = np.linspace(0.0, 1.0, 6)
    s = _fit(x, y, np.add.outer(x, y))
    args = list(_r._contiguous((s.x, s.y, s.z, s.sx, s.sy, s.sxy)))
    for a, (i, j) in ((3, (2, 4)), (4, (5, 1)), (5, (3, 3)), (2, (0, 0))):
        bad = [arr.copy() for arr in args]
        bad[a][i, j] = np.nan
        counts = _r._rows_to_check(*bad, -1e300, 1e300, _r._A_B, _r._C, _r._SLACK)
        cell_row = min(i, 4) if a != 5 else i  # sxy[i, j] belongs to cell (i, j) only
        assert counts[cell_row] >= 1
        assert overshoot(*bad) == _old_overshoot(*bad)


@pytest.mark.parametrize("name", list(_grids()))
def test_the_warning_fires_exactly_where_the_full_pass_says(name):
    x, y, z = _grids()[name]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        s, report = interpolate(x, y, z)
    old = _old_overshoot(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    rings = [w for w in caught if issubclass(w.category, RecursionRingingWarning)]
    assert len(rings) == (1 if old > RINGING_THRESHOLD else 0)
    assert report.overshoot == old
    auto, auto_report = interpolate(x, y, z, method="auto") if min(z.shape) >= 3 else (None, None)
    if auto_report is not None:
        assert (auto_report.method == "global") == (old > RINGING_THRESHOLD), auto_report.fallback


_THREADS_SCRIPT = r"""
import threading, warnings
import numba
import numpy as np
from trispline_core import RecursionRingingWarning, interpolate
x = np.linspace(0, 1, 151)
zs = [np.sin(3 * x[:, None]) * np.cos(2 * x[None, :]) + 0.01 * r * np.random.default_rng(r).standard_normal((151, 151))
      for r in range(4)]
warnings.simplefilter("ignore", RecursionRingingWarning)
ref = [interpolate(x, x, z)[1].overshoot for z in zs]
failures = []
start = threading.Barrier(4)
def work(r):
    try:
        start.wait()
        for _ in range(10):
            assert interpolate(x, x, zs[r])[1].overshoot == ref[r]
    except BaseException as exc:
        failures.append(repr(exc))
threads = [threading.Thread(target=work, args=(r,)) for r in range(4)]
for t in threads:
    t.start()
for t in threads:
    t.join()
print(numba.threading_layer(), failures)
assert not failures
"""


def test_four_threads_fit_at_once_under_workqueue():
    """The ringing pass is a parallel kernel: its launches are serialised under workqueue
    (which aborts the process on concurrent launches)."""
    import os
    import subprocess
    import sys

    env = dict(os.environ, NUMBA_THREADING_LAYER="workqueue", NUMBA_NUM_THREADS="2")
    done = subprocess.run([sys.executable, "-c", _THREADS_SCRIPT], env=env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.startswith("workqueue")


def _row_marks(s, tlo, thi, stats=None):
    from trispline_core.scheme.recursion import node_row_stats

    args = _r._contiguous((s.x, s.y, s.z, s.sx, s.sy, s.sxy))
    if stats is None:
        stats = np.empty((5, len(s.x)))
        assert node_row_stats(*args[2:], stats)
    return _r.rows_from_stats(s.x, s.y, stats, tlo, thi), _r._rows_to_check(*args, tlo, thi, _r._A_B, _r._C, _r._SLACK)


@pytest.mark.parametrize("name", list(_grids()))
def test_the_row_bound_from_the_march_statistics_marks_every_row_the_cell_bound_counts(name):
    """The recursion's ringing check visits the rows :func:`rows_from_stats` marks; it must
    mark every row with a cell the cell-by-cell bound counts, at any thresholds."""
    s = _fit(*_grids()[name])
    b = s.bezier_ordinates()
    lo, hi, zmin, zmax = float(b.min()), float(b.max()), float(s.z.min()), float(s.z.max())
    for tlo, thi in [(zmin, zmax), (lo, hi), (0.5 * (zmin + zmax), 0.5 * (zmin + zmax))] + [
        (lo + q * (hi - lo), hi - q * (hi - lo)) for q in (0.01, 0.1, 0.3)
    ]:
        marks, counts = _row_marks(s, tlo, thi)
        assert np.all(marks[counts > 0] == 1), (tlo, thi)


def test_a_row_bound_made_too_tight_misses_rows():
    """The check above can fail: with the derivative statistics halved, rows the cell bound
    counts go unmarked on a ringing fit."""
    s = _fit(*_franke(65, 0.003))
    from trispline_core.scheme.recursion import node_row_stats

    stats = np.empty((5, len(s.x)))
    node_row_stats(*_r._contiguous((s.z, s.sx, s.sy, s.sxy)), stats)
    stats[2:] *= 0.5
    b = s.bezier_ordinates()
    missed = False
    for q in (0.01, 0.05, 0.1, 0.2):
        tlo, thi = b.min() + q * np.ptp(b), b.max() - q * np.ptp(b)
        marks, counts = _row_marks(s, tlo, thi, stats)
        missed |= bool(np.any(marks[counts > 0] == 0))
    assert missed


def _cell_bounds(s):
    """The cheap bound of every cell, as ``_cell_may_cross`` computes it, in numpy: (lo, hi)."""
    z, a, b, c = s.z, s.sx, s.sy, s.sxy
    h, k = np.diff(s.x)[:, None], np.diff(s.y)[None, :]
    corners = lambda v: (v[:-1, :-1], v[:-1, 1:], v[1:, :-1], v[1:, 1:])  # noqa: E731
    fmin = np.minimum.reduce(corners(z))
    fmax = np.maximum.reduce(corners(z))
    e = _r._A_B * np.maximum(h * np.maximum.reduce(np.abs(corners(a))), k * np.maximum.reduce(np.abs(corners(b))))
    e = e + _r._C * np.abs(h * k * c[:-1, :-1])
    e = e + _r._SLACK * (np.maximum(np.abs(fmin), np.abs(fmax)) + e)
    return fmin - e, fmax + e


@pytest.mark.parametrize("name", list(_grids()))
def test_the_row_bound_contains_the_bound_of_each_of_its_cells(name):
    from trispline_core.scheme.recursion import node_row_stats

    s = _fit(*_grids()[name])
    stats = np.empty((5, len(s.x)))
    node_row_stats(*_r._contiguous((s.z, s.sx, s.sy, s.sxy)), stats)
    lo, hi = _r.row_bounds(s.x, s.y, stats)
    clo, chi = _cell_bounds(s)
    assert np.all(lo <= clo.min(axis=1)) and np.all(hi >= chi.max(axis=1))
    b = s.bezier_ordinates()
    assert np.all(lo <= b.min(axis=(1, 2, 3))) and np.all(hi >= b.max(axis=(1, 2, 3)))
