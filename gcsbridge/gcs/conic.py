"""Conic programs in matrix form, built once and re-solved with new start/goal data.

The GCS relaxation and its convex restrictions are linear programs with second-order cones. Building them
through CVXPY costs more than solving them on small maps (the profile is in ``docs/algorithms/gcs_trajopt.md``
§9), so this module builds the standard conic form directly,

    minimize  c^T x   subject to   A x + s = b,   s in K = {0}^{m_0} x R_+^{m_1} x Q^{k_1} x ... x Q^{k_r}

(Clarabel's and SCS's convention; ``Q^k`` the second-order cone ``{(t, u) : ||u||_2 <= t}``), from sparse
blocks (:class:`ConicBuilder`), with *parametric* entries: coefficients of ``A`` or entries of ``b`` that are
linear in a parameter vector (the start and goal configurations). :meth:`ConicProgram.solve` writes the
parameter values into the stored sparse matrix (no rebuild) and calls the solver:

* ``"CLARABEL"``: Clarabel's Python API directly (``clarabel.DefaultSolver``), no modelling layer;
* any other CVXPY solver name (``"SCS"``, ``"ECOS"``, ``"MOSEK"``, a mixed-integer solver when some variables
  are boolean): the same matrices as one CVXPY problem ``A_z x == b_z``, ``A_l x <= b_l``, ``SOC`` blocks, so
  the solver stays a parameter and every solver sees the identical program.

Statuses use CVXPY's strings (``"optimal"``, ``"optimal_inaccurate"``, ``"infeasible"``, ...,
``"solver_error"``); a solver failure is a status, never an exception.

Fallback chain (``docs/numerics.md``)
    A definite answer is ``optimal``, ``infeasible`` or ``unbounded``. On anything else from the first solve
    (Clarabel's ``NumericalError``, ``InsufficientProgress``, ``MaxIterations``, ``MaxTime``,
    ``AlmostSolved``, ``AlmostPrimalInfeasible``, ``AlmostDualInfeasible``, ``Unsolved``, a panic; an
    ``AlmostSolved`` whose residuals and relative gap are within :data:`ALMOST_SOLVED_ACCEPT` is kept, as
    ``optimal_inaccurate``, and logged at DEBUG on ``"gcsbridge.solvers"``) :meth:`ConicProgram.solve` retries
    Clarabel with each of :data:`gcsbridge._lp.CONIC_RETRY_SETTINGS` ``["CLARABEL"]`` (merged over the
    caller's options), then hands the same matrices, as one CVXPY problem, to
    :func:`gcsbridge._lp.solve_cvxpy` with the other installed solvers of
    :data:`gcsbridge._lp.CONIC_FALLBACK_ORDER` (ECOS, SCS) and their settings. The first definite answer wins
    and is named in :attr:`ConicSolution.solver`; if only an ``AlmostSolved`` answer came back it is returned
    as ``optimal_inaccurate`` (logged on ``"gcsbridge.solvers"``); if nothing answers the status is
    ``"solver_error"`` and the message names every attempt. A first solve that answers costs nothing extra
    (one status comparison).
"""

from __future__ import annotations

import dataclasses
import logging
import time
import warnings
from typing import Any, Mapping, NamedTuple, Sequence

import numpy as np
import scipy.sparse as sp

from .._lp import (CONIC_FALLBACK_ORDER, CONIC_FALLBACK_SETTINGS, CONIC_RETRY_SETTINGS, LOGGER_NAME,
                   format_options, installed_cvxpy_solvers, solve_cvxpy)
from ..errors import InvalidInputError, SolverFailedError

__all__ = ["ConicBuilder", "ConicProgram", "ConicSolution", "CLARABEL_STATUS", "ALMOST_SOLVED_ACCEPT", "Coo",
           "coo", "kron", "sel", "eye", "block_diag", "hsum"]

solver_log = logging.getLogger(LOGGER_NAME)
"""The ``"gcsbridge.solvers"`` logger (:mod:`gcsbridge._lp`): the fallback chain logs its steps there at
DEBUG."""

