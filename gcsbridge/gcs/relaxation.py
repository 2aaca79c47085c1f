"""The GCS shortest-path program in matrix form: vertex sets, costs, its convex relaxation and the exact MICP.

Notation (Marcucci, Petersen, von Wrangel, Tedrake 2023, "Motion planning around obstacles with convex
optimization", Sec. 4–5): region ``R_i = {q : A_i q <= b_i}`` becomes vertex ``i`` with variable
``x_i = (p_0, ..., p_N, h)`` (control-point-major, ``dx = n (N + 1) + 1``) and set

    X_i = {x : A_i p_k <= b_i (k = 0..N),  h_min <= h <= h_max,  lb h <= N (p_{k+1} - p_k) <= ub h}

written once as the sparse matrix inequality ``H_i x <= g_i`` (:func:`vertex_set_matrix`). The source ``s`` and
target ``t`` are the fixed points ``q_s``, ``q_g``; edge ``s -> i`` exists for every region containing ``q_s`` and
edge ``i -> t`` for every region containing ``q_g``.

Convex relaxation (Marcucci et al. 2023; Drake's ``SolveShortestPath`` with ``convex_relaxation``): per
edge ``e = (u, v)`` a flow ``phi_e in [0, 1]`` and perspective copies ``y_e`` (of ``x_u``) and ``z_e`` (of
``x_v``):

* perspective sets:        ``H_u y_e <= phi_e g_u``,  ``H_v^set z_e <= phi_e g_v^set`` (the velocity rows of the
  head copy are implied for the flow through ``v`` by its outgoing copies)
* edge constraints:        ``last(y_e) = first(z_e)`` (position, and path derivatives up to ``continuity_order``),
  ``first(z_e) = phi_e q_s`` on source edges, ``last(y_e) = phi_e q_g`` on target edges
* flow conservation:       ``sum_out phi - sum_in phi = [v = s] - [v = t]``; degree ``sum_in phi_v <= 1``
* spatial conservation:    ``sum_in z_e = sum_out y_e`` at every region vertex
* two-cycle cuts (u <-> w): ``sum_out phi_u - phi_uw - phi_wu >= 0`` and
  ``H_u^set (sum_out y_u - y_uw - z_wu) <= (sum_out phi_u - phi_uw - phi_wu) g_u^set``
* objective:               ``sum_e c~(y_e, phi_e)`` with the perspective of the vertex cost of ``u``:
  ``a sum_k ||Δy_k|| + b y_h`` (+ energy ``w sum_k ||Δy_k||^2 / phi_e`` as a rotated cone).

With ``phi`` boolean the same program is the exact mixed-integer formulation. Every group of constraints above is
one block of sparse rows of the conic standard form (:mod:`gcsbridge.gcs.conic`, no modelling layer, no Python loop
over vertices or edges), and ``q_s``, ``q_g`` are parameters written into the stored matrix, so a second query on
the same map and the same source/target regions re-uses the built program.
"""

from __future__ import annotations

import dataclasses
import logging
import time
from typing import Sequence

import numpy as np
import scipy.sparse as sp

from ..errors import InvalidInputError
from ..sets import HPolyhedron
from .bezier import derivative_matrix, difference_matrix
from .conic import ConicBuilder, Coo, block_diag, coo, eye, hsum, kron, sel

__all__ = [
    "SOURCE",
    "TARGET",
    "Formulation",
    "vertex_set_matrix",
    "GcsConvexProgram",
    "RelaxationSolution",
    "add_vertex_costs",
]

SOURCE = -1
"""Vertex id of the source point ``q_s`` in edge lists."""
TARGET = -2
"""Vertex id of the target point ``q_g`` in edge lists."""

