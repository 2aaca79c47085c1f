"""GCS trajectory optimization (Marcucci et al. 2023) through a list of convex regions: the paper's Eq. (5).

``solve_gcs_trajopt`` solves

    minimize_{q, T}  a L(q) + b T   s.t.  q(t) in R_1 ∪ ... ∪ R_nr,  q(0) = q_s,  q(T) = q_g          (Eq. 5)

with ``q`` piecewise Bézier (one segment per visited region), ``L`` the control-polygon length (Drake's
``AddPathLengthCost``) and ``T = sum h``; ``a = b = 1`` is the paper's trajectory cost, Eq. (11). Steps:

1. overlap graph of the regions (both directions of every intersecting pair), source and target edges
   (:meth:`GcsTrajectoryOptimizer.solve`);
2. connectivity test on the region graph: start and goal in different components -> status ``DISCONNECTED``
   without building anything (the situation GCS-Bridging repairs);
3. preprocessing (:func:`~gcsbridge.gcs.preprocessing.preprocess_edges`), convex relaxation
   (:class:`~gcsbridge.gcs.relaxation.GcsConvexProgram`), randomized rounding and convex restrictions
   (:mod:`gcsbridge.gcs.rounding`); or the exact mixed-integer program when ``convex_relaxation=False``.

This module knows nothing about IRIS or bridging: it takes ``HPolyhedron`` regions.
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import math
import time
import warnings
from typing import Any, Mapping, Sequence

import networkx as nx
import numpy as np

from .. import _repr
from .._lp import installed_cvxpy_solvers
from .._validation import check_instance, check_options_fields
from ..collision.base import CollisionChecker, require_edges_free
from ..errors import InvalidInputError, UnboundedSetError
from ..overlap import pairwise_intersections
from ..sets import HPolyhedron, as_region_list
from ..typing import RngLike, as_config, as_rng
from ..verification import TrajectoryVerification, verify_trajectory
from .preprocessing import preprocess_edges
from .conic import ConicProgram
from .relaxation import SOURCE, TARGET, Formulation, GcsConvexProgram, vertex_set_matrix
from .rounding import (DEFAULT_ROUNDING_SEED, max_flow_path, relaxed_edge_costs, sample_paths,
                       solve_convex_restrictions)
from .trajectory import Trajectory

__all__ = [
    "GcsTrajoptStatus",
    "GcsTrajoptOptions",
    "GcsTrajoptResult",
    "GcsTrajectoryOptimizer",
    "solve_gcs_trajopt",
    "region_edges",
    "mixed_integer_solvers",
]

log = logging.getLogger(__name__)


class GcsTrajoptStatus(enum.Enum):
    """Outcome of :func:`solve_gcs_trajopt`."""

    SUCCESS = "success"
    """A trajectory was found (rounded relaxation or exact MICP)."""
    DISCONNECTED = "disconnected"
    """No region containing the start is connected to a region containing the goal."""
    INFEASIBLE = "infeasible"
    """The (relaxed) program is infeasible, e.g. velocity bounds with a too small ``h_max``."""
    ROUNDING_FAILED = "rounding_failed"
    """The relaxation was solved but no sampled path had a feasible convex restriction."""
    SOLVER_FAILED = "solver_failed"
    """The solver reported an error or an unexpected status."""
    IN_COLLISION = "in_collision"
    """A trajectory was found but the dense check with ``checker`` found collisions (see ``verification``)."""


def _fail_options(msg: str):
    raise InvalidInputError(f"GcsTrajoptOptions: {msg}")


def _bound_tuple(value, name: str) -> tuple[float, ...] | float | None:
    """A velocity bound as a float or a tuple of floats (``None`` stays ``None``); NaN and bad shapes
    raise."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        if math.isnan(float(arr)):
            raise InvalidInputError(f"GcsTrajoptOptions: {name} is NaN")
        return float(arr)
    if arr.ndim != 1 or arr.size == 0:
        raise InvalidInputError(
            f"GcsTrajoptOptions: {name} must be a scalar or a 1-D sequence, got shape {arr.shape}")
    if np.any(np.isnan(arr)):
        raise InvalidInputError(f"GcsTrajoptOptions: {name} contains NaN")
    return tuple(float(x) for x in arr)


