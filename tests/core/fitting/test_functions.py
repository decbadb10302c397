"""The fitting functions (fitting/functions.py): interpolate(method='auto'), the policy fit(), smooth()'s and
TriSpline's own refusals, and where the recursion's warning points."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from trispline_core import RINGING_THRESHOLD, RecursionRingingWarning, TriSpline, fit, interpolate, smooth

from ..conftest import franke


def _franke(n, noise=0.0, seed=0):
    g = np.linspace(0.0, 1.0, n)
    f = franke(g[:, None], g[None, :])
    return g, g, f + noise * np.ptp(f) * np.random.default_rng(seed).standard_normal(f.shape)


def _same_spline(a: TriSpline, b: TriSpline) -> None:
    for name in ("x", "y", "z", "sx", "sy", "sxy"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert a.periodic == b.periodic


def _quiet(function, *args, **options):
    """The fit, failing the test on any RecursionRingingWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecursionRingingWarning)
        return function(*args, **options)


def _recursion(x, y, z):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecursionRingingWarning)
        return interpolate(x, y, z, method="recursion")


# --------------------------------------------------------------------------- interpolate(method='auto')


def test_auto_keeps_the_recursion_where_it_stays_in_range():
    x, y, z = _franke(33)
    s, report = _quiet(interpolate, x, y, z, method="auto")
    ref, ref_report = interpolate(x, y, z, method="recursion")
    _same_spline(s, ref)
    assert report.method == "recursion" and report.fallback == ""
    assert report.overshoot == ref_report.overshoot <= RINGING_THRESHOLD


@pytest.mark.parametrize("n, noise", [(33, 0.01), (65, 0.01), (17, 0.05)])
def test_auto_falls_back_to_the_global_interpolant_where_the_recursion_rings(n, noise):
    x, y, z = _franke(n, noise)
    _, rec = _recursion(x, y, z)
    assert rec.overshoot > RINGING_THRESHOLD  # the recursion rings here
    s, report = _quiet(interpolate, x, y, z, method="auto")  # and 'auto' says so in its report only
    assert report.method == "global" and report.solver == "direct"
    assert report.why.startswith("method='auto': the recursion rang")
    assert f"overshot the data range by {rec.overshoot:.1%}" in report.fallback
    np.testing.assert_allclose(s(x[:, None], y[None, :]), z, rtol=0, atol=1e-12 * np.abs(z).max())  # every node
    np.testing.assert_array_equal(s.z, interpolate(x, y, z, method="global")[0].z)
    _same_spline(s, interpolate(x, y, z, method="global")[0])
    assert report.overshoot < rec.overshoot


def test_auto_takes_the_global_method_for_its_options():
    x, y, z = _franke(17)
    slopes = dict(sx_left=np.zeros(17))
    s, report = _quiet(interpolate, x, y, z, method="auto", slopes=slopes)
    _same_spline(s, interpolate(x, y, z, method="global", slopes=slopes)[0])
    assert report.method == "global" and report.why.startswith("method='auto': options only the global method takes")
    with pytest.raises(ValueError, match=r"`boundary` belongs to the recursion"):
        interpolate(x, y, z, method="auto", slopes=slopes, boundary=lambda X, Y: (X, Y, X))


# --------------------------------------------------------------------------- fit(): the command line's policy


def test_fit_keeps_the_recursion_bit_for_bit_on_smooth_data():
    for x, y, z in (
        _franke(33),
        _franke(65),
        (
            np.linspace(0, 3, 40),
            np.linspace(-1, 1, 31),
            np.sin(2 * np.linspace(0, 3, 40))[:, None] * np.cos(3 * np.linspace(-1, 1, 31))[None, :],
        ),
    ):
        s, report = _quiet(fit, x, y, z)
        ref, ref_report = interpolate(x, y, z, method="recursion")
        _same_spline(s, ref)
        assert report.method == "recursion" and report.fallback == ""
        assert report.why == "method='auto': the recursion stays in the data's range"
        assert report.overshoot == ref_report.overshoot <= RINGING_THRESHOLD


