"""FitReport (fitting/report.py): complete after every fit, each field of its documented type and meaning."""

from __future__ import annotations

import dataclasses
import typing
import warnings

import numpy as np
import pytest

from trispline_core import FitReport, RecursionRingingWarning, TriSpline, fit, interpolate, smooth
from trispline_core.fitting.problem import SLOPE_KEYS

X = np.linspace(0.0, 1.0, 9)
Y = np.linspace(0.0, 2.0, 11)
XG, YG = np.meshgrid(X, Y, indexing="ij")
SMOOTH = np.sin(2 * XG) * YG + 0.3 * XG**3
NOISY = SMOOTH + 0.01 * np.random.default_rng(0).standard_normal(SMOOTH.shape)
VECTOR = np.stack([np.sin(2 * XG) * YG, np.cos(XG + YG), XG * YG**2 + 0.3 * XG**3], axis=-1)
_rng = np.random.default_rng(1)
XU = np.cumsum(np.r_[0.0, _rng.uniform(0.5, 1.5, 8)])  # unevenly spaced: the direct path
YU = np.cumsum(np.r_[0.0, _rng.uniform(0.5, 1.5, 10)])
CLOSED = np.vstack([NOISY[:-1], NOISY[:1]])  # the last row repeats the first
VOIDS = NOISY.copy()
VOIDS[3:5, 6] = np.nan
SLOPES = dict(sx_left=np.zeros(11), sy_bottom=np.ones(9))
RINGING = np.random.default_rng(9).normal(size=(9, 11))  # the recursion rings on it

#: name: (fitting function, data, options, method, solver)
CASES = {
    "recursion": (interpolate, SMOOTH, dict(), "recursion", "recursion"),
    "recursion-rows": (interpolate, SMOOTH, dict(order="rows"), "recursion", "recursion"),
    "global-direct": (interpolate, NOISY, dict(method="global"), "global", "direct"),
    "global-iterative": (interpolate, NOISY, dict(method="global", solver="iterative"), "global", "iterative"),
    "smoothing-local": (smooth, NOISY, dict(smoothing=1.0), "smoothing", "local"),
    "smoothing-local-gcv": (smooth, NOISY, dict(), "smoothing", "local"),
    "smoothing-direct-gcv": (smooth, NOISY, dict(uneven=True), "smoothing", "direct"),
    "smoothing-direct": (smooth, NOISY, dict(uneven=True, smoothing=0.5), "smoothing", "direct"),
    "smoothing-zero": (smooth, NOISY, dict(smoothing=0.0), "global", "direct"),
    "voids": (smooth, VOIDS, dict(smoothing="auto"), "smoothing", "direct"),  # least squares, curvature in voids
    "weights": (
        smooth,
        NOISY,
        dict(smoothing=1.0, weights=np.linspace(0.5, 2, 99).reshape(9, 11)),
        "smoothing",
        "local",
    ),
    "vector-recursion": (interpolate, VECTOR, dict(), "recursion", "recursion"),
    "vector-direct": (interpolate, VECTOR, dict(method="global", solver="direct"), "global", "direct"),
    "vector-iterative": (interpolate, VECTOR, dict(method="global", solver="iterative"), "global", "iterative"),
    "vector-smoothing-local": (smooth, VECTOR, dict(smoothing=1e-2), "smoothing", "local"),
    "vector-smoothing-gcv": (smooth, VECTOR, dict(smoothing="auto", solver="direct"), "smoothing", "direct"),
    "vector-slopes": (
        interpolate,
        VECTOR,
        dict(method="global", slopes=dict(sx_left=np.zeros((11, 3)))),
        "global",
        "direct",
    ),
    "closed": (interpolate, CLOSED, dict(method="global", periodic=(True, False)), "global", "direct"),
    "closed-smoothing": (smooth, CLOSED, dict(smoothing=1.0, periodic=(True, False)), "smoothing", "direct"),
    "slopes-direct": (interpolate, NOISY, dict(method="global", slopes=SLOPES), "global", "direct"),
    "slopes-iterative": (
        interpolate,
        NOISY,
        dict(method="global", slopes=SLOPES, solver="iterative"),
        "global",
        "iterative",
    ),
    "slopes-smoothing": (smooth, NOISY, dict(smoothing=1e-3, slopes=SLOPES), "smoothing", "direct"),
    "auto-recursion": (interpolate, SMOOTH, dict(method="auto"), "recursion", "recursion"),
    "auto-fallback": (interpolate, RINGING, dict(method="auto"), "global", "direct"),
    "fit-recursion": (fit, SMOOTH, dict(), "recursion", "recursion"),
    "fit-smoothing": (fit, RINGING, dict(), "smoothing", "local"),
    "fit-voids": (fit, VOIDS, dict(), "smoothing", "direct"),
}

