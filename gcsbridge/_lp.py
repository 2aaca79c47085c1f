"""Small linear programs, solved fast: one entry point :func:`solve_lp` over several back ends.

Region-graph construction solves thousands of tiny LPs (``n <= 8`` variables, tens of rows), where the cost of a
call is mostly overhead (DESIGN.md §3.13): ``scipy.optimize.linprog`` costs ~1.5 ms per LP, HiGHS through
``highspy`` with a reused solver object and presolve off ~0.3 ms, and a model passed once with only its cost
changed (bounding boxes, :func:`box_lps`) less again. The back end is chosen by the ``solver`` string:

``"highs"`` (default)
    HiGHS through ``highspy`` directly (a reused, thread-local solver object; presolve off).
``"scipy"`` / ``"scipy-highs"`` / ``"highs-ds"`` / ``"highs-ipm"``
    :func:`scipy.optimize.linprog` with ``method="highs"`` (for the first two) or the named method.
any CVXPY solver name (``"CLARABEL"``, ``"SCIPY"``, ``"ECOS"``, ``"GLPK"``, ...)
    the LP is modelled in CVXPY and solved by that solver (never an implicit choice).

All back ends return the same :class:`LPSolution` (status ``"optimal" | "infeasible" | "unbounded"``); any other
outcome raises :class:`~gcsbridge.errors.SolverError`.
"""

from __future__ import annotations

import dataclasses
import threading
from typing import Any, Mapping

import numpy as np

from .errors import InvalidInputError, SolverError

__all__ = ["LPSolution", "solve_lp", "box_lps", "SCIPY_METHODS"]

SCIPY_METHODS = {"scipy": "highs", "scipy-highs": "highs", "highs-ds": "highs-ds", "highs-ipm": "highs-ipm"}


@dataclasses.dataclass(frozen=True)
class LPSolution:
    """Outcome of one LP ``min c^T x  s.t.  A_ub x <= b_ub,  lb <= x <= ub``.

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"infeasible"`` or ``"unbounded"``.
    x : numpy.ndarray or None
        A minimizer (``None`` unless optimal).
    fun : float
        Optimal value (``inf`` when infeasible, ``-inf`` when unbounded).
    """

    status: str
    x: np.ndarray | None
    fun: float


_local = threading.local()
_HIGHS_INF = np.inf  # highspy.kHighsInf


def _highs_cls():
    try:  # the raw binding does not print HiGHS's banner on first construction
        from highspy._core import _Highs

        return _Highs
    except ImportError:  # pragma: no cover - other highspy layouts
        import highspy

        return highspy.Highs


def _new_highs(solver_options: Mapping[str, Any] | None = None):
    h = _highs_cls()()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("presolve", "off")
    for k, v in dict(solver_options or {}).items():
        status = h.setOptionValue(str(k), v)
        if int(status) != 0:  # kOk == 0
            raise InvalidInputError(f"HiGHS rejected option {k}={v!r}")
    return h


def _shared_highs():
    h = getattr(_local, "highs", None)
    if h is None:
        h = _new_highs()
        _local.highs = h
    return h


def _as_arrays(c, A_ub, b_ub, lb, ub):
    c = np.ascontiguousarray(c, dtype=float)
    n = c.shape[0]
    A_ub = np.ascontiguousarray(A_ub, dtype=float).reshape(-1, n)
    b_ub = np.ascontiguousarray(b_ub, dtype=float).reshape(-1)
    lb = np.full(n, -np.inf) if lb is None else np.ascontiguousarray(np.broadcast_to(lb, (n,)), dtype=float)
    ub = np.full(n, np.inf) if ub is None else np.ascontiguousarray(np.broadcast_to(ub, (n,)), dtype=float)
    return c, A_ub, b_ub, lb, ub


_INDEX_CACHE: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}


def _dense_rowwise_index(m: int, n: int):
    key = (m, n)
    idx = _INDEX_CACHE.get(key)
    if idx is None:
        idx = (np.arange(0, m * n, n, dtype=np.int32), np.tile(np.arange(n, dtype=np.int32), m))
        if len(_INDEX_CACHE) < 4096:
            _INDEX_CACHE[key] = idx
    return idx


