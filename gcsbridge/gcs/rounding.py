"""Rounding the GCS relaxation: candidate paths from the flows, and the convex restriction on each path.

Marcucci et al. 2023, Sec. 4.2 ("randomized rounding") as in Drake's ``SolveShortestPath``: repeated
depth-first searches from ``s`` that pick each next edge with probability proportional to its flow ``phi_e``
(edges with ``phi_e <= flow_tolerance`` or into an already visited vertex are skipped); dead ends are popped.
The candidate set always starts with the greedy largest-flow path (:func:`max_flow_path`, Drake's
``GetSolutionPath``). Each distinct ``s``-``t`` path then gets its *convex restriction*, the trajectory
program with the region sequence fixed (a small SOCP), solved on its own (:func:`solve_convex_restrictions`);
the cheapest is the rounded solution.

Why the candidate set matters (``docs/algorithms/gcs_trajopt.md`` §5, the corridor of
``tests/data/gcs_corridor3d_boxes.npz``): when many region paths are optimal (a straight segment that runs
through the common intersection of several regions) and the time cost of an idle segment is only ``h_min`` per
unit of flow, the relaxation's optimal flow is split over all optimal paths *and* over near-zero-cost
circulations between overlapping regions. A flow-weighted random walk then mostly draws long detours through
those circulations and can miss every optimal path, although the largest-flow path is optimal. Keeping the
largest-flow path as a candidate, a fixed default seed, and solving every restriction on its own (exact
per-path costs instead of one joint program solved to a tolerance on the sum) make the rounding deterministic
and never worse than the largest-flow path.
"""

from __future__ import annotations

import dataclasses
import heapq
import time
import warnings
from typing import Any, Mapping, MutableMapping, Sequence

import numpy as np

from ..errors import InvalidInputError
from .conic import ConicBuilder, ConicProgram, Coo, block_diag, hsum, kron, sel
from .relaxation import SOURCE, TARGET, Formulation, add_vertex_costs

__all__ = ["sample_paths", "max_flow_path", "cheapest_relaxed_path", "relaxed_edge_costs",
           "RestrictionSolution", "restriction_program", "solve_convex_restrictions", "DEFAULT_ROUNDING_SEED"]

_OK = ("optimal", "optimal_inaccurate")

_MAX_CACHED_RESTRICTIONS = 512

DEFAULT_ROUNDING_SEED = 0
"""Seed of the rounding when ``rng=None`` (Drake's ``GraphOfConvexSetsOptions.rounding_seed`` default)."""


def max_flow_path(edges: Sequence[tuple[int, int]], phi: np.ndarray) -> tuple[int, ...]:
    """Follow the largest outgoing flow from ``s`` without revisiting (Drake's ``GetSolutionPath``).

    Ties are broken by the lower edge index. Returns the region sequence (``s`` and ``t`` removed), or ``()``
    when the greedy walk reaches a vertex whose every successor was visited.
    """
    out: dict[int, list[int]] = {}
    for k, (u, _) in enumerate(edges):
        out.setdefault(u, []).append(k)
    path, v, seen = [], SOURCE, {SOURCE}
    while v != TARGET:
        cand = [k for k in out.get(v, ()) if edges[k][1] not in seen]
        if not cand:
            return ()
        k = max(cand, key=lambda k: phi[k])
        v = edges[k][1]
        seen.add(v)
        if v != TARGET:
            path.append(v)
    return tuple(path)


def relaxed_edge_costs(form: Formulation, Y: np.ndarray) -> np.ndarray:
    """``c(y_e)`` for every edge with a tail region (rows of ``Y`` that are not NaN), 0 for source edges.

    Path length and time are 1-homogeneous, so ``c(y_e)`` is the perspective cost the relaxation pays on
    ``e``.
    """
    Y = np.asarray(Y, dtype=float)
    out = np.zeros(Y.shape[0])
    m = ~np.isnan(Y).any(axis=1)
    if np.any(m):
        out[m] = form.vertex_cost(Y[m])
    return out


