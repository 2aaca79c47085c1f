"""The region overlap graph ``G = (V, E)`` of Eq. (2)–(4), kept up to date incrementally.

:class:`RegionGraph` holds the regions ``R = {R_1, ..., R_nr}`` (Eq. 1) with the seeds they were grown from,
and the overlap graph whose edges are the intersecting pairs (Eq. 4). It implements the graph steps of the
paper:

=================================================  =====================================================
paper                                              here
=================================================  =====================================================
Algorithm 1 line 3, ``BuildConnectivityGraph(R)``  ``RegionGraph(regions)`` / :meth:`RegionGraph.add_regions`
Algorithm 1 line 4, ``ConnectedComponents(G)``     :meth:`RegionGraph.components`
Algorithm 1 line 8, ``RankCrossComponentPairs``    :meth:`RegionGraph.rank_cross_component_pairs`
Algorithm 1 lines 19–20 (rebuild after a bridge)   :meth:`RegionGraph.add_regions` (only new pairs tested)
Algorithm 3 line 8, shortest overlap chain         :meth:`RegionGraph.shortest_overlap_path`
=================================================  =====================================================

Where the paper rebuilds the whole graph after every change (Algorithm 1, lines 19–20), adding ``k`` regions
to a graph of ``N`` tests only the ``k N + k (k - 1) / 2`` new pairs, each first by a bounding-box test (boxes
are computed once per region and cached) and only then by an LP. Region ids are stable: a new region gets
``max(ids) + 1`` (over all ids ever used), and ids are never reused after :meth:`RegionGraph.remove_regions`.
"""

from __future__ import annotations

import bisect
import collections
import dataclasses
import time
import warnings
from typing import Any, Iterable, Mapping, Sequence

import networkx as nx
import numpy as np

from ._validation import check_scalar
from .errors import InvalidInputError
from .overlap import WitnessPoints, box_distance, box_overlap_matrix, closest_points_qp, decide_pairs
from .overlap import witness_points as overlap_witness_points
from .sets import HPolyhedron
from .typing import as_config

__all__ = ["CandidatePair", "RegionGraph"]


@dataclasses.dataclass(frozen=True)
class CandidatePair:
    """A cross-component region pair with its witness points (one entry of ``L``, Algorithm 1 line 8).

    Attributes
    ----------
    i, j : int
        Region ids ``a = i < b = j`` of the pair ``(R_a, R_b)``, in different connected components.
    distance : float
        Euclidean distance ``d_ab = ||q_a - q_b||`` between the regions (configuration-space units).
    q_a, q_b : numpy.ndarray, shape (n,)
        Witness points (closest points), ``q_a ∈ R_i`` and ``q_b ∈ R_j`` (read-only).

    ``q_i`` and ``q_j`` are deprecated aliases of ``q_a`` and ``q_b`` (they warn; removed in gcsbridge 0.3).
    """

    i: int
    j: int
    distance: float
    q_a: np.ndarray
    q_b: np.ndarray

    @property
    def q_i(self) -> np.ndarray:
        """Deprecated alias of :attr:`q_a`."""
        _warn_renamed("CandidatePair.q_i", "CandidatePair.q_a")
        return self.q_a

    @property
    def q_j(self) -> np.ndarray:
        """Deprecated alias of :attr:`q_b`."""
        _warn_renamed("CandidatePair.q_j", "CandidatePair.q_b")
        return self.q_b

    def __repr__(self) -> str:
        return (f"CandidatePair(i={self.i}, j={self.j}, distance={self.distance:.6g}, "
                f"dim={np.shape(self.q_a)[0]})")


def _warn_renamed(old: str, new: str) -> None:
    warnings.warn(f"{old} is deprecated, use {new} (the paper's name; {old} goes away in gcsbridge 0.3)",
                  DeprecationWarning, stacklevel=3)


def _pair_key(pair) -> tuple[int, int]:
    if hasattr(pair, "i") and hasattr(pair, "j"):
        a, b = pair.i, pair.j
    else:
        try:
            a, b = pair
        except (TypeError, ValueError) as exc:
            raise InvalidInputError(
                f"failed_pairs: expected (i, j) pairs of region ids, got {pair!r}"
            ) from exc
    a, b = int(a), int(b)
    return (a, b) if a <= b else (b, a)


