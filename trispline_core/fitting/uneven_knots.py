"""Least squares plus λ·energy on unevenly spaced knots: the direct KKT solve, data at points.

The evenly spaced spline grids of :mod:`.least_squares` have a locally supported basis;
uneven ones have none that is known, so the fit there is the global method's KKT system
(:mod:`.direct`) with its data term taken at the points instead of the nodes: unknowns
``q = (z, S10, S01)`` at the spline's nodes, the cell twists from condition (7), the C¹
conditions (5) and (6) as constraints, and

    minimise  Σ_k w_k (S(x_k, y_k) − z_k)² + λ E(S)      subject to  A q = 0,

with the weights normalised to sum to the spline's node count and E in grid units (the
mean cell the unit square), so λ means what it means on evenly spaced knots.  The
system is about 5 times the spline's node count and is limited like the direct
smoothing solve (:data:`~.solvers.DIRECT_SMOOTHING_MAX_NODES`).
"""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from ..scheme.patches import MONOMIAL_POWERS, MONOMIALS
from .cg import SolverInfo
from .direct import KKT, _normalise_rows
from .energy import Layout, c1_rows, energy_rows, fill_twists, node_spacing, twist_map
from .least_squares import LeastSquaresFit

__all__ = ["value_rows", "UnevenSystem", "solve_uneven", "gcv_uneven"]


def value_rows(layout: Layout, xp: np.ndarray, yp: np.ndarray) -> sp.csr_matrix:
    """``V`` with ``S(x_k, y_k) = (V p)_k`` for the parameter vector ``p`` of :mod:`.energy`."""
    x, y = layout.x, layout.y
    m, n = layout.m, layout.n
    i = np.clip(np.searchsorted(x, xp, side="right") - 1, 0, m - 1)
    j = np.clip(np.searchsorted(y, yp, side="right") - 1, 0, n - 1)
    u = (xp - x[i]) / (x[i + 1] - x[i])
    v = (yp - y[j]) / (y[j + 1] - y[j])
    upper = v >= u  # triangle I: (s, t) = (u, v); II: (v, u)
    s = np.where(upper, u, v)
    t = np.where(upper, v, u)
    mono = np.stack([s**a * t**b for a, b in MONOMIAL_POWERS], axis=1)  # (npts, 10)
    coef = mono @ MONOMIALS  # on the local data
    tris = layout.tri(i, j, np.where(upper, 0, 1))
    rows = np.repeat(np.arange(xp.size), 10)
    cols = layout.idx[tris].ravel()
    vals = (coef * layout.scl[tris]).ravel()
    return sp.csr_matrix((vals, (rows, cols)), shape=(xp.size, layout.size))


