"""Verified trajectories and automatic repair: the step after GCSTrajOpt that the paper leaves open.

IRIS regions are only probabilistically collision-free (the paper, Sec. II; Table I's note: "trajectories generated
by GCSTrajOpt may still contain collisions ... beyond the scope of this work"), and the optimal trajectory hugs
region boundaries, where the colliding slivers are. This module makes what :func:`gcsbridge.api.plan` returns
verified either way (see ``docs/algorithms/repair.md``):

1. :func:`verify_trajectory` — dense check of the trajectory: ``checker.edges_free`` between consecutive points of
   :meth:`Trajectory.verification_samples <gcsbridge.gcs.trajectory.Trajectory.verification_samples>` at
   ``step = min(checker.resolution, 1/64)`` (endpoints included); colliding configurations, their times, the
   regions containing them and the colliding stretches.
2. :func:`cut_regions` — for each colliding configuration, cut every region that contains it with a separating
   hyperplane (the IRIS-ZO step: bisect from the region's MVE centre, or from the point the region must keep, to
   the collision boundary; plane tangent to the MVE there), greedily nearest-first as in IRIS-ZO's inner loop.
   The start, the goals and the region's seed are never cut off.
3. :func:`repair_trajectory` — rounds of cut -> incremental graph update -> re-bridging when start and goal
   disconnect (the inflator gets the collisions found so far as ``avoid_points``, see :class:`AvoidingInflator`)
   -> re-solve GCS -> re-verify, within :class:`RepairOptions`' budget (rounds and seconds);
4. :func:`fallback_stretches` — the guaranteed end: every still-colliding stretch is replaced by an RRT-Connect
   path between the free configurations around it (shortcut, every edge checked at the verification step), and
   the whole trajectory is verified again.

Nothing here modifies the caller's regions or graph: :class:`~gcsbridge.graph.RegionGraph` is copied first.
"""

from __future__ import annotations

import dataclasses
import enum
import inspect
import math
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _repr
from .errors import EmptySetError, InvalidInputError, SolverError, UnboundedSetError
from .sets import HPolyhedron

__all__ = [
    "DEFAULT_MAX_STEP",
    "verification_step",
    "TrajectoryVerification",
    "verify_trajectory",
    "CutPlane",
    "cut_regions",
    "AvoidingInflator",
    "RepairOptions",
    "RepairStatus",
    "RepairRound",
    "FallbackPatch",
    "RepairResult",
    "fallback_stretches",
    "repair_trajectory",
]

DEFAULT_MAX_STEP = 1.0 / 64.0
"""Coarsest verification step (configuration units, rad on the Panda): the issue's 1/64 rad."""


# ----------------------------------------------------------------------------------------------------------------
# 1. verification
# ----------------------------------------------------------------------------------------------------------------
def verification_step(checker: Any, step: float | None = None) -> float:
    """The verification step: ``step`` if given, else ``min(checker.resolution, DEFAULT_MAX_STEP)``.

    Raises
    ------
    InvalidInputError
        ``step`` not positive and finite, or no ``step`` and a checker without a positive ``resolution``.
    """
    if step is not None:
        s = float(step)
        if not (math.isfinite(s) and s > 0):
            raise InvalidInputError(f"verification step must be positive and finite, got {step!r}")
        return s
    res = getattr(checker, "resolution", None)
    try:
        res = float(res) if res is not None else math.inf
    except (TypeError, ValueError):
        raise InvalidInputError(f"checker.resolution must be a number, got {res!r}") from None
    if not (res > 0):
        raise InvalidInputError(f"checker.resolution must be positive, got {res!r}")
    return min(res, DEFAULT_MAX_STEP)


def _require_edges_free(checker: Any, what: str) -> None:
    if not callable(getattr(checker, "edges_free", None)) or not callable(getattr(checker, "are_free", None)):
        raise InvalidInputError(
            f"{what}: checker {type(checker).__name__} has no edges_free(Qa, Qb, step) and are_free(Q) methods; "
            "dense trajectory verification needs both (gcsbridge.collision.BatchCollisionChecker provides them)"
        )


@dataclasses.dataclass(frozen=True)
class TrajectoryVerification:
    """Outcome of :func:`verify_trajectory`.

    Attributes
    ----------
    ok : bool
        Every edge between consecutive verification points is free.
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
        Configurations in collision (``are_free`` False) at the ends of colliding edges; when neither end collides
        (a checker whose edges_free checks more than the points), the edge's midpoint.
    colliding_times : numpy.ndarray, shape (c,)
    colliding_regions : tuple of tuple of int
        For each colliding configuration, the indices (into ``regions`` as given) of the regions containing it;
        empty tuples when no regions were given or the configuration lies in none.
    stretches : tuple of (int, int)
        Maximal runs of colliding edges as verification point indices ``(a, b)``: points ``a`` and ``b`` are the
        free configurations around the run (``b = a + number of edges``).
    seconds : float
    """

    ok: bool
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
    def num_colliding(self) -> int:
        """Number of colliding configurations found."""
        return int(self.colliding_points.shape[0])

    @property
    def colliding_fraction(self) -> float:
        """Colliding edges / edges checked."""
        return float(self.colliding_edges.size) / max(self.num_edges, 1)

    def __repr__(self) -> str:
        return (f"TrajectoryVerification(ok={self.ok}, step={self.step:.4g}, edges={self.num_edges}, colliding edges="
                f"{int(np.size(self.colliding_edges))}, colliding configurations={self.num_colliding}, stretches="
                f"{len(self.stretches)}, {self.method}, {self.checker}, {_repr.seconds(self.seconds)})")

    def summary(self) -> str:
        if self.ok:
            return f"verified: {self.num_edges} edges free at step {self.step:.4g} ({self.method}, {self.checker})"
        return (f"in collision: {self.colliding_edges.size}/{self.num_edges} edges, {self.num_colliding} "
                f"configurations, {len(self.stretches)} stretches at step {self.step:.4g} ({self.method}, "
                f"{self.checker})")


