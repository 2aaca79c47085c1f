"""Dense verification of a trajectory against a collision checker (the check behind
:func:`gcsbridge.api.plan`).

:func:`verify_trajectory` checks ``checker.edges_free`` between consecutive points of
:meth:`Trajectory.verification_samples <gcsbridge.gcs.trajectory.Trajectory.verification_samples>` at
``step = min(checker.resolution, 1/256)`` (endpoints included) and reports the colliding configurations, their
times, the regions containing them and the colliding stretches (:class:`TrajectoryVerification`). GCSTrajOpt
(:func:`gcsbridge.gcs.solve_gcs_trajopt` with a checker) and the repair step (:mod:`gcsbridge.repair`,
``docs/algorithms/repair.md``) both use it; it depends on nothing above the collision layer.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

from . import _repr
from ._validation import check_scalar
from .collision.base import CollisionChecker, require_edges_free
from .errors import InvalidInputError
from .sets import HPolyhedron

__all__ = ["DEFAULT_MAX_STEP", "CERTIFY_STEP", "verification_step", "TrajectoryVerification",
           "verify_trajectory", "can_certify", "certification_padding", "certify_trajectory"]

DEFAULT_MAX_STEP = 1.0 / 256.0
"""Coarsest verification step (configuration units, rad on the Panda).

1/256 rad since 2026-12-22; it was 1/64 rad, the step the safety issue asked for. A check at step ``h`` can
miss a collision that the trajectory enters for an arc shorter than ``h``: on the repaired Table I trajectory
(14 DoF) two such slivers, 0.010 and 0.013 rad long, passed the check at 1/64 rad and were found by 50,000
uniform samples (``docs/algorithms/repair.md``). The finer step costs 4x the checks of a verification, a few
hundredths of a second on the Panda."""


CERTIFY_STEP = 1.0 / 1024.0
"""Default sample spacing of :func:`certify_trajectory` (configuration units): the padding it needs is
``motion_bound() * step``, 2 mm on the Panda and 2.2 mm on the dual iiwa at this step."""


def verification_step(checker: CollisionChecker | None, step: float | None = None) -> float:
    """The verification step: ``step`` if given, else ``min(checker.resolution, DEFAULT_MAX_STEP)``.

    Raises
    ------
    InvalidInputError
        ``step`` not positive and finite, or no ``step`` and a checker without a positive ``resolution``.
    """
    if step is not None:
        return check_scalar(step, "verification step", float, min_val=0.0, include_min=False)
    res = getattr(checker, "resolution", None)
    try:
        res = float(res) if res is not None else float("inf")
    except (TypeError, ValueError):
        raise InvalidInputError(f"checker.resolution must be a number, got {res!r}") from None
    if not (res > 0):
        raise InvalidInputError(f"checker.resolution must be positive, got {res!r}")
    return min(res, DEFAULT_MAX_STEP)


@dataclasses.dataclass(frozen=True)
class TrajectoryVerification:
    """Outcome of :func:`verify_trajectory`.

    Attributes
    ----------
    success : bool
        Every edge between consecutive verification points is free. (``ok`` is a deprecated alias that warns.)
    step : float
        Maximum distance between consecutive verification points (configuration units).
    method : str
        The check used: ``"edges_free"`` (``checker.edges_free(Q[:-1], Q[1:], step)``).
    checker : str
        Type name of the checker.
    num_points, num_edges : int
        Verification points and edges checked.
    times : numpy.ndarray, shape (m,)
        Times of the verification points.
    colliding_edges : numpy.ndarray of int
        Edge ``k`` joins verification points ``k`` and ``k + 1``.
    colliding_points : numpy.ndarray, shape (c, dim)
        Configurations in collision (``are_free`` False) at the ends of colliding edges; when neither end
        collides (a checker whose edges_free checks more than the points), the edge's midpoint.
    colliding_times : numpy.ndarray, shape (c,)
    colliding_regions : tuple of tuple of int
        For each colliding configuration, the indices (into ``regions`` as given) of the regions containing
        it; empty tuples when no regions were given or the configuration lies in none.
    stretches : tuple of (int, int)
        Maximal runs of colliding edges as verification point indices ``(a, b)``: points ``a`` and ``b`` are
        the free configurations around the run (``b = a + number of edges``).
    seconds : float
    """

    success: bool
    step: float
    method: str
    checker: str
    num_points: int
    num_edges: int
    times: np.ndarray
    colliding_edges: np.ndarray
    colliding_points: np.ndarray
    colliding_times: np.ndarray
    colliding_regions: tuple[tuple[int, ...], ...]
    stretches: tuple[tuple[int, int], ...]
    seconds: float

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success` (goes away in gcsbridge 0.3)."""
        warnings.warn(
            "TrajectoryVerification.ok is deprecated, use .success (the name every result uses; .ok goes "
            "away in gcsbridge 0.3)",
            DeprecationWarning,
            stacklevel=2,
        )
        return self.success

    @property
    def num_colliding(self) -> int:
        """Number of colliding configurations found."""
        return int(self.colliding_points.shape[0])

    @property
    def colliding_fraction(self) -> float:
        """Colliding edges / edges checked."""
        return float(self.colliding_edges.size) / max(self.num_edges, 1)

    def __repr__(self) -> str:
        return (
            f"TrajectoryVerification(success={self.success}, step={self.step:.4g}, edges={self.num_edges}, "
            f"colliding edges={int(np.size(self.colliding_edges))}, colliding configurations="
            f"{self.num_colliding}, stretches={len(self.stretches)}, {self.method}, {self.checker}, "
            f"{_repr.seconds(self.seconds)})"
        )

    def summary(self) -> str:
        if self.success:
            return (f"verified: {self.num_edges} edges free at step {self.step:.4g} ({self.method}, "
                    f"{self.checker})")
        return (f"in collision: {self.colliding_edges.size}/{self.num_edges} edges, {self.num_colliding} "
                f"configurations, {len(self.stretches)} stretches at step {self.step:.4g} ({self.method}, "
                f"{self.checker})")


