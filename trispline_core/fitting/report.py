"""What a fit did: :class:`FitReport`, returned beside the spline by every fitting function."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["FitReport", "round_up"]


def round_up(value: float, digits: int = 4) -> str:
    """``value`` rounded *up* to ``digits`` significant digits, as text.

    Messages that advise a reachable tolerance print it with this: a deviation rounded
    to nearest may print below what was reached, and the advice would then fail.
    """
    if not value > 0:
        return "0"
    exponent = math.floor(math.log10(value)) - (digits - 1)
    return f"{math.ceil(value / 10**exponent) * 10**exponent:.{digits}g}"


@dataclass(frozen=True, eq=False)
class FitReport:
    """What a fitting function did, complete for every method (scipy's ``OptimizeResult`` in spirit).

    Every field has a value after every fit: numbers that do not apply to a method say so
    by their value (``smoothing = 0.0`` and ``smoothing_by = 'none'`` for an interpolant,
    ``gcv`` NaN unless λ was chosen by GCV, ``iterations = 0`` for a direct solve), never
    by ``None``.

    Attributes
    ----------
    method : {'recursion', 'global', 'smoothing'}
        What the spline is: the paper's recursion (interpolates), the energy-minimising
        interpolant of the global method, or a smoothing fit (least squares plus λ·energy).
    solver : {'recursion', 'direct', 'iterative', 'local'}
        Which solver computed it (:mod:`trispline_core.fitting.solvers`).
    why : str
        Why that method and solver: the rule of the decision table, ``'as asked'``, or the
        policy of :func:`~trispline_core.fit`.
    fallback : str
        Why the result comes from another method or solver than the first one tried
        (``''``: none).  E.g. the recursion rang and smoothing took over, or CG did not
        converge and the direct solve took over.
    smoothing : float
        The λ used (0.0 for interpolants); a pure number (energy in grid units, weights of
        mean 1), so scaling x, y or z changes nothing.
    smoothing_by : {'none', 'given', 'gcv'}
        ``'none'`` for interpolants, ``'given'`` for a λ you passed, ``'gcv'`` for
        ``smoothing='auto'`` (generalised cross-validation).
    gcv : float
        The GCV score at λ when ``smoothing_by == 'gcv'``, else NaN.
    residuals : ndarray
        ``data − S`` at the data nodes, shape of the data (zero for interpolants, NaN at voids).
    rms, max_deviation : float
        Root mean square and largest absolute residual over the nodes that carry data (for
        vector data: of the residual vectors' lengths).
    overshoot : float
        How far the surface leaves the range of the data, as a fraction of that range
        (the Bézier bound of :meth:`TriSpline.overshoot`; 0 inside the range).
    voids : int
        Nodes without data (NaN in z), filled by the fit.
    iterations : int
        Conjugate-gradient iterations (0 for direct solves and the recursion).
    residual_norm : float
        The solve's final relative residual: where conjugate gradients stopped, or what a direct
        least-squares solve left after refinement (0.0 where nothing is measured: the recursion and
        the KKT solves of the data grid).
    tol : float
        The iterative solver's stopping tolerance (0.0 for direct solves and the recursion).
    free : int
        Free parameters the solver chose (the C¹ space's 3m + 3n + 2 beyond the node values
        when interpolating; plus the node values when smoothing; 0 for the recursion).
    seconds : float
        Wall time of the solve.
    order : str
        The recursion's marching order (``'columns'`` or ``'rows'``); ``''`` for other methods.
    boundary : dict of ndarray
        The node parameters on the bottom and left lines (``sx_bottom``, ``sxy_bottom``,
        ``sy_left``, ``sxy_left``): the recursion's initial data, given or estimated, or what
        the global fit chose there.
    slopes : dict of ndarray
        The prescribed side derivatives actually used, at the side's nodes (``{}`` without).
    seam_angles : dict of float
        For each side with prescribed slopes, the worst angle (radians) between the
        surface's normal and the one the slopes ask for, nodes and in between (``{}``
        without slopes or for vector values).

    Examples
    --------
    >>> import numpy as np
    >>> from trispline_core import interpolate
    >>> x = np.linspace(0, 1, 7); y = np.linspace(0, 1, 6)
    >>> z = np.sin(np.pi * x)[:, None] ** 2 * y[None, :] ** 2       # flat (z = 0) at y = 0
    >>> s, report = interpolate(x, y, z, method="global", slopes=dict(sy_bottom=np.zeros(7)))
    >>> report.method, report.solver
    ('global', 'direct')
    >>> bool(report.seam_angles["bottom"] < 1e-9)                  # tangent along the whole side
    True
    """

    method: str
    solver: str
    why: str
    fallback: str
    smoothing: float
    smoothing_by: str
    gcv: float
    residuals: np.ndarray = field(repr=False)
    rms: float
    max_deviation: float
    overshoot: float
    voids: int
    iterations: int
    residual_norm: float
    tol: float
    free: int
    seconds: float
    order: str
    boundary: dict = field(repr=False)
    slopes: dict = field(repr=False)
    seam_angles: dict

    def summary(self, deviation: bool = True) -> str:
        """One line for a log or the command line: method, solver, λ, deviation at the data (unless
        ``deviation=False``), overshoot."""
        text = f"method {self.method} ({self.solver})"
        if self.smoothing_by != "none":
            text += f", smoothing λ = {self.smoothing:.3g}" + (" (GCV)" if self.smoothing_by == "gcv" else "")
        if self.method == "smoothing" and deviation:
            text += f", deviation at the data RMS {self.rms:.3g}, max {self.max_deviation:.3g}"
        if self.voids:
            text += f", {self.voids:,} void{'s' * (self.voids > 1)} filled"
        text += f", overshoot {self.overshoot:.2%} of the data range"
        if self.fallback:
            text += f" ({self.fallback})"
        return text
