"""The iterative global fit: prescribed slopes as seeds of the march, in the best orientation.

:mod:`._nullspace` minimises the energy over the free seeds of the generalised
march.  Prescribed side derivatives (``slopes``) fit into that march without any
constraint rows (see :class:`._nullspace.Seeds`): a prescribed value is either a
seed itself (kept fixed), or it turns a chain of free twists into a chain
computed from it, or it swaps which derivative condition (7) yields on the last
column or row.  What the march cannot express is *both* derivatives on the right
or top side (or at the top-right corner): there (7) would constrain the interior.

The patches (every cell cut from its lower-left to its upper-right corner, the
cell's twist taken at its lower-left node) and the energy are invariant under the
transposition ``(x, y) → (y, x)`` but not under a half turn, so
:func:`fit_iterative` tries the grid as given and transposed (left and bottom
swap, right and top swap), solves in the first orientation whose march takes the
prescribed sides, and transposes the result back.  Prescriptions of both
derivatives on the right or top side (or of S10 and S01 at the top-right corner)
fit neither; they are refused with a message that points to the direct solver.
"""

from __future__ import annotations

import numpy as np

from ._nullspace import SX, SY, NullSpace, Seeds

__all__ = ["plan_orientation", "fit_iterative"]

#: The orientations tried: as given, then transposed.  (Not the half turn: it moves each
#: cell's twist to its upper-right node, so the fits differ; a test measures this.)
ORIENTATIONS = (False, True)

_SIDES = {"left": lambda a: a[0, :], "right": lambda a: a[-1, :],
          "bottom": lambda a: a[:, 0], "top": lambda a: a[:, -1]}


def _orient(transpose: bool, x, y, z, sxn, syn):
    """The data in the chosen orientation (transposed: x ↔ y, S10 ↔ S01)."""
    if transpose:
        x, y, z, sxn, syn = y, x, z.T, syn.T, sxn.T
    return tuple(np.ascontiguousarray(a) for a in (x, y, z, sxn, syn))


def _unorient(transpose: bool, sx, sy):
    if transpose:
        sx, sy = sy.T, sx.T
    return np.ascontiguousarray(sx), np.ascontiguousarray(sy)


def _given(sxn: np.ndarray, syn: np.ndarray) -> frozenset:
    """Keys of the sides whose every node has a prescribed value."""
    return frozenset(f"{d}_{side}" for d, arr in (("sx", sxn), ("sy", syn))
                     for side, cut in _SIDES.items() if np.all(np.isfinite(cut(arr))))


def plan_orientation(sxn: np.ndarray, syn: np.ndarray):
    """``(transpose, seeds)`` of the first orientation whose march takes the prescribed
    sides, or ValueError naming why none does."""
    reasons = []
    for transpose in ORIENTATIONS:
        a, b = (syn.T, sxn.T) if transpose else (sxn, syn)
        try:
            return transpose, Seeds.plan(a.shape[0] - 1, a.shape[1] - 1, _given(a, b))
        except ValueError as exc:
            reasons.append(str(exc))
    given = sorted(_given(sxn, syn))
    raise ValueError("solver='iterative' cannot honour these `slopes` (" + ", ".join(given) + "; as "
                     f"given: {reasons[0]}, transposed: {reasons[1]}): its march takes both "
                     "derivatives on the left and bottom sides only, and one derivative on the right "
                     "and top (not both at the top-right corner): use solver='direct', or lay the grid "
                     "out so that the sides with both derivatives are the left and bottom ones")


def fit_iterative(x, y, z, sxn, syn, quadratic, beta: float, tol: float):
    """Interpolating global fit with the prescribed derivatives ``sxn, syn`` (NaN: none).

    ``quadratic = (z0, sx0, sy0)`` is the least-squares quadratic of the data (node
    arrays; zero energy, so it is split off and added back exactly).  Returns
    ``(sx, sy, info)`` at the nodes in the caller's orientation.
    """
    transpose, seeds = plan_orientation(sxn, syn)
    z0, sx0, sy0 = quadratic
    xo, yo, d, rx, ry = _orient(transpose, x, y, z - z0, sxn - sx0, syn - sy0)
    space = NullSpace(xo, yo, beta, seeds)
    fixed = np.zeros(len(space.kind))
    for kind, arr in ((SX, rx), (SY, ry)):
        sel = (space.kind == kind) & ~seeds.free
        fixed[sel] = arr[space.fi[sel], space.fj[sel]]
    if not np.all(np.isfinite(fixed)):            # a seed marked fixed without a value: a bug
        raise RuntimeError("internal error: a fixed seed of the march has no prescribed value")
    q, info = space.minimise(d, tol, fixed=fixed)
    sx, sy, _ = space.march(d, q, fixed)
    sx, sy = _unorient(transpose, sx, sy)
    return sx + sx0, sy + sy0, info