def verify_trajectory(trajectory: Any, checker: Any, *, step: float | None = None,
                      regions: Sequence[HPolyhedron] | None = None) -> TrajectoryVerification:
    """Check ``trajectory`` densely with ``checker``: ``edges_free`` between consecutive verification points.

    Parameters
    ----------
    trajectory : Trajectory
    checker : CollisionChecker
        Needs ``edges_free(Qa, Qb, step)`` and ``are_free(Q)``.
    step : float, optional
        Verification step; default :func:`verification_step` (``min(checker.resolution, 1/64)``).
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
    >>> v.ok, v.step, len(v.stretches), bool(np.all(np.abs(v.colliding_points[:, 0] - 0.5) <= 0.1 + 1e-9))
    (False, 0.015625, 1, True)
    """
    _require_edges_free(checker, "verify_trajectory")
    t0 = time.perf_counter()
    step = verification_step(checker, step)
    if int(getattr(checker, "dim", trajectory.dim)) != trajectory.dim:
        raise InvalidInputError(f"verify_trajectory: trajectory is {trajectory.dim}-D, checker is {checker.dim}-D")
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
    P = np.array(pts).reshape(-1, trajectory.dim)
    T = np.array(tms, dtype=float)
    order = np.argsort(T, kind="stable")
    P, T = P[order], T[order]
    if regions is not None and len(P):
        regs = list(regions)
        containing = tuple(tuple(k for k, R in enumerate(regs) if R.contains(p, tol=1e-9)) for p in P)
    else:
        containing = tuple(() for _ in range(len(P)))
    stretches: list[tuple[int, int]] = []
    for k in bad.tolist():
        if stretches and stretches[-1][1] == k:
            stretches[-1] = (stretches[-1][0], k + 1)
        else:
            stretches.append((k, k + 1))
    return TrajectoryVerification(
        ok=bad.size == 0, step=step, method="edges_free", checker=type(checker).__name__, num_points=int(Q.shape[0]),
        num_edges=int(Q.shape[0] - 1), times=times, colliding_edges=bad, colliding_points=P, colliding_times=T,
        colliding_regions=containing, stretches=tuple(stretches), seconds=time.perf_counter() - t0,
    )


# ----------------------------------------------------------------------------------------------------------------
# 2. separating cuts (the IRIS-ZO step at the colliding configurations)
# ----------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class CutPlane:
    """One half-space ``a^T q <= b`` added to a region by :func:`cut_regions`.

    Attributes
    ----------
    region_id : int
        Id (in the graph being repaired) of the region that was cut; the cut region gets ``new_region_id``.
    new_region_id : int
    a : numpy.ndarray, shape (dim,)
    b : float
    collision : numpy.ndarray
        The colliding configuration that caused the cut.
    boundary_point : numpy.ndarray
        The in-collision point found by bisection, on the plane (up to the margin).
    origin : str
        Where the bisection started: ``"mve_center"``, ``"keep_point"`` or ``"none"`` (no free origin: plane at
        the collision itself).
    round : int
    """

    region_id: int
    new_region_id: int
    a: np.ndarray
    b: float
    collision: np.ndarray
    boundary_point: np.ndarray
    origin: str
    round: int

    __repr__ = _repr.dataclass_repr


def _bisect(origin: np.ndarray, target: np.ndarray, checker: Any, steps: int) -> np.ndarray:
    """In-collision point within ``||target - origin|| / 2^steps`` of the collision boundary on the segment
    ``origin (free) -> target (in collision)``."""
    from .iris.zo import bisect_toward_center

    return bisect_toward_center(origin, target[None, :], lambda Q: np.asarray(checker.are_free(Q), bool), steps)[0]


def _plane_for(p: np.ndarray, q: np.ndarray, origin: np.ndarray, center: np.ndarray, metric: np.ndarray,
               keep: np.ndarray, margin: float) -> tuple[np.ndarray, float] | None:
    """A plane ``a^T x <= b`` with ``p`` and ``q`` cut off (``a^T p >= b``, ``a^T q > b``) and every ``keep`` row
    strictly inside; tangent to the MVE (normal ``metric (p - center)``) when that works, else orthogonal to
    ``p - origin``. ``None`` when neither works."""
    cands = []
    g = metric @ (p - center)
    if np.linalg.norm(g) > 0:
        cands.append(g / np.linalg.norm(g))
    d = p - origin
    if np.linalg.norm(d) > 0:
        cands.append(d / np.linalg.norm(d))
    for a in cands:
        top = float(a @ p)
        inner = [float(a @ origin)] + ([float(np.max(keep @ a))] if len(keep) else [])
        lo = max(inner)
        if top - lo <= 1e-9 or float(a @ q) <= lo + 1e-9:
            continue
        b = top - min(margin, 0.5 * (top - lo))
        return a, b
    return None


