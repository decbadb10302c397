"""fitting/circulant.py: the interpolating fit on a grid closed both ways, by the FFT, against the KKT solve.

The FFT solve must give the KKT factorisation's answer (the same minimiser of the energy under the
same C¹ rows), for vector and scalar data and for cells that are not square, and must refuse
(return None, so that the KKT system is factorised) an operator that is not translation invariant.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse.linalg import lsqr

from trispline_core import grid_parameters, interpolate
from trispline_core.fitting import circulant, direct

#: the solvers themselves (the tests below replace them in the modules, one fit at a time)
_REAL_FFT, _REAL_KKT = circulant.closed_solve, direct._interpolating_solve


def _torus(m, n, R=30.0, r=10.0):
    a, c = np.linspace(0, 2 * np.pi, m + 1), np.linspace(0, 2 * np.pi, n + 1)
    A, C = np.meshgrid(a, c, indexing="ij")
    P = np.stack([(R + r * np.cos(C)) * np.cos(A), (R + r * np.cos(C)) * np.sin(A), r * np.sin(C) + 0.3 * A * 0], -1)
    P[..., 2] += 2.0 * np.sin(3 * A) * np.cos(C)  # not a surface of revolution
    P[-1], P[:, -1] = P[0], P[:, 0]
    return P


def _both(x, y, z, monkeypatch, periodic=(True, True)):
    """The fit by the FFT and by the KKT factorisation (the FFT refused), and the energy ``‖G q‖²`` of each."""
    seen = {}
    real_fft, real_kkt = _REAL_FFT, _REAL_KKT

    def fft(G, A, b, d, shape, closed):
        seen.update(G=G, A=A, b=b, d=d)
        seen["fft"] = out = real_fft(G, A, b, d, shape, closed)
        return out

    def kkt(G, A, b, d, N, shape, factor):
        seen["kkt"] = out = real_kkt(G, A, b, d, N, shape, factor)
        return out

    monkeypatch.setattr(circulant, "closed_solve", fft)
    monkeypatch.setattr(direct, "_interpolating_solve", kkt)
    fast, report = interpolate(x, y, z, method="global", periodic=periodic)
    assert seen["fft"] is not None and "kkt" not in seen, "the FFT solve was not used"
    monkeypatch.setattr(circulant, "closed_solve", lambda *args: None)
    slow, _ = interpolate(x, y, z, method="global", periodic=periodic)
    G, A, b, d = (seen[k] for k in "GAbd")
    energy = {}
    for name in ("fft", "kkt"):
        q = np.concatenate([d, seen[name]])
        energy[name] = float(np.sum((G @ q) ** 2))
        assert np.abs(A @ q - b).max() < 1e-12 * max(np.abs(q).max(), 1.0), f"{name} misses the C¹ rows"
    # first-order optimality of the FFT's answer, in every free direction at once (the lines, (0, 0),
    # ±2π/3): the energy's gradient over (S10, S01) lies in the span of the C¹ rows
    N = d.shape[0]
    q = np.concatenate([d, seen["fft"]])
    grad = G[:, N : 3 * N].T @ (G @ q)
    At = A[:, N : 3 * N].T.tocsr()
    for c in range(grad.shape[1] if grad.ndim == 2 else 1):
        g = grad[:, c] if grad.ndim == 2 else grad
        mu = lsqr(At, g, atol=1e-15, btol=1e-15, iter_lim=20000)[0]
        assert np.linalg.norm(At @ mu - g) <= 1e-8 * np.linalg.norm(g)
    return fast, slow, report, energy


def _assert_same(fast, slow, energy, x, y, rel=1e-9):
    """The same minimiser: the same energy to 1e-12 and the same surface to ``rel`` of its size
    (measured: 1e-15 to 2.5e-13).  Before the factorisation's refinement went on while it converges
    (direct.KKT.solve), its answer was the one off: 1.7e-4 of the size on a tube with uneven steps
    along, 3e-5 on cells of aspect 4, 8e-5 in S10 along the energy's flattest direction."""
    assert energy["fft"] <= energy["kkt"] * (1 + 1e-12)
    assert energy["fft"] >= energy["kkt"] * (1 - 1e-12)
    xq = np.linspace(x[0], x[-1], 97)
    yq = np.linspace(y[0], y[-1], 89)
    a, b = fast.grid(xq, yq), slow.grid(xq, yq)
    assert np.abs(a - b).max() <= rel * np.abs(b).max()


