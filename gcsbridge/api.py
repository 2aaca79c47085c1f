"""``plan(...)``: the whole pipeline in one call — regions (or seeds) -> GCS-Bridging if needed -> GCS trajectory.

The explicit pipeline it wraps (see ``docs/tutorial.md``)::

    checker -> inflate seeds (RegionInflator) -> RegionGraph -> gcs_bridging (Algorithm 1), only when start and
    goal lie in different components -> solve_gcs_trajopt (Eq. 5, cost Eq. 11) -> Trajectory
    -> verify_trajectory (dense edges_free check) -> repair_trajectory (cut, re-bridge, re-solve; RRT-Connect
    fallback) when it collides (:mod:`gcsbridge.repair`, ``docs/algorithms/repair.md``)

Every part can be swapped by passing an object (or a registry name): the checker, the inflator, the bridging
strategy and its options, the trajectory options, the convex solver and the inflation executor.
"""

from __future__ import annotations

import dataclasses
import enum
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from .errors import InvalidInputError
from .sets import HPolyhedron
from .typing import RngLike, as_config, as_rng

__all__ = ["PlanStatus", "PlanResult", "VERIFIED_STATUSES", "plan", "inflate_seeds"]


class PlanStatus(enum.Enum):
    """Outcome of :func:`plan`. Only the three ``SUCCESS``-like statuses carry a verified trajectory."""

    SUCCESS = "success"
    """The GCS trajectory from start through every goal passed the dense collision check as solved."""
    REPAIRED = "repaired"
    """The first GCS trajectory collided; after cutting the regions at the collisions (and re-bridging), a re-solved
    GCS trajectory passed the dense check (see ``repair``)."""
    SUCCESS_WITH_FALLBACK = "success_with_fallback"
    """The GCS trajectory collided and repair rounds did not clear it; its colliding stretches were replaced by
    RRT-Connect paths, and the result passed the dense check (see ``repair.patches``)."""
    IN_COLLISION = "in_collision"
    """A trajectory was found but it collides (repair off, out of budget or failed; ``message`` says why). The
    trajectory is returned for inspection, not for execution."""
    BRIDGING_FAILED = "bridging_failed"
    """GCS-Bridging could not connect start and goal within its budget (no trajectory was attempted)."""
    TRAJOPT_FAILED = "trajopt_failed"
    """The map was connected but GCS trajectory optimization failed (see ``trajopt.status``)."""


VERIFIED_STATUSES = frozenset({PlanStatus.SUCCESS, PlanStatus.REPAIRED, PlanStatus.SUCCESS_WITH_FALLBACK})
"""Statuses whose trajectory passed :func:`gcsbridge.repair.verify_trajectory`."""


@dataclasses.dataclass(frozen=True)
class PlanResult:
    """Result of :func:`plan`.

    Attributes
    ----------
    status : PlanStatus
    trajectory : gcsbridge.gcs.Trajectory or None
    cost : float
        ``a L + b T`` (Eq. 11) of the trajectory; ``nan`` without one.
    regions : tuple of HPolyhedron
        The final map (initial regions, then the ones bridging added).
    graph : gcsbridge.graph.RegionGraph
        Overlap graph of ``regions``.
    bridging : tuple of GcsBridgingResult
        One per leg that needed bridging (empty when the initial map already connected everything).
    trajopt : GcsTrajoptResult or None
    num_regions_initial : int
    num_components_initial : int
    seconds : dict
        ``{"inflate", "bridge", "trajopt", "verify", "repair", "total"}`` (s).
    verification : gcsbridge.repair.TrajectoryVerification or None
        Dense check of the returned trajectory (step, method, colliding configurations / times / regions).
    initial_verification : gcsbridge.repair.TrajectoryVerification or None
        Dense check of the first GCS trajectory, before any repair.
    repair : gcsbridge.repair.RepairResult or None
        Rounds, cut planes, fallback patches and time of the repair (None when none was needed or it was off).
    message : str
        Why the status is not a success, when it is not.
    """

    status: PlanStatus
    trajectory: Any
    cost: float
    regions: tuple[HPolyhedron, ...]
    graph: Any
    bridging: tuple[Any, ...]
    trajopt: Any
    num_regions_initial: int
    num_components_initial: int
    seconds: dict
    verification: Any = None
    initial_verification: Any = None
    repair: Any = None
    message: str = ""

    @property
    def success(self) -> bool:
        """A verified trajectory was found (``SUCCESS``, ``REPAIRED`` or ``SUCCESS_WITH_FALLBACK``)."""
        return self.status in VERIFIED_STATUSES

    @property
    def collided_before_repair(self) -> bool:
        """The first GCS trajectory failed the dense check."""
        return self.initial_verification is not None and not self.initial_verification.ok

    @property
    def num_added(self) -> int:
        """Regions added by bridging (``ΔN_R``)."""
        return len(self.regions) - self.num_regions_initial