@dataclasses.dataclass(frozen=True, kw_only=True)
class GcsTrajoptOptions:
    """Options of :func:`solve_gcs_trajopt` (Drake's names where the concept is the same).

    Attributes
    ----------
    order : int
        Bézier order ``N`` of every segment (Drake ``AddRegions(order=...)``). Default 3.
    h_min, h_max : float
        Segment duration bounds (s). ``h_min > 0`` is required when ``order >= 1`` (Drake issue #21722).
        Defaults 1e-6 and 20 (Drake's Python defaults).
    path_length_weight : float
        ``a`` in Eq. (5): weight of ``sum_k ||p_{k+1} - p_k||`` (``AddPathLengthCost``; no ``1/N``). Default
        1.
    time_weight : float
        ``b`` in Eq. (5): weight of ``T = sum h`` (``AddTimeCost``). Default 1.
    energy_weight : float
        Weight ``w`` of ``sum_k ||p_{k+1} - p_k||^2`` (``AddPathEnergyCost``; acts on ``r``, not on ``q``).
        Default 0.
    drake_compat_energy_weight_squared : bool
        Reproduce Drake's scalar ``AddPathEnergyCost(w)`` quirk (effective weight ``w^2``). Default False.
    velocity_lower, velocity_upper : float or sequence of float, optional
        Per-axis velocity bounds (units/s): ``lb h <= N (p_{k+1} - p_k) <= ub h`` (``AddVelocityBounds``);
        a scalar applies to every axis. Default unbounded. With the time term on (``time_weight > 0``) and no
        bounds, nothing ties ``T`` to the path: every segment takes ``h_min`` and ``T`` collapses to about
        ``h_min`` times the number of segments (the cost is then ~``L``), so :func:`solve_gcs_trajopt` warns
        (``UserWarning`` and the ``gcsbridge.gcs.trajopt`` logger); :func:`gcsbridge.api.plan` passes the
        robot's velocity limits, else 1 per axis.
    continuity_order : int
        Path derivatives ``r^(1)..r^(d)`` continuous across region boundaries
        (``AddPathContinuityConstraints``; linear, on ``r``, so ``q'`` may still jump when durations differ).
        Default 0 (position only).
    convex_relaxation : bool
        Solve the convex relaxation and round (True, Drake ``SolvePath`` default) or the exact mixed-integer
        program (False; needs a mixed-integer solver for the problem class, passed explicitly). Default True.
    preprocessing : bool
        Prune edges no simple s–t path can use (App. A.2). Default True.
    preprocessing_solver : str
        LP solver of the preprocessing: ``"highs"`` (highspy) or a ``scipy.optimize.linprog`` method.
    max_rounded_paths : int
        Distinct random paths to sample and restrict (Drake default for SolvePath: 5); the largest-flow path
        is always restricted as well. 0 -> only the largest-flow path.
    max_rounding_trials : int
        Random depth-first searches at most (100).
    flow_tolerance : float
        Edges with ``phi_e <= flow_tolerance`` are ignored by rounding (1e-5).
    intersection_tolerance : float
        LP tolerance of the overlap test when ``edges`` are not given (1e-7, touching regions count).
    containment_tolerance : float
        ``q`` is in ``R_i`` iff ``A_i q <= b_i + tol`` (1e-9).
    """

    order: int = 3
    h_min: float = 1e-6
    h_max: float = 20.0
    path_length_weight: float = 1.0
    time_weight: float = 1.0
    energy_weight: float = 0.0
    drake_compat_energy_weight_squared: bool = False
    velocity_lower: float | tuple[float, ...] | None = None
    velocity_upper: float | tuple[float, ...] | None = None
    continuity_order: int = 0
    convex_relaxation: bool = True
    preprocessing: bool = True
    preprocessing_solver: str = "highs"
    max_rounded_paths: int = 5
    max_rounding_trials: int = 100
    flow_tolerance: float = 1e-5
    intersection_tolerance: float = 1e-7
    containment_tolerance: float = 1e-9

    def __post_init__(self) -> None:
        """Check every field (:func:`gcsbridge._validation.check_options_fields`), then the relations between
        fields and the velocity bounds."""
        nonneg = dict(min_val=0.0)
        check_options_fields(
            self, order=dict(kind=int, min_val=0), h_min=nonneg, h_max=nonneg, path_length_weight=nonneg,
            time_weight=nonneg, energy_weight=nonneg,
            flow_tolerance=dict(min_val=0.0, max_val=1.0, include_max=False),
            intersection_tolerance=dict(min_val=0.0, include_min=False), containment_tolerance=nonneg,
            continuity_order=dict(kind=int, min_val=0), max_rounded_paths=dict(kind=int, min_val=0),
            max_rounding_trials=dict(kind=int, min_val=1))
        for name in ("convex_relaxation", "preprocessing", "drake_compat_energy_weight_squared"):
            check_instance(getattr(self, name), f"GcsTrajoptOptions.{name}", bool)
        self._check_relations()
        self._check_velocity_bounds()

    def _check_relations(self) -> None:
        if self.order >= 1 and self.h_min <= 0:
            _fail_options("h_min must be > 0 when order >= 1 (a zero-duration Bézier segment is degenerate), "
                          f"got {self.h_min}")
        if self.h_max < self.h_min or self.h_max <= 0:
            _fail_options(f"need 0 < h_max and h_min <= h_max, got h_min={self.h_min}, h_max={self.h_max}")
        if self.order == 0 and (self.path_length_weight > 0 or self.energy_weight > 0):
            _fail_options("path_length_weight and energy_weight need order >= 1 "
                          "(an order-0 segment has no length)")
        if self.continuity_order > self.order:
            _fail_options(f"continuity_order ({self.continuity_order}) cannot exceed order ({self.order})")

    def _check_velocity_bounds(self) -> None:
        """Scalars or equal-length tuples with ``lower <= 0 <= upper`` (stored as float or tuple of float)."""
        lo = _bound_tuple(self.velocity_lower, "velocity_lower")
        hi = _bound_tuple(self.velocity_upper, "velocity_upper")
        if (lo is not None or hi is not None) and self.order < 1:
            _fail_options("velocity bounds need order >= 1")
        if isinstance(lo, tuple) and isinstance(hi, tuple) and len(lo) != len(hi):
            _fail_options(f"velocity_lower has {len(lo)} entries but velocity_upper has {len(hi)}; "
                          "they must match")
        if lo is not None and hi is not None and np.any(np.asarray(lo) > np.asarray(hi)):
            _fail_options(f"velocity_lower must be <= velocity_upper, got {lo} and {hi}")
        if lo is not None and np.any(np.asarray(lo) > 0):
            _fail_options(f"velocity_lower must be <= 0 (a trajectory may need to stand still), got {lo}")
        if hi is not None and np.any(np.asarray(hi) < 0):
            _fail_options(f"velocity_upper must be >= 0, got {hi}")
        object.__setattr__(self, "velocity_lower", lo)
        object.__setattr__(self, "velocity_upper", hi)

    def velocity_bounds(self, dim: int) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The velocity bounds as arrays of shape ``(dim,)`` (``None`` when unset); checks their length."""
        out = []
        for name in ("velocity_lower", "velocity_upper"):
            v = getattr(self, name)
            if v is None:
                out.append(None)
                continue
            if np.ndim(v) == 0:
                arr = np.broadcast_to(np.asarray(v, dtype=float), (dim,))
            else:
                arr = np.asarray(v, float)
            if arr.shape != (dim,):
                raise InvalidInputError(
                    f"GcsTrajoptOptions: {name} has {arr.size} entries but the regions are {dim}-D")
            out.append(np.array(arr))
        return out[0], out[1]


@dataclasses.dataclass(frozen=True)
class GcsTrajoptResult:
    """Outcome of :func:`solve_gcs_trajopt`.

    Attributes
    ----------
    status : GcsTrajoptStatus
    trajectory : Trajectory or None
        Piecewise Bézier trajectory from ``q_s`` to ``q_g`` (through every goal of a sequence).
    cost : float
        ``a L + b T (+ energy)`` of the returned trajectory (the rounded cost); ``nan`` on failure.
    relaxation_cost : float
        Optimal value of the convex relaxation (a lower bound on the optimum); for the exact MICP equal to
        ``cost``.
    gap : float
        ``(cost - relaxation_cost) / relaxation_cost``, Marcucci et al.'s relaxation gap (``nan`` if
        undefined).
    region_path : tuple of int
        Region index of every trajectory segment.
    build_seconds : float
        Time spent building programs, Python side plus CVXPY compilation (s).
    solve_seconds : float
        Time inside the solvers (s).
    preprocessing_seconds : float
    num_paths_tried : int
        Distinct region paths whose convex restriction was solved.
    num_edges, num_edges_pruned : int
        Directed edges of the program (source/target edges included) and edges removed by preprocessing.
    start_components, goal_components : tuple of frozenset of int
        Components of the region graph holding the start / goal regions (always filled).
    message : str
    legs : tuple of GcsTrajoptResult
        One result per start -> goal leg when a sequence of goals was given (empty otherwise).
    solver : str
        The solver that answered (``docs/numerics.md``): the requested one (e.g. ``"CLARABEL"``) when its
        first solve answered, else the fallback step that did (``"CLARABEL(max_step_fraction=0.95)"``,
        ``"SCS"``, ...); ``"relaxation: A; restriction: B"`` when the relaxation and the returned restriction
        were answered by different steps. On failure, the requested solver.
    options : GcsTrajoptOptions
    verification : gcsbridge.verification.TrajectoryVerification or None
        Dense check of the trajectory when a ``checker`` was given (colliding configurations, times, regions).
    """

    status: GcsTrajoptStatus
    trajectory: Trajectory | None
    cost: float
    relaxation_cost: float
    gap: float
    region_path: tuple[int, ...]
    build_seconds: float
    solve_seconds: float
    preprocessing_seconds: float = 0.0
    num_paths_tried: int = 0
    num_edges: int = 0
    num_edges_pruned: int = 0
    start_components: tuple[frozenset[int], ...] = ()
    goal_components: tuple[frozenset[int], ...] = ()
    message: str = ""
    legs: tuple["GcsTrajoptResult", ...] = ()
    solver: str = ""
    options: GcsTrajoptOptions | None = None
    verification: TrajectoryVerification | None = None

    @property
    def success(self) -> bool:
        return self.status is GcsTrajoptStatus.SUCCESS

    @property
    def seconds(self) -> float:
        """Total wall time of the phases (build + solve + preprocessing)."""
        return self.build_seconds + self.solve_seconds + self.preprocessing_seconds

    def __repr__(self) -> str:
        traj = _repr.trajectory(self.trajectory)
        ver = "" if self.verification is None else f", verified={bool(self.verification.success)}"
        legs = f", legs={len(self.legs)}" if self.legs else ""
        return (f"GcsTrajoptResult(status={self.status.name}, cost={_repr.fmt(self.cost)}, relaxation_cost="
                f"{_repr.fmt(self.relaxation_cost)}, gap={_repr.fmt(self.gap)}, trajectory={traj}, "
                f"regions visited={len(self.region_path)}, paths tried={self.num_paths_tried}, "
                f"edges={self.num_edges} (-{self.num_edges_pruned} pruned){legs}{ver}, "
                f"{_repr.seconds(self.seconds)})")

    def summary(self) -> str:
        """A few lines: status, costs and gap, the region path, the trajectory, times."""
        s = _repr.seconds
        path = list(self.region_path) if len(self.region_path) <= 12 else f"{len(self.region_path)} regions"
        lines = [f"GCS trajectory optimization: {self.status.name}"
                 + (f" ({self.message})" if self.message else ""),
                 f"  cost {_repr.fmt(self.cost)}, relaxation {_repr.fmt(self.relaxation_cost)}, gap "
                 f"{_repr.fmt(self.gap)}; region path {path}; {self.num_paths_tried} paths tried",
                 f"  edges: {self.num_edges} ({self.num_edges_pruned} pruned); solver {self.solver or '-'}",
                 f"  time: build {s(self.build_seconds)}, solve {s(self.solve_seconds)}, preprocessing "
                 f"{s(self.preprocessing_seconds)}"]
        if self.trajectory is not None:
            lines.insert(2, f"  trajectory: {self.trajectory.duration:.4g} s, {self.trajectory.num_segments} "
                            f"segments, order {self.trajectory.order}")
        if self.verification is not None and hasattr(self.verification, "summary"):
            lines.append(f"  verification: {self.verification.summary()}")
        return "\n".join(lines)

    def plot(self, ax=None, *, dims=(0, 1)):
        """Draw the trajectory (2-D/3-D: in configuration space; higher: joint values against time)."""
        from ..viz import plots

        if self.trajectory is None:
            raise ValueError(f"GcsTrajoptResult.plot: no trajectory to draw (status {self.status.name})")
        if self.trajectory.dim <= 3:
            return plots.plot_trajectory(self.trajectory, ax, dims=dims)
        return plots.plot_joint_trajectory(self.trajectory, ax)


def region_edges(regions: Sequence[HPolyhedron], tol: float = 1e-7) -> list[tuple[int, int]]:
    """Unordered intersecting pairs ``(i, j)``, ``i < j`` (``gcsbridge.overlap.pairwise_intersections``)."""
    return [(int(i), int(j)) for i, j in pairwise_intersections(list(regions), tol=tol)]


class GcsTrajectoryOptimizer:
    """A GCS trajectory optimizer over fixed regions, reusable across queries (like Drake's class of this
    name).

    Programs are cached per ``(source regions, target regions)`` (the relaxation) and per region path (the
    convex restrictions): a second query whose endpoints lie in the same regions only writes the new ``q_s``,
    ``q_g`` into the built programs (no rebuild).

    Parameters
    ----------
    regions : sequence of HPolyhedron
        Bounded convex regions ``R_i``, all of the same dimension.
    edges : sequence of (int, int), optional
        Intersecting pairs; both directions are used. Default: computed by LP overlap tests.
    options : GcsTrajoptOptions, optional
    solver : str
        CVXPY solver for the relaxation and the restrictions (default ``"CLARABEL"``; never chosen
        implicitly).
    solver_options : mapping, optional
        Passed to ``cvxpy.Problem.solve``. For Clarabel, ``direct_solve_method`` defaults to ``"qdldl"``.
    """

    def __init__(
        self,
        regions: Sequence[HPolyhedron],
        *,
        edges: Sequence[tuple[int, int]] | None = None,
        options: GcsTrajoptOptions | None = None,
        solver: str = "CLARABEL",
        solver_options: Mapping[str, Any] | None = None,
    ) -> None:
        t0 = time.perf_counter()
        self.regions = _check_regions(regions)
        self.options = options = _check_options(options)
        self.solver, self.solver_options = _check_solver(solver, solver_options)
        self.dim = self.regions[0].ambient_dimension
        lb, ub = options.velocity_bounds(self.dim)
        if lb is None and ub is None and options.time_weight > 0 and options.order >= 1:
            _warn_time_unlinked()
        self.pairs = _region_pairs(self.regions, edges, options.intersection_tolerance)
        self.directed_edges = [e for (i, j) in self.pairs for e in ((i, j), (j, i))]
        self.graph, self.components, self._comp_of = _components(len(self.regions), self.pairs)
        self.formulation = _formulation(self.regions, options, lb, ub)
        self._programs: dict[tuple[frozenset[int], frozenset[int]], tuple[GcsConvexProgram, int]] = {}
        self._restrictions: dict[tuple[int, ...], ConicProgram] = {}  # region path -> convex restriction
        self.setup_seconds = time.perf_counter() - t0

    # ------------------------------------------------------------------ helpers
    def regions_containing(self, q: np.ndarray) -> list[int]:
        """Indices of the regions with ``A_i q <= b_i + containment_tolerance`` (batched over regions)."""
        tol = self.options.containment_tolerance
        return [k for k, R in enumerate(self.regions) if R.contains(q, tol=tol)]

    def _endpoint(self, q, name: str) -> tuple[np.ndarray, list[int]]:
        q = as_config(q, dim=self.dim, name=name)
        return q, self.regions_containing(q)

    # ------------------------------------------------------------------ queries
    def solve(self, q_start, q_goal=None, *, goals=None, rng: RngLike = None) -> GcsTrajoptResult:
        """Plan ``q_start -> q_goal`` or ``q_start -> goals[0] -> goals[1] -> ...``.

        A sequence of goals is solved leg by leg. Because every waypoint is a fixed point, the program of the
        whole sequence separates into independent legs (no cost or constraint couples two legs), so this
        equals a single solve through the sequence.

        Raises
        ------
        InvalidInputError
            Start or a goal outside every region (the message names which), wrong shapes or NaN.
        """
        points = self._waypoints(q_start, q_goal, goals)
        gen = as_rng(DEFAULT_ROUNDING_SEED if rng is None else rng)
        num_legs = len(points) - 1
        leg_rngs = gen.spawn(num_legs) if num_legs > 1 else [gen]
        legs = [self._solve_leg(points[k], points[k + 1], leg_rngs[k]) for k in range(num_legs)]
        if num_legs == 1:
            return legs[0]
        return self._combine(legs)

    def _waypoints(self, q_start, q_goal, goals) -> list[tuple[np.ndarray, list[int]]]:
        """``q_start`` and every goal as ``(point, regions containing it)``; raises naming a point outside
        every region."""
        if (q_goal is None) == (goals is None):
            raise InvalidInputError("solve_gcs_trajopt: give exactly one of q_goal or goals")
        if goals is None:
            g = np.asarray(q_goal, dtype=float)
            goal_list = [g] if g.ndim == 1 else list(g)
        else:
            goal_list = [np.asarray(x, dtype=float) for x in goals]
        if not goal_list:
            raise InvalidInputError("solve_gcs_trajopt: goals is empty")
        points = [self._endpoint(q_start, "q_start")]
        names = ["q_start"] + (["q_goal"] if len(goal_list) == 1 and goals is None else
                               [f"goals[{k}]" for k in range(len(goal_list))])
        points += [self._endpoint(g, names[k + 1]) for k, g in enumerate(goal_list)]
        outside = [names[k] for k, (_, regs) in enumerate(points) if not regs]
        if outside:
            raise InvalidInputError(
                f"solve_gcs_trajopt: {' and '.join(outside)} {'is' if len(outside) == 1 else 'are'} outside "
                f"every region (containment tolerance {self.options.containment_tolerance:g})"
            )
        return points

    def _combine(self, legs: list[GcsTrajoptResult]) -> GcsTrajoptResult:
        failed = next((r for r in legs if not r.success), None)
        ok = failed is None
        traj = Trajectory.concatenate([r.trajectory for r in legs]) if ok else None  # type: ignore[misc]
        cost = float(sum(r.cost for r in legs)) if ok else float("nan")
        relax = float(sum(r.relaxation_cost for r in legs)) if ok else float("nan")
        return GcsTrajoptResult(
            status=GcsTrajoptStatus.SUCCESS if ok else failed.status,  # type: ignore[union-attr]
            trajectory=traj,
            cost=cost,
            relaxation_cost=relax,
            gap=_gap(cost, relax),
            region_path=tuple(v for r in legs for v in r.region_path) if ok else (),
            build_seconds=sum(r.build_seconds for r in legs),
            solve_seconds=sum(r.solve_seconds for r in legs),
            preprocessing_seconds=sum(r.preprocessing_seconds for r in legs),
            num_paths_tried=sum(r.num_paths_tried for r in legs),
            num_edges=sum(r.num_edges for r in legs),
            num_edges_pruned=sum(r.num_edges_pruned for r in legs),
            start_components=legs[0].start_components,
            goal_components=legs[-1].goal_components,
            message="" if ok else f"leg {legs.index(failed)}: {failed.message}",  # type: ignore[arg-type]
            legs=tuple(legs),
            solver=self.solver,
            options=self.options,
        )

    def _fail(self, status, msg, Sc, Tc, *, relaxation_cost: float = float("nan"), build_seconds: float = 0.0,
              solve_seconds: float = 0.0, **kw) -> GcsTrajoptResult:
        return GcsTrajoptResult(
            status=status, trajectory=None, cost=float("nan"), relaxation_cost=relaxation_cost,
            gap=float("nan"),
            region_path=(), build_seconds=build_seconds, solve_seconds=solve_seconds, start_components=Sc,
            goal_components=Tc, message=msg, solver=self.solver, options=self.options, **kw,
        )

    def _solve_leg(self, start, goal, rng: np.random.Generator) -> GcsTrajoptResult:
        """One ``q_s -> q_g`` query: connectivity test, preprocessing, relaxation (or MICP), rounding,
        restrictions.

        Eq. (5) of the paper via Marcucci et al. 2023 (convex relaxation, rounding as in their Sec. 4.2,
        preprocessing as in their App. A.2).
        """
        (q_s, start_regions), (q_g, goal_regions) = start, goal
        Sc, Tc = self._components_of(start_regions), self._components_of(goal_regions)
        if not set(Sc) & set(Tc):  # the paper's Sec. II: no component holds a start and a goal region
            msg = (f"start regions {sorted(start_regions)} (components {[sorted(c) for c in Sc]}) and goal "
                   f"regions {sorted(goal_regions)} (components {[sorted(c) for c in Tc]}) are not connected")
            return self._fail(GcsTrajoptStatus.DISCONNECTED, msg, Sc, Tc)
        prog, n_pruned, t_pre, py_build = self._program_for(start_regions, goal_regions)
        sol = prog.solve(q_s, q_g, solver=self.solver, solver_options=self.solver_options)
        build = py_build + prog.last_compile_seconds
        solve = sol.solve_seconds
        kw = dict(num_edges=len(prog.edges), num_edges_pruned=n_pruned, preprocessing_seconds=t_pre)
        if not sol.success:
            status = GcsTrajoptStatus.INFEASIBLE if sol.status in ("infeasible", "infeasible_inaccurate") \
                else GcsTrajoptStatus.SOLVER_FAILED
            return self._fail(status, f"{'MICP' if prog.integer else 'relaxation'}: {self.solver} returned "
                              f"{sol.status} {sol.message}".strip(), Sc, Tc, build_seconds=build,
                              solve_seconds=solve, **kw)
        paths = self._candidate_paths(prog, sol, rng)
        rest, rb, rs = solve_convex_restrictions(self.formulation, paths, q_s, q_g, solver=self.solver,
                                                 solver_options=self.solver_options, cache=self._restrictions)
        build += rb
        solve += rs
        good = [r for r in rest if r.success]
        if not good:
            return self._fail(GcsTrajoptStatus.ROUNDING_FAILED,
                              f"none of the {len(paths)} rounded paths had a feasible convex restriction",
                              Sc, Tc,
                              build_seconds=build, solve_seconds=solve, relaxation_cost=sol.cost,
                              num_paths_tried=len(paths), **kw)
        best = min(good, key=lambda r: r.cost)
        relax = best.cost if prog.integer else sol.cost
        used = sol.solver or self.solver
        if best.solver and best.solver != used:
            used = f"relaxation: {used}; restriction: {best.solver}"
        return GcsTrajoptResult(
            status=GcsTrajoptStatus.SUCCESS, trajectory=self._trajectory(best), cost=best.cost,
            relaxation_cost=relax, gap=_gap(best.cost, relax), region_path=best.path, build_seconds=build,
            solve_seconds=solve, num_paths_tried=len(paths), message="", solver=used, options=self.options,
            start_components=Sc, goal_components=Tc, **kw,
        )

    def _components_of(self, regions: Sequence[int]) -> tuple[frozenset[int], ...]:
        """The components of the region graph that hold some of ``regions``, in component order."""
        return tuple(self.components[k] for k in sorted({self._comp_of[v] for v in regions}))

    def _program_for(self, S: Sequence[int], T: Sequence[int]) -> tuple[GcsConvexProgram, int, float, float]:
        """The program for start regions ``S`` and goal regions ``T``: built once (region edges plus
        ``s -> S`` and ``T -> t``, preprocessed when asked), then cached. Returns
        ``(program, edges pruned, preprocessing seconds, build seconds)``; both times are 0 for a cached
        program."""
        key = (frozenset(S), frozenset(T))
        if key in self._programs:
            prog, n_pruned = self._programs[key]
            return prog, n_pruned, 0.0, 0.0
        edges = self.directed_edges + [(SOURCE, v) for v in S] + [(u, TARGET) for u in T]
        t_pre = 0.0
        if self.options.preprocessing:
            pre = preprocess_edges(edges, solver=self.options.preprocessing_solver)
            kept = list(pre.edges)
            t_pre = pre.seconds
        else:
            kept = edges
        n_pruned = len(edges) - len(kept)
        prog = GcsConvexProgram(self.formulation, kept, integer=not self.options.convex_relaxation)
        self._programs[key] = (prog, n_pruned)
        return prog, n_pruned, t_pre, prog.build_seconds

    def _candidate_paths(self, prog: GcsConvexProgram, sol,
                         rng: np.random.Generator) -> list[tuple[int, ...]]:
        """Region paths to restrict: the MICP's path (or only the largest-flow path when ``max_rounded_paths``
        is 0), else the rounding candidates of :func:`~gcsbridge.gcs.rounding.sample_paths`; empty paths
        dropped."""
        opts = self.options
        if prog.integer or opts.max_rounded_paths == 0:
            paths = [max_flow_path(prog.edges, sol.phi)]
        else:
            paths = sample_paths(prog.edges, sol.phi, rng, max_rounded_paths=opts.max_rounded_paths,
                                 max_rounding_trials=opts.max_rounding_trials,
                                 flow_tolerance=opts.flow_tolerance,
                                 edge_costs=relaxed_edge_costs(self.formulation, sol.Y))
        return [p for p in paths if p]

    def _trajectory(self, best) -> Trajectory:
        """The piecewise Bézier trajectory of a restriction's solution (rows ``(p_0..p_N, h)``)."""
        form = self.formulation
        n, K = form.dim, form.order + 1
        X = best.X
        assert X is not None
        durations = np.maximum(X[:, form.h_index], 0.0)
        return Trajectory(X[:, : n * K].reshape(-1, K, n), durations, 0.0, best.path)


