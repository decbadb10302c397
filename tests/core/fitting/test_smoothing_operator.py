"""The stencil operator's compiled product against the same rule one node element at a time."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core.fitting import smoothing_operator as so


def _one_at_a_time(op, g):
    """``K g`` node element by node element: the table row of the element's class, neighbours
    outside the grid left out, the sum in the stencil's order, the data part as the kernel
    writes it for interior and for edge elements (the rule before the interior was summed
    four elements at a time)."""
    M, N = op.shape
    g = g.reshape(M, N)
    r = so.RADIUS
    wz = op.w * ((g[:-1, :-1] + g[1:, 1:]) / 3.0 + (g[1:, :-1] + g[:-1, 1:]) / 6.0)
    out = np.empty((M, N))
    for a in range(M):
        for b in range(N):
            acc = 0.0
            for p in range(-r, r + 1):
                for q in range(-r, r + 1):
                    if 0 <= a + p < M and 0 <= b + q < N:
                        acc += op.table[op.ca[a], op.cb[b], p + r, q + r] * g[a + p, b + q]
            if so.MARGIN <= a < M - so.MARGIN and so.MARGIN <= b < N - so.MARGIN:  # interior: no bounds
                out[a, b] = op.lam * acc + (wz[a, b] + wz[a - 1, b - 1]) / 3.0 + (wz[a - 1, b] + wz[a, b - 1]) / 6.0
                continue
            d = 0.0
            for p in range(2):
                for q in range(2):
                    i, j = a - p, b - q
                    if 0 <= i < M - 1 and 0 <= j < N - 1:
                        d += wz[i, j] / 3.0 if p == q else wz[i, j] / 6.0
            out[a, b] = op.lam * acc + d
    return out.ravel()


@pytest.mark.parametrize("m,n", [(11, 11), (12, 17), (13, 14), (15, 16), (27, 13)])
def test_the_product_is_the_one_at_a_time_rule_bit_for_bit(rng, m, n):
    """Interior widths 1 to 16 node elements: the blocks of four and every remainder."""
    w = rng.uniform(0.0, 1.5, (m + 1, n + 1))
    w[rng.random(w.shape) < 0.1] = 0.0  # voids
    op = so.StencilOperator(m, n, w, 10.0 ** rng.uniform(-3, 6))
    g = rng.normal(size=op.size)
    got, want = op(g), _one_at_a_time(op, g)
    assert np.array_equal(got.view(np.uint64), want.view(np.uint64))
