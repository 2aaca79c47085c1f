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
ONE CVXPY constraint built from block-sparse matrices (no Python loop over vertices or edges inside CVXPY), and
``q_s``, ``q_g`` are CVXPY Parameters, so a second query on the same map and the same source/target regions
re-uses the compiled problem.
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from typing import Any, Mapping, Sequence

import cvxpy as cp
import numpy as np
import scipy.sparse as sp

from ..errors import InvalidInputError
from ..sets import HPolyhedron
from .bezier import derivative_matrix, difference_matrix

__all__ = [
    "SOURCE",
    "TARGET",
    "Formulation",
    "vertex_set_matrix",
    "GcsConvexProgram",
    "RelaxationSolution",
    "solve_cvxpy",
]

SOURCE = -1
"""Vertex id of the source point ``q_s`` in edge lists."""
TARGET = -2
"""Vertex id of the target point ``q_g`` in edge lists."""

_OK = (cp.OPTIMAL, cp.OPTIMAL_INACCURATE)
log = logging.getLogger(__name__)
_AUX_CUTS = True
"""Give ``W_v = sum_out y_e`` and ``psi_v = sum_out phi_e`` their own variables (fewer nonzeros in the two-cycle
cuts: each cut touches 3 vectors instead of the whole out-neighbourhood). Measured on 7-D chains of 20 and 40
regions the Clarabel time is within noise either way; on dense maps it halves the nonzeros."""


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

    # ---- small selector matrices, all (rows, dx)
    def _pad(self, M: sp.spmatrix) -> sp.csr_matrix:
        return sp.hstack([M, sp.csr_matrix((M.shape[0], 1))], format="csr")

    def diff(self) -> sp.csr_matrix:
        """``Δp_k = p_{k+1} - p_k`` for ``k = 0..N-1``, stacked, shape ``(N n, dx)``."""
        return self._pad(difference_matrix(self.order, self.dim))

    def first(self, d: int = 0) -> sp.csr_matrix:
        """First control point of ``r^(d)``, shape ``(n, dx)``."""
        return self._pad(derivative_matrix(self.order, self.dim, d)[: self.dim])

    def last(self, d: int = 0) -> sp.csr_matrix:
        """Last control point of ``r^(d)``, shape ``(n, dx)``."""
        M = derivative_matrix(self.order, self.dim, d)
        return self._pad(M[M.shape[0] - self.dim :])

    def continuity(self) -> tuple[sp.csr_matrix, sp.csr_matrix]:
        """``(L, F)`` with ``L x_u = F x_v`` the edge constraints (position and path derivatives)."""
        L = sp.vstack([self.last(d) for d in range(self.continuity_order + 1)], format="csr")
        F = sp.vstack([self.first(d) for d in range(self.continuity_order + 1)], format="csr")
        return L, F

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


def _cost_expression(form: Formulation, Yflat, num: int, phi_y=None):
    """Objective ``sum_e cost(y_e)`` of ``num`` stacked vertex copies (perspective when ``phi_y`` is given).

    Returns the CVXPY expression and the extra constraints (energy cones).
    """
    n, N, dx = form.dim, form.order, form.dx
    terms = []
    cons = []
    if num == 0:
        return cp.Constant(0.0), cons
    if form.time_weight:
        c = np.zeros(dx)
        c[form.h_index] = form.time_weight
        terms.append(np.tile(c, num) @ Yflat)
    if N >= 1 and (form.path_length_weight or form.energy_weight):
        D = sp.kron(sp.identity(num), form.diff(), format="csr")  # (num N n, num dx)
        DY = D @ Yflat
        if form.path_length_weight:
            # Drake's AddPathLengthCost: sum_k ||p_{k+1} - p_k||_2 (perspective: the norm is 1-homogeneous).
            terms.append(form.path_length_weight * cp.sum(cp.norm(cp.reshape(DY, (n, num * N), order="F"), 2, axis=0)))
        if form.energy_weight:
            W = cp.reshape(DY, (N * n, num), order="F")
            if phi_y is None:
                terms.append(form.energy_weight * cp.sum_squares(DY))
            else:
                # perspective of ||W_e||^2: l_e phi_e >= ||W_e||^2  <=>  ||(2 W_e, l_e - phi_e)|| <= l_e + phi_e
                ell = cp.Variable(num, nonneg=True)
                cons.append(cp.SOC(ell + phi_y, cp.vstack([2 * W, cp.reshape(ell - phi_y, (1, num), order="F")]), axis=0))
                terms.append(form.energy_weight * cp.sum(ell))
    if not terms:
        return cp.Constant(0.0), cons
    return cp.sum(cp.hstack([cp.reshape(t, (1,), order="F") for t in terms])), cons