_OK = ("optimal", "optimal_inaccurate")
log = logging.getLogger(__name__)
_SHARED: dict[tuple, dict] = {}
# ``W_v = sum_out y_e`` and ``psi_v = sum_out phi_e`` have their own variables (fewer nonzeros in the two-cycle
# cuts: each cut touches 3 vectors instead of the whole out-neighbourhood; on dense maps it halves the nonzeros).


def vertex_set_matrix(
    region: HPolyhedron,
    order: int,
    h_min: float,
    h_max: float,
    velocity_lower: np.ndarray | None = None,
    velocity_upper: np.ndarray | None = None,
) -> tuple[sp.csr_matrix, np.ndarray]:
    """The vertex set ``X_i`` as ``H x <= g`` for ``x = (p_0, ..., p_N, h)``.

    Rows, in order: ``(I_{N+1} ⊗ A_i) p <= 1 ⊗ b_i`` (every control point in the region), ``h <= h_max``,
    ``-h <= -h_min``, and the velocity bounds of Drake's ``AddVelocityBounds``: for every derivative control point
    ``N (p_{k+1} - p_k) - ub h <= 0`` and ``-N (p_{k+1} - p_k) + lb h <= 0`` (only finite bounds). All rows
    except the region rows and the ``h`` bounds are homogeneous, so the perspective ``H y <= phi g`` is exact.

    Parameters
    ----------
    region : HPolyhedron
        ``R_i = {q : A_i q <= b_i}`` in ``R^n``.
    order : int
        Bézier order ``N``.
    h_min, h_max : float
        Duration bounds of the segment (s).
    velocity_lower, velocity_upper : numpy.ndarray, shape (n,), optional
        Per-axis velocity bounds (units/s); ``-inf`` / ``inf`` entries are skipped.

    Returns
    -------
    H : scipy.sparse.csr_matrix, shape (r, n (N + 1) + 1)
    g : numpy.ndarray, shape (r,)
    """
    A, b = region.A, region.b
    m, n = A.shape
    N = int(order)
    K = N + 1
    dx = n * K + 1
    blocks = []
    rhs = []
    Hr = np.zeros((K * m, dx))  # (I_K ⊗ A) p <= 1 ⊗ b, built densely (small) and converted once
    for k in range(K):
        Hr[k * m : (k + 1) * m, k * n : (k + 1) * n] = A
    blocks.append(Hr)
    rhs.append(np.tile(b, K))
    eh = np.zeros((2, dx))
    eh[0, -1], eh[1, -1] = 1.0, -1.0
    blocks.append(eh)
    rhs.append(np.array([h_max, -h_min]))
    if N >= 1 and (velocity_lower is not None or velocity_upper is not None):
        D = np.zeros((N * n, dx))  # derivative control points of r': N (p_{k+1} - p_k)
        idx = np.arange(N * n)
        D[idx, idx] = -N
        D[idx, idx + n] = N
        axis = np.tile(np.arange(n), N)
        for sign, bound in ((1.0, velocity_upper), (-1.0, velocity_lower)):
            if bound is None:
                continue
            bound = np.asarray(bound, dtype=float)
            keep = np.isfinite(bound[axis])
            if not np.any(keep):
                continue
            rows = sign * D[keep]
            rows[:, -1] = -sign * bound[axis][keep]
            blocks.append(rows)
            rhs.append(np.zeros(int(keep.sum())))
    return sp.csr_matrix(np.vstack(blocks)), np.concatenate(rhs)


