"""The GCS shortest-path program in matrix form: vertex sets, costs, its convex relaxation and the exact MICP.

Notation (Marcucci, Petersen, von Wrangel, Tedrake 2023, "Motion planning around obstacles with convex
optimization", Sec. 4–5): region ``R_i = {q : A_i q <= b_i}`` becomes vertex ``i`` with variable
``x_i = (p_0, ..., p_N, h)`` (control-point-major, ``dx = n (N + 1) + 1``) and set

    X_i = {x : A_i p_k <= b_i (k = 0..N),  h_min <= h <= h_max,  lb h <= N (p_{k+1} - p_k) <= ub h}

written once as the sparse matrix inequality ``H_i x <= g_i`` (:func:`vertex_set_matrix`). The source ``s``
and target ``t`` are the fixed points ``q_s``, ``q_g``; edge ``s -> i`` exists for every region containing
``q_s`` and edge ``i -> t`` for every region containing ``q_g``.

Convex relaxation (Marcucci et al. 2023; Drake's ``SolveShortestPath`` with ``convex_relaxation``): per
edge ``e = (u, v)`` a flow ``phi_e in [0, 1]`` and perspective copies ``y_e`` (of ``x_u``) and ``z_e`` (of
``x_v``):

* perspective sets (:meth:`GcsConvexProgram._add_perspective_sets`): ``H_u y_e <= phi_e g_u``,
  ``H_v^set z_e <= phi_e g_v^set`` (control points in the region, ``h`` bounds, velocity limits; the velocity
  rows of the head copy are implied for the flow through ``v`` by its outgoing copies)
* edge continuity (:meth:`~GcsConvexProgram._add_edge_continuity`): ``last(y_e) = first(z_e)`` (position, and
  path derivatives up to ``continuity_order``)
* start and goal (:meth:`~GcsConvexProgram._add_endpoints`): ``first(z_e) = phi_e q_s`` on source edges,
  ``last(y_e) = phi_e q_g`` on target edges
* flow conservation (:meth:`~GcsConvexProgram._add_flow_conservation`):
  ``sum_out phi - sum_in phi = [v = s] - [v = t]``; degree ``sum_in phi_v <= 1``
* spatial conservation (:meth:`~GcsConvexProgram._add_spatial_conservation`): ``sum_in z_e = sum_out y_e``
  at every region vertex
* two-cycle cuts, ``u <-> w`` (:meth:`~GcsConvexProgram._add_two_cycle_cuts`):
  ``sum_out phi_u - phi_uw - phi_wu >= 0`` and
  ``H_u^set (sum_out y_u - y_uw - z_wu) <= (sum_out phi_u - phi_uw - phi_wu) g_u^set``
* objective (:func:`add_vertex_costs`): ``sum_e c~(y_e, phi_e)`` with the perspective of the vertex cost of
  ``u``: length ``a sum_k ||Δy_k||`` + time ``b y_h`` (+ energy ``w sum_k ||Δy_k||^2 / phi_e`` as a rotated
  cone).

With ``phi`` boolean the same program is the exact mixed-integer formulation. Every group of constraints above
is one block of sparse rows of the conic standard form (:mod:`gcsbridge.gcs.conic`, no modelling layer, no
Python loop over vertices or edges), and ``q_s``, ``q_g`` are parameters written into the stored matrix, so a
second query on the same map and the same source/target regions re-uses the built program.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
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
    "EdgeLayout",
    "add_vertex_costs",
]

SOURCE = -1
"""Vertex id of the source point ``q_s`` in edge lists."""
TARGET = -2
"""Vertex id of the target point ``q_g`` in edge lists."""

_OK = ("optimal", "optimal_inaccurate")
log = logging.getLogger(__name__)
_SHARED: dict[tuple, dict] = {}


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
    ``-h <= -h_min``, and the velocity bounds of Drake's ``AddVelocityBounds``: for every derivative control
    point ``N (p_{k+1} - p_k) - ub h <= 0`` and ``-N (p_{k+1} - p_k) + lb h <= 0`` (only finite bounds). All
    rows except the region rows and the ``h`` bounds are homogeneous, so the perspective ``H y <= phi g`` is
    exact.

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
    """Everything about the vertices that does not depend on the graph: per-region ``(H_i, g_i)`` and cost
    data.

    Attributes
    ----------
    dim, order : int
        ``n`` and ``N``; ``dx = n (N + 1) + 1`` is the vertex-variable size.
    H, g : tuple
        Vertex sets ``H_i x <= g_i`` (:func:`vertex_set_matrix`).
    path_length_weight, time_weight, energy_weight : float
        ``a``, ``b`` and the energy weight ``w`` (already squared when Drake's quirk is requested).
    continuity_order : int
        Path derivatives ``r^(d)``, ``d = 1..continuity_order``, are continuous across edges (position
        always).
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
        """``build()`` memoized under ``key``: on this (immutable) formulation, or, for the matrices that
        depend only on the dimensions and cost weights (selectors, restriction templates;
        ``key[0] != "H_coo"``), in a small module-level cache shared by all formulations with the same
        signature (a new map costs no rebuild)."""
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
        def build():
            return self._pad(derivative_matrix(self.order, self.dim, d)[: self.dim])

        return self.cached(("first", d), build)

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

    def coo(self, name: str, *args) -> Coo:
        """Cached triplets of :meth:`diff` (``"diff"``), :meth:`first` / :meth:`last` (``"first", d``) or of
        the two halves of :meth:`continuity` (``"L"``, ``"F"``)."""
        def build():
            if name in ("L", "F"):
                return coo(self.continuity()[0 if name == "L" else 1])
            return coo(getattr(self, name)(*args))

        return self.cached(("coo", name) + args, build)

    def vertex_set_coo(self, v: int, nrows: int | None = None) -> Coo:
        """Cached triplets of the first ``nrows`` rows of ``H_v`` (all rows when ``None``)."""
        full = self.cached(("H_coo", v), lambda: coo(self.H[v]))
        if nrows is None or nrows >= full.shape[0]:
            return full
        return self.cached(("H_coo", v, nrows), lambda: full.rows_below(nrows))

    def set_rows(self, v: int) -> int:
        """How many leading rows of ``H_v`` describe ``R_v^(N+1) x [h_min, h_max]`` (:attr:`num_set_rows`; all
        rows when it is empty)."""
        return self.num_set_rows[v] if self.num_set_rows else self.g[v].shape[0]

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


def add_vertex_costs(builder: ConicBuilder, form: Formulation, y_off: int, num: int,
                     phi_off: int | None = None) -> None:
    """Objective ``sum_e c(y_e)`` of ``num`` stacked vertex copies at ``x[y_off:]`` (perspective when
    ``phi_off``).

    The vertex cost ``c(x) = a sum_k ||p_{k+1} - p_k|| + b h + w sum_k ||p_{k+1} - p_k||^2`` term by term:
    :func:`_add_time_cost`, :func:`_add_path_length_cost`, :func:`_add_energy_cost`. Length and time are
    1-homogeneous, so on a perspective copy ``y_e`` the same expression is already the perspective
    ``phi_e c(y_e / phi_e)``; only the energy term needs ``phi_e`` (``phi_off``; ``phi_e = 1`` without it).
    """
    if num == 0:
        return
    _add_time_cost(builder, form, y_off, num)
    if form.order < 1 or not (form.path_length_weight or form.energy_weight):
        return
    D = kron(eye(num), form.coo("diff"))  # (num N n, num dx), row e N n + k n + axis: Δp_k of copy e
    if form.path_length_weight:
        _add_path_length_cost(builder, form, D, y_off, num)
    if form.energy_weight:
        _add_energy_cost(builder, form, D, y_off, num, phi_off)


def _add_time_cost(builder: ConicBuilder, form: Formulation, y_off: int, num: int) -> None:
    """Time ``T``: ``b h`` of every copy (linear; Drake's ``AddTimeCost``)."""
    if form.time_weight:
        c = np.zeros(form.dx)
        c[form.h_index] = form.time_weight
        builder.cost(y_off, np.tile(c, num))


def _add_path_length_cost(builder: ConicBuilder, form: Formulation, D: Coo, y_off: int, num: int) -> None:
    """Length ``L`` (Drake's ``AddPathLengthCost``): ``a sum_{e,k} t_{e,k}`` with an epigraph variable
    ``t_{e,k} >= ||Δp_k||`` per segment ``k`` of every copy ``e``, one second-order cone ``(t_{e,k}, Δp_k)``
    (dimension ``n + 1``) each."""
    n, N = form.dim, form.order
    C = num * N
    t_off = builder.variable(C)
    builder.cost(t_off, np.full(C, form.path_length_weight))
    i = np.arange(C)
    Mt = sel(i * (n + 1), i, (C * (n + 1), C))
    r = np.arange(C * n)
    builder.soc([(Mt, t_off), (D.remap_rows((r // n) * (n + 1) + 1 + r % n, C * (n + 1)), y_off)],
                size=n + 1, count=C)


def _add_energy_cost(builder: ConicBuilder, form: Formulation, D: Coo, y_off: int, num: int,
                     phi_off: int | None) -> None:
    """Energy ``w sum_k ||Δp_k||^2`` (Drake's ``AddPathEnergyCost``): ``w l_e`` with the perspective epigraph
    ``l_e phi_e >= ||Δy_e||^2``, the rotated cone written as ``||(2 Δy_e, l_e - phi_e)|| <= l_e + phi_e``
    (``phi_e = 1`` when ``phi_off`` is None)."""
    m = form.order * form.dim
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
class EdgeLayout:
    """The edge order of a :class:`GcsConvexProgram` and where each edge's copies live.

    Edges are sorted into region->region (``nR``), region->target (``nT``) and source->region (``nS``), in
    this order: ``phi`` indices ``0..nR-1``, ``nR..nR+nT-1``, ``nR+nT..E-1``. An edge with a tail region (the
    first ``Ey = nR + nT``) has a tail copy ``y_e``, row ``k`` of ``Y`` for ``phi`` index ``k``; an edge with
    a head region (region->region and source edges, ``Ez = nR + nS``) has a head copy ``z_e``, in that order,
    whose ``phi`` indices are :attr:`z_phi`.

    Attributes
    ----------
    edges : tuple of (int, int)
        The sorted edges.
    nR, nT, nS, V : int
        Edge counts per kind and the number of regions.
    tails, heads : numpy.ndarray of int, shape (E,)
    z_phi : numpy.ndarray of int, shape (Ez,)
    """

    edges: tuple[tuple[int, int], ...]
    nR: int
    nT: int
    nS: int
    V: int
    tails: np.ndarray
    heads: np.ndarray
    z_phi: np.ndarray

    @classmethod
    def of(cls, edges: Sequence[tuple[int, int]], num_regions: int) -> "EdgeLayout":
        """Sort ``edges`` (region->region, then ->TARGET, then SOURCE->); anything else is an error."""
        R = [(u, v) for (u, v) in edges if u >= 0 and v >= 0]
        T = [(u, v) for (u, v) in edges if u >= 0 and v == TARGET]
        S = [(u, v) for (u, v) in edges if u == SOURCE and v >= 0]
        if len(R) + len(T) + len(S) != len(edges):
            raise InvalidInputError(
                "GcsConvexProgram: edges must be region->region, SOURCE->region or region->TARGET")
        nR, nT, nS = len(R), len(T), len(S)
        ordered = R + T + S
        z_phi = np.concatenate([np.arange(nR), nR + nT + np.arange(nS)]).astype(int)
        return cls(tuple(ordered), nR, nT, nS, int(num_regions), np.array([u for u, _ in ordered], dtype=int),
                   np.array([v for _, v in ordered], dtype=int), z_phi)

    @property
    def E(self) -> int:
        return self.nR + self.nT + self.nS

    @property
    def Ey(self) -> int:
        return self.nR + self.nT

    @property
    def Ez(self) -> int:
        return self.nR + self.nS

    def outgoing(self) -> Coo:
        """Incidence ``(V, E)``: entry ``(u, e)`` is 1 when region ``u`` is the tail of ``e``."""
        e, mt = np.arange(self.E), self.tails >= 0
        return sel(self.tails[mt], e[mt], (self.V, self.E))

    def incoming(self) -> Coo:
        """Incidence ``(V, E)``: entry ``(v, e)`` is 1 when region ``v`` is the head of ``e``."""
        e, mh = np.arange(self.E), self.heads >= 0
        return sel(self.heads[mh], e[mh], (self.V, self.E))

    def two_cycles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Both directions of a region pair: per ordered pair ``(u, w)`` whose reverse exists, the region
        ``u``, the index of ``u -> w`` and the index of ``w -> u`` (region->region edges come first, so an
        index is both a ``phi`` index and a row of ``Y`` / ``Z``)."""
        R = self.edges[: self.nR]
        pos = {e: k for k, e in enumerate(R)}
        cut_u, cut_a, cut_b = [], [], []
        for k, (u, w) in enumerate(R):
            kb = pos.get((w, u))
            if kb is not None:
                cut_u.append(u)
                cut_a.append(k)
                cut_b.append(kb)
        return (np.array(cut_u, dtype=int), np.array(cut_a, dtype=int), np.array(cut_b, dtype=int))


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
    def success(self) -> bool:
        """The solver answered with a solution (status ``optimal`` or ``optimal_inaccurate``)."""
        return self.status in _OK

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success` (goes away in gcsbridge 0.3)."""
        warnings.warn("RelaxationSolution.ok is deprecated, use .success (the name every result uses; "
                      ".ok goes away in gcsbridge 0.3)", DeprecationWarning, stacklevel=2)
        return self.success


class GcsConvexProgram:
    """The relaxed (or exact, ``integer=True``) GCS program for a fixed edge list, built once in conic form.

    The constructor reads as the program's constraint groups, one method each
    (``docs/algorithms/gcs_trajopt.md`` §3 has the same table): variables (:meth:`_add_variables`),
    ``0 <= phi <= 1`` (:meth:`_add_flow_bounds`), perspective vertex sets (:meth:`_add_perspective_sets`),
    edge continuity (:meth:`_add_edge_continuity`), source and target points (:meth:`_add_endpoints`), flow
    conservation and degree (:meth:`_add_flow_conservation`), spatial conservation
    (:meth:`_add_spatial_conservation`), two-cycle cuts (:meth:`_add_two_cycle_cuts`) and the perspective
    vertex costs (:func:`add_vertex_costs`).

    Parameters
    ----------
    form : Formulation
    edges : sequence of (int, int)
        Directed edges; region ids ``0..num_regions-1``, :data:`SOURCE` as a tail, :data:`TARGET` as a head.
    integer : bool
        ``phi`` boolean (exact MICP) instead of ``[0, 1]`` (relaxation).

    Notes
    -----
    The program is assembled as sparse matrices (:class:`~gcsbridge.gcs.conic.ConicBuilder`); ``q_s`` and
    ``q_g`` enter only as coefficients of ``phi`` on the source / target edges, written into the stored matrix
    by :meth:`solve`, so re-solving for new endpoints that lie in the same regions rebuilds nothing.
    """

    def __init__(self, form: Formulation, edges: Sequence[tuple[int, int]], *, integer: bool = False) -> None:
        t0 = time.perf_counter()
        self.form = form
        self.integer = integer
        self.layout = EdgeLayout.of(edges, form.num_regions)
        self.edges: list[tuple[int, int]] = list(self.layout.edges)
        bld = ConicBuilder()
        self._add_variables(bld)
        self._add_flow_bounds(bld)
        self._add_perspective_sets(bld)
        self._add_edge_continuity(bld)
        self._add_endpoints(bld)
        self._add_flow_conservation(bld)
        self._add_spatial_conservation(bld)
        self.num_two_cycle_cuts = self._add_two_cycle_cuts(bld)
        add_vertex_costs(bld, form, self._y_off, self.layout.Ey,
                         self._phi_off if form.energy_weight else None)
        self.program = bld.build()
        self.num_constraints = self.program.num_rows
        self.build_seconds = time.perf_counter() - t0
        self.last_compile_seconds = 0.0
        self.compiled = False

    # ---- constraint groups, in the order of their rows (within each cone)
    def _add_variables(self, bld: ConicBuilder) -> None:
        """Variables ``phi_e`` (boolean for the MICP), ``Y = [y_e]`` and ``Z = [z_e]`` (edge-major, ``dx``
        each), and ``W_v`` (``dx`` per region, the spatial flow ``sum_out y_e`` out of ``v``)."""
        lay, dx = self.layout, self.form.dx
        self._phi_off = bld.variable(lay.E, boolean=self.integer)
        self._y_off = bld.variable(lay.Ey * dx)
        self._z_off = bld.variable(lay.Ez * dx)
        self._w_off = bld.variable(lay.V * dx)

    def _add_flow_bounds(self, bld: ConicBuilder) -> None:
        """``0 <= phi_e <= 1`` for every edge."""
        E = self.layout.E
        bld.le([(-eye(E), self._phi_off)], rows=E)
        bld.le([(eye(E), self._phi_off)], np.ones(E), rows=E)

    def _add_perspective_sets(self, bld: ConicBuilder) -> None:
        """Containment of the control points under the perspective: ``H_u y_e <= phi_e g_u`` on every tail
        copy (all rows of ``X_u``: control points in ``R_u``, ``h_min phi_e <= y_h <= h_max phi_e``, the
        homogeneous velocity rows) and ``H_v^set z_e <= phi_e g_v^set`` on every head copy (only the set rows
        of ``X_v = R_v^(N+1) x [h_min, h_max]``).

        The velocity rows hold for all flow through ``v`` already, because every unit of flow that enters
        ``v`` leaves it by an outgoing copy ``y_e`` (as in Drake)."""
        lay = self.layout
        self._perspective_rows(bld, lay.tails[: lay.Ey], np.arange(lay.Ey), self._y_off, only_set=False)
        self._perspective_rows(bld, lay.heads[lay.z_phi], lay.z_phi, self._z_off, only_set=True)

    def _perspective_rows(self, bld: ConicBuilder, regions: np.ndarray, phi_idx: np.ndarray, off: int, *,
                          only_set: bool) -> None:
        """``H_v x_k <= phi_{phi_idx[k]} g_v`` for the ``k``-th copy at ``x[off:]``, ``v = regions[k]``."""
        if regions.size == 0:
            return
        form = self.form
        tails = regions.tolist()
        nr = [form.set_rows(u) if only_set else form.g[u].shape[0] for u in tails]
        Hb = block_diag([form.vertex_set_coo(u, r) for u, r in zip(tails, nr)])
        rows = np.repeat(np.arange(len(tails)), nr)
        G = sel(np.arange(rows.size), phi_idx[rows], (rows.size, self.layout.E),
                vals=np.concatenate([form.g[u][:r] for u, r in zip(tails, nr)]))
        bld.le([(Hb, off), (-G, self._phi_off)], rows=rows.size)

    def _add_edge_continuity(self, bld: ConicBuilder) -> None:
        """Edge constraints on region->region edges: ``L y_e = F z_e``, i.e. ``last(y_e) = first(z_e)`` for
        the position and for the path derivatives ``r^(d)``, ``d = 1..continuity_order``
        (:meth:`Formulation.continuity`; the constraint is linear and homogeneous, so it is its own
        perspective)."""
        nR, Ey, Ez = self.layout.nR, self.layout.Ey, self.layout.Ez
        if not nR:
            return
        i = np.arange(nR)
        SelY = kron(sel(i, i, (nR, Ey)), self.form.coo("L"))
        SelZ = kron(sel(i, i, (nR, Ez)), self.form.coo("F"))
        bld.eq([(SelY, self._y_off), (-SelZ, self._z_off)], rows=SelY.shape[0])

    def _add_endpoints(self, bld: ConicBuilder) -> None:
        """Start and goal: ``first(z_e) = phi_e q_s`` on source edges, ``last(y_e) = phi_e q_g`` on target
        edges.

        ``q_s`` and ``q_g`` are the parameters ``"q_start"``, ``"q_goal"``: coefficients of ``phi_e`` written
        into the stored matrix at solve time."""
        lay, n, PHI = self.layout, self.form.dim, self._phi_off
        nR, nT, nS = lay.nR, lay.nT, lay.nS
        if nS:
            j = np.arange(nS)
            Fs = kron(sel(j, nR + j, (nS, lay.Ez)), self.form.coo("first", 0))
            pa = [(jj * n + k, PHI + nR + nT + jj, ("q_start", k, -1.0))
                  for jj in range(nS) for k in range(n)]
            bld.eq([(Fs, self._z_off)], rows=nS * n, param_a=pa)
        if nT:
            j = np.arange(nT)
            Lt = kron(sel(j, nR + j, (nT, lay.Ey)), self.form.coo("last", 0))
            pa = [(jj * n + k, PHI + nR + jj, ("q_goal", k, -1.0)) for jj in range(nT) for k in range(n)]
            bld.eq([(Lt, self._y_off)], rows=nT * n, param_a=pa)

    def _add_flow_conservation(self, bld: ConicBuilder) -> None:
        """Flow conservation and degree constraints: one unit leaves ``s`` (``sum_{e out of s} phi_e = 1``)
        and one enters ``t``; ``sum_in phi - sum_out phi = 0`` at every region; ``sum_in phi <= 1`` (each
        region is visited at most once). Without a source (or target) edge the first row reads ``0 = 1``:
        infeasible."""
        lay, PHI = self.layout, self._phi_off
        nR, nT, nS, E, V = lay.nR, lay.nT, lay.nS, lay.E, lay.V
        bld.eq([(sel(np.zeros(nS), nR + nT + np.arange(nS), (1, E)), PHI)], 1.0, rows=1)
        bld.eq([(sel(np.zeros(nT), nR + np.arange(nT), (1, E)), PHI)], 1.0, rows=1)
        bld.eq([(hsum(lay.incoming(), -lay.outgoing()), PHI)], rows=V)
        bld.le([(lay.incoming(), PHI)], 1.0, rows=V)

    def _add_spatial_conservation(self, bld: ConicBuilder) -> None:
        """Spatial conservation: ``sum_in z_e = sum_out y_e = W_v`` at every region ``v`` (the perspective of
        "the segment that enters ``v`` is the one that leaves it").

        ``W_v`` has its own variables so that the two-cycle cuts touch three vectors (``W_u``, ``y_uw``,
        ``z_wu``) instead of the whole out-neighbourhood of ``u`` (on dense maps this halves the nonzeros)."""
        lay, dx = self.layout, self.form.dx
        V, Ey, Ez = lay.V, lay.Ey, lay.Ez
        Iy = eye(dx)
        IW = eye(V * dx)
        out_y = kron(sel(lay.tails[:Ey], np.arange(Ey), (V, Ey)), Iy)  # sum of the y_e leaving each region
        in_z = kron(sel(lay.heads[lay.z_phi], np.arange(Ez), (V, Ez)), Iy)  # sum of the z_e entering it
        bld.eq([(out_y, self._y_off), (-IW, self._w_off)], rows=V * dx)
        bld.eq([(in_z, self._z_off), (-IW, self._w_off)], rows=V * dx)

    def _add_two_cycle_cuts(self, bld: ConicBuilder) -> int:
        """Two-cycle cuts for every pair ``u <-> w`` with both directions present, with
        ``psi_v = sum_out phi_e``
        (own variables, like ``W_v``)::

            psi_u - phi_uw - phi_wu >= 0,    H_u^set (W_u - y_uw - z_wu) <= (psi_u - phi_uw - phi_wu) g_u^set

        (the flow through ``u`` that uses neither direction of the pair, and its spatial part, lie in the
        perspective of ``X_u``; only the set rows, as in Drake). Added to the relaxation only; returns the
        number of cuts (also for the MICP, which does not need them)."""
        lay, form, dx = self.layout, self.form, self.form.dx
        V, E, Ey, Ez = lay.V, lay.E, lay.Ey, lay.Ez
        cu, ca, cb = lay.two_cycles()  # cut k: region u, phi/y index of u -> w, phi/z index of w -> u
        C = cu.size
        if not C or self.integer:
            return C
        PHI = self._phi_off
        PSI = bld.variable(V)
        bld.eq([(lay.outgoing(), PHI), (-eye(V), PSI)], rows=V)
        r = np.arange(C)
        Su = sel(r, cu, (C, V))
        Sab = sel(np.concatenate([r, r]), np.concatenate([ca, cb]), (C, E))
        bld.le([(-Su, PSI), (Sab, PHI)], rows=C)
        Hs = [form.vertex_set_coo(u, form.set_rows(u)) for u in cu.tolist()]
        nrow = np.array([h.shape[0] for h in Hs])
        ro = np.concatenate([[0], np.cumsum(nrow)[:-1]])
        Rn = int(nrow.sum())

        def placed(col_blocks, width):  # H_u of cut k at rows of cut k, columns of block col_blocks[k]
            return Coo(np.concatenate([h.r + ro[k] for k, h in enumerate(Hs)]),
                       np.concatenate([h.c + col_blocks[k] * dx for k, h in enumerate(Hs)]),
                       np.concatenate([h.v for h in Hs]), (Rn, width * dx))

        rows = np.repeat(r, nrow)
        gv = np.concatenate([form.g[u][: form.set_rows(u)] for u in cu.tolist()])
        ii = np.arange(Rn)
        bld.le([(placed(cu, V), self._w_off), (-placed(ca, Ey), self._y_off), (-placed(cb, Ez), self._z_off),
                (sel(ii, cu[rows], (Rn, V), vals=-gv), PSI),
                (sel(np.concatenate([ii, ii]), np.concatenate([ca[rows], cb[rows]]), (Rn, E),
                     vals=np.concatenate([gv, gv])), PHI)], rows=Rn)
        return C

    def solve(self, q_start: np.ndarray, q_goal: np.ndarray, *, solver: str,
              solver_options=None) -> RelaxationSolution:
        """Write ``q_s``, ``q_g`` into the program and solve it (Clarabel directly, other solvers through
        CVXPY)."""
        params = {"q_start": np.asarray(q_start, dtype=float), "q_goal": np.asarray(q_goal, dtype=float)}
        res = self.program.solve(solver, solver_options, params)
        self.compiled = True
        self.last_compile_seconds = res.setup_seconds
        if not res.success:
            return RelaxationSolution(res.status, float("nan"), None, None, None, res.solve_seconds,
                                      res.message, res.solver)
        dx, lay = self.form.dx, self.layout
        x = res.x
        phi = np.clip(x[self._phi_off : self._phi_off + lay.E], 0.0, 1.0)
        Y = np.full((lay.E, dx), np.nan)
        Z = np.full((lay.E, dx), np.nan)
        Y[: lay.Ey] = x[self._y_off : self._y_off + lay.Ey * dx].reshape(-1, dx)
        Z[lay.z_phi] = x[self._z_off : self._z_off + lay.Ez * dx].reshape(-1, dx)
        return RelaxationSolution(res.status, res.cost, phi, Y, Z, res.solve_seconds, res.message, res.solver)
