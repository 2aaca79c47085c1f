"""GCS-Bridging (Algorithm 1, Section III): repair a disconnected map of convex regions.

Build the overlap graph of the regions, find its connected components, rank the region pairs of different
components by distance (with their closest witness points), and try the pairs in that order: bridge the
witness points with a local RRT-Connect (Algorithm 2), a straight line, or a straight line first and
RRT-Connect second; inflate regions along the bridge in binary midpoint order (Algorithm 3) until the two
regions connect; a pair that fails is never tried again. Stop when the map has one component (or, optionally,
as soon as start and goal are connected), when no untried pair is left, or when the budget is spent.

:func:`gcs_bridging` is the driver; its lines follow the pseudocode, each stage a helper below. Line numbers
are those of the paper's ``algorithmic`` listing, which has 26 numbered lines (``end if`` and ``end for``
count; the second half of line 10 is not numbered).

=================================================  ==========================================================
Algorithm 1                                        here
=================================================  ==========================================================
line 1  input ``R``, ``Q_min``, ``Q_max``          :func:`_check_arguments`, :func:`_check_inputs`
                                                   (``Q_min, Q_max`` are ``checker.lower`` / ``upper``)
line 2  ``FailedPairs <- {}``                      :func:`_initial_failed_pairs` (``skip_pairs`` of a resumed
                                                   run, else empty)
line 3  ``G <- BuildConnectivityGraph(R)``         :func:`_build_connectivity_graph` (a
                                                   :class:`~gcsbridge.graph.RegionGraph`, one LP per pair)
line 4  ``V <- ConnectedComponents(G)``            ``RegionGraph.components()``
lines 5-7  ``|V| = 1``: return ``R``               :func:`_stop_test` (status ``ALREADY_CONNECTED``)
line 8  ``L <- RankCrossComponentPairs(...)``      :func:`_rank_cross_component_pairs`
line 9  ``for (R_a, R_b, q_a, q_b) in L``          the loop of :func:`gcs_bridging`; :func:`_unpack_pair`
line 10  ``P <- LocalRRTC`` or                     :func:`_bridge`: :func:`bridge_witness_points`, then
``DirectLine & LocalRRTC``                         :func:`verify_bridge_path`
lines 11-14  ``P = {}``: FailedPairs, continue     outcome ``NO_PATH`` (or ``PATH_REJECTED``)
line 15  ``BinaryInflation(P, R_a, R_b)``          :func:`~gcsbridge.bridging.binary_inflation` (Algorithm 3)
line 16  ``if Connected``                          ``inflation.status is CONNECTED``
line 17  ``R <- R ∪ R_P``                          ``graph = inflation.graph`` (old graph + committed chain)
line 18  record ``(R_a, R_b)`` as bridged          :meth:`_Recorder.pair_done` (outcome ``BRIDGED``)
lines 19-20  rebuild ``G``, ``V``                  incremental: that graph already holds the new edges
line 21  ``continue``                              ``ranked = None``: ``L`` is ranked again (line 8)
lines 22-23  else: FailedPairs                     outcome ``INFLATION_FAILED``
line 25  end of the loop over ``L``                :func:`_stop_test` (``NO_UNTRIED_PAIRS``, other rules)
line 26  return ``R``                              :meth:`_Recorder.result`: a :class:`GcsBridgingResult`
=================================================  ==========================================================

Timing and counts (Table I's ``[O, R, I]`` and ``R + I + C``), the pair log, progress events and log lines
are kept out of the driver, in :class:`_Recorder`.
"""

from __future__ import annotations

import dataclasses
import enum
import logging
from typing import Any, Callable, Iterable, Sequence

import numpy as np

from .. import _repr
from .._timing import StageClock
from .._validation import check_instance, check_options_fields
from ..collision.base import CollisionChecker
from ..errors import InvalidInputError
from ..graph import CandidatePair, RegionGraph
from ..iris.base import InflationResult, RegionInflator
from ..sets import HPolyhedron, as_region_list
from ..typing import RngLike, as_config, as_rng
from .connect import LocalRRTCOptions, direct_line, hybrid, local_rrtc, validate_witness_points
from .inflation import (
    BatchEvent,
    BinaryInflationOptions,
    BinaryInflationResult,
    BinaryInflationStatus,
    binary_inflation,
)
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
"""Bridge strategies of Algorithm 1, line 10 (Sections III.A–B): LocalRRTC, DirectLine, and DirectLine &
LocalRRTC."""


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
        Stop as soon as the regions containing ``start`` and ``goal`` are connected (needs ``start`` and
        ``goal``), instead of continuing until the map has one component.
    max_iterations : int or None
        Budget on outer-loop iterations ``O`` (pairs attempted); ``None``: no limit.
    max_time : float or None
        Wall-clock budget (s), checked before each pair (a pair in progress is finished); ``None``: no limit.
    max_ranked_pairs : int or None
        Rank at most this many candidate pairs at a time (``max_pairs`` of ``rank_cross_component_pairs``);
        when they all fail the next ones are ranked. ``None``: all pairs.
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
        check_instance(self.local_rrtc, "GcsBridgingOptions.local_rrtc", LocalRRTCOptions)
        check_instance(self.binary_inflation, "GcsBridgingOptions.binary_inflation", BinaryInflationOptions)
        check_options_fields(
            self,
            max_iterations=dict(kind=int, min_val=1, optional=True),
            max_time=dict(min_val=0, include_min=False, optional=True, finite=False),  # s; inf: no limit
            max_ranked_pairs=dict(kind=int, min_val=1, optional=True),
            path_check_step=dict(min_val=0, include_min=False, optional=True),
        )