CLARABEL_STATUS = {
    "Solved": "optimal",
    "AlmostSolved": "optimal_inaccurate",
    "PrimalInfeasible": "infeasible",
    "AlmostPrimalInfeasible": "infeasible_inaccurate",
    "DualInfeasible": "unbounded",
    "AlmostDualInfeasible": "unbounded_inaccurate",
    "MaxIterations": "user_limit",
    "MaxTime": "user_limit",
    "NumericalError": "solver_error",
    "InsufficientProgress": "solver_error",
    "Unsolved": "solver_error",
}
"""Clarabel's ``SolverStatus`` names mapped to CVXPY's status strings (as CVXPY's own Clarabel interface
does)."""

_OK = ("optimal", "optimal_inaccurate")
_DEFINITE = ("optimal", "infeasible", "unbounded")
_BAD_SETTING = "Clarabel: bad setting"
_ALMOST_ACCEPTED = "Clarabel: AlmostSolved, accepted"

#: an ``AlmostSolved`` answer of Clarabel is kept without a retry when its primal and dual residuals and its
#: relative duality gap ``|p - d| / max(1, |p|)`` are all at most this (100 times tighter than Clarabel's own
#: reduced tolerances, 1e-4 / 5e-5): relaxations that stop just short of the 1e-8 default tolerances keep
#: their answer (``docs/algorithms/gcs_trajopt.md`` §9).
ALMOST_SOLVED_ACCEPT = 1e-6
_CVXPY_ONLY_OPTIONS = ("accept_unknown", "use_quad_obj")


class Coo(NamedTuple):
    """A sparse matrix as plain COO triplets (numpy arrays); cheaper to combine than scipy objects for the
    many small blocks of a GCS program (each scipy.sparse construction costs tens of microseconds of index
    checks)."""

    r: np.ndarray
    c: np.ndarray
    v: np.ndarray
    shape: tuple[int, int]

    def __neg__(self) -> "Coo":
        return Coo(self.r, self.c, -self.v, self.shape)

    def scale(self, a: float) -> "Coo":
        return Coo(self.r, self.c, a * self.v, self.shape)

    def shift(self, rows: int = 0, cols: int = 0, shape=None) -> "Coo":
        """Entries moved by ``(rows, cols)`` inside a matrix of ``shape``."""
        return Coo(self.r + rows, self.c + cols, self.v, shape or self.shape)

    def remap_rows(self, new_rows: np.ndarray, nrows: int) -> "Coo":
        """Row ``i`` becomes row ``new_rows[i]`` of a matrix with ``nrows`` rows."""
        return Coo(np.asarray(new_rows)[self.r], self.c, self.v, (nrows, self.shape[1]))

    def rows_below(self, k: int) -> "Coo":
        """The first ``k`` rows."""
        m = self.r < k
        return Coo(self.r[m], self.c[m], self.v[m], (k, self.shape[1]))

    def tocsc(self) -> sp.csc_matrix:
        return sp.csc_matrix((self.v, (self.r, self.c)), shape=self.shape)


def coo(M) -> Coo:
    """Triplets of a scipy sparse (or dense) matrix, or ``M`` itself if it is a :class:`Coo`."""
    if isinstance(M, Coo):
        return M
    M = sp.coo_matrix(M)
    return Coo(M.row.astype(np.int64), M.col.astype(np.int64), np.asarray(M.data, dtype=float), M.shape)


def sel(rows, cols, shape, vals=None) -> Coo:
    """Entries ``vals`` (default ones) at ``(rows[k], cols[k])``."""
    rows = np.asarray(rows, dtype=np.int64).ravel()
    cols = np.asarray(cols, dtype=np.int64).ravel()
    if vals is None:
        vals = np.ones(rows.size)
    else:
        vals = np.broadcast_to(np.asarray(vals, dtype=float), rows.shape).copy()
    return Coo(rows, cols, vals, (int(shape[0]), int(shape[1])))


def eye(n: int) -> Coo:
    i = np.arange(n, dtype=np.int64)
    return Coo(i, i, np.ones(n), (n, n))


def kron(S: Coo, M: Coo) -> Coo:
    """Kronecker product ``S ⊗ M``."""
    S, M = coo(S), coo(M)
    mr, mc = M.shape
    r = (S.r[:, None] * mr + M.r[None, :]).ravel()
    c = (S.c[:, None] * mc + M.c[None, :]).ravel()
    v = (S.v[:, None] * M.v[None, :]).ravel()
    return Coo(r, c, v, (S.shape[0] * mr, S.shape[1] * mc))


