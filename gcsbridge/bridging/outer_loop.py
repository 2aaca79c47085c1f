"""GCS-Bridging (Algorithm 1, Section III): repair a disconnected map of convex regions.

Build the overlap graph of the regions, find its connected components, rank the region pairs of different
components by distance (with their closest witness points), and try the pairs in that order: bridge the witness
points with a local RRT-Connect (Algorithm 2), a straight line, or a straight line first and RRT-Connect second;
inflate regions along the bridge in binary midpoint order (Algorithm 3) until the two regions connect; a pair that
fails is never tried again. Stop when the map has one component (or, optionally, as soon as start and goal are
connected), when no untried pair is left, or when the budget is spent.

=======================================================  =========================================================
Algorithm 1                                              here
=======================================================  =========================================================
line 1  input ``R``, ``Q_min``, ``Q_max``                 ``regions``, ``checker.lower``, ``checker.upper``
line 2  ``FailedPairs <- {}``                             ``failed`` in :func:`gcs_bridging`
line 3  ``G <- BuildConnectivityGraph(R)``                :class:`gcsbridge.graph.RegionGraph` (LP per pair)
line 4  ``V <- ConnectedComponents(G)``                   :meth:`RegionGraph.components`
lines 5-6  ``|V| = 1`` -> return                          status ``ALREADY_CONNECTED``
line 8  ``L <- RankCrossComponentPairs``                  :meth:`RegionGraph.rank_cross_component_pairs`
line 9  ``for (R_a, R_b, q_a, q_b) in L``                 the pair loop, :func:`attempt_pair`
line 10  ``P <- LocalRRTC | DirectLine & LocalRRTC``      :func:`bridge_witness_points` (strategies)
lines 11-13  ``P = {}`` -> FailedPairs                    outcome ``NO_PATH``
line 15  ``(R_P, Connected) <- BinaryInflation``          :func:`gcsbridge.bridging.binary_inflation`
lines 17-21  commit, record, update ``G`` and ``V``      ``graph = bi.graph`` (incremental), then re-rank
line 23  not connected -> FailedPairs                     outcome ``INFLATION_FAILED``
line 26  return ``R``                                     :class:`GcsBridgingResult`
=======================================================  =========================================================
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import time
from typing import Any, Callable, Sequence

import numpy as np

from .. import _repr
from ..errors import InvalidInputError
from ..graph import CandidatePair, RegionGraph
from ..iris.base import InflationResult
from ..sets import HPolyhedron, as_region_list
from ..typing import RngLike, as_config, as_rng
from .inflation import (
    BinaryInflationOptions,
    BinaryInflationResult,
    BinaryInflationStatus,
    binary_inflation,
)
from .connect import LocalRRTCOptions, direct_line, hybrid, local_rrtc, validate_witness_points
from .parallel import ExecutorLike, resolve_executor

__all__ = [
    "BridgingEvent",
    "BridgingStatus",
    "GcsBridgingOptions",
    "GcsBridgingResult",
    "IterationCounts",
    "PairAttempt",
    "PairOutcome",
    "STRATEGIES",
    "TimeSplit",
    "bridge_witness_points",
    "gcs_bridging",
    "verify_bridge_path",
]

log = logging.getLogger(__name__)
stage_log = logging.getLogger("gcsbridge.bridge")
"""The bridging stage's logger (INFO: start, one heartbeat per pair and per inflation batch, end)."""

STRATEGIES = ("rrtc", "direct_line", "hybrid")
"""Bridge strategies of Algorithm 1, line 10 (Sections III.A–B): LocalRRTC, DirectLine, DirectLine & LocalRRTC."""