def cheapest_relaxed_path(edges: Sequence[tuple[int, int]], phi: np.ndarray, edge_costs: np.ndarray,
                          flow_tolerance: float = 1e-5) -> tuple[int, ...]:
    """Shortest ``s``-``t`` path when edge ``e`` costs the relaxation's cost per unit of flow,
    ``c~_e / phi_e``.

    Only edges with ``phi_e > flow_tolerance`` are used (Dijkstra; the weights are nonnegative). When the
    relaxation is tight, the flow is a mixture of optimal paths and each edge's unit cost is the average
    segment cost of the paths through it, so this path is a second deterministic candidate beside
    :func:`max_flow_path` that does not depend on how the flow happens to be split.
    """
    phi = np.asarray(phi, dtype=float)
    unit = np.maximum(np.asarray(edge_costs, dtype=float), 0.0) / np.maximum(phi, 1e-300)
    w = np.where(phi > flow_tolerance, unit, np.inf)
    out: dict[int, list[tuple[int, float]]] = {}
    for k, (u, v) in enumerate(edges):
        if np.isfinite(w[k]):
            out.setdefault(u, []).append((v, float(w[k])))
    dist = {SOURCE: 0.0}
    prev: dict[int, int] = {}
    heap = [(0.0, 0, SOURCE)]
    tie = 1
    done = set()
    while heap:
        d, _, u = heapq.heappop(heap)
        if u in done:
            continue
        done.add(u)
        if u == TARGET:
            break
        for v, wk in out.get(u, ()):
            nd = d + wk
            if nd < dist.get(v, np.inf):
                dist[v] = nd
                prev[v] = u
                heapq.heappush(heap, (nd, tie, v))
                tie += 1
    if TARGET not in done:
        return ()
    path = []
    v = prev[TARGET]
    while v != SOURCE:
        path.append(v)
        v = prev[v]
    return tuple(reversed(path))


def sample_paths(
    edges: Sequence[tuple[int, int]],
    phi: np.ndarray,
    rng: np.random.Generator,
    *,
    max_rounded_paths: int = 5,
    max_rounding_trials: int = 100,
    flow_tolerance: float = 1e-5,
    include_max_flow: bool = True,
    edge_costs: np.ndarray | None = None,
) -> list[tuple[int, ...]]:
    """Candidate paths: the largest-flow path, the cheapest path under the relaxation's unit edge costs (when
    ``edge_costs`` is given), then randomized forward searches weighted by flow (Sec. 4.2).

    Parameters
    ----------
    edges : sequence of (tail, head)
        Directed edges; :data:`SOURCE` / :data:`TARGET` mark the endpoints.
    phi : numpy.ndarray, shape (E,)
        Relaxed flows ``phi_e``.
    rng : numpy.random.Generator
    max_rounded_paths : int
        Distinct randomized paths to find at most (the largest-flow path comes on top of these).
    max_rounding_trials : int
        Number of depth-first searches at most.
    flow_tolerance : float
        Edges with ``phi_e <= flow_tolerance`` are never taken by the randomized searches.
    include_max_flow : bool
        Put :func:`max_flow_path` first (default True; Drake's rounding does not, which is why it can miss the
        relaxation's optimal path when the flow is split).
    edge_costs : numpy.ndarray, shape (E,), optional
        The relaxation's cost ``c~_e`` on each edge (``c(y_e)`` of its tail copy, 0 on source edges); adds
        :func:`cheapest_relaxed_path` as the second candidate.

    Returns
    -------
    list of tuple of int
        Distinct region sequences (``s`` and ``t`` removed), in the order found.
    """
    phi = np.asarray(phi, dtype=float)
    if phi.shape != (len(edges),):
        raise InvalidInputError(f"sample_paths: phi has shape {phi.shape}, expected ({len(edges)},)")
    fixed = [max_flow_path(edges, phi)] if include_max_flow else []
    if edge_costs is not None:
        fixed.append(cheapest_relaxed_path(edges, phi, edge_costs, flow_tolerance))
    paths: list[tuple[int, ...]] = []
    seen: set[tuple[int, ...]] = set()
    for p in fixed:
        if p and p not in seen:
            paths.append(p)
            seen.add(p)
    out = _flow_adjacency(edges, phi, flow_tolerance)
    found = 0
    num_draws = len(out) + 2  # a search pushes every vertex at most once: at most this many draws
    for _ in range(int(max_rounding_trials)):
        if found >= max_rounded_paths:
            break
        path = _random_search(out, iter(rng.random(num_draws).tolist()))
        if path is None:
            break  # no s-t path in the support of phi
        if path not in seen:
            seen.add(path)
            paths.append(path)
            found += 1
    return paths


