"""``plan(...)``: the whole pipeline in one call — regions (or seeds) -> GCS-Bridging if needed -> GCS
trajectory.

The explicit pipeline it wraps (see ``docs/tutorial.md``)::

    checker -> inflate seeds (RegionInflator) -> RegionGraph -> gcs_bridging (Algorithm 1), only when start
    and goal lie in different components -> solve_gcs_trajopt (Eq. 5, cost Eq. 11) -> Trajectory
    -> verify_trajectory (dense edges_free check) -> repair_trajectory (cut, re-bridge, re-solve; RRT-Connect
    fallback) when it collides (:mod:`gcsbridge.repair`, ``docs/algorithms/repair.md``)

Every part can be swapped by passing an object (or a registry name): the checker, the inflator, the bridging
strategy and its options, the trajectory options, the convex solver and the inflation executor.

Budgets, presets and progress: every stage runs under a time budget (:class:`PlanBudget`, default
:data:`DEFAULT_BUDGET`: 600 s in total; inflate 300 s, bridge 300 s, trajopt 300 s, repair 120 s); when one
runs out, or on Ctrl-C, ``plan`` returns the best partial result (regions so far, bridging state) with status
``BUDGET_EXHAUSTED`` or ``INTERRUPTED`` and ``stopped_in`` naming the stage. ``preset="fast"`` / ``"paper"``
(:func:`plan_preset`) choose IRIS-ZO options, bridging budgets and time budgets for robot-scale problems.
``progress=True`` shows a live line on stderr; the stages log on ``gcsbridge.plan``, ``gcsbridge.inflate``,
``gcsbridge.bridge`` and ``gcsbridge.trajopt`` (:mod:`gcsbridge.progress`).
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from . import _repr
from ._validation import check_options_fields, check_scalar
from .collision.base import CollisionChecker, require_edges_free
from .errors import InCollisionError, InvalidInputError
from .bridging import GcsBridgingOptions, LocalRRTCOptions, gcs_bridging
from .bridging.initial_map import sample_free_seeds
from .gcs import GcsTrajoptOptions, solve_gcs_trajopt
from .graph import RegionGraph
from .iris.base import RegionInflator, as_inflation_result
from .iris.registry import make_inflator
from .progress import show_progress
from .repair import RepairOptions, RepairStatus, certify_by_patching, repair_trajectory, velocity_limits_of
from .rrt import RRTConnectOptions
from .sets import HPolyhedron
from .typing import RngLike, as_config, as_rng
from .verification import can_certify, certify_trajectory, verify_trajectory

__all__ = ["PlanStatus", "PlanResult", "PlanBudget", "PlanPreset", "DEFAULT_BUDGET", "PRESETS", "plan_preset",
           "VERIFIED_STATUSES", "plan", "inflate_seeds"]

plan_log = logging.getLogger("gcsbridge.plan")
inflate_log = logging.getLogger("gcsbridge.inflate")
trajopt_log = logging.getLogger("gcsbridge.trajopt")


class PlanStatus(enum.Enum):
    """Outcome of :func:`plan`. Only the three ``SUCCESS``-like statuses carry a verified trajectory."""

    SUCCESS = "success"
    """The GCS trajectory from start through every goal passed the dense collision check as solved."""
    REPAIRED = "repaired"
    """The first GCS trajectory collided; after cutting the regions at the collisions (and re-bridging), a
    re-solved GCS trajectory passed the dense check (see ``repair``)."""
    SUCCESS_WITH_FALLBACK = "success_with_fallback"
    """The GCS trajectory collided and repair rounds did not clear it; its colliding stretches were replaced
    by RRT-Connect paths, and the result passed the dense check (see ``repair.patches``)."""
    IN_COLLISION = "in_collision"
    """A trajectory was found but it collides (repair off, out of budget or failed; ``message`` says why). The
    trajectory is returned for inspection, not for execution."""
    BRIDGING_FAILED = "bridging_failed"
    """GCS-Bridging could not connect start and goal within its budget (no trajectory was attempted)."""
    TRAJOPT_FAILED = "trajopt_failed"
    """The map was connected but GCS trajectory optimization failed (see ``trajopt.status``)."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """A time budget (:class:`PlanBudget`) ran out; ``stopped_in`` names the stage and the result holds what
    was computed so far (regions, bridging results, a trajectory if one was found but not yet
    verified/repaired)."""
    INTERRUPTED = "interrupted"
    """Ctrl-C (KeyboardInterrupt) stopped the run; ``stopped_in`` names the stage; the partial result as for
    ``BUDGET_EXHAUSTED``."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlanBudget:
    """Wall-clock budgets (s) of :func:`plan`: in total and per stage (``None``: unlimited).

    A stage's budget is capped by what is left of ``total``. How each is enforced:

    ``inflate``
        checked before each seed of the initial map; seeds not reached are dropped (the run continues when the
        start and goal regions exist, else it stops with ``BUDGET_EXHAUSTED``).
    ``bridge``
        GCS-Bridging's ``max_time`` (checked before each candidate pair; a pair in progress is finished,
        itself bounded by the RRT-Connect and inflation options).
    ``trajopt``
        checked before the stage and passed to Clarabel as ``time_limit`` for each conic solve (other solvers:
        checked before the stage only).
    ``repair``
        ``RepairOptions.max_seconds`` of the repair stage.

    Attributes
    ----------
    total, inflate, bridge, trajopt, repair : float or None
        Defaults 600, 300, 300, 300 and 120 s (:data:`DEFAULT_BUDGET`).
    """

    total: float | None = 600.0
    inflate: float | None = 300.0
    bridge: float | None = 300.0
    trajopt: float | None = 300.0
    repair: float | None = 120.0

    def __post_init__(self) -> None:
        seconds = dict(min_val=0.0, include_min=False, optional=True, finite=False)  # > 0 s, inf or None
        check_options_fields(self, **{f.name: seconds for f in dataclasses.fields(self)})

    @classmethod
    def unlimited(cls) -> "PlanBudget":
        """No budget at all (every field ``None``)."""
        return cls(total=None, inflate=None, bridge=None, trajopt=None, repair=None)

    def __repr__(self) -> str:
        return "PlanBudget(" + ", ".join(
            f"{f.name}={'None' if getattr(self, f.name) is None else _repr.seconds(getattr(self, f.name))}"
            for f in dataclasses.fields(self)) + ")"


