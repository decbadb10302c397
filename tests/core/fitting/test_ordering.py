"""Nested-dissection order of the direct solve's KKT system (fit/ordering.py)."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core.fitting.ordering import nested_dissection, saddle_point_order


def _stencil_graph(rows, cols, reach):
    """CSR pattern (and SPD matrix) of a grid coupling nodes up to ``reach`` steps apart."""
    import scipy.sparse as sps

    I, J = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    r, c = [], []
    for di in range(-reach, reach + 1):
        for dj in range(-reach, reach + 1):
            ok = (I + di >= 0) & (I + di < rows) & (J + dj >= 0) & (J + dj < cols)
            r.append((I * cols + J)[ok])
            c.append(((I + di) * cols + J + dj)[ok])
    r, c = np.concatenate(r), np.concatenate(c)
    M = sps.csr_matrix((np.where(r == c, 30.0, -0.1), (r, c)), shape=(rows * cols,) * 2)
    return M, np.stack([I.ravel(), J.ravel()], axis=1)


@pytest.mark.parametrize("rows, cols, reach", [(31, 37, 1), (40, 40, 2), (1, 9, 1)])
def test_nested_dissection_is_a_fill_reducing_permutation(rows, cols, reach):
    from scipy.sparse.linalg import splu

    M, points = _stencil_graph(rows, cols, reach)
    perm = nested_dissection(M.indptr, M.indices, points, leaf_size=8)
    np.testing.assert_array_equal(np.sort(perm), np.arange(rows * cols))
    if rows == 1:
        return
    fill = {}
    for name, p in (("nested", perm), ("natural", np.arange(rows * cols))):
        lu = splu(M[p][:, p].tocsc(), permc_spec="NATURAL", diag_pivot_thresh=0.0)
        fill[name] = lu.L.nnz
    assert fill["nested"] < 0.8 * fill["natural"]


def test_saddle_point_order_puts_constraints_after_their_unknowns():
    import scipy.sparse as sps

    rng = np.random.default_rng(3)
    M, points = _stencil_graph(9, 8, 2)
    A = sps.random(40, M.shape[0], density=0.03, random_state=4, format="csr")
    A = (A + sps.csr_matrix((np.ones(40), (np.arange(40), rng.integers(0, M.shape[0], 40))), shape=A.shape)).tocsr()
    nv = M.shape[0]
    for last in (True, False):
        perm = saddle_point_order(M.indptr, M.indices, A.indptr, A.indices, points, constraints_last=last)
        np.testing.assert_array_equal(np.sort(perm), np.arange(nv + A.shape[0]))
        rank = np.empty_like(perm)
        rank[perm] = np.arange(perm.size)
        after = [rank[nv + r] > rank[A.indices[A.indptr[r] : A.indptr[r + 1]]].max() for r in range(A.shape[0])]
        assert all(after) if last else not all(after)
