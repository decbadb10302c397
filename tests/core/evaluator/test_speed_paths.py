"""The compiled fast paths behind a build: the validation scan (finiteness, the largest |z|)
against numpy, and the checks that use it keeping their messages.  No timings asserted."""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest

from trispline_core import RecursionRingingWarning, TriSpline
from trispline_core import _validation as V

SPECIALS = [
    0.0,
    -0.0,
    5e-324,
    -5e-324,
    2.2250738585072014e-308,
    1.0,
    -1.0,
    1e308,
    -1.7976931348623157e308,
    np.inf,
    -np.inf,
    np.nan,
    -np.nan,
]


def _numpy_scan(a):
    a = np.asarray(a, dtype=np.float64)
    finite = np.abs(a[np.isfinite(a)])
    return (float(finite.max()) if finite.size else 0.0), bool(np.isnan(a).any()), bool(np.isinf(a).any())


@pytest.mark.parametrize("seed", range(8))
def test_scan_agrees_with_numpy(seed):
    rng = np.random.default_rng(seed)
    shape = [(1,), (7,), (5, 9), (31, 17), (4, 6, 3)][seed % 5]
    a = rng.normal(size=shape) * 10.0 ** rng.uniform(-300, 300, size=shape)
    flat = a.reshape(-1)
    for _ in range(seed % 4):  # sprinkle special values
        flat[rng.integers(flat.size)] = SPECIALS[rng.integers(len(SPECIALS))]
    got = V._scan(a)
    want = _numpy_scan(a)
    assert got[1:] == want[1:]
    assert got[0] == want[0] and np.signbit(got[0]) == np.signbit(want[0])


@pytest.mark.parametrize("value", SPECIALS)
def test_scan_of_each_special_value(value):
    for a in (np.array([value]), np.array([1.5, value, -2.5]), np.array([[value, 3.0], [-4.0, 0.5]]).T):
        assert V._scan(a) == _numpy_scan(a)


def test_scan_reads_non_contiguous_and_other_dtypes():
    a = np.arange(24.0).reshape(4, 6)[:, ::2] - 11.0
    assert V._scan(a) == _numpy_scan(a)
    assert V._scan(np.array([1, -7, 3], dtype=np.int32)) == (7.0, False, False)
    assert V._scan(np.array([1.5, np.nan], dtype=np.float32)) == (1.5, True, False)
    assert V._scan(np.full(3, np.nan)) == (0.0, True, False)


def _error(func, *args, **kwargs) -> str:
    with pytest.raises(ValueError) as info:
        func(*args, **kwargs)
    return str(info.value)


def test_as_values_names_the_first_bad_entry_as_before():
    z = np.zeros((4, 5))
    z[2, 3] = np.inf
    z[3, 1] = np.nan
    assert _error(V.as_values, z, "z", (4, 5)) == "`z` must be finite; z[2, 3] = inf"
    assert _error(V.as_values, z, "z", (4, 5), "allow") == "`z` must be finite; z[2, 3] = inf"
    z[2, 3] = 0.0
    assert _error(V.as_values, z, "z", (4, 5), "fill them") == "`z` must be finite; z[3, 1] = nan (fill them)"
    out = V.as_values(z, "z", (4, 5), "allow")
    assert np.isnan(out[3, 1]) and out.flags.c_contiguous and out is not z
    z[3, 1] = -np.inf
    assert _error(V.as_values, z, "z", (4, 5), "allow") == "`z` must be finite; z[3, 1] = -inf"
    ok = V.as_values(np.asfortranarray(np.ones((4, 5))), "z", (4, 5))
    assert ok.flags.c_contiguous and (ok == 1).all()