def cut_regions(
    graph: Any,
    collisions: np.ndarray,
    checker: Any,
    *,
    keep_points: Sequence[np.ndarray] = (),
    bisection_steps: int = 10,
    margin: float = 1e-3,
    round_index: int = 0,
    ellipsoids: dict | None = None,
    solver: str = "CLARABEL",
    solver_options: Mapping[str, Any] | None = None,
) -> tuple[list[CutPlane], list[np.ndarray]]:
    """Cut every region of ``graph`` that contains a colliding configuration, IN PLACE on ``graph`` (a copy).

    For region ``R`` (MVE ``E = {x : (x - c)^T M (x - c) <= 1}``) and the colliding configurations ``q`` it
    contains: the origin ``o`` of the bisection is ``c`` when it is free, else the first free point among the
    configurations ``R`` must keep (``keep_points`` inside ``R`` and ``R``'s seed); bisection ``o -> q``
    (``bisection_steps`` halvings) gives an in-collision point ``p`` near the collision boundary; the plane at ``p``
    is tangent to ``E`` (normal ``M (p - c)``, IRIS-ZO's ``tangent_plane``), moved in by ``margin`` but never past
    a kept point, or orthogonal to ``p - o`` when the tangent plane would cut a kept point off. Points are visited
    nearest-first in the metric of ``E`` and skipped when an earlier plane already cut them off (IRIS-ZO's greedy
    inner loop). The cut region replaces ``R`` (``remove_regions`` + ``add_regions``: only its edges are
    recomputed) and keeps ``R``'s seed.

    Returns
    -------
    planes : list of CutPlane
    uncut : list of numpy.ndarray
        Colliding configurations in no region, or that no plane could separate from the kept points.
    """
    collisions = np.atleast_2d(np.asarray(collisions, dtype=float))
    keep_all = [np.asarray(k, dtype=float) for k in keep_points]
    ellipsoids = {} if ellipsoids is None else ellipsoids
    by_region: dict[int, list[int]] = {}
    uncut: list[np.ndarray] = []
    for k, q in enumerate(collisions):
        ids = graph.regions_containing(q)
        if not ids:
            uncut.append(q)
        for i in ids:
            by_region.setdefault(int(i), []).append(k)
    planes: list[CutPlane] = []
    replaced: list[tuple[int, HPolyhedron, Any, list[tuple]]] = []
    for i, ks in sorted(by_region.items()):
        R = graph.region(i)
        seed = graph.seed(i)
        keep = [x for x in keep_all + ([seed] if seed is not None else []) if R.contains(x, tol=1e-9)]
        K = np.array(keep).reshape(-1, R.ambient_dimension)
        E = ellipsoids.get(id(R))
        if E is None:
            try:
                E = R.max_volume_inscribed_ellipsoid(solver=solver, solver_options=solver_options)
            except (SolverError, EmptySetError, UnboundedSetError):
                E = None
            ellipsoids[id(R)] = E
        if E is not None:
            c, M = E.center, E.metric
        else:  # no MVE: Chebyshev centre, Euclidean metric
            c, M = R.chebyshev_center()[0], np.eye(R.ambient_dimension)
        origins = [("mve_center", c)] + [("keep_point", x) for x in keep]
        free_o = np.asarray(checker.are_free(np.array([o for _, o in origins])), dtype=bool)
        Qk = collisions[ks]
        D = Qk - c
        order = np.argsort(np.einsum("ij,jk,ik->i", D, M, D), kind="stable")
        rows, offs, made = [], [], []
        for j in order.tolist():
            q = Qk[j]
            if rows and np.any(np.array(rows) @ q > np.array(offs)):
                continue  # already cut off
            plane = None
            for (name, o), ok in zip(origins, free_o):
                if not ok:
                    continue
                p = _bisect(o, q, checker, bisection_steps)
                plane = _plane_for(p, q, o, c, M, K, margin)
                if plane is not None:
                    made.append((plane, q, p, name))
                    break
            if plane is None:  # no free origin separates q: plane at q itself (if the kept points allow)
                plane = _plane_for(q, q, c, c, M, K, 0.0)
                if plane is None:
                    uncut.append(q)
                    continue
                made.append((plane, q, q, "none"))
            rows.append(plane[0])
            offs.append(plane[1])
        if rows:
            R_new = R.add_halfspaces(np.array(rows), np.array(offs))
            replaced.append((i, R_new, seed, made))
    if replaced:
        graph.remove_regions([i for i, *_ in replaced])
        new_ids = graph.add_regions([Rn for _, Rn, _, _ in replaced], [s for _, _, s, _ in replaced])
        for (i, _, _, made), nid in zip(replaced, new_ids):
            for (a, b), q, p, name in made:
                planes.append(CutPlane(i, int(nid), np.asarray(a), float(b), np.asarray(q), np.asarray(p), name,
                                       round_index))
    return planes, uncut


class AvoidingInflator:
    """A region inflator whose regions separate given configurations (``avoid_points``).

    When the wrapped inflator's ``inflate`` accepts ``avoid_points`` (IRIS-ZO), they are passed on; otherwise the
    region it returns is cut at the avoid points it contains with :func:`cut_regions`' plane (keeping its seed).

    Parameters
    ----------
    inflator : RegionInflator
    avoid_points : array_like, shape (k, dim)
    checker : CollisionChecker
        For the bisection of the post-hoc cut.
    """

    def __init__(self, inflator: Any, avoid_points, checker: Any) -> None:
        self.inflator = inflator
        self.avoid_points = np.atleast_2d(np.asarray(avoid_points, dtype=float))
        self.checker = checker
        self.name = getattr(inflator, "name", "")
        self.passes_avoid_points = _accepts(inflator.inflate, "avoid_points")

    def inflate(self, seed, domain: HPolyhedron, *, rng=None, containment_points=None):
        from .graph import RegionGraph
        from .iris.base import as_inflation_result

        kw: dict[str, Any] = {"rng": rng}
        if containment_points is not None:
            kw["containment_points"] = containment_points
        if self.passes_avoid_points and len(self.avoid_points):
            kw["avoid_points"] = self.avoid_points
        res = as_inflation_result(self.inflator.inflate(seed, domain, **kw), seed, self.name)
        inside = np.atleast_1d(res.region.contains(self.avoid_points)) if len(self.avoid_points) else np.zeros(0, bool)
        if not np.any(inside):
            return res
        G = RegionGraph([res.region], [res.seed])
        keep = [np.asarray(seed, float)] + ([] if containment_points is None else
                                            list(np.atleast_2d(np.asarray(containment_points, float))))
        cut_regions(G, self.avoid_points[inside], self.checker, keep_points=keep)
        return dataclasses.replace(res, region=G.region(G.ids()[0]))

    def __repr__(self) -> str:
        return f"AvoidingInflator({self.inflator!r}, {len(self.avoid_points)} avoid points)"


