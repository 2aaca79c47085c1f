"""Exception types of gcsbridge.

Every caller error raises a subclass of :class:`ValueError` whose message says what was expected and what was got;
solver failures raise :class:`SolverError` (or are returned as a typed status in a result object).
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


class SolverError(GcsBridgeError, RuntimeError):
    """A convex program could not be solved (solver failure, numerical trouble, unexpected status)."""


class FileFormatError(InvalidInputError):
    """A file (YAML, JSON, URDF, SRDF) is malformed or inconsistent."""