HINTS = typing.get_type_hints(FitReport)
SIDES = {"left", "right", "bottom", "top"}


def _run(name):
    function, data, options, method, solver = CASES[name]
    options = dict(options)
    x, y = (XU, YU) if options.pop("uneven", False) else (X, Y)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RecursionRingingWarning)
        spline, report = function(x, y, data, **options)
    return spline, report, data, options, method, solver


@pytest.mark.parametrize("name", list(CASES))
def test_every_field_is_there_and_of_its_documented_type(name):
    spline, report, data, options, method, solver = _run(name)
    assert isinstance(report, FitReport)
    names = [f.name for f in dataclasses.fields(FitReport)]
    assert set(names) == set(HINTS) == set(vars(report))
    for field in names:
        value = getattr(report, field)
        assert value is not None, field
        assert isinstance(value, HINTS[field]), (field, type(value))
        assert not isinstance(value, (bool, np.bool_)), field
    assert report.method == method and report.solver == solver
    assert report.method in ("recursion", "global", "smoothing")
    assert report.solver in ("recursion", "direct", "iterative", "local")
    assert report.smoothing_by in ("none", "given", "gcv")
    assert report.why and isinstance(report.summary(), str)
    assert report.method in report.summary() and report.solver in report.summary()


@pytest.mark.parametrize("name", list(CASES))
def test_every_field_means_what_its_documentation_says(name):
    spline, report, data, options, method, solver = _run(name)
    m, n = spline.cells
    values = spline.value_shape
    has_data = np.isfinite(data) if data.ndim == 2 else np.isfinite(data).all(axis=2)
    # λ: 0.0 and 'none' for interpolants, 'given' or 'gcv' otherwise; the GCV score only with GCV
    if method == "smoothing":
        given = options.get("smoothing", "auto")  # smooth() and fit()'s fallback: 'auto'
        assert report.smoothing_by == ("gcv" if given == "auto" else "given")
        if report.smoothing_by == "given":
            assert report.smoothing == given
    else:
        assert report.smoothing == 0.0 and report.smoothing_by == "none"
    assert report.smoothing >= 0
    assert np.isfinite(report.gcv) == (report.smoothing_by == "gcv")
    # residuals: the data less the fit, of the data's shape, NaN at the voids and only there
    assert report.residuals.shape == data.shape
    np.testing.assert_array_equal(np.isnan(report.residuals), np.isnan(data))
    np.testing.assert_array_equal(report.residuals[has_data], (data - spline.z)[has_data])
    r = report.residuals if data.ndim == 2 else np.sqrt(np.sum(report.residuals**2, axis=2))
    r = np.abs(r[has_data & (np.asarray(options.get("weights", 1.0)) > 0)])
    assert report.rms == pytest.approx(np.sqrt(np.mean(r**2)), rel=1e-12, abs=1e-300)
    assert report.max_deviation == pytest.approx(r.max(), rel=1e-12, abs=1e-300)
    if method != "smoothing":  # interpolants: zero (the direct solve's node values to rounding)
        assert report.rms <= report.max_deviation <= 1e-12 * np.nanmax(np.abs(data))
        if solver in ("recursion", "iterative"):
            assert report.max_deviation == 0.0
    else:
        assert 0 < report.rms <= report.max_deviation
    assert report.voids == int((~has_data).sum())
    # overshoot against the data's range (NaN ignored), as the spline computes it
    assert report.overshoot >= 0 and report.overshoot == pytest.approx(spline.overshoot(data), rel=1e-12, abs=1e-15)
    # the solver's numbers: zero where they do not apply
    if solver in ("iterative", "local"):
        assert report.iterations > 0 and 0 < report.residual_norm <= report.tol < 1
    else:
        assert report.iterations == 0 and 0 <= report.residual_norm <= 1e-12 and report.tol == 0.0
    free_c1 = 3 * m if "periodic" in options else 3 * m + 3 * n + 2
    if solver == "recursion":
        assert report.free == 0
    elif method == "global" and "slopes" not in options:
        assert report.free == free_c1
    elif method == "smoothing" and solver == "direct" and "least squares" not in report.why:
        assert report.free == free_c1 + (m + 1) * (n + 1)  # the KKT system: every node value too
    else:
        assert 0 < report.free <= free_c1 + (m + 1) * (n + 1)
    assert report.seconds >= 0
    assert report.order == (options.get("order", "columns") if solver == "recursion" else "")
    # boundary: the node parameters on the bottom and left lines
    assert set(report.boundary) == {"sx_bottom", "sxy_bottom", "sy_left", "sxy_left"}
    for key, value in report.boundary.items():
        assert (
            isinstance(value, np.ndarray) and value.shape == ((m + 1,) if key.endswith("bottom") else (n + 1,)) + values
        ), key
    np.testing.assert_array_equal(report.boundary["sx_bottom"], spline.sx[:, 0])
    np.testing.assert_array_equal(report.boundary["sxy_bottom"], spline.sxy[:, 0])
    np.testing.assert_array_equal(report.boundary["sy_left"], spline.sy[0, :])
    np.testing.assert_array_equal(report.boundary["sxy_left"], spline.sxy[0, :])
    # slopes and seam angles
    slopes = options.get("slopes") or {}
    assert set(report.slopes) == set(slopes) and set(report.slopes) <= set(SLOPE_KEYS)
    for key, value in report.slopes.items():
        np.testing.assert_array_equal(value, slopes[key])
    if slopes and not values:
        assert set(report.seam_angles) == {key.split("_")[1] for key in slopes}
        assert all(isinstance(a, float) and a >= 0 for a in report.seam_angles.values())
    else:
        assert report.seam_angles == {}
    assert set(report.seam_angles) <= SIDES