def test_torus_through_points_matches_the_kkt_solve(monkeypatch):
    P = _torus(24, 18)
    u, v = grid_parameters(P, "uniform")
    fast, slow, report, energy = _both(u, v, P, monkeypatch)
    assert report.solver == "direct" and report.method == "global" and "by the FFT" in report.why
    _assert_same(fast, slow, energy, u, v)
    assert np.abs(fast(u[:, None], v[None, :]) - P).max() < 1e-12 * np.abs(P).max()  # through every point


@pytest.mark.parametrize(
    "m, n, hx, hy",
    [
        (16, 10, 0.7, 1.9),
        (30, 21, 1.0, 1.0),  # 3 divides m and n: the free modes at ±2π/3
        (9, 14, 2.0, 0.5),  # cells of aspect 4
    ],
)
def test_scalar_data_on_oblong_cells_match_the_kkt_solve(m, n, hx, hy, monkeypatch):
    x, y = hx * np.arange(m + 1.0), hy * np.arange(n + 1.0)
    X, Y = np.meshgrid(2 * np.pi * x / x[-1], 2 * np.pi * y / y[-1], indexing="ij")
    z = np.sin(X) * np.cos(2 * Y) + 0.4 * np.cos(3 * X + Y) + 0.1 * np.sin(X) ** 2
    z[-1], z[:, -1] = z[0], z[:, 0]
    fast, slow, _, energy = _both(x, y, z, monkeypatch)
    _assert_same(fast, slow, energy, x, y)
    # C¹ across both seams: the derivatives at the last row/column are the first's
    assert np.abs(fast.sx[-1] - fast.sx[0]).max() < 1e-12 and np.abs(fast.sy[:, -1] - fast.sy[:, 0]).max() < 1e-12


def test_an_operator_that_is_not_translation_invariant_is_refused(monkeypatch):
    """One C¹ row changed, or one energy row weighted: the measured symbols no longer reproduce the
    matrix, and the solve says None (scaling a C¹ row changes nothing: the rows are normalised)."""
    captured = {}
    real = circulant.interpolating_solve

    def capture(G, A, b, d, shape):
        captured.update(G=G, A=A, b=b, d=d, shape=shape)
        return real(G, A, b, d, shape)

    monkeypatch.setattr(circulant, "interpolating_solve", capture)
    P = _torus(12, 10)
    interpolate(*grid_parameters(P, "uniform"), P, method="global", periodic=(True, True))
    G, A, b, d, shape = (captured[k] for k in ("G", "A", "b", "d", "shape"))
    assert real(G, A, b, d, shape) is not None
    bent = A.tolil(copy=True)
    N = shape[0] * shape[1]
    col = next(c for c in bent.rows[7] if c >= N)  # a coefficient of S10 or S01 (the z part is the right side)
    bent[7, col] = bent[7, col] + 0.1  # one C¹ row not like its neighbours
    assert real(G, bent.tocsr(), b, d, shape) is None
    heavier = G.tolil(copy=True)
    heavier[5, :] = 2.0 * heavier[5, :]
    assert real(heavier.tocsr(), A, b, d, shape) is None