def _check_regions(regions: Sequence[HPolyhedron]) -> list[HPolyhedron]:
    """The regions as a list of ``HPolyhedron`` of one dimension, each bounded (:func:`_is_bounded`)."""
    regions = as_region_list(regions, "solve_gcs_trajopt")
    for k, R in enumerate(regions):
        if not _is_bounded(R):
            raise UnboundedSetError(
                f"solve_gcs_trajopt: regions[{k}] is unbounded (the perspective relaxation needs bounded "
                "regions)"
            )
    return regions


def _check_options(options: GcsTrajoptOptions | None) -> GcsTrajoptOptions:
    if options is None:
        return GcsTrajoptOptions()
    if not isinstance(options, GcsTrajoptOptions):
        raise InvalidInputError(
            f"solve_gcs_trajopt: options must be GcsTrajoptOptions, got {type(options)!r}")
    return options


def _check_solver(solver: str, solver_options: Mapping[str, Any] | None) -> tuple[str, dict[str, Any]]:
    """The upper-case name of an installed CVXPY solver and a copy of its options; for Clarabel,
    ``direct_solve_method`` defaults to ``"qdldl"`` (its single-threaded QDLDL factorization, Drake's
    configuration; CVXPY's Clarabel default is faer, slower per iteration on large relaxations,
    ``docs/algorithms/gcs_trajopt.md`` §9)."""
    if not isinstance(solver, str) or not solver:
        raise InvalidInputError(f"solve_gcs_trajopt: solver must be a CVXPY solver name, got {solver!r}")
    if solver.upper() not in installed_cvxpy_solvers():
        raise InvalidInputError(
            f"solve_gcs_trajopt: solver {solver!r} is not installed; installed: {installed_cvxpy_solvers()}"
        )
    name, opts = solver.upper(), dict(solver_options or {})
    if name == "CLARABEL":
        opts.setdefault("direct_solve_method", "qdldl")
    return name, opts


