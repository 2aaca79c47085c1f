"""BinaryInflation (Algorithm 3, Section III.C): turn a bridge path into a chain of overlapping convex
regions.

Given a collision-free path ``P = (q_0, ..., q_{m-1})`` (Eq. 9) with ``q_0`` in ``R_a`` and ``q_{m-1}`` in
``R_b`` (two regions of different connected components), inflate regions at path points in *binary midpoint
order* (coarse to fine), a batch at a time, until ``R_a`` and ``R_b`` are connected in the overlap graph; then
keep only the new regions on the shortest overlap chain ``R_a <-> R_{m_1} <-> ... <-> R_{m_s} <-> R_b`` (Eq.
10) and discard the rest.

Algorithm 3 line by line (numbered as the paper's ``algorithmic`` environment prints them; lines 10-11 are
``end if`` / ``end for``):

* line 1, ``O <- BinaryMidpointOrder(P)``: :func:`binary_midpoint_order`, on the points of
  :func:`resample_path` (Eq. 9);
* line 2, ``R_staged <- {}``: :func:`binary_inflation` (``staged = {}``, ``graph_tmp = graph.copy()``);
* line 3, ``for M in ConsecutiveBatches(O)``: :func:`_batches` (:func:`consecutive_batches` with the inflation
  budget, and covered points skipped if asked);
* line 4, ``R_new <- ParallelInflation(M)``: :class:`_ParallelInflation`
  (:func:`~gcsbridge.bridging.parallel.run_inflation_tasks`);
* lines 5-6, ``R_staged <- R_staged ∪ R_new`` and ``G_tmp <- BuildConnectivityGraph(R ∪ R_staged)``:
  :func:`_stage` (incremental: only the new regions' pairs are LP-tested);
* line 7, ``ConnectivityCheck(G_tmp, R_a, R_b)``: ``graph_tmp.connected(a, b)`` in :func:`binary_inflation`;
* lines 8-9, ``L_s <- ShortestOverlapPath(G_tmp, R_a, R_b)``, ``return (True, L_s ∩ R_staged)``:
  :func:`_commit_chain`, then :class:`BinaryInflationResult` (``committed``, ``graph``); when the order runs
  out, ``PATH_EXHAUSTED`` / ``BUDGET_EXHAUSTED`` with nothing committed.

Counters and times (:class:`_Record`, with a :class:`~gcsbridge._timing.StageClock`) are kept outside the
loop.

Two extensions beyond the paper, both off by default (:class:`BinaryInflationOptions`): ``refine_gaps``
(:func:`refine_gap`: once the order is used up, the midpoints of the stretch between ``R_a``'s side and
``R_b``'s side are inflated too, round after round) and ``relax_refused_seeds`` (a path point refused for
lying within the configuration-space margin is inflated again with the inflator's relaxed margin).
"""

from __future__ import annotations

import dataclasses
import enum
import heapq
import logging
import math
import warnings
from typing import TYPE_CHECKING, Any, Callable, Iterator, Sequence

import numpy as np

from .. import _repr
from .._timing import StageClock
from .._validation import check_instance, check_options_fields, check_scalar
from ..errors import InvalidInputError, MarginError
from ..iris.base import InflationResult
from ..sets import HPolyhedron
from ..typing import RngLike, as_configs, as_rng
from .parallel import ExecutorLike, InflationOutcome, InflationTask, resolve_executor, run_inflation_tasks

if TYPE_CHECKING:  # pragma: no cover
    from ..graph import RegionGraph
    from ..iris.base import RegionInflator

__all__ = [
    "BatchEvent",
    "BinaryInflationOptions",
    "BinaryInflationResult",
    "BinaryInflationStatus",
    "binary_inflation",
    "binary_midpoint_order",
    "consecutive_batches",
    "default_domain",
    "refine_gap",
    "resample_path",
]

log = logging.getLogger(__name__)