def _accepts(fn: Any, name: str) -> bool:
    try:
        params = inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False
    return name in params or any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


# ----------------------------------------------------------------------------------------------------------------
# 3. fallback: RRT-Connect around every still-colliding stretch
# ----------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class FallbackPatch:
    """A stretch ``[t_start, t_end]`` of the trajectory replaced by a verified RRT-Connect path.

    Attributes
    ----------
    t_start, t_end : float
        Times in the trajectory before patching.
    q_start, q_end : numpy.ndarray
        The free configurations around the colliding stretch.
    path : numpy.ndarray or None
        The shortcut RRT-Connect path (``None`` when RRT-Connect failed).
    duration : float
        Time the patch takes (s) in the patched trajectory.
    status : str
        RRT-Connect's status.
    seconds : float
    """

    t_start: float
    t_end: float
    q_start: np.ndarray
    q_end: np.ndarray
    path: np.ndarray | None
    duration: float
    status: str
    seconds: float

    __repr__ = _repr.dataclass_repr


def _split_at_waypoints(stretches, times, waypoint_times) -> list[tuple[int, int]]:
    """Split stretches ``(a, b)`` at verification points whose time is a waypoint time (goals must be visited)."""
    out = []
    wt = np.asarray(sorted(waypoint_times), dtype=float)
    for a, b in stretches:
        cuts = [k for k in range(a + 1, b) if np.any(np.abs(wt - times[k]) <= 1e-12)]
        pts = [a] + sorted(set(cuts)) + [b]
        out += [(x, y) for x, y in zip(pts[:-1], pts[1:]) if y > x]
    return out


def fallback_stretches(
    trajectory: Any,
    verification: TrajectoryVerification,
    checker: Any,
    *,
    velocity_limits=None,
    waypoint_times: Sequence[float] = (),
    rrt_options: Any = None,
    rng=None,
    widen: int = 32,
) -> tuple[Any, list[FallbackPatch]]:
    """Replace every colliding stretch of ``trajectory`` by a verified RRT-Connect path (the guaranteed fallback).

    For each stretch ``(a, b)`` of ``verification`` (split at ``waypoint_times`` so every goal is still visited),
    left to right: RRT-Connect from the free configuration ``Q[a]`` to ``Q[b]`` in the checker's box, edges checked
    at the verification step, shortcut, every edge re-checked with ``edges_free``. When that fails (the free ends
    can hug the obstacle), it is retried between configurations ``widen`` verification points further out, then
    between the ends of the leg (the previous and next goal), never inside a colliding stretch and never across a
    goal; a widened patch swallows the stretches it covers. The polylines become straight Bézier segments
    (:meth:`Trajectory.from_polyline <gcsbridge.gcs.trajectory.Trajectory.from_polyline>`, timed by
    ``velocity_limits``) between the unchanged parts (:meth:`Trajectory.restrict`). Region indices are dropped
    (the patches lie in no region).

    Returns
    -------
    trajectory : Trajectory
        The patched trajectory (``trajectory`` itself when some stretch could not be patched; see the patches).
    patches : list of FallbackPatch
    """
    from .gcs.trajectory import Trajectory
    from .rrt import RRTConnectOptions, rrt_connect
    from .typing import as_rng

    step = verification.step
    times = verification.times
    _, Q = trajectory.verification_samples(step)
    if Q.shape[0] == 1:
        Q = np.repeat(Q, 2, axis=0)
    m = Q.shape[0]
    stretches = sorted(_split_at_waypoints(verification.stretches, times, waypoint_times))
    wt = np.asarray(sorted(waypoint_times), dtype=float)
    leg_marks = sorted({0, m - 1} | {int(k) for k in range(m) if np.any(np.abs(wt - times[k]) <= 1e-12)})
    opts = rrt_options if rrt_options is not None else RRTConnectOptions(
        max_iterations=20_000, max_seconds=30.0, shortcut_iterations=200, batch_size=8)
    opts = dataclasses.replace(opts, resolution=step)
    gens = iter(as_rng(rng).spawn(3 * max(len(stretches), 1)))
    lower, upper = np.asarray(checker.lower, float), np.asarray(checker.upper, float)

    def inside_stretch(k: int):
        return next(((a, b) for a, b in stretches if a < k < b), None)

    def within_limits(q) -> bool:
        return bool(np.all(q >= lower - 1e-9) and np.all(q <= upper + 1e-9))

    patches: list[FallbackPatch] = []
    ok = True
    prev_end = 0
    n = 0
    while n < len(stretches):
        a, b = stretches[n]
        if a < prev_end:  # swallowed by the previous (widened) patch
            n += 1
            continue
        t1 = time.perf_counter()
        leg_lo = max([x for x in leg_marks if x <= a] + [prev_end])
        leg_hi = min(x for x in leg_marks if x >= b)
        tries = [(a, b), (max(leg_lo, a - widen), min(leg_hi, b + widen)), (leg_lo, leg_hi)]
        path, status, used = None, "not_run", (a, b)
        seen: set[tuple[int, int]] = set()
        for aa, bb in tries:
            s_in, e_in = inside_stretch(aa), inside_stretch(bb)
            aa = s_in[0] if s_in is not None else aa
            bb = e_in[1] if e_in is not None else bb
            aa = max(aa, prev_end)
            if (aa, bb) in seen:
                continue
            seen.add((aa, bb))
            qa, qb = Q[aa], Q[bb]
            if not (within_limits(qa) and within_limits(qb)):
                status = "endpoint_outside_joint_limits"
                continue
            res = rrt_connect(np.clip(qa, lower, upper), np.clip(qb, lower, upper), checker, lower=lower,
                              upper=upper, options=opts, rng=next(gens))
            status = res.status.value
            if res.success:
                cand = np.array(res.path)
                cand[0], cand[-1] = qa, qb
                if bool(np.all(checker.edges_free(cand[:-1], cand[1:], step))):  # the dense re-check
                    path, used = cand, (aa, bb)
                    break
                status = "dense_recheck_failed"
        aa, bb = used
        if path is None:
            ok = False
            patches.append(FallbackPatch(float(times[a]), float(times[b]), Q[a], Q[b], None, 0.0, status,
                                         time.perf_counter() - t1))
            prev_end = b
            n += 1
            continue
        seg = Trajectory.from_polyline(path, max(trajectory.order, 1), velocity_limits)
        patches.append(FallbackPatch(float(times[aa]), float(times[bb]), Q[aa], Q[bb], path, seg.duration,
                                     "success", time.perf_counter() - t1))
        prev_end = bb
        n += 1
    if not ok or not patches or trajectory.order < 1:
        return trajectory, patches
    pieces = []
    t_prev = trajectory.start_time
    for p in patches:
        if p.t_start > t_prev:
            pieces.append(trajectory.restrict(t_prev, p.t_start))
        pieces.append(Trajectory.from_polyline(p.path, trajectory.order, velocity_limits))
        t_prev = p.t_end
    if t_prev < trajectory.end_time:
        pieces.append(trajectory.restrict(t_prev, trajectory.end_time))
    pieces = [Trajectory(x.control_points, x.durations) for x in pieces]  # the patches lie in no region
    return Trajectory.concatenate(pieces), patches