DEFAULT_BUDGET = PlanBudget()
"""The budget :func:`plan` uses without ``budget=`` or a preset: 600 s in total (inflate 300 s, bridge 300 s,
trajopt 300 s, repair 120 s)."""


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlanPreset:
    """A named set of :func:`plan` defaults for robot-scale problems (see :func:`plan_preset`).

    Attributes
    ----------
    name : str
    description : str
    iris_zo_options : mapping
        ``inflator_options`` used when the inflator is ``"iris_zo"`` (given by name) and none are passed.
    bridging_options : GcsBridgingOptions
        Used when ``bridging_options`` is not passed.
    budget : PlanBudget
        Used when ``budget`` is not passed.
    num_random_seeds : int
        Uniform collision-free seeds added to the initial map when ``regions`` is not given (the paper's
        protocol of Section IV: regions at start, goal and random seeds), unless ``num_random_seeds`` is
        passed.
    """

    name: str
    description: str
    iris_zo_options: Mapping[str, Any]
    bridging_options: Any
    budget: PlanBudget
    num_random_seeds: int = 10


PRESETS = ("fast", "paper")
"""Names accepted by :func:`plan_preset` and ``plan(preset=...)``."""


def plan_preset(name: str) -> PlanPreset:
    """The options of a named preset: ``"fast"`` or ``"paper"``.

    ``"fast"``
        IRIS-ZO with one outer iteration, 200 particles, ``epsilon = 0.05``, 8 separating-plane rounds and 20
        mixing steps (``relax_margin=True``): regions in seconds instead of minutes; bridging stops when start
        and goal connect, at most 20 pairs and 120 s, RRT-Connect calls of at most 1500 iterations / 4 s.
        Budget: 300 s in total (inflate 120, bridge 120, trajopt 120, repair 60). Smaller, less certain
        regions.
    ``"paper"``
        Drake's IRIS-ZO defaults (``IrisZoOptions()``: 3 outer iterations, 1000 particles, ``epsilon = 0.01``)
        and the paper's bridging defaults (batches of 8, no pair limit), stopping when start and goal connect.
        Budget: 3600 s in total (inflate 1800, bridge 1800, trajopt 600, repair 600).

    ``docs/tutorial.md`` ("Planning for a 7-DoF arm") lists measured times of both on a MotionBenchMaker
    problem.
    """
    if name == "fast":
        return PlanPreset(
            name="fast",
            description="small IRIS-ZO budgets and bridging budgets: seconds per region, minutes per problem",
            iris_zo_options={
                "max_iterations": 1,
                "num_particles": 200,
                "epsilon": 0.05,
                "max_iterations_separating_planes": 8,
                "mixing_steps": 20,
                "relax_margin": True,
            },
            bridging_options=GcsBridgingOptions(
                stop_when_start_goal_connected=True,
                max_iterations=20,
                max_time=120.0,
                local_rrtc=LocalRRTCOptions(n_maxiter=3, n_restart=2, witness_step=0.02,
                                            max_witness_repairs=50,
                                            rrt=RRTConnectOptions(max_iterations=1500, max_seconds=4.0)),
            ),
            budget=PlanBudget(total=300.0, inflate=120.0, bridge=120.0, trajopt=120.0, repair=60.0),
        )
    if name == "paper":
        return PlanPreset(
            name="paper",
            description="Drake's IRIS-ZO defaults and the paper's bridging defaults: minutes per region",
            iris_zo_options={},
            bridging_options=GcsBridgingOptions(stop_when_start_goal_connected=True),
            budget=PlanBudget(total=3600.0, inflate=1800.0, bridge=1800.0, trajopt=600.0, repair=600.0),
        )
    raise InvalidInputError(f"plan: preset must be one of {list(PRESETS)} or a PlanPreset, got {name!r}")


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
    stopped_in : str
        ``BUDGET_EXHAUSTED`` / ``INTERRUPTED``: the stage that was stopped (``"inflate"``, ``"bridge"``,
        ``"trajopt"``, ``"repair"``); empty otherwise.
    budget : PlanBudget or None
        The budget the run used.
    certification : gcsbridge.verification.TrajectoryVerification or None
        For a verified trajectory and a checker with a motion bound (sphere-model robots):
        :func:`gcsbridge.verification.certify_trajectory` of it, whether it is collision-free at every
        instant for the checker's model, not only at the checked configurations (``certified``). ``None``
        otherwise.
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
    stopped_in: str = ""
    budget: Any = None
    certification: Any = None

    @property
    def success(self) -> bool:
        """A verified trajectory was found (``SUCCESS``, ``REPAIRED`` or ``SUCCESS_WITH_FALLBACK``)."""
        return self.status in VERIFIED_STATUSES

    @property
    def certified(self) -> bool:
        """The returned trajectory is certified collision-free at every instant (see ``certification``)."""
        return self.certification is not None and bool(self.certification.success)

    @property
    def collided_before_repair(self) -> bool:
        """The first GCS trajectory failed the dense check."""
        return self.initial_verification is not None and not self.initial_verification.success

    @property
    def num_added(self) -> int:
        """Regions added by bridging (``ΔN_R``)."""
        return len(self.regions) - self.num_regions_initial

    # ------------------------------------------------------------------ display
    def __repr__(self) -> str:
        traj = _repr.trajectory(self.trajectory)
        comps = self.graph.num_components if self.graph is not None else "?"
        t = ", ".join(f"{k} {_repr.seconds(v)}" for k, v in self.seconds.items() if v or k == "total")
        stop = f", stopped_in={self.stopped_in!r}" if self.stopped_in else ""
        return (
            f"PlanResult(status={self.status.name}{stop}, cost={_repr.fmt(self.cost)}, trajectory={traj}, "
            f"regions={len(self.regions)} ({self.num_regions_initial} initial, +{self.num_added}), "
            f"components {self.num_components_initial} -> {comps}, bridging legs={len(self.bridging)}, "
            f"seconds: {t})"
        )

    def summary(self) -> str:
        """A few lines: status and message, the map before and after, bridging, the trajectory, stage
        times."""
        lines = [f"plan: {self.status.name}" + (f" (stopped in {self.stopped_in})" if self.stopped_in else "")
                 + (f": {self.message}" if self.message else "")]
        comps = self.graph.num_components if self.graph is not None else "?"
        lines.append(
            f"  map: {self.num_regions_initial} regions, {self.num_components_initial} components -> "
            f"{len(self.regions)} regions (+{self.num_added}), {comps} components"
        )
        for k, b in enumerate(self.bridging):
            lines.append(
                f"  bridging leg {k}: {b.status.name}, +{b.num_added} regions, {len(b.pair_log)} pairs, "
                f"[O, R, I]={b.iterations.as_list()}, {_repr.seconds(b.times.total)}"
            )
        if self.trajectory is not None:
            lines.append(f"  trajectory: cost {self.cost:.4g}, duration {self.trajectory.duration:.4g} s, "
                         f"{self.trajectory.num_segments} segments, dim {self.trajectory.dim}")
        if self.verification is not None:
            lines.append(f"  verification: {self.verification.summary()}")
        if self.certification is not None:
            c = self.certification
            lines.append(f"  certified at every instant: {'yes' if c.success else 'no'} ({c.method}, "
                         f"{c.num_points} samples" + ("" if c.success else
                                                      f", {c.colliding_edges.size} within the padding") + ")")
        if self.repair is not None and hasattr(self.repair, "summary"):
            lines.append("  repair: " + self.repair.summary().splitlines()[0])
        lines.append("  time: " + ", ".join(f"{k} {_repr.seconds(v)}" for k, v in self.seconds.items()))
        if self.budget is not None:
            lines.append(f"  budget: {self.budget!r}")
        return "\n".join(lines)

    def plot(self, ax=None, *, dims=(0, 1), checker=None):
        """Draw the result (matplotlib, imported lazily from :mod:`gcsbridge.viz`); returns the axes.

        2-D / 3-D: the regions coloured by component, the bridge paths, the trajectory (start and goal
        marked). Higher dimensions (arms): the joint values of the trajectory against time, with the joint
        limits of ``checker`` (``lower``/``upper``) if given; without a trajectory, the last bridging leg's
        pair log.
        """
        from .viz import plots

        dim = self.graph.dim if self.graph is not None and len(self.graph) else (
            self.trajectory.dim if self.trajectory is not None else 0)
        if dim and dim <= 3:
            ax = plots.plot_regions(self.graph, ax, dims=dims)
            for b in self.bridging:
                for p in b.pair_log:
                    if p.path is not None and p.outcome.value == "bridged":
                        plots.plot_bridge(ax, path=p.path, dims=dims)
            if self.trajectory is not None:
                plots.plot_trajectory(self.trajectory, ax, dims=dims)
            ax.set_title(
                f"plan: {self.status.name}, {len(self.regions)} regions, cost {_repr.fmt(self.cost)}"
            )
            return ax
        if self.trajectory is not None:
            lo = getattr(checker, "lower", None)
            hi = getattr(checker, "upper", None)
            ax = plots.plot_joint_trajectory(self.trajectory, ax, lower=lo, upper=hi)
            ax.set_title(f"plan: {self.status.name}, cost {_repr.fmt(self.cost)}, "
                         f"{self.trajectory.duration:.3g} s")
            return ax
        if self.bridging:
            return plots.plot_pair_log(self.bridging[-1], ax)
        raise ValueError(f"PlanResult.plot: nothing to draw for a {dim}-D result without a trajectory")


