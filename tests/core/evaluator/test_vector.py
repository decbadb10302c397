"""Vector values: every mode equals the scalar fit per component, and the fit commutes with
linear maps of the values (units, rotations), since every component sees the same operator."""

import numpy as np
import pytest

from trispline_core import TriSpline, interpolate, smooth

X = np.linspace(0.0, 1.0, 9)
Y = np.linspace(0.0, 2.0, 11)
XG, YG = np.meshgrid(X, Y, indexing="ij")
VALUES = np.stack([np.sin(2 * XG) * YG, np.cos(XG + YG), XG * YG**2 + 0.3 * XG**3], axis=-1)

MODES = {  # the fitting function and its options
    "recursion": (interpolate, dict()),
    "recursion-rows": (interpolate, dict(order="rows")),
    "global-direct": (interpolate, dict(method="global", solver="direct")),
    "global-iterative": (interpolate, dict(method="global", solver="iterative")),
    "smoothing-local": (smooth, dict(smoothing=1e-2)),
    "smoothing-direct": (smooth, dict(smoothing=1e-2, solver="direct")),
    "slopes": (interpolate, dict(method="global", slopes=dict(sx_left=np.zeros((11, 3)), sy_bottom=np.ones((9, 3))))),
}


def _component(options: dict, r: int) -> dict:
    out = dict(options)
    if "slopes" in out:
        out["slopes"] = {key: value[:, r] for key, value in out["slopes"].items()}
    return out


@pytest.mark.parametrize("mode", list(MODES))
def test_every_mode_is_the_scalar_fit_per_component(mode):
    fit, options = MODES[mode]
    s, report = fit(X, Y, VALUES, **options)
    assert s.value_shape == (3,)
    xq, yq = np.random.default_rng(1).uniform(0, 1, 50), np.random.default_rng(2).uniform(0, 2, 50)
    for r in range(3):
        c, own = fit(X, Y, np.ascontiguousarray(VALUES[..., r]), **_component(options, r))
        assert own.solver == report.solver
        for name in ("z", "sx", "sy", "sxy"):
            np.testing.assert_array_equal(getattr(s, name)[..., r], getattr(c, name), err_msg=name)
        np.testing.assert_array_equal(s(xq, yq)[:, r], c(xq, yq))
        np.testing.assert_array_equal(s(xq, yq, nu=(1, 1))[..., r], c(xq, yq, nu=(1, 1)))
        np.testing.assert_array_equal(s.grid(X[::2], Y[::3])[..., r], c.grid(X[::2], Y[::3]))
        np.testing.assert_array_equal(s.bezier_ordinates()[..., r], c.bezier_ordinates())
        np.testing.assert_array_equal(s.bicubic_control_points()[..., r], c.bicubic_control_points())
        assert s.integral()[r] == c.integral()


def test_shapes_of_vector_evaluation():
    s = TriSpline(X, Y, VALUES)
    assert s(0.5, 1.0).shape == (3,)
    assert s(np.zeros((4, 5)), 1.0).shape == (4, 5, 3)
    assert s.value_and_gradient([0.1, 0.2], 1.0).shape == (3, 2, 3)
    assert s.grid(X, Y).shape == (9, 11, 3)
    assert s.bezier_ordinates().shape == (8, 10, 2, 10, 3)
    assert s.bicubic_control_points().shape == (8, 10, 2, 4, 4, 3)


@pytest.mark.parametrize(
    "fit, options",
    [
        (smooth, dict(smoothing="auto")),
        (smooth, dict(smoothing="auto", solver="direct")),
        (interpolate, dict(method="global")),
    ],
    ids=["auto-local", "auto-direct", "interp"],
)
def test_rotating_and_scaling_the_values_rotates_and_scales_the_fit(fit, options):
    """One λ for all components ('auto' included): a per-component λ would break this."""
    rng = np.random.default_rng(0)
    noisy = VALUES + 0.05 * rng.standard_normal(VALUES.shape)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    s, rs = fit(X, Y, noisy, **options)
    t, rt = fit(X, Y, 1e3 * noisy @ q.T, **options)
    scale = np.abs(noisy).max()
    assert np.abs(t.z - 1e3 * s.z @ q.T).max() <= 1e-6 * 1e3 * scale
    assert np.abs(t.sxy - 1e3 * s.sxy @ q.T).max() <= 1e-6 * 1e3 * np.abs(s.sxy).max()
    assert rt.smoothing == rs.smoothing or abs(rt.smoothing - rs.smoothing) <= 1e-6 * rs.smoothing


def test_vector_auto_shares_one_lambda_not_the_per_component_ones():
    noisy = VALUES + 0.05 * np.random.default_rng(3).standard_normal(VALUES.shape)
    _, report = smooth(X, Y, noisy, smoothing="auto")
    own = [smooth(X, Y, np.ascontiguousarray(noisy[..., r]), smoothing="auto")[1].smoothing for r in range(3)]
    assert len(set(own)) == 3 and report.smoothing not in own
    assert min(own) / 10 < report.smoothing < max(own) * 10


def test_vector_voids_are_nodes_and_weights_are_per_node():
    data = VALUES.copy()
    data[4, 5, 1] = np.nan  # one component missing: the node is a void for all
    s, _ = smooth(X, Y, data, smoothing=1e-2)
    w = np.ones((9, 11))
    w[4, 5] = 0.0
    filled = VALUES.copy()
    filled[4, 5] = 123.0
    t, _ = smooth(X, Y, filled, smoothing=1e-2, weights=w)
    np.testing.assert_allclose(s.z, t.z, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"`weights` must have the shape of the node grid, \(9, 11\)"):
        smooth(X, Y, VALUES, smoothing=1e-2, weights=np.ones((9, 11, 3)))


def test_vector_boundary_and_parameters_round_trip():
    s, report = interpolate(X, Y, VALUES)
    t, _ = interpolate(X, Y, VALUES, boundary=report.boundary)
    np.testing.assert_array_equal(t.sxy, s.sxy)
    u = TriSpline(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    np.testing.assert_array_equal(u(0.3, 0.7), s(0.3, 0.7))
    with pytest.raises(ValueError, match=r"`z` must have shape \(9, 11\) or \(9, 11, d\)"):
        TriSpline(X, Y, VALUES[None])


def test_vector_near_interpolating_smoothing_and_scalar_style_boundaries():
    s, _ = smooth(X, Y, VALUES, smoothing=1e-7)  # crashed: the direct path's slopes
    c, _ = smooth(X, Y, np.ascontiguousarray(VALUES[..., 1]), smoothing=1e-7)
    np.testing.assert_array_equal(s.z[..., 1], c.z)
    scalar_style = lambda XX, YY: (np.cos(XX) * (1 + YY), np.sin(XX) + YY, 0 * XX)
    with pytest.raises(ValueError, match=r"must return \(fx, fy, fxy\), each of shape"):
        TriSpline(X, Y, VALUES, boundary=scalar_style)
    with pytest.raises(ValueError, match=r"must return shape \(11, 3\)"):
        interpolate(X, Y, VALUES, method="global", slopes=dict(sx_left=lambda t: np.cos(t)))
    with pytest.raises(ValueError, match="solver='local' needs evenly spaced nodes"):
        smooth(X, Y, VALUES, smoothing=1e-2, solver="local", slopes=dict(sx_left=np.zeros((11, 3))))
