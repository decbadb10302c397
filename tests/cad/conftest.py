"""Shared small fixtures for the CAD tests: TriSplines on random nonuniform grids.

``make_spline(m, n, seed, kind=...)`` builds a spline from exact boundary data, so
that the recursion is exact and stable:

* ``kind="smooth"`` (default): ``f = sin(2x) cos(y) + 0.3 x y + 1`` on
  ``[0, 1] × [0, 1.5]``;
* ``kind="cubic"``: a random cubic of total degree 3, reproduced exactly (so
  ``S = f`` everywhere, handy for exact reference values);
* ``kind="bowl"``: ``(x − 0.5)² + (y − 0.6)²`` (reproduced exactly), whose
  minimum 0 lies, almost surely, inside a cell rather than on a node.

Grids have ``m × n`` cells with random (seeded) nonuniform spacing whose
smallest step is at least a quarter of the mean step.
"""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import TriSpline

X_RANGE = (0.0, 1.0)
Y_RANGE = (0.0, 1.5)


def random_axis(rng: np.random.Generator, cells: int, lo: float, hi: float) -> np.ndarray:
    """``cells + 1`` strictly increasing nodes from ``lo`` to ``hi``, nonuniform."""
    steps = rng.uniform(0.25, 1.0, cells)
    return lo + (hi - lo) * np.concatenate([[0.0], np.cumsum(steps) / steps.sum()])


def _smooth(rng):
    f = lambda X, Y: np.sin(2 * X) * np.cos(Y) + 0.3 * X * Y + 1.0
    d = lambda X, Y: (
        2 * np.cos(2 * X) * np.cos(Y) + 0.3 * Y,
        -np.sin(2 * X) * np.sin(Y) + 0.3 * X,
        -2 * np.cos(2 * X) * np.sin(Y) + 0.3,
    )
    return f, d


def _cubic(rng):
    c = rng.normal(size=10)

    def f(X, Y):
        return (
            c[0]
            + c[1] * X
            + c[2] * Y
            + c[3] * X**2
            + c[4] * X * Y
            + c[5] * Y**2
            + c[6] * X**3
            + c[7] * X**2 * Y
            + c[8] * X * Y**2
            + c[9] * Y**3
        )

    def d(X, Y):
        fx = c[1] + 2 * c[3] * X + c[4] * Y + 3 * c[6] * X**2 + 2 * c[7] * X * Y + c[8] * Y**2
        fy = c[2] + c[4] * X + 2 * c[5] * Y + c[7] * X**2 + 2 * c[8] * X * Y + 3 * c[9] * Y**2
        fxy = c[4] + 2 * c[7] * X + 2 * c[8] * Y
        return fx, fy, fxy

    return f, d


def _bowl(rng):
    f = lambda X, Y: (X - 0.5) ** 2 + (Y - 0.6) ** 2
    d = lambda X, Y: (2 * (X - 0.5), 2 * (Y - 0.6), np.zeros_like(X))
    return f, d


KINDS = {"smooth": _smooth, "cubic": _cubic, "bowl": _bowl}


def build_spline(m: int = 4, n: int = 5, seed: int = 0, kind: str = "smooth") -> TriSpline:
    """A :class:`TriSpline` with ``m × n`` cells on a random nonuniform grid (see module docstring)."""
    rng = np.random.default_rng(seed)
    x = random_axis(rng, m, *X_RANGE)
    y = random_axis(rng, n, *Y_RANGE)
    f, d = KINDS[kind](rng)
    spline = TriSpline(x, y, f(x[:, None], y[None, :]), boundary=d)
    spline.reference = f  # the function interpolated (exact for kind="cubic")
    return spline


@pytest.fixture
def make_spline():
    """Factory fixture: ``make_spline(m=4, n=5, seed=0, kind="smooth") -> TriSpline``."""
    return build_spline


@pytest.fixture
def small_spline() -> TriSpline:
    """A 4 × 5-cell smooth spline on a nonuniform grid."""
    return build_spline(4, 5, seed=0)


def dome_grid(m=4, n=5, half=10.0, seed=0, top=4.0):
    """A smooth cap over [-half, half]² on a random nonuniform grid, 0 < S <= top."""
    rng = np.random.default_rng(seed)
    x = np.sort(np.r_[-half, rng.uniform(-half, half, m - 1), half])
    y = np.sort(np.r_[-half, rng.uniform(-half, half, n - 1), half])
    c = 0.48 * top / half**2
    z = top - c * (x[:, None] ** 2 + y[None, :] ** 2) + 0.05 * c * x[:, None] * y[None, :]
    return x, y, z


def cap_volume(spline, base):
    """Exact volume of the solid under ``spline`` down to ``base``."""
    x0, x1, y0, y1 = spline.bounds
    return spline.integral() - base * (x1 - x0) * (y1 - y0)


def grid_data(seed=0, m=6, n=5):
    rng = np.random.default_rng(seed)
    x = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, m))])
    y = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, n))])
    z = 3.0 + np.sin(0.8 * x[:, None]) * np.cos(0.6 * y[None, :])
    return x, y, z