def inflate_seeds(seeds, checker: CollisionChecker, inflator: RegionInflator, *,
                  domain: HPolyhedron | None = None, rng: RngLike = None,
                  skip_covered: bool = True) -> tuple[list[HPolyhedron], list[np.ndarray]]:
    """Inflate a region at each seed, in order (one spawned stream per seed).

    ``skip_covered``: a seed already inside an earlier region of this call is skipped. Returns ``(regions,
    seeds_used)``.
    """
    regions, used, _ = _inflate_seeds(
        seeds, checker, inflator, domain=domain, rng=rng, skip_covered=skip_covered
    )
    return regions, used


def _inflate_seeds(seeds, checker, inflator, *, domain=None, rng: RngLike = None, skip_covered: bool = True,
                   deadline: float | None = None, catch_interrupt: bool = False,
                   budget_text: str = "no limit", optional_from: int | None = None):
    """:func:`inflate_seeds` with a deadline (``time.perf_counter()`` value, checked before each seed) and
    Ctrl-C handling; logs one INFO heartbeat per region on ``gcsbridge.inflate``. Seeds from index
    ``optional_from`` on (random seeds) are dropped with a warning when the inflator refuses them (in
    collision, within IRIS-ZO's margin). Returns ``(regions, seeds_used, stopped)`` with ``stopped`` ``""``,
    ``"budget"`` or ``"interrupt"``."""
    S = np.atleast_2d(np.asarray(seeds, dtype=float))
    if S.ndim != 2 or S.shape[1] != int(checker.dim):
        raise InvalidInputError(f"seeds must have shape (k, {checker.dim}), got {S.shape}")
    domain = domain if domain is not None else HPolyhedron.from_box(checker.lower, checker.upper)
    streams = as_rng(rng).spawn(len(S))
    regions: list[HPolyhedron] = []
    used: list[np.ndarray] = []
    t0 = time.perf_counter()
    for k, (s, g) in enumerate(zip(S, streams)):
        if skip_covered and any(R.contains(s) for R in regions):
            continue
        if deadline is not None and time.perf_counter() >= deadline:
            inflate_log.warning("inflate: budget reached after %d of %d seeds (%d regions, %.0f s)", k,
                                len(S), len(regions), time.perf_counter() - t0)
            return regions, used, "budget"
        try:
            res = as_inflation_result(inflator.inflate(s, domain, rng=g), s, getattr(inflator, "name", ""))
        except InvalidInputError as exc:
            if optional_from is None or k < optional_from:
                raise
            inflate_log.warning("inflate: random seed %d refused (%s); dropped", k + 1, exc)
            continue
        except KeyboardInterrupt:
            if not catch_interrupt:
                raise
            inflate_log.warning(
                "inflate: interrupted at seed %d of %d (%d regions)", k + 1, len(S), len(regions)
            )
            return regions, used, "interrupt"
        regions.append(res.region)
        used.append(s)
        inflate_log.info("region %d inflated (seed %d/%d), %.0f s (%s)", len(regions), k + 1, len(S),
                         time.perf_counter() - t0, budget_text)
    return regions, used, ""