def _pass_model(h, c, A_ub, b_ub, lb, ub) -> None:
    """Load ``min c^T x, A_ub x <= b_ub, lb <= x <= ub`` (dense, row-wise) into HiGHS in one call."""
    m, n = A_ub.shape
    inf = _HIGHS_INF
    start, index = _dense_rowwise_index(m, n)
    h.clearModel()
    status = h.passModel(
        n, m, m * n, 2, 1, 0.0,  # rowwise format, minimize, no offset
        c,
        lb,
        ub,
        np.full(m, -inf),
        b_ub,
        start,
        index,
        np.ascontiguousarray(A_ub).ravel(),
        np.zeros(n, dtype=np.int32),  # continuous
    )
    if int(status) < 0:  # kError == -1 (a warning, 1, is fine)
        raise SolverError(f"HiGHS could not load the LP (status {status})")


def _highs_status(h, what: str) -> str:
    import highspy

    ms = h.getModelStatus()
    S = highspy.HighsModelStatus
    if ms == S.kOptimal:
        return "optimal"
    if ms == S.kInfeasible:
        return "infeasible"
    if ms == S.kUnbounded:
        return "unbounded"
    if ms == S.kUnboundedOrInfeasible:
        return "unbounded_or_infeasible"
    if ms == S.kModelEmpty:
        return "optimal"
    raise SolverError(f"{what}: HiGHS returned model status {h.modelStatusToString(ms)}")


def _solve_highspy(c, A_ub, b_ub, lb, ub, solver_options, what: str) -> LPSolution:
    h = _new_highs(solver_options) if solver_options else _shared_highs()
    _pass_model(h, c, A_ub, b_ub, lb, ub)
    h.run()
    status = _highs_status(h, what)
    if status == "unbounded_or_infeasible":
        # decide with a pure feasibility problem (zero cost)
        _pass_model(h, np.zeros_like(c), A_ub, b_ub, lb, ub)
        h.run()
        status = "unbounded" if _highs_status(h, what) == "optimal" else "infeasible"
    if status == "optimal":
        x = np.array(h.getSolution().col_value, dtype=float)
        return LPSolution("optimal", x, float(c @ x))
    return LPSolution(status, None, np.inf if status == "infeasible" else -np.inf)


def _solve_scipy(c, A_ub, b_ub, lb, ub, method, solver_options, what: str) -> LPSolution:
    import scipy.optimize

    bounds = list(zip([None if not np.isfinite(v) else v for v in lb], [None if not np.isfinite(v) else v for v in ub]))
    try:
        res = scipy.optimize.linprog(
            c, A_ub=A_ub if A_ub.shape[0] else None, b_ub=b_ub if A_ub.shape[0] else None, bounds=bounds,
            method=method, options=dict(solver_options or {}),
        )
    except ValueError as exc:
        raise InvalidInputError(f"{what}: linprog(method={method!r}) could not run: {exc}") from exc
    if res.status == 0:
        x = np.asarray(res.x, dtype=float)
        return LPSolution("optimal", x, float(c @ x))
    if res.status == 2:
        return LPSolution("infeasible", None, np.inf)
    if res.status == 3:
        return LPSolution("unbounded", None, -np.inf)
    raise SolverError(f"{what}: linprog(method={method!r}) failed with status {res.status}: {res.message}")


def _solve_cvxpy(c, A_ub, b_ub, lb, ub, solver, solver_options, what: str) -> LPSolution:
    import cvxpy as cp

    if solver.upper() not in cp.installed_solvers():
        raise InvalidInputError(
            f"{what}: unknown LP solver {solver!r}; use 'highs', one of {sorted(SCIPY_METHODS)} or an installed "
            f"CVXPY solver {cp.installed_solvers()}"
        )
    n = c.shape[0]
    x = cp.Variable(n)
    cons = []
    if A_ub.shape[0]:
        cons.append(A_ub @ x <= b_ub)
    fin_lo, fin_hi = np.isfinite(lb), np.isfinite(ub)
    if fin_lo.any():
        cons.append(x[np.flatnonzero(fin_lo)] >= lb[fin_lo])
    if fin_hi.any():
        cons.append(x[np.flatnonzero(fin_hi)] <= ub[fin_hi])
    prob = cp.Problem(cp.Minimize(c @ x), cons)
    try:
        prob.solve(solver=solver.upper(), **dict(solver_options or {}))
    except cp.error.SolverError as exc:
        raise SolverError(f"{what}: CVXPY solver {solver} failed: {exc}") from exc
    if prob.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) and x.value is not None:
        xv = np.asarray(x.value, dtype=float)
        return LPSolution("optimal", xv, float(c @ xv))
    if prob.status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        return LPSolution("infeasible", None, np.inf)
    if prob.status in (cp.UNBOUNDED, cp.UNBOUNDED_INACCURATE):
        return LPSolution("unbounded", None, -np.inf)
    raise SolverError(f"{what}: CVXPY solver {solver} returned status {prob.status}")