# ------------------------------------------------------------------------------------------------ options
@dataclasses.dataclass(frozen=True, kw_only=True)
class BinaryInflationOptions:
    """Options of :func:`binary_inflation` (Algorithm 3).

    Attributes
    ----------
    batch_size : int
        Path points inflated per parallel batch ``M`` (Algorithm 3, line 3). The paper inflates 8 per
        iteration (Section IV.B).
    max_step : float or None
        If set, the path is first resampled so that consecutive points are at most ``max_step`` apart
        (Euclidean, configuration units, e.g. rad). ``None``: use ``max_step_fraction`` (if that is ``None``
        too, the path's own points are kept).
    max_step_fraction : float or None
        When ``max_step`` is ``None``, the spacing is ``max_step_fraction`` times the diagonal of the
        inflation domain's bounding box (default 0.0075: 0.10 rad for the Panda's joint limits). The paper
        inflates at the points of the RRT-C path (Eq. 9) without fixing their density; the vertices of an
        RRT-Connect path are up to one ``range`` apart, and regions grown at seeds that far apart near
        obstacles often do not overlap, so no chain (Eq. 10) forms. Points inserted on the densely checked
        path cost nothing unless the binary order reaches them. ``docs/algorithms/binary_inflation.md`` has
        the runs that motivated the default.
    min_num_points : int
        If the (resampled) path has fewer points, points are inserted uniformly by arc length so that it has
        at least this many (>= 3, so that there is an interior point to inflate). A DirectLine bridge is only
        the two witness points, so without this it would have nothing to inflate. Inserted points lie on
        segments that were densely collision-checked; an inserted point that the inflator nevertheless finds
        in collision is skipped.
    skip_covered_points : bool
        If ``True``, a path point already inside an existing or staged region is not inflated (it would mostly
        reproduce that region). Default ``False``: the paper inflates every point in binary order.
    max_inflations : int or None
        Budget: at most this many inflations in this call (``None``: the whole order).
    max_seconds : float or None
        Budget: no new batch once this many wall-clock seconds have passed since the call began (checked
        after each batch, so at least one batch runs; ``None``: no limit). :func:`gcs_bridging` sets it to
        what is left of its ``max_time``, so one pair's inflation cannot outlast the bridging budget.
    skip_invalid_seeds : bool
        If ``True`` (default), a path point at which the inflator raises an input error (other than a seed in
        collision, which is always skipped) or a solver error is skipped too and recorded in
        ``failed_indices``, e.g. IRIS-ZO's "centre within ``configuration_space_margin`` of an obstacle" for a
        bridge point that grazes an obstacle, or a maximum-volume-ellipsoid failure on a tiny region. One bad
        path point then costs one inflation, not the whole run (if no chain forms, the pair is recorded as
        failed, as in Algorithm 1 line 23). ``False``: such an error stops the run
        (:class:`ParallelInflationError`); errors of any other type always do.
    endpoint_tolerance : float
        Tolerance of the checks ``q_0 in R_a`` and ``q_{m-1} in R_b`` (configuration units).
    refine_gaps : int
        **Not in the paper** (an extension; default 0, off). When the binary order is used up without a
        chain, up to this many rounds of gap refinement (:func:`refine_gap`): find the stretch of the path
        between the last point covered by ``R_a``'s component and the next point covered by ``R_b``'s, insert
        the midpoints of its segments (they lie on the densely checked path) and inflate them in binary order,
        stopping as soon as a chain forms. Each round halves the point spacing in the gap. Meant for bridge
        paths through passages narrower than the regions grown at the path's points (the cage, see
        ``docs/results/cage-chain-2026-12-22``).
    relax_refused_seeds : bool
        **Not in the paper** (default ``False``). A path point the inflator refuses with a
        :class:`~gcsbridge.errors.MarginError` (the seed within ``configuration_space_margin`` of an obstacle,
        where a shortcut RRT-Connect path often runs) is inflated again, serially in this process, by
        ``inflator.with_relaxed_margin()`` (IRIS-ZO with ``relax_margin=True``: the plane goes halfway between
        centre and collision point). The inflator must have that method.
    """

    batch_size: int = 8
    max_step: float | None = None
    max_step_fraction: float | None = 0.0075
    min_num_points: int = 9
    skip_covered_points: bool = False
    max_inflations: int | None = None
    skip_invalid_seeds: bool = True
    endpoint_tolerance: float = 1e-6
    max_seconds: float | None = None
    refine_gaps: int = 0
    relax_refused_seeds: bool = False

    def __post_init__(self) -> None:
        check_options_fields(
            self,
            batch_size=dict(kind=int, min_val=1),
            max_step=dict(min_val=0, include_min=False, optional=True),
            max_step_fraction=dict(min_val=0, max_val=1, include_min=False, optional=True),
            min_num_points=dict(kind=int, min_val=3),
            max_inflations=dict(kind=int, min_val=1, optional=True),
            endpoint_tolerance=dict(min_val=0),
            max_seconds=dict(min_val=0, optional=True, finite=False),
            refine_gaps=dict(kind=int, min_val=0),
        )
        if not isinstance(self.relax_refused_seeds, bool):
            raise InvalidInputError(f"BinaryInflationOptions: relax_refused_seeds must be a bool, got "
                                    f"{self.relax_refused_seeds!r}")
        if self.relax_refused_seeds and not self.skip_invalid_seeds:
            raise InvalidInputError("BinaryInflationOptions: relax_refused_seeds needs "
                                    "skip_invalid_seeds=True (a refused seed must not stop the batch before "
                                    "it is retried)")