def verify_trajectory(trajectory: Any, checker: CollisionChecker, *, step: float | None = None,
                      regions: Sequence[HPolyhedron] | None = None) -> TrajectoryVerification:
    """Check ``trajectory`` densely with ``checker``: ``edges_free`` between consecutive verification points.

    Parameters
    ----------
    trajectory : Trajectory
    checker : CollisionChecker
        Needs ``edges_free(Qa, Qb, step)`` and ``are_free(Q)``.
    step : float, optional
        Verification step; default :func:`verification_step` (``min(checker.resolution, 1/256)``).
    regions : sequence of HPolyhedron, optional
        The map, to report which regions contain each colliding configuration.

    Returns
    -------
    TrajectoryVerification

    Raises
    ------
    InvalidInputError
        A checker without ``edges_free`` / ``are_free``, a bad step, or a trajectory of another dimension.

    Examples
    --------
    >>> import numpy as np
    >>> from gcsbridge.collision.base import BatchCollisionChecker
    >>> from gcsbridge.gcs.trajectory import Trajectory
    >>> class Wall(BatchCollisionChecker):  # x in [0.4, 0.6] is an obstacle
    ...     def _are_free(self, Q):
    ...         return ~((Q[:, 0] >= 0.4) & (Q[:, 0] <= 0.6))
    >>> traj = Trajectory.from_polyline([[0.0, 0.0], [1.0, 0.0]], order=1)
    >>> v = verify_trajectory(traj, Wall([0, 0], [1, 1], resolution=0.05))
    >>> near_wall = bool(np.all(np.abs(v.colliding_points[:, 0] - 0.5) <= 0.1 + 1e-9))
    >>> v.success, v.step, len(v.stretches), near_wall
    (False, 0.00390625, 1, True)
    """
    require_edges_free(checker, "verify_trajectory")
    t0 = time.perf_counter()
    step = verification_step(checker, step)
    if int(getattr(checker, "dim", trajectory.dim)) != trajectory.dim:
        raise InvalidInputError(
            f"verify_trajectory: trajectory is {trajectory.dim}-D, checker is {checker.dim}-D"
        )
    times, Q = trajectory.verification_samples(step)
    if Q.shape[0] == 1:
        times, Q = np.repeat(times, 2), np.repeat(Q, 2, axis=0)
    free_edges = np.asarray(checker.edges_free(Q[:-1], Q[1:], step), dtype=bool)
    bad = np.flatnonzero(~free_edges)
    pts: list[np.ndarray] = []
    tms: list[float] = []
    if bad.size:
        idx = np.unique(np.concatenate([bad, bad + 1]))
        pfree = dict(zip(idx.tolist(), np.asarray(checker.are_free(Q[idx]), dtype=bool).tolist()))
        seen: set[int] = set()
        for k in bad.tolist():
            found = False
            for i in (k, k + 1):
                if not pfree[i]:
                    found = True
                    if i not in seen:
                        seen.add(i)
                        pts.append(Q[i])
                        tms.append(float(times[i]))
            if not found:
                pts.append(0.5 * (Q[k] + Q[k + 1]))
                tms.append(0.5 * float(times[k] + times[k + 1]))
    Q_col = np.array(pts).reshape(-1, trajectory.dim)
    t_col = np.array(tms, dtype=float)
    order = np.argsort(t_col, kind="stable")
    Q_col, t_col = Q_col[order], t_col[order]
    if regions is not None and len(Q_col):
        regs = list(regions)
        containing = tuple(tuple(k for k, R in enumerate(regs) if R.contains(q, tol=1e-9)) for q in Q_col)
    else:
        containing = tuple(() for _ in range(len(Q_col)))
    stretches: list[tuple[int, int]] = []
    for k in bad.tolist():
        if stretches and stretches[-1][1] == k:
            stretches[-1] = (stretches[-1][0], k + 1)
        else:
            stretches.append((k, k + 1))
    return TrajectoryVerification(success=bad.size == 0, step=step, method="edges_free",
                                  checker=type(checker).__name__, num_points=int(Q.shape[0]),
                                  num_edges=int(Q.shape[0] - 1), times=times, colliding_edges=bad,
                                  colliding_points=Q_col, colliding_times=t_col, colliding_regions=containing,
                                  stretches=tuple(stretches), seconds=time.perf_counter() - t0)