@dataclasses.dataclass(frozen=True)
class Formulation:
    """Everything about the vertices that does not depend on the graph: per-region ``(H_i, g_i)`` and cost data.

    Attributes
    ----------
    dim, order : int
        ``n`` and ``N``; ``dx = n (N + 1) + 1`` is the vertex-variable size.
    H, g : tuple
        Vertex sets ``H_i x <= g_i`` (:func:`vertex_set_matrix`).
    path_length_weight, time_weight, energy_weight : float
        ``a``, ``b`` and the energy weight ``w`` (already squared when Drake's quirk is requested).
    continuity_order : int
        Path derivatives ``r^(d)``, ``d = 1..continuity_order``, are continuous across edges (position always).
    num_set_rows : tuple of int
        Per region, how many leading rows of ``H_i`` describe ``R_i^(N+1) x [h_min, h_max]`` (the rest are the
        homogeneous velocity rows). The two-cycle cuts use only these rows, as Drake does.
    """

    dim: int
    order: int
    H: tuple
    g: tuple
    path_length_weight: float
    time_weight: float
    energy_weight: float
    continuity_order: int
    num_set_rows: tuple = ()

    @property
    def dx(self) -> int:
        return self.dim * (self.order + 1) + 1

    @property
    def h_index(self) -> int:
        return self.dim * (self.order + 1)

    @property
    def num_regions(self) -> int:
        return len(self.H)

    # ---- small selector matrices, all (rows, dx), built once per formulation
    def cached(self, key, build):
        """``build()`` memoized under ``key``: on this (immutable) formulation, or, for the matrices that depend only
        on the dimensions and cost weights (selectors, restriction templates; ``key[0] != "H_coo"``), in a small
        module-level cache shared by all formulations with the same signature (a new map costs no rebuild)."""
        if key[0] == "H_coo":
            cache = self.__dict__.setdefault("_cache", {})
        else:
            sig = (self.dim, self.order, self.continuity_order, self.path_length_weight, self.time_weight,
                   self.energy_weight)
            cache = _SHARED.get(sig)
            if cache is None:
                if len(_SHARED) >= 16:
                    _SHARED.pop(next(iter(_SHARED)))
                cache = _SHARED[sig] = {}
        if key not in cache:
            cache[key] = build()
        return cache[key]

    def _pad(self, M: sp.spmatrix) -> sp.csr_matrix:
        return sp.hstack([M, sp.csr_matrix((M.shape[0], 1))], format="csr")

    def diff(self) -> sp.csr_matrix:
        """``Δp_k = p_{k+1} - p_k`` for ``k = 0..N-1``, stacked, shape ``(N n, dx)``."""
        return self.cached(("diff",), lambda: self._pad(difference_matrix(self.order, self.dim)))

    def first(self, d: int = 0) -> sp.csr_matrix:
        """First control point of ``r^(d)``, shape ``(n, dx)``."""
        return self.cached(("first", d), lambda: self._pad(derivative_matrix(self.order, self.dim, d)[: self.dim]))

    def last(self, d: int = 0) -> sp.csr_matrix:
        """Last control point of ``r^(d)``, shape ``(n, dx)``."""
        def build():
            M = derivative_matrix(self.order, self.dim, d)
            return self._pad(M[M.shape[0] - self.dim :])

        return self.cached(("last", d), build)

    def continuity(self) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """``(L, F)`` with ``L x_u = F x_v`` the edge constraints (position and path derivatives)."""
        return self.cached(("continuity",), lambda: (
            sp.vstack([self.last(d) for d in range(self.continuity_order + 1)], format="csr"),
            sp.vstack([self.first(d) for d in range(self.continuity_order + 1)], format="csr")))

    def vertex_cost(self, X: np.ndarray) -> np.ndarray:
        """The cost of each vertex value, rows of ``X`` (shape ``(m, dx)``), evaluated in numpy."""
        X = np.atleast_2d(X)
        n, N = self.dim, self.order
        P = X[:, : n * (N + 1)].reshape(X.shape[0], N + 1, n)
        dP = np.diff(P, axis=1)
        cost = self.time_weight * X[:, self.h_index]
        if self.path_length_weight:
            cost = cost + self.path_length_weight * np.linalg.norm(dP, axis=2).sum(axis=1)
        if self.energy_weight:
            cost = cost + self.energy_weight * np.sum(dP**2, axis=(1, 2))
        return cost


