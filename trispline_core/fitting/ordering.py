"""Nested-dissection ordering of the global KKT system from the grid positions of its unknowns.

Why
---
The direct global solve (:mod:`.direct`) factorises ``K = [[H, Aᵀ], [A, −εI]]``
whose unknowns (S10, S01 and, when smoothing, z at the nodes) and constraint rows
(one per interior edge, one per prescribed slope) all sit at a place of the grid.
SuperLU's COLAMD does not see that geometry: its factors of these systems hold
1.4 (smoothing) to 3 (interpolation) times the entries of a nested-dissection
factor, and its partial pivoting, meant for unsymmetric matrices, swaps rows.
On a 2-D grid graph nested dissection is the classical choice (George 1973):
O(N log N) fill and O(N^1.5) flops; the symmetric order lets SuperLU keep its
pivots on the diagonal (``SymmetricMode``).

How
---
Every unknown carries a point (its node's indices).  Level by level, every
current domain is cut at the median of its longer extent into halves 0 and 1;
the separator is read off the *matrix graph*, not a guessed band width: it is
the set of vertices of one half with a neighbour in the other (whichever half
gives the smaller set), so removing it disconnects the halves whatever the
stencil (H couples nodes two grid steps apart, so a separator is two node lines
wide).  Domains of at most :data:`LEAF_SIZE` vertices stop.  The order lists both
halves of a domain (recursively) before its separator, a post-order of the
dissection tree, so the top separator comes last; ties keep the input order.

The constraints (:func:`saddle_point_order`) either join the graph at the mean
position of their unknowns (fewest fill; a constraint eliminated before its
unknowns has the pivot −ε and acts as a penalty 1/ε, harmless only when H is well
scaled, as in interpolation) or are put right after the last of their unknowns,
so that every constraint pivot is ``−ε − a H⁻¹ aᵀ`` over eliminated unknowns,
bounded away from zero (about twice the fill; needed when smoothing, where the
scales of H span many decades).

Cost
----
Each level is a few vectorised passes over the edge list, O(nnz) time and
memory, about log2(n / LEAF_SIZE) levels: a fraction of the factorisation it
orders (``benchmarks/bench_direct.py`` times whole fits).
"""

from __future__ import annotations

import numpy as np

__all__ = ["LEAF_SIZE", "nested_dissection", "saddle_point_order", "grid_order", "grid_points", "spd_solver"]

#: Domains with at most this many vertices are not cut further.
LEAF_SIZE = 64