def inflate_seeds(seeds, checker, inflator, *, domain: HPolyhedron | None = None, rng: RngLike = None,
                  skip_covered: bool = True) -> tuple[list[HPolyhedron], list[np.ndarray]]:
    """Inflate a region at each seed, in order (one spawned stream per seed).

    ``skip_covered``: a seed already inside an earlier region of this call is skipped. Returns ``(regions,
    seeds_used)``.
    """
    from .iris.base import as_inflation_result

    S = np.atleast_2d(np.asarray(seeds, dtype=float))
    if S.ndim != 2 or S.shape[1] != int(checker.dim):
        raise InvalidInputError(f"seeds must have shape (k, {checker.dim}), got {S.shape}")
    domain = domain if domain is not None else HPolyhedron.from_box(checker.lower, checker.upper)
    streams = as_rng(rng).spawn(len(S))
    regions: list[HPolyhedron] = []
    used: list[np.ndarray] = []
    for s, g in zip(S, streams):
        if skip_covered and any(R.contains(s) for R in regions):
            continue
        res = as_inflation_result(inflator.inflate(s, domain, rng=g), s, getattr(inflator, "name", ""))
        regions.append(res.region)
        used.append(s)
    return regions, used


def _resolve_inflator(inflator: Any, checker: Any, inflator_options: Mapping[str, Any] | None):
    if isinstance(inflator, str):
        from .iris.registry import make_inflator

        return make_inflator(inflator, checker, **dict(inflator_options or {}))
    if inflator_options:
        raise InvalidInputError("inflator_options are only for an inflator given by name")
    if not hasattr(inflator, "inflate"):
        raise InvalidInputError(f"inflator must be a registry name or a RegionInflator, got {type(inflator)!r}")
    return inflator


def _endpoints_connected(graph: Any, a, b) -> bool:
    """Whether some region containing ``a`` and some region containing ``b`` lie in one component."""
    comps_a = {graph.component_of(i) for i in graph.regions_containing(a)}
    return any(graph.component_of(j) in comps_a for j in graph.regions_containing(b))


def default_trajopt_options(checker: Any = None):
    """``GcsTrajoptOptions`` used by :func:`plan`: cost ``L + T`` with velocity bounds.

    The bounds are ``checker.robot.velocity_limits`` when the checker carries a robot model with finite positive
    limits, else 1 per axis.
    """
    from .gcs import GcsTrajoptOptions

    vel = getattr(getattr(checker, "robot", None), "velocity_limits", None)
    dim = int(getattr(checker, "dim", 0) or 0)
    if vel is not None:
        vel = np.asarray(vel, dtype=float)
        if not (vel.ndim == 1 and (dim == 0 or vel.shape[0] == dim) and np.all(np.isfinite(vel)) and np.all(vel > 0)):
            vel = None
    if vel is None:
        return GcsTrajoptOptions(velocity_lower=-1.0, velocity_upper=1.0)
    return GcsTrajoptOptions(velocity_lower=tuple(-vel), velocity_upper=tuple(vel))