def _flow_adjacency(edges: Sequence[tuple[int, int]], phi: np.ndarray,
                    flow_tolerance: float) -> dict[int, list[tuple[int, float]]]:
    """Successors ``(head, phi_e)`` of every tail over the edges with ``phi_e > flow_tolerance``, in edge
    order (plain Python floats: small graphs, many steps)."""
    out: dict[int, list[tuple[int, float]]] = {}
    for k, (u, v) in enumerate(edges):
        if phi[k] > flow_tolerance:
            out.setdefault(u, []).append((v, float(phi[k])))
    return out


def _random_search(out: Mapping[int, list[tuple[int, float]]], draws) -> tuple[int, ...] | None:
    """One randomized depth-first search from ``s`` (Sec. 4.2): each step takes an edge to an unvisited vertex
    with probability ``phi_e / sum(phi)`` (one uniform draw from ``draws`` per step, as Drake does); a dead
    end is popped and stays visited. Returns the region sequence, or ``None`` when the search exhausts
    ``s``."""
    visited = {SOURCE}
    stack = [SOURCE]
    while stack and stack[-1] != TARGET:
        cand = [(v, w) for v, w in out.get(stack[-1], ()) if v not in visited]
        if not cand:
            stack.pop()
            continue
        x = next(draws) * sum(w for _, w in cand)
        acc = 0.0
        nxt = cand[-1][0]
        for v, w in cand:
            acc += w
            if x < acc:
                nxt = v
                break
        visited.add(nxt)
        stack.append(nxt)
    if not stack:
        return None
    return tuple(stack[1:-1])