def nested_dissection(
    indptr: np.ndarray, indices: np.ndarray, points: np.ndarray, *, leaf_size: int = LEAF_SIZE
) -> np.ndarray:
    """Nested-dissection permutation of a symmetric sparsity graph with vertex coordinates.

    Parameters
    ----------
    indptr, indices : (n+1,), (nnz,) int arrays
        CSR (or CSC) pattern of a structurally symmetric n×n matrix; the diagonal
        may be present or not.
    points : (n, 2) array_like
        A coordinate of each vertex (grid position); domains are cut along the
        longer side of their bounding box.
    leaf_size : int
        Domains of at most this many vertices are not cut further.

    Returns
    -------
    perm : (n,) int64 array
        New-to-old order: ``K[perm][:, perm]`` is the reordered matrix, with both
        halves of every domain before that domain's separator.
    """
    points = np.asarray(points, dtype=float)
    n = points.shape[0]
    if points.shape != (n, 2) or len(indptr) != n + 1:
        raise ValueError(f"`points` must have shape ({len(indptr) - 1}, 2), got {points.shape}")
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    leaf_size = max(int(leaf_size), 1)
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(indptr))
    cols = np.asarray(indices, dtype=np.int64)
    keep = rows != cols
    u, v = rows[keep], cols[keep]
    domain = np.zeros(n, dtype=np.int64)  # −1: ordered (separator or leaf)
    digits = []  # per level: 0/1 = half, 2 = ends here
    if n <= leaf_size:
        domain[:] = -1
    while np.any(domain >= 0):
        active = np.flatnonzero(domain >= 0)
        _, dom = np.unique(domain[active], return_inverse=True)  # domains numbered 0, 1, …
        count = np.bincount(dom)
        # bounding boxes and the longer axis of every domain
        lo = np.full((count.size, 2), np.inf)
        hi = np.full((count.size, 2), -np.inf)
        for a in (0, 1):
            np.minimum.at(lo[:, a], dom, points[active, a])
            np.maximum.at(hi[:, a], dom, points[active, a])
        axis = np.argmax(hi - lo, axis=1)
        point_like = (hi - lo).max(axis=1) == 0  # all vertices at one point: cannot be cut
        coord = points[active, axis[dom]]
        # median cut along that axis
        order = np.lexsort((coord, dom))
        start = np.r_[0, np.cumsum(count)[:-1]]
        cut = coord[order[start + count // 2]]
        low = lo[np.arange(count.size), axis]
        flat = cut == low  # the median sits on the lowest line
        side_a = np.where(flat[dom], coord > cut[dom], coord >= cut[dom]).astype(np.int8)
        side = np.zeros(n, dtype=np.int8)
        side[active] = side_a
        # separator: vertices of one half with a neighbour in the other half, same domain
        inside = (domain[u] >= 0) & (domain[u] == domain[v])
        u, v = u[inside], v[inside]  # edges between domains are never needed again
        cross = side[u] != side[v]
        touch = np.zeros(n, dtype=bool)
        touch[u[cross]] = True
        sep_size = np.zeros((count.size, 2), dtype=np.int64)
        t = touch[active]
        np.add.at(sep_size, (dom[t], side_a[t]), 1)
        sep_half = np.argmin(sep_size, axis=1)
        sep = t & (side_a == sep_half[dom])
        side_a[point_like[dom]] = 0
        digit = np.full(n, 2, dtype=np.int8)
        digit[active] = np.where(sep, 2, side_a)
        digits.append(digit)
        # new domains; separators and small domains are done
        new = np.where(sep, -1, 2 * dom + side_a)
        label, new_ids = np.unique(new, return_inverse=True)
        if label[0] == -1:
            new_ids = new_ids - 1
        sizes = np.bincount(new_ids[new_ids >= 0], minlength=max(int(new_ids.max()) + 1, 0))
        done = sep | (sizes[np.maximum(new_ids, 0)] <= leaf_size) | point_like[dom]
        domain[active] = np.where(done, -1, new_ids)
    if not digits:
        return np.arange(n, dtype=np.int64)
    # post-order: compare digit strings level by level, 0 < 1 < 2 (2 = "the separator of this domain")
    keys = [np.arange(n)] + digits[::-1]
    return np.lexsort(keys).astype(np.int64)


def grid_points(M: int, N: int) -> np.ndarray:
    """The points of the unknowns of an ``M × N`` grid, one per unknown in row-major order (for
    :func:`nested_dissection`)."""
    A, B = np.meshgrid(np.arange(M), np.arange(N), indexing="ij")
    return np.c_[A.ravel(), B.ravel()].astype(float)


def spd_solver(K, perm: np.ndarray):
    """``solve(b) = K⁻¹ b`` for a symmetric positive definite sparse ``K``, factorised by SuperLU in
    the order ``perm`` (:func:`nested_dissection`) with diagonal pivots (``SymmetricMode``).
    Raises SuperLU's RuntimeError when ``K`` is singular."""
    from scipy.sparse.linalg import splu

    lu = splu(K[perm][:, perm].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0, options=dict(SymmetricMode=True))

    def solve(b: np.ndarray) -> np.ndarray:
        out = np.empty_like(b)
        out[perm] = lu.solve(np.ascontiguousarray(b[perm]))
        return out

    return solve


def saddle_point_order(
    h_indptr: np.ndarray,
    h_indices: np.ndarray,
    a_indptr: np.ndarray,
    a_indices: np.ndarray,
    points: np.ndarray,
    *,
    constraints_last: bool = True,
    leaf_size: int = LEAF_SIZE,
) -> np.ndarray:
    """Nested-dissection order of ``K = [[H, Aᵀ], [A, −εI]]`` from the unknowns' grid positions.

    Parameters
    ----------
    h_indptr, h_indices : (nv+1,), (nnz,) int arrays
        CSR pattern of the nv×nv block ``H`` (structurally symmetric); with
        ``constraints_last`` that of ``H + AᵀA``, so that unknowns sharing a
        constraint are neighbours (a missing edge costs fill, never correctness).
    a_indptr, a_indices : (nc+1,), (nnzA,) int arrays
        CSR pattern of the nc×nv constraint block ``A``.
    points : (nv, 2) array_like
        Grid position of every unknown.
    constraints_last : bool
        ``True``: dissect the graph of the unknowns only and put every
        constraint right after the last of its unknowns, so that no constraint
        pivot is ever the bare −ε: the safe order.  ``False``: dissect the whole
        graph of ``K``, a constraint sitting at the mean position of its unknowns;
        about half the fill, but constraints may be eliminated before their unknowns
        (then act as penalties 1/ε), which only suits a well-scaled ``H``.
    leaf_size : int
        See :func:`nested_dissection`.

    Returns
    -------
    perm : (nv + nc,) int64 array
        New-to-old order of ``K``'s rows and columns (constraint ``r`` is ``nv + r``).
    """
    points = np.asarray(points, dtype=float)
    nv, nc = len(h_indptr) - 1, len(a_indptr) - 1
    a_indptr = np.asarray(a_indptr, dtype=np.int64)
    a_indices = np.asarray(a_indices, dtype=np.int64)
    a_rows = np.repeat(np.arange(nc, dtype=np.int64), np.diff(a_indptr))
    h_cols = np.asarray(h_indices, dtype=np.int64)
    if not constraints_last:
        # the graph of K: H's edges and unknown–constraint edges both ways
        h_rows = np.repeat(np.arange(nv, dtype=np.int64), np.diff(h_indptr))
        rows = np.r_[h_rows, a_indices, nv + a_rows]
        cols = np.r_[h_cols, nv + a_rows, a_indices]
        size = np.maximum(np.bincount(a_rows, minlength=nc), 1)
        centre = np.stack(
            [np.bincount(a_rows, weights=points[a_indices, k], minlength=nc) / size for k in (0, 1)], axis=1
        )
        indptr, indices = _csr_pattern(rows, cols, nv + nc)
        return nested_dissection(indptr, indices, np.vstack([points, centre]), leaf_size=leaf_size)
    order = nested_dissection(h_indptr, h_cols, points, leaf_size=leaf_size)
    rank = np.empty(nv, dtype=np.int64)
    rank[order] = np.arange(nv)
    last = np.full(nc, -1, dtype=np.int64)
    if a_indices.size:
        np.maximum.at(last, a_rows, rank[a_indices])
    # unknowns at their rank, each constraint just after its last unknown (ties: input order)
    key = np.r_[rank, last]
    kind = np.r_[np.zeros(nv, dtype=np.int8), np.ones(nc, dtype=np.int8)]
    return np.lexsort((np.arange(nv + nc), kind, key)).astype(np.int64)


def _csr_pattern(rows: np.ndarray, cols: np.ndarray, n: int):
    """``indptr, indices`` of the n×n pattern with entries ``(rows, cols)`` (duplicates kept)."""
    order = np.argsort(rows, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=n), out=indptr[1:])
    return indptr, cols[order]


def grid_order(M: int, N: int, radius: int = 3, leaf_size: int = LEAF_SIZE) -> np.ndarray:
    """Nested-dissection order of the unknowns of an ``M × N`` grid (row-major, unknown ``a N + b``)
    coupled within ``radius`` grid steps, from the grid alone: the longer side is cut by a
    separator ``radius`` lines wide, both halves come first, recursively (what
    :func:`nested_dissection` finds from a matrix's pattern, without reading one).
    """
    order_parts = []

    def cut(a0, a1, b0, b1):
        if (a1 - a0) * (b1 - b0) <= leaf_size or max(a1 - a0, b1 - b0) <= 2 * radius + 1:
            order_parts.append((a0, a1, b0, b1))
            return
        if a1 - a0 >= b1 - b0:
            mid = (a0 + a1 - radius) // 2
            cut(a0, mid, b0, b1)
            cut(mid + radius, a1, b0, b1)
            order_parts.append((mid, mid + radius, b0, b1))
        else:
            mid = (b0 + b1 - radius) // 2
            cut(a0, a1, b0, mid)
            cut(a0, a1, mid + radius, b1)
            order_parts.append((a0, a1, mid, mid + radius))

    import sys

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        cut(0, M, 0, N)
    finally:
        sys.setrecursionlimit(limit)
    idx = np.arange(M * N, dtype=np.int64).reshape(M, N)
    return np.concatenate([idx[a0:a1, b0:b1].ravel() for a0, a1, b0, b1 in order_parts])
