"""Graph preprocessing for GCS: drop edges that no simple ``s``-``t`` path can use.

Marcucci et al. 2023, Appendix A.2 (Drake's ``GraphOfConvexSetsOptions.preprocessing``). Edge ``(u, v)`` is
kept iff the LP below is feasible: flows ``f, g in [0, 1]^E``, ``f`` carries one unit from ``s`` to ``u`` and
``g`` one unit from ``v`` to ``t`` (conservation elsewhere), and at every vertex ``w``
``sum_in f_w + sum_in g_w <= 1`` with equality to ``0`` at ``w = v`` (so the two pieces plus ``(u, v)`` can
form a simple path). The LP is a relaxation, so the test is conservative: some useless edges may survive; no
useful edge is removed. First the edges outside the set reachable from ``s`` and co-reachable from ``t`` are
dropped by two breadth-first searches (cheap and exact).

All LPs share one constraint matrix; only a few row bounds change per edge, so the model is passed to HiGHS
once and re-solved warm (``highspy``); other LP solvers go through :func:`scipy.optimize.linprog`.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Sequence

import networkx as nx
import numpy as np
import scipy.optimize
import scipy.sparse as sp

from ..errors import InvalidInputError, SolverError
from .relaxation import SOURCE, TARGET

__all__ = ["PreprocessingResult", "preprocess_edges", "reachable_edges"]


@dataclasses.dataclass(frozen=True)
class PreprocessingResult:
    """Kept edges and counts.

    Attributes
    ----------
    edges : tuple of (int, int)
        Edges kept, in input order.
    num_pruned_reachability, num_pruned_lp : int
        Edges removed by the reachability test and by the LP test.
    num_lps : int
    seconds : float
    """

    edges: tuple[tuple[int, int], ...]
    num_pruned_reachability: int
    num_pruned_lp: int
    num_lps: int
    seconds: float


def reachable_edges(edges: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
    """Edges ``(u, v)`` with ``u`` reachable from ``SOURCE`` and ``TARGET`` reachable from ``v``; none into
    ``s``."""
    G = nx.DiGraph()
    G.add_nodes_from([SOURCE, TARGET])
    G.add_edges_from(edges)
    fwd = nx.descendants(G, SOURCE) | {SOURCE}
    bwd = nx.ancestors(G, TARGET) | {TARGET}
    return [(u, v) for (u, v) in edges if u in fwd and v in bwd and v != SOURCE and u != TARGET]


def preprocess_edges(edges: Sequence[tuple[int, int]], *, solver: str = "highs") -> PreprocessingResult:
    """Remove edges that no simple ``s``-``t`` path can use (Marcucci et al. 2023, App. A.2).

    Parameters
    ----------
    edges : sequence of (int, int)
        Directed edges over region ids ``>= 0``, :data:`SOURCE` and :data:`TARGET`.
    solver : str
        ``"highs"`` (highspy, warm re-solves) or a :func:`scipy.optimize.linprog` method.

    Returns
    -------
    PreprocessingResult
    """
    t0 = time.perf_counter()
    edges = [(int(u), int(v)) for u, v in edges]
    kept = reachable_edges(edges)
    n_reach = len(edges) - len(kept)
    if not kept:
        return PreprocessingResult((), n_reach, 0, 0, time.perf_counter() - t0)
    lp = _PiecesLP.of(kept)
    keep = _run_highspy(lp) if solver.lower() == "highs" else _run_linprog(lp, solver)
    out = tuple(ed for ed, k in zip(kept, keep) if k)
    return PreprocessingResult(out, n_reach, int((~keep).sum()), lp.E, time.perf_counter() - t0)


@dataclasses.dataclass(frozen=True)
class _PiecesLP:
    """The feasibility LP of App. A.2 shared by every edge, in node indices (``s``, ``t`` and the regions).

    Columns ``[f (E); g (E)]`` in ``[0, 1]``; rows ``[f conservation (nV); g conservation (nV); capacity
    (nV)]`` with bounds ``lo <= A x <= hi``: both flows conserved (0), ``sum_in f_w + sum_in g_w <= 1``.
    :meth:`bounds` sets the few row bounds of one edge's test.
    """

    A: sp.csc_matrix
    lo: np.ndarray
    hi: np.ndarray
    nV: int
    s: int
    t: int
    tl: np.ndarray
    hd: np.ndarray

    @classmethod
    def of(cls, kept: Sequence[tuple[int, int]]) -> "_PiecesLP":
        nodes = sorted({u for e in kept for u in e} | {SOURCE, TARGET})
        idx = {v: k for k, v in enumerate(nodes)}
        nV, E = len(nodes), len(kept)
        tl = np.array([idx[u] for u, _ in kept])
        hd = np.array([idx[v] for _, v in kept])
        e = np.arange(E)
        In = sp.csr_matrix((np.ones(E), (hd, e)), shape=(nV, E))
        Inc = In - sp.csr_matrix((np.ones(E), (tl, e)), shape=(nV, E))
        Z = sp.csr_matrix((nV, E))
        A = sp.vstack([sp.hstack([Inc, Z]), sp.hstack([Z, Inc]), sp.hstack([In, In])], format="csc")
        lo = np.concatenate([np.zeros(2 * nV), np.full(nV, -np.inf)])
        hi = np.concatenate([np.zeros(2 * nV), np.ones(nV)])
        return cls(A, lo, hi, nV, idx[SOURCE], idx[TARGET], tl, hd)

    @property
    def E(self) -> int:
        return int(self.tl.size)

    def bounds(self, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Row bounds of the test of edge ``k = (u, v)``: ``f`` carries one unit ``s -> u``, ``g`` one unit
        ``v -> t``, and ``v`` is entered by neither piece."""
        u, v, s, t, nV = int(self.tl[k]), int(self.hd[k]), self.s, self.t, self.nV
        rlo, rhi = self.lo.copy(), self.hi.copy()
        if u != s:
            rlo[s] = rhi[s] = -1.0  # f leaves s ...
            rlo[u] = rhi[u] = 1.0  # ... and ends at u
        if v != t:
            rlo[nV + v] = rhi[nV + v] = -1.0  # g leaves v ...
            rlo[nV + t] = rhi[nV + t] = 1.0  # ... and ends at t
        rhi[2 * nV + v] = 0.0  # v is entered by neither piece
        return rlo, rhi


