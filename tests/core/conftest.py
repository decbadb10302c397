"""Shared fixtures for the core tests: random nonuniform grids and test functions."""

from __future__ import annotations

import numpy as np
import pytest


def random_axis(rng, cells, start=0.0, span=1.0, ratio=4.0):
    """A strictly increasing axis whose steps vary by up to ``ratio``."""
    steps = rng.uniform(1.0, ratio, size=cells)
    return start + span * np.concatenate([[0.0], np.cumsum(steps)]) / steps.sum()


def franke(x, y):
    """Franke's test function on the unit square."""
    return (
        0.75 * np.exp(-((9 * x - 2) ** 2 + (9 * y - 2) ** 2) / 4)
        + 0.75 * np.exp(-((9 * x + 1) ** 2) / 49 - (9 * y + 1) / 10)
        + 0.5 * np.exp(-((9 * x - 7) ** 2 + (9 * y - 3) ** 2) / 4)
        - 0.2 * np.exp(-((9 * x - 4) ** 2) - (9 * y - 7) ** 2)
    )


@pytest.fixture(scope="session")
def franke_derivatives():
    """Exact (fx, fy, fxy) of Franke's function, as a boundary callable."""
    sp = pytest.importorskip("sympy")
    X, Y = sp.symbols("x y")
    F = (
        sp.Rational(3, 4) * sp.exp(-((9 * X - 2) ** 2 + (9 * Y - 2) ** 2) / 4)
        + sp.Rational(3, 4) * sp.exp(-((9 * X + 1) ** 2) / 49 - (9 * Y + 1) / 10)
        + sp.Rational(1, 2) * sp.exp(-((9 * X - 7) ** 2 + (9 * Y - 3) ** 2) / 4)
        - sp.Rational(1, 5) * sp.exp(-((9 * X - 4) ** 2) - (9 * Y - 7) ** 2)
    )
    fx, fy, fxy = (sp.lambdify((X, Y), e, "numpy") for e in (sp.diff(F, X), sp.diff(F, Y), sp.diff(F, X, Y)))
    return lambda Xs, Ys: (fx(Xs, Ys), fy(Xs, Ys), fxy(Xs, Ys))


@pytest.fixture
def rng():
    return np.random.default_rng(20011204)