def solve_cvxpy(
    prob: cp.Problem, solver: str, solver_options: Mapping[str, Any] | None
) -> tuple[str, float, float, str]:
    """Solve with an explicit solver, never raising on solver failure.

    Returns
    -------
    status : str
        CVXPY status, or ``"solver_error"``.
    solve_seconds : float
        Wall time of ``prob.solve`` minus CVXPY's compilation (the solver call plus unpacking).
    compile_seconds : float
        CVXPY's compilation time of this call (``~0`` for a cached parametrized problem).
    message : str
    """
    t0 = time.perf_counter()
    msg = ""
    try:
        with warnings.catch_warnings():  # reported through the status (and the log) instead
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            prob.solve(solver=solver, **dict(solver_options or {}))
        status = prob.status
        if status == cp.OPTIMAL_INACCURATE:
            log.info("%s returned optimal_inaccurate (%d variables)", solver, prob.size_metrics.num_scalar_variables)
    except cp.error.SolverError as exc:
        status, msg = "solver_error", str(exc)
    except cp.error.DCPError as exc:  # pragma: no cover - a formulation bug
        raise InvalidInputError(f"GCS program is not DCP: {exc}") from exc
    wall = time.perf_counter() - t0
    comp = float(getattr(prob, "compilation_time", None) or 0.0)
    comp = min(comp, wall)
    return status, wall - comp, comp, msg


@dataclasses.dataclass(frozen=True)
class RelaxationSolution:
    """Solution of the relaxed (or mixed-integer) GCS program.

    Attributes
    ----------
    status : str
        CVXPY status string (``"optimal"``, ``"infeasible"``, ..., or ``"solver_error"``).
    cost : float
        Optimal value (``nan`` unless solved).
    phi : numpy.ndarray, shape (E,)
        Edge flows in the order of :attr:`GcsConvexProgram.edges`.
    Y, Z : numpy.ndarray
        Perspective copies, shape ``(E, dx)`` (rows of edges without a tail / head region are NaN).
    solve_seconds : float
    message : str
    """

    status: str
    cost: float
    phi: np.ndarray | None
    Y: np.ndarray | None
    Z: np.ndarray | None
    solve_seconds: float
    message: str = ""

    @property
    def ok(self) -> bool:
        return self.status in _OK