def _resolve_inflator(
    inflator: str | RegionInflator, checker: CollisionChecker, inflator_options: Mapping[str, Any] | None
):
    if isinstance(inflator, str):
        return make_inflator(inflator, checker, **dict(inflator_options or {}))
    if inflator_options:
        raise InvalidInputError("inflator_options are only for an inflator given by name")
    if not hasattr(inflator, "inflate"):
        raise InvalidInputError(
            f"inflator must be a registry name or a RegionInflator, got {type(inflator)!r}"
        )
    return inflator


def _endpoints_connected(graph: Any, a, b) -> bool:
    """Whether some region containing ``a`` and some region containing ``b`` lie in one component."""
    comps_a = {graph.component_of(i) for i in graph.regions_containing(a)}
    return any(graph.component_of(j) in comps_a for j in graph.regions_containing(b))


def default_trajopt_options(checker: CollisionChecker | None = None):
    """``GcsTrajoptOptions`` used by :func:`plan`: cost ``L + T`` with velocity bounds.

    The bounds are ``checker.robot.velocity_limits`` when the checker carries a robot model with finite
    positive limits, else 1 per axis.
    """
    vel = getattr(getattr(checker, "robot", None), "velocity_limits", None)
    dim = int(getattr(checker, "dim", 0) or 0)
    if vel is not None:
        vel = np.asarray(vel, dtype=float)
        if not (
            vel.ndim == 1
            and (dim == 0 or vel.shape[0] == dim)
            and np.all(np.isfinite(vel))
            and np.all(vel > 0)
        ):
            vel = None
    if vel is None:
        return GcsTrajoptOptions(velocity_lower=-1.0, velocity_upper=1.0)
    return GcsTrajoptOptions(velocity_lower=tuple(-vel), velocity_upper=tuple(vel))


def _initial_map(checker, q_s, goals, regions, seeds, inflator, rng, *, deadline=None, catch_interrupt=False,
                 budget_text="no limit", num_random_seeds=0):
    """Stage 1: the initial map — the given regions (a RegionGraph is copied), or regions inflated at start,
    goals, ``seeds`` and ``num_random_seeds`` uniform collision-free samples (the paper's protocol,
    :func:`gcsbridge.bridging.initial_map.sample_free_seeds`), under ``deadline``. Returns
    ``(graph, stopped)`` (see :func:`_inflate_seeds`)."""
    if regions is None:
        rng_sample, rng_inflate = as_rng(rng).spawn(2)
        S = [q_s, *goals] + ([] if seeds is None else list(np.atleast_2d(np.asarray(seeds, float))))
        n_fixed = len(S)
        if num_random_seeds:
            extra = sample_free_seeds(checker, int(num_random_seeds), rng=rng_sample)[0]
            S += list(extra)
        regs, used, stopped = _inflate_seeds(np.vstack(S), checker, inflator, rng=rng_inflate,
                                             deadline=deadline, catch_interrupt=catch_interrupt,
                                             budget_text=budget_text, optional_from=n_fixed)
        return RegionGraph(regs, used), stopped
    if isinstance(regions, RegionGraph):
        return regions.copy(), ""
    return RegionGraph(list(regions), None if seeds is None else list(np.asarray(seeds, float))), ""


def _bridge_legs(graph, points, checker, inflator, strategy, bridging_options, executor, rng, *, names=None,
                 deadline=None, catch_interrupt=False):
    """Stage 2: GCS-Bridging leg by leg (q_s -> g_1 -> g_2 ...), only where a leg's end points are
    disconnected.

    Each leg's ``max_time`` is capped by what is left before ``deadline``. Returns ``(graph, results, ok)``; a
    leg stopped by the budget or by Ctrl-C ends the stage with ``ok = False`` (its status says which).
    """
    names = names or ["start"] + [f"goals[{k}]" for k in range(len(points) - 1)]
    for k, q in enumerate(points):
        if graph.region_containing(q) is None:
            raise InvalidInputError(f"plan: {names[k]} {np.round(q, 6).tolist()} lies in no region")
    if bridging_options is None:
        bridging_options = GcsBridgingOptions(stop_when_start_goal_connected=True)
    results = []
    for a, b, g in zip(points[:-1], points[1:], rng.spawn(len(points) - 1)):
        if _endpoints_connected(graph, a, b):
            continue
        opts = bridging_options
        if deadline is not None:
            left = max(deadline - time.perf_counter(), 1e-3)
            if opts.max_time is None or opts.max_time > left:
                opts = dataclasses.replace(opts, max_time=left)
        res = gcs_bridging(graph, checker, inflator, strategy=strategy, options=opts, executor=executor,
                           rng=g, start=a, goal=b, on_interrupt="return" if catch_interrupt else "raise")
        results.append(res)
        graph = res.graph
        if not res.success:
            return graph, results, False
    return graph, results, True


def _solve_trajopt(graph, q_s, goals, checker, trajopt_options, solver, solver_options, rng):
    """Stage 3: GCS trajectory optimization (Eq. 5) through the connected map, verified densely with
    ``checker`` (status ``IN_COLLISION`` when the check finds collisions)."""
    ids = graph.ids()
    index = {i: k for k, i in enumerate(ids)}
    edges = [(index[i], index[j]) for i, j in graph.edges()]
    kw: dict[str, Any] = {"goals": goals} if len(goals) > 1 else {}
    return solve_gcs_trajopt([graph.region(i) for i in ids], q_s, None if len(goals) > 1 else goals[0],
                             options=trajopt_options, edges=edges, solver=solver,
                             solver_options=solver_options, rng=rng, checker=checker, **kw)


def _resolve_preset(preset: Any) -> PlanPreset | None:
    if preset is None or isinstance(preset, PlanPreset):
        return preset
    if isinstance(preset, str):
        return plan_preset(preset)
    raise InvalidInputError(
        f"plan: preset must be one of {list(PRESETS)}, a PlanPreset or None, got {preset!r}"
    )