def solve_lp(
    c,
    A_ub,
    b_ub,
    lb=None,
    ub=None,
    *,
    solver: str = "highs",
    solver_options: Mapping[str, Any] | None = None,
    what: str = "LP",
) -> LPSolution:
    """Solve ``min c^T x  s.t.  A_ub x <= b_ub,  lb <= x <= ub`` with the back end named by ``solver``.

    Parameters
    ----------
    c : array_like, shape (n,)
    A_ub : array_like, shape (m, n)
    b_ub : array_like, shape (m,)
    lb, ub : array_like, shape (n,), optional
        Variable bounds; ``±inf`` (or ``None`` for all) means free.
    solver : str
        ``"highs"`` (highspy, default), a SciPy ``linprog`` method (``"scipy"``, ``"highs-ds"``, ``"highs-ipm"``)
        or a CVXPY solver name.
    solver_options : mapping, optional
        Passed to the back end (HiGHS options, ``linprog`` options or CVXPY ``solve`` keywords).
    what : str
        Name of the caller, used in error messages.

    Returns
    -------
    LPSolution

    Raises
    ------
    InvalidInputError
        Unknown solver or option.
    SolverError
        Any outcome other than optimal, infeasible or unbounded.
    """
    c, A_ub, b_ub, lb, ub = _as_arrays(c, A_ub, b_ub, lb, ub)
    if not isinstance(solver, str):
        raise InvalidInputError(f"{what}: solver must be a string, got {type(solver)!r}")
    key = solver.lower()
    if key == "highs":
        return _solve_highspy(c, A_ub, b_ub, lb, ub, solver_options, what)
    if key in SCIPY_METHODS:
        return _solve_scipy(c, A_ub, b_ub, lb, ub, SCIPY_METHODS[key], solver_options, what)
    return _solve_cvxpy(c, A_ub, b_ub, lb, ub, solver, solver_options, what)


