"""GCV against a brute-force scan of its score, computed here from dense influence matrices.

The score of the smoothing fit ``ẑ = S_λ z`` with node weights ``w`` (mean 1 over the ``n``
nodes with data) is Craven and Wahba's weighted GCV,

    V(λ) = n Σ w (z − ẑ)² / (n − tr S_λ)²,     S_λ = ∂ẑ/∂z,

and the tests build ``S_λ`` column by column from fits of the unit vectors (one vector-valued
fit of the identity: every column by the same operator), independently of :mod:`.gcv`.  On the
direct path (uneven grids) ``smoothing='auto'`` must return the λ that minimises V, its V, and a
λ that moves with the weights; on the local path (uniform grids) the Fourier model's λ must be
close to the minimiser of the exact V.  Grids are small: the dense matrices are exact and cheap.
"""

import numpy as np
import pytest

from trispline_core import smooth
from trispline_core.fitting import gcv as gcv_module
from trispline_core.fitting.problem import make_problem
from trispline_core.fitting.solvers import solve


def _uneven_data(nx, ny, seed=0, sigma=0.05):
    rng = np.random.default_rng(seed)
    x = np.cumsum(np.r_[0.0, 0.6 + rng.random(nx - 1)])
    y = np.cumsum(np.r_[0.0, 0.6 + rng.random(ny - 1)])
    x, y = x / x[-1], 2 * y / y[-1]
    f = np.sin(3 * x)[:, None] * np.cos(2 * y)[None, :] + 0.5 * np.exp(
        -((x[:, None] - 0.6) ** 2 + (y[None, :] - 1.1) ** 2) * 8
    )
    return x, y, f + sigma * rng.standard_normal(f.shape)


def _weights(shape, seed=1):
    rng = np.random.default_rng(seed)
    w = np.exp(1.2 * rng.standard_normal(shape))  # weights over a factor of ~50
    return w / w.mean()


def influence(x, y, lam, w, solver="auto"):
    """``S_λ`` (N × N): column l is the fitted node values of the l-th unit vector (the solve of
    :func:`~trispline_core.smooth` without its report, which would measure each of the N components)."""
    N = x.size * y.size
    eye = np.eye(N).reshape(x.size, y.size, N)
    sol = solve(make_problem(x, y, eye, smoothing=lam, weights=w, solver=solver))
    assert np.isclose(sol.smoothing, lam)
    return sol.z.reshape(N, N)


def score(x, y, z, lam, w, solver="auto"):
    """V(λ) from the dense influence matrix (independently of :mod:`.gcv`)."""
    w = np.ones(z.shape) if w is None else w
    S = influence(x, y, lam, w, solver)
    zf = S @ z.ravel()
    n = float(np.count_nonzero(w))
    return n * float(np.sum(w.ravel() * (z.ravel() - zf) ** 2)) / (n - np.trace(S)) ** 2


def scan(x, y, z, w, lo, hi, step, solver="auto"):
    grid = np.arange(lo, hi + 1e-9, step)
    return grid, np.array([score(x, y, z, 10.0**g, w, solver) for g in grid])


def brute_force_minimum(x, y, z, w, centre, solver="auto", half=1.0):
    """``(log10 λ*, V(λ*))`` near ``10**centre``: a scan in quarter decades over ``centre ± half``,
    then in 0.04 decades around its best point (V is smooth in log λ)."""
    grid, values = scan(x, y, z, w, centre - half, centre + half, 0.25, solver)
    best = int(np.argmin(values))
    assert 0 < best < grid.size - 1, "the optimum must be inside the scan"
    fine, fvalues = scan(x, y, z, w, grid[best] - 0.2, grid[best] + 0.2, 0.04, solver)
    b = int(np.argmin(fvalues))
    return fine[b], fvalues[b]


@pytest.mark.parametrize("weighted", [False, True], ids=["unweighted", "weighted"])
def test_direct_gcv_finds_the_minimiser_of_its_score(weighted):
    """Exact trace (N <= 300).  Kills ``n + tr`` for ``n − tr``, the flipped golden-section comparison,
    and the weights dropped from the trace's right-hand side."""
    x, y, z = _uneven_data(8, 7)
    w = _weights(z.shape) if weighted else None
    assert x.size * y.size <= gcv_module._EXACT_TRACE
    s, report = smooth(x, y, z, smoothing="auto", weights=w)
    assert report.solver == "direct" and report.smoothing_by == "gcv"
    lam = report.smoothing
    # the reported score is the score of the λ used
    assert report.gcv == pytest.approx(score(x, y, z, lam, w), rel=1e-6)
    # the λ is the brute-force minimiser (to the golden section's last bracket, ~0.09 decade)
    best, vbest = brute_force_minimum(x, y, z, w, np.log10(lam))
    assert abs(np.log10(lam) - best) < 0.1
    assert report.gcv <= vbest * (1 + 1e-3)
    # and a local minimum: a sixth of a decade either way scores higher
    for step in (-1 / 6, 1 / 6):
        assert score(x, y, z, lam * 10**step, w) > report.gcv