def _block_diag(blocks: Sequence[sp.spmatrix], shape_cols: int | None = None) -> sp.csr_matrix:
    if not blocks:
        return sp.csr_matrix((0, shape_cols or 0))
    return sp.block_diag(blocks, format="csr")


def _coo_of(form: Formulation, name: str, *args) -> Coo:
    """Cached triplets of ``form.<name>(*args)`` (``"diff"``, ``"first"``, ``"last"``) or of ``form.continuity()``
    (``"L"``, ``"F"``)."""
    def build():
        if name in ("L", "F"):
            return coo(form.continuity()[0 if name == "L" else 1])
        return coo(getattr(form, name)(*args))

    return form.cached(("coo", name) + args, build)


def _vertex_set_coo(form: Formulation, v: int, nrows: int | None = None) -> Coo:
    """Cached triplets of the first ``nrows`` rows of ``H_v`` (all rows when ``None``)."""
    full = form.cached(("H_coo", v), lambda: coo(form.H[v]))
    if nrows is None or nrows >= full.shape[0]:
        return full
    return form.cached(("H_coo", v, nrows), lambda: full.rows_below(nrows))


def add_vertex_costs(builder: ConicBuilder, form: Formulation, y_off: int, num: int,
                     phi_off: int | None = None) -> None:
    """Objective ``sum_e c(y_e)`` of ``num`` stacked vertex copies at ``x[y_off:]`` (perspective when ``phi_off``).

    * time: ``b h`` (linear);
    * path length (Drake's ``AddPathLengthCost``): an epigraph variable ``t_{e,k} >= ||p_{k+1} - p_k||`` per
      segment of every copy, one second-order cone ``(t, Δp)`` each (the norm is 1-homogeneous, so this is also
      its perspective);
    * energy ``w sum_k ||Δp_k||^2``: ``l_e phi_e >= ||W_e||^2`` as the cone ``||(2 W_e, l_e - phi_e)|| <= l_e +
      phi_e`` (``phi_e = 1`` without perspective).
    """
    n, N, dx = form.dim, form.order, form.dx
    if num == 0:
        return
    if form.time_weight:
        c = np.zeros(dx)
        c[form.h_index] = form.time_weight
        builder.cost(y_off, np.tile(c, num))
    if N < 1 or not (form.path_length_weight or form.energy_weight):
        return
    D = kron(eye(num), _coo_of(form, "diff"))  # (num N n, num dx), row e N n + k n + axis
    if form.path_length_weight:
        C = num * N
        t_off = builder.variable(C)
        builder.cost(t_off, np.full(C, form.path_length_weight))
        i = np.arange(C)
        Mt = sel(i * (n + 1), i, (C * (n + 1), C))
        r = np.arange(C * n)
        builder.soc([(Mt, t_off), (D.remap_rows((r // n) * (n + 1) + 1 + r % n, C * (n + 1)), y_off)],
                    size=n + 1, count=C)
    if form.energy_weight:
        m = N * n
        l_off = builder.variable(num)
        builder.cost(l_off, np.full(num, form.energy_weight))
        e = np.arange(num)
        size = m + 2
        top, bot = e * size, e * size + m + 1
        Ml = sel(np.concatenate([top, bot]), np.concatenate([e, e]), (num * size, num))
        r = np.arange(num * m)
        W2 = D.remap_rows((r // m) * size + 1 + r % m, num * size).scale(2.0)
        terms = [(Ml, l_off), (W2, y_off)]
        const = None
        if phi_off is not None:
            Mp = sel(np.concatenate([top, bot]), np.concatenate([e, e]), (num * size, num),
                     vals=np.concatenate([np.ones(num), -np.ones(num)]))
            terms.append((Mp, phi_off))
        else:
            const = np.zeros(num * size)
            const[top], const[bot] = 1.0, -1.0
        builder.soc(terms, const, size=size, count=num)


@dataclasses.dataclass(frozen=True)
class RelaxationSolution:
    """Solution of the relaxed (or mixed-integer) GCS program.

    Attributes
    ----------
    status : str
        CVXPY-style status string (``"optimal"``, ``"infeasible"``, ..., or ``"solver_error"``).
    cost : float
        Optimal value (``nan`` unless solved).
    phi : numpy.ndarray, shape (E,)
        Edge flows in the order of :attr:`GcsConvexProgram.edges`.
    Y, Z : numpy.ndarray
        Perspective copies, shape ``(E, dx)`` (rows of edges without a tail / head region are NaN).
    solve_seconds : float
    message : str
    solver : str
        The solver (and settings) that answered, from the fallback chain of :mod:`gcsbridge.gcs.conic`.
    """

    status: str
    cost: float
    phi: np.ndarray | None
    Y: np.ndarray | None
    Z: np.ndarray | None
    solve_seconds: float
    message: str = ""
    solver: str = ""

    @property
    def ok(self) -> bool:
        return self.status in _OK


class GcsConvexProgram:
    """The relaxed (or exact, ``integer=True``) GCS program for a fixed edge list, built once in conic form.

    Parameters
    ----------
    form : Formulation
    edges : sequence of (int, int)
        Directed edges; region ids ``0..num_regions-1``, :data:`SOURCE` as a tail, :data:`TARGET` as a head.
    integer : bool
        ``phi`` boolean (exact MICP) instead of ``[0, 1]`` (relaxation).

    Notes
    -----
    The program is assembled as sparse matrices (:class:`~gcsbridge.gcs.conic.ConicBuilder`); ``q_s`` and ``q_g``
    enter only as coefficients of ``phi`` on the source / target edges, written into the stored matrix by
    :meth:`solve`, so re-solving for new endpoints that lie in the same regions rebuilds nothing.
    """

    def __init__(self, form: Formulation, edges: Sequence[tuple[int, int]], *, integer: bool = False) -> None:
        t0 = time.perf_counter()
        self.form = form
        n, dx = form.dim, form.dx
        R = [(u, v) for (u, v) in edges if u >= 0 and v >= 0]
        T = [(u, v) for (u, v) in edges if u >= 0 and v == TARGET]
        S = [(u, v) for (u, v) in edges if u == SOURCE and v >= 0]
        if len(R) + len(T) + len(S) != len(edges):
            raise InvalidInputError("GcsConvexProgram: edges must be region->region, SOURCE->region or region->TARGET")
        self.edges: list[tuple[int, int]] = R + T + S
        nR, nT, nS = len(R), len(T), len(S)
        E = nR + nT + nS
        Ey, Ez = nR + nT, nR + nS
        y_edges = R + T  # rows of Y: phi index 0..Ey-1
        z_edges = R + S  # rows of Z: phi index 0..nR-1 then nR+nT..E-1
        z_phi = np.concatenate([np.arange(nR), nR + nT + np.arange(nS)]).astype(int)
        V = form.num_regions
        bld = ConicBuilder()
        # Variables: phi_e, Y = [y_e], Z = [z_e] (edge-major flat vectors), W_v = sum_out y_e.
        PHI = bld.variable(E, boolean=integer)
        YO = bld.variable(Ey * dx)
        ZO = bld.variable(Ez * dx)
        WO = bld.variable(V * dx)
        self._phi_off, self._y_off, self._z_off = PHI, YO, ZO
        bld.le([(-eye(E), PHI)], rows=E)
        bld.le([(eye(E), PHI)], np.ones(E), rows=E)

        # Perspective vertex sets: H_u y_e <= phi_e g_u (all rows: set and velocity), and for the head copies only the
        # set rows of X_v = R_v^(N+1) x [h_min, h_max]. The homogeneous vertex constraints (velocity bounds) are
        # enforced on the outgoing copies y_e, which every unit of flow through v uses (as Drake does).
        nset = form.num_set_rows or tuple(g.shape[0] for g in form.g)

        def persp(tails: Sequence[int], phi_idx: np.ndarray, off: int, only_set: bool):
            if not tails:
                return
            nr = [nset[u] if only_set else form.g[u].shape[0] for u in tails]
            Hb = block_diag([_vertex_set_coo(form, u, r) for u, r in zip(tails, nr)])
            rows = np.repeat(np.arange(len(tails)), nr)
            G = sel(np.arange(rows.size), phi_idx[rows], (rows.size, E),
                    vals=np.concatenate([form.g[u][:r] for u, r in zip(tails, nr)]))
            bld.le([(Hb, off), (-G, PHI)], rows=rows.size)

        persp([u for u, _ in y_edges], np.arange(Ey), YO, False)
        persp([v for _, v in z_edges], z_phi, ZO, True)

        # Edge constraints (position and path-derivative continuity): L y_e = F z_e on region->region edges.
        Lc, Fc = _coo_of(form, "L"), _coo_of(form, "F")
        if nR:
            i = np.arange(nR)
            SelY = kron(sel(i, i, (nR, Ey)), Lc)
            SelZ = kron(sel(i, i, (nR, Ez)), Fc)
            bld.eq([(SelY, YO), (-SelZ, ZO)], rows=SelY.shape[0])
        # Source and target: first(z_e) = phi_e q_s, last(y_e) = phi_e q_g (q in the coefficients of phi).
        if nS:
            j = np.arange(nS)
            Fs = kron(sel(j, nR + j, (nS, Ez)), _coo_of(form, "first", 0))
            pa = [(jj * n + k, PHI + nR + nT + jj, ("q_start", k, -1.0)) for jj in range(nS) for k in range(n)]
            bld.eq([(Fs, ZO)], rows=nS * n, param_a=pa)
        if nT:
            j = np.arange(nT)
            Lt = kron(sel(j, nR + j, (nT, Ey)), _coo_of(form, "last", 0))
            pa = [(jj * n + k, PHI + nR + jj, ("q_goal", k, -1.0)) for jj in range(nT) for k in range(n)]
            bld.eq([(Lt, YO)], rows=nT * n, param_a=pa)

        # Flow conservation and degree constraints.
        tails = np.array([u for u, _ in self.edges], dtype=int)
        heads = np.array([v for _, v in self.edges], dtype=int)
        eidx = np.arange(E)
        mt, mh = tails >= 0, heads >= 0
        Out = sel(tails[mt], eidx[mt], (V, E))
        In = sel(heads[mh], eidx[mh], (V, E))
        bld.eq([(sel(np.zeros(nS), nR + nT + np.arange(nS), (1, E)), PHI)], 1.0, rows=1)  # 0 = 1 without source
        bld.eq([(sel(np.zeros(nT), nR + np.arange(nT), (1, E)), PHI)], 1.0, rows=1)
        bld.eq([(hsum(In, -Out), PHI)], rows=V)
        bld.le([(In, PHI)], 1.0, rows=V)
        # Spatial conservation: sum_in z_e = sum_out y_e = W_v at every region.
        Iy = eye(dx)
        IW = eye(V * dx)
        bld.eq([(kron(sel(tails[:Ey], np.arange(Ey), (V, Ey)), Iy), YO), (-IW, WO)], rows=V * dx)
        bld.eq([(kron(sel(heads[z_phi], np.arange(Ez), (V, Ez)), Iy), ZO), (-IW, WO)], rows=V * dx)

        # Two-cycle cuts for every pair u <-> w (both directions present), at u and at w, with psi_v = sum_out phi_e:
        #   psi_u - phi_uw - phi_wu >= 0,   H_u (W_u - y_uw - z_wu) <= (psi_u - phi_uw - phi_wu) g_u.
        pos = {e: k for k, e in enumerate(R)}
        cut_u, cut_a, cut_b = [], [], []
        for k, (u, w) in enumerate(R):
            kb = pos.get((w, u))
            if kb is not None:
                cut_u.append(u)
                cut_a.append(k)  # u -> w (a y row and a phi index)
                cut_b.append(kb)  # w -> u (a z row and a phi index)
        self.num_two_cycle_cuts = len(cut_u)
        if cut_u and not integer:
            C = len(cut_u)
            cu, ca, cb = np.array(cut_u), np.array(cut_a), np.array(cut_b)
            PSI = bld.variable(V)
            bld.eq([(Out, PHI), (-eye(V), PSI)], rows=V)
            r = np.arange(C)
            Su = sel(r, cu, (C, V))
            Sab = sel(np.concatenate([r, r]), np.concatenate([ca, cb]), (C, E))
            bld.le([(-Su, PSI), (Sab, PHI)], rows=C)
            Hs = [_vertex_set_coo(form, u, nset[u]) for u in cut_u]
            nrow = np.array([h.shape[0] for h in Hs])
            ro = np.concatenate([[0], np.cumsum(nrow)[:-1]])
            Rn = int(nrow.sum())

            def placed(col_blocks, width):  # H_u of cut k at rows of cut k, columns of block col_blocks[k]
                return Coo(np.concatenate([h.r + ro[k] for k, h in enumerate(Hs)]),
                           np.concatenate([h.c + col_blocks[k] * dx for k, h in enumerate(Hs)]),
                           np.concatenate([h.v for h in Hs]), (Rn, width * dx))

            rows = np.repeat(r, nrow)
            gv = np.concatenate([form.g[u][: nset[u]] for u in cut_u])
            ii = np.arange(Rn)
            bld.le([(placed(cu, V), WO), (-placed(ca, Ey), YO), (-placed(cb, Ez), ZO),
                    (sel(ii, cu[rows], (Rn, V), vals=-gv), PSI),
                    (sel(np.concatenate([ii, ii]), np.concatenate([ca[rows], cb[rows]]), (Rn, E),
                         vals=np.concatenate([gv, gv])), PHI)], rows=Rn)

        # Objective: perspective vertex costs on every edge leaving a region (its y copy).
        add_vertex_costs(bld, form, YO, Ey, PHI if form.energy_weight else None)
        self.program = bld.build()
        self._y_phi = np.arange(Ey)
        self._z_phi = z_phi
        self._Ey, self._Ez = Ey, Ez
        self.integer = integer
        self.num_constraints = self.program.num_rows
        self.build_seconds = time.perf_counter() - t0
        self.last_compile_seconds = 0.0
        self.compiled = False

    def solve(self, q_start: np.ndarray, q_goal: np.ndarray, *, solver: str, solver_options=None) -> RelaxationSolution:
        """Write ``q_s``, ``q_g`` into the program and solve it (Clarabel directly, other solvers through CVXPY)."""
        params = {"q_start": np.asarray(q_start, dtype=float), "q_goal": np.asarray(q_goal, dtype=float)}
        res = self.program.solve(solver, solver_options, params)
        self.compiled = True
        self.last_compile_seconds = res.setup_seconds
        if not res.ok:
            return RelaxationSolution(res.status, float("nan"), None, None, None, res.solve_seconds, res.message,
                                      res.solver)
        dx = self.form.dx
        E = len(self.edges)
        x = res.x
        phi = np.clip(x[self._phi_off : self._phi_off + E], 0.0, 1.0)
        Y = np.full((E, dx), np.nan)
        Z = np.full((E, dx), np.nan)
        Y[self._y_phi] = x[self._y_off : self._y_off + self._Ey * dx].reshape(-1, dx)
        Z[self._z_phi] = x[self._z_off : self._z_off + self._Ez * dx].reshape(-1, dx)
        return RelaxationSolution(res.status, res.cost, phi, Y, Z, res.solve_seconds, res.message, res.solver)