class UnevenSystem:
    """The KKT system of the fit on knots ``X × Y`` to points ``(xp, yp)`` with values ``zp`` (N, d)
    and weights ``wp`` (normalised: sum = the spline's nodes), factorised once per λ.

    ``quadratic(xg, yg, ug, vg) -> (z, su, sv, values at the points)`` gives the data's weighted
    least-squares quadratic in grid units (split off first, so quadratics are reproduced to
    rounding).
    """

    def __init__(self, X: np.ndarray, Y: np.ndarray, xp, yp, zp: np.ndarray, wp: np.ndarray, quadratic):
        self.X, self.Y = X, Y
        self.m, self.n = m, n = len(X) - 1, len(Y) - 1
        self.h, self.k = (X[-1] - X[0]) / m, (Y[-1] - Y[0]) / n
        xg, yg = (X - X[0]) / self.h, (Y - Y[0]) / self.k  # grid units: the mean cell is the unit square
        ug, vg = (xp - X[0]) / self.h, (yp - Y[0]) / self.k
        self.lay = lay = Layout(xg, yg)
        self.N = N = lay.N
        self.T = T = twist_map(lay)
        hn = np.repeat(node_spacing(xg), n + 1)
        kn = np.tile(node_spacing(yg), m + 1)
        self.Dq = Dq = sp.diags(np.r_[np.ones(N), hn, kn], format="csr")
        G = (energy_rows(lay) @ T @ Dq).tocsr()
        C1 = (c1_rows(lay) @ T @ Dq).tocsr()
        self.A, self.b = _normalise_rows(C1, np.zeros((C1.shape[0], zp.shape[1])))
        self.Vq = Vq = (value_rows(lay, ug, vg) @ T @ Dq).tocsr()
        self.wp = wp
        self.HD = (Vq.T @ sp.diags(wp) @ Vq).tocsr()
        self.HE = (G.T @ G).tocsr()
        self.z0, self.su0, self.sv0, at_points = quadratic(xg, yg, ug, vg)
        self.d = zp - at_points  # the data less their quadratic
        self.g = Vq.T @ (wp[:, None] * self.d)
        self.count = int(np.count_nonzero(wp))
        self._perm = None

    def factorise(self, lam: float):
        H = self.HD + lam * self.HE
        scale = 1.0 / H.diagonal().mean()
        kkt = KKT((scale * H).tocsr(), self.A, (self.m + 1, self.n + 1), self._perm)
        self._perm = kkt.perm
        return kkt, scale

    def solve(self, lam: float):
        """``(scaled unknowns (3N, d), Σ w (S − z)²)`` for λ = ``lam``."""
        kkt, scale = self.factorise(lam)
        sol = kkt.solve(np.concatenate([scale * self.g, self.b]))[: 3 * self.N]
        resid = self.Vq @ sol - self.d
        return sol, float(np.sum(self.wp[:, None] * resid**2)), kkt, scale

    def gcv(self, lam: float, probes: np.ndarray) -> float:
        """GCV(λ) = n Σ w r² / (n − tr H)², the trace by the Rademacher ``probes`` (3N, p)."""
        sol, rss, kkt, scale = self.solve(lam)
        rhs = np.zeros((3 * self.N + self.A.shape[0], probes.shape[1]))
        rhs[: 3 * self.N] = scale * (self.HD @ probes)
        tr = float(np.mean(np.sum(probes * kkt.solve_once(rhs)[: 3 * self.N], axis=0)))
        n = float(self.count)
        return n * rss / max(n - tr, 1e-9 * n) ** 2

    def parameters(self, sol: np.ndarray):
        """Node parameters ``(z, sx, sy, sxy)`` (each with the trailing value axis if d > 1)."""
        m, n, N = self.m, self.n, self.N
        q = self.Dq @ sol  # (z, h̄ S10, k̄ S01) of the remainder
        dims = q.shape[1]
        parts = []
        for c in range(dims):
            zr, sur, svr = (q[r * N : (r + 1) * N, c].reshape(m + 1, n + 1) for r in range(3))
            z = self.z0[..., c] + zr
            su, sv = self.su0[..., c] + sur, self.sv0[..., c] + svr
            p = self.T @ np.r_[z.ravel(), su.ravel(), sv.ravel()]
            cell = p[3 * N :].reshape(m, n)
            sx, sy = su / self.h, sv / self.k
            sxy = fill_twists(self.X, self.Y, cell / (self.h * self.k), sx, sy)
            parts.append((z, sx, sy, sxy))
        if dims == 1:
            return parts[0]
        return tuple(np.stack([p[i] for p in parts], axis=-1) for i in range(4))


def solve_uneven(system: UnevenSystem, lam: float) -> LeastSquaresFit:
    """The fit of ``system`` for λ = ``lam`` > 0."""
    start = time.perf_counter()
    sol, rss, _, _ = system.solve(lam)
    z, sx, sy, sxy = system.parameters(sol)
    info = SolverInfo("direct", 0, 0.0, 0.0, 3 * system.N, time.perf_counter() - start)
    return LeastSquaresFit(system.X.copy(), system.Y.copy(), z, sx, sy, sxy, info, rss)


def gcv_uneven(system: UnevenSystem, lo: float = -8.0, hi: float = 8.0, probes: int = 16) -> tuple[float, float]:
    """``(λ, score)`` minimising GCV over ``10**lo … 10**hi`` (a decade scan, then golden section)."""
    rng = np.random.default_rng(0)
    P = rng.choice([-1.0, 1.0], size=(3 * system.N, probes))
    cache: dict[float, float] = {}

    def score(ll):
        key = round(ll, 6)
        if key not in cache:
            cache[key] = system.gcv(10.0**ll, P)
        return cache[key]

    grid = np.arange(lo, hi + 1e-9, 1.0)
    vals = [score(g) for g in grid]
    best = int(np.argmin(vals))
    a, c = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    golden = (np.sqrt(5) - 1) / 2
    for _ in range(10):
        p1, p2 = c - golden * (c - a), a + golden * (c - a)
        if score(p1) < score(p2):
            c = p2
        else:
            a = p1
    value, ll = min((score(g), g) for g in list(cache) + [])
    return float(10.0**ll), float(value)