def test_the_policies_say_why_and_what_fell_back():
    _, report, *_ = _run("recursion")
    assert report.why == "the paper's recursion" and report.fallback == ""
    _, report, *_ = _run("auto-fallback")
    assert report.why.startswith("method='auto': the recursion rang") and "overshot" in report.fallback
    _, report, *_ = _run("fit-smoothing")
    assert report.why.startswith("method='auto': the recursion rang") and "overshot" in report.fallback
    _, report, *_ = _run("fit-voids")
    assert report.why.startswith("method='auto': 2 voids to fill") and report.fallback == ""
    _, report, *_ = _run("fit-recursion")
    assert report.why == "method='auto': the recursion stays in the data's range" and report.fallback == ""
    _, report, *_ = _run("global-iterative")
    assert report.why == "as asked" and report.fallback == ""


def test_the_report_is_frozen_and_the_spline_is_the_evaluator_alone():
    spline, report, *_ = _run("global-direct")
    with pytest.raises(dataclasses.FrozenInstanceError):
        report.method = "recursion"
    assert type(spline) is TriSpline
    same = TriSpline(spline.x, spline.y, spline.z, spline.sx, spline.sy, spline.sxy)
    np.testing.assert_array_equal(same.grid(X, Y), spline.grid(X, Y))