def _warn_time_unlinked() -> None:
    """Warn (``UserWarning`` and the module logger) that without velocity bounds the time term is
    ~``h_min``."""
    msg = ("solve_gcs_trajopt: the time term is on (time_weight > 0) but no velocity bounds are given, so "
           "nothing links path and time: every segment takes h_min and T is about h_min * segments. Pass "
           "velocity_lower/velocity_upper (plan() uses the robot's limits, else 1 per axis) or time_weight=0")
    log.warning(msg)
    warnings.warn(msg, UserWarning, stacklevel=4)


def _region_pairs(regions: Sequence[HPolyhedron], edges: Sequence[tuple[int, int]] | None,
                  tol: float) -> list[tuple[int, int]]:
    """Sorted unordered pairs ``(i, j)``, ``i < j``: the given ``edges`` (checked) or the overlap tests (Eq.
    4)."""
    if edges is None:
        pairs = region_edges(regions, tol)
    else:
        pairs = []
        for e in edges:
            if len(e) != 2:
                raise InvalidInputError(f"solve_gcs_trajopt: an edge must be a pair (i, j), got {e!r}")
            i, j = int(e[0]), int(e[1])
            if not (0 <= i < len(regions) and 0 <= j < len(regions)) or i == j:
                raise InvalidInputError(
                    f"solve_gcs_trajopt: edge {e!r} must join two different regions in 0..{len(regions) - 1}"
                )
            pairs.append((min(i, j), max(i, j)))
    return sorted(set(pairs))