# ------------------------------------------------------------------------------------------------ options
@dataclasses.dataclass(frozen=True, kw_only=True)
class GcsBridgingOptions:
    """Options of :func:`gcs_bridging` (Algorithm 1), nesting those of Algorithms 2 and 3.

    Attributes
    ----------
    local_rrtc : LocalRRTCOptions
        Options of LocalRRTC (Algorithm 2) and of the witness-point repair (Eq. 6), also used by ``"hybrid"``.
    binary_inflation : BinaryInflationOptions
        Options of BinaryInflation (Algorithm 3), e.g. ``batch_size`` (8 in the paper).
    stop_when_start_goal_connected : bool
        Stop as soon as the regions containing ``start`` and ``goal`` are connected (needs ``start`` and ``goal``),
        instead of continuing until the map has one component.
    max_iterations : int or None
        Budget on outer-loop iterations ``O`` (pairs attempted); ``None``: no limit.
    max_time : float or None
        Wall-clock budget (s), checked before each pair (a pair in progress is finished); ``None``: no limit.
    max_ranked_pairs : int or None
        Rank at most this many candidate pairs at a time (``max_pairs`` of ``rank_cross_component_pairs``); when
        they all fail the next ones are ranked. ``None``: all pairs.
    verify_paths : bool
        Re-check every bridge path before inflation: end points in ``R_a`` / ``R_b`` and every segment densely
        collision-checked at ``path_check_step``. A path that fails is rejected (outcome ``PATH_REJECTED``).
    path_check_step : float or None
        Step of that dense check (configuration units); ``None``: the checker's ``resolution``.
    """

    local_rrtc: LocalRRTCOptions = dataclasses.field(default_factory=LocalRRTCOptions)
    binary_inflation: BinaryInflationOptions = dataclasses.field(default_factory=BinaryInflationOptions)
    stop_when_start_goal_connected: bool = False
    max_iterations: int | None = None
    max_time: float | None = None
    max_ranked_pairs: int | None = None
    verify_paths: bool = True
    path_check_step: float | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.local_rrtc, LocalRRTCOptions):
            raise InvalidInputError(f"GcsBridgingOptions.local_rrtc must be LocalRRTCOptions, "
                                    f"got {type(self.local_rrtc)!r}")
        if not isinstance(self.binary_inflation, BinaryInflationOptions):
            raise InvalidInputError(f"GcsBridgingOptions.binary_inflation must be BinaryInflationOptions, "
                                    f"got {type(self.binary_inflation)!r}")
        for name in ("max_iterations", "max_ranked_pairs"):
            v = getattr(self, name)
            if v is not None and (isinstance(v, bool) or int(v) != v or v < 1):
                raise InvalidInputError(f"GcsBridgingOptions.{name} must be a positive integer or None, got {v!r}")
        if self.max_time is not None and not (self.max_time > 0):
            raise InvalidInputError(f"GcsBridgingOptions.max_time must be > 0 s or None, got {self.max_time!r}")
        if self.path_check_step is not None and not (np.isfinite(self.path_check_step) and self.path_check_step > 0):
            raise InvalidInputError(f"GcsBridgingOptions.path_check_step must be positive or None, "
                                    f"got {self.path_check_step!r}")


