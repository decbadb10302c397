"""Every bad input raises ValueError/TypeError naming the argument."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import TriSpline, fit, interpolate, smooth

X = np.linspace(0, 1, 4)
Y = np.linspace(0, 2, 3)
Z = np.zeros((4, 3))


def _boundary(**changes):
    b = dict(sx_bottom=np.zeros(4), sxy_bottom=np.zeros(4), sy_left=np.zeros(3), sxy_left=np.zeros(3))
    b.update(changes)
    return b


@pytest.mark.parametrize(
    "x,match",
    [
        ([0, 0.5, 0.5, 1], r"`x` must be strictly increasing; x\[2\] = 0.5 is not greater than x\[1\] = 0.5"),
        ([0, 0.6, 0.5, 1], r"`x` must be strictly increasing; x\[2\]"),
        ([1, 0.6, 0.5, 0], r"`x` must be strictly increasing"),
        ([0, np.nan, 0.5, 1], r"`x` must be finite; x\[1\] = nan"),
        ([0, 0.2, 0.5, np.inf], r"`x` must be finite; x\[3\] = inf"),
        ([[0, 1], [2, 3]], r"`x` must be 1-D"),
        ([0.0], r"`x` needs at least 2 nodes"),
        (5.0, r"`x` must be 1-D"),
        ([1e5, 1e5 + 1e-10, 1e5 + 2, 1e5 + 3], r"`x` has nodes too close to tell apart"),
    ],
)
def test_bad_x(x, match):
    z = np.zeros((np.size(x) if np.ndim(x) == 1 else 4, 3))
    with pytest.raises(ValueError, match=match):
        TriSpline(x, Y, z)


def test_bad_y_is_named():
    with pytest.raises(ValueError, match=r"`y` must be strictly increasing; y\[1\]"):
        TriSpline(X, [0, 0, 1], Z)


def test_non_numeric_axes_and_values():
    with pytest.raises(TypeError, match="`x` must be numeric"):
        TriSpline(["a", "b", "c", "d"], Y, Z)
    with pytest.raises(TypeError, match="`z` must be numeric"):
        TriSpline(X, Y, np.array([["a"] * 3] * 4))
    with pytest.raises(TypeError, match="`z` must be numeric"):
        TriSpline(X, Y, np.array([[object()] * 3] * 4, dtype=object))
    with pytest.raises(TypeError, match="`z` must be real"):
        TriSpline(X, Y, Z + 1j)
    with pytest.raises(TypeError, match="`z` must be numeric"):
        TriSpline(X, Y, "zeros")


@pytest.mark.parametrize(
    "z,match",
    [
        (np.zeros((3, 4)), r"`z` must have shape \(4, 3\), got \(3, 4\) \(it looks transposed"),
        (np.zeros((4, 4)), r"`z` must have shape \(4, 3\), got \(4, 4\)$"),
        (np.zeros(12), r"`z` must have shape \(4, 3\), got \(12,\)"),
        (np.where(np.eye(4, 3) > 0, np.nan, 0.0), r"`z` must be finite; z\[0, 0\] = nan"),
        (np.pad(np.zeros((4, 2)), ((0, 0), (0, 1)), constant_values=np.inf), r"`z` must be finite; z\[0, 2\] = inf"),
    ],
)
def test_bad_z(z, match):
    with pytest.raises(ValueError, match=match):
        TriSpline(X, Y, z)


def test_ragged_z():
    with pytest.raises(ValueError, match="`z` could not be read as an array"):
        TriSpline(X, Y, [[0, 0, 0], [0, 0], [0, 0, 0], [0, 0, 0]])


@pytest.mark.parametrize(
    "boundary,exc,match",
    [
        ("natural", ValueError, r"unknown `boundary` 'natural'; give 'auto'"),
        (42, TypeError, r"`boundary` must be 'auto', a mapping or a callable, got int"),
        ({k: v for k, v in _boundary().items() if k != "sy_left"}, ValueError, r"missing sy_left"),
        (dict(_boundary(), extra=np.zeros(3)), ValueError, r"unexpected extra"),
        (_boundary(sx_bottom=np.zeros(5)), ValueError, r"`boundary\['sx_bottom'\]` must have shape \(4,\), got \(5,\)"),
        (_boundary(sxy_left=np.zeros((3, 1))), ValueError, r"`boundary\['sxy_left'\]` must have shape \(3,\)"),
        (_boundary(sxy_left=np.array([1.0, 0, 0])), ValueError, r"the corner twists must agree"),
        (_boundary(sy_left=np.array([0, np.nan, 0])), ValueError, r"`boundary\['sy_left'\]` must be finite"),
        (_boundary(sx_bottom=["a"] * 4), TypeError, r"`boundary\['sx_bottom'\]` must be numeric"),
        (lambda X, Y: (X, Y), TypeError, r"must return a tuple \(fx, fy, fxy\)"),
        (lambda X, Y: 1 / 0, ValueError, r"`boundary` callable failed on the bottom line"),
    ],
)
def test_bad_boundary(boundary, exc, match):
    with pytest.raises(exc, match=match):
        TriSpline(X, Y, Z, boundary=boundary)


def test_unknown_method_and_order():
    for make in (interpolate, TriSpline):
        with pytest.raises(
            ValueError,
            match=r"unknown `method` 'spline'; choose one of 'recursion', 'global', "
            r"'auto'",
        ):
            make(X, Y, Z, method="spline")
        with pytest.raises(ValueError, match=r"unknown `order` 'diagonal'; choose one of 'columns', 'rows'"):
            make(X, Y, Z, order="diagonal")


def test_options_that_need_the_global_method():
    with pytest.raises(
        TypeError,
        match=r"TriSpline\(x, y, z\) interpolates and takes no `smoothing`; use "
        r"smooth\(x, y, z, smoothing=\.\.\.\)",
    ):
        TriSpline(X, Y, Z, smoothing=1.0)
    with pytest.raises(
        ValueError,
        match=r"`smoothing` needs method='global' or 'auto'; the "
        "recursion interpolates",
    ):
        fit(X, Y, Z, method="recursion", smoothing=1.0)
    for make in (interpolate, TriSpline):
        with pytest.raises(ValueError, match=r"`slopes` needs method='global'"):
            make(X, Y, Z, slopes={"sy_bottom": np.zeros(4)})


def test_inputs_are_not_mutated_and_are_copied():
    x, y, z = X.copy(), Y.copy(), np.arange(12.0).reshape(4, 3)
    z0 = z.copy()
    s = TriSpline(x, y, z)
    np.testing.assert_array_equal(z, z0)
    z[0, 0] = 99.0
    assert s.z[0, 0] == 0.0


def test_near_duplicate_nodes_are_refused_with_a_reason():
    x = np.array([0, 0.2, 0.3, 0.3 + 1e-12, 0.6, 1.0])
    with pytest.raises(ValueError, match=r"`x` has near-duplicate nodes: x\[3\] - x\[2\] = .* merge or drop"):
        TriSpline(x, Y, np.zeros((6, 3)))


def test_close_but_accepted_nodes_keep_documented_accuracy():
    """Relative spacing 1e-8: cubic reproduction within 1e-16 · span / step ≈ 1e-8."""
    f = lambda X, Y: X**3 - 2 * X * Y**2 + Y
    x = np.array([0, 0.2, 0.3, 0.3 + 1e-8, 0.6, 0.8, 1.0])
    y = np.linspace(0, 1, 8)
    s = TriSpline(x, y, f(x[:, None], y[None, :]), boundary=lambda X, Y: (3 * X**2 - 2 * Y**2, -4 * X * Y + 1, -4 * Y))
    g = np.linspace(0, 1, 101)
    assert np.abs(s.grid(g, g) - f(g[:, None], g[None, :])).max() < 1e-7


def test_axes_are_copied():
    x = np.linspace(0, 1, 4)
    s = TriSpline(x, Y, Z)
    x[1] = 0.01
    assert s.x[1] == pytest.approx(1 / 3)


def test_none_is_not_a_number():
    s = TriSpline(X, Y, Z)
    with pytest.raises(TypeError, match="`xq` must be numeric; it holds None"):
        s(None, 0.5)
    with pytest.raises(TypeError, match="`yq` must be numeric; it holds None"):
        s(0.5, [None, 1.0])
    with pytest.raises(TypeError, match="`z` must be numeric; it holds None"):
        TriSpline(X, Y, [[None] * 3] * 4)


def test_coordinates_that_would_overflow_are_refused():
    with pytest.raises(ValueError, match=r"`x` reaches 2e\+160, beyond 1e\+100"):
        TriSpline([0, 1e160, 2e160], Y, np.zeros((3, 3)))


def test_solver_options_need_the_global_method():
    for make in (interpolate, TriSpline):
        with pytest.raises(ValueError, match=r"`solver` needs method='global'"):
            make(X, Y, Z, solver="direct")
        with pytest.raises(ValueError, match=r"`tol` needs method='global'"):
            make(X, Y, Z, tol=1e-6)


def test_global_reports_its_solver():
    x = np.linspace(0, 1, 6)
    z = np.sin(3 * x)[:, None] * x[None, :]
    for solver in ("direct", "iterative"):
        _, report = interpolate(x, x, z, method="global", solver=solver)
        assert report.solver == solver and report.why == "as asked"
    with pytest.raises(ValueError, match=r"unknown `solver` 'fast'"):
        interpolate(x, x, z, method="global", solver="fast")


def _data(m=6, n=5):
    x, y = np.arange(float(m)), np.arange(float(n))
    X, Yg = np.meshgrid(x, y, indexing="ij")
    return x, y, np.sin(X / 3) + np.cos(Yg / 4)


def test_masked_z_entries_are_missing_not_their_hidden_value():
    x, y, z = _data(8, 7)
    masked = np.ma.masked_array(z.copy())
    masked[3, 3] = 1e20
    masked[3, 3] = np.ma.masked
    with pytest.raises(ValueError, match=r"z\[3, 3\] = nan \(NaN marks a void"):
        TriSpline(x, y, masked)  # the recursion needs every node
    voids = z.copy()
    voids[3, 3] = np.nan
    fitted, _ = smooth(x, y, masked, smoothing="auto")
    expected, _ = smooth(x, y, voids, smoothing="auto")
    np.testing.assert_array_equal(fitted.z, expected.z)
    assert abs(float(fitted(3.0, 3.0)) - z[3, 3]) < 0.01
    unmasked = np.ma.masked_array(z, mask=np.zeros_like(z, dtype=bool))
    np.testing.assert_array_equal(TriSpline(x, y, unmasked).sx, TriSpline(x, y, z).sx)


@pytest.mark.parametrize("method", ["recursion", "global"])
def test_huge_values_are_refused_as_a_scale_problem(method):
    x, y, z = _data()
    with pytest.raises(ValueError, match=r"`z` reaches 2e\+300.*rescale z \(e.g. divide it by 1e\+300\)"):
        interpolate(x, y, z * 1e300, method=method)
    s, _ = interpolate(x, y, z * 1e140, method=method)  # large but representable
    assert all(np.isfinite(a).all() for a in (s.z, s.sx, s.sy, s.sxy))


@pytest.mark.parametrize("method", ["recursion", "global"])
def test_tiny_spacings_are_refused_as_a_scale_problem(method):
    x, y, z = _data()
    with pytest.raises(
        ValueError,
        match=r"`x` has steps down to 1e-170.*rescale the coordinates \(e.g. multiply "
        r"x by 1e\+170\)",
    ) as info:
        interpolate(x * 1e-170, y * 1e-170, z, method=method)
    assert "boundary" not in str(info.value) and "slopes" not in str(info.value)
    s, _ = interpolate(x * 1e-90, y * 1e-90, z, method=method)
    assert all(np.isfinite(a).all() for a in (s.z, s.sx, s.sy, s.sxy))


def test_values_over_tiny_steps_are_refused_before_they_overflow():
    x, y, z = _data()
    with pytest.raises(
        ValueError,
        match=r"node parameters would overflow: \|z\| up to .* steps down to 1e-60.*"
        r"rescale z or the coordinates",
    ):
        TriSpline(x * 1e-60, y * 1e-60, z * 1e130)
    with pytest.raises(ValueError, match="node parameters would overflow"):
        TriSpline(x * 1e-60, y * 1e-60, z * 1e130, z, z, z)


def test_a_fit_that_overflows_is_reported_as_a_scale_problem():
    from trispline_core._validation import check_fitted

    x, y, z = _data()
    sx = z.copy()
    sx[1, 1] = np.inf
    with pytest.raises(
        ValueError,
        match=r"node parameters overflow \(`sx` is not finite\): \|z\| up to 2 .*"
        "rescale z or the coordinates",
    ):
        check_fitted(x, y, z, sx, z, z)
    check_fitted(x, y, z, z, z, z)


# --------------------------------------------------------------------------- the evaluator from node parameters


def test_node_parameters_come_all_three_or_none():
    with pytest.raises(
        TypeError,
        match=r"give all three node parameters sx, sy, sxy \(or none, to interpolate\); "
        r"sxy missing",
    ):
        TriSpline(X, Y, Z, Z, Z)
    with pytest.raises(TypeError, match=r"sy, sxy missing"):
        TriSpline(X, Y, Z, sx=Z)
    with pytest.raises(TypeError, match=r"sx missing"):
        TriSpline(X, Y, Z, sy=Z, sxy=Z)


def test_node_parameters_take_no_fitting_options():
    with pytest.raises(
        TypeError,
        match=r"builds the evaluator from node parameters and takes no fitting "
        r"options \(got method, solver\); fit with "
        r"trispline_core.interpolate\(\) or smooth\(\)",
    ):
        TriSpline(X, Y, Z, Z, Z, Z, method="global", solver="direct")
    with pytest.raises(TypeError, match=r"takes no `weights`; use smooth\(x, y, z, weights=\.\.\.\)"):
        TriSpline(X, Y, Z, weights=np.ones((4, 3)))


@pytest.mark.parametrize("name", ["sx", "sy", "sxy"])
def test_bad_node_parameters_are_named(name):
    good = dict(sx=Z, sy=Z, sxy=Z)
    with pytest.raises(ValueError, match=rf"`{name}` must have shape \(4, 3\), got \(3, 4\)"):
        TriSpline(X, Y, Z, **dict(good, **{name: np.zeros((3, 4))}))
    with pytest.raises(ValueError, match=rf"`{name}` must be finite; {name}\[1, 2\] = nan"):
        TriSpline(X, Y, Z, **dict(good, **{name: np.where(np.arange(12).reshape(4, 3) == 5, np.nan, 0.0)}))
    with pytest.raises(TypeError, match=rf"`{name}` must be numeric"):
        TriSpline(X, Y, Z, **dict(good, **{name: "zeros"}))


def test_the_evaluators_closed_directions():
    s = TriSpline(X, Y, Z, Z, Z, Z)
    assert s.periodic == (False, False)
    assert TriSpline(X, Y, Z, Z, Z, Z, periodic=(True, False)).periodic == (True, False)
    assert TriSpline(X, Y, Z, Z, Z, Z, periodic=True).periodic == (True, True)
    with pytest.raises(
        ValueError,
        match=r"`periodic` must be a pair of bools \(closed along x, closed along y\), "
        r"got \(1, 0\)",
    ):
        TriSpline(X, Y, Z, Z, Z, Z, periodic=(1, 0))


def test_node_parameters_are_copied():
    sx = np.ones((4, 3))
    s = TriSpline(X, Y, Z, sx, Z, Z)
    sx[0, 0] = 5.0
    assert s.sx[0, 0] == 1.0