def block_diag(blocks: Sequence[Coo]) -> Coo:
    blocks = [coo(B) for B in blocks]
    ro = np.concatenate([[0], np.cumsum([B.shape[0] for B in blocks])]).astype(np.int64)
    co = np.concatenate([[0], np.cumsum([B.shape[1] for B in blocks])]).astype(np.int64)
    if not blocks:
        return Coo(np.zeros(0, np.int64), np.zeros(0, np.int64), np.zeros(0), (0, 0))
    return Coo(np.concatenate([B.r + ro[k] for k, B in enumerate(blocks)]),
               np.concatenate([B.c + co[k] for k, B in enumerate(blocks)]),
               np.concatenate([B.v for B in blocks]), (int(ro[-1]), int(co[-1])))


def hsum(*blocks: Coo) -> Coo:
    """Sum of matrices of the same shape (duplicates are summed when the program is built)."""
    blocks = [coo(B) for B in blocks]
    return Coo(np.concatenate([B.r for B in blocks]), np.concatenate([B.c for B in blocks]),
               np.concatenate([B.v for B in blocks]), blocks[0].shape)


@dataclasses.dataclass(frozen=True)
class ConicSolution:
    """Outcome of :meth:`ConicProgram.solve`.

    Attributes
    ----------
    status : str
        CVXPY-style status string.
    x : numpy.ndarray or None
        Primal solution (``None`` unless ``status`` is optimal or optimal_inaccurate).
    cost : float
        ``c^T x + offset`` (``nan`` without a solution).
    solve_seconds : float
        Time in the solver (for CVXPY solvers: ``prob.solve`` minus its compilation).
    setup_seconds : float
        Time spent writing the data and setting the solver up (for CVXPY solvers: its compilation).
    message : str
    solver : str
        The solver (and settings) that gave this answer, e.g. ``"CLARABEL"``,
        ``"CLARABEL(max_step_fraction=0.95)"`` or ``"SCS"`` (the fallback chain of the module docstring).
    attempts : tuple of (str, str)
        ``(solver and settings, outcome)`` of every try before the answer (empty when the first solve
        answered).
    """

    status: str
    x: np.ndarray | None
    cost: float
    solve_seconds: float
    setup_seconds: float = 0.0
    message: str = ""
    solver: str = ""
    attempts: tuple = ()

    @property
    def success(self) -> bool:
        """The solver answered with a solution (status ``optimal`` or ``optimal_inaccurate``)."""
        return self.status in _OK

    @property
    def ok(self) -> bool:
        """Deprecated alias of :attr:`success` (goes away in gcsbridge 0.3)."""
        warnings.warn("ConicSolution.ok is deprecated, use .success (the name every result uses; "
                      ".ok goes away in gcsbridge 0.3)", DeprecationWarning, stacklevel=2)
        return self.success