# ------------------------------------------------------------------------------------------------ results
class BridgingStatus(enum.Enum):
    """Why :func:`gcs_bridging` stopped."""

    CONNECTED = "connected"
    """The map has one connected component."""
    START_GOAL_CONNECTED = "start_goal_connected"
    """``stop_when_start_goal_connected``: start and goal became connected (the map may have more
    components)."""
    NO_UNTRIED_PAIRS = "no_untried_pairs"
    """Every cross-component pair was tried and failed (``FailedPairs`` holds them all)."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """``max_iterations`` or ``max_time`` was reached."""
    INTERRUPTED = "interrupted"
    """``on_interrupt="return"``: Ctrl-C (KeyboardInterrupt) stopped the pair loop; the result holds the map
    as committed so far (the pair in progress is dropped)."""
    ALREADY_CONNECTED = "already_connected"
    """Nothing to do: one component from the start (Algorithm 1, lines 5–7), or start and goal already
    connected with ``stop_when_start_goal_connected``."""


class PairOutcome(enum.Enum):
    """What happened to one candidate pair."""

    BRIDGED = "bridged"
    """Algorithm 1, lines 17–21: the pair was connected and the chain committed."""
    NO_PATH = "no_path"
    """Lines 11–14: no bridge path (witness points invalid, or no collision-free line / RRT path)."""
    PATH_REJECTED = "path_rejected"
    """The bridge path failed :func:`verify_bridge_path` (treated like ``NO_PATH``)."""
    INFLATION_FAILED = "inflation_failed"
    """Lines 22–23: BinaryInflation did not connect the pair; nothing committed."""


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
        ``C``: time in connectivity work: building the initial overlap graph (line 3), ranking pairs with
        their witness-point QPs (line 8), and the incremental overlap updates and checks of Algorithm 3
        (lines 5–8).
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
        return (f"TimeSplit(rrt={s(self.rrt)}, inflation={s(self.inflation)}, "
                f"connectivity={s(self.connectivity)}, total={s(self.total)})")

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
        ``d_ab = ||q_a - q_b||``, the distance between the two regions (length of the witness segment).
    q_a, q_b : numpy.ndarray
        The witness points.
    method : str
        How the bridge was found: ``"rrtc"`` or ``"direct_line"`` (for the hybrid strategy whichever of
        the two produced the result).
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
        return (f"PairAttempt(#{self.iteration} pair {self.pair}, distance {self.distance:.4g}, "
                f"{self.method} -> {self.outcome.name}{added}, {_repr.seconds(self.seconds)}, "
                f"{self.num_components} components)")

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
        """A few lines: status, counts, ``[O, R, I]``, the time split and the first ``max_pairs`` pair
        attempts."""
        lines = [
            f"GCS-Bridging ({self.strategy}): {self.status.name}"
            + ("" if self.start_goal_connected is None
               else f", start-goal connected: {self.start_goal_connected}"),
            f"  regions: {self.num_regions_before} -> {self.num_regions_after} (+{self.num_added}); "
            f"components: {self.num_components_before} -> {self.num_components_after}; "
            f"inflations: {self.num_inflations}",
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

        2-D and 3-D maps: the final regions coloured by component, the added regions highlighted, and the
        bridge paths and witness pairs of the bridged pairs. Higher dimensions: the pair log (components after
        each attempt, coloured by outcome). Returns the axes.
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
    ``"finish"`` (the status). ``graph``: for ``"pair_done"``, the map as committed after the attempt (the
    :class:`~gcsbridge.graph.RegionGraph` the next iteration starts from; a run can be checkpointed from it
    pair by pair), else ``None``.
    """

    kind: str
    iteration: int
    data: Any = None
    graph: Any = None

    __repr__ = _repr.dataclass_repr


