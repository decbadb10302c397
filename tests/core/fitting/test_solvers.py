"""Which solver for which fit (fitting/solvers.py): every row of the decision table, the limits of the chosen
solver, and the fallbacks, which take the FitError kinds of errors.py and let every other exception through."""

from __future__ import annotations

import numpy as np
import pytest

from trispline_core import (
    ConstraintError,
    ConvergenceError,
    SingularSystemError,
    UnsupportedSlopesError,
    interpolate,
    smooth,
)
from trispline_core.fitting import direct, solvers
from trispline_core.fitting.problem import make_problem
from trispline_core.fitting.solvers import AUTO_RULES

from ..conftest import franke


def _uniform(m, n=None):
    """Evenly spaced square cells, m × n of them."""
    n = m if n is None else n
    x = np.linspace(0.0, 1.0, m + 1)
    y = np.linspace(0.0, n / m, n + 1)
    return x, y, franke(x[:, None], y[None, :])


def _uneven(m, n, seed=5):
    rng = np.random.default_rng(seed)
    x = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, m)])
    y = np.cumsum(np.r_[0.0, rng.uniform(0.5, 1.5, n)])
    z = np.sin(x / 4)[:, None] * np.cos(y / 5)[None, :] + 0.01 * rng.standard_normal((m + 1, n + 1))
    return x, y, z


def _closed(m=12, n=8):
    x, y, z = _uniform(m, n)
    return x, y, np.vstack([z[:-1], z[:1]])


# row of AUTO_RULES, and a fit that row is the first to take
CASES = {
    "closed-interpolation": (0, lambda: interpolate(*_closed(), method="global", periodic=(True, False))),
    "closed-smoothing": (0, lambda: smooth(*_closed(), smoothing=1.0, periodic=(True, False))),  # not 'local'
    "tiny-lambda": (1, lambda: smooth(*_uniform(16), smoothing=1e-9)),
    "uniform-smoothing": (2, lambda: smooth(*_uniform(16), smoothing=1.0)),
    "uniform-gcv": (2, lambda: smooth(*_uniform(24, 16))),
    "uneven-smoothing": (3, lambda: smooth(*_uneven(14, 12), smoothing=0.5)),
    "slopes-smoothing": (3, lambda: smooth(*_uniform(16), smoothing=1.0, slopes=dict(sx_left=np.zeros(17)))),
    "big-interpolation": (4, lambda: interpolate(*_uniform(80), method="global")),
    "big-interpolation-slopes": (
        4,
        lambda: interpolate(*_uniform(80), method="global", slopes=dict(sy_bottom=np.zeros(81))),
    ),
    "small-interpolation": (5, lambda: interpolate(*_uniform(16), method="global")),
    "elongated-interpolation": (
        5,
        lambda: interpolate(
            np.linspace(0, 1, 41),
            np.linspace(0, 1, 161),
            np.zeros((41, 161)) + np.linspace(0, 1, 161) ** 3,
            method="global",
        ),
    ),
}


def test_every_row_of_the_decision_table_has_a_case():
    assert {row for row, _ in CASES.values()} == set(range(len(AUTO_RULES)))
    assert AUTO_RULES[-1].test(None)  # the last row takes every problem


@pytest.mark.parametrize("case", list(CASES))
def test_the_first_row_that_holds_picks_the_solver_and_says_why(case):
    row, run = CASES[case]
    rule = AUTO_RULES[row]
    _, report = run()
    assert report.solver == rule.solver
    # the rule, and after it how the solver went about it when that is worth saying (the FFT on closed grids)
    assert report.why == rule.when or report.why.startswith(rule.when + "; by the FFT")
    assert report.fallback == ""


def test_the_rows_solver_is_held_to_its_limits(monkeypatch):
    x, y, z = _uniform(16)
    monkeypatch.setattr(solvers, "LOCAL_MAX_NODES", 100)
    with pytest.raises(
        ValueError,
        match=r"the local smoothing solve is limited to 100 nodes.*this grid has 289 "
        r"nodes \(16×16 cells\): subsample it",
    ):
        smooth(x, y, z, smoothing=1.0)