def _components(num_regions: int, pairs: Sequence[tuple[int, int]]):
    """The region graph (networkx), its connected components sorted by smallest region, and region ->
    component index."""
    G = nx.Graph()
    G.add_nodes_from(range(num_regions))
    G.add_edges_from(pairs)
    components = sorted((frozenset(c) for c in nx.connected_components(G)), key=min)
    comp_of = {v: k for k, c in enumerate(components) for v in c}
    return G, components, comp_of


def _formulation(regions: Sequence[HPolyhedron], options: GcsTrajoptOptions, lb, ub) -> Formulation:
    """Vertex sets ``H_i x <= g_i`` (:func:`~gcsbridge.gcs.relaxation.vertex_set_matrix`) and cost weights;
    the energy weight is squared when Drake's quirk is asked for."""
    energy = options.energy_weight**2 if options.drake_compat_energy_weight_squared else options.energy_weight
    HG = [vertex_set_matrix(R, options.order, options.h_min, options.h_max, lb, ub) for R in regions]
    return Formulation(
        dim=regions[0].ambient_dimension,
        order=options.order,
        H=tuple(h for h, _ in HG),
        g=tuple(g for _, g in HG),
        path_length_weight=options.path_length_weight,
        time_weight=options.time_weight,
        energy_weight=energy,
        continuity_order=options.continuity_order,
        num_set_rows=tuple(R.num_faces * (options.order + 1) + 2 for R in regions),
    )


