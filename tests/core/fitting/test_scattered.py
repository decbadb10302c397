"""Scattered points to the C¹ spline: smooth_scattered, approximate_scattered, dask."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import approximate_scattered, smooth_scattered

RNG = np.random.default_rng(11)
XP, YP = RNG.uniform(0, 2, 3000), RNG.uniform(-1, 1, 3000)


def quadratic(x, y):
    return 0.5 - x + 2 * y + 0.3 * x * x - 0.7 * x * y + 1.1 * y * y


def smooth_field(x, y):
    return np.sin(2 * x) * np.cos(3 * y)


@pytest.mark.parametrize("knots", [None, (7, 5), (np.r_[0, 0.3, 1.1, 2.0], np.r_[-1, -0.2, 0.4, 1.0])])
def test_quadratics_are_reproduced(knots):
    s, report = smooth_scattered(XP, YP, quadratic(XP, YP), smoothing=1.0, knots=knots)
    # inside the spline's grid: given knots span [0, 2]×[-1, 1], the chosen ones the points' box
    low, high = [max(XP.min(), s.x[0]), max(YP.min(), s.y[0])], [min(XP.max(), s.x[-1]), min(YP.max(), s.y[-1])]
    xq, yq = np.random.default_rng(3).uniform(low, high, (500, 2)).T
    assert np.abs(s(xq, yq) - quadratic(xq, yq)).max() < 1e-10
    assert report.max_deviation < 1e-10 and report.residuals.shape == (3000,)


def test_smooth_field_with_noise_is_recovered_and_the_report_is_at_the_points():
    z = smooth_field(XP, YP) + 0.01 * RNG.standard_normal(XP.size)
    s, report = smooth_scattered(XP, YP, z)
    xq, yq = RNG.uniform([0.1, -0.9], [1.9, 0.9], (500, 2)).T
    assert np.sqrt(np.mean((s(xq, yq) - smooth_field(xq, yq)) ** 2)) < 0.006
    assert report.smoothing_by == "gcv" and report.method == "smoothing"
    r = z - s(XP, YP)
    assert report.rms == pytest.approx(float(np.sqrt(np.mean(r**2))), rel=1e-9)
    assert report.max_deviation == pytest.approx(float(np.abs(r).max()), rel=1e-9)
    np.testing.assert_allclose(report.residuals, r, rtol=0, atol=1e-12)


def test_point_order_and_units_change_nothing_but_the_scale():
    z = smooth_field(XP, YP) + 0.01 * RNG.standard_normal(XP.size)
    a, ra = smooth_scattered(XP, YP, z, knots=(12, 10))
    order = RNG.permutation(XP.size)
    b, rb = smooth_scattered(XP[order], YP[order], z[order], knots=(12, 10))
    np.testing.assert_allclose(b.z, a.z, rtol=0, atol=1e-11)
    assert rb.smoothing == pytest.approx(ra.smoothing, rel=1e-6)
    c, rc = smooth_scattered(1e3 * XP, 1e-3 * YP, 25.0 * z, knots=(12, 10))
    assert rc.smoothing == pytest.approx(ra.smoothing, rel=1e-6)
    np.testing.assert_allclose(c.z, 25.0 * a.z, rtol=1e-8, atol=1e-9)


def test_weights_scale_free_and_zero_weight_is_no_point():
    z = smooth_field(XP, YP) + 0.01 * RNG.standard_normal(XP.size)
    w = RNG.uniform(0.5, 2.0, XP.size)
    a, _ = smooth_scattered(XP, YP, z, weights=w, smoothing=0.01, knots=(10, 10))
    b, _ = smooth_scattered(XP, YP, z, weights=3.0 * w, smoothing=0.01, knots=(10, 10))
    np.testing.assert_allclose(b.z, a.z, rtol=1e-10, atol=1e-12)
    w0 = w.copy()
    w0[:500] = 0.0
    c, rc = smooth_scattered(XP, YP, z, weights=w0, smoothing=0.01, knots=(10, 10))
    zn = z.copy()
    zn[:500] = np.nan  # NaN in z: a point without data, the same thing
    d, rd = smooth_scattered(XP, YP, zn, weights=w, smoothing=0.01, knots=(10, 10))
    np.testing.assert_allclose(c.z, d.z, rtol=1e-10, atol=1e-12)
    assert np.isnan(rd.residuals[:500]).all() and np.isfinite(rd.residuals[500:]).all()


def test_empty_cells_are_filled_smoothly():
    keep = (XP - 1.0) ** 2 + YP**2 > 0.4**2  # a round hole without points
    x, y = XP[keep], YP[keep]
    s, _ = smooth_scattered(x, y, smooth_field(x, y), knots=(20, 20), smoothing=1e-4)
    t = np.linspace(0, 2 * np.pi, 50)
    for r in (0.1, 0.25):
        xq, yq = 1.0 + r * np.cos(t), r * np.sin(t)
        assert np.abs(s(xq, yq) - smooth_field(xq, yq)).max() < 0.05
    assert np.all(np.isfinite(s.z))


def test_vector_values_are_fitted_per_component():
    z = np.stack([smooth_field(XP, YP), quadratic(XP, YP), XP * YP], axis=1)
    s, report = smooth_scattered(XP, YP, z, smoothing=0.05, knots=(9, 8))
    for c in range(3):
        t, _ = smooth_scattered(XP, YP, z[:, c], smoothing=0.05, knots=(9, 8))
        np.testing.assert_allclose(s.z[..., c], t.z, rtol=0, atol=1e-11)
    assert s.value_shape == (3,) and report.residuals.shape == (3000, 3)


def test_the_tolerance_is_met_at_every_point():
    z = smooth_field(XP, YP)
    s, report = approximate_scattered(XP, YP, z, max_deviation=2e-3)
    assert np.abs(s(XP, YP) - z).max() <= 2e-3
    assert report.max_deviation <= 2e-3 and "the coarsest evenly spaced spline grid" in report.why
    coarser = smooth_scattered(XP, YP, z, knots=(max(2, s.cells[0] - 2), max(2, s.cells[1] - 2)), smoothing=1e-6)[1]
    assert coarser.max_deviation > 2e-3 * 0.9  # and the grid is about the coarsest that does


def test_an_unreachable_tolerance_names_what_is_reachable_and_that_works():
    z = smooth_field(XP, YP) + 0.01 * RNG.standard_normal(XP.size)
    with pytest.raises(ValueError, match=r"choose a tolerance at or above that") as info:
        approximate_scattered(XP, YP, z, rms=1e-4, max_cells=64)
    reached = float(str(info.value).split("RMS ")[-1].split(" ")[0])
    s, report = approximate_scattered(XP, YP, z, rms=reached, max_cells=64)  # the advice works
    assert report.rms <= reached


@pytest.mark.parametrize(
    "args, match",
    [
        ((np.r_[0.0, np.nan, 1.0], np.zeros(3), np.zeros(3)), r"`x` must be finite; x\[1\] = nan"),
        ((np.zeros(3), np.zeros(4), np.zeros(3)), r"`y` must have shape \(3,\)"),
        ((np.linspace(0, 1, 50), np.linspace(0, 1, 50), np.zeros(50)), r"span no area|do not determine a quadratic"),
        (
            (np.r_[0.0, 1.0, 0.0, 1.0, 0.5], np.r_[0.0, 0.0, 1.0, 1.0, 0.5], np.zeros(5)),
            r"do not determine a quadratic",
        ),
    ],
)
def test_bad_points_are_refused_by_name(args, match):
    with pytest.raises(ValueError, match=match):
        smooth_scattered(*args, smoothing=0.1, knots=(3, 3))


def test_dask_arrays_give_the_in_memory_fit():
    da = pytest.importorskip("dask.array")
    z = smooth_field(XP, YP) + 0.01 * RNG.standard_normal(XP.size)
    a, ra = smooth_scattered(XP, YP, z, smoothing=0.02, knots=(15, 12))
    chunks = 700  # five chunks, the last one short
    b, rb = smooth_scattered(
        da.from_array(XP, chunks=chunks),
        da.from_array(YP, chunks=chunks),
        da.from_array(z, chunks=chunks),
        smoothing=0.02,
        knots=(15, 12),
    )
    for name in ("z", "sx", "sy", "sxy"):
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-12, atol=1e-12)
    assert rb.rms == pytest.approx(ra.rms, rel=1e-12) and rb.max_deviation == pytest.approx(ra.max_deviation)
    np.testing.assert_allclose(np.asarray(rb.residuals), ra.residuals, rtol=0, atol=1e-12)


def test_nan_values_on_a_grid_whose_lambda_comes_from_tiles():
    """Points with NaN values weigh nothing, also when GCV runs on tiles of a big spline grid (which
    once called the tiles' λ as the voids' refill model and raised TypeError): the same fit as
    without those points."""
    rng = np.random.default_rng(0)
    x, y = rng.uniform(0, 1, 20000), rng.uniform(0, 1, 20000)
    z = np.sin(3 * x) * np.cos(2 * y)
    z[:50] = np.nan
    s, report = smooth_scattered(x, y, z, knots=(200, 200))
    assert "tiles" in report.why
    plain, _ = smooth_scattered(x[50:], y[50:], z[50:], knots=(200, 200))
    assert np.array_equal(s.z, plain.z)


def test_approximate_scattered_fills_a_gap_within_the_data_range_by_default():
    """A disc without points: at λ = 1e-6 the fill spans −1.18…1.70 for data in −0.43…0.48 (the
    fit's noise beside the gap carried across it); the default takes 1e-3 on grids with such gaps."""
    from scipy.interpolate import RegularGridInterpolator

    g = np.linspace(0, 1, 121)
    rng = np.random.default_rng(0)
    field = np.fft.ifft2(
        np.where(
            (f := np.hypot(*np.meshgrid(np.fft.fftfreq(121), np.fft.fftfreq(121), indexing="ij"))) > 0,
            1.0 / np.maximum(f, 1e-12) ** 1.2,
            0.0,
        )
        * np.exp(2j * np.pi * rng.uniform(size=(121, 121)))
    ).real
    sample = RegularGridInterpolator((g, g), field / np.ptp(field))
    x, y = rng.uniform(0, 1, (2, 20000))
    keep = np.hypot(x - 0.5, y - 0.45) > 0.15
    x, y = x[keep], y[keep]
    z = sample(np.c_[x, y])
    s, report = approximate_scattered(x, y, z, rms=0.03)
    assert report.rms <= 0.03 and "λ = 0.001 (the default where the data leave gaps" in report.why
    span = np.ptp(z)
    v = s.grid(g, g, extrapolate=True)
    assert z.min() - 0.1 * span < v.min() and v.max() < z.max() + 0.1 * span
    old, _ = approximate_scattered(x, y, z, rms=0.03, smoothing=1e-6)
    assert np.ptp(old.grid(g, g, extrapolate=True)) > 2 * span  # what the default guards against