def test_beyond_the_direct_limit_elongated_cells_go_to_the_iterative_solve(monkeypatch):
    x, y = np.linspace(0, 1, 41), np.linspace(0, 1, 161)  # 6601 nodes, cells 4:1
    p = make_problem(x, y, np.zeros((41, 161)))
    assert p.aspect > solvers.ASPECT_ITERATIVE
    assert solvers.choose(p) == ("direct", AUTO_RULES[5].when)
    monkeypatch.setattr(solvers, "DIRECT_MAX_NODES", 5000)
    assert solvers.choose(p) == ("iterative", AUTO_RULES[4].when)


@pytest.mark.parametrize("solver", ["direct", "iterative"])
def test_a_solver_asked_for_by_name_is_used_as_asked(solver):
    _, report = interpolate(*_uniform(80), method="global", solver=solver)
    assert report.solver == solver and report.why == "as asked" and report.fallback == ""


# --------------------------------------------------------------------------- the iterative solve's fallback


@pytest.mark.parametrize(
    "error",
    [ValueError("bug"), TypeError("bug"), IndexError("bug"), RuntimeError("bug"), FloatingPointError("bug")],
    ids=lambda e: type(e).__name__,
)
def test_a_fault_inside_the_iterative_solve_propagates(monkeypatch, error):
    """Only the FitError kinds of FALLBACK_ERRORS fall back; a bug is no reason to solve otherwise."""
    x, y, z = _uniform(80)

    def fault(*args, **kw):
        raise error

    monkeypatch.setattr(solvers, "fit_iterative", fault)
    with pytest.raises(type(error), match="bug"):
        interpolate(x, y, z, method="global")
    with pytest.raises(type(error), match="bug"):
        interpolate(x, y, z, method="global", slopes=dict(sy_bottom=np.zeros(81)))


@pytest.mark.parametrize(
    "error",
    [ConvergenceError("did not converge"), UnsupportedSlopesError("cannot take")],
    ids=lambda e: type(e).__name__,
)
def test_the_fit_errors_of_the_iterative_solve_fall_back_to_the_direct_one(monkeypatch, error):
    x, y, z = _uniform(80)

    def fails(*args, **kw):
        raise error

    monkeypatch.setattr(solvers, "fit_iterative", fails)
    s, report = interpolate(x, y, z, method="global")
    assert report.solver == "direct" and report.why == AUTO_RULES[4].when
    assert report.fallback == f"the iterative solve failed ({error}); solved directly"
    np.testing.assert_allclose(s.z, z, rtol=0, atol=1e-12)
    with pytest.raises(type(error)):
        interpolate(x, y, z, method="global", solver="iterative")  # asked for by name: no fallback


def test_a_fault_while_smoothing_propagates_through_the_policy(monkeypatch):
    """fit() words its failed fallback for the user, but the fault's own message and type stay."""
    from trispline_core import fit

    x, y, z = _uniform(32)
    z = z + 0.05 * np.random.default_rng(1).standard_normal(z.shape)  # the recursion rings on it

    def fault(*args, **kw):
        raise ValueError("bug in the local solver")

    monkeypatch.setattr(solvers, "fit_smoothing", fault)
    with pytest.raises(ValueError, match="bug in the local solver") as info:
        fit(x, y, z)
    assert str(info.value.__cause__) == "bug in the local solver"
    with pytest.raises(ValueError, match="^bug in the local solver$"):
        smooth(x, y, z)


# --------------------------------------------------------------------------- the direct solve's retries


def _fail_first(monkeypatch, name, *errors):
    """Replace ``direct.<name>`` by a function that raises ``errors[k]`` on its call k, then works."""
    real = getattr(direct, name)
    calls = []

    def first_fails(*args, **kw):
        calls.append(1)
        if len(calls) <= len(errors):
            raise errors[len(calls) - 1]
        return real(*args, **kw)

    monkeypatch.setattr(direct, name, first_fails)
    return calls


CHECKS = [
    ("_check_c1_met", None),
    ("_check_c1_met", dict(sx_right=np.zeros(10))),
    ("_check_slopes_met", dict(sx_right=np.zeros(10))),
    ("_check_slopes_met", dict(sy_top=np.ones(11))),
]


