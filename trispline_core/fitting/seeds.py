"""Where the null-space march starts: its seeds, and how prescribed slopes become seeds.

:mod:`.cg` minimises the energy over the free seeds of the generalised march
(:mod:`.march`).  Prescribed side derivatives (``slopes``) fit into that march
without any constraint rows (see :class:`Seeds`): a prescribed value is either a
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

from dataclasses import dataclass

import numpy as np

from ..errors import UnsupportedSlopesError

__all__ = ["SX", "SY", "TW", "Seeds", "free_layout", "plan"]

#: Kinds of seed values (first column of :attr:`Seeds.layout`): S10, S01, the cell twist.
SX, SY, TW = 0, 1, 2


def free_layout(m: int, n: int) -> np.ndarray:
    """``(3m + 3n + 2, 3)`` int array: kind (0 sx, 1 sy, 2 twist), i, j of each free value
    of the plain march (no prescribed slopes)."""
    return Seeds.plan(m, n, frozenset()).layout


@dataclass(frozen=True)
class Seeds:
    """Where the march starts: the seed positions, which of them are free, and its rules.

    The plain march (:func:`free_layout`) seeds S10 on the bottom and right, S01 on
    the left and top, the twists of the bottom row and left column.  Prescribed
    slopes change this side by side (``given`` holds keys of
    :data:`.problem.SLOPE_KEYS`):

    * a prescribed value that *is* a seed is kept fixed (S10 bottom/right, S01
      left/top, and the corners they reach);
    * S01 on the bottom (``chain_bottom``): condition (5) along the bottom then gives
      the bottom twists from ``t(0,0)``; S10 on the left (``chain_left``): (6) gives
      the left twists;
    * S01 at a right-column node (``swap_right[j]``) or S10 at a top-row node
      (``swap_top[i]``): condition (7) of the last cell is solved for the other
      derivative, which stops being free.

    Both derivatives on the right or on the top side (or at the corner (m, n)) leave
    (7) to constrain the interior, which the march cannot express: :meth:`plan`
    raises ``ValueError`` (:func:`plan` turns it into :class:`~trispline_core.UnsupportedSlopesError`; the direct
    solve takes such sets).
    """

    layout: np.ndarray
    free: np.ndarray
    chain_bottom: bool
    chain_left: bool
    swap_right: np.ndarray
    swap_top: np.ndarray

    @property
    def rules(self):
        return (self.chain_bottom, self.chain_left, self.swap_right, self.swap_top)

    @classmethod
    def plan(cls, m: int, n: int, given: frozenset) -> "Seeds":
        """Seeds of an ``m × n``-cell grid whose sides ``given`` (keys such as
        ``'sx_left'``) carry prescribed values.  ``layout`` lists (kind, i, j) in the
        order bottom row (S10, twists or S01), corners S01, left column (S01,
        twists or S10, S10 at the top), right column, top row; ``free`` marks the
        seeds the solve chooses."""
        g = given.__contains__
        if g("sx_right") and g("sy_right"):
            raise ValueError("both derivatives on the right side")
        if g("sx_top") and g("sy_top"):
            raise ValueError("both derivatives on the top side")
        if (g("sx_right") or g("sx_top")) and (g("sy_right") or g("sy_top")):
            raise ValueError("both derivatives at the top-right corner")
        rows, fixed = [], []

        def add(kind, i, j, is_fixed):
            rows.append((kind, i, j))
            fixed.append(bool(is_fixed))

        chain_bottom, chain_left = g("sy_bottom"), g("sx_left")
        swap_right = np.zeros(n + 1, dtype=np.bool_)
        swap_top = np.zeros(m + 1, dtype=np.bool_)
        for i in range(m + 1):
            add(SX, i, 0, g("sx_bottom") or (i == 0 and g("sx_left")) or (i == m and g("sx_right")))
        add(TW, 0, 0, False)
        for i in range(1, m):
            if chain_bottom:
                add(SY, i, 0, True)
            else:
                add(TW, i, 0, False)
        add(SY, 0, 0, g("sy_bottom") or g("sy_left"))
        add(SY, m, 0, g("sy_bottom") or g("sy_right"))
        for j in range(1, n + 1):
            add(SY, 0, j, g("sy_left") or (j == n and g("sy_top")))
        for j in range(1, n):
            if chain_left:
                add(SX, 0, j, True)
            else:
                add(TW, 0, j, False)
        add(SX, 0, n, g("sx_left") or g("sx_top"))
        for j in range(1, n + 1):
            sy_given = g("sy_right") or (j == n and g("sy_top"))
            if sy_given:
                swap_right[j] = True
                add(SY, m, j, True)
            else:
                add(SX, m, j, g("sx_right") or (j == n and g("sx_top")))
        for i in range(1, m):
            if g("sx_top"):
                swap_top[i] = True
                add(SX, i, n, True)
            else:
                add(SY, i, n, g("sy_top"))
        return cls(np.array(rows, dtype=np.int64), ~np.array(fixed), chain_bottom, chain_left, swap_right, swap_top)


_SIDES = {
    "left": lambda a: a[0, :],
    "right": lambda a: a[-1, :],
    "bottom": lambda a: a[:, 0],
    "top": lambda a: a[:, -1],
}


def _given(sxn: np.ndarray, syn: np.ndarray) -> frozenset:
    """Keys of the sides whose every node has a prescribed value."""
    return frozenset(
        f"{d}_{side}"
        for d, arr in (("sx", sxn), ("sy", syn))
        for side, cut in _SIDES.items()
        if np.all(np.isfinite(cut(arr)))
    )


def plan(sxn: np.ndarray, syn: np.ndarray) -> Seeds:
    """The march's seeds for the prescribed derivatives ``sxn, syn`` (node arrays, NaN
    where none), or :class:`~trispline_core.UnsupportedSlopesError` saying why the march cannot take them."""
    given = _given(sxn, syn)
    try:
        return Seeds.plan(sxn.shape[0] - 1, sxn.shape[1] - 1, given)
    except ValueError as exc:
        raise UnsupportedSlopesError(
            f"solver='iterative' cannot honour these `slopes` ({', '.join(sorted(given))}: "
            f"{exc}): its march takes both derivatives on the left and bottom sides, and "
            "one on the right and top (not both at the top-right corner)"
        ) from None
