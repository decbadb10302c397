"""The iterative global fit with prescribed slopes: they become seeds of the march.

:mod:`._nullspace` minimises the energy over the free seeds of the generalised
march.  Prescribed side derivatives (``slopes``) fit into that march without any
constraint rows (see :class:`._nullspace.Seeds`): a prescribed value is either a
seed itself (kept fixed), or it turns a chain of free twists into a chain
computed from it, or it swaps which derivative condition (7) yields on the last
column or row.  What the march cannot express is *both* derivatives on the right
or top side, or S10 and S01 both at the top-right corner: there (7) would
constrain the interior.  Those sets are refused with a message; ``solver='auto'``
then uses the direct solve.

Neither symmetry of the patches helps with those: the transposition
``(x, y) → (y, x)`` maps the right side to the top one (the refused sets to
refused sets), and the half turn is no symmetry (it moves each cell's twist to
its upper-right node; a test measures the difference).
"""

from __future__ import annotations

import numpy as np

from .cg import SX, SY, NullSpace, Seeds

__all__ = ["plan", "fit_iterative"]

_SIDES = {"left": lambda a: a[0, :], "right": lambda a: a[-1, :],
          "bottom": lambda a: a[:, 0], "top": lambda a: a[:, -1]}


def _given(sxn: np.ndarray, syn: np.ndarray) -> frozenset:
    """Keys of the sides whose every node has a prescribed value."""
    return frozenset(f"{d}_{side}" for d, arr in (("sx", sxn), ("sy", syn))
                     for side, cut in _SIDES.items() if np.all(np.isfinite(cut(arr))))


def plan(sxn: np.ndarray, syn: np.ndarray) -> Seeds:
    """The march's seeds for the prescribed derivatives ``sxn, syn`` (node arrays, NaN
    where none), or ValueError saying why the march cannot take them."""
    given = _given(sxn, syn)
    try:
        return Seeds.plan(sxn.shape[0] - 1, sxn.shape[1] - 1, given)
    except ValueError as exc:
        raise ValueError(f"solver='iterative' cannot honour these `slopes` ({', '.join(sorted(given))}: "
                         f"{exc}): its march takes both derivatives on the left and bottom sides, and "
                         "one on the right and top (not both at the top-right corner)") from None


def fit_iterative(x, y, z, sxn, syn, quadratic, beta: float, tol: float, seeds: Seeds):
    """Interpolating global fit with the prescribed derivatives ``sxn, syn`` (NaN: none).

    ``quadratic = (z0, sx0, sy0)`` is the least-squares quadratic of the data (node
    arrays; zero energy, so it is split off and added back exactly); ``seeds`` from
    :func:`plan`.  Returns ``(sx, sy, info)`` at the nodes.
    """
    z0, sx0, sy0 = quadratic
    space = NullSpace(x, y, beta, seeds)
    fixed = np.zeros(len(space.kind))
    for kind, arr in ((SX, sxn - sx0), (SY, syn - sy0)):
        sel = (space.kind == kind) & ~seeds.free
        fixed[sel] = arr[space.fi[sel], space.fj[sel]]
    if not np.all(np.isfinite(fixed)):            # a seed marked fixed without a value: a bug
        raise RuntimeError("internal error: a fixed seed of the march has no prescribed value")
    d = np.ascontiguousarray(z - z0)
    q, info = space.minimise(d, tol, fixed=fixed)
    sx, sy, _ = space.march(d, q, fixed)
    return sx + sx0, sy + sy0, info
