"""Errors and warnings of trispline_core."""

from __future__ import annotations

__all__ = ["ConvergenceError", "RecursionRingingWarning"]


class ConvergenceError(ValueError):
    """An iterative solver stopped before reaching its tolerance.

    A subclass of ValueError, so code written for the plain ValueError that this
    used to be keeps working.  ``solver='auto'`` of the global method falls back
    to the direct solve on this error, and on no other.
    """


class RecursionRingingWarning(UserWarning):
    """The recursion's result rings: errors carried across the grid without decay.

    The paper's recursion is only marginally stable, so noise in the data or in
    the boundary data travels through the whole grid; the global method is the
    stable alternative.
    """
