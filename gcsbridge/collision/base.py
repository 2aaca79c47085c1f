"""The :class:`CollisionChecker` protocol and :class:`BatchCollisionChecker`, a base class that implements it.

A collision checker answers one question, in batches: *which of these configurations are collision-free?*
Everything else (single configurations, dense edge checks, the counter of configurations checked) is built on
that one batched call, so a third-party checker only has to implement ``_are_free(Q)``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np

from .._validation import check_scalar
from ..errors import InvalidInputError
from ..typing import as_config, as_configs

__all__ = ["CollisionChecker", "BatchCollisionChecker", "interpolate_edges", "num_checks",
           "require_edges_free"]


@runtime_checkable
class CollisionChecker(Protocol):
    """What every algorithm in gcsbridge needs from a collision checker.

    Attributes
    ----------
    dim : int
        Configuration-space dimension.
    lower, upper : numpy.ndarray, shape (dim,)
        Joint limits (the default sampling domain).
    resolution : float
        Default C-space step (Euclidean, in configuration units, e.g. rad) of dense edge checks.
    num_checks : int
        Number of configurations checked so far (monotone counter).
    """

    dim: int
    lower: np.ndarray
    upper: np.ndarray
    resolution: float
    num_checks: int

    def are_free(self, Q) -> np.ndarray:
        """Batched check: ``bool[n]``, ``True`` where configuration ``Q[i]`` is collision-free."""
        ...

    def is_free(self, q) -> bool:
        """Single configuration check."""
        ...

    def edges_free(self, Qa, Qb, step: float | None = None) -> np.ndarray:
        """Dense check of the segments ``Qa[i] -> Qb[i]`` at C-space resolution ``step``: ``bool[n]``."""
        ...


def num_checks(checker) -> int:
    """``checker.num_checks`` (configurations checked so far), or 0 for a checker without that counter.

    Algorithms report the checks a call made as the difference of two readings, so a third-party checker
    without a counter reports 0 instead of failing.
    """
    return int(getattr(checker, "num_checks", 0))


def require_edges_free(checker, what: str) -> None:
    """Raise :class:`~gcsbridge.errors.InvalidInputError` unless ``checker`` has ``edges_free`` and
    ``are_free``.

    Dense trajectory verification (:func:`gcsbridge.repair.verify_trajectory`) needs both; ``what`` names the
    function the user called.
    """
    if not callable(getattr(checker, "edges_free", None)) or not callable(getattr(checker, "are_free", None)):
        raise InvalidInputError(
            f"{what}: checker {type(checker).__name__} has no edges_free(Qa, Qb, step) and are_free(Q) "
            "methods; dense trajectory verification needs both (gcsbridge.collision.BatchCollisionChecker "
            "provides them)"
        )


def interpolate_edges(Qa: np.ndarray, Qb: np.ndarray, step: float):
    """All interpolation points of the segments ``Qa[i] -> Qb[i]`` at spacing at most ``step``.

    Segment ``i`` gets ``k_i = max(1, ceil(||Qb[i] - Qa[i]|| / step)) + 1`` equally spaced points, both end
    points included.

    Returns
    -------
    points : numpy.ndarray, shape (sum k_i, dim)
    offsets : numpy.ndarray of int, shape (n,)
        ``points[offsets[i] : offsets[i] + k_i]`` belong to segment ``i`` (suitable for
        ``np.logical_and.reduceat``).
    """
    lengths = np.linalg.norm(Qb - Qa, axis=1)
    k = np.maximum(1, np.ceil(lengths / step - 1e-12).astype(np.int64)) + 1
    offsets = np.concatenate([[0], np.cumsum(k)[:-1]]).astype(np.int64)
    seg = np.repeat(np.arange(len(k)), k)
    local = np.arange(int(k.sum())) - np.repeat(offsets, k)
    t = local / np.repeat(k - 1, k)
    points = Qa[seg] + t[:, None] * (Qb[seg] - Qa[seg])
    return points, offsets


class BatchCollisionChecker:
    """Base class implementing :class:`CollisionChecker` on top of one method, ``_are_free(Q) -> bool[n]``.

    Subclasses set ``dim``, ``lower``, ``upper`` (through ``__init__``) and implement ``_are_free`` for a
    validated ``(n, dim)`` float array. The base class validates input, counts configurations, and implements
    ``is_free`` and dense ``edges_free`` (all interpolation points of all segments checked in one batched
    call).

    Parameters
    ----------
    lower, upper : array_like, shape (dim,)
        Joint limits, ``lower <= upper``, finite.
    resolution : float
        Default step of ``edges_free`` (configuration units, > 0).
    """

    def __init__(self, lower, upper, resolution: float = 0.01) -> None:
        lower = as_config(lower, name="lower")
        upper = as_config(upper, dim=lower.shape[0], name="upper")
        if np.any(lower > upper):
            raise InvalidInputError("joint limits: lower > upper at indices "
                                    f"{np.flatnonzero(lower > upper).tolist()}")
        resolution = check_scalar(resolution, "resolution", min_val=0, include_min=False)
        self.dim = int(lower.shape[0])
        lower.setflags(write=False)
        upper.setflags(write=False)
        self.lower = lower
        self.upper = upper
        self.resolution = resolution
        self.num_checks = 0

    # -- to implement ---------------------------------------------------------------------------------------
    def _are_free(self, Q: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- protocol -------------------------------------------------------------------------------------------
    def are_free(self, Q) -> np.ndarray:
        """``bool[n]``: which rows of ``Q`` (shape ``(n, dim)``) are collision-free. Counts ``n`` checks."""
        Q = as_configs(Q, dim=self.dim, name="Q")
        self.num_checks += Q.shape[0]
        if Q.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        return np.asarray(self._are_free(Q), dtype=bool)

    def is_free(self, q) -> bool:
        """Whether the single configuration ``q`` (shape ``(dim,)``) is collision-free."""
        q = as_config(q, dim=self.dim, name="q")
        return bool(self.are_free(q[None, :])[0])

    def edges_free(self, Qa, Qb, step: float | None = None) -> np.ndarray:
        """Dense check of the segments ``Qa[i] -> Qb[i]``: ``True`` iff every interpolation point is free.

        Interpolation points are spaced at most ``step`` (default ``self.resolution``) apart, end points
        included (see :func:`interpolate_edges`); all points of all segments go to the checker in one batched
        call.
        """
        Qa = np.atleast_2d(np.asarray(Qa, dtype=float))
        Qb = np.atleast_2d(np.asarray(Qb, dtype=float))
        Qa = as_configs(Qa, dim=self.dim, name="Qa")
        Qb = as_configs(Qb, dim=self.dim, name="Qb")
        if Qa.shape != Qb.shape:
            raise InvalidInputError(f"edges_free: Qa {Qa.shape} and Qb {Qb.shape} must have the same shape")
        step = self.resolution if step is None else check_scalar(step, "edges_free: step", min_val=0,
                                                                 include_min=False)
        if Qa.shape[0] == 0:
            return np.zeros(0, dtype=bool)
        points, offsets = interpolate_edges(Qa, Qb, step)
        free = self.are_free(points)
        return np.logical_and.reduceat(free, offsets)

    def edge_free(self, qa, qb, step: float | None = None) -> bool:
        """Dense check of one segment."""
        return bool(self.edges_free(np.asarray(qa, float)[None, :], np.asarray(qb, float)[None, :], step)[0])

    def within_limits(self, Q, tol: float = 0.0) -> np.ndarray:
        """``bool[n]``: rows of ``Q`` inside the joint limits (with slack ``tol``)."""
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        return np.all((Q >= self.lower - tol) & (Q <= self.upper + tol), axis=1)

    def reset_counter(self) -> None:
        """Set ``num_checks`` back to 0."""
        self.num_checks = 0