def _resolve_budget(budget: Any, preset: PlanPreset | None) -> PlanBudget:
    if budget is None:
        return preset.budget if preset is not None else DEFAULT_BUDGET
    if isinstance(budget, PlanBudget):
        return budget
    if isinstance(budget, (int, float)) and not isinstance(budget, bool):
        total = check_scalar(
            budget, "plan: budget (seconds)", float, min_val=0.0, include_min=False, finite=False
        )
        base = preset.budget if preset is not None else DEFAULT_BUDGET
        return dataclasses.replace(base, total=total)
    raise InvalidInputError(f"plan: budget must be a PlanBudget, a number of seconds (the total) or None, "
                            f"got {budget!r}")


def _check_endpoints_free(checker, q_s, goals, goal_names) -> None:
    """Start and goals must be collision-free; the error names the one the user passed."""
    are_free = getattr(checker, "are_free", None)
    if are_free is None:
        return
    free = np.asarray(are_free(np.vstack([q_s, *goals])), dtype=bool).ravel()
    for ok, q, name in zip(free, [q_s, *goals], ["start", *goal_names]):
        if not ok:
            raise InCollisionError(f"plan: the {name} {np.round(q, 6).tolist()} is in collision")


def _resolve_repair(repair: Any):
    if repair is True:
        return RepairOptions()
    if repair is False or repair is None:
        return None
    if isinstance(repair, RepairOptions):
        return repair
    raise InvalidInputError(f"plan: repair must be True, False or a RepairOptions, got {repair!r}")


def plan(scene: Any = None, *, checker: CollisionChecker | None = None, start=None, goal=None,
         goals: Sequence[Any] | None = None, regions: Any = None, seeds=None,
         inflator: str | RegionInflator = "iris_zo", inflator_options: Mapping[str, Any] | None = None,
         strategy: str = "hybrid", bridging_options: Any = None, trajopt_options: Any = None,
         solver: str = "CLARABEL", solver_options: Mapping[str, Any] | None = None, executor: Any = "serial",
         rng: RngLike = None, repair: Any = True, preset: Any = None, budget: Any = None,
         progress: bool = False, catch_interrupt: bool = True,
         num_random_seeds: int | None = None) -> PlanResult:
    """Plan a verified trajectory from ``start`` through ``goal`` (or ``goals``), repairing the map when it is
    disconnected and the trajectory when it collides.

    Stages: :func:`_initial_map` -> :func:`_bridge_legs` (GCS-Bridging, Algorithm 1) -> :func:`_solve_trajopt`
    (GCSTrajOpt, Eq. 5, checked densely by :func:`gcsbridge.repair.verify_trajectory`) -> when it collides,
    :func:`gcsbridge.repair.repair_trajectory` (cut the regions at the collisions, re-bridge, re-solve,
    re-verify; then RRT-Connect over what still collides). What a success returns has passed the dense check
    either way; the status says which way. For a sphere-model checker the verified trajectory is then
    certified collision-free at every instant when possible
    (:func:`gcsbridge.verification.certify_trajectory`; near-collision stretches patched by
    :func:`gcsbridge.repair.certify_by_patching`, ``RepairOptions.certify``): ``PlanResult.certified`` says
    whether it is.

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
        The initial map (never modified: a RegionGraph is copied). If omitted it is built by inflating
        ``seeds`` (start and goal first).
    seeds : (k, dim) array, optional
        Seeds to inflate when ``regions`` is omitted, and the seeds ``s_i`` of Eq. (6) when regions are given.
    inflator : str or RegionInflator
        Region generator for the initial map and for bridging ("iris_zo", "convex", ...).
    strategy : {"rrtc", "direct_line", "hybrid"}
        Reconnection strategy of Algorithm 1, line 10.
    bridging_options : GcsBridgingOptions, optional
        Default: stop as soon as the current start and goal connect.
    trajopt_options : GcsTrajoptOptions, optional
        Default: cost ``L + T`` (Eq. 5 with a = b = 1) under velocity bounds, so that the time term is
        meaningful: the robot's joint velocity limits when the checker has a robot model
        (``checker.robot.velocity_limits``), else ``|v_l| <= 1`` per axis (configuration units per second).
        Without velocity bounds the minimum time collapses to ``h_min``.
    solver, solver_options
        The convex solver of the trajectory optimization (CVXPY name).
    executor
        How bridging's inflation batches run ("serial", "process", an Executor...).
    rng
        One seed for everything; split into independent streams for inflation, bridging, rounding and repair.
    repair : bool or RepairOptions
        ``True`` (default): repair a colliding trajectory with :class:`~gcsbridge.repair.RepairOptions`
        defaults; a ``RepairOptions`` sets the budget; ``False`` turns repair off (ablations): a colliding
        trajectory then gets ``PlanStatus.IN_COLLISION``. Verification runs either way.
    preset : {"fast", "paper"} or PlanPreset, optional
        Defaults for robot-scale problems (:func:`plan_preset`): IRIS-ZO options (when ``inflator="iris_zo"``
        and no ``inflator_options``), ``bridging_options`` and ``budget``; explicit arguments win. For a 7-DoF
        arm use ``"fast"`` (minutes; see "Planning for a 7-DoF arm" in ``docs/tutorial.md`` for measured
        times).
    budget : PlanBudget or float, optional
        Time budgets (s) in total and per stage; a number sets the total. Default: the preset's, else
        :data:`DEFAULT_BUDGET` (600 s in total; inflate 300 s, bridge 300 s, trajopt 300 s, repair 120 s).
        ``PlanBudget.unlimited()`` turns them off. On exhaustion the best partial result is returned with
        status ``BUDGET_EXHAUSTED`` and ``stopped_in`` naming the stage.
    progress : bool
        Show a live progress line on stderr (stage, regions inflated, pairs tried, components, elapsed /
        budget). The same messages go to the ``gcsbridge.*`` loggers at INFO either way.
    catch_interrupt : bool
        Ctrl-C returns the partial result with status ``INTERRUPTED`` (default) instead of raising
        KeyboardInterrupt.
    num_random_seeds : int, optional
        Uniform collision-free seeds added to the initial map when ``regions`` is omitted (a seed the inflator
        refuses is dropped). Default: the preset's (10), else 0.

    Returns
    -------
    PlanResult

    Examples
    --------
    >>> from gcsbridge.api import plan
    >>> from gcsbridge.scenes.toys import narrow_passage_2d
    >>> scene = narrow_passage_2d()
    >>> res = plan(scene, seeds=scene.seeds[:6], inflator="convex", rng=0)  # a map that needs bridging
    >>> res.success, res.num_added > 0, res.trajectory.duration > 0.1, res.verification.success
    (True, True, True, True)
    """
    with show_progress("plan", enabled=bool(progress)):
        return _plan(scene, checker=checker, start=start, goal=goal, goals=goals, regions=regions,
                     seeds=seeds, inflator=inflator, inflator_options=inflator_options, strategy=strategy,
                     bridging_options=bridging_options, trajopt_options=trajopt_options, solver=solver,
                     solver_options=solver_options, executor=executor, rng=rng, repair=repair, preset=preset,
                     budget=budget, catch_interrupt=catch_interrupt, num_random_seeds=num_random_seeds)


