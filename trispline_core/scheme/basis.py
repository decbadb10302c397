"""The ten basis functions φ1 … φ10 of Li & Wang (2001).

They are written as plain arithmetic so that the same definitions evaluate
numpy arrays, floats and sympy symbols alike; the symbolic tests prove the
patch properties from exactly these lines.

All functions take the local cell coordinates ``u = (x - x_i) / h_{i+1}`` and
``v = (y - y_j) / k_{j+1}`` (or the two swapped, as the patch of triangle II
calls them).  Functions of one variable take one argument.
"""

from __future__ import annotations

__all__ = [
    "phi1",
    "phi2",
    "phi3",
    "phi4",
    "phi5",
    "phi6",
    "phi7",
    "phi8",
    "phi9",
    "phi10",
]


def phi1(u):
    """φ1(u) = 1 − 3u² + 2u³ (value 1 at u = 0, 0 at u = 1, flat at both)."""
    return 1 - 3 * u**2 + 2 * u**3


def phi2(u, v):
    """φ2(u, v) = −3u² + 3v² + 2u³ − 2v³."""
    return -3 * u**2 + 3 * v**2 + 2 * u**3 - 2 * v**3


def phi3(u):
    """φ3(u) = u²(3 − 2u)."""
    return u**2 * (3 - 2 * u)


def phi4(u, v):
    """φ4(u, v) = u(1 − 2u + 2uv − v²)."""
    return u * (1 - 2 * u + 2 * u * v - v**2)


def phi5(u):
    """φ5(u) = u(1 − u)²."""
    return u * (1 - u) ** 2


def phi6(u, v):
    """φ6(u, v) = u(u − v)²."""
    return u * (u - v) ** 2


def phi7(u, v):
    """φ7(u, v) = (u² − v²)(1 − v)."""
    return (u**2 - v**2) * (1 - v)


def phi8(u):
    """φ8(u) = u²(u − 1)."""
    return u**2 * (u - 1)


def phi9(u, v):
    """φ9(u, v) = u²(v − 1)."""
    return u**2 * (v - 1)


def phi10(u, v):
    """φ10(u, v) = u(1 − v)(v − u)."""
    return u * (1 - v) * (v - u)