def can_certify(checker: Any) -> bool:
    """Whether :func:`certify_trajectory` works with ``checker``: it has ``motion_bound()`` and ``padded()``
    (sphere-model robots, :class:`~gcsbridge.collision.spheres.SphereRobotChecker`)."""
    return all(callable(getattr(checker, name, None)) for name in ("motion_bound", "padded"))


def certification_padding(checker: Any, step: float = CERTIFY_STEP) -> float:
    """The padding (metres) that makes a check at samples ``step`` apart a continuous-time certificate:
    ``checker.motion_bound() * step`` (see :func:`certify_trajectory`).

    Raises
    ------
    InvalidInputError
        A checker without ``motion_bound()`` and ``padded()`` (only sphere-model robots have them), or a bad
        step.
    """
    step = check_scalar(step, "certification step", float, min_val=0.0, include_min=False)
    if not can_certify(checker):
        raise InvalidInputError(
            f"certify_trajectory needs a checker with motion_bound() and padded() (a SphereRobotChecker), "
            f"got {type(checker).__name__}")
    return float(checker.motion_bound()) * step


def certify_trajectory(trajectory: Any, checker: Any, *,
                       step: float = CERTIFY_STEP) -> TrajectoryVerification:
    """Certify that ``trajectory`` is collision-free at every instant, not only at checked configurations.

    A discrete check at step ``h`` (:func:`verify_trajectory`) can miss a collision that the trajectory enters
    for an arc shorter than ``h``. This one cannot, for the checker's geometric model:

    * the samples of :meth:`Trajectory.verification_samples(step)` are at most ``step`` apart in arc length
      (joint space), so every configuration of the trajectory is within ``step / 2`` of a sample;
    * no point of the robot moves farther than ``L step / 2`` between them, ``L = checker.motion_bound()``
      (a configuration-independent bound from the kinematic chain);
    * so if every sample is free for the checker with its padding raised by ``p = L step``
      (:func:`certification_padding`), every sphere is more than ``r + L step / 2`` from every obstacle at
      every sample, hence more than ``r`` at every instant; two robot spheres, each moving ``L step / 2``,
      stay more than ``r1 + r2`` apart.

    Parameters
    ----------
    trajectory : Trajectory
    checker : SphereRobotChecker
        Any checker with ``motion_bound()`` and ``padded(extra)``.
    step : float
        Sample spacing (configuration units); default :data:`CERTIFY_STEP`.

    Returns
    -------
    TrajectoryVerification
        ``method`` is ``"certified (padding P m)"``; ``success`` means certified. A failure means some
        sample comes within ``P`` of an obstacle (not necessarily a collision).
    """
    pad = certification_padding(checker, step)
    ver = verify_trajectory(trajectory, checker.padded(pad), step=step)  # padded() keeps its copy
    return dataclasses.replace(ver, method=f"certified (padding {pad:.3g} m)", checker=type(checker).__name__)