@dataclasses.dataclass
class _PlanInputs:
    """The validated inputs of one :func:`plan` call (scene defaults, preset and budget resolved)."""

    checker: CollisionChecker
    q_s: np.ndarray
    goals: list[np.ndarray]
    goal_names: list[str]
    regions: Any
    seeds: Any
    inflator: RegionInflator
    strategy: str
    bridging_options: Any
    trajopt_options: Any
    solver: str
    solver_options: Mapping[str, Any] | None
    executor: Any
    repair_options: Any
    preset: PlanPreset | None
    budget: PlanBudget
    catch_interrupt: bool
    num_random_seeds: int
    rngs: tuple  # (inflate, bridge, gcs, repair) streams

    @property
    def points(self) -> list[np.ndarray]:
        """``q_s`` then the goals."""
        return [self.q_s, *self.goals]

    @property
    def names(self) -> list[str]:
        return ["start", *self.goal_names]


def _plan_inputs(scene, *, checker, start, goal, goals, regions, seeds, inflator, inflator_options, strategy,
                 bridging_options, trajopt_options, solver, solver_options, executor, rng, repair, preset,
                 budget, catch_interrupt, num_random_seeds) -> _PlanInputs:
    """Stage 0 of :func:`plan`: scene defaults, argument checks, preset and budget (raises on bad input)."""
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
    require_edges_free(checker, "plan")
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
    single_goal = goal is not None
    goal_names = ["goal"] if single_goal else [f"goals[{k}]" for k in range(len(goals))]
    goal_list = [as_config(g, dim, name) for g, name in zip(goals, goal_names)]
    if not goal_list:
        raise InvalidInputError("plan: goals is empty")
    _check_endpoints_free(checker, q_s, goal_list, goal_names)
    preset = _resolve_preset(preset)
    bud = _resolve_budget(budget, preset)
    if preset is not None:
        if inflator == "iris_zo" and inflator_options is None:
            inflator_options = preset.iris_zo_options
        if bridging_options is None:
            bridging_options = preset.bridging_options
    if num_random_seeds is None:
        num_random_seeds = preset.num_random_seeds if preset is not None else 0
    num_random_seeds = check_scalar(num_random_seeds, "plan: num_random_seeds", int, min_val=0)
    repair_options = _resolve_repair(repair)
    rngs = tuple(as_rng(rng).spawn(4))
    inflator = _resolve_inflator(inflator, checker, inflator_options)
    if trajopt_options is None:
        trajopt_options = default_trajopt_options(checker)
    return _PlanInputs(checker, q_s, goal_list, goal_names, regions, seeds, inflator, strategy,
                       bridging_options, trajopt_options, solver, solver_options, executor, repair_options,
                       preset, bud, catch_interrupt, num_random_seeds, rngs)


class _PlanStopped(Exception):
    """Raised by a stage of :func:`plan` to end the run with ``result`` (a failure or a partial result)."""

    def __init__(self, result: PlanResult) -> None:
        super().__init__(result.status.value)
        self.result = result


class _PlanRun:
    """Bookkeeping of one :func:`plan` call: stage times, deadlines, and the :class:`PlanResult` it ends
    with."""

    def __init__(self, inputs: _PlanInputs, t_begin: float) -> None:
        self.inputs = inputs
        self.t_begin = t_begin  # when plan() was called: the total budget counts from there
        self.seconds = {"inflate": 0.0, "bridge": 0.0, "trajopt": 0.0, "verify": 0.0, "repair": 0.0}
        bud = inputs.budget
        self.total_deadline = None if bud.total is None else t_begin + bud.total
        self.bridging: list[Any] = []
        self.n_init = 0
        self.v_init = 0

    def deadline(self, stage_budget: float | None) -> float | None:
        """The stage's deadline: its own budget from now, capped by the total."""
        ds = [
            d
            for d in (self.total_deadline,
                      None if stage_budget is None else time.perf_counter() + stage_budget)
            if d is not None
        ]
        return min(ds) if ds else None

    def budget_text(self, stage_budget: float | None) -> str:
        d = self.deadline(stage_budget)
        return "no time limit" if d is None else f"budget {d - time.perf_counter():.0f} s"

    @staticmethod
    def out_of_time(d: float | None) -> bool:
        return d is not None and time.perf_counter() >= d

    def done(self, status, graph, traj=None, cost=float("nan"), trajopt=None, verification=None, initial=None,
             rep=None, message="", stopped_in="") -> PlanResult:
        """The :class:`PlanResult` (logged on ``gcsbridge.plan``)."""
        seconds = self.seconds
        certification = None
        checker = self.inputs.checker
        if status in VERIFIED_STATUSES and traj is not None and can_certify(checker):
            certification = certify_trajectory(traj, checker)
        seconds["total"] = time.perf_counter() - self.t_begin
        if status in (PlanStatus.BUDGET_EXHAUSTED, PlanStatus.INTERRUPTED):
            plan_log.warning(
                "plan: %s in stage %s after %.0f s: %s", status.value, stopped_in, seconds["total"], message
            )
        else:
            plan_log.info("plan: %s, %d regions, cost %s, %.1f s", status.value, len(graph), _repr.fmt(cost),
                          seconds["total"])
        return PlanResult(status, traj, cost, tuple(graph.region(i) for i in graph.ids()), graph,
                          tuple(self.bridging), trajopt, self.n_init, self.v_init, dict(seconds),
                          verification, initial, rep, message, stopped_in, self.inputs.budget,
                          certification)

    def stop(self, status, graph, **kw) -> _PlanStopped:
        """End the run with ``done(status, graph, **kw)``: ``raise run.stop(...)``."""
        return _PlanStopped(self.done(status, graph, **kw))

    def stopped(self, why: str, stage: str, graph, detail: str, **kw) -> _PlanStopped:
        """End the run as ``INTERRUPTED`` (``why == "interrupt"``) or ``BUDGET_EXHAUSTED`` in ``stage``."""
        if why == "interrupt":
            return self.stop(PlanStatus.INTERRUPTED, graph,
                             message=f"interrupted (Ctrl-C) in {stage}: {detail}", stopped_in=stage, **kw)
        hint = (
            "" if self.inputs.preset is not None else "; for a robot arm try preset='fast' (docs/tutorial.md)"
        )
        return self.stop(PlanStatus.BUDGET_EXHAUSTED, graph,
                         message=f"{stage} budget exhausted: {detail}{hint}", stopped_in=stage, **kw)