def _initial_map(checker, q_s, G, regions, seeds, inflator, rng):
    """Stage 1: the initial map — the given regions (a RegionGraph is copied), or regions inflated at start,
    goals and ``seeds``."""
    from .graph import RegionGraph

    if regions is None:
        S = [q_s, *G] + ([] if seeds is None else list(np.atleast_2d(np.asarray(seeds, float))))
        regs, used = inflate_seeds(np.vstack(S), checker, inflator, rng=rng)
        return RegionGraph(regs, used)
    if isinstance(regions, RegionGraph):
        return regions.copy()
    return RegionGraph(list(regions), None if seeds is None else list(np.asarray(seeds, float)))


def _bridge_legs(graph, points, checker, inflator, strategy, bridging_options, executor, rng):
    """Stage 2: GCS-Bridging leg by leg (q_s -> g_1 -> g_2 ...), only where a leg's end points are disconnected.

    Returns ``(graph, results, ok)``.
    """
    from .bridging import GcsBridgingOptions, gcs_bridging

    for k, q in enumerate(points):
        if graph.region_containing(q) is None:
            raise InvalidInputError(f"plan: {'start' if k == 0 else f'goal {k - 1}'} {q.tolist()} lies in no region")
    if bridging_options is None:
        bridging_options = GcsBridgingOptions(stop_when_start_goal_connected=True)
    results = []
    for a, b, g in zip(points[:-1], points[1:], rng.spawn(len(points) - 1)):
        if _endpoints_connected(graph, a, b):
            continue
        res = gcs_bridging(graph, checker, inflator, strategy=strategy, options=bridging_options,
                           executor=executor, rng=g, start=a, goal=b)
        results.append(res)
        graph = res.graph
        if not res.success:
            return graph, results, False
    return graph, results, True


def _solve_trajopt(graph, q_s, G, checker, trajopt_options, solver, solver_options, rng):
    """Stage 3: GCS trajectory optimization (Eq. 5) through the connected map, verified densely with ``checker``
    (status ``IN_COLLISION`` when the check finds collisions)."""
    from .gcs import solve_gcs_trajopt

    ids = graph.ids()
    index = {i: k for k, i in enumerate(ids)}
    edges = [(index[i], index[j]) for i, j in graph.edges()]
    kw: dict[str, Any] = {"goals": G} if len(G) > 1 else {}
    return solve_gcs_trajopt([graph.region(i) for i in ids], q_s, None if len(G) > 1 else G[0],
                             options=trajopt_options, edges=edges, solver=solver, solver_options=solver_options,
                             rng=rng, checker=checker, **kw)


def _resolve_repair(repair: Any):
    from .repair import RepairOptions

    if repair is True:
        return RepairOptions()
    if repair is False or repair is None:
        return None
    if isinstance(repair, RepairOptions):
        return repair
    raise InvalidInputError(f"plan: repair must be True, False or a RepairOptions, got {repair!r}")


