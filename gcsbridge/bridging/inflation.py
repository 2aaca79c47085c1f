"""BinaryInflation (Algorithm 3, Section III.C): turn a bridge path into a chain of overlapping convex regions.

Given a collision-free path ``P = (q_0, ..., q_{m-1})`` (Eq. 9) with ``q_0`` in ``R_a`` and ``q_{m-1}`` in ``R_b``
(two regions of different connected components), inflate regions at path points in *binary midpoint order*
(coarse to fine), a batch at a time, until ``R_a`` and ``R_b`` are connected in the overlap graph; then keep only the
new regions on the shortest overlap chain ``R_a <-> R_{m_1} <-> ... <-> R_{m_s} <-> R_b`` (Eq. 10) and discard the
rest.

==========================================  ===============================================================
Algorithm 3                                 here
==========================================  ===============================================================
line 1  ``O <- BinaryMidpointOrder(P)``     :func:`binary_midpoint_order` (after :func:`resample_path`)
line 2  ``R_staged <- {}``                  ``tmp = graph.copy()`` in :func:`binary_inflation`
line 3  ``for M in ConsecutiveBatches(O)``  :func:`consecutive_batches`
line 4  ``R_new <- ParallelInflation(M)``   :func:`gcsbridge.bridging.parallel.run_inflation_tasks`
lines 5-6  stage, ``BuildConnectivityGraph``  ``tmp.add_regions(R_new)`` (only new pairs are tested)
line 7  ``ConnectivityCheck``               ``tmp.connected(a, b)``
line 8  ``ShortestOverlapPath``             ``tmp.shortest_overlap_path(a, b)``
line 9  ``return (True, L_s ∩ R_staged)``   :class:`BinaryInflationResult` (``committed``, ``graph``)
==========================================  ===============================================================
"""

from __future__ import annotations

import dataclasses
import enum
import heapq
import logging
import math
import time
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from .. import _repr
from ..errors import InvalidInputError
from ..iris.base import InflationResult
from ..sets import HPolyhedron
from ..typing import RngLike, as_configs, as_rng
from .parallel import ExecutorLike, InflationTask, resolve_executor, run_inflation_tasks

if TYPE_CHECKING:  # pragma: no cover
    from ..graph import RegionGraph