class RegionGraph:
    """Regions, their seeds and their overlap graph (Eq. 2–4), with incremental updates.

    Parameters
    ----------
    regions : iterable of HPolyhedron
        Initial regions (bounded, non-empty, one ambient dimension). Objects with ``.region`` and ``.seed``
        attributes (an :class:`~gcsbridge.iris.base.InflationResult`) are accepted too.
    seeds : sequence of array_like or None, optional
        The seed ``s_i`` each region was grown from (used by Eq. 6 to retract witness points); ``None``
        entries allowed.
    tol : float
        Intersection tolerance of :func:`gcsbridge.overlap.intersects` (default 1e-7, as Drake).
    solver : str
        LP solver for bounding boxes and intersection tests (default ``"highs"``: highspy).
    qp_solver : str
        CVXPY solver for the witness-point QPs (default ``"CLARABEL"``).
    qp_solver_options : mapping, optional
        Keywords for the QP solver.
    prefilter : bool
        Decide candidate pairs by :func:`gcsbridge.overlap.prefilter_pairs` certificates where possible before
        solving LPs. Off by default (an LP for every pair whose boxes overlap, as Drake): on random 7-D
        polytopes the certificates cost more than the LPs they save. The edges are the same either way.

    Attributes
    ----------
    num_lps : int
        Intersection LPs solved (pairs whose bounding boxes overlapped and that no cheap certificate decided).
    num_box_lps : int
        Bounding-box LPs solved (``2 n`` per region whose box was not cached).
    num_qps : int
        Witness-point QPs solved.
    num_pairs_pruned : int
        Pairs never given to a solver: decided by the bounding-box test or a prefilter certificate (no LP), or
        skipped by the box-distance lower bound in :meth:`rank_cross_component_pairs` (no QP).
    num_qps_pruned : int
        The part of ``num_pairs_pruned`` that is skipped QPs.
    seconds_lps, seconds_qps : float
        Time spent in intersection tests (boxes included) and in witness QPs.

    Examples
    --------
    >>> from gcsbridge.sets import HPolyhedron
    >>> boxes = [([0, 0], [2, 1]), ([1, 0], [3, 1]), ([5, 0], [6, 1])]
    >>> G = RegionGraph([HPolyhedron.from_box(lo, hi) for lo, hi in boxes])
    >>> G.edges(), G.components()
    ([(0, 1)], [frozenset({0, 1}), frozenset({2})])
    >>> best = G.rank_cross_component_pairs(max_pairs=1)[0]
    >>> (best.i, best.j, round(best.distance, 6))
    (1, 2, 2.0)
    """

    def __init__(self, regions: Iterable[HPolyhedron] = (), seeds: Sequence[Any] | None = None, *,
                 tol: float = 1e-7, solver: str = "highs", qp_solver: str = "CLARABEL",
                 qp_solver_options: Mapping[str, Any] | None = None, prefilter: bool = False) -> None:
        tol = check_scalar(tol, "RegionGraph: tol", float, min_val=0.0)
        if not isinstance(solver, str) or not isinstance(qp_solver, str):
            raise InvalidInputError("RegionGraph: solver and qp_solver must be strings")
        self.tol = tol
        self.solver = solver
        self.qp_solver = qp_solver
        self.qp_solver_options = dict(qp_solver_options or {})
        self.prefilter = bool(prefilter)
        self.dim: int | None = None
        self._regions: dict[int, HPolyhedron] = {}
        self._seeds: dict[int, np.ndarray | None] = {}
        self._boxes: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        self._graph = nx.Graph()
        self._next_id = 0
        self._witness: dict[tuple[int, int], WitnessPoints] = {}
        self._components: list[frozenset[int]] | None = None
        self._component_index: dict[int, int] | None = None
        self._stacked: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.num_lps = 0
        self.num_box_lps = 0
        self.num_qps = 0
        self.num_pairs_pruned = 0
        self.num_qps_pruned = 0
        self.seconds_lps = 0.0
        self.seconds_qps = 0.0
        regions = list(regions)
        if regions:
            self.add_regions(regions, seeds)
        elif seeds is not None and len(seeds) != 0:
            raise InvalidInputError(f"RegionGraph: {len(seeds)} seeds given for 0 regions")

    # ------------------------------------------------------------------ accessors
    def ids(self) -> list[int]:
        """Region ids in increasing order (stable; never reused)."""
        return list(self._regions)

    def region(self, i: int) -> HPolyhedron:
        """The region with id ``i``."""
        self._check_id(i)
        return self._regions[i]

    def seed(self, i: int) -> np.ndarray | None:
        """The seed region ``i`` was grown from (``None`` if unknown)."""
        self._check_id(i)
        s = self._seeds[i]
        return None if s is None else s.copy()

    def seed_or_center(self, i: int) -> np.ndarray:
        """The seed of region ``i`` or, when it is unknown, the region's Chebyshev centre (a point inside it).

        The default wherever an algorithm needs a point that region ``i`` surely contains (Eq. 6 retracts
        witness points toward it; results report one per region).
        """
        s = self.seed(i)
        return np.asarray(s, dtype=float) if s is not None else self.region(i).chebyshev_center()[0]

    @property
    def regions(self) -> list[HPolyhedron]:
        """Regions in id order."""
        return list(self._regions.values())

    @property
    def seeds(self) -> list[np.ndarray | None]:
        """Seeds in id order."""
        return [None if s is None else s.copy() for s in self._seeds.values()]

    def bounding_box(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Cached axis-aligned bounding box ``(lower, upper)`` of region ``i``."""
        self._check_id(i)
        lo, hi = self._boxes[i]
        return lo.copy(), hi.copy()

    def __len__(self) -> int:
        return len(self._regions)

    def __contains__(self, i: object) -> bool:
        return isinstance(i, (int, np.integer)) and int(i) in self._regions

    def __repr__(self) -> str:
        return (
            f"RegionGraph(regions={len(self)}, edges={self._graph.number_of_edges()}, "
            f"components={self.num_components}, dim={self.dim})"
        )

    @property
    def graph(self) -> nx.Graph:
        """The overlap graph (nodes = region ids, edges = intersecting pairs). Do not mutate it."""
        return self._graph

    def edges(self) -> list[tuple[int, int]]:
        """Intersecting pairs ``(i, j)``, ``i < j``, sorted (Eq. 4)."""
        return sorted((min(u, v), max(u, v)) for u, v in self._graph.edges())

    def _check_id(self, i) -> None:
        if not isinstance(i, (int, np.integer)) or int(i) not in self._regions:
            raise InvalidInputError(f"RegionGraph: no region with id {i!r} (ids: {self.ids()})")

    # ------------------------------------------------------------------ components (Algorithm 1, line 4)
    def _ensure_components(self) -> None:
        if self._components is None:
            comps = [frozenset(c) for c in nx.connected_components(self._graph)]
            comps.sort(key=min)
            self._components = comps
            self._component_index = {v: k for k, c in enumerate(comps) for v in c}

    def components(self) -> list[frozenset[int]]:
        """Connected components ``V = {v_1, ..., v_nc}`` (Eq. 3; Algorithm 1 line 4), sorted by smallest
        id."""
        self._ensure_components()
        return list(self._components)  # type: ignore[arg-type]

    @property
    def num_components(self) -> int:
        """``|V|``, the number of connected components (0 for an empty graph)."""
        self._ensure_components()
        return len(self._components)  # type: ignore[arg-type]

    def component_of(self, i: int) -> frozenset[int]:
        """The component containing region ``i``."""
        self._check_id(i)
        self._ensure_components()
        return self._components[self._component_index[int(i)]]  # type: ignore[index]

    def connected(self, i: int, j: int) -> bool:
        """``True`` iff regions ``i`` and ``j`` are in the same component."""
        self._check_id(i)
        self._check_id(j)
        self._ensure_components()
        return self._component_index[int(i)] == self._component_index[int(j)]  # type: ignore[index]

    # ------------------------------------------------------------------ point location
    def _stack(self):
        if self._stacked is None:
            ids = np.array(self.ids(), dtype=int)
            if len(ids):
                LO = np.array([self._boxes[i][0] for i in ids])
                HI = np.array([self._boxes[i][1] for i in ids])
            else:
                LO = HI = np.empty((0, self.dim or 0))
            self._stacked = (ids, LO, HI)
        return self._stacked

    def regions_containing(self, q, tol: float = 1e-9) -> list[int]:
        """Ids (increasing) of all regions with ``A q <= b + tol`` (bounding boxes prefilter, then rows)."""
        if self.dim is None:
            return []
        q = as_config(q, dim=self.dim, name="q")
        ids, LO, HI = self._stack()
        cand = np.all((LO <= q + tol) & (q <= HI + tol), axis=1)
        return [int(i) for i in ids[cand] if self._regions[int(i)].contains(q, tol=tol)]

    def region_containing(self, q, tol: float = 1e-9) -> int | None:
        """Smallest id of a region containing ``q`` (``R_s`` / ``R_g`` for a start / goal), or ``None``."""
        found = self.regions_containing(q, tol=tol)
        return found[0] if found else None

    # ------------------------------------------------------------------ incremental updates
    def _validate_new(self, regions, seeds):
        regions = list(regions)
        if seeds is None:
            seeds = [getattr(R, "seed", None) if not isinstance(R, HPolyhedron) else None for R in regions]
        else:
            seeds = list(seeds)
            if len(seeds) != len(regions):
                raise InvalidInputError(
                    f"RegionGraph: {len(seeds)} seeds given for {len(regions)} regions; they must match"
                )
        out_r: list[HPolyhedron] = []
        out_s: list[np.ndarray | None] = []
        dim = self.dim
        for k, (R, s) in enumerate(zip(regions, seeds)):
            if not isinstance(R, HPolyhedron) and isinstance(getattr(R, "region", None), HPolyhedron):
                R = R.region
            if not isinstance(R, HPolyhedron):
                raise InvalidInputError(
                    f"RegionGraph: region {k} is a {type(R).__name__}, not an HPolyhedron"
                )
            if dim is None:
                dim = R.ambient_dimension
            elif R.ambient_dimension != dim:
                raise InvalidInputError(
                    f"RegionGraph: region {k} has dimension {R.ambient_dimension}, the graph has dimension "
                    f"{dim}"
                )
            out_r.append(R)
            out_s.append(None if s is None else as_config(s, dim=dim, name=f"seeds[{k}]").copy())
        return out_r, out_s, dim

    def add_regions(self, regions: Iterable[HPolyhedron], seeds: Sequence[Any] | None = None) -> list[int]:
        """Add regions and their edges; returns their new ids (Algorithm 1 lines 19–20, incrementally).

        Only new-versus-existing and new-versus-new pairs are tested: a vectorized bounding-box overlap test,
        then one LP per candidate. Each new region's box costs ``2 n`` LPs once (cached).

        Raises
        ------
        InvalidInputError
            Not an HPolyhedron, mismatched dimensions or seed shapes.
        EmptySetError, UnboundedSetError
            A region is empty or unbounded (its bounding box does not exist). Nothing is added then.
        """
        new_r, new_s, dim = self._validate_new(regions, seeds)
        if not new_r:
            return []
        t0 = time.perf_counter()
        boxes = []
        for k, R in enumerate(new_r):
            cached = R.has_cached_bounding_box()
            try:
                lo, hi = R.bounding_box(solver=self.solver)
            except InvalidInputError as exc:
                raise type(exc)(f"RegionGraph.add_regions: region {k}: {exc}") from exc
            if not cached:
                self.num_box_lps += 2 * R.ambient_dimension
            boxes.append((lo, hi))
        # all validated: commit
        self.dim = dim
        old_ids, old_LO, old_HI = self._stack()
        new_ids = list(range(self._next_id, self._next_id + len(new_r)))
        self._next_id += len(new_r)
        for i, R, s, bx in zip(new_ids, new_r, new_s, boxes):
            self._regions[i] = R
            self._seeds[i] = s
            self._boxes[i] = bx
            self._graph.add_node(i)
        new_LO = np.array([bx[0] for bx in boxes])
        new_HI = np.array([bx[1] for bx in boxes])
        pairs: list[tuple[int, int]] = []
        if len(old_ids):
            M = box_overlap_matrix(
                old_LO, old_HI, new_LO, new_HI, 2.0 * self.tol
            )  # as intersects(): gaps <= 2 tol
            I, J = np.nonzero(M)
            pairs += [(int(old_ids[a]), new_ids[c]) for a, c in zip(I.tolist(), J.tolist())]
        if len(new_ids) > 1:
            M = np.triu(box_overlap_matrix(new_LO, new_HI, new_LO, new_HI, 2.0 * self.tol), 1)
            I, J = np.nonzero(M)
            pairs += [(new_ids[a], new_ids[c]) for a, c in zip(I.tolist(), J.tolist())]
        num_new_pairs = len(old_ids) * len(new_ids) + len(new_ids) * (len(new_ids) - 1) // 2
        if pairs:
            involved = sorted({v for pr in pairs for v in pr})
            pos = {v: k for k, v in enumerate(involved)}
            local = [self._regions[v] for v in involved]
            I = np.array([pos[a] for a, _ in pairs])
            J = np.array([pos[c] for _, c in pairs])
            hits, n_lps = decide_pairs(local, I, J, self.tol, solver=self.solver, prefilter=self.prefilter)
            self.num_lps += n_lps
            self.num_pairs_pruned += num_new_pairs - n_lps
            self._graph.add_edges_from(pr for pr, hit in zip(pairs, hits.tolist()) if hit)
        else:
            self.num_pairs_pruned += num_new_pairs
        self._invalidate()
        self.seconds_lps += time.perf_counter() - t0
        return new_ids

    def remove_regions(self, ids: Iterable[int]) -> None:
        """Remove regions (and their edges and cached witness pairs). Remaining ids do not change.

        Raises
        ------
        InvalidInputError
            An id is not in the graph (nothing is removed then).
        """
        ids = [int(i) if isinstance(i, (int, np.integer)) else i for i in ids]
        for i in ids:
            self._check_id(i)
        gone = set(ids)
        for i in gone:
            del self._regions[i]
            del self._seeds[i]
            del self._boxes[i]
            self._graph.remove_node(i)
        self._witness = {k: w for k, w in self._witness.items() if k[0] not in gone and k[1] not in gone}
        if not self._regions:
            self.dim = None
        self._invalidate()

    def _invalidate(self) -> None:
        self._components = None
        self._component_index = None
        self._stacked = None

    def copy(self) -> "RegionGraph":
        """A copy that shares the (immutable) regions, boxes and cached witness pairs; counters are copied."""
        new = RegionGraph.__new__(RegionGraph)
        new.__dict__.update(self.__dict__)
        new._regions = dict(self._regions)
        new._seeds = dict(self._seeds)
        new._boxes = dict(self._boxes)
        new._graph = self._graph.copy()
        new._witness = dict(self._witness)
        new.qp_solver_options = dict(self.qp_solver_options)
        return new

    # ------------------------------------------------------------------ witness pairs (Algorithm 1, line 8)
    def witness_points(self, i: int, j: int) -> WitnessPoints:
        """Closest points of regions ``i`` and ``j`` (``p ∈ R_i``, ``q ∈ R_j``), cached per pair.

        Intersecting pairs (edges) give distance 0 via :func:`gcsbridge.overlap.witness_points`; others one
        QP.
        """
        self._check_id(i)
        self._check_id(j)
        i, j = int(i), int(j)
        if i == j:
            raise InvalidInputError("RegionGraph.witness_points: i and j must differ")
        a, b = min(i, j), max(i, j)
        w = self._witness.get((a, b))
        if w is None:
            t0 = time.perf_counter()
            if self._graph.has_edge(a, b):
                w = overlap_witness_points(self._regions[a], self._regions[b], solver=self.qp_solver,
                        solver_options=self.qp_solver_options or None, tol=self.tol, lp_solver=self.solver)
            else:
                w = closest_points_qp(self._regions[a], self._regions[b], solver=self.qp_solver,
                                      solver_options=self.qp_solver_options or None)
                self.num_qps += 1
            self.seconds_qps += time.perf_counter() - t0
            self._witness[(a, b)] = w
        if (a, b) == (i, j):
            return w
        return WitnessPoints(q_a=w.q_b, q_b=w.q_a, distance=w.distance)

    def rank_cross_component_pairs(
        self, failed_pairs: Iterable[Any] = (), *, max_pairs: int | None = None
    ) -> list[CandidatePair]:
        """``L ← RankCrossComponentPairs(R, V, FailedPairs)`` — Algorithm 1, line 8.

        All pairs ``(i, j)``, ``i < j``, of regions in different components and not in ``failed_pairs``
        (unordered), with their witness points, in ascending distance (ties by ``(i, j)``).

        Pruning: the distance between two regions is at least the distance between their bounding boxes. Pairs
        are visited in ascending box distance; once ``max_pairs`` pairs are known and the next box distance
        exceeds the ``max_pairs``-th best distance, no remaining pair can enter the list and its QP is skipped
        (counted in ``num_qps_pruned``). With ``max_pairs=None`` every cross pair is needed, so every QP is
        solved (each pair's result is cached, so a later call with the same regions solves none again).

        Parameters
        ----------
        failed_pairs : iterable of (int, int) or CandidatePair
            ``FailedPairs`` of Algorithm 1 (order within a pair does not matter).
        max_pairs : int, optional
            Return only the ``max_pairs`` closest pairs (>= 0).

        Returns
        -------
        list of CandidatePair
        """
        max_pairs = check_scalar(
            max_pairs, "rank_cross_component_pairs: max_pairs", int, min_val=0, optional=True
        )
        failed = {_pair_key(p) for p in failed_pairs}
        ids, LO, HI = self._stack()
        if len(ids) < 2 or max_pairs == 0:
            return []
        self._ensure_components()
        label = np.array([self._component_index[int(i)] for i in ids])  # type: ignore[index]
        A, B = np.triu_indices(len(ids), 1)
        keep = label[A] != label[B]
        A, B = A[keep], B[keep]
        if failed:
            I_ids, J_ids = ids[A], ids[B]
            mask = np.array([(int(a), int(b)) not in failed for a, b in zip(I_ids, J_ids)], dtype=bool)
            A, B = A[mask], B[mask]
        if len(A) == 0:
            return []
        lb = box_distance(LO[A], HI[A], LO[B], HI[B])
        I_ids, J_ids = ids[A], ids[B]
        order = np.lexsort((J_ids, I_ids, lb))
        best: list[tuple[float, int, int, WitnessPoints]] = []
        evaluated = 0
        slack = 1e-9  # box LPs and QPs are accurate to ~1e-9: never prune a pair that could tie
        for k in order.tolist():
            if max_pairs is not None and len(best) >= max_pairs and lb[k] > best[max_pairs - 1][0] + slack:
                break
            i, j = int(I_ids[k]), int(J_ids[k])
            w = self.witness_points(i, j)
            evaluated += 1
            bisect.insort(best, (w.distance, i, j, w), key=lambda t: (t[0], t[1], t[2]))
            if max_pairs is not None and len(best) > max_pairs:
                best.pop()
        skipped = len(order) - evaluated
        self.num_qps_pruned += skipped
        self.num_pairs_pruned += skipped
        return [CandidatePair(i=i, j=j, distance=d, q_a=w.q_a, q_b=w.q_b) for d, i, j, w in best]

    # ------------------------------------------------------------------ paths (Algorithm 3, line 8)
    def shortest_overlap_path(self, i: int, j: int) -> list[int]:
        """Fewest-hop chain of overlapping regions from ``i`` to ``j`` (Algorithm 3, line 8; Eq. 10).

        Breadth-first search visiting neighbours in increasing id order, so the result is deterministic: among
        all shortest chains the one found first in that order.

        Raises
        ------
        InvalidInputError
            Unknown id, or ``i`` and ``j`` are not connected.
        """
        self._check_id(i)
        self._check_id(j)
        i, j = int(i), int(j)
        if i == j:
            return [i]
        parent = {i: i}
        queue = collections.deque([i])
        while queue:
            u = queue.popleft()
            for v in sorted(self._graph.adj[u]):
                if v in parent:
                    continue
                parent[v] = u
                if v == j:
                    path = [j]
                    while path[-1] != i:
                        path.append(parent[path[-1]])
                    return path[::-1]
                queue.append(v)
        raise InvalidInputError(f"shortest_overlap_path: regions {i} and {j} are not connected")