class BinaryInflationStatus(enum.Enum):
    """Outcome of :func:`binary_inflation`."""

    CONNECTED = "connected"
    """``R_a`` and ``R_b`` were connected; the chain's new regions were committed (Algorithm 3, line 9)."""
    ALREADY_CONNECTED = "already_connected"
    """``R_a`` and ``R_b`` were already in one component; nothing was inflated."""
    PATH_EXHAUSTED = "path_exhausted"
    """Every interior path point was tried without connecting; nothing was committed."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """``max_inflations`` or ``max_seconds`` was reached without connecting; nothing was committed."""


@dataclasses.dataclass(frozen=True)
class BinaryInflationResult:
    """Result of :func:`binary_inflation` (Algorithm 3's ``(Connected, R_P)`` and its statistics).

    Attributes
    ----------
    status : BinaryInflationStatus
    committed : tuple of InflationResult
        ``R_P = L_s ∩ R_staged``: the new regions on the shortest overlap chain, in chain order from ``R_a``
        to ``R_b``, each with the inflator's certificate. Empty unless ``connected``.
    committed_ids : tuple of int
        Their ids in ``graph``.
    chain : tuple of int
        The whole shortest overlap chain ``L_s`` (Eq. 10) in ``graph``, from ``R_a``'s id to ``R_b``'s id (old
        regions included). Empty unless connected.
    graph : RegionGraph or None
        A new graph: the input graph plus exactly the committed regions, with their LP-verified overlap edges
        (the discarded staged regions removed). ``None`` unless ``status is CONNECTED``. The input graph is
        never modified.
    staged : tuple of InflationResult
        Every region inflated in this call (committed or discarded), in inflation order.
    path : numpy.ndarray, shape (m, dim)
        The path whose points were used (after :func:`resample_path`).
    order : tuple of int
        The binary midpoint order of the path's interior indices (Algorithm 3, line 1).
    inflated_indices : tuple of int
        Path indices actually given to the inflator, in order.
    skipped_indices : tuple of int
        Path indices skipped because ``skip_covered_points`` found them inside a region.
    failed_indices : tuple of int
        Path indices at which the inflator reported the seed in collision (or refused it, see
        ``skip_invalid_seeds``).
    num_batches : int
        Parallel batches run (the paper's inflation iteration count ``I``).
    seconds_inflation, seconds_connectivity, seconds : float
        Wall time in ``ParallelInflation``, in overlap-graph updates and checks, and in total (s).
    refined_points : numpy.ndarray, shape (r, dim)
        Points inserted by gap refinement (``refine_gaps``), in insertion order; index ``m + k`` in
        ``inflated_indices`` / ``failed_indices`` is ``refined_points[k]`` (``m = len(path)``).
    refined_parameters : tuple of float
        Their positions on the path: ``t = k + f`` lies at the fraction ``f`` of the segment
        ``path[k] -> path[k + 1]``.
    relaxed_indices : tuple of int
        Points refused with a margin error and inflated again with the relaxed margin
        (``relax_refused_seeds``); those that failed again are also in ``failed_indices``.
    """

    status: BinaryInflationStatus
    committed: tuple[InflationResult, ...]
    committed_ids: tuple[int, ...]
    chain: tuple[int, ...]
    graph: "RegionGraph | None"
    staged: tuple[InflationResult, ...]
    path: np.ndarray
    order: tuple[int, ...]
    inflated_indices: tuple[int, ...]
    skipped_indices: tuple[int, ...]
    failed_indices: tuple[int, ...]
    num_batches: int
    seconds_inflation: float
    seconds_connectivity: float
    seconds: float
    refined_points: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros((0, 0)))
    refined_parameters: tuple[float, ...] = ()
    relaxed_indices: tuple[int, ...] = ()

    def __repr__(self) -> str:
        return (f"BinaryInflationResult(status={self.status.name}, committed {len(self.committed)} of "
                f"{len(self.staged)} inflated, "
                f"chain {list(self.chain) if len(self.chain) <= 8 else len(self.chain)}"
                f", path {len(self.path)} points, skipped {len(self.skipped_indices)}, failed "
                f"{len(self.failed_indices)}, batches {self.num_batches}, {_repr.seconds(self.seconds)})")

    def summary(self) -> str:
        """A few lines: status, regions committed / inflated, batches and times."""
        s = _repr.seconds
        return "\n".join([
            f"BinaryInflation: {self.status.name}",
            f"  path: {len(self.path)} points; inflated {self.num_inflations}, skipped (covered) "
            f"{len(self.skipped_indices)}, failed {len(self.failed_indices)}; "
            f"batches (I): {self.num_batches}",
            f"  committed: {len(self.committed)} regions, ids {list(self.committed_ids)}; "
            f"chain {list(self.chain)}",
            f"  time: inflation {s(self.seconds_inflation)}, connectivity {s(self.seconds_connectivity)}, "
            f"total "
            f"{s(self.seconds)}",
        ])

    @property
    def success(self) -> bool:
        """Algorithm 3's ``Connected`` flag: ``status`` is ``CONNECTED`` or ``ALREADY_CONNECTED``."""
        return self.status in (BinaryInflationStatus.CONNECTED, BinaryInflationStatus.ALREADY_CONNECTED)

    @property
    def connected(self) -> bool:
        """Deprecated alias of :attr:`success`."""
        warnings.warn("BinaryInflationResult.connected is deprecated, use BinaryInflationResult.success "
                      "(goes away in gcsbridge 0.3)", DeprecationWarning, stacklevel=2)
        return self.success

    @property
    def num_inflations(self) -> int:
        """Number of inflator calls."""
        return len(self.inflated_indices)

    @property
    def regions(self) -> tuple[HPolyhedron, ...]:
        """``R_P``: the committed regions."""
        return tuple(r.region for r in self.committed)


# ------------------------------------------------------------------------------------------------ line 1
def binary_midpoint_order(m: int) -> list[int]:
    """``BinaryMidpointOrder`` (Algorithm 3, line 1; Section III.C): the order in which path points are
    inflated.

    Start from the index interval ``[0, m-1]`` of the path ``P = (q_0, ..., q_{m-1})`` (Eq. 9). Repeatedly
    take the interval ``[u, v]`` of largest span ``v - u`` (ties: the leftmost), emit its midpoint
    ``t = floor((u + v) / 2)`` and split it into ``[u, t]`` and ``[t, v]``, until no interval has an interior
    point. The end points ``0`` and ``m-1`` are never emitted: ``q_0`` lies in ``R_a`` and ``q_{m-1}`` in
    ``R_b``, which are already regions (inflating there would mostly reproduce them).

    Parameters
    ----------
    m : int
        Number of path points (>= 0).

    Returns
    -------
    list of int
        A permutation of ``1, ..., m-2`` (empty when ``m <= 2``).

    Examples
    --------
    >>> binary_midpoint_order(9)
    [4, 2, 6, 1, 3, 5, 7]
    >>> binary_midpoint_order(6)
    [2, 3, 1, 4]
    """
    m = check_scalar(m, "binary_midpoint_order: m", int, min_val=0)
    order: list[int] = []
    heap: list[tuple[int, int, int]] = []  # (-span, u, v): largest span first, then leftmost
    if m >= 3:
        heap.append((-(m - 1), 0, m - 1))
    while heap:
        _, u, v = heapq.heappop(heap)
        t = (u + v) // 2
        order.append(t)
        for lo, hi in ((u, t), (t, v)):
            if hi - lo >= 2:  # has an interior point
                heapq.heappush(heap, (-(hi - lo), lo, hi))
    return order


# ------------------------------------------------------------------------------------------------ line 3
def consecutive_batches(order: Sequence[int], batch_size: int) -> list[list[int]]:
    """``ConsecutiveBatches(O)`` (Algorithm 3, line 3): split the order into consecutive batches of
    ``batch_size``.

    Examples
    --------
    >>> consecutive_batches([4, 2, 6, 1, 3], 2)
    [[4, 2], [6, 1], [3]]
    """
    b = check_scalar(batch_size, "consecutive_batches: batch_size", int, min_val=1)
    order = [int(k) for k in order]
    return [order[i:i + b] for i in range(0, len(order), b)]


def resample_path(path, *, max_step: float | None = None, min_num_points: int = 3) -> np.ndarray:
    """Insert points along a piecewise-linear path (its own vertices are kept, in order).

    Each segment ``q_i -> q_{i+1}`` of length ``L_i`` is split into ``ceil(L_i / h)`` equal pieces with
    ``h = max_step``; when the path would still have fewer than ``min_num_points`` points (or ``max_step`` is
    ``None`` and it has fewer), ``h`` is lowered to ``L / (min_num_points - 1)`` with ``L`` the total length,
    which guarantees at least ``min_num_points`` points. Consecutive duplicate points are dropped first.

    Parameters
    ----------
    path : array_like, shape (k, dim)
    max_step : float, optional
        Largest spacing of consecutive points (configuration units).
    min_num_points : int
        Smallest number of points of the result (if the path has positive length).

    Returns
    -------
    numpy.ndarray, shape (m, dim)

    Examples
    --------
    >>> resample_path([[0.0, 0.0], [1.0, 0.0]], min_num_points=5)[:, 0].tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    P = as_configs(path, name="path")
    if P.shape[0] == 0:
        raise InvalidInputError("resample_path: the path has no points")
    keep = np.ones(P.shape[0], dtype=bool)
    keep[1:] = np.any(P[1:] != P[:-1], axis=1)
    P = P[keep]
    if P.shape[0] == 1:
        return P.copy()
    seg = np.linalg.norm(P[1:] - P[:-1], axis=1)
    total = float(seg.sum())
    h = math.inf if max_step is None else float(max_step)
    if np.isfinite(h):
        pieces = np.maximum(1, np.ceil(seg / h - 1e-12)).astype(np.int64)
    else:
        pieces = np.ones_like(seg, np.int64)
    if int(pieces.sum()) + 1 < min_num_points:
        h = min(h, total / (min_num_points - 1))
        pieces = np.maximum(1, np.ceil(seg / h - 1e-12)).astype(np.int64)
    if np.all(pieces == 1):
        return P.copy()
    out = [P[:1]]
    for i, k in enumerate(pieces):
        t = np.arange(1, k + 1, dtype=float) / k
        out.append(P[i] + t[:, None] * (P[i + 1] - P[i]))
    return np.vstack(out)


# ------------------------------------------------------------------------------------------------ helpers
def _resolve_region_id(graph: "RegionGraph", R: Any, name: str) -> int:
    """Accept a region id of ``graph`` or an HPolyhedron that is in ``graph``."""
    if isinstance(R, (int, np.integer)) and not isinstance(R, bool):
        if int(R) not in graph:
            raise InvalidInputError(f"binary_inflation: {name}={int(R)} is not a region id of the graph")
        return int(R)
    if isinstance(R, HPolyhedron):
        for i in graph.ids():
            if graph.region(i) is R:
                return i
        for i in graph.ids():
            if graph.region(i) == R:
                return i
        raise InvalidInputError(f"binary_inflation: {name} is not a region of the graph")
    raise InvalidInputError(f"binary_inflation: {name} must be a region id or an HPolyhedron, "
                            f"got {type(R)!r}")


def default_domain(inflator: "RegionInflator") -> HPolyhedron:
    """The joint-limit box of the inflator's collision checker (``inflator.checker.lower/upper``)."""
    checker = getattr(inflator, "checker", None)
    if checker is not None and hasattr(checker, "lower") and hasattr(checker, "upper"):
        return HPolyhedron.from_box(checker.lower, checker.upper)
    dom = getattr(inflator, "domain", None)
    if isinstance(dom, HPolyhedron):
        return dom
    raise InvalidInputError("binary_inflation: pass domain= (the inflator has no checker with joint limits "
                            "and no domain attribute)")


def _emit(callback: Callable[[Any], None] | None, event: Any) -> None:
    if callback is not None:
        callback(event)


@dataclasses.dataclass(frozen=True)
class BatchEvent:
    """Progress event of :func:`binary_inflation`, sent after each batch (``kind == "inflation_batch"``)."""

    kind: str
    batch: int
    path_indices: tuple[int, ...]
    num_new_regions: int
    connected: bool

    __repr__ = _repr.dataclass_repr


# ------------------------------------------------------------------------------------------------ bookkeeping
class _Record:
    """Path indices, staged regions, batch count and times of one :func:`binary_inflation` call.

    Times come from a :class:`~gcsbridge._timing.StageClock` with the stages ``"inflation"``
    (ParallelInflation) and ``"connectivity"`` (overlap-graph updates and checks).
    """

    def __init__(self, clock: StageClock, path: np.ndarray, order: list[int]) -> None:
        self.clock, self.path, self.order = clock, path, order
        self.inflated: list[int] = []
        self.skipped: list[int] = []
        self.failed: list[int] = []
        self.staged: list[InflationResult] = []
        self.num_batches = 0
        self.refined: list[np.ndarray] = []  # refine_gaps: inserted points (path index m + k)
        self.refined_t: list[float] = []
        self.relaxed: list[int] = []

    def inflation_batch(self, batch: list[tuple[int, int]],
                        outcomes: Sequence[InflationOutcome]) -> list[InflationResult]:
        """Record one batch's outcomes; return ``R_new``, the regions of the seeds that did not fail."""
        self.num_batches += 1
        self.inflated.extend(k for _, k in batch)
        new_regions = [o.result for o in outcomes if o.result is not None]
        self.failed.extend(o.path_index for o in outcomes if o.result is None)
        for o in outcomes:
            if o.result is None:
                log.info("binary_inflation: path point %d skipped (%s)", o.path_index, o.reason)
        return new_regions

    def result(self, status: BinaryInflationStatus, *, committed=(), committed_ids=(), chain=(),
               graph: "RegionGraph | None" = None) -> BinaryInflationResult:
        return BinaryInflationResult(
            status=status, committed=tuple(committed), committed_ids=tuple(committed_ids), chain=tuple(chain),
            graph=graph, staged=tuple(self.staged), path=self.path, order=tuple(self.order),
            inflated_indices=tuple(self.inflated), skipped_indices=tuple(self.skipped),
            failed_indices=tuple(self.failed), num_batches=self.num_batches,
            seconds_inflation=self.clock.seconds("inflation"),
            seconds_connectivity=self.clock.seconds("connectivity"), seconds=self.clock.elapsed(),
            refined_points=(np.vstack(self.refined) if self.refined
                            else np.zeros((0, self.path.shape[1]))),
            refined_parameters=tuple(self.refined_t), relaxed_indices=tuple(self.relaxed))


class _ParallelInflation:
    """``ParallelInflation`` (Algorithm 3, line 4) through ``executor``.

    The executor is resolved at the first batch (nothing is started when no batch is inflated) and, if this
    call created it, shut down when the ``with`` block ends (also on an error).
    """

    def __init__(self, executor: ExecutorLike, inflator: "RegionInflator", clock: StageClock,
                 skip_invalid_seeds: bool, relaxed: "RegionInflator | None" = None,
                 record: "_Record | None" = None) -> None:
        self.executor, self.inflator, self.clock = executor, inflator, clock
        self.skip_invalid_seeds = skip_invalid_seeds
        self.relaxed, self.record = relaxed, record  # relax_refused_seeds (not in the paper)
        self.runner, self.owned = None, False

    def __enter__(self) -> "_ParallelInflation":
        return self

    def __exit__(self, *exc) -> None:
        if self.owned and self.runner is not None:
            self.runner.shutdown()

    def __call__(self, tasks: list[InflationTask]) -> list[InflationOutcome]:
        if self.runner is None:
            self.runner, self.owned = resolve_executor(self.executor, self.inflator)
        with self.clock("inflation"):
            outcomes = run_inflation_tasks(self.inflator, tasks, self.runner,
                                           skip_invalid_seeds=self.skip_invalid_seeds)
            if self.relaxed is None:
                return outcomes
            retry = [n for n, o in enumerate(outcomes) if isinstance(o.error, MarginError)]
            if retry:  # serially here: a pool holds copies of the default inflator only
                again = run_inflation_tasks(self.relaxed, [tasks[n] for n in retry], "serial",
                                            skip_invalid_seeds=self.skip_invalid_seeds)
                for n, o in zip(retry, again):
                    outcomes[n] = o
                    self.record.relaxed.append(o.path_index)
            return outcomes


# ------------------------------------------------------------------------------------------------ stages
def _inputs(path, R_a, R_b, graph: "RegionGraph", inflator: "RegionInflator", domain, options):
    """Checked options, path, region ids ``a, b`` and inflation domain of :func:`binary_inflation`."""
    options = BinaryInflationOptions() if options is None else options
    check_instance(options, "binary_inflation: options", BinaryInflationOptions)
    dim = graph.dim
    if dim is None:
        raise InvalidInputError("binary_inflation: the graph has no regions")
    path = as_configs(path, dim=dim, name="path")
    if path.shape[0] < 1:
        raise InvalidInputError("binary_inflation: the path has no points")
    a = _resolve_region_id(graph, R_a, "R_a")
    b = _resolve_region_id(graph, R_b, "R_b")
    tol = options.endpoint_tolerance
    if not graph.region(a).contains(path[0], tol=tol):
        raise InvalidInputError("binary_inflation: the path's first point q_0 is not in R_a")
    if not graph.region(b).contains(path[-1], tol=tol):
        raise InvalidInputError("binary_inflation: the path's last point q_{m-1} is not in R_b")
    domain = default_domain(inflator) if domain is None else domain
    if not isinstance(domain, HPolyhedron) or domain.ambient_dimension != dim:
        raise InvalidInputError(f"binary_inflation: domain must be an HPolyhedron of dimension {dim}")
    return options, path, a, b, domain


def _relaxed_inflator(inflator: "RegionInflator", options: BinaryInflationOptions):
    """``inflator.with_relaxed_margin()`` when ``relax_refused_seeds`` is set (else ``None``)."""
    if not options.relax_refused_seeds:
        return None
    make = getattr(inflator, "with_relaxed_margin", None)
    if make is None:
        raise InvalidInputError(f"binary_inflation: relax_refused_seeds needs an inflator with a "
                                f"with_relaxed_margin() method; {type(inflator).__name__} has none")
    return make()


def _point_spacing(options: BinaryInflationOptions, domain: HPolyhedron) -> float | None:
    """Largest spacing of the inflation points: ``max_step``, else ``max_step_fraction`` of the domain's
    diagonal (``None``: the path's own points)."""
    if options.max_step is None and options.max_step_fraction is not None:
        lo, hi = domain.bounding_box()
        return float(options.max_step_fraction * np.linalg.norm(hi - lo))
    return options.max_step


def _budget(order: list[int], options: BinaryInflationOptions) -> int:
    """How many points of the order may be inflated (``max_inflations``, at most the whole order)."""
    return len(order) if options.max_inflations is None else min(len(order), int(options.max_inflations))


def _batches(order: list[int], path: np.ndarray, graph_tmp: "RegionGraph", options: BinaryInflationOptions,
             record: _Record) -> Iterator[list[tuple[int, int]]]:
    """``ConsecutiveBatches(O)`` (Algorithm 3, line 3), as consumed: batches of ``(position in O, path
    index)``.

    As :func:`consecutive_batches`, but a point already inside a region of ``graph_tmp`` is skipped (recorded
    in ``record.skipped``) when ``skip_covered_points`` is set (the test sees the regions staged by the
    previous batches, so the next batch is built only after the previous one was staged), and no more than
    :func:`_budget` points are handed out.
    """
    budget = _budget(order, options)
    position = num_inflated = 0  # next position in the order; points handed out so far
    while position < len(order) and num_inflated < budget:
        batch: list[tuple[int, int]] = []
        while (position < len(order) and len(batch) < options.batch_size
               and num_inflated + len(batch) < budget):
            k = order[position]
            if options.skip_covered_points and graph_tmp.region_containing(path[k]) is not None:
                record.skipped.append(k)
            else:
                batch.append((position, k))
            position += 1
        if batch:
            num_inflated += len(batch)
            yield batch


def _tasks(batch: list[tuple[int, int]], path: np.ndarray, domain: HPolyhedron,
           streams: Sequence[np.random.Generator]) -> list[InflationTask]:
    """The inflation tasks of a batch ``M``: seed ``q_k``, and the random stream of its position in the
    order."""
    return [InflationTask(index=pos, path_index=k, seed=path[k].copy(), domain=domain, rng=streams[pos])
            for pos, k in batch]


def _stage(graph_tmp: "RegionGraph", new_regions: list[InflationResult], staged: dict[int, InflationResult],
           record: _Record) -> None:
    """Algorithm 3, lines 5-6: ``R_staged <- R_staged ∪ R_new``,
    ``G_tmp <- BuildConnectivityGraph(R ∪ R_staged)``.

    ``graph_tmp`` is updated incrementally: only the pairs of the new regions are LP-tested.
    """
    if not new_regions:
        return
    ids = graph_tmp.add_regions([r.region for r in new_regions],
                                seeds=[np.asarray(r.seed, float) for r in new_regions])
    for i, r in zip(ids, new_regions):
        staged[i] = r
        record.staged.append(r)


def _commit_chain(graph_tmp: "RegionGraph", a: int, b: int,
                  staged: dict[int, InflationResult]) -> tuple[list[int], list[int]]:
    """Algorithm 3, lines 8-9: ``L_s <- ShortestOverlapPath(G_tmp, R_a, R_b)``; keep ``L_s ∩ R_staged``.

    The staged regions off the chain are removed from ``graph_tmp``. Returns ``(chain, kept ids)``.
    """
    chain = graph_tmp.shortest_overlap_path(a, b)
    keep = [i for i in chain if i in staged]
    discard = [i for i in staged if i not in set(keep)]
    if discard:
        graph_tmp.remove_regions(discard)
    return chain, keep


# ------------------------------------------------------------------------------------------------ extension
def refine_gap(points: np.ndarray, t: np.ndarray, graph_tmp: "RegionGraph", a: int,
               b: int) -> tuple[np.ndarray, np.ndarray]:
    """One round of gap refinement (``BinaryInflationOptions.refine_gaps``; **not in the paper**).

    ``points`` are the path points known so far, sorted by their path parameter ``t`` (the resampled path's
    index, fractional for inserted points). A point is *on R_a's side* if a region of ``R_a``'s component in
    ``graph_tmp`` contains it, *on R_b's side* likewise. The gap runs from the last point on ``R_a``'s side
    to the first point after it on ``R_b``'s side; the midpoints of the segments between consecutive points
    of the gap are returned as ``(new points, their t)`` (empty when ``R_a`` and ``R_b`` are connected). The
    midpoints lie on the path's segments, which were densely collision-checked.
    """
    if graph_tmp.connected(a, b):
        return np.zeros((0, points.shape[1])), np.zeros(0)
    side_a, side_b = graph_tmp.component_of(a), graph_tmp.component_of(b)
    in_a = np.array([any(i in side_a for i in graph_tmp.regions_containing(q)) for q in points])
    in_b = np.array([any(i in side_b for i in graph_tmp.regions_containing(q)) for q in points])
    last_a = int(np.flatnonzero(in_a)[-1]) if in_a.any() else 0
    after = np.flatnonzero(in_b[last_a + 1:])
    first_b = last_a + 1 + int(after[0]) if after.size else len(points) - 1
    lo, hi = last_a, max(first_b, last_a + 1)
    mids = 0.5 * (points[lo:hi] + points[lo + 1:hi + 1])
    return mids, 0.5 * (t[lo:hi] + t[lo + 1:hi + 1])


# ------------------------------------------------------------------------------------------------ Algorithm 3
def binary_inflation(
    path,
    R_a: "int | HPolyhedron",
    R_b: "int | HPolyhedron",
    graph: "RegionGraph",
    inflator: "RegionInflator",
    *,
    domain: HPolyhedron | None = None,
    options: BinaryInflationOptions | None = None,
    executor: ExecutorLike = None,
    rng: RngLike = None,
    callback: Callable[[Any], None] | None = None,
) -> BinaryInflationResult:
    """``BinaryInflation(P, R_a, R_b)`` (Algorithm 3; Section III.C; Eq. 9–10).

    Inflate regions at the path points in binary midpoint order, ``options.batch_size`` at a time (in parallel
    through ``executor``), staging them in a copy of the overlap graph that is updated incrementally (only the
    new regions' pairs are LP-tested); as soon as ``R_a`` and ``R_b`` are connected, commit only the staged
    regions on the shortest overlap chain (Eq. 10) and discard the others. If the order runs out first,
    nothing is committed.

    The body follows the pseudocode line by line (see the module docstring's table); counters and times are
    kept by a :class:`_Record` outside the loop.

    Parameters
    ----------
    path : array_like, shape (m, dim)
        ``P = (q_0, ..., q_{m-1})`` (Eq. 9): a densely collision-checked path with ``q_0`` in ``R_a`` and
        ``q_{m-1}`` in ``R_b``. It is resampled first (see :class:`BinaryInflationOptions`).
    R_a, R_b : int or HPolyhedron
        The two regions to connect: ids of ``graph`` (or regions that are in it).
    graph : RegionGraph
        The current overlap graph ``G``. **Not modified.**
    inflator : RegionInflator
        The region generator (IRIS-ZO, the exact convex IRIS, Drake's IRIS, ...).
    domain : HPolyhedron, optional
        Inflation domain; default the box of ``inflator.checker``'s joint limits.
    options : BinaryInflationOptions, optional
    executor : None, "serial", "process", InflationPool or concurrent.futures.Executor
        How batches are inflated (see :mod:`gcsbridge.bridging.parallel`); ``None`` creates a process pool
        sized to the machine for this call and shuts it down at the end.
    rng : int, Generator or None
        One stream is spawned per point of the binary order (keyed by its position), so the regions do not
        depend on the executor or on the batch size.
    callback : callable, optional
        Called with a :class:`BatchEvent` after each batch.

    Returns
    -------
    BinaryInflationResult

    Raises
    ------
    InvalidInputError
        If the path has the wrong dimension, does not start in ``R_a`` or end in ``R_b``, or a region is
        unknown.
    ParallelInflationError
        If an inflation raised; nothing is committed and ``graph`` is unchanged.
    """
    clock = StageClock()
    options, path, a, b, domain = _inputs(path, R_a, R_b, graph, inflator, domain, options)
    gen = as_rng(rng)
    path = resample_path(path, max_step=_point_spacing(options, domain),  # the points of Eq. 9
                         min_num_points=options.min_num_points)
    order = binary_midpoint_order(path.shape[0])  # line 1
    streams = gen.spawn(len(order)) if order else []  # one stream per position of the order
    record = _Record(clock, path, order)
    if graph.connected(a, b):
        return record.result(BinaryInflationStatus.ALREADY_CONNECTED, chain=graph.shortest_overlap_path(a, b))

    staged: dict[int, InflationResult] = {}  # line 2: R_staged <- {}
    with clock("connectivity"):
        graph_tmp = graph.copy()  # G_tmp = G ∪ R_staged, kept up to date as regions are staged
    relaxed = _relaxed_inflator(inflator, options)
    points = path  # path points and, with refine_gaps, the inserted ones (index m + k)

    def run(batches) -> BinaryInflationResult | None:
        """Lines 3-9 over ``batches``; the result once connected or out of time, else ``None``."""
        for batch in batches:  # line 3
            outcomes = parallel_inflation(_tasks(batch, points, domain, streams))  # line 4
            new_regions = record.inflation_batch(batch, outcomes)
            with clock("connectivity"):
                _stage(graph_tmp, new_regions, staged, record)  # lines 5-6
                connected = graph_tmp.connected(a, b)  # line 7
            _emit(callback, BatchEvent("inflation_batch", record.num_batches, tuple(k for _, k in batch),
                                       len(new_regions), connected))
            if connected:
                with clock("connectivity"):
                    chain, keep = _commit_chain(graph_tmp, a, b, staged)  # lines 8-9
                return record.result(BinaryInflationStatus.CONNECTED, committed=[staged[i] for i in keep],
                                     committed_ids=keep, chain=chain, graph=graph_tmp)
            if options.max_seconds is not None and clock.elapsed() >= options.max_seconds:
                return record.result(BinaryInflationStatus.BUDGET_EXHAUSTED)  # time budget, not the paper's
        return None

    budget = _budget(order, options)
    with _ParallelInflation(executor, inflator, clock, options.skip_invalid_seeds, relaxed,
                            record) as parallel_inflation:
        done = run(_batches(order, path, graph_tmp, options, record))
        if done is not None:
            return done
        if len(record.inflated) >= budget and budget < len(order):
            return record.result(BinaryInflationStatus.BUDGET_EXHAUSTED)
        # extension (refine_gaps, not in the paper): midpoints of the gap between the two sides
        known_t = np.arange(path.shape[0], dtype=float)
        for _ in range(options.refine_gaps):
            sort = np.argsort(known_t, kind="stable")
            with clock("connectivity"):
                mids, mids_t = refine_gap(np.vstack([path, *record.refined])[sort], known_t[sort], graph_tmp,
                                          a, b)
            if len(mids) == 0:
                break
            first = path.shape[0] + len(record.refined)
            record.refined.extend(mids)
            record.refined_t.extend(float(x) for x in mids_t)
            known_t = np.concatenate([known_t, mids_t])
            points = np.vstack([path, *record.refined])
            sub = [first + k - 1 for k in binary_midpoint_order(len(mids) + 2)]  # interior 1..n -> 0..n-1
            streams.extend(gen.spawn(len(sub)))
            base = len(order) + first - path.shape[0]  # positions after the order's, one stream each
            left = None if options.max_inflations is None else options.max_inflations - len(record.inflated)
            if left is not None and left <= 0:
                return record.result(BinaryInflationStatus.BUDGET_EXHAUSTED)
            items = [(base + (k - first), k) for k in sub]
            cut = left is not None and len(items) > left
            items = items[:left]
            done = run(items[n:n + options.batch_size] for n in range(0, len(items), options.batch_size))
            if done is not None:
                return done
            if cut:
                return record.result(BinaryInflationStatus.BUDGET_EXHAUSTED)
    return record.result(BinaryInflationStatus.PATH_EXHAUSTED)