class ConicBuilder:
    """Accumulate variables, a linear objective and constraint blocks; :meth:`build` returns a
    :class:`ConicProgram`.

    Constraint blocks are given as ``terms``: a list of ``(M, offset)`` pairs meaning
    ``sum M @ x[offset:offset + M.shape[1]]``. Parametric coefficients (``param`` entries) are triples
    ``(local_row, column, (name, index, scale))``: the coefficient of ``x[column]`` in that row is
    ``scale * params[name][index]``.
    """

    def __init__(self) -> None:
        self.num_vars = 0
        self._c: list[tuple[int, np.ndarray]] = []
        self._blocks: dict[str, list] = {"zero": [], "nonneg": [], "soc": []}
        self._integer: list[np.ndarray] = []
        self.offset = 0.0

    def variable(self, size: int, *, boolean: bool = False) -> int:
        """Reserve ``size`` variables; returns their offset."""
        off = self.num_vars
        self.num_vars += int(size)
        if boolean and size:
            self._integer.append(off + np.arange(size))
        return off

    def cost(self, offset: int, coef: np.ndarray) -> None:
        """Add ``coef @ x[offset:offset + len(coef)]`` to the objective."""
        self._c.append((offset, np.asarray(coef, dtype=float)))

    def _block(self, kind, terms, rhs, rows, param_a=(), param_b=(), cone_sizes=None, negate=False):
        rhs = np.zeros(rows) if rhs is None else np.broadcast_to(np.asarray(rhs, dtype=float), (rows,)).copy()
        coo_terms = []
        for M, off in terms:
            M = coo(M)
            if M.shape[0] != rows:
                raise ValueError(f"ConicBuilder: a term has {M.shape[0]} rows, expected {rows}")
            coo_terms.append((M, off))
        self._blocks[kind].append(dict(rows=rows, terms=coo_terms, rhs=rhs, param_a=list(param_a),
                                       param_b=list(param_b), cone_sizes=cone_sizes, negate=negate))

    def eq(self, terms, rhs=None, *, rows: int, param_a=(), param_b=()) -> None:
        """``sum M x = rhs`` (+ parametric coefficients / right-hand sides ``param_b``: ``(row, (name, index,
        scale))`` adds ``scale * params[name][index]`` to ``rhs[row]``)."""
        self._block("zero", terms, rhs, rows, param_a, param_b)

    def le(self, terms, rhs=None, *, rows: int, param_a=(), param_b=()) -> None:
        """``sum M x <= rhs``."""
        self._block("nonneg", terms, rhs, rows, param_a, param_b)

    def soc(self, terms, const=None, *, size: int, count: int) -> None:
        """``count`` second-order cones of dimension ``size``: rows ``j size .. (j+1) size - 1`` of
        ``sum M x + const`` are ``(t, u)`` with ``||u|| <= t``."""
        self._block("soc", terms, const, size * count, cone_sizes=(size, count), negate=True)

    def build(self) -> "ConicProgram":
        """Stack the blocks (zero cone, then nonnegative orthant, then second-order cones) into one CSC
        matrix.

        A parametric coefficient is stored as an explicit zero, so that it has a slot in the sparsity pattern;
        the slot's position in ``A.data`` is recorded (:func:`_data_positions`) and
        :meth:`ConicProgram.set_parameters` writes the value there.
        """
        st = _stack_blocks(self._blocks)
        A = sp.csc_matrix((st["vals"], (st["rows"], st["cols"])), shape=(st["num_rows"], self.num_vars))
        A.sum_duplicates()
        A.sort_indices()
        pos = _data_positions(A, st["pa_rows"], st["pa_cols"])
        c = np.zeros(self.num_vars)
        for off, coef in self._c:
            c[off : off + coef.size] += coef
        integer = np.concatenate(self._integer) if self._integer else np.zeros(0, dtype=int)
        return ConicProgram(c=c, A=A, b=st["b"], zero=st["zero"], nonneg=st["nonneg"], soc=st["soc"],
                            offset=self.offset, integer=integer, param_a=(pos, st["pa_spec"]),
                            param_b=(np.asarray(st["pb_rows"], dtype=int), st["pb_spec"]))


def _stack_blocks(blocks: Mapping[str, list]) -> dict[str, Any]:
    """The triplets, right-hand side, cone sizes and parametric entries of ``blocks`` stacked in cone order
    (``"zero"``, ``"nonneg"``, ``"soc"``; blocks in the order they were added); a second-order-cone block is
    negated (``s = const + M x``, so ``A = -M``, ``b = const``)."""
    rows_l, cols_l, vals_l, b_l = [], [], [], []
    pa_rows, pa_cols, pa_spec = [], [], []
    pb_rows, pb_spec = [], []
    dims = {"zero": 0, "nonneg": 0}
    soc_sizes: list[int] = []
    r0 = 0
    for kind in ("zero", "nonneg", "soc"):
        for blk in blocks[kind]:
            sgn = -1.0 if blk["negate"] else 1.0
            for M, off in blk["terms"]:
                rows_l.append(M.r + r0)
                cols_l.append(M.c + off)
                vals_l.append(sgn * M.v)
            for lr, col, spec in blk["param_a"]:
                pa_rows.append(r0 + lr)
                pa_cols.append(col)
                pa_spec.append((spec[0], spec[1], sgn * spec[2]))
            for lr, spec in blk["param_b"]:
                pb_rows.append(r0 + lr)
                pb_spec.append(spec)
            b_l.append(blk["rhs"])
            if kind == "soc":
                size, count = blk["cone_sizes"]
                soc_sizes += [size] * count
            else:
                dims[kind] += blk["rows"]
            r0 += blk["rows"]
    # parametric entries are stored as explicit zeros so that they have a slot in the sparsity pattern
    any_entries = bool(rows_l or pa_rows)
    rows = np.concatenate(rows_l + [np.asarray(pa_rows, dtype=int)]) if any_entries else np.zeros(0, int)
    cols = np.concatenate(cols_l + [np.asarray(pa_cols, dtype=int)]) if any_entries else np.zeros(0, int)
    vals = np.concatenate(vals_l + [np.zeros(len(pa_rows))]) if any_entries else np.zeros(0)
    return dict(rows=rows, cols=cols, vals=vals, num_rows=r0, b=np.concatenate(b_l) if b_l else np.zeros(0),
                zero=dims["zero"], nonneg=dims["nonneg"], soc=tuple(soc_sizes), pa_rows=pa_rows,
                pa_cols=pa_cols, pa_spec=pa_spec, pb_rows=pb_rows, pb_spec=pb_spec)