# ------------------------------------------------------------------------------------------------ line 10
@dataclasses.dataclass(frozen=True)
class _Bridge:
    """A bridge path ``P`` between the witness points (Algorithm 1, line 10), or none.

    ``path`` is ``None`` when no path was found or when :func:`verify_bridge_path` rejected it (then
    ``rejected`` holds it and ``detail`` says why); ``method`` is the planner that produced the result,
    ``num_rrt_calls`` its RRT-Connect calls, ``detail`` its status.
    """

    path: np.ndarray | None
    method: str
    num_rrt_calls: int
    detail: str
    rejected: np.ndarray | None = None


def bridge_witness_points(
    strategy: str,
    q_a: np.ndarray,
    q_b: np.ndarray,
    R_a: HPolyhedron,
    R_b: HPolyhedron,
    checker: CollisionChecker,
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
    step; ``"hybrid"`` runs :func:`~gcsbridge.bridging.connect.hybrid` (DirectLine first, LocalRRTC if the
    line collides). The witness points are first clipped to the joint limits (a QP solution may leave them by
    the solver's tolerance). ``seeds`` are ``(s_a, s_b)`` of Eq. (6).
    """
    q_min, q_max = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    q_a = np.clip(np.asarray(q_a, float), q_min, q_max)
    q_b = np.clip(np.asarray(q_b, float), q_min, q_max)
    if strategy == "rrtc":
        out = local_rrtc(q_a, q_b, R_a, R_b, checker, seeds=seeds, options=options, rng=rng)
    elif strategy == "direct_line":
        witness = validate_witness_points(q_a, q_b, R_a, R_b, seeds[0], seeds[1], checker, options=options)
        if not witness.success:
            return _Bridge(None, "direct_line", 0, f"witness_invalid ({witness.status.value})")
        step = options.dense_step
        if step is None:
            res = options.rrt.resolution if options.rrt.resolution is not None else float(checker.resolution)
            step = 0.5 * float(res)
        out = direct_line(witness.q_a, witness.q_b, checker, step, waypoint_spacing=options.waypoint_spacing)
    elif strategy == "hybrid":
        out = hybrid(q_a, q_b, R_a, R_b, checker, seeds=seeds, options=options, rng=rng)
    else:  # pragma: no cover - validated by gcs_bridging
        raise InvalidInputError(f"strategy must be one of {STRATEGIES}, got {strategy!r}")
    path = None if out.path is None else np.asarray(out.path, dtype=float)
    return _Bridge(path, str(out.method), int(out.stats.rrt_calls), str(out.status.value))


def verify_bridge_path(path: np.ndarray, R_a: HPolyhedron, R_b: HPolyhedron, checker: CollisionChecker, *,
                       step: float | None = None, tol: float = 1e-6) -> str:
    """Safety check of a bridge path (end of Section III): ``""`` if valid, else the reason.

    The path must be a finite ``(K, n)`` array with ``K >= 2`` (or 1), start in ``R_a``, end in ``R_b``, and
    every segment must be collision-free under a dense check at ``step`` (``checker.edges_free``).
    """
    path = np.asarray(path, dtype=float)
    if (path.ndim != 2 or path.shape[0] < 1 or path.shape[1] != R_a.ambient_dimension
            or not np.all(np.isfinite(path))):
        return f"malformed path of shape {path.shape}"
    if not R_a.contains(path[0], tol=tol):
        return "path does not start in R_a"
    if not R_b.contains(path[-1], tol=tol):
        return "path does not end in R_b"
    if path.shape[0] == 1:
        return "" if bool(checker.is_free(path[0])) else "path point in collision"
    if not bool(np.all(checker.edges_free(path[:-1], path[1:], step))):
        return "a path segment is in collision (dense check)"
    return ""


# ------------------------------------------------------------------------------------------------ Algorithm 1
def gcs_bridging(
    regions: Sequence[HPolyhedron] | RegionGraph,
    checker: CollisionChecker,
    inflator: RegionInflator,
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
    skip_pairs: Iterable[tuple[int, int]] = (),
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
        What Ctrl-C (``KeyboardInterrupt``) during the pair loop does: re-raise (default), or return the
        result so far with status ``INTERRUPTED`` (what :func:`gcsbridge.api.plan` uses).
    skip_pairs : iterable of (int, int), optional
        Pairs of region ids that start in ``FailedPairs`` (line 2), so they are never ranked or tried: how a
        run stopped part-way resumes from a saved map (``result.failed_pairs`` of the earlier call; the ids
        are those of ``result.graph``, or positions in ``regions`` when a sequence is given).

    Progress is logged on the ``gcsbridge.bridge`` logger at INFO: the start, one heartbeat per pair attempt
    (pairs tried, regions added, current component count, elapsed / ``max_time``) and per inflation batch, the
    end.

    Returns
    -------
    GcsBridgingResult

    Raises
    ------
    InvalidInputError
        Regions empty / not polytopes / of mixed dimension; checker dimension differs; seeds of the wrong
        number or shape; unknown strategy; start or goal outside every region;
        ``stop_when_start_goal_connected`` without start and goal.
    ParallelInflationError
        If an inflation raised; the inputs are unchanged (nothing is ever written into them).
    """
    clock = StageClock()  # wall time since the call (the budget) and Table I's R + I + C
    options = _check_arguments(options, strategy, on_interrupt)  # line 1 (the call's own arguments)
    with clock("connectivity"):
        problem = _check_inputs(regions, checker, seeds, options, start=start, goal=goal, domain=domain,
                                rng=rng)  # line 1
        graph = _build_connectivity_graph(regions, problem)  # line 3
        failed_pairs = _initial_failed_pairs(skip_pairs, graph)  # line 2 (empty unless resuming)
        components = tuple(graph.components())  # line 4
        terminals = _locate_start_goal(graph, problem)
    record = _Recorder(clock, graph, components, strategy, options, callback)
    runner, owned = resolve_executor(executor, inflator)
    try:
        ranked: list[CandidatePair] | None = None  # L; None: (re-)rank at line 8
        while (status := _stop_test(graph, ranked, terminals, options, record)) is None:  # lines 5-7, 25
            if ranked is None:
                ranked = _rank_cross_component_pairs(graph, failed_pairs, options, record)  # line 8
                continue
            candidate, ranked = ranked[0], ranked[1:] or None  # line 9 (L used up: None, ranked again)
            pair = _unpack_pair(candidate, graph, problem.rng.spawn(1)[0])  # (R_a, R_b, q_a, q_b)
            record.pair_start(pair)  # O <- O + 1
            bridge = _bridge(pair, checker, strategy, options, record)  # line 10
            if bridge.path is None:  # line 11
                record.pair_done(pair, bridge, None, graph)
                failed_pairs.add(pair.key)  # lines 12-13
                continue
            inflation = binary_inflation(bridge.path, pair.a, pair.b, graph, inflator, domain=problem.domain,
                                         options=_inflation_options(options, record), executor=runner,
                                         rng=pair.inflation_rng, callback=record.inflation_batch)  # line 15
            if inflation.status is BinaryInflationStatus.CONNECTED:  # line 16
                graph, ranked = inflation.graph, None  # lines 17, 19-21: R ∪ R_P, new G and V; re-rank L
                record.pair_done(pair, bridge, inflation, graph)  # line 18
            else:
                record.pair_done(pair, bridge, inflation, graph)
                failed_pairs.add(pair.key)  # line 23
    except KeyboardInterrupt:
        if on_interrupt == "raise":
            raise
        status = record.interrupted()  # the pair in progress is dropped: graph holds commits only
    finally:
        if owned:
            runner.shutdown()
    return record.result(status, graph, failed_pairs, terminals.connected(graph))  # line 26


# ------------------------------------------------------------------------------------------------ stages
@dataclasses.dataclass(frozen=True)
class _Problem:
    """The checked inputs of Algorithm 1 (line 1)."""

    regions: list[HPolyhedron]
    seeds: list[np.ndarray] | None  # None when a RegionGraph (which holds its seeds) was given
    dim: int
    domain: HPolyhedron
    start: np.ndarray | None  # q_s
    goal: np.ndarray | None  # q_g
    tol: float  # containment tolerance of start and goal (BinaryInflationOptions.endpoint_tolerance)
    rng: np.random.Generator  # one stream is spawned per pair


def _check_arguments(options: GcsBridgingOptions | None, strategy: str,
                     on_interrupt: str) -> GcsBridgingOptions:
    """The options (default :class:`GcsBridgingOptions`), ``strategy`` and ``on_interrupt`` of the call."""
    options = GcsBridgingOptions() if options is None else options
    check_instance(options, "gcs_bridging: options", GcsBridgingOptions)
    if strategy not in STRATEGIES:
        raise InvalidInputError(f"gcs_bridging: strategy must be one of {STRATEGIES}, got {strategy!r}")
    if on_interrupt not in ("raise", "return"):
        raise InvalidInputError(f"gcs_bridging: on_interrupt must be 'raise' or 'return', "
                                f"got {on_interrupt!r}")
    return options


def _check_inputs(regions, checker: CollisionChecker, seeds, options: GcsBridgingOptions, *, start, goal,
                  domain, rng: RngLike) -> _Problem:
    """Algorithm 1, line 1: ``Input: R = {R_1, ..., R_n}, Q_min, Q_max``, checked.

    ``Q_min, Q_max`` are ``checker.lower`` / ``checker.upper``; the inflation domain defaults to that box.
    Raises :class:`InvalidInputError` naming the argument (see :func:`gcs_bridging`).
    """
    if isinstance(regions, RegionGraph):
        if seeds is not None:
            raise InvalidInputError("gcs_bridging: pass seeds inside the RegionGraph, not as seeds=")
        ids = regions.ids()
        if not ids:
            raise InvalidInputError("gcs_bridging: the RegionGraph is empty")
        region_list = as_region_list([regions.region(i) for i in ids], "gcs_bridging")
        dim = region_list[0].ambient_dimension
        seed_list = None  # regions without a seed use their Chebyshev centre in Eq. (6)
    else:
        region_list = as_region_list(regions, "gcs_bridging")
        dim = region_list[0].ambient_dimension
        seed_list = _region_seeds(region_list, seeds, dim)
    checker_dim = getattr(checker, "dim", None)
    if checker_dim is None or int(checker_dim) != dim:
        raise InvalidInputError(f"gcs_bridging: the checker has dimension {checker_dim}, the regions have "
                                f"dimension {dim}")
    domain = HPolyhedron.from_box(checker.lower, checker.upper) if domain is None else domain
    if not isinstance(domain, HPolyhedron) or domain.ambient_dimension != dim:
        raise InvalidInputError(f"gcs_bridging: domain must be an HPolyhedron of dimension {dim}")
    if (start is None) != (goal is None):
        raise InvalidInputError("gcs_bridging: give both start and goal, or neither")
    if options.stop_when_start_goal_connected and start is None:
        raise InvalidInputError("gcs_bridging: stop_when_start_goal_connected needs start= and goal=")
    q_s = as_config(start, dim=dim, name="start") if start is not None else None
    q_g = as_config(goal, dim=dim, name="goal") if goal is not None else None
    tol = options.binary_inflation.endpoint_tolerance
    return _Problem(region_list, seed_list, dim, domain, q_s, q_g, tol, as_rng(rng))


def _initial_failed_pairs(skip_pairs, graph: RegionGraph) -> set[tuple[int, int]]:
    """Algorithm 1, line 2: ``FailedPairs <- {}``, or the ``skip_pairs`` of a resumed run, checked against the
    region ids of ``graph`` (an :class:`InvalidInputError` names a pair that is not two different regions)."""
    out: set[tuple[int, int]] = set()
    for pair in skip_pairs:
        try:
            a, b = (int(v) for v in pair)
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(f"gcs_bridging: skip_pairs must hold (i, j) pairs of region ids, "
                                    f"got {pair!r}") from exc
        if a == b or a not in graph or b not in graph:
            raise InvalidInputError(f"gcs_bridging: skip_pairs entry {pair!r} is not a pair of two different "
                                    f"region ids of the map (ids {graph.ids()[0]}..{graph.ids()[-1]})")
        out.add((a, b) if a <= b else (b, a))
    return out


def _inflation_options(options: GcsBridgingOptions, record) -> BinaryInflationOptions:
    """``options.binary_inflation`` with ``max_seconds`` lowered to what is left of ``max_time``, so that one
    pair's BinaryInflation (checked between its batches) cannot run far past the bridging budget."""
    inner = options.binary_inflation
    if options.max_time is None:
        return inner
    left = max(0.0, options.max_time - record.clock.elapsed())
    if inner.max_seconds is not None and inner.max_seconds <= left:
        return inner
    return dataclasses.replace(inner, max_seconds=left)


def _region_seeds(regions: list[HPolyhedron], seeds: Any, dim: int) -> list[np.ndarray]:
    """One seed ``s_i`` per input region for Eq. (6): ``seeds=`` of :func:`gcs_bridging`, the Chebyshev centre
    where it is ``None`` or has a ``None`` entry."""
    seeds = [None] * len(regions) if seeds is None else list(seeds)
    if len(seeds) != len(regions):
        raise InvalidInputError(f"gcs_bridging: {len(seeds)} seeds for {len(regions)} regions; "
                                f"they must match")
    return [region.chebyshev_center()[0] if s is None else as_config(s, dim=dim, name=f"seeds[{k}]")
            for k, (s, region) in enumerate(zip(seeds, regions))]


def _build_connectivity_graph(regions, problem: _Problem) -> RegionGraph:
    """Algorithm 1, line 3: ``G <- BuildConnectivityGraph(R)``: one LP per pair of regions whose bounding
    boxes overlap (:class:`~gcsbridge.graph.RegionGraph`). A given :class:`RegionGraph` is copied, never
    modified."""
    if isinstance(regions, RegionGraph):
        return regions.copy()
    return RegionGraph(problem.regions, problem.seeds)


@dataclasses.dataclass(frozen=True)
class _Terminals:
    """The regions containing ``q_s`` and ``q_g`` (both empty when no start and goal were given)."""

    given: bool
    start_ids: tuple[int, ...] = ()
    goal_ids: tuple[int, ...] = ()

    def connected(self, graph: RegionGraph) -> bool | None:
        """Whether ``q_s`` and ``q_g`` are connected in ``graph`` (``None`` when they were not given)."""
        if not self.given:
            return None
        return any(graph.connected(i, j) for i in self.start_ids for j in self.goal_ids)


def _locate_start_goal(graph: RegionGraph, problem: _Problem) -> _Terminals:
    """The regions containing ``start`` and ``goal``; raises :class:`InvalidInputError` if one is in none."""
    if problem.start is None:
        return _Terminals(False)
    start_ids = tuple(graph.regions_containing(problem.start, tol=problem.tol))
    goal_ids = tuple(graph.regions_containing(problem.goal, tol=problem.tol))
    if not start_ids:
        raise InvalidInputError("gcs_bridging: start is not inside any region")
    if not goal_ids:
        raise InvalidInputError("gcs_bridging: goal is not inside any region")
    return _Terminals(True, start_ids, goal_ids)


def _stop_test(graph: RegionGraph, ranked: list[CandidatePair] | None, terminals: _Terminals,
               options: GcsBridgingOptions, record: _Recorder) -> BridgingStatus | None:
    """Every stop rule of Algorithm 1 in one place, tested before each ranking and each pair; ``None``: go on.

    In this order: one component (lines 5-7 before the first pair: ``ALREADY_CONNECTED``; after a bridge:
    ``CONNECTED``); start and goal connected with ``stop_when_start_goal_connected`` (``ALREADY_CONNECTED`` /
    ``START_GOAL_CONNECTED``); the budget ``max_iterations`` / ``max_time`` (``BUDGET_EXHAUSTED``); line 8
    found no untried cross-component pair, so the loop over ``L`` ends (line 25, ``NO_UNTRIED_PAIRS``).
    """
    nothing_tried = record.num_outer == 0
    if graph.num_components == 1:
        return BridgingStatus.ALREADY_CONNECTED if nothing_tried else BridgingStatus.CONNECTED
    if options.stop_when_start_goal_connected and terminals.connected(graph):
        return BridgingStatus.ALREADY_CONNECTED if nothing_tried else BridgingStatus.START_GOAL_CONNECTED
    if options.max_iterations is not None and record.num_outer >= options.max_iterations:
        return BridgingStatus.BUDGET_EXHAUSTED
    if options.max_time is not None and record.clock.elapsed() >= options.max_time:
        return BridgingStatus.BUDGET_EXHAUSTED
    if ranked is not None and not ranked:
        return BridgingStatus.NO_UNTRIED_PAIRS
    return None


def _rank_cross_component_pairs(graph: RegionGraph, failed_pairs: set[tuple[int, int]],
                                options: GcsBridgingOptions, record: _Recorder) -> list[CandidatePair]:
    """Algorithm 1, line 8: ``L <- RankCrossComponentPairs(R, V, FailedPairs)``.

    The pairs of regions in different components, not in ``FailedPairs``, by distance ``d_ab`` with their
    witness points (:meth:`~gcsbridge.graph.RegionGraph.rank_cross_component_pairs`; at most
    ``max_ranked_pairs`` of them). Ranked again after each commit and whenever ``L`` runs out.
    """
    with record.clock("connectivity"):
        ranked = graph.rank_cross_component_pairs(sorted(failed_pairs), max_pairs=options.max_ranked_pairs)
    record.emit("ranked", ranked)
    return ranked


@dataclasses.dataclass(frozen=True)
class _Pair:
    """One entry ``(R_a, R_b, q_a, q_b)`` of ``L`` (Algorithm 1, line 9), with the seeds and random streams
    the stages use."""

    candidate: CandidatePair
    a: int
    b: int
    region_a: HPolyhedron
    region_b: HPolyhedron
    seed_a: np.ndarray  # s_a, s_b of Eq. (6)
    seed_b: np.ndarray
    q_a: np.ndarray
    q_b: np.ndarray
    bridge_rng: np.random.Generator
    inflation_rng: np.random.Generator

    @property
    def key(self) -> tuple[int, int]:
        """``(a, b)`` with ``a < b``: the pair's entry in ``FailedPairs``."""
        return (min(self.a, self.b), max(self.a, self.b))


def _unpack_pair(candidate: CandidatePair, graph: RegionGraph, rng: np.random.Generator) -> _Pair:
    """Algorithm 1, line 9: the regions, seeds and witness points of a ranked pair; ``rng`` (this pair's
    stream) is split into a bridge and an inflation stream."""
    a, b = int(candidate.i), int(candidate.j)
    region_a, region_b = graph.region(a), graph.region(b)
    seed_a, seed_b = graph.seed_or_center(a), graph.seed_or_center(b)
    q_a, q_b = np.asarray(candidate.q_a, dtype=float), np.asarray(candidate.q_b, dtype=float)
    bridge_rng, inflation_rng = rng.spawn(2)
    return _Pair(candidate, a, b, region_a, region_b, seed_a, seed_b, q_a, q_b, bridge_rng, inflation_rng)


def _bridge(pair: _Pair, checker: CollisionChecker, strategy: str, options: GcsBridgingOptions,
            record: _Recorder) -> _Bridge:
    """Algorithm 1, line 10: ``P <- LocalRRTC(q_a, q_b, R_a, R_b)`` or ``DirectLine & LocalRRTC(...)``.

    :func:`bridge_witness_points` with the chosen strategy, then (``verify_paths``) the safety check
    :func:`verify_bridge_path`: a path that fails it counts as ``P = {}`` (lines 11-14, ``PATH_REJECTED``).
    """
    with record.pair_clock("rrt"):
        bridge = bridge_witness_points(strategy, pair.q_a, pair.q_b, pair.region_a, pair.region_b, checker,
                                       seeds=(pair.seed_a, pair.seed_b), options=options.local_rrtc,
                                       rng=pair.bridge_rng)
    record.emit("bridge_path", bridge.path)
    if bridge.path is None or not options.verify_paths:
        return bridge
    why = verify_bridge_path(bridge.path, pair.region_a, pair.region_b, checker, step=options.path_check_step,
                             tol=options.binary_inflation.endpoint_tolerance)
    if not why:
        return bridge
    log.warning("gcs_bridging: bridge path for pair (%d, %d) rejected: %s", pair.a, pair.b, why)
    return dataclasses.replace(bridge, path=None, rejected=bridge.path, detail=why)


# ------------------------------------------------------------------------------------------------ bookkeeping
class _Recorder:
    """What :func:`gcs_bridging` counts, times, logs and reports, kept out of the driver.

    Table I's ``[O, R, I]`` (``num_outer``, ``num_rrt_calls``, ``num_batches``) and ``R + I + C`` (stages
    ``"rrt"``, ``"inflation"``, ``"connectivity"`` of ``clock``), the pair log (:class:`PairAttempt`), the
    committed regions, the :class:`BridgingEvent` callback and the ``gcsbridge.bridge`` log lines.
    """

    def __init__(self, clock: StageClock, graph: RegionGraph, components: tuple[frozenset, ...],
                 strategy: str, options: GcsBridgingOptions,
                 callback: Callable[[BridgingEvent], None] | None) -> None:
        self.clock = clock
        self.pair_clock = StageClock()
        self.strategy, self.options, self.callback = strategy, options, callback
        self.components_before = components
        self.input_ids = tuple(graph.ids())
        self.pair_log: list[PairAttempt] = []
        self.added: list[tuple[int, InflationResult]] = []
        self.num_outer = self.num_rrt_calls = self.num_batches = self.num_inflations = 0
        self.budget_text = "no time limit" if options.max_time is None else f"budget {options.max_time:.0f} s"
        stage_log.info("GCS-Bridging (%s): %d regions, %d components; %s", strategy, len(graph),
                       len(components), self.budget_text)
        self.emit("start", components)

    def emit(self, kind: str, data: Any = None, graph: Any = None) -> None:
        """Log a progress line for ``kind`` and send a :class:`BridgingEvent` to the callback."""
        if kind == "pair_done":
            stage_log.info("pair %d %s: %s; %d pairs tried, +%d regions, %d components, %.0f s (%s)",
                           self.num_outer, data.pair, data.outcome.value, self.num_outer, len(self.added),
                           data.num_components, self.clock.elapsed(), self.budget_text)
        elif kind == "inflation_batch":
            stage_log.info("pair %d: inflation batch %d, %d new regions%s; %.0f s (%s)", self.num_outer,
                           data.batch, data.num_new_regions, ", connected" if data.connected else "",
                           self.clock.elapsed(), self.budget_text)
        elif kind == "pair_start":
            stage_log.debug("pair %d %s: distance %.3g", self.num_outer, (data.i, data.j), data.distance)
        if self.callback is not None:
            self.callback(BridgingEvent(kind, self.num_outer, data, graph))

    def inflation_batch(self, event: BatchEvent) -> None:
        """BinaryInflation's per-batch callback."""
        self.emit("inflation_batch", event)

    def pair_start(self, pair: _Pair) -> None:
        """A new outer iteration ``O`` (line 9)."""
        self.num_outer += 1
        self.pair_clock = StageClock()
        self.emit("pair_start", pair.candidate)

    def pair_done(self, pair: _Pair, bridge: _Bridge, inflation: BinaryInflationResult | None,
                  graph: RegionGraph) -> None:
        """Record the attempt (line 18 for a bridged pair) with its outcome, counts and times."""
        connected = inflation is not None and inflation.status is BinaryInflationStatus.CONNECTED
        if bridge.path is None:
            outcome = PairOutcome.PATH_REJECTED if bridge.rejected is not None else PairOutcome.NO_PATH
            detail = bridge.detail if bridge.rejected is not None else (bridge.detail or "no bridge path")
        elif connected:
            outcome, detail = PairOutcome.BRIDGED, f"{len(inflation.committed_ids)} region(s) committed"
        else:
            outcome, detail = PairOutcome.INFLATION_FAILED, inflation.status.value
        attempt = PairAttempt(
            iteration=self.num_outer, pair=(pair.a, pair.b), distance=float(pair.candidate.distance),
            q_a=pair.q_a, q_b=pair.q_b, method=bridge.method, outcome=outcome,
            seconds=self.pair_clock.elapsed(),
            seconds_bridge=self.pair_clock.seconds("rrt"),
            seconds_inflation=inflation.seconds_inflation if inflation is not None else 0.0,
            seconds_connectivity=inflation.seconds_connectivity if inflation is not None else 0.0,
            num_rrt_calls=bridge.num_rrt_calls,
            num_inflations=inflation.num_inflations if inflation is not None else 0,
            num_batches=inflation.num_batches if inflation is not None else 0,
            added_ids=tuple(inflation.committed_ids) if connected else (),
            path=bridge.path if bridge.rejected is None else bridge.rejected,
            inflation=dataclasses.replace(inflation, graph=None) if inflation is not None else None,
            num_components=graph.num_components, detail=detail)
        self.num_rrt_calls += attempt.num_rrt_calls
        self.num_batches += attempt.num_batches
        self.num_inflations += attempt.num_inflations
        self.clock.add("rrt", attempt.seconds_bridge)
        self.clock.add("inflation", attempt.seconds_inflation)
        self.clock.add("connectivity", attempt.seconds_connectivity)
        if connected:
            self.added.extend(zip(attempt.added_ids, inflation.committed))
        self.pair_log.append(attempt)
        self.emit("pair_done", attempt, graph)

    def interrupted(self) -> BridgingStatus:
        """``on_interrupt="return"``: log the Ctrl-C and return status ``INTERRUPTED``."""
        stage_log.warning("GCS-Bridging interrupted after %d pairs; returning the map so far", self.num_outer)
        return BridgingStatus.INTERRUPTED

    def result(self, status: BridgingStatus, graph: RegionGraph, failed_pairs: set[tuple[int, int]],
               start_goal_connected: bool | None) -> GcsBridgingResult:
        """Algorithm 1, line 26: ``return R``, as a :class:`GcsBridgingResult` (then log the end)."""
        ids = tuple(graph.ids())
        assert set(self.input_ids) <= set(ids)
        options = dataclasses.asdict(self.options)
        options["strategy"] = self.strategy
        result = GcsBridgingResult(
            status=status,
            strategy=self.strategy,
            regions=tuple(graph.region(i) for i in ids),
            seeds=tuple(graph.seed_or_center(i) for i in ids),
            region_ids=ids,
            graph=graph,
            added_ids=tuple(i for i, _ in self.added),
            added_regions=tuple(r.region for _, r in self.added),
            added_inflations=tuple(r for _, r in self.added),
            components_before=self.components_before,
            components_after=tuple(graph.components()),
            pair_log=tuple(self.pair_log),
            failed_pairs=tuple(sorted(failed_pairs)),
            iterations=IterationCounts(self.num_outer, self.num_rrt_calls, self.num_batches),
            times=TimeSplit(self.clock.seconds("rrt"), self.clock.seconds("inflation"),
                            self.clock.seconds("connectivity"), self.clock.elapsed()),
            num_inflations=self.num_inflations,
            start_goal_connected=start_goal_connected,
            options=options,
        )
        stage_log.info("GCS-Bridging %s: %d pairs tried, +%d regions, %d components, %.1f s", status.value,
                       self.num_outer, len(self.added), graph.num_components, result.times.total)
        self.emit("finish", status)
        return result