def box_lps(A, b, *, solver: str = "highs", solver_options: Mapping[str, Any] | None = None):
    """Tight axis-aligned bounding box of ``{x : A x <= b}`` by ``2 n`` LPs ``min / max e_k^T x``.

    With ``solver="highs"`` the model is passed to HiGHS once and only the cost vector changes between the
    ``2 n`` solves (each warm-started from the previous basis), as Drake's ``ComputePairwiseIntersections``
    reuses one program. Other solvers solve ``2 n`` independent LPs through :func:`solve_lp`.

    Returns
    -------
    lower, upper : numpy.ndarray, shape (n,)
    points : numpy.ndarray, shape (2 n, n)
        The minimizers and maximizers (``points[2k]`` attains ``lower[k]``, ``points[2k+1]`` ``upper[k]``):
        points of the set (to the solver's feasibility tolerance), reused as cheap witnesses of overlap.
    num_lps : int
        LPs solved (``2 n`` unless the set is found empty or unbounded first).

    Raises
    ------
    EmptySetError, UnboundedSetError
        If the set is empty, or unbounded along some axis.
    """
    from .errors import EmptySetError, UnboundedSetError

    A = np.ascontiguousarray(A, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    n = A.shape[1]
    lo = np.empty(n)
    hi = np.empty(n)
    X = np.empty((2 * n, n))
    count = 0
    if solver.lower() == "highs":
        h = _new_highs(solver_options) if solver_options else _shared_highs()
        _pass_model(h, np.zeros(n), A, b, np.full(n, -np.inf), np.full(n, np.inf))
        idx = np.arange(n, dtype=np.int32)
        for k in range(n):
            for sign, out in ((1.0, lo), (-1.0, hi)):
                cost = np.zeros(n)
                cost[k] = sign
                h.changeColsCost(n, idx, cost)
                h.run()
                count += 1
                status = _highs_status(h, "bounding_box")
                if status == "optimal":
                    x = np.asarray(h.getSolution().col_value, dtype=float)
                    out[k] = x[k]
                    X[2 * k + (sign < 0)] = x
                    continue
                sol = solve_lp(cost, A, b, solver="highs", what="bounding_box")  # resolve the ambiguity
                if sol.status == "infeasible":
                    raise EmptySetError("bounding_box: the polyhedron is empty")
                if sol.status == "unbounded":
                    raise UnboundedSetError(f"bounding_box: the polyhedron is unbounded along axis {k}")
                out[k] = float(sol.x[k])  # pragma: no cover - HiGHS disagreed with itself
                X[2 * k + (sign < 0)] = sol.x
                _pass_model(h, cost, A, b, np.full(n, -np.inf), np.full(n, np.inf))
        return lo, hi, X, count
    for k in range(n):
        for sign, out in ((1.0, lo), (-1.0, hi)):
            cost = np.zeros(n)
            cost[k] = sign
            sol = solve_lp(cost, A, b, solver=solver, solver_options=solver_options, what="bounding_box")
            count += 1
            if sol.status == "infeasible":
                raise EmptySetError("bounding_box: the polyhedron is empty")
            if sol.status == "unbounded":
                raise UnboundedSetError(f"bounding_box: the polyhedron is unbounded along axis {k}")
            out[k] = float(sol.x[k])
            X[2 * k + (sign < 0)] = sol.x
    return lo, hi, X, count


def margin_lps_batched(blocks, upper: float = 0.0) -> np.ndarray:
    """Solve independent margin LPs ``max r_k  s.t.  Â_k x_k + r_k 1 <= b̂_k,  r_k <= upper`` in one HiGHS call.

    The LPs share no variable, so the block-diagonal LP ``max sum_k r_k`` decomposes: its optimal ``r_k`` are
    the optima of the individual LPs. One call for a batch of small LPs saves HiGHS's per-call set-up time
    (~25% for batches of ~10 LPs with 60 rows and 8 columns). ``blocks`` is a sequence of ``(Â_k, b̂_k)`` with a
    common number of columns ``n``.

    Returns
    -------
    numpy.ndarray, shape (len(blocks),)
        ``r_k*`` (``inf`` if a block is unbounded, only possible with ``upper = inf``).

    Raises
    ------
    SolverError
        If HiGHS does not report the batch optimal (callers then fall back to single LPs).
    """
    K = len(blocks)
    if K == 0:
        return np.empty(0)
    n = blocks[0][0].shape[1]
    w = n + 1
    ms = np.array([A.shape[0] for A, _ in blocks])
    rows = int(ms.sum())
    vals = np.empty((rows, w))
    vals[:, :n] = np.concatenate([A for A, _ in blocks])
    vals[:, n] = 1.0
    col0 = np.repeat(np.arange(K) * w, ms)
    index = (col0[:, None] + np.arange(w)[None, :]).astype(np.int32).ravel()
    start = np.arange(0, rows * w, w, dtype=np.int32)
    b = np.concatenate([bb for _, bb in blocks])
    ncol = K * w
    c = np.zeros(ncol)
    c[n::w] = -1.0
    ub = np.full(ncol, np.inf)
    ub[n::w] = upper
    h = _shared_highs()
    h.clearModel()
    status = h.passModel(ncol, rows, rows * w, 2, 1, 0.0, c, np.full(ncol, -np.inf), ub, np.full(rows, -np.inf), b,
                         start, index, vals.ravel(), np.zeros(ncol, dtype=np.int32))
    if int(status) < 0:
        raise SolverError(f"HiGHS could not load the batched LP (status {status})")
    h.run()
    if _highs_status(h, "margin_lps_batched") != "optimal":
        raise SolverError("margin_lps_batched: the batch was not solved to optimality")
    x = np.asarray(h.getSolution().col_value, dtype=float)
    return x[n::w].copy()