__all__ = [
    "BinaryInflationOptions",
    "BinaryInflationResult",
    "BinaryInflationStatus",
    "binary_inflation",
    "binary_midpoint_order",
    "consecutive_batches",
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
        Path points inflated per parallel batch ``M`` (Algorithm 3, line 3). The paper inflates 8 per iteration
        (Section IV.B).
    max_step : float or None
        If set, the path is first resampled so that consecutive points are at most ``max_step`` apart (Euclidean,
        configuration units, e.g. rad). ``None``: use ``max_step_fraction`` (if that is ``None`` too, the path's
        own points are kept).
    max_step_fraction : float or None
        When ``max_step`` is ``None``, the spacing is ``max_step_fraction`` times the diagonal of the inflation
        domain's bounding box (default 0.0075: 0.10 rad for the Panda's joint limits). The paper inflates at
        the points of the RRT-C path (Eq. 9) without fixing their density; the vertices of an RRT-Connect path
        are up to one ``range`` apart (0.5 rad), and regions grown at seeds that far apart near obstacles often do
        not overlap, so no chain (Eq. 10) forms. Points inserted on the densely checked path cost nothing unless
        the binary order reaches them. Measured on the generated cage scenes (``--quick`` budgets): trials 0, 1
        and 3 of seed 0 failed with the path's own points (``inflation_failed`` on every bridged pair) and
        succeeded in 1.1-13 s per bridged pair with resampling.
    min_num_points : int
        If the (resampled) path has fewer points, points are inserted uniformly by arc length so that it has at
        least this many (>= 3, so that there is an interior point to inflate). A DirectLine bridge is only the
        two witness points, so without this it would have nothing to inflate. Inserted points lie on segments
        that were densely collision-checked; an inserted point that the inflator nevertheless finds in
        collision is skipped.
    skip_covered_points : bool
        If ``True``, a path point already inside an existing or staged region is not inflated (it would mostly
        reproduce that region). Default ``False``: the paper inflates every point in binary order.
    max_inflations : int or None
        Budget: at most this many inflations in this call (``None``: the whole order).
    skip_invalid_seeds : bool
        If ``True`` (default), a path point at which the inflator raises an input error (other than a seed in
        collision, which is always skipped) or a solver error is skipped too and recorded in ``failed_indices``,
        e.g. IRIS-ZO's "centre within ``configuration_space_margin`` of an obstacle" for a bridge point that grazes
        an obstacle, or a maximum-volume-ellipsoid failure on a tiny region. One bad path point then costs one
        inflation, not the whole run (if no chain forms, the pair is recorded as failed, as in Algorithm 1 line
        24). ``False``: such an error stops the run (:class:`ParallelInflationError`); errors of any other type
        always do.
    endpoint_tolerance : float
        Tolerance of the checks ``q_0 in R_a`` and ``q_{m-1} in R_b`` (configuration units).
    """

    batch_size: int = 8
    max_step: float | None = None
    max_step_fraction: float | None = 0.0075
    min_num_points: int = 9
    skip_covered_points: bool = False
    max_inflations: int | None = None
    skip_invalid_seeds: bool = True
    endpoint_tolerance: float = 1e-6

    def __post_init__(self) -> None:
        if isinstance(self.batch_size, bool) or int(self.batch_size) != self.batch_size or self.batch_size < 1:
            raise InvalidInputError(f"BinaryInflationOptions.batch_size must be a positive integer, "
                                    f"got {self.batch_size!r}")
        if self.max_step is not None and not (np.isfinite(self.max_step) and self.max_step > 0):
            raise InvalidInputError(f"BinaryInflationOptions.max_step must be positive and finite or None, "
                                    f"got {self.max_step!r}")
        if self.max_step_fraction is not None and not (
            np.isfinite(self.max_step_fraction) and 0 < self.max_step_fraction <= 1
        ):
            raise InvalidInputError(f"BinaryInflationOptions.max_step_fraction must be in (0, 1] or None, "
                                    f"got {self.max_step_fraction!r}")
        if int(self.min_num_points) != self.min_num_points or self.min_num_points < 3:
            raise InvalidInputError(f"BinaryInflationOptions.min_num_points must be an integer >= 3, "
                                    f"got {self.min_num_points!r}")
        if self.max_inflations is not None and (int(self.max_inflations) != self.max_inflations
                                                or self.max_inflations < 1):
            raise InvalidInputError(f"BinaryInflationOptions.max_inflations must be a positive integer or None, "
                                    f"got {self.max_inflations!r}")
        if not (np.isfinite(self.endpoint_tolerance) and self.endpoint_tolerance >= 0):
            raise InvalidInputError(f"BinaryInflationOptions.endpoint_tolerance must be >= 0, "
                                    f"got {self.endpoint_tolerance!r}")


class BinaryInflationStatus(enum.Enum):
    """Outcome of :func:`binary_inflation`."""

    CONNECTED = "connected"
    """``R_a`` and ``R_b`` were connected; the chain's new regions were committed (Algorithm 3, line 9)."""
    ALREADY_CONNECTED = "already_connected"
    """``R_a`` and ``R_b`` were already in one component; nothing was inflated."""
    PATH_EXHAUSTED = "path_exhausted"
    """Every interior path point was tried without connecting; nothing was committed."""
    BUDGET_EXHAUSTED = "budget_exhausted"
    """``max_inflations`` was reached without connecting; nothing was committed."""