@dataclasses.dataclass(frozen=True)
class RestrictionSolution:
    """Convex restriction on one region path.

    Attributes
    ----------
    path : tuple of int
        Region sequence.
    status : str
        Solver status (CVXPY's strings).
    cost : float
        ``sum_i c(x_i)`` evaluated at the solution (``nan`` unless solved).
    X : numpy.ndarray or None, shape (len(path), dx)
        Vertex values ``(p_0..p_N, h)`` per region.
    solver : str
        The solver (and settings) that answered, from the fallback chain of :mod:`gcsbridge.gcs.conic`.
    """

    path: tuple[int, ...]
    status: str
    cost: float
    X: np.ndarray | None
    solver: str = ""

    @property
    def success(self) -> bool:
        """The solver answered with a solution (status ``optimal`` or ``optimal_inaccurate``)."""
        return self.status in _OK

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success` (goes away in gcsbridge 0.3)."""
        warnings.warn("RestrictionSolution.ok is deprecated, use .success (the name every result uses; "
                      ".ok goes away in gcsbridge 0.3)", DeprecationWarning, stacklevel=2)
        return self.success


def _restriction_template(form: Formulation, M: int) -> ConicProgram:
    """Everything of a length-``M`` restriction that does not depend on the regions: continuity, endpoints,
    costs."""
    dx = form.dx
    bld = ConicBuilder()
    XO = bld.variable(M * dx)
    if M > 1:
        j = np.arange(M - 1)
        C = hsum(kron(sel(j, j, (M - 1, M)), form.coo("L")), -kron(sel(j, j + 1, (M - 1, M)), form.coo("F")))
        bld.eq([(C, XO)], rows=C.shape[0])
    n = form.dim
    bld.eq([(form.coo("first", 0).shift(shape=(n, M * dx)), XO)], rows=n,
           param_b=[(i, ("q_start", i, 1.0)) for i in range(n)])
    bld.eq([(form.coo("last", 0).shift(cols=(M - 1) * dx, shape=(n, M * dx)), XO)], rows=n,
           param_b=[(i, ("q_goal", i, 1.0)) for i in range(n)])
    add_vertex_costs(bld, form, XO, M, None)
    return bld.build()


def restriction_program(form: Formulation, path: Sequence[int]) -> ConicProgram:
    """The convex restriction on one region path as a conic program with parameters ``q_start``, ``q_goal``.

    Variables ``x_j = (p_0..p_N, h)`` of the ``j``-th region of the path (first ``len(path) dx`` variables,
    then the cost epigraphs): ``H_{v_j} x_j <= g_{v_j}``, ``L x_j = F x_{j+1}`` (continuity),
    ``first(x_0) = q_s``, ``last(x_M) = q_g``, objective ``sum_j c(x_j)``. The region-independent rows are
    built once per path length (:func:`_restriction_template`); only the vertex-set rows ``H_{v_j}`` are
    stacked per path.
    """
    M = len(path)
    tmpl = form.cached(("restriction", M), lambda: _restriction_template(form, M))
    Hb = block_diag([form.vertex_set_coo(v) for v in path])
    Hp = Coo(Hb.r, Hb.c, Hb.v, (Hb.shape[0], tmpl.num_vars)).tocsc()
    return tmpl.with_nonneg_rows(Hp, np.concatenate([form.g[v] for v in path]))


def solve_convex_restrictions(
    form: Formulation,
    paths: Sequence[tuple[int, ...]],
    q_start: np.ndarray,
    q_goal: np.ndarray,
    *,
    solver: str,
    solver_options: Mapping[str, Any] | None = None,
    cache: MutableMapping[tuple[int, ...], ConicProgram] | None = None,
) -> tuple[list[RestrictionSolution], float, float]:
    """Convex restriction (the trajectory program on a fixed region sequence) for each path, each solved on
    its own.

    Every path is its own program (:func:`restriction_program`), so each cost is that path's optimum to the
    solver's tolerance and paths are ranked by their exact costs (a joint block-separable program solved to a
    tolerance on the *sum* of the costs could misrank two paths). ``cache`` (path -> program) keeps the built
    programs between calls: a later query only writes the new ``q_s``, ``q_g``.

    Returns
    -------
    solutions : list of RestrictionSolution
        In the order of ``paths``.
    build_seconds, solve_seconds : float
    """
    build = solve = 0.0
    out = []
    params = {"q_start": np.asarray(q_start, dtype=float), "q_goal": np.asarray(q_goal, dtype=float)}
    dx = form.dx
    for p in paths:
        p = tuple(int(v) for v in p)
        t0 = time.perf_counter()
        prog = cache.get(p) if cache is not None else None
        if prog is None:
            prog = restriction_program(form, p)
            if cache is not None:
                if len(cache) >= _MAX_CACHED_RESTRICTIONS:
                    cache.pop(next(iter(cache)))  # oldest first
                cache[p] = prog
        build += time.perf_counter() - t0
        res = prog.solve(solver, solver_options, params)
        build += res.setup_seconds
        solve += res.solve_seconds
        if not res.success:
            out.append(RestrictionSolution(p, res.status, float("nan"), None, res.solver))
            continue
        X = res.x[: len(p) * dx].reshape(len(p), dx)
        out.append(RestrictionSolution(p, res.status, float(form.vertex_cost(X).sum()), X, res.solver))
    return out, build, solve