def test_check_scale_uses_the_largest_finite_value():
    x = y = np.linspace(0.0, 1.0, 5)
    z = np.zeros((5, 5))
    z[1, 1] = np.nan
    V.check_scale(x, y, z)  # NaN voids ignored
    z[2, 2] = -3e150
    msg = _error(V.check_scale, x, y, z)
    assert msg.startswith("`z` reaches 3e+150, beyond 1e+150")
    z[2, 2] = 1e140
    V.check_scale(x, y, z)
    tiny = np.linspace(0.0, 1e-60, 5)
    msg = _error(V.check_scale, tiny, tiny, z)
    assert re.match(r"the node parameters would overflow: \|z\| up to 1e\+140 with steps down to 2\.5e-61", msg)
    V.check_scale(tiny, tiny, np.full((5, 5), np.nan))  # nothing finite: zmax 0, no error


def test_check_fitted_names_the_first_non_finite_array():
    x = y = np.linspace(0.0, 1.0, 4)
    z = np.ones((4, 4))
    good = np.zeros((4, 4))
    V.check_fitted(x, y, z, good, good, good)
    for name, index in (("sx", 3), ("sy", 4), ("sxy", 5)):
        for bad_value in (np.nan, np.inf, -np.inf):
            arrays = [x, y, z, good.copy(), good.copy(), good.copy()]
            arrays[index][3, 0] = bad_value
            assert f"(`{name}` is not finite)" in _error(V.check_fitted, *arrays)
    arrays = [x, y, z, good.copy(), good.copy(), good.copy()]
    arrays[3][0, 0] = np.nan
    arrays[5][0, 0] = np.nan
    assert "(`sx` is not finite)" in _error(V.check_fitted, *arrays)


def test_a_build_through_the_fast_paths_matches_the_parameters_route():
    """The recursion's build (validation scan, pruned ringing pass) and the evaluator built from
    its parameters (full checks) agree: same overshoot, same values."""
    rng = np.random.default_rng(3)
    x, y = np.linspace(0.0, 2.0, 101), np.linspace(-1.0, 1.0, 77)
    z = np.sin(3 * x)[:, None] * np.cos(2 * y)[None, :]
    with warnings.catch_warnings():
        warnings.simplefilter("error", RecursionRingingWarning)
        s = TriSpline(x, y, z)
    t = TriSpline(s.x, s.y, s.z, s.sx, s.sy, s.sxy)
    assert t.overshoot() == s.overshoot()
    q = rng.uniform(0, 1, (2, 5000)) * [[2.0], [2.0]] - [[0.0], [1.0]]
    assert np.array_equal(s(q[0], q[1]), t(q[0], q[1]))


@pytest.mark.parametrize("seed", range(6))
def test_values_and_max_copies_and_scans_in_one_pass(seed):
    """The copying scan of ``as_values`` gives the copy and the scan the two passes gave, for
    C-contiguous, Fortran, strided, other-dtype and vector input, and the same largest |z|
    ``check_scale`` finds itself."""
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(6, 7)) * 10.0 ** rng.uniform(-300, 150, size=(6, 7))
    a.reshape(-1)[rng.integers(42, size=seed)] = np.nan
    for value in (
        a,
        np.asfortranarray(a),
        np.repeat(a, 2, axis=1)[:, ::2],
        np.clip(a, -1e30, 1e30).astype(np.float32),
        np.round(np.nan_to_num(a) * 0).astype(np.int64) + seed,
    ):
        out, vmax = V.values_and_max(value, "z", (6, 7), "allow")
        assert out.flags.c_contiguous and out.dtype == np.float64 and out is not value
        assert np.array_equal(out, np.asarray(value, dtype=np.float64), equal_nan=True)
        assert vmax == V._scan(out)[0] == _numpy_scan(value)[0]
        assert np.array_equal(V.as_values(value, "z", (6, 7), "allow"), out, equal_nan=True)
    vec = rng.normal(size=(6, 7, 3))
    out, vmax = V.values_and_max(vec, "z", (6, 7), trailing=True)
    assert np.array_equal(out, vec) and out is not vec and vmax == np.abs(vec).max()
    big = np.zeros((6, 7))
    big[3, 4] = -3e150
    _, vmax = V.values_and_max(big, "z", (6, 7))
    assert _error(V.check_scale, np.arange(6.0), np.arange(7.0), big, vmax) == _error(
        V.check_scale, np.arange(6.0), np.arange(7.0), big
    )