@dataclasses.dataclass(frozen=True)
class BinaryInflationResult:
    """Result of :func:`binary_inflation` (Algorithm 3's ``(Connected, R_P)`` and its statistics).

    Attributes
    ----------
    status : BinaryInflationStatus
    committed : tuple of InflationResult
        ``R_P = L_s ∩ R_staged``: the new regions on the shortest overlap chain, in chain order from ``R_a`` to
        ``R_b``, each with the inflator's certificate. Empty unless ``connected``.
    committed_ids : tuple of int
        Their ids in ``graph``.
    chain : tuple of int
        The whole shortest overlap chain ``L_s`` (Eq. 10) in ``graph``, from ``R_a``'s id to ``R_b``'s id (old
        regions included). Empty unless connected.
    graph : RegionGraph or None
        A new graph: the input graph plus exactly the committed regions, with their LP-verified overlap edges
        (the discarded staged regions removed). ``None`` unless ``status is CONNECTED``. The input graph is never
        modified.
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

    def __repr__(self) -> str:
        return (f"BinaryInflationResult(status={self.status.name}, committed {len(self.committed)} of "
                f"{len(self.staged)} inflated, chain {list(self.chain) if len(self.chain) <= 8 else len(self.chain)}"
                f", path {len(self.path)} points, skipped {len(self.skipped_indices)}, failed "
                f"{len(self.failed_indices)}, batches {self.num_batches}, {_repr.seconds(self.seconds)})")

    def summary(self) -> str:
        """A few lines: status, regions committed / inflated, batches and times."""
        s = _repr.seconds
        return "\n".join([
            f"BinaryInflation: {self.status.name}",
            f"  path: {len(self.path)} points; inflated {self.num_inflations}, skipped (covered) "
            f"{len(self.skipped_indices)}, failed {len(self.failed_indices)}; batches (I): {self.num_batches}",
            f"  committed: {len(self.committed)} regions, ids {list(self.committed_ids)}; chain {list(self.chain)}",
            f"  time: inflation {s(self.seconds_inflation)}, connectivity {s(self.seconds_connectivity)}, total "
            f"{s(self.seconds)}",
        ])

    @property
    def connected(self) -> bool:
        """Algorithm 3's ``Connected`` flag."""
        return self.status in (BinaryInflationStatus.CONNECTED, BinaryInflationStatus.ALREADY_CONNECTED)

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
    """``BinaryMidpointOrder`` (Algorithm 3, line 1; Section III.C): the order in which path points are inflated.

    Start from the index interval ``[0, m-1]`` of the path ``P = (q_0, ..., q_{m-1})`` (Eq. 9). Repeatedly take
    the interval ``[u, v]`` of largest span ``v - u`` (ties: the leftmost), emit its midpoint
    ``t = floor((u + v) / 2)`` and split it into ``[u, t]`` and ``[t, v]``, until no interval has an interior
    point. The end points ``0`` and ``m-1`` are never emitted: ``q_0`` lies in ``R_a`` and ``q_{m-1}`` in ``R_b``,
    which are already regions (inflating there would mostly reproduce them).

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
    if isinstance(m, bool) or int(m) != m or m < 0:
        raise InvalidInputError(f"binary_midpoint_order: m must be a non-negative integer, got {m!r}")
    m = int(m)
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
    """``ConsecutiveBatches(O)`` (Algorithm 3, line 3): split the order into consecutive batches of ``batch_size``.

    Examples
    --------
    >>> consecutive_batches([4, 2, 6, 1, 3], 2)
    [[4, 2], [6, 1], [3]]
    """
    if isinstance(batch_size, bool) or int(batch_size) != batch_size or batch_size < 1:
        raise InvalidInputError(f"consecutive_batches: batch_size must be a positive integer, got {batch_size!r}")
    order = [int(k) for k in order]
    b = int(batch_size)
    return [order[i:i + b] for i in range(0, len(order), b)]


def resample_path(path, *, max_step: float | None = None, min_num_points: int = 3) -> np.ndarray:
    """Insert points along a piecewise-linear path (its own vertices are kept, in order).

    Each segment ``q_i -> q_{i+1}`` of length ``L_i`` is split into ``ceil(L_i / h)`` equal pieces with
    ``h = max_step``; when the path would still have fewer than ``min_num_points`` points (or ``max_step`` is
    ``None`` and it has fewer), ``h`` is lowered to ``L / (min_num_points - 1)`` with ``L`` the total length, which
    guarantees at least ``min_num_points`` points. Consecutive duplicate points are dropped first.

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
    pieces = np.maximum(1, np.ceil(seg / h - 1e-12)).astype(np.int64) if np.isfinite(h) else np.ones_like(seg,
                                                                                                       np.int64)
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
    raise InvalidInputError(f"binary_inflation: {name} must be a region id or an HPolyhedron, got {type(R)!r}")


