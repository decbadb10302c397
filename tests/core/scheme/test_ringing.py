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
    for z in (0 * X + 0 * Y + 3.0, 1 + 2 * X - Y + 0 * Y, (X + 1) ** 2 + Y ** 2):   # extrema on nodes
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
    z = {"sincos": lambda: np.sin(2 * X) * np.cos(3 * Y),
         "sincos-fast": lambda: np.sin(5 * X) * np.cos(6 * Y),
         "cubic": lambda: 1 + X - 2 * Y + X * X * Y - 0.5 * Y ** 3 + X ** 3,
         "quartic": lambda: X ** 4 - Y ** 4 + X * X * Y * Y,
         "gauss": lambda: np.exp(-4 * ((X - 1.5) ** 2 + Y ** 2))}.get(case)
    if z is None:                                    # Franke on a nonuniform grid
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
    assert w.filename == __file__                   # points at the user's TriSpline(...) call
    assert s.overshoot() > RINGING_THRESHOLD
    assert f"{s.overshoot():.1%}" in str(w.message)
    assert ADVICE in str(w.message)


def test_noisy_franke_65_rings_by_far_more_than_the_threshold():
    with pytest.warns(RecursionRingingWarning):
        s = TriSpline(*_franke(65, 0.01))
    assert s.overshoot() > 5 * RINGING_THRESHOLD          # measured 53 %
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