def _inflate_stage(run: _PlanRun):
    """Stage 1, the initial map: the given regions, or regions inflated at start, goals and seeds."""
    inp = run.inputs
    bud = inp.budget
    t0 = time.perf_counter()
    d_inf = run.deadline(bud.inflate)
    inflate_log.info(
        "inflate: initial map (%s)",
        "given regions"
        if inp.regions is not None
        else f"{1 + len(inp.goals) + (0 if inp.seeds is None else len(np.atleast_2d(inp.seeds)))} seeds + "
        f"{inp.num_random_seeds} random, {run.budget_text(bud.inflate)}",
    )
    try:
        graph, why = _initial_map(inp.checker, inp.q_s, inp.goals, inp.regions, inp.seeds, inp.inflator,
                                  inp.rngs[0], deadline=d_inf, catch_interrupt=inp.catch_interrupt,
                                  budget_text=run.budget_text(bud.inflate),
                                  num_random_seeds=inp.num_random_seeds)
    except KeyboardInterrupt:
        if not inp.catch_interrupt:
            raise
        graph, why = RegionGraph([]), "interrupt"
    run.seconds["inflate"] = time.perf_counter() - t0
    run.n_init, run.v_init = len(graph), graph.num_components
    inflate_log.info("inflate: %d regions, %d components, %.1f s", len(graph), graph.num_components,
                     run.seconds["inflate"])
    if why:
        missing = [n for q, n in zip(inp.points, inp.names) if graph.region_containing(q) is None]
        if missing or why == "interrupt":
            raise run.stopped(why, "inflate", graph, f"{len(graph)} regions inflated"
                              + (f"; no region yet contains the {', '.join(missing)}" if missing else ""))
    return graph


def _bridge_stage(run: _PlanRun, graph):
    """Stage 2: GCS-Bridging (Algorithm 1) on every leg whose end points lie in different components."""
    inp = run.inputs
    t0 = time.perf_counter()
    d_br = run.deadline(inp.budget.bridge)
    if run.out_of_time(d_br):
        raise run.stopped("budget", "bridge", graph, "no time left before bridging")
    try:
        graph, bridging, ok = _bridge_legs(graph, inp.points, inp.checker, inp.inflator, inp.strategy,
                                           inp.bridging_options, inp.executor, inp.rngs[1], names=inp.names,
                                           deadline=d_br, catch_interrupt=inp.catch_interrupt)
    except KeyboardInterrupt:  # outside gcs_bridging's pair loop
        if not inp.catch_interrupt:
            raise
        run.seconds["bridge"] = time.perf_counter() - t0
        raise run.stopped("interrupt", "bridge", graph, "before the pair loop") from None
    run.bridging = bridging
    run.seconds["bridge"] = time.perf_counter() - t0
    if not ok:
        last = bridging[-1]
        detail = (f"{last.status.value} after {len(last.pair_log)} pairs, +{last.num_added} regions, "
                  f"{last.num_components_after} components")
        if last.status.value == "interrupted":
            raise run.stopped("interrupt", "bridge", graph, detail)
        if last.status.value == "budget_exhausted" and run.out_of_time(d_br):
            raise run.stopped("budget", "bridge", graph, detail)
        raise run.stop(PlanStatus.BRIDGING_FAILED, graph, message=f"GCS-Bridging: {last.status.value}")
    return graph


def _trajopt_stage(run: _PlanRun, graph):
    """Stage 3: GCS trajectory optimization (Eq. 5) through the connected map, verified densely."""
    inp = run.inputs
    t0 = time.perf_counter()
    d_gcs = run.deadline(inp.budget.trajopt)
    if run.out_of_time(d_gcs):
        raise run.stopped("budget", "trajopt", graph, "no time left before the trajectory optimization")
    sopts = dict(inp.solver_options or {})
    if d_gcs is not None and str(inp.solver).upper() == "CLARABEL" and "time_limit" not in sopts:
        sopts["time_limit"] = max(d_gcs - time.perf_counter(), 1e-3)
    trajopt_log.info("trajopt: GCS through %d regions, %d edges (%s)", len(graph), len(graph.edges()),
                     run.budget_text(inp.budget.trajopt))
    try:
        tr = _solve_trajopt(graph, inp.q_s, inp.goals, inp.checker, inp.trajopt_options, inp.solver, sopts,
                            inp.rngs[2])
    except KeyboardInterrupt:
        if not inp.catch_interrupt:
            raise
        run.seconds["trajopt"] = time.perf_counter() - t0
        raise run.stopped("interrupt", "trajopt", graph, "the map is connected; no trajectory yet") from None
    run.seconds["trajopt"] = time.perf_counter() - t0
    trajopt_log.info(
        "trajopt: %s, cost %s, %.1f s", tr.status.value, _repr.fmt(tr.cost), run.seconds["trajopt"]
    )
    if tr.trajectory is None:
        if run.out_of_time(d_gcs):
            raise run.stopped(
                "budget", "trajopt", graph, f"{tr.status.value} {tr.message}".strip(), trajopt=tr
            )
        raise run.stop(
            PlanStatus.TRAJOPT_FAILED, graph, trajopt=tr, message=f"GCS: {tr.status.value} {tr.message}"
        )
    run.seconds["verify"] = tr.verification.seconds
    run.seconds["trajopt"] -= tr.verification.seconds
    return tr