def mixed_integer_solvers(conic: bool = True) -> list[str]:
    """Installed CVXPY solvers for the exact program (``convex_relaxation=False``).

    ``conic=True``: mixed-integer SOCP solvers (needed with a path-length or energy cost); ``conic=False``:
    mixed-integer LP solvers (enough for a time-only cost with linear constraints). Commercial solvers appear
    when their Python package is importable, licensed or not (MOSEK is importable here without a licence);
    nothing is ever chosen implicitly: pass one as ``solver``.
    """
    import cvxpy as cp
    from cvxpy.reductions.solvers import defines

    names = defines.MI_SOCP_SOLVERS if conic else defines.MI_SOLVERS
    return [s for s in cp.installed_solvers() if s in names]


def _is_bounded(R: HPolyhedron) -> bool:
    """Boundedness: a fast sufficient test (rows ``+e_k`` and ``-e_k`` for every axis, as IRIS regions have
    from their domain), else the LP of :meth:`HPolyhedron.is_bounded` (cached on the region)."""
    A = R.A
    nrm = np.linalg.norm(A, axis=1)
    nrm[nrm == 0] = 1.0
    U = A / nrm[:, None]
    axis_rows = np.isclose(np.abs(U).max(axis=1), 1.0) & (np.count_nonzero(np.abs(U) > 1e-12, axis=1) == 1)
    pos = np.zeros(A.shape[1], bool)
    neg = np.zeros(A.shape[1], bool)
    if np.any(axis_rows):
        k = np.argmax(np.abs(U[axis_rows]), axis=1)
        sign = U[axis_rows][np.arange(k.size), k] > 0
        pos[k[sign]] = True
        neg[k[~sign]] = True
    if np.all(pos) and np.all(neg):
        return True
    return R.is_bounded()


