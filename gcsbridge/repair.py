"""Verified trajectories and automatic repair: the step after GCSTrajOpt that the paper leaves open.

IRIS regions are only probabilistically collision-free (the paper, Sec. II; Table I's note: "trajectories generated
by GCSTrajOpt may still contain collisions ... beyond the scope of this work"), and the optimal trajectory hugs
region boundaries, where the colliding slivers are. This module makes what :func:`gcsbridge.api.plan` returns
verified either way (see ``docs/algorithms/repair.md``):

1. :func:`verify_trajectory` (defined in :mod:`gcsbridge.verification`, re-exported here) — dense check of the
   trajectory: ``checker.edges_free`` between consecutive points of
   :meth:`Trajectory.verification_samples <gcsbridge.gcs.trajectory.Trajectory.verification_samples>` at
   ``step = min(checker.resolution, 1/64)`` (endpoints included); colliding configurations, their times, the
   regions containing them and the colliding stretches.
2. :func:`cut_regions` — for each colliding configuration, cut every region that contains it with a separating
   hyperplane (the IRIS-ZO step: bisect from the region's MVE centre, or from the point the region must keep, to
   the collision boundary; plane tangent to the MVE there), greedily nearest-first as in IRIS-ZO's inner loop.
   The start, the goals and the region's seed are never cut off.
3. :func:`repair_trajectory` — verify, then rounds of cut (:func:`_cut_stage`: cut, incremental graph update)
   -> re-bridge when start and goal disconnect (:func:`_rebridge_stage`; the inflator gets the collisions found so
   far as ``avoid_points``, see :class:`AvoidingInflator`) -> re-solve GCS (:func:`_resolve_stage`) -> re-verify,
   within :class:`RepairOptions`' budget (rounds and seconds), then the fallback (:func:`_fallback_stage`);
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
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _repr
from ._timing import StageClock
from ._validation import check_instance, check_options_fields
from .bridging import GcsBridgingOptions, gcs_bridging
from .collision.base import CollisionChecker, require_edges_free
from .errors import EmptySetError, InvalidInputError, SolverError, UnboundedSetError
from .gcs import solve_gcs_trajopt
from .gcs.trajectory import Trajectory
from .graph import RegionGraph
from .iris.base import RegionInflator, as_inflation_result
from .iris.zo import bisect_toward_center
from .rrt import RRTConnectOptions, rrt_connect
from .sets import HPolyhedron
from .typing import as_config, as_rng
from .verification import DEFAULT_MAX_STEP, TrajectoryVerification, verification_step, verify_trajectory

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


def _bisect(origin: np.ndarray, target: np.ndarray, checker: CollisionChecker, steps: int) -> np.ndarray:
    """In-collision point within ``||target - origin|| / 2^steps`` of the collision boundary on the segment
    ``origin (free) -> target (in collision)``."""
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
    checker: CollisionChecker,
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

    def __init__(self, inflator: RegionInflator, avoid_points, checker: CollisionChecker) -> None:
        self.inflator = inflator
        self.avoid_points = np.atleast_2d(np.asarray(avoid_points, dtype=float))
        self.checker = checker
        self.name = getattr(inflator, "name", "")
        self.passes_avoid_points = _accepts(inflator.inflate, "avoid_points")

    def inflate(self, seed, domain: HPolyhedron, *, rng=None, containment_points=None):
        kw: dict[str, Any] = {"rng": rng}
        if containment_points is not None:
            kw["containment_points"] = containment_points
        if self.passes_avoid_points and len(self.avoid_points):
            kw["avoid_points"] = self.avoid_points
        res = as_inflation_result(self.inflator.inflate(seed, domain, **kw), seed, self.name)
        inside = np.atleast_1d(res.region.contains(self.avoid_points)) if len(self.avoid_points) else np.zeros(0, bool)
        if not np.any(inside):
            return res
        graph = RegionGraph([res.region], [res.seed])
        keep = [np.asarray(seed, float)] + ([] if containment_points is None else
                                            list(np.atleast_2d(np.asarray(containment_points, float))))
        cut_regions(graph, self.avoid_points[inside], self.checker, keep_points=keep)
        return dataclasses.replace(res, region=graph.region(graph.ids()[0]))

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
    checker: CollisionChecker,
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
        the leg is connected again (False, default), leaving those collisions to the fallback. Re-bridging costs
        a GCS-Bridging run per round, undoing a few graph updates (``docs/algorithms/repair.md`` has measured
        times).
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
        check_options_fields(self, max_rounds=dict(kind=int, min_val=0),
                             max_seconds=dict(min_val=0.0, finite=False),
                             step=dict(min_val=0.0, include_min=False, optional=True),
                             bisection_steps=dict(kind=int, min_val=0),
                             margin=dict(min_val=0.0))
        for name in ("fallback", "rebridge"):
            check_instance(getattr(self, name), f"RepairOptions.{name}", bool)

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
    def success(self) -> bool:
        """The returned trajectory is verified (every status but ``FAILED``)."""
        return self.status is not RepairStatus.FAILED

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success` (goes away in gcsbridge 0.3)."""
        warnings.warn("RepairResult.ok is deprecated, use .success (the name every result uses; .ok goes away in "
                      "gcsbridge 0.3)", DeprecationWarning, stacklevel=2)
        return self.success

    @property
    def num_rounds(self) -> int:
        return len(self.rounds)

    def __repr__(self) -> str:
        return (f"RepairResult(status={self.status.name}, rounds={len(self.rounds)}, planes={len(self.planes)}, "
                f"patches={len(self.patches)}, bridging={len(self.bridging)}, verified={bool(self.verification.success)}, "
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


def _disconnected_legs(graph: Any, points: Sequence[np.ndarray]) -> list[int]:
    """Indices ``k`` of the legs ``points[k] -> points[k + 1]`` whose ends are in no common component."""
    out = []
    for k, (a, b) in enumerate(zip(points[:-1], points[1:])):
        comps_a = {graph.component_of(i) for i in graph.regions_containing(a)}
        if not any(graph.component_of(j) in comps_a for j in graph.regions_containing(b)):
            out.append(k)
    return out


def _undo_disconnecting_cuts(graph: Any, planes: list[CutPlane], snapshot: Mapping[int, tuple], points) -> tuple:
    """Restore cut regions (the most recently cut first) until every leg of ``points`` is connected again.

    Returns the planes that stay and the number of regions restored. ``graph`` is modified in place (a copy).
    """
    by_new: dict[int, int] = {}
    for p in planes:
        by_new[p.new_region_id] = p.region_id
    undone: set[int] = set()
    for new_id in sorted(by_new, reverse=True):
        if not _disconnected_legs(graph, points):
            break
        old_R, seed = snapshot[by_new[new_id]]
        graph.remove_regions([new_id])
        graph.add_regions([old_R], [seed])
        undone.add(new_id)
    return [p for p in planes if p.new_region_id not in undone], len(undone)


def _waypoint_times(trajopt: Any) -> list[float]:
    legs = getattr(trajopt, "legs", ()) or ()
    if len(legs) < 2:
        return []
    return list(np.cumsum([leg.trajectory.duration for leg in legs])[:-1])


@dataclasses.dataclass
class _RepairRun:
    """The inputs of one :func:`repair_trajectory` call and what its stages have found so far (bookkeeping)."""

    graph: Any  # the copy being repaired (replaced by re-bridging)
    checker: CollisionChecker
    points: list[np.ndarray]  # q_s, then the goals
    options: RepairOptions
    step: float
    deadline: float
    inflator: RegionInflator | None
    strategy: str
    bridging_options: Any
    executor: Any
    trajopt_options: Any
    solver: str
    solver_options: Mapping[str, Any] | None
    trajectory: Any = None  # the current trajectory, its check and the GCS solve that produced it
    verification: Any = None
    trajopt: Any = None
    best: tuple = ()  # (trajectory, verification, trajopt) with the fewest colliding edges
    rounds: list[RepairRound] = dataclasses.field(default_factory=list)
    planes: list[CutPlane] = dataclasses.field(default_factory=list)
    bridging: list[Any] = dataclasses.field(default_factory=list)
    avoid: list[np.ndarray] = dataclasses.field(default_factory=list)
    ellipsoids: dict = dataclasses.field(default_factory=dict)

    def regions(self) -> list[HPolyhedron]:
        return [self.graph.region(i) for i in self.graph.ids()]

    def verify(self, trajectory: Any, *, with_regions: bool = True) -> TrajectoryVerification:
        return verify_trajectory(trajectory, self.checker, step=self.step,
                                 regions=self.regions() if with_regions else None)


def _repair_inputs(graph, checker, start, goals, options, trajopt_options, velocity_limits):
    """Check the inputs of :func:`repair_trajectory`: ``(graph copy, points, options, step, velocity_limits)``."""
    require_edges_free(checker, "repair_trajectory")
    options = RepairOptions() if options is None else check_instance(options, "repair_trajectory: options",
                                                                     RepairOptions)
    graph = graph.copy() if isinstance(graph, RegionGraph) else RegionGraph(list(graph))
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
    return graph, points, options, step, velocity_limits


def _cut_stage(run: _RepairRun, k: int) -> tuple[list[CutPlane], list[np.ndarray], int]:
    """Stage "cut" of round ``k``: :func:`cut_regions` at the colliding configurations (start, goals, seeds kept).

    Without re-bridging, cuts that disconnect a leg are undone (:func:`_undo_disconnecting_cuts`). Returns the
    kept planes, the configurations no plane separated, and the number of regions restored.
    """
    snapshot = {i: (run.graph.region(i), run.graph.seed(i)) for i in run.graph.ids()}
    new_planes, uncut = cut_regions(run.graph, run.verification.colliding_points, run.checker,
                                    keep_points=run.points, bisection_steps=run.options.bisection_steps,
                                    margin=run.options.margin, round_index=k, ellipsoids=run.ellipsoids,
                                    solver=run.solver, solver_options=run.solver_options)
    run.avoid += list(run.verification.colliding_points)
    n_undone = 0
    will_rebridge = run.options.rebridge and run.inflator is not None
    if new_planes and _disconnected_legs(run.graph, run.points) and not will_rebridge:
        new_planes, n_undone = _undo_disconnecting_cuts(run.graph, new_planes, snapshot, run.points)
    run.planes += new_planes
    return new_planes, uncut, n_undone


def _rebridge_stage(run: _RepairRun, rng: np.random.Generator) -> tuple[bool, str]:
    """Stage "re-bridge": GCS-Bridging on each leg whose ends the cuts disconnected.

    The inflator is wrapped in :class:`AvoidingInflator` (every collision found so far), bridging's ``max_time``
    is capped by the rounds' deadline. Returns ``(rebridged, why it failed or "")``.
    """
    broken = _disconnected_legs(run.graph, run.points)
    if not broken:
        return False, ""
    if not run.options.rebridge or run.inflator is None:
        return False, "the cuts disconnected start and goal and re-bridging is off (or no inflator)"
    opts = run.bridging_options if run.bridging_options is not None else \
        GcsBridgingOptions(stop_when_start_goal_connected=True)
    left = max(run.deadline - time.perf_counter(), 1e-3)
    opts = dataclasses.replace(opts, max_time=min(opts.max_time or math.inf, left))
    avoiding = AvoidingInflator(run.inflator, np.array(run.avoid), run.checker)
    for leg, gb in zip(broken, rng.spawn(len(broken))):
        a, b = run.points[leg], run.points[leg + 1]
        if not _disconnected_legs(run.graph, [a, b]):
            continue
        res = gcs_bridging(run.graph, run.checker, avoiding, strategy=run.strategy, options=opts,
                           executor=run.executor, rng=gb, start=a, goal=b)
        run.bridging.append(res)
        run.graph = res.graph
        if not res.success:
            return True, f"re-bridging leg {leg} failed ({res.status.value})"
    return True, ""


def _resolve_stage(run: _RepairRun, rng: np.random.Generator):
    """Stage "re-solve": :func:`~gcsbridge.gcs.solve_gcs_trajopt` through the cut (and re-bridged) map."""
    ids = run.graph.ids()
    index = {i: n for n, i in enumerate(ids)}
    edges = [(index[i], index[j]) for i, j in run.graph.edges()]
    q_s, goal_list = run.points[0], run.points[1:]
    kw: dict[str, Any] = {"goals": goal_list} if len(goal_list) > 1 else {}
    return solve_gcs_trajopt(run.regions(), q_s, None if len(goal_list) > 1 else goal_list[0],
                             options=run.trajopt_options, edges=edges, solver=run.solver,
                             solver_options=run.solver_options, rng=rng, **kw)


def _repair_round(run: _RepairRun, k: int, rng: np.random.Generator) -> str:
    """Round ``k``: cut -> (re-bridge) -> re-solve -> re-verify. Returns why the rounds must stop, or ``""``."""
    t_round = time.perf_counter()
    n_before = run.verification.num_colliding

    def record(n_planes, n_uncut, rebridged, trajopt_status, n_after, n_undone):
        run.rounds.append(RepairRound(k, n_before, n_planes, n_uncut, rebridged, trajopt_status, n_after,
                                      time.perf_counter() - t_round, n_undone))

    new_planes, uncut, n_undone = _cut_stage(run, k)
    g_bridge, g_gcs = rng.spawn(2)
    if not new_planes:
        record(0, len(uncut), False, "not_run", n_before, n_undone)
        return (f"round {k}: no cut kept ({len(uncut)} colliding configurations lie in no region or cannot be "
                f"separated from the start, goals or seeds; {n_undone} cut regions undone because they "
                "disconnected start and goal)")
    rebridged, failed = _rebridge_stage(run, g_bridge)
    if failed:
        record(len(new_planes), len(uncut), rebridged, "not_run", n_before, n_undone)
        return f"round {k}: {failed}"
    tr = _resolve_stage(run, g_gcs)
    if tr.trajectory is None:
        record(len(new_planes), len(uncut), rebridged, tr.status.value, n_before, n_undone)
        return f"round {k}: GCS re-solve failed ({tr.status.value}: {tr.message})"
    run.trajectory, run.trajopt = tr.trajectory, tr
    run.verification = run.verify(tr.trajectory)  # re-verify
    if run.verification.colliding_edges.size <= run.best[1].colliding_edges.size:
        run.best = (run.trajectory, run.verification, tr)
    record(len(new_planes), len(uncut), rebridged, tr.status.value, run.verification.num_colliding, n_undone)
    return ""


def _fallback_stage(run: _RepairRun, velocity_limits, rng: np.random.Generator):
    """Stage "fallback": :func:`fallback_stretches` on the trajectory with the fewest colliding edges.

    Restriction resamples the kept parts, so the patched trajectory is verified again and what a finer look finds
    is patched too (at most 3 passes). Returns ``(trajectory, its verification, patches)``.
    """
    traj_b, ver_b, tr_b = run.best
    patched, patches = traj_b, []
    for attempt in range(3):
        patched, new = fallback_stretches(patched, ver_b, run.checker, velocity_limits=velocity_limits,
                                          waypoint_times=_waypoint_times(tr_b) if attempt == 0 else (),
                                          rrt_options=run.options.rrt_options, rng=rng.spawn(1)[0])
        patches += new
        if any(p.path is None for p in new):
            break
        ver_b = run.verify(patched, with_regions=False)
        if ver_b.success:
            break
    return patched, ver_b, patches


def repair_trajectory(
    graph: Any,
    checker: CollisionChecker,
    trajectory: Any,
    *,
    start,
    goals: Sequence[Any],
    inflator: RegionInflator | None = None,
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
    verification: TrajectoryVerification | None = None,
) -> RepairResult:
    """Automatic repair of a GCS trajectory (the step after GCSTrajOpt; see ``docs/algorithms/repair.md``).

    The stages, in order: **verify** (:func:`verify_trajectory`; skipped when ``verification`` is given) ->
    rounds, while the trajectory collides and the budget lasts, of **cut** (:func:`cut_regions` at the colliding
    configurations, start, goals and seeds kept; incremental overlap-graph update) -> **re-bridge** (GCS-Bridging
    on each leg whose ends disconnected, inflator wrapped in :class:`AvoidingInflator` with every collision found
    so far) -> **re-solve** (:func:`~gcsbridge.gcs.solve_gcs_trajopt`) -> **re-verify** -> then, if collisions
    remain, the **fallback** (:func:`fallback_stretches` on the trajectory with the fewest colliding edges).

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
    verification : TrajectoryVerification, optional
        The dense check of ``trajectory`` the caller already has (``GcsTrajoptResult.verification``, made with
        ``regions`` in the graph's id order). Used as the first check when its step is the repair's step;
        otherwise (or when omitted) the trajectory is verified here.

    Returns
    -------
    RepairResult

    Raises
    ------
    InvalidInputError
        A checker without ``edges_free``, bad options, a start or goal in collision.
    """
    clock = StageClock()
    t_begin = time.perf_counter()
    graph_copy, points, options, step, velocity_limits = _repair_inputs(graph, checker, start, goals, options,
                                                               trajopt_options, velocity_limits)
    g_rounds, g_fallback = as_rng(rng).spawn(2)
    run = _RepairRun(graph_copy, checker, points, options, step, t_begin + options.max_seconds, inflator, strategy,
                     bridging_options, executor, trajopt_options, solver, solver_options)

    def result(status, trajectory, ver, message, patches=(), seconds_rounds=0.0, seconds_fallback=0.0):
        return RepairResult(status, trajectory, ver, ver0, run.graph, run.trajopt, tuple(run.rounds),
                            tuple(run.planes), tuple(patches), tuple(run.bridging), message, clock.elapsed(),
                            seconds_rounds, seconds_fallback, initial_trajectory=trajectory0)

    trajectory0 = trajectory
    # 1. verify
    if verification is not None and verification.step == step:
        ver0 = verification
    else:
        ver0 = run.verify(trajectory)
    run.trajectory, run.verification, run.trajopt = trajectory, ver0, trajopt
    run.best = (trajectory, ver0, trajopt)
    if ver0.success:
        return result(RepairStatus.VERIFIED, trajectory, ver0, "")
    # 2.-5. rounds of cut -> re-bridge -> re-solve -> re-verify, within the budget
    message = "" if options.has_budget else \
        f"repair budget is zero (max_rounds={options.max_rounds}, max_seconds={options.max_seconds})"
    round_rngs = g_rounds.spawn(max(options.max_rounds, 1))
    k = 0
    while not run.verification.success and k < options.max_rounds and time.perf_counter() < run.deadline:
        stop = _repair_round(run, k, round_rngs[k])
        if stop:
            message = stop
            break
        k += 1
    t_rounds = clock.elapsed()
    if run.verification.success:
        return result(RepairStatus.REPAIRED, run.trajectory, run.verification, "", (), t_rounds)
    if not message:
        message = (f"budget exhausted after {len(run.rounds)} round(s) "
                   f"(max_rounds={options.max_rounds}, max_seconds={options.max_seconds:g})")
    if not options.fallback:
        return result(RepairStatus.FAILED, run.trajectory, run.verification, message + "; fallback off", (),
                      t_rounds)
    # 6. the guaranteed fallback
    with clock("fallback"):
        patched, ver_b, patches = _fallback_stage(run, velocity_limits, g_fallback)
    seconds_fb = clock.seconds("fallback")
    if ver_b.success:
        return result(RepairStatus.FALLBACK, patched, ver_b, message + f"; {len(patches)} stretch(es) replaced "
                      "by RRT-Connect paths", patches, t_rounds, seconds_fb)
    bad = [p for p in patches if p.path is None]
    why = f"RRT-Connect failed on {len(bad)} stretch(es) ({', '.join(sorted({p.status for p in bad}))})" if bad \
        else "the patched trajectory still collides"
    traj_b = run.best[0]
    return result(RepairStatus.FAILED, traj_b, run.verify(traj_b, with_regions=False),
                  f"{message}; fallback: {why}", patches, t_rounds, seconds_fb)
