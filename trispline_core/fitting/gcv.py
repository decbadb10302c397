"""λ for ``smoothing='auto'`` by generalised cross-validation (GCV) over direct solves.

GCV(λ) = N ‖d − ẑ‖² / (N − tr M_λ)², ẑ = M_λ d the fitted node values: a coarse
scan over ``log10 λ`` and a golden-section refinement; tr M_λ is exact up to
:data:`_EXACT_TRACE` nodes (N solves per λ) and a Hutchinson estimate with
:data:`_PROBES` probes above.  Each λ costs one KKT factorisation
(:mod:`.direct`), which is why ``smoothing='auto'`` has its own size limit
(:data:`.solvers.AUTO_MAX_NODES`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["choose_by_gcv"]

_EXACT_TRACE = 300  # up to this many nodes GCV uses the exact trace (N solves per λ)
_PROBES = 24  # Hutchinson probes above that
_SCAN_STEP = 2.0  # GCV scan step in decades of λ (GCV is smooth in log λ; a 1-decade scan chose
# the same λ to 0.01 decade on five datasets, in 28 solves instead of 20)
_GOLDEN_STEPS = 8  # golden-section steps after the scan


def choose_by_gcv(HD, HE, A, b, d, m, n, w, factorise):
    """λ minimising GCV(λ) = n ‖d − ẑ‖²_w / (n − tr M_λ)² (ẑ = M_λ d + const).

    With node weights ``w`` (normalised, zero at voids) the norm is weighted,
    ``n`` counts the weighted nodes and ``M_λ = ∂ẑ/∂d`` has zero columns at
    voids (the weighted GCV of Craven and Wahba).

    A coarse scan over ``log10 λ`` in ``[log10 λ0 − 4, 2]`` (λ0 = 1/((m n)² N), where
    smoothing starts to act at the grid scale) in steps of :data:`_SCAN_STEP`
    decades, then :data:`_GOLDEN_STEPS` golden-section steps in the bracket of the
    best scan point and its two neighbours.

    ``factorise(lam, perm=None)`` returns ``(kkt, scale)``: the factorised KKT system
    of ``HD + λ HE`` (scaled by ``scale``), in the order ``perm`` if given
    (:func:`.direct.smoothing_kkt`).
    """
    N = d.shape[0]  # vector data (N, components): one λ, GCV summed over components
    wd = w if d.ndim == 1 else w[:, None]
    rng = np.random.default_rng(0)
    probes = None if N <= _EXACT_TRACE else rng.choice([-1.0, 1.0], size=(N, _PROBES))
    nv = 3 * N
    known = []  # the pattern of HD + λ HE does not depend on λ > 0: order once

    def score(loglam):
        lam = 10.0**loglam
        kkt, scale = factorise(lam, known[0] if known else None)
        if not known and kkt.perm is not None:
            known.append(kkt.perm)
        zfit = kkt.solve(np.r_[scale * (HD[:, :N] @ d), b])[:N]
        if probes is None:
            tr = 0.0
            for start in range(0, N, 256):
                cols = np.arange(start, min(N, start + 256))
                rhs = np.zeros((nv + A.shape[0], cols.size))
                rhs[cols, np.arange(cols.size)] = scale / N * w[cols]
                tr += np.trace(kkt.solve_once(rhs)[cols])
        else:
            rhs = np.zeros((nv + A.shape[0], probes.shape[1]))
            rhs[:N] = scale / N * w[:, None] * probes
            tr = float(np.mean(np.sum(probes * kkt.solve_once(rhs)[:N], axis=0)))
        n_data = float(np.count_nonzero(w))
        return n_data * float(np.sum(wd * (d - zfit) ** 2)) / max(n_data - tr, 1e-9 * n_data) ** 2

    lo = np.log10(1.0 / ((m * n) ** 2 * N)) - 4
    grid = np.arange(lo, 2.0 + 1e-9, _SCAN_STEP)
    scores = np.array([score(g) for g in grid])
    best = int(np.argmin(scores))
    a, c = grid[max(best - 1, 0)], grid[min(best + 1, len(grid) - 1)]
    golden = (np.sqrt(5) - 1) / 2
    p1, p2 = c - golden * (c - a), a + golden * (c - a)
    f1, f2 = score(p1), score(p2)
    for _ in range(_GOLDEN_STEPS):
        if f1 < f2:
            c, p2, f2 = p2, p1, f1
            p1 = c - golden * (c - a)
            f1 = score(p1)
        else:
            a, p1, f1 = p1, p2, f2
            p2 = a + golden * (c - a)
            f2 = score(p2)
    cands = [(scores[best], grid[best]), (f1, p1), (f2, p2)]
    g, loglam = min(cands)
    return float(10.0**loglam), float(g)