# ------------------------------------------------------------------------------------------------ results
class BridgingStatus(enum.Enum):
    """Why :func:`gcs_bridging` stopped."""

    CONNECTED = "connected"
    """The map has one connected component."""
    START_GOAL_CONNECTED = "start_goal_connected"
    """``stop_when_start_goal_connected``: start and goal became connected (the map may have more components)."""
    NO_UNTRIED_PAIRS = "no_untried_pairs"
    """Every cross-component pair was tried and failed (``FailedPairs`` holds them all)."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """``max_iterations`` or ``max_time`` was reached."""
    INTERRUPTED = "interrupted"
    """``on_interrupt="return"``: Ctrl-C (KeyboardInterrupt) stopped the pair loop; the result holds the map as
    committed so far (the pair in progress is dropped)."""
    ALREADY_CONNECTED = "already_connected"
    """Nothing to do: one component from the start (Algorithm 1, lines 5–6), or start and goal already connected
    with ``stop_when_start_goal_connected``."""


class PairOutcome(enum.Enum):
    """What happened to one candidate pair."""

    BRIDGED = "bridged"
    """Algorithm 1, lines 17–21: the pair was connected and the chain committed."""
    NO_PATH = "no_path"
    """Lines 11–13: no bridge path (witness points invalid, or no collision-free line / RRT path)."""
    PATH_REJECTED = "path_rejected"
    """The bridge path failed :func:`verify_bridge_path` (treated like ``NO_PATH``)."""
    INFLATION_FAILED = "inflation_failed"
    """Line 23: BinaryInflation did not connect the pair; nothing committed."""


@dataclasses.dataclass(frozen=True)
class IterationCounts:
    """The paper's iteration counts ``[O, R, I]`` (Table I, column 5).

    Attributes
    ----------
    outer : int
        ``O``: outer-loop iterations of Algorithm 1 = candidate pairs attempted.
    rrt : int
        ``R``: RRT-Connect calls (every restart and every margin doubling of Algorithm 2 counts; a DirectLine
        bridge counts 0).
    inflation : int
        ``I``: inflation iterations = parallel batches of Algorithm 3 (each inflating up to ``batch_size``
        regions). Individual inflations are ``GcsBridgingResult.num_inflations``.
    """

    outer: int = 0
    rrt: int = 0
    inflation: int = 0

    def as_list(self) -> list[int]:
        """``[O, R, I]``."""
        return [self.outer, self.rrt, self.inflation]

    def __repr__(self) -> str:
        return f"IterationCounts(O={self.outer}, R={self.rrt}, I={self.inflation})"

    def summary(self) -> str:
        """One line: ``[O, R, I] = [...]``."""
        return f"[O, R, I] = {self.as_list()} (pairs tried, RRT-Connect calls, inflation batches)"


@dataclasses.dataclass(frozen=True)
class TimeSplit:
    """The paper's time split ``R + I + C`` (Table I, column 6), in seconds.

    Attributes
    ----------
    rrt : float
        ``R``: time in bridge planning (LocalRRTC / DirectLine / hybrid, witness repair included).
    inflation : float
        ``I``: time in ``ParallelInflation`` (Algorithm 3, line 4).
    connectivity : float
        ``C``: time in connectivity work: building the initial overlap graph (line 3), ranking pairs with their
        witness-point QPs (line 8), and the incremental overlap updates and checks of Algorithm 3 (lines 5–8).
    total : float
        Wall time of the whole call (the small remainder is bookkeeping and path verification).
    """

    rrt: float = 0.0
    inflation: float = 0.0
    connectivity: float = 0.0
    total: float = 0.0

    def as_tuple(self) -> tuple[float, float, float]:
        """``(R, I, C)``."""
        return (self.rrt, self.inflation, self.connectivity)

    @property
    def other(self) -> float:
        """``total - (R + I + C)``."""
        return self.total - (self.rrt + self.inflation + self.connectivity)

    def __repr__(self) -> str:
        s = _repr.seconds
        return (f"TimeSplit(rrt={s(self.rrt)}, inflation={s(self.inflation)}, connectivity={s(self.connectivity)}, "
                f"total={s(self.total)})")

    def summary(self) -> str:
        """One line: ``R + I + C (+ other) = total``, rounded."""
        s = _repr.seconds
        return (f"R + I + C = {s(self.rrt)} + {s(self.inflation)} + {s(self.connectivity)} "
                f"(+ {s(self.other)} other) = {s(self.total)}")


@dataclasses.dataclass(frozen=True)
class PairAttempt:
    """One outer-loop iteration of Algorithm 1 (one candidate pair).

    Attributes
    ----------
    iteration : int
        1-based outer iteration number.
    pair : tuple of int
        Region ids ``(a, b)``, ``a < b``, in the graph at that time.
    distance : float
        Distance between the two regions (length of the witness segment).
    q_a, q_b : numpy.ndarray
        The witness points.
    method : str
        How the bridge was found: ``"local_rrtc"`` or ``"direct_line"`` (for the hybrid strategy whichever of the
        two produced the result).
    outcome : PairOutcome
    seconds : float
        Wall time of the attempt (s).
    seconds_bridge, seconds_inflation, seconds_connectivity : float
        Its R, I and C parts (s).
    num_rrt_calls, num_inflations, num_batches : int
        Its R count, individual inflations, and I count.
    added_ids : tuple of int
        Ids of the regions it committed (empty unless bridged).
    path : numpy.ndarray or None
        The bridge path (before resampling).
    inflation : BinaryInflationResult or None
        Algorithm 3's result (its ``graph`` dropped to save memory).
    num_components : int
        Number of connected components of the map after this attempt.
    detail : str
        A short human-readable reason.
    """

    iteration: int
    pair: tuple[int, int]
    distance: float
    q_a: np.ndarray
    q_b: np.ndarray
    method: str
    outcome: PairOutcome
    seconds: float
    seconds_bridge: float
    seconds_inflation: float
    seconds_connectivity: float
    num_rrt_calls: int
    num_inflations: int
    num_batches: int
    added_ids: tuple[int, ...]
    path: np.ndarray | None
    inflation: BinaryInflationResult | None
    num_components: int = 0
    detail: str = ""

    def __repr__(self) -> str:
        added = f", +{len(self.added_ids)} regions" if self.added_ids else ""
        return (f"PairAttempt(#{self.iteration} pair {self.pair}, distance {self.distance:.4g}, {self.method} -> "
                f"{self.outcome.name}{added}, {_repr.seconds(self.seconds)}, {self.num_components} components)")

    def summary(self) -> str:
        """One line (the repr plus the detail)."""
        return repr(self)[len("PairAttempt("):-1] + (f": {self.detail}" if self.detail else "")


@dataclasses.dataclass(frozen=True)
class GcsBridgingResult:
    """Result of :func:`gcs_bridging`.

    Attributes
    ----------
    status : BridgingStatus
    strategy : str
    regions : tuple of HPolyhedron
        Final map ``R`` (input regions first, in input order, then the added ones in commit order).
    seeds : tuple of numpy.ndarray
        Seed of each final region (input seeds, or Chebyshev centres where none was given; path points for the
        added regions).
    region_ids : tuple of int
        Graph id of each final region (input region ``k`` has id ``k``).
    graph : RegionGraph
        The final overlap graph (every edge LP-verified).
    added_ids : tuple of int
    added_regions : tuple of HPolyhedron
    added_inflations : tuple of InflationResult
        The inflator's results for the added regions (with certificates), aligned with ``added_regions``.
    components_before, components_after : tuple of frozenset of int
    pair_log : tuple of PairAttempt
    failed_pairs : tuple of tuple of int
        ``FailedPairs`` at the end.
    iterations : IterationCounts
        ``[O, R, I]``.
    times : TimeSplit
        ``R + I + C`` and the total.
    num_inflations : int
        Individual inflator calls.
    start_goal_connected : bool or None
        Whether start and goal are connected at the end (``None`` when they were not given).
    options : dict
        ``dataclasses.asdict`` of the options used (plus ``strategy``).
    """

    status: BridgingStatus
    strategy: str
    regions: tuple[HPolyhedron, ...]
    seeds: tuple[np.ndarray, ...]
    region_ids: tuple[int, ...]
    graph: RegionGraph
    added_ids: tuple[int, ...]
    added_regions: tuple[HPolyhedron, ...]
    added_inflations: tuple[InflationResult, ...]
    components_before: tuple[frozenset, ...]
    components_after: tuple[frozenset, ...]
    pair_log: tuple[PairAttempt, ...]
    failed_pairs: tuple[tuple[int, int], ...]
    iterations: IterationCounts
    times: TimeSplit
    num_inflations: int
    start_goal_connected: bool | None
    options: dict

    @property
    def num_regions_before(self) -> int:
        """``N_R^init``."""
        return len(self.regions) - len(self.added_regions)

    @property
    def num_regions_after(self) -> int:
        """``N_R^final``."""
        return len(self.regions)

    @property
    def num_added(self) -> int:
        """``Delta N_R`` (Table II)."""
        return len(self.added_regions)

    @property
    def num_components_before(self) -> int:
        """``N_V^init``."""
        return len(self.components_before)

    @property
    def num_components_after(self) -> int:
        """``N_V^final``."""
        return len(self.components_after)

    @property
    def success(self) -> bool:
        """Start and goal connected when they were given; otherwise the map is one component."""
        if self.start_goal_connected is not None:
            return bool(self.start_goal_connected)
        return self.num_components_after == 1

    # ------------------------------------------------------------------ display
    def _outcome_counts(self) -> str:
        counts: dict[str, int] = {}
        for p in self.pair_log:
            counts[p.outcome.value] = counts.get(p.outcome.value, 0) + 1
        return ", ".join(f"{k} {v}" for k, v in counts.items())

    def __repr__(self) -> str:
        oc = self._outcome_counts()
        return (f"GcsBridgingResult(status={self.status.name}, strategy={self.strategy!r}, regions "
                f"{self.num_regions_before} -> {self.num_regions_after} (+{self.num_added}), components "
                f"{self.num_components_before} -> {self.num_components_after}, start_goal_connected="
                f"{self.start_goal_connected}, pairs {len(self.pair_log)}{f' ({oc})' if oc else ''}, "
                f"[O, R, I]={self.iterations.as_list()}, total {_repr.seconds(self.times.total)})")

    def summary(self, max_pairs: int = 10) -> str:
        """A few lines: status, counts, ``[O, R, I]``, the time split and the first ``max_pairs`` pair attempts."""
        lines = [
            f"GCS-Bridging ({self.strategy}): {self.status.name}"
            + ("" if self.start_goal_connected is None else f", start-goal connected: {self.start_goal_connected}"),
            f"  regions: {self.num_regions_before} -> {self.num_regions_after} (+{self.num_added}); components: "
            f"{self.num_components_before} -> {self.num_components_after}; inflations: {self.num_inflations}",
            f"  {self.iterations.summary()}",
            f"  time: {self.times.summary()}",
        ]
        if self.pair_log:
            lines.append(f"  pairs tried: {len(self.pair_log)} ({self._outcome_counts()}); failed pairs: "
                         f"{len(self.failed_pairs)}")
            for p in self.pair_log[:max_pairs]:
                lines.append(f"    {p.summary()}"[:150])
            if len(self.pair_log) > max_pairs:
                lines.append(f"    ... {len(self.pair_log) - max_pairs} more")
        return "\n".join(lines)

    def plot(self, ax=None, *, dims=(0, 1)):
        """Draw the result (matplotlib; imports :mod:`gcsbridge.viz`).

        2-D and 3-D maps: the final regions coloured by component, the added regions highlighted, and the bridge
        paths and witness pairs of the bridged pairs. Higher dimensions: the pair log (components after each
        attempt, coloured by outcome). Returns the axes.
        """
        from ..viz import plots

        dim = self.graph.dim
        if dim <= 3:
            ax = plots.plot_regions(self.graph, ax, dims=dims, highlight=self.added_ids)
            for p in self.pair_log:
                if p.outcome is PairOutcome.BRIDGED and p.path is not None:
                    plots.plot_bridge(ax, witness_pairs=[(p.q_a, p.q_b)], path=p.path, dims=dims)
            ax.set_title(f"{self.strategy}: {self.status.name}, +{self.num_added} regions, "
                         f"{self.num_components_before} -> {self.num_components_after} components")
            return ax
        return plots.plot_pair_log(self, ax)


@dataclasses.dataclass(frozen=True)
class BridgingEvent:
    """A progress event sent to ``callback``.

    ``kind`` is one of ``"start"`` (``data``: components), ``"ranked"`` (candidate pairs), ``"pair_start"``
    (the pair), ``"bridge_path"`` (the path or ``None``), ``"inflation_batch"`` (a
    :class:`~gcsbridge.bridging.inflation.BatchEvent`), ``"pair_done"`` (the :class:`PairAttempt`) and
    ``"finish"`` (the status).
    """

    kind: str
    iteration: int
    data: Any = None

    __repr__ = _repr.dataclass_repr


# ------------------------------------------------------------------------------------------------ line 10
@dataclasses.dataclass(frozen=True)
class _Bridge:
    path: np.ndarray | None
    method: str
    num_rrt_calls: int
    detail: str


def bridge_witness_points(
    strategy: str,
    q_a: np.ndarray,
    q_b: np.ndarray,
    R_a: HPolyhedron,
    R_b: HPolyhedron,
    checker: Any,
    *,
    seeds: tuple[np.ndarray, np.ndarray],
    options: LocalRRTCOptions,
    rng: np.random.Generator,
) -> _Bridge:
    """Algorithm 1, line 10: ``P <- LocalRRTC(q_a, q_b, R_a, R_b)`` or ``DirectLine & LocalRRTC(...)``.

    ``"rrtc"`` runs :func:`~gcsbridge.bridging.connect.local_rrtc` (Algorithm 2); ``"direct_line"`` validates
    (and if needed repairs, Eq. 6) the witness points with
    :func:`~gcsbridge.bridging.connect.validate_witness_points` and runs
    :func:`~gcsbridge.bridging.connect.direct_line` (Section III.B) between them at LocalRRTC's dense-check
    step; ``"hybrid"`` runs :func:`~gcsbridge.bridging.connect.hybrid` (DirectLine first, LocalRRTC if the line
    collides). The witness points are first clipped to the joint limits (a QP solution may leave them by the
    solver's tolerance).
    """
    lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    q_a = np.clip(np.asarray(q_a, float), lo, hi)
    q_b = np.clip(np.asarray(q_b, float), lo, hi)
    if strategy == "rrtc":
        out = local_rrtc(q_a, q_b, R_a, R_b, checker, seeds=seeds, options=options, rng=rng)
    elif strategy == "direct_line":
        wv = validate_witness_points(q_a, q_b, R_a, R_b, seeds[0], seeds[1], checker, options=options)
        if not wv.ok:
            return _Bridge(None, "direct_line", 0, f"witness_invalid ({wv.status.value})")
        step = options.dense_step
        if step is None:
            res = options.rrt.resolution if options.rrt.resolution is not None else float(checker.resolution)
            step = 0.5 * float(res)
        out = direct_line(wv.q_a, wv.q_b, checker, step, waypoint_spacing=options.waypoint_spacing)
    elif strategy == "hybrid":
        out = hybrid(q_a, q_b, R_a, R_b, checker, seeds=seeds, options=options, rng=rng)
    else:  # pragma: no cover - validated by gcs_bridging
        raise InvalidInputError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
    path = None if out.path is None else np.asarray(out.path, dtype=float)
    return _Bridge(path, str(out.method), int(out.stats.rrt_calls), str(out.status.value))


def verify_bridge_path(path: np.ndarray, R_a: HPolyhedron, R_b: HPolyhedron, checker: Any, *,
                       step: float | None = None, tol: float = 1e-6) -> str:
    """Safety check of a bridge path (end of Section III): ``""`` if valid, else the reason.

    The path must be a finite ``(k, dim)`` array with ``k >= 2`` (or 1), start in ``R_a``, end in ``R_b``, and
    every segment must be collision-free under a dense check at ``step`` (``checker.edges_free``).
    """
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[0] < 1 or P.shape[1] != R_a.ambient_dimension or not np.all(np.isfinite(P)):
        return f"malformed path of shape {P.shape}"
    if not R_a.contains(P[0], tol=tol):
        return "path does not start in R_a"
    if not R_b.contains(P[-1], tol=tol):
        return "path does not end in R_b"
    if P.shape[0] == 1:
        return "" if bool(checker.is_free(P[0])) else "path point in collision"
    if not bool(np.all(checker.edges_free(P[:-1], P[1:], step))):
        return "a path segment is in collision (dense check)"
    return ""


# ------------------------------------------------------------------------------------------------ helpers
def _validate_regions(regions: Any) -> tuple[list[HPolyhedron], int]:
    regions = as_region_list(regions, "gcs_bridging")
    return regions, regions[0].ambient_dimension


def _region_seeds(regions: list[HPolyhedron], seeds: Any, dim: int) -> list[np.ndarray]:
    if seeds is None:
        out = []
        for R in regions:
            c, _ = R.chebyshev_center()
            out.append(np.asarray(c, dtype=float))
        return out
    seeds = list(seeds)
    if len(seeds) != len(regions):
        raise InvalidInputError(f"gcs_bridging: {len(seeds)} seeds for {len(regions)} regions; they must match")
    out = []
    for k, (s, R) in enumerate(zip(seeds, regions)):
        if s is None:
            c, _ = R.chebyshev_center()
            out.append(np.asarray(c, dtype=float))
        else:
            out.append(as_config(s, dim=dim, name=f"seeds[{k}]"))
    return out


def _sg_connected(graph: RegionGraph, start_ids: list[int], goal_ids: list[int]) -> bool:
    return any(graph.connected(i, j) for i in start_ids for j in goal_ids)


def _containing(graph: RegionGraph, q: np.ndarray, tol: float) -> list[int]:
    return list(graph.regions_containing(q, tol=tol))


# ------------------------------------------------------------------------------------------------ Algorithm 1
def gcs_bridging(
    regions: Sequence[HPolyhedron] | RegionGraph,
    checker: Any,
    inflator: Any,
    *,
    seeds: Sequence[Any] | None = None,
    strategy: str = "rrtc",
    options: GcsBridgingOptions | None = None,
    executor: ExecutorLike = None,
    rng: RngLike = None,
    callback: Callable[[BridgingEvent], None] | None = None,
    start=None,
    goal=None,
    domain: HPolyhedron | None = None,
    on_interrupt: str = "raise",
) -> GcsBridgingResult:
    """GCS-Bridging (Algorithm 1): add regions until the map is connected (or start and goal are).

    Parameters
    ----------
    regions : sequence of HPolyhedron or RegionGraph
        The initial map ``R`` (Eq. 1), all of one dimension. A :class:`RegionGraph` is copied, never modified.
        The input is never modified.
    checker : CollisionChecker
        Its ``dim`` must equal the regions' dimension; ``lower`` / ``upper`` are ``Q_min`` / ``Q_max``.
    inflator : RegionInflator
        Generator of the new regions (Algorithm 3, line 4).
    seeds : sequence of array_like, optional
        Seed ``s_i`` of each region, used to repair witness points (Eq. 6). Default: Chebyshev centres.
    strategy : {"rrtc", "direct_line", "hybrid"}
        Line 10: LocalRRTC (Algorithm 2), DirectLine (Section III.B), or DirectLine then LocalRRTC.
    options : GcsBridgingOptions, optional
    executor : None, "serial", "process", InflationPool or concurrent.futures.Executor
        How inflation batches run (see :mod:`gcsbridge.bridging.parallel`). ``None`` creates one process pool
        sized to the machine (started at the first inflation, shut down at the end). Its workers start with
        ``multiprocessing``'s ``"spawn"`` method, so a script that uses it must guard its entry point with
        ``if __name__ == "__main__":``; use ``"serial"`` in notebooks and for tiny problems.
    rng : int, Generator or None
        Randomness; one stream is spawned per pair attempt (split into a bridge and an inflation stream).
    callback : callable, optional
        Receives :class:`BridgingEvent` progress events.
    start, goal : array_like, optional
        ``q_s`` and ``q_g``; each must lie in some region. Needed for ``stop_when_start_goal_connected``; when
        given, ``result.start_goal_connected`` and ``result.success`` refer to them.
    domain : HPolyhedron, optional
        Inflation domain; default the box ``[checker.lower, checker.upper]``.
    on_interrupt : {"raise", "return"}
        What Ctrl-C (``KeyboardInterrupt``) during the pair loop does: re-raise (default), or return the result so
        far with status ``INTERRUPTED`` (what :func:`gcsbridge.api.plan` uses).

    Progress is logged on the ``gcsbridge.bridge`` logger at INFO: the start, one heartbeat per pair attempt
    (pairs tried, regions added, current component count, elapsed / ``max_time``) and per inflation batch, the end.

    Returns
    -------
    GcsBridgingResult

    Raises
    ------
    InvalidInputError
        Regions empty / not polytopes / of mixed dimension; checker dimension differs; seeds of the wrong number
        or shape; unknown strategy; start or goal outside every region; ``stop_when_start_goal_connected``
        without start and goal.
    ParallelInflationError
        If an inflation raised; the inputs are unchanged (nothing is ever written into them).
    """
    t_begin = time.perf_counter()
    options = GcsBridgingOptions() if options is None else options
    if not isinstance(options, GcsBridgingOptions):
        raise InvalidInputError(f"gcs_bridging: options must be GcsBridgingOptions, got {type(options)!r}")
    if strategy not in STRATEGIES:
        raise InvalidInputError(f"gcs_bridging: strategy must be one of {STRATEGIES}, got {strategy!r}")
    if on_interrupt not in ("raise", "return"):
        raise InvalidInputError(f"gcs_bridging: on_interrupt must be 'raise' or 'return', got {on_interrupt!r}")

    # ---- line 1: inputs
    t0 = time.perf_counter()
    if isinstance(regions, RegionGraph):
        if seeds is not None:
            raise InvalidInputError("gcs_bridging: pass seeds inside the RegionGraph, not as seeds=")
        in_ids = regions.ids()
        if not in_ids:
            raise InvalidInputError("gcs_bridging: the RegionGraph is empty")
        region_list, dim = _validate_regions([regions.region(i) for i in in_ids])
        graph = regions.copy()  # regions without a seed use their Chebyshev centre in Eq. (6)
    else:
        region_list, dim = _validate_regions(regions)
        seed_list = _region_seeds(region_list, seeds, dim)
        graph = None
    cdim = getattr(checker, "dim", None)
    if cdim is None or int(cdim) != dim:
        raise InvalidInputError(f"gcs_bridging: the checker has dimension {cdim}, the regions have dimension {dim}")
    dom = HPolyhedron.from_box(checker.lower, checker.upper) if domain is None else domain
    if not isinstance(dom, HPolyhedron) or dom.ambient_dimension != dim:
        raise InvalidInputError(f"gcs_bridging: domain must be an HPolyhedron of dimension {dim}")
    if (start is None) != (goal is None):
        raise InvalidInputError("gcs_bridging: give both start and goal, or neither")
    if options.stop_when_start_goal_connected and start is None:
        raise InvalidInputError("gcs_bridging: stop_when_start_goal_connected needs start= and goal=")
    q_s = as_config(start, dim=dim, name="start") if start is not None else None
    q_g = as_config(goal, dim=dim, name="goal") if goal is not None else None
    gen = as_rng(rng)
    sg_tol = options.binary_inflation.endpoint_tolerance

    # ---- lines 2-4: FailedPairs, G, V
    if graph is None:
        graph = RegionGraph(region_list, seed_list)  # line 3: BuildConnectivityGraph (one LP per candidate pair)
    input_ids = tuple(graph.ids())
    start_ids: list[int] = []
    goal_ids: list[int] = []
    if q_s is not None:
        start_ids = _containing(graph, q_s, sg_tol)
        goal_ids = _containing(graph, q_g, sg_tol)
        if not start_ids:
            raise InvalidInputError("gcs_bridging: start is not inside any region")
        if not goal_ids:
            raise InvalidInputError("gcs_bridging: goal is not inside any region")
    components_before = tuple(graph.components())  # line 4
    t_con = time.perf_counter() - t0
    t_rrt = t_inf = 0.0
    failed: set[tuple[int, int]] = set()  # line 2
    log_entries: list[PairAttempt] = []
    added: list[tuple[int, InflationResult]] = []
    O = R = I = 0
    num_inflations = 0

    budget_text = "no time limit" if options.max_time is None else f"budget {options.max_time:.0f} s"

    def emit(kind: str, data: Any = None) -> None:
        if kind == "pair_done":
            stage_log.info("pair %d %s: %s; %d pairs tried, +%d regions, %d components, %.0f s (%s)", O, data.pair,
                           data.outcome.value, O, len(added), data.num_components,
                           time.perf_counter() - t_begin, budget_text)
        elif kind == "inflation_batch":
            stage_log.info("pair %d: inflation batch %d, %d new regions%s; %.0f s (%s)", O, data.batch,
                           data.num_new_regions, ", connected" if data.connected else "",
                           time.perf_counter() - t_begin, budget_text)
        elif kind == "pair_start":
            stage_log.debug("pair %d %s: distance %.3g", O, (data.i, data.j), data.distance)
        if callback is not None:
            callback(BridgingEvent(kind, O, data))

    stage_log.info("GCS-Bridging (%s): %d regions, %d components; %s", strategy, len(graph), len(components_before),
                   budget_text)

    emit("start", components_before)

    def budget_spent() -> bool:
        if options.max_iterations is not None and O >= options.max_iterations:
            return True
        if options.max_time is not None and time.perf_counter() - t_begin >= options.max_time:
            return True
        return False

    def sg_now() -> bool | None:
        return None if q_s is None else _sg_connected(graph, start_ids, goal_ids)

    runner, owned = resolve_executor(executor, inflator)
    status: BridgingStatus
    try:
        if graph.num_components == 1 or (options.stop_when_start_goal_connected and sg_now()):
            status = BridgingStatus.ALREADY_CONNECTED  # lines 5-6
        else:
            try:
                while True:
                    if graph.num_components == 1:
                        status = BridgingStatus.CONNECTED
                        break
                    if options.stop_when_start_goal_connected and sg_now():
                        status = BridgingStatus.START_GOAL_CONNECTED
                        break
                    if budget_spent():
                        status = BridgingStatus.BUDGET_EXHAUSTED
                        break
                    # line 8: L <- RankCrossComponentPairs(R, V, FailedPairs)
                    t0 = time.perf_counter()
                    ranked = graph.rank_cross_component_pairs(sorted(failed), max_pairs=options.max_ranked_pairs)
                    t_con += time.perf_counter() - t0
                    emit("ranked", ranked)
                    if not ranked:
                        status = BridgingStatus.NO_UNTRIED_PAIRS
                        break
                    out_of_budget = False
                    for cand in ranked:  # line 9
                        if budget_spent():
                            out_of_budget = True
                            break
                        O += 1
                        attempt, new_graph = _attempt_pair(
                            cand, graph, checker, inflator, strategy=strategy, options=options, runner=runner,
                            domain=dom, rng=gen.spawn(1)[0], iteration=O, emit=emit)
                        R += attempt.num_rrt_calls
                        I += attempt.num_batches
                        num_inflations += attempt.num_inflations
                        t_rrt += attempt.seconds_bridge
                        t_inf += attempt.seconds_inflation
                        t_con += attempt.seconds_connectivity
                        if attempt.outcome is PairOutcome.BRIDGED:  # lines 17-21
                            assert new_graph is not None and attempt.inflation is not None
                            graph = new_graph
                            added.extend(zip(attempt.added_ids, attempt.inflation.committed))
                        attempt = dataclasses.replace(attempt, num_components=graph.num_components)
                        log_entries.append(attempt)
                        emit("pair_done", attempt)
                        if attempt.outcome is PairOutcome.BRIDGED:
                            break  # re-rank with the updated components
                        failed.add((min(cand.i, cand.j), max(cand.i, cand.j)))  # lines 12, 23
                    if out_of_budget:
                        status = BridgingStatus.BUDGET_EXHAUSTED
                        break
                    # next round: re-rank after a bridge, or rank the remaining pairs (FailedPairs grew)
            except KeyboardInterrupt:
                if on_interrupt == "raise":
                    raise
                status = BridgingStatus.INTERRUPTED  # the pair in progress is dropped: graph holds commits only
                stage_log.warning("GCS-Bridging interrupted after %d pairs; returning the map so far", O)
    finally:
        if owned:
            runner.shutdown()

    ids = tuple(graph.ids())
    final_regions = tuple(graph.region(i) for i in ids)
    final_seeds = []
    for i in ids:
        s = graph.seed(i)
        final_seeds.append(np.asarray(s, dtype=float) if s is not None else graph.region(i).chebyshev_center()[0])
    opts = dataclasses.asdict(options)
    opts["strategy"] = strategy
    result = GcsBridgingResult(
        status=status,
        strategy=strategy,
        regions=final_regions,
        seeds=tuple(final_seeds),
        region_ids=ids,
        graph=graph,
        added_ids=tuple(i for i, _ in added),
        added_regions=tuple(r.region for _, r in added),
        added_inflations=tuple(r for _, r in added),
        components_before=components_before,
        components_after=tuple(graph.components()),
        pair_log=tuple(log_entries),
        failed_pairs=tuple(sorted(failed)),
        iterations=IterationCounts(O, R, I),
        times=TimeSplit(t_rrt, t_inf, t_con, time.perf_counter() - t_begin),
        num_inflations=num_inflations,
        start_goal_connected=sg_now(),
        options=opts,
    )
    assert set(input_ids) <= set(ids)
    stage_log.info("GCS-Bridging %s: %d pairs tried, +%d regions, %d components, %.1f s", status.value, O,
                   len(added), graph.num_components, result.times.total)
    emit("finish", status)
    return result


def _attempt_pair(
    cand: CandidatePair,
    graph: RegionGraph,
    checker: Any,
    inflator: Any,
    *,
    strategy: str,
    options: GcsBridgingOptions,
    runner: Any,
    domain: HPolyhedron,
    rng: np.random.Generator,
    iteration: int,
    emit: Callable[[str, Any], None],
) -> tuple[PairAttempt, RegionGraph | None]:
    """One iteration of the pair loop (Algorithm 1, lines 9–24). Never modifies ``graph``."""
    t_start = time.perf_counter()
    a, b = int(cand.i), int(cand.j)
    R_a, R_b = graph.region(a), graph.region(b)
    s_a, s_b = graph.seed(a), graph.seed(b)
    s_a = graph.region(a).chebyshev_center()[0] if s_a is None else np.asarray(s_a, float)
    s_b = graph.region(b).chebyshev_center()[0] if s_b is None else np.asarray(s_b, float)
    q_a, q_b = np.asarray(cand.q_i, dtype=float), np.asarray(cand.q_j, dtype=float)
    bridge_rng, inflation_rng = rng.spawn(2)
    emit("pair_start", cand)

    def make(outcome, *, method, path=None, bi=None, t_bridge=0.0, rrt_calls=0, detail="", added_ids=()):
        return PairAttempt(
            iteration=iteration, pair=(a, b), distance=float(cand.distance), q_a=q_a, q_b=q_b, method=method,
            outcome=outcome, seconds=time.perf_counter() - t_start, seconds_bridge=t_bridge,
            seconds_inflation=bi.seconds_inflation if bi is not None else 0.0,
            seconds_connectivity=bi.seconds_connectivity if bi is not None else 0.0,
            num_rrt_calls=rrt_calls, num_inflations=bi.num_inflations if bi is not None else 0,
            num_batches=bi.num_batches if bi is not None else 0, added_ids=tuple(added_ids), path=path,
            inflation=dataclasses.replace(bi, graph=None) if bi is not None else None, detail=detail)

    # line 10: P <- LocalRRTC(q_a, q_b, R_a, R_b) or DirectLine & LocalRRTC
    t0 = time.perf_counter()
    br = bridge_witness_points(strategy, q_a, q_b, R_a, R_b, checker, seeds=(s_a, s_b),
                               options=options.local_rrtc, rng=bridge_rng)
    t_bridge = time.perf_counter() - t0
    emit("bridge_path", br.path)
    if br.path is None:  # lines 11-13
        return make(PairOutcome.NO_PATH, method=br.method, t_bridge=t_bridge, rrt_calls=br.num_rrt_calls,
                    detail=br.detail or "no bridge path"), None
    if options.verify_paths:
        why = verify_bridge_path(br.path, R_a, R_b, checker, step=options.path_check_step,
                                 tol=options.binary_inflation.endpoint_tolerance)
        if why:
            log.warning("gcs_bridging: bridge path for pair (%d, %d) rejected: %s", a, b, why)
            return make(PairOutcome.PATH_REJECTED, method=br.method, path=br.path, t_bridge=t_bridge,
                        rrt_calls=br.num_rrt_calls, detail=why), None
    # line 15: (R_P, Connected) <- BinaryInflation(P, R_a, R_b); line 16: if Connected
    bi = binary_inflation(br.path, a, b, graph, inflator, domain=domain, options=options.binary_inflation,
                          executor=runner, rng=inflation_rng,
                          callback=lambda ev: emit("inflation_batch", ev))
    if bi.status is BinaryInflationStatus.CONNECTED:
        return make(PairOutcome.BRIDGED, method=br.method, path=br.path, bi=bi, t_bridge=t_bridge,
                    rrt_calls=br.num_rrt_calls, added_ids=bi.committed_ids,
                    detail=f"{len(bi.committed_ids)} region(s) committed"), bi.graph
    return make(PairOutcome.INFLATION_FAILED, method=br.method, path=br.path, bi=bi, t_bridge=t_bridge,
                rrt_calls=br.num_rrt_calls, detail=bi.status.value), None
