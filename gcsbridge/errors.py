"""Exception types of gcsbridge.

Every caller error raises a subclass of :class:`ValueError` whose message says what was expected and what was
got; solver failures raise :class:`SolverError` (or are returned as a typed status in a result object).
"""

from __future__ import annotations


class GcsBridgeError(Exception):
    """Base class of all gcsbridge-specific exceptions."""


class InvalidInputError(GcsBridgeError, ValueError):
    """An argument has the wrong shape, type, value or contains NaN / inf."""


class EmptySetError(InvalidInputError):
    """A set that must be non-empty (e.g. a polytope) is empty / infeasible."""


class UnboundedSetError(InvalidInputError):
    """A set that must be bounded (e.g. a sampling domain) is unbounded."""


class InCollisionError(InvalidInputError):
    """A configuration that must be collision-free (a seed, a start, a goal) is in collision."""


class MarginError(InvalidInputError):
    """A region generator refused a seed because it lies within the configuration-space margin of an obstacle
    (IRIS-ZO's "ellipsoid centre within ``configuration_space_margin`` of being infeasible")."""


class SolverError(GcsBridgeError, RuntimeError):
    """A convex program could not be solved (solver failure, numerical trouble, unexpected status)."""


class FileFormatError(InvalidInputError):
    """A file (YAML, JSON, URDF, SRDF) is malformed or inconsistent."""


class SolverFailedError(SolverError):
    """Every solver of the fallback chain failed on a valid convex program (see ``docs/numerics.md``).

    Raised by :func:`gcsbridge._lp.solve_lp` and :func:`gcsbridge._lp.solve_cvxpy` only after the whole chain
    (rescaled rows, other settings, other installed solvers) gave no definite answer. The message names the
    program's size and conditioning so that the input can be reproduced and diagnosed.

    Attributes
    ----------
    what : str
        The calling operation (e.g. ``"chebyshev_center"``).
    shape : tuple of int
        ``(m, n)``: constraint rows and variables of the program (or of the set it was built from).
    row_norm_ratio : float
        ``max ||a_i|| / min ||a_i||`` over the non-zero constraint rows (``nan`` if unknown).
    chebyshev_radius : float or None
        Chebyshev radius of the set, when the caller knew it.
    attempts : tuple of (str, str)
        ``(solver and settings, outcome)`` of every try, in order.
    """

    def __init__(self, message: str, *, what: str = "", shape: tuple = (),
                 row_norm_ratio: float = float("nan"), chebyshev_radius: float | None = None,
                 attempts: tuple = ()) -> None:
        super().__init__(message)
        self.what = what
        self.shape = tuple(shape)
        self.row_norm_ratio = float(row_norm_ratio)
        self.chebyshev_radius = chebyshev_radius
        self.attempts = tuple(attempts)