class GcsConvexProgram:
    """The relaxed (or exact, ``integer=True``) GCS program for a fixed edge list, compiled once.

    Parameters
    ----------
    form : Formulation
    edges : sequence of (int, int)
        Directed edges; region ids ``0..num_regions-1``, :data:`SOURCE` as a tail, :data:`TARGET` as a head.
    integer : bool
        ``phi`` boolean (exact MICP) instead of ``[0, 1]`` (relaxation).

    Notes
    -----
    ``q_s`` and ``q_g`` are CVXPY Parameters; :meth:`solve` sets them, so re-solving for new endpoints that lie in
    the same regions does not rebuild anything (CVXPY caches the compiled problem, DPP).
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

        # Variables: phi_e, Y = [y_e], Z = [z_e] (edge-major flat vectors).
        self.phi = cp.Variable(E, boolean=True) if integer else cp.Variable(E)
        self.Y = cp.Variable(Ey * dx)
        self.Z = cp.Variable(Ez * dx)
        self.q_start = cp.Parameter(n, name="q_start")
        self.q_goal = cp.Parameter(n, name="q_goal")
        phi, Y, Z = self.phi, self.Y, self.Z
        cons = []
        if not integer:
            cons += [phi >= 0, phi <= 1]

        # Perspective vertex sets: H_u y_e <= phi_e g_u (all rows: set and velocity), and for the head copies only the
        # set rows of X_v = R_v^(N+1) x [h_min, h_max]. The homogeneous vertex constraints (velocity bounds) are
        # enforced on the outgoing copies y_e, which every unit of flow through v uses (as Drake does).
        nset = form.num_set_rows or tuple(g.shape[0] for g in form.g)

        def persp(tails: Sequence[int], phi_idx: np.ndarray, var, only_set: bool):
            if not tails:
                return []
            nr = [nset[u] if only_set else form.g[u].shape[0] for u in tails]
            Hb = _block_diag([form.H[u][:r] for u, r in zip(tails, nr)])
            rows = np.concatenate([np.full(r, k) for k, r in enumerate(nr)])
            G = sp.csr_matrix((np.concatenate([form.g[u][:r] for u, r in zip(tails, nr)]),
                               (np.arange(rows.size), phi_idx[rows])), shape=(rows.size, E))
            return [Hb @ var <= G @ phi]

        cons += persp([u for u, _ in y_edges], np.arange(Ey), Y, False)
        cons += persp([v for _, v in z_edges], z_phi, Z, True)

        # Edge constraints (position and path-derivative continuity): L y_e = F z_e on region->region edges.
        L, F = form.continuity()
        if nR:
            SelY = sp.kron(sp.eye(nR, Ey), L, format="csr")
            SelZ = sp.kron(sp.eye(nR, Ez), F, format="csr")
            cons.append(SelY @ Y == SelZ @ Z)
        # Source and target: first(z_e) = phi_e q_s, last(y_e) = phi_e q_g.
        if nS:
            Fs = sp.kron(sp.eye(nS, Ez, k=nR), form.first(0), format="csr")
            cons.append(cp.reshape(Fs @ Z, (n, nS), order="F")
                        == cp.reshape(self.q_start, (n, 1), order="F") @ cp.reshape(phi[nR + nT:], (1, nS), order="F"))
        if nT:
            Lt = sp.kron(sp.eye(nT, Ey, k=nR), form.last(0), format="csr")
            cons.append(cp.reshape(Lt @ Y, (n, nT), order="F")
                        == cp.reshape(self.q_goal, (n, 1), order="F") @ cp.reshape(phi[nR:nR + nT], (1, nT), order="F"))

        # Flow conservation and degree constraints.
        tails = np.array([u for u, _ in self.edges], dtype=int)
        heads = np.array([v for _, v in self.edges], dtype=int)
        eidx = np.arange(E)
        mt, mh = tails >= 0, heads >= 0
        Out = sp.csr_matrix((np.ones(mt.sum()), (tails[mt], eidx[mt])), shape=(V, E))
        In = sp.csr_matrix((np.ones(mh.sum()), (heads[mh], eidx[mh])), shape=(V, E))
        cons += [
            cp.sum(phi[nR + nT:]) == 1 if nS else cp.Constant(0) == 1,
            cp.sum(phi[nR:nR + nT]) == 1 if nT else cp.Constant(0) == 1,
            (In - Out) @ phi == 0,
            In @ phi <= 1,
        ]
        # Spatial conservation: sum_in z_e = sum_out y_e at every region. The common value W_v = sum_out y_e and
        # psi_v = sum_out phi_e get their own variables so that the two-cycle cuts below stay sparse.
        OutY = sp.csr_matrix((np.ones(Ey), (tails[:Ey], np.arange(Ey))), shape=(V, Ey))
        InZ = sp.csr_matrix((np.ones(Ez), (heads[z_phi], np.arange(Ez))), shape=(V, Ez))
        Iy = sp.identity(dx, format="csr")
        if _AUX_CUTS:
            self.W = W = cp.Variable(V * dx)
            cons.append(sp.kron(OutY, Iy, format="csr") @ Y == W)
            cons.append(sp.kron(InZ, Iy, format="csr") @ Z == W)
        else:
            W = sp.kron(OutY, Iy, format="csr") @ Y
            cons.append(sp.kron(InZ, Iy, format="csr") @ Z == W)

        # Two-cycle cuts for every pair u <-> w (both directions present), at u and at w:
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
            cu = np.array(cut_u)
            if _AUX_CUTS:
                psi = cp.Variable(V)
                cons.append(Out @ phi == psi)
            else:
                psi = Out @ phi
            r = np.arange(C)
            Sel = lambda cols, width: sp.csr_matrix((np.ones(C), (r, cols)), shape=(C, width))  # noqa: E731
            cut_scalar = Sel(cu, V) @ psi - Sel(cut_a, E) @ phi - Sel(cut_b, E) @ phi
            cons.append(cut_scalar >= 0)
            Hb = _block_diag([form.H[u][: nset[u]] for u in cut_u])
            rows = np.concatenate([np.full(nset[u], k) for k, u in enumerate(cut_u)])
            G = sp.csr_matrix((np.concatenate([form.g[u][: nset[u]] for u in cut_u]), (np.arange(rows.size), rows)),
                              shape=(rows.size, C))
            combo = (sp.kron(Sel(cu, V), Iy, format="csr") @ W - sp.kron(Sel(cut_a, Ey), Iy, format="csr") @ Y
                     - sp.kron(Sel(cut_b, Ez), Iy, format="csr") @ Z)
            cons.append(Hb @ combo <= G @ cut_scalar)

        # Objective: perspective vertex costs on every edge leaving a region (its y copy).
        obj, extra = _cost_expression(form, Y, Ey, phi[:Ey] if form.energy_weight else None)
        cons += extra
        self.problem = cp.Problem(cp.Minimize(obj), cons)
        self._y_phi = np.arange(Ey)
        self._z_phi = z_phi
        self.integer = integer
        self.num_constraints = len(cons)
        self.build_seconds = time.perf_counter() - t0
        self.compiled = False

    def solve(self, q_start: np.ndarray, q_goal: np.ndarray, *, solver: str, solver_options=None) -> RelaxationSolution:
        """Set ``q_s``, ``q_g`` and solve. The first call includes CVXPY's compilation."""
        self.q_start.value = np.asarray(q_start, dtype=float)
        self.q_goal.value = np.asarray(q_goal, dtype=float)
        status, secs, comp, msg = solve_cvxpy(self.problem, solver, solver_options)
        self.compiled = True
        self.last_compile_seconds = comp
        if status not in _OK:
            return RelaxationSolution(status, float("nan"), None, None, None, secs, msg)
        dx = self.form.dx
        E = len(self.edges)
        phi = np.clip(np.asarray(self.phi.value, dtype=float), 0.0, 1.0)
        Y = np.full((E, dx), np.nan)
        Z = np.full((E, dx), np.nan)
        Y[self._y_phi] = np.asarray(self.Y.value).reshape(-1, dx)
        Z[self._z_phi] = np.asarray(self.Z.value).reshape(-1, dx)
        return RelaxationSolution(status, float(self.problem.value), phi, Y, Z, secs, msg)