# ----------------------------------------------------------------------------------------------------------------
# 4. the repair loop
# ----------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True, kw_only=True)
class RepairOptions:
    """Budget and knobs of :func:`repair_trajectory`.

    Attributes
    ----------
    max_rounds : int
        Cut -> (re-bridge) -> re-solve -> re-verify rounds at most (>= 0). Default 3.
    max_seconds : float
        Time budget of the rounds (s, >= 0); a round starts only while time is left. The fallback is outside this
        budget (it has its own, ``rrt_options``). Default 60.
    fallback : bool
        End with :func:`fallback_stretches` when the rounds leave collisions. Default True.
    step : float, optional
        Verification step; default ``min(checker.resolution, 1/64)``.
    bisection_steps : int
        Halvings of the bisection to the collision boundary (IRIS-ZO's ``bisection_steps``). Default 10.
    margin : float
        How far inside the boundary point the plane goes (configuration units; never past a kept point).
    rebridge : bool
        When the cuts of a round disconnect a leg's start and goal: re-run GCS-Bridging on that leg (True; the
        inflator gets the collisions found so far as ``avoid_points``), or undo cuts, most recent region first, until
        the leg is connected again (False, default), leaving those collisions to the fallback. Re-bridging was
        measured at 10–55 s per round on the Panda (``docs/algorithms/repair.md``), undoing at well under 1 s.
    rrt_options : RRTConnectOptions, optional
        Options of the fallback's RRT-Connect (its ``resolution`` is always the verification step).
    """

    max_rounds: int = 3
    max_seconds: float = 60.0
    fallback: bool = True
    step: float | None = None
    bisection_steps: int = 10
    margin: float = 1e-3
    rebridge: bool = False
    rrt_options: Any = None

    def __post_init__(self) -> None:
        if isinstance(self.max_rounds, bool) or int(self.max_rounds) != self.max_rounds or self.max_rounds < 0:
            raise InvalidInputError(f"RepairOptions: max_rounds must be a non-negative integer, got {self.max_rounds!r}")
        object.__setattr__(self, "max_rounds", int(self.max_rounds))
        ms = float(self.max_seconds)
        if not (ms >= 0) or math.isnan(ms):
            raise InvalidInputError(f"RepairOptions: max_seconds must be >= 0, got {self.max_seconds!r}")
        if int(self.bisection_steps) != self.bisection_steps or self.bisection_steps < 0:
            raise InvalidInputError(f"RepairOptions: bisection_steps must be >= 0, got {self.bisection_steps!r}")
        if not (math.isfinite(float(self.margin)) and self.margin >= 0):
            raise InvalidInputError(f"RepairOptions: margin must be finite and >= 0, got {self.margin!r}")
        if self.step is not None:
            verification_step(None, self.step)
        for name in ("fallback", "rebridge"):
            if not isinstance(getattr(self, name), bool):
                raise InvalidInputError(f"RepairOptions: {name} must be a bool, got {getattr(self, name)!r}")

    @property
    def has_budget(self) -> bool:
        """Whether any rounds can run."""
        return self.max_rounds > 0 and self.max_seconds > 0