@pytest.mark.parametrize("n, noise", [(33, 0.01), (65, 0.003)])
def test_fit_smooths_noisy_data_with_gcv_and_names_the_overshoot(n, noise):
    x, y, z = _franke(n, noise)
    _, rec = _recursion(x, y, z)
    assert rec.overshoot > RINGING_THRESHOLD
    s, report = _quiet(fit, x, y, z)
    assert report.method == "smoothing" and report.smoothing_by == "gcv" and np.isfinite(report.gcv)
    assert report.smoothing > 0
    assert report.why.startswith("method='auto': the recursion rang")
    assert report.fallback == f"the recursion overshot the data range by {rec.overshoot:.1%}"
    ref, ref_report = smooth(x, y, z)  # exactly smooth(x, y, z)
    _same_spline(s, ref)
    assert report.smoothing == ref_report.smoothing
    f = franke(x[:, None], y[None, :])
    assert np.sqrt(np.mean((s.z - f) ** 2)) < np.sqrt(np.mean((z - f) ** 2))  # closer to the truth


def test_fit_fills_voids_by_smoothing_and_says_so():
    x, y, z = _franke(33)
    z[5:8, 10] = np.nan
    z[20, 20] = np.nan
    s, report = _quiet(fit, x, y, z)
    assert report.method == "smoothing" and report.smoothing_by == "gcv" and report.voids == 4
    assert report.why.startswith("method='auto': 4 voids to fill")
    _same_spline(s, smooth(x, y, z)[0])
    assert np.all(np.isfinite(s.z))
    one = z.copy()
    one[np.isnan(one)] = 0.0
    one[3, 3] = np.nan
    assert fit(x, y, one)[1].why.startswith("method='auto': 1 void to fill")
    masked = np.ma.masked_invalid(z)  # masked entries are voids too
    assert fit(x, y, masked)[1].voids == 4


def test_fit_with_smoothing_or_method_is_the_fitting_function():
    x, y, z = _franke(17, 0.01)
    for method in ("auto", "global"):
        s, report = fit(x, y, z, method=method, smoothing=0.5)
        _same_spline(s, smooth(x, y, z, smoothing=0.5)[0])
        assert report.why.startswith(f"method={method!r} with smoothing") and report.smoothing == 0.5
    w = np.linspace(1, 2, z.size).reshape(z.shape)
    _same_spline(fit(x, y, z, weights=w)[0], smooth(x, y, z, weights=w)[0])  # weights: λ by GCV
    _same_spline(fit(x, y, z, method="global")[0], interpolate(x, y, z, method="global")[0])
    with pytest.warns(RecursionRingingWarning):
        s, report = fit(x, y, z, method="recursion")  # kept, and it warns
    _same_spline(s, _recursion(x, y, z)[0])
    _same_spline(
        fit(x, y, z, slopes=dict(sx_left=np.zeros(17)))[0],
        interpolate(x, y, z, method="global", slopes=dict(sx_left=np.zeros(17)))[0],
    )
    _same_spline(fit(x, y, z, solver="direct")[0], interpolate(x, y, z, method="global", solver="direct")[0])


@pytest.mark.parametrize(
    "options, match",
    [
        (
            dict(method="recursion", smoothing=1.0),
            r"`smoothing` needs method='global' or 'auto'; the recursion interpolates",
        ),
        (
            dict(method="recursion", weights=np.ones((17, 17))),
            r"`weights` needs method='global' or 'auto'; the recursion interpolates",
        ),
        (
            dict(smoothing="auto", boundary=lambda X, Y: (X, Y, X)),
            r"`boundary` and `order` belong to the recursion; the global method and smoothing choose all slopes "
            r"themselves \(prescribe side derivatives with `slopes=` instead\)",
        ),
        (dict(method="global", order="rows"), r"`boundary` and `order` belong to the recursion"),
        (dict(method="auto", slopes=dict(sx_left=np.zeros(17)), order="rows"), r"`boundary` and `order` belong"),
        (dict(method="recursion", slopes=dict(sx_left=np.zeros(17))), r"`slopes` needs method='global'"),
        (dict(method="recursion", periodic=(True, False)), r"`periodic` needs method='global'"),
        (dict(method="recursion", solver="direct"), r"`solver` needs method='global'"),
        (dict(method="spline"), r"unknown `method` 'spline'; choose one of 'auto', 'recursion', 'global'"),
    ],
)
def test_fit_refuses_combinations_that_do_not_go_together(options, match):
    x, y, z = _franke(17)
    with pytest.raises(ValueError, match=match):
        fit(x, y, z, **options)


