"""Errors and warnings of trispline_core.

A fit that cannot be done as asked raises a :class:`FitError` subclass naming why and
what to do; the solvers' fallbacks (:mod:`trispline_core.fitting.solvers`) catch these
types and no other, so that a bug (any other exception, a plain ``ValueError`` included)
propagates instead of being swallowed by a fallback.  All are ``ValueError`` subclasses:
code written for the plain ``ValueError`` that they used to be keeps working.
"""

from __future__ import annotations

__all__ = [
    "FitError",
    "ConvergenceError",
    "SingularSystemError",
    "ConstraintError",
    "UnsupportedSlopesError",
    "RecursionRingingWarning",
    "ClosedGridWarning",
]


class FitError(ValueError):
    """A fit that the data and options do not allow, detected while solving (not a bug)."""


class ConvergenceError(FitError):
    """An iterative solver stopped before reaching its tolerance.

    ``solver='auto'`` falls back to the direct solve on this error where the grid
    allows it (the report's ``fallback`` says so).
    """


class SingularSystemError(FitError):
    """The sparse KKT system of a direct solve could not be factorised (it is singular)."""


class ConstraintError(FitError):
    """A solution misses the constraints it was solved for (the C¹ conditions, prescribed
    slopes or seam midpoints) beyond their tolerance: the options over-determine the space.

    ``cause`` is the short reason (a clause, without the advice of the message), for a caller
    that reports it inside a message of its own; it defaults to the message.
    """

    def __init__(self, message: str, *, cause: str | None = None):
        super().__init__(message)
        self.cause = message if cause is None else cause


class UnsupportedSlopesError(FitError):
    """The matrix-free march cannot take this set of prescribed ``slopes`` (the direct solve can)."""


class RecursionRingingWarning(UserWarning):
    """The recursion's result rings: errors carried across the grid without decay.

    The paper's recursion is only marginally stable, so noise in the data or in
    the boundary data travels through the whole grid; the global method is the
    stable alternative.
    """


class ClosedGridWarning(UserWarning):
    """A closed grid (``periodic=``) has no exact C¹ interpolant, so it was fitted in the
    least-squares sense in the C¹ space instead; the warning and the report's ``fallback``
    name the largest deviation at the points.

    Around a closed direction the C¹ conditions of the patches form a cycle; on unevenly
    spaced nodes that cycle generally over-determines the node values, so interpolation
    and exact C¹ smoothness cannot both hold.  Evenly spaced nodes always interpolate.
    """