def default_domain(inflator: Any) -> HPolyhedron:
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


# ------------------------------------------------------------------------------------------------ Algorithm 3
def binary_inflation(
    path,
    R_a: "int | HPolyhedron",
    R_b: "int | HPolyhedron",
    graph: "RegionGraph",
    inflator: Any,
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
    new regions' pairs are LP-tested); as soon as ``R_a`` and ``R_b`` are connected, commit only the staged regions
    on the shortest overlap chain (Eq. 10) and discard the others. If the order runs out first, nothing is
    committed.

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
        How batches are inflated (see :mod:`gcsbridge.bridging.parallel`); ``None`` creates a process pool sized
        to the machine for this call and shuts it down at the end.
    rng : int, Generator or None
        One stream is spawned per point of the binary order (keyed by its position), so the regions do not depend
        on the executor or on the batch size.
    callback : callable, optional
        Called with a :class:`BatchEvent` after each batch.

    Returns
    -------
    BinaryInflationResult

    Raises
    ------
    InvalidInputError
        If the path has the wrong dimension, does not start in ``R_a`` or end in ``R_b``, or a region is unknown.
    ParallelInflationError
        If an inflation raised; nothing is committed and ``graph`` is unchanged.
    """
    t_start = time.perf_counter()
    options = BinaryInflationOptions() if options is None else options
    if not isinstance(options, BinaryInflationOptions):
        raise InvalidInputError(f"binary_inflation: options must be BinaryInflationOptions, got {type(options)!r}")
    dim = graph.dim
    if dim is None:
        raise InvalidInputError("binary_inflation: the graph has no regions")
    P = as_configs(path, dim=dim, name="path")
    if P.shape[0] < 1:
        raise InvalidInputError("binary_inflation: the path has no points")
    a = _resolve_region_id(graph, R_a, "R_a")
    b = _resolve_region_id(graph, R_b, "R_b")
    tol = options.endpoint_tolerance
    if not graph.region(a).contains(P[0], tol=tol):
        raise InvalidInputError("binary_inflation: the path's first point q_0 is not in R_a")
    if not graph.region(b).contains(P[-1], tol=tol):
        raise InvalidInputError("binary_inflation: the path's last point q_{m-1} is not in R_b")
    gen = as_rng(rng)
    dom = default_domain(inflator) if domain is None else domain
    if not isinstance(dom, HPolyhedron) or dom.ambient_dimension != dim:
        raise InvalidInputError(f"binary_inflation: domain must be an HPolyhedron of dimension {dim}")

    max_step = options.max_step
    if max_step is None and options.max_step_fraction is not None:
        lo, hi = dom.bounding_box()
        max_step = float(options.max_step_fraction * np.linalg.norm(hi - lo))
    Q = resample_path(P, max_step=max_step, min_num_points=options.min_num_points)
    order = binary_midpoint_order(Q.shape[0])  # line 1
    streams = gen.spawn(len(order)) if order else []

    def finish(status, *, committed=(), committed_ids=(), chain=(), out_graph=None, staged=(), inflated=(),
               skipped=(), failed=(), num_batches=0, t_inf=0.0, t_con=0.0) -> BinaryInflationResult:
        return BinaryInflationResult(
            status=status, committed=tuple(committed), committed_ids=tuple(committed_ids), chain=tuple(chain),
            graph=out_graph, staged=tuple(staged), path=Q, order=tuple(order), inflated_indices=tuple(inflated),
            skipped_indices=tuple(skipped), failed_indices=tuple(failed), num_batches=num_batches,
            seconds_inflation=t_inf, seconds_connectivity=t_con, seconds=time.perf_counter() - t_start)

    if graph.connected(a, b):
        return finish(BinaryInflationStatus.ALREADY_CONNECTED, chain=graph.shortest_overlap_path(a, b))

    t0 = time.perf_counter()
    tmp = graph.copy()  # line 2: G_tmp = G ∪ R_staged, staged regions added incrementally
    t_con = time.perf_counter() - t0
    t_inf = 0.0
    staged: dict[int, InflationResult] = {}
    staged_order: list[InflationResult] = []
    inflated: list[int] = []
    skipped: list[int] = []
    failed: list[int] = []
    budget = len(order) if options.max_inflations is None else min(len(order), int(options.max_inflations))
    num_batches = 0
    runner, owned = (None, False)
    position = 0  # next position in the order
    try:
        while position < len(order) and len(inflated) < budget:
            # line 3: the next consecutive batch of the order (covered points dropped if asked)
            batch: list[tuple[int, int]] = []  # (position in order, path index)
            while position < len(order) and len(batch) < options.batch_size and len(inflated) + len(batch) < budget:
                k = order[position]
                if options.skip_covered_points and tmp.region_containing(Q[k]) is not None:
                    skipped.append(k)
                else:
                    batch.append((position, k))
                position += 1
            if not batch:
                continue
            if runner is None:
                runner, owned = resolve_executor(executor, inflator)
            tasks = [InflationTask(index=pos, path_index=k, seed=Q[k].copy(), domain=dom, rng=streams[pos])
                     for pos, k in batch]
            # line 4: R_new <- ParallelInflation(M)
            t0 = time.perf_counter()
            outcomes = run_inflation_tasks(inflator, tasks, runner, skip_invalid_seeds=options.skip_invalid_seeds)
            t_inf += time.perf_counter() - t0
            num_batches += 1
            inflated.extend(k for _, k in batch)
            new = [o.result for o in outcomes if o.result is not None]
            failed.extend(o.path_index for o in outcomes if o.result is None)
            for o in outcomes:
                if o.result is None:
                    log.info("binary_inflation: path point %d skipped (%s)", o.path_index, o.reason)
            # lines 5-7: stage, update G_tmp incrementally, ConnectivityCheck
            t0 = time.perf_counter()
            ids = tmp.add_regions([r.region for r in new], seeds=[np.asarray(r.seed, float) for r in new]) \
                if new else []
            for i, r in zip(ids, new):
                staged[i] = r
                staged_order.append(r)
            now_connected = tmp.connected(a, b)
            t_con += time.perf_counter() - t0
            _emit(callback, BatchEvent("inflation_batch", num_batches, tuple(k for _, k in batch), len(new),
                                       now_connected))
            if now_connected:
                # line 8: L_s <- ShortestOverlapPath(G_tmp, R_a, R_b); line 9: commit L_s ∩ R_staged only
                t0 = time.perf_counter()
                chain = tmp.shortest_overlap_path(a, b)
                keep = [i for i in chain if i in staged]
                discard = [i for i in staged if i not in set(keep)]
                if discard:
                    tmp.remove_regions(discard)
                t_con += time.perf_counter() - t0
                return finish(BinaryInflationStatus.CONNECTED, committed=[staged[i] for i in keep],
                              committed_ids=keep, chain=chain, out_graph=tmp, staged=staged_order,
                              inflated=inflated, skipped=skipped, failed=failed, num_batches=num_batches,
                              t_inf=t_inf, t_con=t_con)
    finally:
        if owned and runner is not None:
            runner.shutdown()
    status = (BinaryInflationStatus.BUDGET_EXHAUSTED if len(inflated) >= budget and budget < len(order)
              else BinaryInflationStatus.PATH_EXHAUSTED)
    return finish(status, staged=staged_order, inflated=inflated, skipped=skipped, failed=failed,
                  num_batches=num_batches, t_inf=t_inf, t_con=t_con)