class RepairStatus(enum.Enum):
    """Outcome of :func:`repair_trajectory`."""

    VERIFIED = "verified"
    """The input trajectory was already collision-free (no repair needed)."""
    REPAIRED = "repaired"
    """A GCS trajectory through the cut map is collision-free."""
    FALLBACK = "fallback"
    """Collision-free after replacing colliding stretches by RRT-Connect paths."""
    FAILED = "failed"
    """Still in collision (budget exhausted, fallback off or failed); ``message`` says why."""


@dataclasses.dataclass(frozen=True)
class RepairRound:
    """One round of :func:`repair_trajectory`."""

    index: int
    num_colliding_before: int
    num_planes: int
    num_uncut: int
    rebridged: bool
    trajopt_status: str
    num_colliding_after: int
    seconds: float
    num_undone: int = 0
    """Cut regions restored because their cuts disconnected start and goal (``rebridge=False``)."""

    __repr__ = _repr.dataclass_repr


@dataclasses.dataclass(frozen=True)
class RepairResult:
    """Outcome of :func:`repair_trajectory`.

    Attributes
    ----------
    status : RepairStatus
    trajectory : Trajectory
        Verified unless ``status`` is FAILED.
    verification : TrajectoryVerification
        Final check of ``trajectory``.
    initial_verification : TrajectoryVerification
    graph : RegionGraph
        The repaired map (a copy; the caller's is untouched).
    trajopt : GcsTrajoptResult or None
        The last successful GCS solve of the rounds (None when no round solved).
    rounds : tuple of RepairRound
    planes : tuple of CutPlane
    patches : tuple of FallbackPatch
    bridging : tuple of GcsBridgingResult
    message : str
    seconds : float
    seconds_rounds, seconds_fallback : float
    initial_trajectory : Trajectory or None
        The trajectory that was given (before repair).
    """

    status: RepairStatus
    trajectory: Any
    verification: TrajectoryVerification
    initial_verification: TrajectoryVerification
    graph: Any
    trajopt: Any
    rounds: tuple[RepairRound, ...]
    planes: tuple[CutPlane, ...]
    patches: tuple[FallbackPatch, ...]
    bridging: tuple[Any, ...]
    message: str
    seconds: float
    seconds_rounds: float = 0.0
    seconds_fallback: float = 0.0
    initial_trajectory: Any = None

    @property
    def ok(self) -> bool:
        return self.status is not RepairStatus.FAILED

    @property
    def num_rounds(self) -> int:
        return len(self.rounds)

    def __repr__(self) -> str:
        return (f"RepairResult(status={self.status.name}, rounds={len(self.rounds)}, planes={len(self.planes)}, "
                f"patches={len(self.patches)}, bridging={len(self.bridging)}, verified={bool(self.verification.ok)}, "
                f"{_repr.seconds(self.seconds)})")

    def summary(self) -> str:
        """A few lines: status and message, rounds, cuts, fallback patches, the final check."""
        lines = [f"repair: {self.status.name}" + (f": {self.message}" if self.message else ""),
                 f"  rounds: {len(self.rounds)}; planes cut: {len(self.planes)}; re-bridging runs: "
                 f"{len(self.bridging)}; fallback patches: {len(self.patches)}",
                 f"  final check: {self.verification.summary()}",
                 f"  time: {_repr.seconds(self.seconds)} (rounds {_repr.seconds(self.seconds_rounds)}, fallback "
                 f"{_repr.seconds(self.seconds_fallback)})"]
        return "\n".join(lines)


def _result_with(initial_trajectory: Any):
    """``RepairResult(...)`` with ``initial_trajectory`` filled in."""
    def make(*args, **kw) -> RepairResult:
        return RepairResult(*args, **kw, initial_trajectory=initial_trajectory)

    return make


def _legs_connected(graph: Any, points: Sequence[np.ndarray]) -> list[int]:
    """Indices ``k`` of the legs ``points[k] -> points[k + 1]`` whose ends are in no common component."""
    out = []
    for k, (a, b) in enumerate(zip(points[:-1], points[1:])):
        comps_a = {graph.component_of(i) for i in graph.regions_containing(a)}
        if not any(graph.component_of(j) in comps_a for j in graph.regions_containing(b)):
            out.append(k)
    return out


def _undo_disconnecting_cuts(G: Any, planes: list[CutPlane], snapshot: Mapping[int, tuple], points) -> tuple:
    """Restore cut regions (the most recently cut first) until every leg of ``points`` is connected again.

    Returns the planes that stay and the number of regions restored. ``G`` is modified in place (a copy).
    """
    by_new: dict[int, int] = {}
    for p in planes:
        by_new[p.new_region_id] = p.region_id
    undone: set[int] = set()
    for new_id in sorted(by_new, reverse=True):
        if not _legs_connected(G, points):
            break
        old_R, seed = snapshot[by_new[new_id]]
        G.remove_regions([new_id])
        G.add_regions([old_R], [seed])
        undone.add(new_id)
    return [p for p in planes if p.new_region_id not in undone], len(undone)


def _waypoint_times(trajopt: Any) -> list[float]:
    legs = getattr(trajopt, "legs", ()) or ()
    if len(legs) < 2:
        return []
    return list(np.cumsum([leg.trajectory.duration for leg in legs])[:-1])