@pytest.mark.parametrize("name, slopes", CHECKS)
def test_a_fault_in_the_direct_solves_checks_propagates(monkeypatch, name, slopes):
    x, y, z = _uneven(10, 9)
    calls = _fail_first(monkeypatch, name, ValueError("bug"))
    with pytest.raises(ValueError, match="^bug$"):
        interpolate(x, y, z, method="global", slopes=slopes)
    assert len(calls) == 1  # not retried


@pytest.mark.parametrize("name, slopes", CHECKS)
def test_a_missed_constraint_is_solved_again_with_colamd(monkeypatch, name, slopes):
    x, y, z = _uneven(10, 9)
    reference, _ = interpolate(x, y, z, method="global", slopes=slopes)
    calls = _fail_first(monkeypatch, name, ConstraintError("missed"))
    s, report = interpolate(x, y, z, method="global", slopes=slopes)
    assert len(calls) == 2  # the retry
    for key, value in (slopes or {}).items():
        nu = (1, 0) if key.startswith("sx") else (0, 1)
        px, py = (x[-1], y) if key.endswith("right") else (x, y[-1])
        np.testing.assert_allclose(s(px, py, nu=nu), value, rtol=0, atol=1e-9)
    np.testing.assert_allclose(s.sx, reference.sx, rtol=0, atol=1e-9 * np.abs(reference.sx).max())


def _kkt_fails_first(monkeypatch, error):
    real = direct.KKT.__init__
    calls = []

    def first_fails(self, *args, **kw):
        calls.append(kw.get("order"))
        if len(calls) == 1:
            raise error
        real(self, *args, **kw)

    monkeypatch.setattr(direct.KKT, "__init__", first_fails)
    return calls


def test_a_singular_factorisation_is_tried_again_and_a_fault_in_it_propagates(monkeypatch):
    x, y, z = _uneven(10, 9)
    calls = _kkt_fails_first(monkeypatch, SingularSystemError("singular"))
    s, _ = interpolate(x, y, z, method="global")
    assert calls == ["nested", "colamd"]
    np.testing.assert_allclose(s.z, z, rtol=0, atol=1e-12)
    monkeypatch.undo()
    calls = _kkt_fails_first(monkeypatch, ValueError("bug"))
    with pytest.raises(ValueError, match="^bug$"):
        interpolate(x, y, z, method="global")
    assert calls == ["nested"]


def _bump():
    rng = np.random.default_rng(0)
    x = np.sort(np.r_[0, rng.uniform(0, 40, 9), 40])
    y = np.sort(np.r_[0, rng.uniform(0, 30, 7), 30])
    X, Y = np.meshgrid(x, y, indexing="ij")
    return x, y, 5 + 8 * np.sin(0.5 * np.pi * X / 40) ** 2 * np.sin(0.5 * np.pi * Y / 30) ** 2


def test_a_fault_while_meeting_the_seams_propagates(monkeypatch):
    x, y, z = _bump()
    slopes = dict(sx_left=np.zeros_like(y), sy_bottom=np.zeros_like(x))
    calls = _fail_first(monkeypatch, "_check_rows_met", ValueError("bug"))
    with pytest.raises(ValueError, match="^bug$"):
        interpolate(x, y, z, method="global", slopes=slopes)
    assert len(calls) == 1  # no side dropped, nothing retried
    monkeypatch.undo()
    calls = _fail_first(
        monkeypatch, "_check_rows_met", ConstraintError("the seam midpoints cannot be met"), ValueError("bug")
    )
    with pytest.raises(ValueError, match="^bug$"):  # while trying the sides one by one
        interpolate(x, y, z, method="global", slopes=slopes)
    assert len(calls) == 2


def test_seams_that_cannot_all_be_met_are_met_side_by_side(monkeypatch):
    x, y, z = _bump()
    slopes = dict(sx_left=np.zeros_like(y), sy_bottom=np.zeros_like(x))
    calls = _fail_first(monkeypatch, "_check_rows_met", ConstraintError("the seam midpoints cannot be met"))
    _, report = interpolate(x, y, z, method="global", slopes=slopes)
    assert len(calls) == 3  # both sides, then one, then both again
    assert set(report.seam_angles) == {"left", "bottom"} and max(report.seam_angles.values()) < 1e-9
