"""Rounding the GCS relaxation: randomized forward path search and the convex restriction on each path.

Marcucci et al. 2023, Sec. 4.2 ("randomized rounding") as in Drake's ``SolveShortestPath``: repeated depth-first
searches from ``s`` that pick each next edge with probability proportional to its flow ``phi_e`` (edges with
``phi_e <= flow_tolerance`` or into an already visited vertex are skipped); dead ends are popped. Each distinct
``s``-``t`` path found then gets its *convex restriction*: the trajectory program with the region sequence fixed,
which is a small SOCP; the cheapest successful restriction is the rounded solution.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Mapping, Sequence

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..errors import InvalidInputError
from .relaxation import SOURCE, TARGET, Formulation, _block_diag, _cost_expression, solve_cvxpy

__all__ = ["sample_paths", "RestrictionSolution", "solve_convex_restrictions"]

_OK = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)


def sample_paths(
    edges: Sequence[tuple[int, int]],
    phi: np.ndarray,
    rng: np.random.Generator,
    *,
    max_rounded_paths: int = 5,
    max_rounding_trials: int = 100,
    flow_tolerance: float = 1e-5,
) -> list[tuple[int, ...]]:
    """Randomized forward path search weighted by flow (Marcucci et al. 2023, Sec. 4.2).

    Parameters
    ----------
    edges : sequence of (tail, head)
        Directed edges; :data:`SOURCE` / :data:`TARGET` mark the endpoints.
    phi : numpy.ndarray, shape (E,)
        Relaxed flows ``phi_e``.
    rng : numpy.random.Generator
    max_rounded_paths : int
        Stop once this many distinct paths are found.
    max_rounding_trials : int
        Number of depth-first searches at most.
    flow_tolerance : float
        Edges with ``phi_e <= flow_tolerance`` are never taken.

    Returns
    -------
    list of tuple of int
        Distinct region sequences (``s`` and ``t`` removed), in the order found.
    """
    phi = np.asarray(phi, dtype=float)
    if phi.shape != (len(edges),):
        raise InvalidInputError(f"sample_paths: phi has shape {phi.shape}, expected ({len(edges)},)")
    # adjacency restricted to edges with flow above the tolerance; plain Python floats (small graphs, many steps)
    out: dict[int, list[tuple[int, float]]] = {}
    for k, (u, v) in enumerate(edges):
        if phi[k] > flow_tolerance:
            out.setdefault(u, []).append((v, float(phi[k])))
    paths: list[tuple[int, ...]] = []
    seen: set[tuple[int, ...]] = set()
    for _ in range(int(max_rounding_trials)):
        if len(paths) >= max_rounded_paths:
            break
        visited = {SOURCE}
        stack = [SOURCE]
        while stack and stack[-1] != TARGET:
            cand = [(v, w) for v, w in out.get(stack[-1], ()) if v not in visited]
            if not cand:
                stack.pop()  # dead end: the vertex stays visited
                continue
            # pick an edge with probability phi_e / sum(phi) (one uniform draw, as Drake does)
            x = float(rng.random()) * sum(w for _, w in cand)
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
            break  # no s-t path in the support of phi
        path = tuple(stack[1:-1])
        if path not in seen:
            seen.add(path)
            paths.append(path)
    return paths


@dataclasses.dataclass(frozen=True)
class RestrictionSolution:
    """Convex restriction on one region path.

    Attributes
    ----------
    path : tuple of int
        Region sequence.
    status : str
        CVXPY status.
    cost : float
        ``sum_i c(x_i)`` (``nan`` unless solved).
    X : numpy.ndarray or None, shape (len(path), dx)
        Vertex values ``(p_0..p_N, h)`` per region.
    """

    path: tuple[int, ...]
    status: str
    cost: float
    X: np.ndarray | None

    @property
    def ok(self) -> bool:
        return self.status in _OK


def _restriction_problem(form: Formulation, paths: Sequence[tuple[int, ...]], q_start, q_goal):
    """One CVXPY problem holding the restrictions of all ``paths`` side by side (block-separable)."""
    dx = form.dx
    verts = [v for p in paths for v in p]
    M = len(verts)
    X = cp.Variable(M * dx)
    cons = [_block_diag([form.H[v] for v in verts]) @ X <= np.concatenate([form.g[v] for v in verts])]
    starts = np.concatenate([[0], np.cumsum([len(p) for p in paths])[:-1]]).astype(int)
    ends = starts + np.array([len(p) for p in paths]) - 1
    # consecutive vertices of a path: L x_j = F x_{j+1}
    inner = np.array([j for s, e in zip(starts, ends) for j in range(s, e)], dtype=int)
    L, F = form.continuity()
    if inner.size:
        Sj = sp.csr_matrix((np.ones(inner.size), (np.arange(inner.size), inner)), shape=(inner.size, M))
        Sj1 = sp.csr_matrix((np.ones(inner.size), (np.arange(inner.size), inner + 1)), shape=(inner.size, M))
        cons.append(sp.kron(Sj, L, format="csr") @ X == sp.kron(Sj1, F, format="csr") @ X)
    P = len(paths)
    Ss = sp.csr_matrix((np.ones(P), (np.arange(P), starts)), shape=(P, M))
    Se = sp.csr_matrix((np.ones(P), (np.arange(P), ends)), shape=(P, M))
    cons.append(sp.kron(Ss, form.first(0), format="csr") @ X == np.tile(q_start, P))
    cons.append(sp.kron(Se, form.last(0), format="csr") @ X == np.tile(q_goal, P))
    obj, extra = _cost_expression(form, X, M, None)
    return cp.Problem(cp.Minimize(obj), cons + extra), X, starts


def solve_convex_restrictions(
    form: Formulation,
    paths: Sequence[tuple[int, ...]],
    q_start: np.ndarray,
    q_goal: np.ndarray,
    *,
    solver: str,
    solver_options: Mapping[str, Any] | None = None,
) -> tuple[list[RestrictionSolution], float, float]:
    """Convex restriction (the trajectory program on a fixed region sequence) for each path.

    All paths are first solved together as ONE block-separable program (one compilation, one solve; its optimum is
    the optimum of every block). If that joint program is not solved (some path is infeasible), each path is solved
    on its own so that the feasible ones still count.

    Returns
    -------
    solutions : list of RestrictionSolution
        In the order of ``paths``.
    build_seconds, solve_seconds : float
    """
    if not paths:
        return [], 0.0, 0.0
    t0 = time.perf_counter()
    prob, X, starts = _restriction_problem(form, paths, q_start, q_goal)
    build = time.perf_counter() - t0
    status, secs, comp, _ = solve_cvxpy(prob, solver, solver_options)
    build += comp
    if status in _OK:
        Xv = np.asarray(X.value).reshape(-1, form.dx)
        out = []
        for p, s in zip(paths, starts):
            Xp = Xv[s : s + len(p)]
            out.append(RestrictionSolution(tuple(p), status, float(form.vertex_cost(Xp).sum()), Xp))
        return out, build, secs
    if len(paths) == 1:
        return [RestrictionSolution(tuple(paths[0]), status, float("nan"), None)], build, secs
    out = []
    for p in paths:
        sols, b, s = solve_convex_restrictions(form, [p], q_start, q_goal, solver=solver, solver_options=solver_options)
        out += sols
        build += b
        secs += s
    return out, build, secs