def repair_trajectory(
    graph: Any,
    checker: Any,
    trajectory: Any,
    *,
    start,
    goals: Sequence[Any],
    inflator: Any = None,
    strategy: str = "hybrid",
    bridging_options: Any = None,
    trajopt_options: Any = None,
    solver: str = "CLARABEL",
    solver_options: Mapping[str, Any] | None = None,
    executor: Any = "serial",
    rng=None,
    options: RepairOptions | None = None,
    trajopt: Any = None,
    velocity_limits=None,
) -> RepairResult:
    """Automatic repair of a GCS trajectory (the step after GCSTrajOpt; see ``docs/algorithms/repair.md``).

    Rounds, while the trajectory collides and the budget lasts: :func:`cut_regions` at the colliding
    configurations (start, goals and seeds kept) -> incremental overlap-graph update -> GCS-Bridging on each leg
    whose ends disconnected (inflator wrapped in :class:`AvoidingInflator` with every collision found so far) ->
    :func:`~gcsbridge.gcs.solve_gcs_trajopt` -> :func:`verify_trajectory`. Then, if collisions remain,
    :func:`fallback_stretches` on the trajectory with the fewest colliding edges.

    Parameters
    ----------
    graph : RegionGraph or sequence of HPolyhedron
        The map the trajectory was planned in; copied, never modified.
    checker : CollisionChecker
        Needs ``edges_free`` and ``are_free``.
    trajectory : Trajectory
        The GCS trajectory to verify and repair.
    start, goals
        ``q_s`` and the goal sequence the trajectory visits.
    inflator : RegionInflator, optional
        For re-bridging; without one, a disconnection ends the rounds.
    strategy, bridging_options, executor
        Of :func:`~gcsbridge.bridging.gcs_bridging` (its ``max_time`` is capped by the remaining budget).
    trajopt_options, solver, solver_options
        Of the GCS re-solves.
    rng
        Randomness of bridging, rounding and the fallback.
    options : RepairOptions, optional
    trajopt : GcsTrajoptResult, optional
        The result that produced ``trajectory`` (its legs give the goal times the fallback must keep).
    velocity_limits : array_like, optional
        Timing of the fallback's straight segments (default: ``trajopt_options``' velocity bounds, else unit speed).

    Returns
    -------
    RepairResult

    Raises
    ------
    InvalidInputError
        A checker without ``edges_free``, bad options, a start or goal in collision.
    """
    from .bridging import GcsBridgingOptions, gcs_bridging
    from .gcs import solve_gcs_trajopt
    from .graph import RegionGraph
    from .typing import as_config, as_rng

    t_begin = time.perf_counter()
    result = _result_with(trajectory)
    _require_edges_free(checker, "repair_trajectory")
    options = RepairOptions() if options is None else options
    if not isinstance(options, RepairOptions):
        raise InvalidInputError(f"repair_trajectory: options must be RepairOptions, got {type(options)!r}")
    G = graph.copy() if isinstance(graph, RegionGraph) else RegionGraph(list(graph))
    dim = int(checker.dim)
    q_s = as_config(start, dim, "start")
    goal_list = [as_config(g, dim, f"goals[{k}]") for k, g in enumerate(goals)]
    if not goal_list:
        raise InvalidInputError("repair_trajectory: goals is empty")
    points = [q_s, *goal_list]
    free = np.asarray(checker.are_free(np.array(points)), dtype=bool)
    if not free[0]:
        raise InvalidInputError(f"repair_trajectory: start {q_s.tolist()} is in collision")
    if not np.all(free[1:]):
        raise InvalidInputError(f"repair_trajectory: goal {int(np.flatnonzero(~free[1:])[0])} is in collision")
    step = verification_step(checker, options.step)
    if velocity_limits is None and trajopt_options is not None and trajopt_options.velocity_upper is not None:
        lo, hi = trajopt_options.velocity_bounds(dim)
        velocity_limits = np.minimum(np.abs(lo), hi) if lo is not None else hi
        if np.any(velocity_limits <= 0):
            velocity_limits = None
    g_rounds, g_fallback = as_rng(rng).spawn(2)

    def regions_list():
        return [G.region(i) for i in G.ids()]

    ver0 = verify_trajectory(trajectory, checker, step=step, regions=regions_list())
    traj, ver, tr_last = trajectory, ver0, trajopt
    best = (traj, ver, trajopt)
    rounds: list[RepairRound] = []
    planes: list[CutPlane] = []
    bridging: list[Any] = []
    avoid: list[np.ndarray] = []
    ellipsoids: dict = {}
    message = ""
    if ver.ok:
        return result(RepairStatus.VERIFIED, traj, ver, ver0, G, trajopt, (), (), (), (), "",
                            time.perf_counter() - t_begin)
    if not options.has_budget:
        message = f"repair budget is zero (max_rounds={options.max_rounds}, max_seconds={options.max_seconds})"
    deadline = t_begin + options.max_seconds
    round_rngs = g_rounds.spawn(max(options.max_rounds, 1))
    k = 0
    while not ver.ok and k < options.max_rounds and time.perf_counter() < deadline:
        t_round = time.perf_counter()
        n_before = ver.num_colliding
        snapshot = {i: (G.region(i), G.seed(i)) for i in G.ids()}
        n_undone = 0
        new_planes, uncut = cut_regions(G, ver.colliding_points, checker, keep_points=points,
                                        bisection_steps=options.bisection_steps, margin=options.margin,
                                        round_index=k, ellipsoids=ellipsoids, solver=solver,
                                        solver_options=solver_options)
        avoid += list(ver.colliding_points)
        g_bridge, g_gcs = round_rngs[k].spawn(2)
        if new_planes and _legs_connected(G, points) and not (options.rebridge and inflator is not None):
            new_planes, n_undone = _undo_disconnecting_cuts(G, new_planes, snapshot, points)
        planes += new_planes
        if not new_planes:
            message = (f"round {k}: no cut kept ({len(uncut)} colliding configurations lie in no region or cannot "
                       f"be separated from the start, goals or seeds; {n_undone} cut regions undone because they "
                       "disconnected start and goal)")
            rounds.append(RepairRound(k, n_before, 0, len(uncut), False, "not_run", n_before,
                                      time.perf_counter() - t_round, n_undone))
            break
        # re-bridge the legs whose ends the cuts disconnected
        rebridged = False
        broken = _legs_connected(G, points)
        failed = ""
        if broken:
            if not options.rebridge or inflator is None:
                failed = "the cuts disconnected start and goal and re-bridging is off (or no inflator)"
            else:
                rebridged = True
                opts = bridging_options if bridging_options is not None else \
                    GcsBridgingOptions(stop_when_start_goal_connected=True)
                left = max(deadline - time.perf_counter(), 1e-3)
                opts = dataclasses.replace(opts, max_time=min(opts.max_time or math.inf, left))
                avoiding = AvoidingInflator(inflator, np.array(avoid), checker)
                for leg, gb in zip(broken, g_bridge.spawn(len(broken))):
                    a, b = points[leg], points[leg + 1]
                    if not _legs_connected(G, [a, b]):
                        continue
                    res = gcs_bridging(G, checker, avoiding, strategy=strategy, options=opts, executor=executor,
                                       rng=gb, start=a, goal=b)
                    bridging.append(res)
                    G = res.graph
                    if not res.success:
                        failed = f"re-bridging leg {leg} failed ({res.status.value})"
                        break
        if failed:
            message = f"round {k}: {failed}"
            rounds.append(RepairRound(k, n_before, len(new_planes), len(uncut), rebridged, "not_run", n_before,
                                      time.perf_counter() - t_round, n_undone))
            break
        # re-solve and re-verify
        ids = G.ids()
        index = {i: n for n, i in enumerate(ids)}
        edges = [(index[i], index[j]) for i, j in G.edges()]
        regs = regions_list()
        kw: dict[str, Any] = {"goals": goal_list} if len(goal_list) > 1 else {}
        tr = solve_gcs_trajopt(regs, q_s, None if len(goal_list) > 1 else goal_list[0], options=trajopt_options,
                               edges=edges, solver=solver, solver_options=solver_options, rng=g_gcs, **kw)
        if tr.trajectory is None:
            message = f"round {k}: GCS re-solve failed ({tr.status.value}: {tr.message})"
            rounds.append(RepairRound(k, n_before, len(new_planes), len(uncut), rebridged, tr.status.value, n_before,
                                      time.perf_counter() - t_round, n_undone))
            break
        traj, tr_last = tr.trajectory, tr
        ver = verify_trajectory(traj, checker, step=step, regions=regs)
        if ver.colliding_edges.size <= best[1].colliding_edges.size:
            best = (traj, ver, tr)
        rounds.append(RepairRound(k, n_before, len(new_planes), len(uncut), rebridged, tr.status.value,
                                  ver.num_colliding, time.perf_counter() - t_round, n_undone))
        k += 1
    t_rounds = time.perf_counter() - t_begin
    if ver.ok:
        return result(RepairStatus.REPAIRED, traj, ver, ver0, G, tr_last, tuple(rounds), tuple(planes), (),
                            tuple(bridging), "", time.perf_counter() - t_begin, t_rounds, 0.0)
    if not message:
        message = (f"budget exhausted after {len(rounds)} round(s) "
                   f"(max_rounds={options.max_rounds}, max_seconds={options.max_seconds:g})")
    if not options.fallback:
        return result(RepairStatus.FAILED, traj, ver, ver0, G, tr_last, tuple(rounds), tuple(planes), (),
                            tuple(bridging), message + "; fallback off", time.perf_counter() - t_begin, t_rounds,
                            0.0)
    # the guaranteed fallback, on the trajectory with the fewest colliding edges
    t_fb = time.perf_counter()
    traj_b, ver_b, tr_b = best
    patched, patches = traj_b, []
    for attempt in range(3):  # restriction resamples the kept parts: re-verify and patch what a finer look finds
        patched, new = fallback_stretches(patched, ver_b, checker, velocity_limits=velocity_limits,
                                          waypoint_times=_waypoint_times(tr_b) if attempt == 0 else (),
                                          rrt_options=options.rrt_options, rng=g_fallback.spawn(1)[0])
        patches += new
        if any(p.path is None for p in new):
            break
        ver_b = verify_trajectory(patched, checker, step=step)
        if ver_b.ok:
            break
    seconds_fb = time.perf_counter() - t_fb
    if ver_b.ok:
        return result(RepairStatus.FALLBACK, patched, ver_b, ver0, G, tr_last, tuple(rounds), tuple(planes),
                            tuple(patches), tuple(bridging), message + f"; {len(patches)} stretch(es) replaced by "
                            "RRT-Connect paths", time.perf_counter() - t_begin, t_rounds, seconds_fb)
    bad = [p for p in patches if p.path is None]
    why = f"RRT-Connect failed on {len(bad)} stretch(es) ({', '.join(sorted({p.status for p in bad}))})" if bad \
        else "the patched trajectory still collides"
    return result(RepairStatus.FAILED, traj_b, verify_trajectory(traj_b, checker, step=step), ver0, G, tr_last,
                        tuple(rounds), tuple(planes), tuple(patches), tuple(bridging), f"{message}; fallback: {why}",
                        time.perf_counter() - t_begin, t_rounds, seconds_fb)
