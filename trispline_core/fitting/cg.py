"""The conjugate-gradient solver of the null-space march (``method='global'`` on big grids).

:class:`NullSpace` holds the affine C¹ parametrisation ``p = march(z, seeds)``
of :mod:`.march` (every iterate exactly C¹ and interpolating) and minimises the
energy of :mod:`.energy` over the free seeds by preconditioned conjugate
gradients on ``Bᵀ H B q = −Bᵀ H p0``, with matrix-free products: the march and
its adjoint (:mod:`.march`), the energy kernel (:mod:`.energy_kernels`) and the
Gram product of the preconditioner (:mod:`.gram`).  :func:`fit_iterative` is
the interpolating fit built on it; a solve that does not converge raises
:class:`~trispline_core.ConvergenceError`.

Preconditioning (measured on uniform grids, dense reference up to 64² cells):
with S scaling sx, sy, t to units of z (``h sx``, ``k sy``, ``h k t``), E is
within a factor of about 40 of ``‖S B q‖²`` on the C¹ space for every m (the
reduced Hessian in an orthonormal basis of range(S B) has condition 38, 40, 42,
43 at 8, 16, 32, 64 cells), but ``B`` itself is badly conditioned: the march is
only marginally stable, so its columns are plane-wave-like and nearly
dependent, and diagonal (Jacobi) scaling leaves a condition number of about
4.3 m² (CG iterations 107, 158, 229, 373, 577, 831 at 25², 50², 100², 200²,
500², 1000² cells).  Dense eigen-analysis (32², 64², 128² cells) puts all of
that in the block of the bottom and left seeds: with that block inverted
exactly and Jacobi on the rest, the Gram matrix has condition 6.4 at every size
(an exact block costs one Gram product per seed, too much to set up).  Hence the
preconditioner is an inner Jacobi-CG on the Gram matrix ``Bᵀ S² B`` (a march
and its transpose per product, about a tenth of an energy product), run to
:data:`INNER_TOL` (0.05–0.2 give the same total time at 501²); the outer
iteration is flexible (Polak–Ribière) CG.  The Gram product is :mod:`.gram`'s
fast kernel.  The outer and inner step counts barely grow with the grid, so the
cost grows like N; ``benchmarks/bench_noisy.py --iterative`` measures steps and
seconds (``--huge`` adds 1001² nodes).

Elongated cells slow this down (the energy is anisotropic by up to the aspect
ratio to the sixth power, the Gram matrix is not: 331 iterations at aspect 2, no
convergence at 4) and make the constrained problem ill-conditioned: see
:data:`.solvers.ASPECT_ITERATIVE` for the measurements and why ``solver='auto'``
sends such grids to the direct solve.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..errors import ConvergenceError
from .energy import node_spacing
from .energy_kernels import energy_apply
from .gram import gram_kernel
from .march import march_adjoint, march_kernel
from .seeds import SX, SY, TW, Seeds

__all__ = ["NullSpace", "SolverInfo", "fit_iterative", "TOL", "default_tol", "MAXITER", "INNER", "INNER_TOL"]

#: Default relative residual of the reduced normal equations at which CG stops (on 64²
#: cells, Franke + 1 % noise, the surface then agrees with the direct solve to 3e-7 of
#: the data range; 1e-6: 1.6e-6, 1e-8: 1.4e-8).
TOL = 1e-7


def default_tol(cells: int) -> float:
    """The stopping tolerance when the caller gives none: :data:`TOL`, tightened to
    ``0.5 / cells³`` (``cells`` the most along an axis) from about 160 cells on.

    The space's own error falls like h³, and a fixed tolerance would cap the accuracy of a
    large grid far above it: interpolating a sphere cap (z = √(2.25 − x² − y²) on
    [−0.7, 0.7]², largest error at 10⁵ random points) on 1001² nodes, TOL gives 9.3e-9
    against the space's 1.45e-10 (reached at 1e-9, +40 % iterations), on 401² 7.4e-9
    against 2.6e-9 (this default: 2.4e-9, +23 %); on 200² TOL already reaches the space's 2.7e-8.
    """
    return min(TOL, 0.5 / float(max(cells, 1)) ** 3)


#: Hard cap on (outer) conjugate-gradient iterations.
MAXITER = 1000
#: Inner Gram-CG: at most this many steps per outer iteration (the preconditioner) ...
INNER = 400
#: ... stopping at this relative (Jacobi-weighted) residual.
INNER_TOL = 0.1
#: Sampled march columns per side group for the preconditioner.
_SAMPLES = 9


@dataclass
class SolverInfo:
    """What the iterative solve did (``TriSpline.solver_info``)."""

    solver: str
    iterations: int
    residual: float
    tol: float
    free: int
    seconds: float
    inner: int = 0
    """Gram-CG steps of the preconditioner, summed over the outer iterations."""


class NullSpace:
    """The affine C¹ parametrisation ``p = march(z, seeds)`` of a grid and its products.

    Parameters
    ----------
    x, y : (m+1,), (n+1,) ndarray
        Validated, strictly increasing axes (``m, n >= 2``).
    seeds : Seeds, optional
        Seed positions and rules (default: the plain march, every seed free).
        Vectors ``q`` of the methods below hold the *free* seeds only; the fixed
        ones are zero in the homogeneous products and take ``fixed`` values in
        :meth:`march` and :meth:`minimise`.
    """

    def __init__(self, x: np.ndarray, y: np.ndarray, seeds: Seeds | None = None):
        self.x, self.y = x, y
        self.m, self.n = m, n = len(x) - 1, len(y) - 1
        self.seeds = Seeds.plan(m, n, frozenset()) if seeds is None else seeds
        fl = self.seeds.layout
        self.kind, self.fi, self.fj = (np.ascontiguousarray(fl[:, c]) for c in range(3))
        self.free = np.flatnonzero(self.seeds.free)
        self.size = self.free.size
        self.rules = self.seeds.rules
        self._by_kind = [np.flatnonzero(self.kind == kind) for kind in (SX, SY, TW)]
        self._zero = np.zeros((m + 1, n + 1))
        self._work = (np.empty((m, n, 2, 10)), np.empty((m, n, 2, 10)), np.empty((m, n, 6)))
        self._grad = tuple(np.empty((m + 1, n + 1)) for _ in range(4))

    def _full(self, q: np.ndarray, fixed: np.ndarray | None = None) -> np.ndarray:
        full = np.zeros(len(self.kind)) if fixed is None else np.array(fixed, dtype=float)
        full[self.free] = q
        return full

    def _scatter(self, full: np.ndarray, sx, sy, t):
        """Put every seed of ``full`` in place (the march assigns everything else)."""
        for sel, arr in zip(self._by_kind, (sx, sy, t)):
            arr[self.fi[sel], self.fj[sel]] = full[sel]

    def _gather_free(self, gsx, gsy, gt) -> np.ndarray:
        """The entries of ``(gsx, gsy, gt)`` at the free seeds."""
        out = np.empty(len(self.kind))
        for sel, arr in zip(self._by_kind, (gsx, gsy, gt)):
            out[sel] = arr[self.fi[sel], self.fj[sel]]
        return out[self.free]

    def _adjoint_in_place(self, gsx, gsy, gt) -> np.ndarray:
        gt[self.m, :] = 0.0
        gt[:, self.n] = 0.0
        march_adjoint(self.x, self.y, gsx, gsy, gt, self.rules)
        return self._gather_free(gsx, gsy, gt)

    def march(self, z: np.ndarray, q: np.ndarray, fixed: np.ndarray | None = None):
        """``(sx, sy, t)`` of the march from ``z``, free seeds ``q`` and fixed seeds
        ``fixed`` (all seeds, free entries ignored; default zero): exactly C¹ for every q."""
        sx, sy, t = (np.zeros((self.m + 1, self.n + 1)) for _ in range(3))
        self._scatter(self._full(q, fixed), sx, sy, t)
        march_kernel(self.x, self.y, z, sx, sy, t, self.rules)
        return sx, sy, t

    def adjoint(self, gsx: np.ndarray, gsy: np.ndarray, gt: np.ndarray) -> np.ndarray:
        """``Bᵀ g`` for a gradient ``g = (gsx, gsy, gt)`` of the marched parameters (copied)."""
        return self._adjoint_in_place(gsx.copy(), gsy.copy(), gt.copy())

    def hessian(self, z, sx, sy, t):
        """``H p`` for ``p = (z, sx, sy, t)``: the tuple ``(gz, gsx, gsy, gt)`` (reused buffers)."""
        energy_apply(self.x, self.y, z, sx, sy, t, self._work, self._grad)
        return self._grad

    def reduced(self, q: np.ndarray) -> np.ndarray:
        """``Bᵀ H B q`` (the same as ``adjoint(hessian(march(0, q)))``, in reused buffers)."""
        if not hasattr(self, "_reduced_buffers"):
            self._reduced_buffers = tuple(np.zeros((self.m + 1, self.n + 1)) for _ in range(3))
        bufs = self._reduced_buffers
        self._scatter(self._full(q), *bufs)
        march_kernel(self.x, self.y, self._zero, *bufs, self.rules, False)
        _, gsx, gsy, gt = self.hessian(self._zero, *bufs)
        return self._adjoint_in_place(gsx, gsy, gt)  # the hessian's own buffers

    def gradient_at(self, z: np.ndarray, q: np.ndarray, fixed: np.ndarray | None = None) -> np.ndarray:
        """``Bᵀ H march(z, q, fixed)``: half the gradient of E over q."""
        sx, sy, t = self.march(z, q, fixed)
        _, gsx, gsy, gt = self.hessian(z, sx, sy, t)
        return self.adjoint(gsx, gsy, gt)

    # ----------------------------------------------------------------- preconditioner
    def _scales(self):
        """Per-node scale of each parameter kind: ``h sx``, ``k sy``, ``h k t`` are in units of z."""
        hn = node_spacing(self.x)[:, None] * np.ones((1, self.n + 1))
        kn = np.ones((self.m + 1, 1)) * node_spacing(self.y)[None, :]
        hk = np.zeros((self.m + 1, self.n + 1))
        hk[: self.m, : self.n] = np.diff(self.x)[:, None] * np.diff(self.y)[None, :]
        return hn, kn, hk

    def column_norms(self, samples: int = _SAMPLES) -> np.ndarray:
        """Squared norms of the scaled march's columns ``‖S B e_a‖²`` (the preconditioner).

        Exact at the ends of every side group and at ``samples`` points in between,
        piecewise linear in the position along the side elsewhere (one march per
        sample; the norms vary slowly along a side).
        """
        hn, kn, hk = self._scales()
        out = np.empty(self.size)
        fi, fj, kinds = self.fi[self.free], self.fj[self.free], self.kind[self.free]
        side = np.where(fj == 0, 0, np.where(fi == 0, 1, np.where(fi == self.m, 2, 3)))
        for kind in (SX, SY, TW):
            for s in range(4):
                members = np.flatnonzero((kinds == kind) & (side == s))
                if members.size == 0:
                    continue
                L = members.size
                pick = np.unique(
                    np.r_[0, 1, 2, L - 3, L - 2, L - 1, np.linspace(0, L - 1, samples).round()]
                    .clip(0, L - 1)
                    .astype(int)
                )
                vals = np.empty(pick.size)
                for r, a in enumerate(pick):
                    e = np.zeros(self.size)
                    e[members[a]] = 1.0
                    sx, sy, t = self.march(self._zero, e)
                    vals[r] = np.sum((hn * sx) ** 2) + np.sum((kn * sy) ** 2) + np.sum((hk * t) ** 2)
                out[members] = np.interp(np.arange(L), pick, vals)
        return out

    def gram(self, q: np.ndarray) -> np.ndarray:
        """``Bᵀ S² B q``: the Gram matrix of the scaled march (S scales sx, sy, t to units of z)."""
        if not hasattr(self, "_w"):
            hx, ky = node_spacing(self.x), node_spacing(self.y)
            self._w = (hx * hx, ky * ky, np.diff(self.x) ** 2, np.diff(self.y) ** 2)
            self._gram_buffers = tuple(np.empty((self.m + 1, self.n + 1)) for _ in range(3))
            self._gram_full = np.zeros(len(self.kind))
            self._gram_out = np.empty(len(self.kind))
            self._columns = (
                np.searchsorted(np.sort(self.fi), np.arange(self.m + 2)),
                np.argsort(self.fi, kind="stable"),
            )
        self._gram_full[self.free] = q
        gram_kernel(
            self.x,
            self.y,
            self.kind,
            self.fi,
            self.fj,
            *self._columns,
            self._gram_full,
            self.rules,
            self._w,
            *self._gram_buffers,
            self._gram_out,
        )
        return self._gram_out[self.free]

    def _gram_solve(self, r: np.ndarray, dinv: np.ndarray, steps: int) -> np.ndarray:
        """Jacobi-preconditioned CG on ``Bᵀ S² B y = r`` from y = 0: at most ``steps`` steps,
        fewer once the relative residual is below :data:`INNER_TOL`."""
        y = np.zeros_like(r)
        res = r.copy()
        s = dinv * res
        d = s.copy()
        rs = float(res @ s)
        stop = (INNER_TOL**2) * rs
        self.inner_steps = 0
        for _ in range(steps):
            if rs <= stop:
                break
            self.inner_steps += 1
            Md = self.gram(d)
            dMd = float(d @ Md)
            if dMd <= 0.0 or rs <= 0.0:
                break
            alpha = rs / dMd
            y += alpha * d
            res -= alpha * Md
            s = dinv * res
            rs_new = float(res @ s)
            d = s + (rs_new / rs) * d
            rs = rs_new
        return y

    # ----------------------------------------------------------------- the solve
    def minimise(
        self,
        z: np.ndarray,
        tol: float = TOL,
        maxiter: int | None = None,
        inner: int | None = None,
        fixed: np.ndarray | None = None,
    ):
        """Free seeds q minimising ``E(march(z, q, fixed))`` by preconditioned conjugate gradients.

        Flexible CG on ``Bᵀ H B q = −Bᵀ H march(z, 0, fixed)``.  The preconditioner is
        Jacobi-CG on the Gram matrix ``Bᵀ S² B`` of the scaled
        march, at most ``inner`` steps, to the relative residual :data:`INNER_TOL`
        (E is within a factor of about 40 of ``‖S B q‖²`` on the C¹ space,
        and a Gram product costs two marches, a tenth of an energy product).
        Stops when ``‖Bᵀ H march(z, q)‖ <= tol ‖Bᵀ H march(z, 0)‖`` (relative
        residual of the reduced normal equations); raises
        :class:`~trispline_core.ConvergenceError` after ``maxiter`` iterations.  Returns ``(q, SolverInfo)``.
        """
        start = time.perf_counter()
        maxiter = MAXITER if maxiter is None else int(maxiter)
        inner = INNER if inner is None else int(inner)
        q = np.zeros(self.size)
        r = -self.gradient_at(z, q, fixed)
        b_norm = float(np.linalg.norm(r))
        if b_norm == 0.0 or self.size == 0:
            return q, SolverInfo("iterative", 0, 0.0, tol, self.size, time.perf_counter() - start)
        dinv = 1.0 / self.column_norms()
        s = self._gram_solve(r, dinv, inner)
        total_inner = self.inner_steps
        d = s.copy()
        rel = 1.0
        for it in range(1, maxiter + 1):
            Ad = self.reduced(d)
            rs = float(r @ s)
            alpha = rs / float(d @ Ad)
            q += alpha * d
            r_new = r - alpha * Ad
            rel = float(np.linalg.norm(r_new)) / b_norm
            if rel <= tol:
                return q, SolverInfo("iterative", it, rel, tol, self.size, time.perf_counter() - start, total_inner)
            s_new = self._gram_solve(r_new, dinv, inner)
            total_inner += self.inner_steps
            beta = float(s_new @ (r_new - r)) / rs  # Polak–Ribière: the preconditioner varies
            d = s_new + max(beta, 0.0) * d
            r, s = r_new, s_new
        raise ConvergenceError(
            f"the iterative global solve did not reach the relative residual {tol:g} in "
            f"{maxiter} conjugate-gradient iterations (reached {rel:.3g}) on this "
            f"{self.m}×{self.n}-cell grid; use solver='direct' (grids up to "
            "DIRECT_MAX_NODES nodes), or smooth (smoothing='auto'), which measured "
            "data need anyway"
        )


def fit_iterative(x, y, z, sxn, syn, quadratic, tol: float, seeds: Seeds):
    """Interpolating global fit with the prescribed derivatives ``sxn, syn`` (NaN: none).

    ``quadratic = (z0, sx0, sy0)`` is the least-squares quadratic of the data (node
    arrays; zero energy, so it is split off and added back exactly); ``seeds`` from
    :func:`.seeds.plan`.  Returns ``(sx, sy, info)`` at the nodes.
    """
    z0, sx0, sy0 = quadratic
    space = NullSpace(x, y, seeds)
    fixed = np.zeros(len(space.kind))
    for kind, arr in ((SX, sxn - sx0), (SY, syn - sy0)):
        sel = (space.kind == kind) & ~seeds.free
        fixed[sel] = arr[space.fi[sel], space.fj[sel]]
    if not np.all(np.isfinite(fixed)):  # a seed marked fixed without a value: a bug
        raise RuntimeError("internal error: a fixed seed of the march has no prescribed value")
    d = np.ascontiguousarray(z - z0)
    q, info = space.minimise(d, tol, fixed=fixed)
    sx, sy, _ = space.march(d, q, fixed)
    return sx + sx0, sy + sy0, info