def _repair_stage(run: _PlanRun, graph, tr) -> PlanResult:
    """Stage 4: repair a colliding trajectory (cut, re-bridge, re-solve, re-verify; RRT-Connect fallback)."""
    inp = run.inputs
    ver = tr.verification
    t0 = time.perf_counter()
    d_rep = run.deadline(inp.budget.repair)
    partial = dict(traj=tr.trajectory, cost=float(tr.cost), trajopt=tr, verification=ver, initial=ver)
    if run.out_of_time(d_rep):
        raise run.stopped("budget", "repair", graph, f"no time left to repair; the trajectory collides "
                          f"({ver.summary()})", **partial)
    repair_options = inp.repair_options
    if d_rep is not None:
        left = max(d_rep - time.perf_counter(), 1e-3)
        if repair_options.max_seconds > left:
            repair_options = dataclasses.replace(repair_options, max_seconds=left)
    try:
        rep = repair_trajectory(graph, inp.checker, tr.trajectory, start=inp.q_s, goals=inp.goals,
                                inflator=inp.inflator, strategy=inp.strategy,
                                bridging_options=inp.bridging_options, trajopt_options=inp.trajopt_options,
                                solver=inp.solver, solver_options=inp.solver_options, executor=inp.executor,
                                rng=inp.rngs[3], options=repair_options, trajopt=tr, verification=ver)
    except KeyboardInterrupt:
        if not inp.catch_interrupt:
            raise
        run.seconds["repair"] = time.perf_counter() - t0
        raise run.stopped("interrupt", "repair", graph, f"the trajectory collides ({ver.summary()})",
                          **partial) from None
    run.seconds["repair"] = time.perf_counter() - t0
    status = {RepairStatus.VERIFIED: PlanStatus.SUCCESS, RepairStatus.REPAIRED: PlanStatus.REPAIRED,
              RepairStatus.FALLBACK: PlanStatus.SUCCESS_WITH_FALLBACK,
              RepairStatus.FAILED: PlanStatus.IN_COLLISION}[rep.status]
    final_tr = rep.trajopt if rep.status is RepairStatus.REPAIRED else tr
    if rep.status is RepairStatus.FALLBACK:
        cost = _trajectory_cost(rep.trajectory, inp.trajopt_options)
    else:
        cost = float(final_tr.cost)
    return run.done(
        status, rep.graph, rep.trajectory, cost, final_tr, rep.verification, ver, rep, rep.message
    )


def _certify_stage(run: _PlanRun, res: PlanResult) -> PlanResult:
    """Stage 5 (sphere-model checkers, ``RepairOptions.certify``): a verified trajectory that is not certified
    at every instant gets its near-collision stretches patched (:func:`gcsbridge.repair.certify_by_patching`);
    the patched one is returned (``SUCCESS_WITH_FALLBACK``) only when it is certified."""
    inp = run.inputs
    opts = inp.repair_options
    if res.certification is None or res.certified or opts is None or not opts.certify:
        return res
    d_rep = run.deadline(inp.budget.repair)
    if run.out_of_time(d_rep):
        return res
    t0 = time.perf_counter()
    out = certify_by_patching(res.trajectory, inp.checker, goals=inp.goals[:-1],
                              velocity_limits=velocity_limits_of(inp.trajopt_options, int(inp.checker.dim)),
                              rrt_options=opts.rrt_options, rng=inp.rngs[3].spawn(1)[0],
                              local_levels=opts.fallback_local_levels, step=opts.step,
                              certification=res.certification)
    seconds = dict(res.seconds)
    seconds["repair"] = seconds.get("repair", 0.0) + time.perf_counter() - t0
    if out is None or not out[1]:
        plan_log.info("plan: verified but not certified at every instant; certify_by_patching found no "
                      "certified patches")
        seconds["total"] = time.perf_counter() - run.t_begin
        return dataclasses.replace(res, seconds=seconds)
    traj, patches = out
    verification = verify_trajectory(traj, inp.checker, step=opts.step)
    certification = certify_trajectory(traj, inp.checker)
    seconds["total"] = time.perf_counter() - run.t_begin
    note = f"certified at every instant after patching {len(patches)} near-collision stretch(es)"
    plan_log.info("plan: %s", note)
    return dataclasses.replace(
        res, status=PlanStatus.SUCCESS_WITH_FALLBACK, trajectory=traj,
        cost=_trajectory_cost(traj, inp.trajopt_options), verification=verification,
        certification=certification, seconds=seconds,
        message=f"{res.message}; {note}" if res.message else note)


def _plan(scene, **arguments) -> PlanResult:
    """The body of :func:`plan`: its stages in order, each under its budget.

    A stage that has to end the run (a failure, an exhausted budget, Ctrl-C) raises :class:`_PlanStopped` with
    the (partial) result.
    """
    t_begin = time.perf_counter()
    run = _PlanRun(_plan_inputs(scene, **arguments), t_begin)
    inp = run.inputs
    plan_log.info("plan: %d-D, %d goal(s), preset %s, %r", int(inp.checker.dim), len(inp.goals),
                  inp.preset.name if inp.preset else "none", inp.budget)
    try:
        graph = _inflate_stage(run)          # 1. initial map
        graph = _bridge_stage(run, graph)    # 2. GCS-Bridging where a leg is disconnected
        tr = _trajopt_stage(run, graph)      # 3. GCS trajectory, verified densely
        if tr.verification.success:
            return _certify_stage(run, run.done(PlanStatus.SUCCESS, graph, tr.trajectory, float(tr.cost), tr,
                                                tr.verification, tr.verification))
        if inp.repair_options is None:
            return run.done(PlanStatus.IN_COLLISION, graph, tr.trajectory, float(tr.cost), tr,
                            tr.verification, tr.verification,
                            message=f"repair off; {tr.verification.summary()}")
        return _certify_stage(run, _repair_stage(run, graph, tr))  # 4. repair (5. certificate)
    except _PlanStopped as stop:
        return stop.result


def _trajectory_cost(traj, options) -> float:
    """``a L + b T`` (Eq. 11 with the options' weights; ``L`` the control-polygon length, as GCS's cost)."""
    return float(
        options.path_length_weight * traj.control_polygon_length() + options.time_weight * traj.duration
    )