def _gap(cost: float, relax: float) -> float:
    if not (math.isfinite(cost) and math.isfinite(relax)) or abs(relax) < 1e-12:
        return float("nan")
    return (cost - relax) / abs(relax)


def solve_gcs_trajopt(
    regions: Sequence[HPolyhedron],
    q_start,
    q_goal=None,
    *,
    goals=None,
    options: GcsTrajoptOptions | None = None,
    edges: Sequence[tuple[int, int]] | None = None,
    solver: str = "CLARABEL",
    solver_options: Mapping[str, Any] | None = None,
    rng: RngLike = None,
    checker: CollisionChecker | None = None,
) -> GcsTrajoptResult:
    """GCS trajectory optimization from ``q_start`` to ``q_goal`` (or through ``goals``): Eq. (5), cost Eq.
    (11).

    Parameters
    ----------
    regions : sequence of HPolyhedron
        The map ``R = {R_1, ..., R_nr}`` (Eq. 1).
    q_start : array_like, shape (n,)
        ``q_s``.
    q_goal : array_like, shape (n,) or (k, n)
        ``q_g``; a 2-D array is a sequence of goals visited in order.
    goals : sequence of array_like, optional
        Sequence of goals (instead of ``q_goal``): ``q_s -> goals[0] -> goals[1] -> ...``.
    options : GcsTrajoptOptions, optional
    edges : sequence of (int, int), optional
        Intersecting region pairs (Eq. 4); computed by LP overlap tests if omitted.
    solver, solver_options :
        CVXPY solver name (default Clarabel) and its options.
    rng : int, Generator or None
        Seed or generator of the rounding. ``None`` (default) is the fixed seed 0 (Drake's ``rounding_seed``),
        so repeated calls give the same answer.
    checker : CollisionChecker, optional
        When given, the trajectory is checked densely (:func:`gcsbridge.verification.verify_trajectory`:
        ``edges_free`` between points at most ``min(checker.resolution, 1/256)`` apart, endpoints included); a
        trajectory that collides gets status ``IN_COLLISION`` (trajectory kept) and ``verification`` says
        where.

    Returns
    -------
    GcsTrajoptResult

    Examples
    --------
    >>> from gcsbridge import HPolyhedron
    >>> regions = [HPolyhedron.from_box([0, 0], [2, 1]), HPolyhedron.from_box([1, 0], [3, 3])]
    >>> opts = GcsTrajoptOptions(order=1, time_weight=0)
    >>> res = solve_gcs_trajopt(regions, [0.5, 0.5], [2.5, 2.5], options=opts)
    >>> res.status.name, res.region_path, round(res.cost, 4)
    ('SUCCESS', (0, 1), 2.8284)
    """
    if checker is not None:
        require_edges_free(checker, "solve_gcs_trajopt")
    opt = GcsTrajectoryOptimizer(regions, edges=edges, options=options, solver=solver,
                                 solver_options=solver_options)
    res = opt.solve(q_start, q_goal, goals=goals, rng=rng)
    res = dataclasses.replace(res, build_seconds=res.build_seconds + opt.setup_seconds)
    if checker is not None and res.trajectory is not None:
        ver = verify_trajectory(res.trajectory, checker, regions=opt.regions)
        res = dataclasses.replace(res, verification=ver, **({} if ver.success else {
            "status": GcsTrajoptStatus.IN_COLLISION, "message": ver.summary()}))
    return res