def test_direct_gcv_weights_enter_the_choice():
    """The weighted score has another minimiser than the unweighted one, and GCV follows it."""
    x, y, z = _uneven_data(8, 7)
    w = _weights(z.shape, seed=5)
    _, plain = smooth(x, y, z, smoothing="auto")
    _, weighted = smooth(x, y, z, smoothing="auto", weights=w)
    best_plain, _ = brute_force_minimum(x, y, z, None, np.log10(plain.smoothing))
    best_w, _ = brute_force_minimum(x, y, z, w, np.log10(weighted.smoothing))
    assert abs(best_plain - best_w) > 0.3  # the weights move the optimum ...
    assert abs(np.log10(plain.smoothing) - best_plain) < 0.1
    assert abs(np.log10(weighted.smoothing) - best_w) < 0.1  # ... and GCV moves with it


def test_direct_gcv_with_the_trace_estimate_finds_the_minimiser():
    """N > 300: Hutchinson's trace estimate (24 probes).  Its score is within the estimate's error of the
    exact one, and the λ near the exact minimiser; with weights, which enter the estimate."""
    x, y, z = _uneven_data(19, 17, seed=2, sigma=0.1)
    assert x.size * y.size > gcv_module._EXACT_TRACE
    w = _weights(z.shape, seed=3)
    s, report = smooth(x, y, z, smoothing="auto", weights=w)
    assert report.solver == "direct"
    lam = report.smoothing
    exact = score(x, y, z, lam, w)
    assert report.gcv == pytest.approx(exact, rel=0.05)
    # a local minimum of the exact score at the estimate's resolution (each exact score is 323 solves)
    for step in (-0.5, 0.5):
        assert score(x, y, z, lam * 10**step, w) > exact


def test_local_gcv_is_close_to_the_minimiser_of_the_exact_score():
    """Uniform grids: λ from the Fourier model of the operator (a few FFTs), which ignores the boundary
    rows.  On 13² nodes its exact score (influence matrix of the direct solve of the same problem) is
    within 25 % of the minimum of a quarter-decade scan (measured: 14 %; the curve is flat there, its
    best point a decade away)."""
    x = np.linspace(0.0, 1.0, 13)
    rng = np.random.default_rng(7)
    f = np.sin(3 * x)[:, None] * np.cos(2 * x)[None, :] + 0.5 * np.exp(
        -((x[:, None] - 0.6) ** 2 + (x[None, :] - 0.4) ** 2) * 8
    )
    z = f + 0.05 * rng.standard_normal(f.shape)
    s, report = smooth(x, x, z, smoothing="auto")
    assert report.solver == "local" and report.smoothing_by == "gcv"
    lam = report.smoothing
    _, values = scan(x, x, z, None, np.log10(lam) - 1.0, np.log10(lam) + 1.5, 0.25, solver="direct")
    assert score(x, x, z, lam, None, solver="direct") <= 1.25 * values.min()


def test_local_gcv_with_weights_is_near_the_best_lambda_for_the_true_surface():
    """Uniform grids with weights over a factor ~1000 and noise σ/√w: the Fourier model chooses λ from
    the data alone (the weights enter the fit, not the model; binning them into the model's trace and
    residual was tried and measured worse: 11× the best error on 151² nodes), and the fit's error against
    the true surface is within 10 % of the best λ of a half-decade scan (measured 2.2 %).  The weights
    matter: the same λ without them is 5.7× worse."""
    n = 101
    x = np.linspace(0.0, 1.0, n)
    rng = np.random.default_rng(11)

    def truth(a, b):
        return np.sin(5 * a)[:, None] * np.cos(4 * b)[None, :] + 0.5 * np.exp(
            -((a[:, None] - 0.6) ** 2 + (b[None, :] - 0.4) ** 2) * 20
        )

    w = np.exp(2.0 * rng.standard_normal((n, n)))
    w /= w.mean()
    z = truth(x, x) + 0.05 / np.sqrt(w) * rng.standard_normal((n, n))
    xe = np.linspace(0.0, 1.0, 301)

    def error(lam, weights):
        s, _ = smooth(x, x, z, smoothing=lam, weights=weights)
        return float(np.sqrt(np.mean((s.grid(xe, xe) - truth(xe, xe)) ** 2)))

    _, report = smooth(x, x, z, smoothing="auto", weights=w)
    assert report.solver == "local" and report.smoothing_by == "gcv"
    lam = report.smoothing
    best = min(error(lam * 10.0**g, w) for g in np.arange(-2.0, 2.01, 0.5))
    assert error(lam, w) <= 1.10 * best
    assert error(lam, None) > 2.0 * error(lam, w)
