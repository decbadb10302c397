"""The public fitting functions run with one BLAS thread and give the caller's setting back."""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import trispline_core
from trispline_core import _blas


def _blas_threads():
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


@pytest.mark.parametrize(
    "name", ["interpolate", "smooth", "fit", "approximate", "approximate_scattered", "smooth_scattered"]
)
def test_every_public_fit_is_limited_to_one_blas_thread(name):
    func = getattr(trispline_core, name)
    assert func.__code__ is _blas.one_blas_thread(lambda: None).__code__, name  # the wrapper's body
    assert func.__wrapped__.__name__ == name


def test_one_thread_inside_and_the_caller_setting_after():
    if not _blas_threads():
        pytest.skip("no BLAS library that threadpoolctl can control is loaded")
    seen = []

    @_blas.one_blas_thread
    def probe():
        seen.append(_blas_threads())
        return np.ones((50, 6)).T @ np.ones((50, 6))

    with threadpool_limits(limits=2, user_api="blas"):
        before = _blas_threads()
        probe()
        assert _blas_threads() == before  # given back
    assert seen and all(t == 1 for t in seen[0])


def test_a_fit_sees_one_blas_thread(monkeypatch):
    if not _blas_threads():
        pytest.skip("no BLAS library that threadpoolctl can control is loaded")
    from trispline_core.fitting import functions

    seen = []
    real = functions.values_and_max  # the fit's first look at the data

    def spy(*args, **kwargs):
        seen.append(_blas_threads())
        return real(*args, **kwargs)

    monkeypatch.setattr(functions, "values_and_max", spy)
    x = np.linspace(0.0, 1.0, 40)
    with threadpool_limits(limits=2, user_api="blas"):
        trispline_core.smooth(x, x, np.add.outer(np.sin(3 * x), np.cos(2 * x)), smoothing=1e-3)
    assert seen and all(t == 1 for t in seen[0])