def _run_linprog(lp: _PiecesLP, solver: str) -> np.ndarray:
    """Keep-mask of the edges by one :func:`scipy.optimize.linprog` call per edge (method ``solver``)."""
    E, A = lp.E, lp.A
    keep = np.ones(E, dtype=bool)
    for k in range(E):
        rlo, rhi = lp.bounds(k)
        eq = rlo == rhi
        ub = ~eq & np.isfinite(rhi)
        res = scipy.optimize.linprog(
            np.zeros(2 * E), A_ub=A[ub], b_ub=rhi[ub], A_eq=A[eq], b_eq=rhi[eq], bounds=(0, 1),
            method=solver,
        )
        if res.status == 2:
            keep[k] = False
        elif res.status != 0:
            raise SolverError(f"preprocess_edges: linprog({solver}) status {res.status}: {res.message}")
    return keep


def _run_highspy(pieces: _PiecesLP) -> np.ndarray:
    """Keep-mask of the edges: the model goes to HiGHS once, each edge's test is a warm re-solve with new row
    bounds."""
    A, E = pieces.A, pieces.E
    try:
        import highspy
    except ImportError as exc:  # pragma: no cover
        raise InvalidInputError("preprocess_edges: solver='highs' needs highspy") from exc
    try:  # the raw binding does not print HiGHS's banner
        from highspy._core import _Highs as _H
    except ImportError:  # pragma: no cover
        _H = highspy.Highs
    h = _H()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("presolve", "off")
    inf = highspy.kHighsInf
    lp = highspy.HighsLp()
    lp.num_col_ = 2 * E
    lp.num_row_ = A.shape[0]
    lp.col_cost_ = np.zeros(2 * E)
    lp.col_lower_ = np.zeros(2 * E)
    lp.col_upper_ = np.ones(2 * E)
    rlo0, rhi0 = pieces.bounds(0)
    lp.row_lower_ = np.where(np.isfinite(rlo0), rlo0, -inf)
    lp.row_upper_ = np.where(np.isfinite(rhi0), rhi0, inf)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.start_ = A.indptr.astype(np.int32)
    lp.a_matrix_.index_ = A.indices.astype(np.int32)
    lp.a_matrix_.value_ = A.data.astype(float)
    h.passModel(lp)
    keep = np.ones(E, dtype=bool)
    rows = np.arange(A.shape[0], dtype=np.int32)
    for k in range(E):
        rlo, rhi = pieces.bounds(k)
        h.changeRowsBounds(rows.size, rows, np.where(np.isfinite(rlo), rlo, -inf),
                           np.where(np.isfinite(rhi), rhi, inf))
        h.run()
        st = h.getModelStatus()
        if st == highspy.HighsModelStatus.kInfeasible:
            keep[k] = False
        elif st != highspy.HighsModelStatus.kOptimal:
            raise SolverError(f"preprocess_edges: HiGHS returned {h.modelStatusToString(st)}")
    return keep