def test_fit_refuses_to_interpolate_voids_and_names_the_fix():
    x, y, z = _franke(17)
    z[2, 3] = np.nan
    with pytest.raises(
        ValueError,
        match=r"the grid has 1 void \(NaN\) and the recursion needs every node; use "
        r"method='auto' or smooth\(x, y, z\) to fill them",
    ):
        fit(x, y, z, method="recursion")
    z[4, 4] = np.nan
    with pytest.raises(
        ValueError,
        match=r"the grid has 2 voids \(NaN\) and method='global' without smoothing "
        r"interpolates every node; use smoothing='auto' \(or a λ\) to fill them",
    ):
        fit(x, y, z, method="global")
    with pytest.raises(ValueError, match=r"`boundary` and `order` belong to the recursion"):
        fit(x, y, z, order="rows")
    _same_spline(fit(x, y, z, method="global", smoothing="auto")[0], smooth(x, y, z)[0])


def test_fit_says_when_its_fallback_fails_and_how_to_keep_the_recursion():
    x = np.linspace(0, 1, 2)  # one cell: no global fit
    y = np.linspace(0, 1, 9)
    z = np.random.default_rng(3).normal(size=(2, 9))
    _, rec = _recursion(x, y, z)
    assert rec.overshoot > RINGING_THRESHOLD
    with pytest.raises(
        ValueError,
        match=rf"overshoots the data range by {rec.overshoot:.1%} \(it rings\), and the "
        r"fallback smooth\(x, y, z\) failed: .*at least 2 cells.*pass "
        r"method='recursion' to keep the ringing surface",
    ) as info:
        fit(x, y, z)
    assert isinstance(info.value.__cause__, ValueError)
    assert fit(x, y, z, method="recursion")[1].method == "recursion"


def test_fit_validates_its_data_like_the_fitting_functions():
    x, y, _ = _franke(5)
    with pytest.raises(ValueError, match="`z` could not be read as an array"):
        fit(x, y, [[0.0] * 5] * 4 + [[0.0] * 4])
    with pytest.raises(ValueError, match=r"`z` must have shape \(5, 5\)"):
        fit(x, y, np.zeros((5, 4)))
    with pytest.raises(TypeError, match="`z` must be numeric"):
        fit(x, y, "zeros")


# --------------------------------------------------------------------------- smooth() and the shorthand


def test_smooth_needs_a_smoothing_and_names_interpolate():
    x, y, z = _franke(9)
    with pytest.raises(
        ValueError,
        match=r"smooth\(\) needs `smoothing`: a λ >= 0 or 'auto' \(GCV\); to pass "
        r"through every node, use interpolate\(x, y, z\)",
    ):
        smooth(x, y, z, smoothing=None)
    with pytest.raises(TypeError):
        smooth(x, y, z, method="global")  # smooth() has no method


def test_the_shorthand_is_interpolate():
    x, y, z = _franke(17)
    for options in (
        dict(),
        dict(order="rows"),
        dict(method="global"),
        dict(method="global", solver="iterative"),
        dict(method="auto"),
        dict(boundary="auto"),
    ):
        _same_spline(TriSpline(x, y, z, **options), interpolate(x, y, z, **options)[0])
    closed = np.vstack([z[:-1], z[:1]])
    s = TriSpline(x, y, closed, method="global", periodic=(True, False))
    assert s.periodic == (True, False)
    _same_spline(s, interpolate(x, y, closed, method="global", periodic=(True, False))[0])
    for word in ("smoothing", "weights"):
        with pytest.raises(
            TypeError,
            match=rf"TriSpline\(x, y, z\) interpolates and takes no `{word}`; use "
            rf"smooth\(x, y, z, {word}=\.\.\.\) \(it returns the spline and its "
            r"report\)",
        ):
            TriSpline(x, y, z, method="global", **{word: 1.0})


@pytest.mark.parametrize("call", ["TriSpline", "interpolate", "fit", "vector"])
def test_the_ringing_warning_points_at_the_users_call(call):
    x = y = np.linspace(0.0, 1.0, 9)
    z = np.random.default_rng(9).normal(size=(9, 9))
    make = {
        "TriSpline": lambda: TriSpline(x, y, z),
        "interpolate": lambda: interpolate(x, y, z),
        "fit": lambda: fit(x, y, z, method="recursion"),
        "vector": lambda: TriSpline(x, y, np.stack([z, -z], axis=-1)),
    }[call]
    with pytest.warns(RecursionRingingWarning) as caught:
        make()
    assert caught and all(w.filename == __file__ for w in caught), [w.filename for w in caught]