def plan(
    scene: Any = None,
    *,
    checker: Any = None,
    start=None,
    goal=None,
    goals: Sequence[Any] | None = None,
    regions: Any = None,
    seeds=None,
    inflator: Any = "iris_zo",
    inflator_options: Mapping[str, Any] | None = None,
    strategy: str = "hybrid",
    bridging_options: Any = None,
    trajopt_options: Any = None,
    solver: str = "CLARABEL",
    solver_options: Mapping[str, Any] | None = None,
    executor: Any = "serial",
    rng: RngLike = None,
    repair: Any = True,
) -> PlanResult:
    """Plan a verified trajectory from ``start`` through ``goal`` (or ``goals``), repairing the map when it is
    disconnected and the trajectory when it collides.

    Stages: :func:`_initial_map` -> :func:`_bridge_legs` (GCS-Bridging, Algorithm 1) -> :func:`_solve_trajopt`
    (GCSTrajOpt, Eq. 5, checked densely by :func:`gcsbridge.repair.verify_trajectory`) -> when it collides,
    :func:`gcsbridge.repair.repair_trajectory` (cut the regions at the collisions, re-bridge, re-solve, re-verify;
    then RRT-Connect over what still collides). What a success returns has passed the dense check either way; the
    status says which way.

    Parameters
    ----------
    scene : optional
        Anything with ``checker``, ``start``, ``goal`` (or ``goals``) and ``seeds`` attributes (a
        :class:`~gcsbridge.scenes.toys.ToyScene`); explicit keywords override its fields.
    checker : CollisionChecker
        Needed for bridging, inflation and verification (it must have ``edges_free``).
    start, goal, goals
        ``q_s`` and ``q_g`` (or a sequence of goals visited in order, as in the paper's Table I).
    regions : sequence of HPolyhedron or RegionGraph, optional
        The initial map (never modified: a RegionGraph is copied). If omitted it is built by inflating ``seeds``
        (start and goal first).
    seeds : (k, dim) array, optional
        Seeds to inflate when ``regions`` is omitted, and the seeds ``s_i`` of Eq. (6) when regions are given.
    inflator : str or RegionInflator
        Region generator for the initial map and for bridging ("iris_zo", "convex", ...).
    strategy : {"rrtc", "direct_line", "hybrid"}
        Reconnection strategy of Algorithm 1, line 10.
    bridging_options : GcsBridgingOptions, optional
        Default: stop as soon as the current start and goal connect.
    trajopt_options : GcsTrajoptOptions, optional
        Default: cost ``L + T`` (Eq. 5 with a = b = 1) under velocity bounds, so that the time term is meaningful:
        the robot's joint velocity limits when the checker has a robot model (``checker.robot.velocity_limits``),
        else ``|v_l| <= 1`` per axis (configuration units per second). Without velocity bounds the minimum time
        collapses to ``h_min``.
    solver, solver_options
        The convex solver of the trajectory optimization (CVXPY name).
    executor
        How bridging's inflation batches run ("serial", "process", an Executor...).
    rng
        One seed for everything; split into independent streams for inflation, bridging, rounding and repair.
    repair : bool or RepairOptions
        ``True`` (default): repair a colliding trajectory with :class:`~gcsbridge.repair.RepairOptions` defaults;
        a ``RepairOptions`` sets the budget; ``False`` turns repair off (ablations): a colliding trajectory then
        gets ``PlanStatus.IN_COLLISION``. Verification runs either way.

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> from gcsbridge.api import plan
    >>> from gcsbridge.scenes.toys import narrow_passage_2d
    >>> scene = narrow_passage_2d()
    >>> res = plan(scene, seeds=scene.seeds[:6], inflator="convex", rng=0)  # a map that needs bridging
    >>> res.success, res.num_added > 0, res.trajectory.duration > 0.1, res.verification.ok
    (True, True, True, True)
    """
    from .repair import _require_edges_free, repair_trajectory

    t_begin = time.perf_counter()
    if scene is not None:
        checker = checker if checker is not None else getattr(scene, "checker", None)
        start = start if start is not None else getattr(scene, "start", None)
        if goal is None and goals is None:
            if getattr(scene, "goal", None) is not None:
                goal = scene.goal
            elif getattr(scene, "goals", None) is not None:
                goals = list(scene.goals)
        if seeds is None and regions is None:
            seeds = getattr(scene, "seeds", None)
    if checker is None:
        raise InvalidInputError("plan: a collision checker is needed (checker= or a scene)")
    _require_edges_free(checker, "plan")
    dim = int(checker.dim)
    if start is None:
        raise InvalidInputError("plan: start is required")
    q_s = as_config(start, dim, "start")
    if goals is not None and goal is not None:
        raise InvalidInputError("plan: give goal or goals, not both")
    if goals is None:
        if goal is None:
            raise InvalidInputError("plan: goal (or goals) is required")
        goals = [goal]
    G = [as_config(g, dim, f"goals[{k}]") for k, g in enumerate(goals)]
    if not G:
        raise InvalidInputError("plan: goals is empty")
    repair_options = _resolve_repair(repair)
    rng_inflate, rng_bridge, rng_gcs, rng_repair = as_rng(rng).spawn(4)
    inflator = _resolve_inflator(inflator, checker, inflator_options)
    if trajopt_options is None:
        trajopt_options = default_trajopt_options(checker)
    seconds = {"inflate": 0.0, "bridge": 0.0, "trajopt": 0.0, "verify": 0.0, "repair": 0.0}

    # ---- stage 1: initial map
    t0 = time.perf_counter()
    graph = _initial_map(checker, q_s, G, regions, seeds, inflator, rng_inflate)
    seconds["inflate"] = time.perf_counter() - t0
    n_init, v_init = len(graph), graph.num_components

    # ---- stage 2: GCS-Bridging where a leg is disconnected
    t0 = time.perf_counter()
    graph, bridging, ok = _bridge_legs(graph, [q_s, *G], checker, inflator, strategy, bridging_options, executor,
                                       rng_bridge)
    seconds["bridge"] = time.perf_counter() - t0

    def done(status, graph, traj=None, cost=float("nan"), trajopt=None, verification=None, initial=None,
             rep=None, message="") -> PlanResult:
        seconds["total"] = time.perf_counter() - t_begin
        return PlanResult(status, traj, cost, tuple(graph.region(i) for i in graph.ids()), graph, tuple(bridging),
                          trajopt, n_init, v_init, dict(seconds), verification, initial, rep, message)

    if not ok:
        return done(PlanStatus.BRIDGING_FAILED, graph, message=f"GCS-Bridging: {bridging[-1].status.value}")

    # ---- stage 3: GCS trajectory optimization, verified densely
    t0 = time.perf_counter()
    tr = _solve_trajopt(graph, q_s, G, checker, trajopt_options, solver, solver_options, rng_gcs)
    seconds["trajopt"] = time.perf_counter() - t0
    if tr.trajectory is None:
        return done(PlanStatus.TRAJOPT_FAILED, graph, trajopt=tr, message=f"GCS: {tr.status.value} {tr.message}")
    ver = tr.verification
    seconds["verify"] = ver.seconds
    seconds["trajopt"] -= ver.seconds
    if ver.ok:
        return done(PlanStatus.SUCCESS, graph, tr.trajectory, float(tr.cost), tr, ver, ver)
    if repair_options is None:
        return done(PlanStatus.IN_COLLISION, graph, tr.trajectory, float(tr.cost), tr, ver, ver,
                    message=f"repair off; {ver.summary()}")

    # ---- stage 4: repair (cut, re-bridge, re-solve, re-verify; RRT-Connect fallback)
    t0 = time.perf_counter()
    rep = repair_trajectory(graph, checker, tr.trajectory, start=q_s, goals=G, inflator=inflator, strategy=strategy,
                            bridging_options=bridging_options, trajopt_options=trajopt_options, solver=solver,
                            solver_options=solver_options, executor=executor, rng=rng_repair,
                            options=repair_options, trajopt=tr)
    seconds["repair"] = time.perf_counter() - t0
    from .repair import RepairStatus

    status = {RepairStatus.VERIFIED: PlanStatus.SUCCESS, RepairStatus.REPAIRED: PlanStatus.REPAIRED,
              RepairStatus.FALLBACK: PlanStatus.SUCCESS_WITH_FALLBACK,
              RepairStatus.FAILED: PlanStatus.IN_COLLISION}[rep.status]
    final_tr = rep.trajopt if rep.status is RepairStatus.REPAIRED else tr
    cost = float(final_tr.cost) if rep.status is not RepairStatus.FALLBACK else _trajectory_cost(rep.trajectory,
                                                                                                 trajopt_options)
    return done(status, rep.graph, rep.trajectory, cost, final_tr, rep.verification, ver, rep, rep.message)


def _trajectory_cost(traj, options) -> float:
    """``a L + b T`` (Eq. 11 with the options' weights; ``L`` the control-polygon length, as GCS's cost)."""
    return float(options.path_length_weight * traj.control_polygon_length() + options.time_weight * traj.duration)