def _data_positions(A: sp.csc_matrix, rows: Sequence[int], cols: Sequence[int]) -> np.ndarray:
    """Index into ``A.data`` of the entry ``(rows[k], cols[k])`` of a CSC matrix with sorted indices (the
    entry must be in the sparsity pattern)."""
    pos = np.empty(len(rows), dtype=np.int64)
    for k, (r, cidx) in enumerate(zip(rows, cols)):
        lo, hi = A.indptr[cidx], A.indptr[cidx + 1]
        j = lo + int(np.searchsorted(A.indices[lo:hi], r))
        assert j < hi and A.indices[j] == r
        pos[k] = j
    return pos


class ConicProgram:
    """``min c^T x + offset  s.t.  A x + s = b, s in K`` with parametric entries (see :class:`ConicBuilder`).

    Attributes
    ----------
    c, A, b : numpy.ndarray, scipy.sparse.csc_matrix, numpy.ndarray
    zero, nonneg : int
        Row counts of the zero cone and of the nonnegative orthant (in this order, then the second-order
        cones).
    soc : tuple of int
        Dimensions of the second-order cones, in row order.
    integer : numpy.ndarray of int
        Indices of boolean variables (solvable only by a mixed-integer solver through CVXPY).
    """

    def __init__(self, *, c, A, b, zero, nonneg, soc, offset, integer, param_a, param_b) -> None:
        self.c, self.A, self.b = c, A, b
        self.zero, self.nonneg, self.soc = int(zero), int(nonneg), tuple(soc)
        self.offset = float(offset)
        self.integer = np.asarray(integer, dtype=int)
        self._base_a = A.data.copy()
        self._b0 = np.asarray(b, dtype=float).copy()
        self._pa_pos, pa_spec = param_a
        self._pb_rows, pb_spec = param_b
        self._pa = self._spec_arrays(pa_spec)
        self._pb = self._spec_arrays(pb_spec)

    @staticmethod
    def _spec_arrays(spec):
        out: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        names = sorted({s[0] for s in spec})
        for name in names:
            sel = np.array([k for k, s in enumerate(spec) if s[0] == name], dtype=int)
            idx = np.array([spec[k][1] for k in sel], dtype=int)
            scale = np.array([spec[k][2] for k in sel], dtype=float)
            out[name] = (sel, idx, scale)
        return out

    def with_nonneg_rows(self, G: sp.spmatrix, h: np.ndarray) -> "ConicProgram":
        """A copy with the rows ``G x <= h`` put in front of the nonnegative orthant (needs no parametric
        ``A`` entries; parametric right-hand sides must lie in the zero cone)."""
        if self._pa_pos.size or np.any(self._pb_rows >= self.zero):
            raise ValueError("with_nonneg_rows: parametric entries outside the zero cone")
        z = self.zero
        A = self.A.tocsr()
        A2 = sp.vstack([A[:z], sp.csr_matrix(G), A[z:]], format="csc")
        A2.sort_indices()
        b2 = np.concatenate([self._b0[:z], np.asarray(h, dtype=float), self._b0[z:]])
        pb_spec = [(name, int(i), float(sc)) for name, (sel, idx, scale) in self._pb.items()
                   for i, sc in zip(idx, scale)]
        pb_rows = np.concatenate([self._pb_rows[sel] for sel, _, _ in self._pb.values()]) if self._pb \
            else np.zeros(0, int)
        return ConicProgram(c=self.c, A=A2, b=b2, zero=z, nonneg=self.nonneg + G.shape[0], soc=self.soc,
                            offset=self.offset, integer=self.integer, param_a=(np.zeros(0, np.int64), []),
                            param_b=(pb_rows, pb_spec))

    @property
    def num_vars(self) -> int:
        return self.A.shape[1]

    @property
    def num_rows(self) -> int:
        return self.A.shape[0]

    def set_parameters(self, params: Mapping[str, np.ndarray]) -> None:
        """Write the parameter values into ``A`` (in place, same sparsity pattern) and ``b``."""
        data = self._base_a.copy()
        for name, (sel, idx, scale) in self._pa.items():
            v = np.asarray(params[name], dtype=float)
            np.add.at(data, self._pa_pos[sel], scale * v[idx])
        self.A.data[:] = data
        bb = self._b0.copy()
        for name, (sel, idx, scale) in self._pb.items():
            v = np.asarray(params[name], dtype=float)
            np.add.at(bb, self._pb_rows[sel], scale * v[idx])
        self.b = bb

    def solve(self, solver: str, solver_options: Mapping[str, Any] | None = None,
              params: Mapping[str, np.ndarray] | None = None, *, fallback: bool = True) -> ConicSolution:
        """Solve with ``solver`` (``"CLARABEL"`` directly; anything else through CVXPY); never raises on
        failure.

        When the first solve gives no definite answer and ``fallback`` is true, the fallback chain of the
        module docstring runs; :attr:`ConicSolution.solver` names the step that answered.
        """
        t0 = time.perf_counter()
        if params is not None:
            self.set_parameters(params)
        opts = dict(solver_options or {})
        name = solver.upper()
        if name == "CLARABEL" and self.integer.size == 0:
            res = self._solve_clarabel(dict(opts), t0)
            final = res.status in _DEFINITE or res.message.startswith((_ALMOST_ACCEPTED, _BAD_SETTING))
            if final or not fallback:
                return res
            return self._clarabel_fallback(opts, res, t0)
        return self._solve_cvxpy(name, opts, t0, fallback=fallback)

    def _clarabel_fallback(self, opts: dict, first: ConicSolution, t0: float) -> ConicSolution:
        """The chain after a first Clarabel solve without a definite answer (module docstring): Clarabel with
        each retry setting, then the other installed solvers through CVXPY, then an ``AlmostSolved`` answer if
        one came back, else ``"solver_error"`` naming every attempt."""
        what = f"GCS conic program ({self.num_vars} variables, {self.num_rows} rows)"
        attempts = [("CLARABEL", first.message or first.status)]
        solver_log.debug("%s: CLARABEL returned %s; trying the fallback chain", what,
                         first.message or first.status)
        inaccurate = first if first.status == "optimal_inaccurate" else None
        solve_s = first.solve_seconds
        for extra in CONIC_RETRY_SETTINGS.get("CLARABEL", []):
            label = f"CLARABEL({format_options(extra)})"
            res = self._solve_clarabel({**opts, **extra}, time.perf_counter())
            solve_s += res.solve_seconds
            if res.status in _DEFINITE or res.message.startswith(_ALMOST_ACCEPTED):
                solver_log.debug("%s: answered by %s after %s", what, label, attempts)
                return dataclasses.replace(res, solver=label, attempts=tuple(attempts), solve_seconds=solve_s,
                                           setup_seconds=time.perf_counter() - t0 - solve_s)
            attempts.append((label, res.message or res.status))
            solver_log.debug("%s: %s returned %s", what, label, res.message or res.status)
            if res.status == "optimal_inaccurate" and inaccurate is None:
                inaccurate = dataclasses.replace(res, solver=label)
        installed = installed_cvxpy_solvers()
        others = [s.upper() for s in CONIC_FALLBACK_ORDER
                  if s.upper() != "CLARABEL" and s.upper() in installed]
        res = None
        if others:  # the same matrices through CVXPY, with the other solvers of the chain
            res = self._solve_cvxpy(others[0], {}, time.perf_counter(), fallback=True,
                                    fallback_solvers=others, first_options=None)
            attempts += list(res.attempts)
            if res.status not in _DEFINITE and not res.attempts:
                attempts.append((others[0], res.message or res.status))
            solve_s += res.solve_seconds
        answered = res is not None and (
            res.status in _DEFINITE or (res.status == "optimal_inaccurate" and res.x is not None))
        if answered:
            solver_log.debug("%s: answered by %s after %s", what, res.solver, attempts)
            return dataclasses.replace(res, attempts=tuple(attempts), solve_seconds=solve_s,
                                       setup_seconds=time.perf_counter() - t0 - solve_s)
        if inaccurate is not None:
            solver_log.debug("%s: no definite answer; accepting the AlmostSolved answer of %s (tried %s)",
                             what, inaccurate.solver or "CLARABEL", attempts)
            return dataclasses.replace(
                inaccurate, solver=inaccurate.solver or "CLARABEL", attempts=tuple(attempts),
                message=f"AlmostSolved (no definite answer from {len(attempts)} attempts)",
                solve_seconds=solve_s, setup_seconds=time.perf_counter() - t0 - solve_s)
        tried = "; ".join(f"{lab}: {out}" for lab, out in attempts)
        return ConicSolution(
            "solver_error", None, float("nan"), solve_s, time.perf_counter() - t0 - solve_s,
            f"no solver gave a definite answer for the {self.num_rows}x{self.num_vars} program; "
            f"tried {tried}",
            solver="", attempts=tuple(attempts))

    def _solve_clarabel(self, opts: dict, t0: float) -> ConicSolution:
        """One solve through Clarabel's Python API (``P = 0``; cones: zero, nonnegative, second-order)."""
        import clarabel  # a dependency, imported when first used (its import is not free)

        settings = clarabel.DefaultSettings()
        settings.verbose = bool(opts.pop("verbose", False))
        for key in _CVXPY_ONLY_OPTIONS:
            opts.pop(key, None)
        for key, val in opts.items():
            try:
                setattr(settings, key, val)
            except (AttributeError, TypeError) as exc:
                return ConicSolution("solver_error", None, float("nan"), 0.0, time.perf_counter() - t0,
                                     f"{_BAD_SETTING} {key!r}: {exc}")
        cones = []
        if self.zero:
            cones.append(clarabel.ZeroConeT(self.zero))
        if self.nonneg:
            cones.append(clarabel.NonnegativeConeT(self.nonneg))
        cones += [clarabel.SecondOrderConeT(k) for k in self.soc]
        n = self.num_vars
        P = sp.csc_matrix((n, n))
        try:
            s = clarabel.DefaultSolver(P, self.c, self.A, self.b, cones, settings)
            t1 = time.perf_counter()
            sol = s.solve()
        except BaseException as exc:  # Clarabel panics surface as pyo3 PanicException (a BaseException)
            if isinstance(exc, (KeyboardInterrupt, SystemExit)):
                raise
            return ConicSolution("solver_error", None, float("nan"), 0.0, time.perf_counter() - t0,
                                 f"Clarabel raised {type(exc).__name__}: {exc}")
        t2 = time.perf_counter()
        status = CLARABEL_STATUS.get(str(sol.status), "solver_error")
        if status not in _OK:
            return ConicSolution(status, None, float("nan"), t2 - t1, t1 - t0, f"Clarabel: {sol.status}",
                                 solver="CLARABEL")
        x = np.asarray(sol.x, dtype=float)
        msg = self._almost_solved_message(sol) if status == "optimal_inaccurate" else ""
        return ConicSolution(status, x, float(self.c @ x) + self.offset, t2 - t1, t1 - t0, msg,
                             solver="CLARABEL")

    def _almost_solved_message(self, sol) -> str:
        """The message of an ``AlmostSolved`` answer: marked accepted (:data:`ALMOST_SOLVED_ACCEPT`, logged at
        DEBUG) when its residuals and relative duality gap are small enough, else plain."""
        msg = f"Clarabel: {sol.status}"
        try:
            p, d = float(sol.obj_val), float(sol.obj_val_dual)
            gap = abs(p - d) / max(1.0, abs(p))
            rp, rd = float(sol.r_prim), float(sol.r_dual)
        except (AttributeError, TypeError, ValueError):  # pragma: no cover - older clarabel
            gap = rp = rd = float("inf")
        if max(gap, rp, rd) <= ALMOST_SOLVED_ACCEPT:
            msg = f"{_ALMOST_ACCEPTED} (r_prim {rp:.1e}, r_dual {rd:.1e}, gap {gap:.1e})"
            solver_log.debug("GCS conic program (%d variables, %d rows): %s", self.num_vars, self.num_rows,
                             msg)
        return msg

    def _cvxpy_problem(self):
        """The same matrices as one CVXPY problem: ``A_z x == b_z``, ``A_l x <= b_l``, ``b_s - A_s x`` in the
        second-order cones (runs of equal-size cones as one vectorized constraint each), boolean copies of the
        integer variables. Returns ``(problem, x)``."""
        import cvxpy as cp  # a dependency, imported when first used (its import is slow)

        x = cp.Variable(self.num_vars)
        A, b = self.A.tocsr(), self.b
        z, l0 = self.zero, self.zero + self.nonneg
        cons = []
        if self.integer.size:
            cons.append(x[self.integer] == cp.Variable(self.integer.size, boolean=True))
        if z:
            cons.append(A[:z] @ x == b[:z])
        if self.nonneg:
            cons.append(A[z:l0] @ x <= b[z:l0])
        if self.soc:
            S = b[l0:] - A[l0:] @ x
            r = 0
            sizes = np.asarray(self.soc)
            k = 0
            while k < sizes.size:
                j = k
                while j < sizes.size and sizes[j] == sizes[k]:
                    j += 1
                size, cnt = int(sizes[k]), j - k
                blk = cp.reshape(S[r : r + size * cnt], (size, cnt), order="F")
                cons.append(cp.SOC(blk[0, :], blk[1:, :], axis=0))
                r += size * cnt
                k = j
        return cp.Problem(cp.Minimize(self.c @ x), cons), x

    def _solve_cvxpy(self, solver: str, opts: dict, t0: float, *, fallback: bool = True,
                     fallback_solvers: Sequence[str] | None = None,
                     first_options: Any = "user") -> ConicSolution:
        """The same matrices as one CVXPY problem (:meth:`_cvxpy_problem`), solved by
        :func:`gcsbridge._lp.solve_cvxpy` (its chain when ``fallback``); a failure of the whole chain is a
        ``"solver_error"`` status naming the attempts."""
        n = self.num_vars
        prob, x = self._cvxpy_problem()
        t1 = time.perf_counter()
        msg, label, attempts = "", solver, ()
        if first_options is None:  # a fallback step of the Clarabel chain: the solver's own fallback settings
            opts = dict(CONIC_FALLBACK_SETTINGS.get(solver, {}))
        order = CONIC_FALLBACK_ORDER if fallback_solvers is None else fallback_solvers
        try:
            sol = solve_cvxpy(prob, solver=solver, solver_options=opts, fallback=fallback,
                              fallback_solvers=order,
                              what=f"GCS conic program ({n} variables, {self.num_rows} rows)",
                              shape=(self.num_rows, n))
            status, label, attempts = sol.status, sol.solver, sol.attempts
        except SolverFailedError as exc:
            status, msg, attempts = "solver_error", str(exc), exc.attempts
            label = ""
        except InvalidInputError as exc:  # unknown solver or options it rejects: a status, as for Clarabel
            status, msg = "solver_error", str(exc)
            label = ""
        t2 = time.perf_counter()
        comp = min(float(getattr(prob, "compilation_time", None) or 0.0), t2 - t1)
        if status not in _OK or x.value is None:
            return ConicSolution(status if status not in _OK else "solver_error", None, float("nan"),
                                 t2 - t1 - comp, t1 - t0 + comp, msg, solver=label, attempts=tuple(attempts))
        xv = np.asarray(x.value, dtype=float)
        return ConicSolution(status, xv, float(self.c @ xv) + self.offset, t2 - t1 - comp, t1 - t0 + comp,
                             msg, solver=label, attempts=tuple(attempts))