@pytest.mark.parametrize("axis", [0, 1], ids=["closed-along-x", "closed-along-y"])
def test_grids_closed_one_way_match_the_kkt_solve(axis, monkeypatch):
    """A tube of 3-D points closed around (evenly spaced around, uneven along), and scalar data closed
    along one axis: the FFT along the closed direction and one banded solve per frequency."""
    rng = np.random.default_rng(4)
    along = np.cumsum(np.r_[0.0, 0.6 + rng.random(14)])  # the open direction: uneven steps
    around = np.linspace(0, 2 * np.pi, 19)
    if axis == 1:
        A, C = np.meshgrid(along / along[-1], around, indexing="ij")
        periodic = (False, True)
    else:
        C, A = np.meshgrid(around, along / along[-1], indexing="ij")
        periodic = (True, False)
    radius = 1 + 0.3 * A + 0.2 * np.sin(3 * A)
    P = np.stack([radius * np.cos(C), radius * np.sin(C), 4 * A + 0.1 * np.cos(2 * C)], axis=-1)
    if axis == 1:
        P[:, -1] = P[:, 0]
        u, v = along, around
    else:
        P[-1] = P[0]
        u, v = around, along
    fast, slow, report, energy = _both(u, v, P, monkeypatch, periodic)
    _assert_same(fast, slow, energy, u, v)
    assert np.abs(fast(u[:, None], v[None, :]) - P).max() < 1e-12 * np.abs(P).max()
    z = P[..., 2] * P[..., 0]
    fast, slow, _, energy = _both(u, v, z, monkeypatch, periodic)
    _assert_same(fast, slow, energy, u, v)


def test_uneven_steps_around_the_closed_direction_are_left_to_the_factorisation():
    """Rows that are not translates along the closed direction: the one-way FFT declines."""
    captured = {}
    real = circulant.closed_solve

    def capture(G, A, b, d, shape, closed):
        captured["out"] = real(G, A, b, d, shape, closed)
        return captured["out"]

    import unittest.mock

    around = np.r_[0.0, np.cumsum(0.9 + 0.2 * np.random.default_rng(2).random(16))]
    x, y = np.linspace(0.0, 1.0, 9), around
    z = np.cos(2 * np.pi * y / y[-1])[None, :] * (1 + x[:, None])
    with unittest.mock.patch.object(circulant, "closed_solve", capture):
        interpolate(x, y, z, method="global", periodic=(False, True))
    assert captured["out"] is None


def test_the_factorisation_refines_until_its_answer_is_the_minimiser(monkeypatch):
    """The KKT solve's refinement goes on while it converges: on a tube closed around with uneven steps
    along, four fixed steps left first-order optimality at 1.8e-3 (the energy 5e-5 too high); now 1e-12."""
    seen = {}

    def kkt(G, A, b, d, N, shape, factor):
        seen.update(G=G, A=A, d=d)
        seen["s"] = out = _REAL_KKT(G, A, b, d, N, shape, factor)
        return out

    monkeypatch.setattr(circulant, "closed_solve", lambda *args: None)
    monkeypatch.setattr(direct, "_interpolating_solve", kkt)
    rng = np.random.default_rng(4)
    along = np.cumsum(np.r_[0.0, 0.6 + rng.random(14)])
    around = np.linspace(0, 2 * np.pi, 19)
    A, C = np.meshgrid(along / along[-1], around, indexing="ij")
    radius = 1 + 0.3 * A + 0.2 * np.sin(3 * A)
    z = (4 * A + 0.1 * np.cos(2 * C)) * radius * np.cos(C)
    z[:, -1] = z[:, 0]
    interpolate(along, around, z, method="global", periodic=(False, True))
    G, A, d = seen["G"], seen["A"], seen["d"]
    N = d.shape[0]
    grad = G[:, N : 3 * N].T @ (G @ np.concatenate([d, seen["s"]]))
    At = A[:, N : 3 * N].T.tocsr()
    mu = lsqr(At, grad, atol=1e-15, btol=1e-15, iter_lim=50000)[0]
    assert np.linalg.norm(At @ mu - grad) <= 1e-9 * np.linalg.norm(grad)
