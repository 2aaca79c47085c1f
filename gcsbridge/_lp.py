"""Small linear and conic programs, solved fast and robustly: :func:`solve_lp` and :func:`solve_cvxpy`.

Region-graph construction solves thousands of tiny LPs (``n <= 8`` variables, tens of rows), where the cost of
a call is mostly overhead (DESIGN.md §3.13): ``scipy.optimize.linprog`` costs ~1.5 ms per LP, HiGHS through
``highspy`` with a reused solver object and presolve off ~0.3 ms, and a model passed once with only its cost
changed (bounding boxes, :func:`box_lps`) less again. The back end of :func:`solve_lp` is chosen by
``solver``:

``"highs"`` (default)
    HiGHS through ``highspy`` directly (a reused, thread-local solver object; presolve off).
``"scipy"`` / ``"scipy-highs"`` / ``"highs-ds"`` / ``"highs-ipm"``
    :func:`scipy.optimize.linprog` with ``method="highs"`` (for the first two) or the named method.
any CVXPY solver name (``"CLARABEL"``, ``"SCIPY"``, ``"ECOS"``, ``"GLPK"``, ...)
    the LP is modelled in CVXPY and solved by that solver.

Fallback chain (``docs/numerics.md``)
    A *definite* answer is ``optimal`` (with a point that satisfies the rows to ``1e-6`` relative to their
    norm), ``infeasible`` or ``unbounded``. Anything else (HiGHS ``Unknown``, iteration limits, SciPy status
    4, a CVXPY solver error or an ``*_inaccurate`` status) is not an answer, and the next step of a fixed
    chain is tried:

    1. the requested solver with the requested options;
    2. HiGHS (highspy) on the row-normalised LP (``a_i / ||a_i||``, ``b_i / ||a_i||``) with presolve on;
    3. the same with HiGHS's interior-point solver;
    4. SciPy's ``linprog`` with ``highs-ds``, then ``highs-ipm`` (row-normalised);
    5. CVXPY with Clarabel, then ECOS when installed (row-normalised).

    Steps equal to the first are skipped. The solver that answered is ``LPSolution.solver``; if none answers,
    :class:`~gcsbridge.errors.SolverFailedError` names the LP's size and conditioning. ``fallback=False``
    keeps step 1 only (then a non-answer raises at once). :func:`solve_cvxpy` does the same for a CVXPY
    problem (conic programs: the MVE log-det program, the closest-point SOCP, the closest-point QPs of
    ``convex_iris`` and ``iris_zo``): other settings of the same solver, then the other installed conic
    solvers (Clarabel, ECOS, SCS). The GCS programs (:mod:`gcsbridge.gcs.conic`) call Clarabel directly and,
    on a non-answer, walk the same settings and solvers (:data:`CONIC_RETRY_SETTINGS`, then
    :func:`solve_cvxpy`).

Solver warnings
    Warnings raised inside a solve (CVXPY's "Solution may be inaccurate", SciPy's ``OptimizeWarning``) are
    caught and logged at ``DEBUG`` on the logger ``"gcsbridge.solvers"``, together with every fallback step;
    enable that logger to see them.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import threading
import warnings
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .errors import EmptySetError, InvalidInputError, SolverError, SolverFailedError, UnboundedSetError

__all__ = [
    "LPSolution",
    "ConicSolution",
    "MarginSolution",
    "solve_lp",
    "solve_cvxpy",
    "solve_margin_lp",
    "box_lps",
    "SCIPY_METHODS",
    "LOGGER_NAME",
    "installed_cvxpy_solvers",
    "format_options",
]

SCIPY_METHODS = {"scipy": "highs", "scipy-highs": "highs", "highs-ds": "highs-ds", "highs-ipm": "highs-ipm"}
LOGGER_NAME = "gcsbridge.solvers"
_log = logging.getLogger(LOGGER_NAME)

#: relative primal feasibility accepted from an "optimal" LP answer:
# ``(A x - b)_i <= tol * ||a_i|| (1 + |x|_inf)``
#: and the same on the bounds (HiGHS's own tolerance is 1e-7 on the scaled model).
LP_FEASIBILITY_TOL = 1e-6


@dataclasses.dataclass(frozen=True)
class LPSolution:
    """Outcome of one LP ``min c^T x  s.t.  A_ub x <= b_ub,  A_eq x = b_eq,  lb <= x <= ub``.

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"infeasible"`` or ``"unbounded"``.
    x : numpy.ndarray or None
        A minimizer (``None`` unless optimal).
    fun : float
        Optimal value (``inf`` when infeasible, ``-inf`` when unbounded).
    solver : str
        The back end (and fallback step) that gave this answer, e.g. ``"highs"`` or
        ``"highs(scaled, presolve)"``; see the module docstring.
    """

    status: str
    x: np.ndarray | None
    fun: float
    solver: str = "highs"


class _NotAnAnswer(Exception):
    """A back end ended without a definite answer (internal; the fallback chain goes on)."""


_THREAD_CACHES: list[threading.local] = []


def thread_cache() -> threading.local:
    """A per-thread cache of solver objects (compiled CVXPY programs, HiGHS instances), registered so that
    :func:`reset_solver_caches` can empty it."""
    cache = threading.local()
    _THREAD_CACHES.append(cache)
    return cache


def reset_solver_caches() -> None:
    """Forget the current thread's cached solver objects (compiled CVXPY programs, the shared HiGHS instance).

    A cached program is re-solved from its previous state, so the last digits of an answer (and with them a
    tie between two ranked pairs) can depend on what the thread solved before. The benchmark harness calls
    this at the start of every trial, so that trial ``t`` gives the same records in a fresh process, after
    other trials, or on another worker. Other threads' caches are not touched.
    """
    for cache in _THREAD_CACHES:
        cache.__dict__.clear()


_local = thread_cache()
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


def _pass_model(h, c, A_ub, b_ub, lb, ub, row_lower=None) -> None:
    """Load ``min c^T x, row_lower <= A_ub x <= b_ub, lb <= x <= ub`` (dense, row-wise) into HiGHS in one
    call.

    ``row_lower`` defaults to ``-inf`` (inequality rows); equal entries of ``row_lower`` and ``b_ub`` are
    equality rows.
    """
    m, n = A_ub.shape
    inf = _HIGHS_INF
    start, index = _dense_rowwise_index(m, n)
    h.clearModel()
    status = h.passModel(
        n, m, m * n, 2, 1, 0.0,  # rowwise format, minimize, no offset
        c,
        lb,
        ub,
        np.full(m, -inf) if row_lower is None else np.ascontiguousarray(row_lower, dtype=float),
        b_ub,
        start,
        index,
        np.ascontiguousarray(A_ub).ravel(),
        np.zeros(n, dtype=np.int32),  # continuous
    )
    if int(status) < 0:  # kError == -1 (a warning, 1, is fine)
        raise SolverError(f"HiGHS could not load the LP (status {status})")


def _highs_status(h, what: str = "LP") -> str:
    """HiGHS's model status as ``"optimal" | "infeasible" | "unbounded" | "unbounded_or_infeasible"``, or
    ``"not_an_answer: <HiGHS status>"`` for anything else (Unknown, limits, solve errors)."""
    import highspy

    ms = h.getModelStatus()
    S = highspy.HighsModelStatus
    if ms == S.kOptimal or ms == S.kModelEmpty:
        return "optimal"
    if ms == S.kInfeasible:
        return "infeasible"
    if ms == S.kUnbounded:
        return "unbounded"
    if ms == S.kUnboundedOrInfeasible:
        return "unbounded_or_infeasible"
    return f"not_an_answer: HiGHS model status {h.modelStatusToString(ms)}"


@dataclasses.dataclass(frozen=True)
class _LP:
    """An LP ``min c^T x  s.t.  A_ub x <= b_ub,  A_eq x = b_eq,  lb <= x <= ub`` (dense arrays)."""

    c: np.ndarray
    A_ub: np.ndarray
    b_ub: np.ndarray
    A_eq: np.ndarray
    b_eq: np.ndarray
    lb: np.ndarray
    ub: np.ndarray

    def row_normalised(self) -> "_LP":
        """The same LP with every non-zero row divided by its Euclidean norm (same feasible set and
        optimum)."""

        def scale(A, b):
            nr = np.linalg.norm(A, axis=1)
            nr = np.where(nr > 0, nr, 1.0)
            return A / nr[:, None], b / nr

        A_ub, b_ub = scale(self.A_ub, self.b_ub)
        A_eq, b_eq = scale(self.A_eq, self.b_eq)
        return dataclasses.replace(self, A_ub=A_ub, b_ub=b_ub, A_eq=A_eq, b_eq=b_eq)


def _check_point(lp: _LP, x: np.ndarray, label: str) -> None:
    """Raise :class:`_NotAnAnswer` unless ``x`` satisfies ``lp`` to :data:`LP_FEASIBILITY_TOL` (relative).

    Row ``i`` may be violated by ``tol (||a_i|| (1 + ||x||_inf) + |b_i|)``, a bound by
    ``tol (1 + ||x||_inf)``. Fast path (few numpy calls; this runs after every LP): no row violated by more
    than round-off (``1e-12 (1 + ||x||_inf)``, within the tolerance of every row of norm ``>= 1e-6``) and no
    bound violated.
    """
    if x is None or x.shape != lp.c.shape:
        raise _NotAnAnswer(f"{label}: 'optimal' without a point")
    tol = LP_FEASIBILITY_TOL
    if lp.A_ub.shape[0]:
        r = lp.A_ub @ x
        r -= lp.b_ub
        rmax = r.max()
        # fast path: round-off violations (<= 1e-12 (1 + |x|), below the tolerance of any row of norm >= 1e-6)
        if not rmax <= 1e-12 * (1.0 + float(np.abs(x).max())):  # (NaN fails this test too)
            if not np.all(np.isfinite(x)):
                raise _NotAnAnswer(f"{label}: 'optimal' without a finite point")
            scale = 1.0 + float(np.max(np.abs(x)))
            pos = np.flatnonzero(r > 0.0)
            lim = tol * (np.linalg.norm(lp.A_ub[pos], axis=1) * scale + np.abs(lp.b_ub[pos]))
            if np.any(r[pos] > lim):
                raise _NotAnAnswer(f"{label}: 'optimal' point violates a row by {float(np.max(r)):.3g}")
    elif not np.all(np.isfinite(x)):
        raise _NotAnAnswer(f"{label}: 'optimal' without a finite point")
    if lp.A_eq.shape[0]:
        scale = 1.0 + float(np.max(np.abs(x)))
        r = np.abs(lp.A_eq @ x - lp.b_eq)
        lim = tol * (np.linalg.norm(lp.A_eq, axis=1) * scale + np.abs(lp.b_eq))
        if np.any(r > lim):
            raise _NotAnAnswer(f"{label}: 'optimal' point violates an equality by {float(np.max(r)):.3g}")
    if (x < lp.lb).any() or (x > lp.ub).any():
        scale = 1.0 + float(np.max(np.abs(x)))
        if (x < lp.lb - tol * scale).any() or (x > lp.ub + tol * scale).any():
            raise _NotAnAnswer(f"{label}: 'optimal' point violates a variable bound")


def _final(lp: _LP, status: str, x, label: str) -> LPSolution:
    if status == "optimal":
        x = np.asarray(x, dtype=float)
        _check_point(lp, x, label)
        return LPSolution("optimal", x, float(lp.c @ x), label)
    if status == "infeasible":
        return LPSolution("infeasible", None, np.inf, label)
    if status == "unbounded":
        return LPSolution("unbounded", None, -np.inf, label)
    raise _NotAnAnswer(f"{label}: {status}")


def _solve_highspy(lp: _LP, solver_options, *, presolve: bool = False, ipm: bool = False,
                   label: str = "highs") -> LPSolution:
    if solver_options or presolve or ipm:
        h = _new_highs(solver_options)
        if presolve:
            h.setOptionValue("presolve", "on")
        if ipm:
            h.setOptionValue("solver", "ipm")
    else:
        h = _shared_highs()
    n = lp.c.shape[0]
    if lp.A_eq.shape[0]:
        A = np.vstack([lp.A_ub, lp.A_eq]) if lp.A_ub.shape[0] else lp.A_eq
        lo = np.concatenate([np.full(lp.A_ub.shape[0], -np.inf), lp.b_eq])
        hi = np.concatenate([lp.b_ub, lp.b_eq])
    else:
        A, lo, hi = lp.A_ub, None, lp.b_ub
    A = A.reshape(-1, n)
    _pass_model(h, lp.c, A, hi, lp.lb, lp.ub, lo)
    h.run()
    status = _highs_status(h)
    if status == "unbounded_or_infeasible":
        # decide with a pure feasibility problem (zero cost)
        _pass_model(h, np.zeros_like(lp.c), A, hi, lp.lb, lp.ub, lo)
        h.run()
        feas = _highs_status(h)
        if feas == "optimal":
            status = "unbounded"
        elif feas == "infeasible":
            status = "infeasible"
        else:
            raise _NotAnAnswer(f"{label}: unbounded-or-infeasible, then {feas}")
    x = np.array(h.getSolution().col_value, dtype=float) if status == "optimal" else None
    return _final(lp, status, x, label)


def _solve_scipy(lp: _LP, method: str, solver_options, label: str) -> LPSolution:
    import scipy.optimize

    bounds = list(zip([None if not np.isfinite(v) else v for v in lp.lb],
                      [None if not np.isfinite(v) else v for v in lp.ub]))
    has_ub, has_eq = lp.A_ub.shape[0] > 0, lp.A_eq.shape[0] > 0
    try:
        with solver_warnings() as caught:
            res = scipy.optimize.linprog(
                lp.c, A_ub=lp.A_ub if has_ub else None, b_ub=lp.b_ub if has_ub else None,
                A_eq=lp.A_eq if has_eq else None, b_eq=lp.b_eq if has_eq else None, bounds=bounds,
                method=method, options=dict(solver_options or {}),
            )
    except ValueError as exc:
        raise InvalidInputError(f"linprog(method={method!r}) could not run: {exc}") from exc
    _log_warnings(caught, label)
    status = {0: "optimal", 2: "infeasible", 3: "unbounded"}.get(res.status, f"linprog status {res.status}: "
                                                                             f"{res.message}")
    return _final(lp, status, res.x if res.status == 0 else None, label)


def _solve_cvxpy_lp(lp: _LP, solver: str, solver_options, label: str) -> LPSolution:
    import cvxpy as cp

    n = lp.c.shape[0]
    x = cp.Variable(n)
    cons = []
    if lp.A_ub.shape[0]:
        cons.append(lp.A_ub @ x <= lp.b_ub)
    if lp.A_eq.shape[0]:
        cons.append(lp.A_eq @ x == lp.b_eq)
    fin_lo, fin_hi = np.isfinite(lp.lb), np.isfinite(lp.ub)
    if fin_lo.any():
        cons.append(x[np.flatnonzero(fin_lo)] >= lp.lb[fin_lo])
    if fin_hi.any():
        cons.append(x[np.flatnonzero(fin_hi)] <= lp.ub[fin_hi])
    prob = cp.Problem(cp.Minimize(lp.c @ x), cons)
    try:
        with solver_warnings() as caught:
            prob.solve(solver=solver.upper(), **dict(solver_options or {}))
    except cp.error.SolverError as exc:
        raise _NotAnAnswer(f"{label}: {exc}") from exc
    _log_warnings(caught, label)
    status = {cp.OPTIMAL: "optimal", cp.INFEASIBLE: "infeasible", cp.UNBOUNDED: "unbounded"}.get(
        prob.status, f"CVXPY status {prob.status}")
    return _final(lp, status, x.value, label)


class _SolverWarningCapture:
    """The state behind :func:`solver_warnings` (one per process)."""

    lock = threading.Lock()
    depth = 0  # threads inside solver_warnings() right now
    saved: tuple | None = None  # (filters, showwarning) before the first of them entered
    local = threading.local()  # .caught: the list of the calling thread, None outside


def _dispatch_warning(message, category, filename, lineno, file=None, line=None):
    """``warnings.showwarning`` while some thread is inside :func:`solver_warnings`."""
    caught = getattr(_SolverWarningCapture.local, "caught", None)
    if caught is not None:
        caught.append(warnings.WarningMessage(message, category, filename, lineno, file, line))
        return
    saved = _SolverWarningCapture.saved
    if saved is not None:  # a warning of a thread outside any solver call: shown as before
        saved[1](message, category, filename, lineno, file, line)


@contextlib.contextmanager
def solver_warnings():
    """Collect the warnings a solver call emits in the calling thread (they are logged at DEBUG, not shown).

    A thread-safe replacement of ``warnings.catch_warnings(record=True)`` + ``simplefilter("always")``, which
    swap the process-wide filters and ``showwarning`` on entry and put back what they saw on exit: when two
    threads' solver calls interleave (A enters, B enters, A exits, B exits) B restores A's temporary state and
    the "always" filter leaks, or A's exit removes B's capture while B still solves. Here the first thread to
    enter installs one capture (an "always" filter and a ``showwarning`` that hands each warning to the list
    of the thread that raised it), a counter under a lock tracks the threads inside, and the last one to leave
    restores the state the first one saw. Warnings of threads outside a solver call during that time are shown
    as before (through the saved ``showwarning``; the "always" filter can show a repeated one again).

    Yields
    ------
    list of warnings.WarningMessage
        The warnings of this thread's call, filled while inside.
    """
    cap = _SolverWarningCapture
    with cap.lock:
        if cap.depth == 0:
            cap.saved = (warnings.filters[:], warnings.showwarning)
            warnings.simplefilter("always")
            warnings.showwarning = _dispatch_warning
        cap.depth += 1
    caught: list = []
    outer = getattr(cap.local, "caught", None)  # nested use in one thread: the inner call collects its own
    cap.local.caught = caught
    try:
        yield caught
    finally:
        cap.local.caught = outer
        with cap.lock:
            cap.depth -= 1
            if cap.depth == 0:
                filters, show = cap.saved
                warnings.filters[:] = filters
                warnings._filters_mutated()
                warnings.showwarning = show
                cap.saved = None


def _log_warnings(caught, label: str) -> None:
    for w in caught:
        _log.debug("%s: solver warning (suppressed): %s", label, w.message)


_INSTALLED: list[str] | None = None


def installed_cvxpy_solvers() -> list[str]:
    """``cvxpy.installed_solvers()``, computed once (it probes imports and costs ~20 ms a call)."""
    global _INSTALLED
    if _INSTALLED is None:
        try:
            import cvxpy as cp
        except ImportError:  # pragma: no cover - cvxpy is a dependency
            return []
        _INSTALLED = list(cp.installed_solvers())
    return _INSTALLED


def row_norm_ratio(A) -> float:
    """``max ||a_i|| / min ||a_i||`` over the non-zero rows of ``A`` (``1`` for no row; a conditioning
    measure)."""
    A = np.asarray(A, dtype=float)
    nr = np.linalg.norm(A.reshape(A.shape[0], -1), axis=1) if A.size else np.zeros(0)
    nr = nr[nr > 0]
    return float(nr.max() / nr.min()) if nr.size else 1.0


def _failure(
    what: str, shape, ratio: float, attempts, chebyshev_radius=None, extra: str = ""
) -> SolverFailedError:
    m, n = shape
    rad = "" if chebyshev_radius is None else f", Chebyshev radius {chebyshev_radius:.3g}"
    tried = "; ".join(f"{lab}: {out}" for lab, out in attempts)
    return SolverFailedError(
        f"{what}: no solver gave a definite answer for the {m}x{n} program (row-norm ratio {ratio:.3g}{rad}"
        f"{extra}); tried {tried}",
        what=what, shape=(m, n), row_norm_ratio=ratio, chebyshev_radius=chebyshev_radius, attempts=attempts,
    )


def _lp_chain(solver: str, solver_options, first_only: bool = False
              ) -> list[tuple[str, Callable[[_LP], LPSolution], bool]]:
    """The fallback chain of :func:`solve_lp`: ``(label, solve, uses row-normalised LP)`` steps in order."""
    key = solver.lower()
    opts = solver_options
    steps: list[tuple[str, Callable[[_LP], LPSolution], bool]] = []
    if key == "highs":
        steps.append(("highs", lambda lp: _solve_highspy(lp, opts, label="highs"), False))
    elif key in SCIPY_METHODS:
        steps.append(
            (f"scipy-{SCIPY_METHODS[key]}",
             lambda lp: _solve_scipy(lp, SCIPY_METHODS[key], opts, f"scipy-{SCIPY_METHODS[key]}"), False)
        )
    else:
        steps.append((solver.upper(), lambda lp: _solve_cvxpy_lp(lp, solver, opts, solver.upper()), False))
    if first_only:
        return steps
    steps += [
        ("highs(scaled, presolve)", lambda lp: _solve_highspy(lp, None, presolve=True,
                                                              label="highs(scaled, presolve)"), True),
        ("highs-ipm(scaled)", lambda lp: _solve_highspy(lp, None, presolve=True, ipm=True,
                                                        label="highs-ipm(scaled)"), True),
    ]
    for method in ("highs-ds", "highs-ipm"):
        if key != method:
            steps.append((f"scipy-{method}(scaled)",
                          lambda lp, m=method: _solve_scipy(lp, m, None, f"scipy-{m}(scaled)"), True))
    installed = installed_cvxpy_solvers()
    for name in ("CLARABEL", "ECOS"):
        if name in installed and key != name.lower():
            steps.append(
                (f"{name}(scaled)", lambda lp, s=name: _solve_cvxpy_lp(lp, s, None, f"{s}(scaled)"), True)
            )
    return steps


def solve_lp(c, A_ub, b_ub, lb=None, ub=None, *, A_eq=None, b_eq=None, solver: str = "highs",
             solver_options: Mapping[str, Any] | None = None, what: str = "LP", fallback: bool = True,
             chebyshev_radius: float | None = None) -> LPSolution:
    """Solve ``min c^T x  s.t.  A_ub x <= b_ub,  A_eq x = b_eq,  lb <= x <= ub``, with the fallback chain.

    Parameters
    ----------
    c : array_like, shape (n,)
    A_ub : array_like, shape (m, n)
    b_ub : array_like, shape (m,)
    lb, ub : array_like, shape (n,), optional
        Variable bounds; ``±inf`` (or ``None`` for all) means free.
    A_eq, b_eq : array_like, shape (k, n) and (k,), optional
        Equality rows.
    solver : str
        First solver tried: ``"highs"`` (highspy, default), a SciPy ``linprog`` method (``"scipy"``,
        ``"highs-ds"``, ``"highs-ipm"``) or an installed CVXPY solver name.
    solver_options : mapping, optional
        Passed to that first solver (HiGHS options, ``linprog`` options or CVXPY ``solve`` keywords); the
        fallback steps use their own settings.
    what : str
        Name of the caller, used in log records and error messages.
    fallback : bool
        Walk the fallback chain of the module docstring when the first solver gives no definite answer
        (default). ``False``: raise at once.
    chebyshev_radius : float, optional
        Named in the error message if every solver fails (a conditioning hint from the caller).

    Returns
    -------
    LPSolution
        ``solver`` names the step that answered.

    Raises
    ------
    InvalidInputError
        Unknown solver or option, or mismatched shapes.
    SolverFailedError
        No step gave a definite answer (names ``m x n`` and the row-norm ratio).
    """
    c, A_ub, b_ub, lb, ub = _as_arrays(c, A_ub, b_ub, lb, ub)
    n = c.shape[0]
    if A_eq is None:
        A_eq_, b_eq_ = np.zeros((0, n)), np.zeros(0)
    else:
        A_eq_ = np.ascontiguousarray(A_eq, dtype=float).reshape(-1, n)
        b_eq_ = np.ascontiguousarray(b_eq, dtype=float).reshape(-1)
    if b_ub.shape[0] != A_ub.shape[0] or b_eq_.shape[0] != A_eq_.shape[0]:
        raise InvalidInputError(f"{what}: b_ub / b_eq do not match the rows of A_ub / A_eq")
    if not isinstance(solver, str):
        raise InvalidInputError(f"{what}: solver must be a string, got {type(solver)!r}")
    key = solver.lower()
    if key != "highs" and key not in SCIPY_METHODS and solver.upper() not in installed_cvxpy_solvers():
        raise InvalidInputError(
            f"{what}: unknown LP solver {solver!r}; use 'highs', one of {sorted(SCIPY_METHODS)} or an "
            f"installed CVXPY solver {installed_cvxpy_solvers()}"
        )
    lp = _LP(c, A_ub, b_ub, A_eq_, b_eq_, lb, ub)
    attempts: list[tuple[str, str]] = []
    scaled = None
    steps = _lp_chain(solver, solver_options, first_only=True)
    k = -1
    while k + 1 < len(steps):
        k += 1
        label, step, use_scaled = steps[k]
        if use_scaled:
            scaled = lp.row_normalised() if scaled is None else scaled
        try:
            sol = step(scaled if use_scaled else lp)
        except _NotAnAnswer as exc:
            attempts.append((label, str(exc)))
            _log.debug("%s: %s gave no answer (%s); trying the next solver", what, label, exc)
            if fallback and k == 0:
                steps = _lp_chain(solver, solver_options)
            continue
        if k:
            _log.debug("%s: answered by fallback step %s after %s", what, label, attempts)
        if use_scaled and sol.x is not None:  # check against the original rows as well
            try:
                _check_point(lp, sol.x, label)
            except _NotAnAnswer as exc:
                attempts.append((label, str(exc)))
                if fallback and k == 0:
                    steps = _lp_chain(solver, solver_options)
                continue
        return sol
    m_all = A_ub.shape[0] + A_eq_.shape[0]
    raise _failure(what, (m_all, n), row_norm_ratio(np.vstack([A_ub, A_eq_])), attempts, chebyshev_radius)


# --------------------------------------------------------------------------------------------- conic programs
@dataclasses.dataclass(frozen=True)
class ConicSolution:
    """Outcome of :func:`solve_cvxpy` (the variable values are left in the CVXPY problem).

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"infeasible"`` or ``"unbounded"`` (CVXPY's names), or ``"optimal_inaccurate"`` when
        only inaccurate answers came back and the best one satisfies the constraints to ``accept_violation``.
    value : float
        The problem's optimal value (``nan`` unless optimal).
    solver : str
        The solver (and settings) that answered, e.g. ``"CLARABEL"`` or
        ``"CLARABEL(max_step_fraction=0.95)"``.
    attempts : tuple of (str, str)
        Every try before the answer and its outcome.
    """

    status: str
    value: float
    solver: str
    attempts: tuple = ()


#: settings retried for a solver before moving on to the next one (found on the MVE / closest-point programs)
CONIC_RETRY_SETTINGS: dict[str, list[dict[str, Any]]] = {
    "CLARABEL": [{"max_step_fraction": 0.95}, {"equilibrate_enable": False}],
    "ECOS": [{"max_iters": 500}],
    "SCS": [{"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000}],
}
#: default settings of a solver when it is tried as a fallback (SCS's own defaults are too loose for us)
CONIC_FALLBACK_SETTINGS: dict[str, dict[str, Any]] = {
    "CLARABEL": {},
    "ECOS": {},
    "SCS": {"eps_abs": 1e-8, "eps_rel": 1e-8, "max_iters": 50_000},
}
CONIC_FALLBACK_ORDER = ("CLARABEL", "ECOS", "SCS")


def format_options(opts: Mapping[str, Any]) -> str:
    """``"key=value, ..."``: how a fallback step's settings are named, e.g.
    ``CLARABEL(max_step_fraction=0.95)``."""
    return ", ".join(f"{k}={v}" for k, v in opts.items())


def solve_cvxpy(prob, *, solver: str = "CLARABEL", solver_options: Mapping[str, Any] | None = None,
                what: str = "conic program", fallback: bool = True, shape: tuple[int, int] | None = None,
                row_norm_ratio: float = float("nan"), chebyshev_radius: float | None = None,
                accept_violation: float = 1e-6, fallback_solvers: Sequence[str] = CONIC_FALLBACK_ORDER,
                check: Callable[[], str | None] | None = None) -> ConicSolution:
    """Solve a CVXPY problem with the fallback chain; warnings are logged, not shown (module docstring).

    Chain: ``solver`` with ``solver_options``; the same solver with each of :data:`CONIC_RETRY_SETTINGS`
    (merged over ``solver_options``); then every other installed solver of ``fallback_solvers`` with
    :data:`CONIC_FALLBACK_SETTINGS`, then its retry settings. ``optimal``, ``infeasible`` and ``unbounded``
    are definite answers; a solver error or an ``*_inaccurate`` status moves on. If the chain ends with only
    ``optimal_inaccurate`` answers, the one with the smallest constraint violation is restored into the
    problem and returned when that violation is at most ``accept_violation``.

    Parameters
    ----------
    prob : cvxpy.Problem
    solver, solver_options
        First solver and its ``solve`` keywords.
    what : str
        Caller's name for messages.
    fallback : bool
        ``False``: the first solver only.
    shape, row_norm_ratio, chebyshev_radius
        Size ``(m, n)`` and conditioning of the set behind the program, named in the error.
    accept_violation : float
        Largest constraint violation (CVXPY's ``violation()``) of an inaccurate answer that is still accepted.
    fallback_solvers : sequence of str
        Solvers tried after ``solver``, in order (those not installed are skipped).
    check : callable, optional
        Called after an ``optimal`` status, with the solution in the problem's variables; returns ``None`` to
        accept it or a reason (string) to go on with the chain (e.g. the caller's own feasibility test).

    Returns
    -------
    ConicSolution

    Raises
    ------
    InvalidInputError
        ``solver`` is not an installed CVXPY solver.
    SolverFailedError
        No definite answer from any step.
    """
    import cvxpy as cp

    installed = installed_cvxpy_solvers()
    if not isinstance(solver, str) or solver.upper() not in installed:
        raise InvalidInputError(f"{what}: unknown solver {solver!r}; installed CVXPY solvers: {installed}")
    first = solver.upper()
    user = dict(solver_options or {})
    steps: list[tuple[str, str, dict]] = [(first, first, user)]
    if fallback:
        for extra in CONIC_RETRY_SETTINGS.get(first, []):
            steps.append((f"{first}({format_options(extra)})", first, {**user, **extra}))
        for name in fallback_solvers:
            name = name.upper()
            if name == first or name not in installed:
                continue
            base = CONIC_FALLBACK_SETTINGS.get(name, {})
            steps.append((name, name, dict(base)))
            for extra in CONIC_RETRY_SETTINGS.get(name, []):
                steps.append((f"{name}({format_options(extra)})", name, {**base, **extra}))
    attempts: list[tuple[str, str]] = []
    best = None  # (violation, label, value, {var: value}) of the best inaccurate answer
    for label, name, opts in steps:
        try:
            with solver_warnings() as caught:
                prob.solve(solver=name, **opts)
        except cp.error.SolverError as exc:
            attempts.append((label, f"solver error ({str(exc).splitlines()[0][:80]})"))
            _log.debug("%s: %s failed (%s); trying the next solver", what, label, exc)
            continue
        except (ValueError, TypeError) as exc:  # bad user option for this solver
            if opts is user:
                raise InvalidInputError(f"{what}: solver {name} rejected the options {user}: {exc}") from exc
            attempts.append((label, f"rejected settings ({exc})"))
            continue
        _log_warnings(caught, f"{what} [{label}]")
        status = prob.status
        if status in (cp.OPTIMAL, cp.INFEASIBLE, cp.UNBOUNDED) and (
            status != cp.OPTIMAL or all(v.value is not None for v in prob.variables())
        ):
            reason = check() if (check is not None and status == cp.OPTIMAL) else None
            if reason is not None:
                attempts.append((label, f"optimal, but rejected: {reason}"))
                _log.debug("%s: %s answer rejected (%s); trying the next solver", what, label, reason)
                continue
            if attempts:
                _log.debug("%s: answered by %s after %s", what, label, attempts)
            value = float(prob.value) if status == cp.OPTIMAL else float("nan")
            return ConicSolution(status, value, label, tuple(attempts))
        attempts.append((label, f"status {status}"))
        _log.debug("%s: %s returned %s; trying the next solver", what, label, status)
        if status == cp.OPTIMAL_INACCURATE and all(v.value is not None for v in prob.variables()):
            viol = _max_violation(prob)
            if best is None or viol < best[0]:
                best = (viol, label, float(prob.value), {v: np.array(v.value) for v in prob.variables()})
    if best is not None and best[0] <= accept_violation:
        try:
            for v, val in best[3].items():
                v.value = val
        except ValueError:  # pragma: no cover - a stored value no longer passes CVXPY's checks
            pass
        else:
            reason = check() if check is not None else None
            if reason is not None:
                attempts.append((best[1] + " (restored inaccurate answer)", f"rejected: {reason}"))
                shp = shape if shape is not None else (0, 0)
                raise _failure(what, shp, row_norm_ratio, attempts, chebyshev_radius)
            _log.debug("%s: accepted the inaccurate answer of %s (violation %.3g)", what, best[1], best[0])
            return ConicSolution("optimal_inaccurate", best[2], best[1], tuple(attempts))
    shp = shape if shape is not None else (sum(int(np.prod(c.shape)) for c in prob.constraints),
                                           sum(int(v.size) for v in prob.variables()))
    raise _failure(what, shp, row_norm_ratio, attempts, chebyshev_radius)


def _max_violation(prob) -> float:
    out = 0.0
    for con in prob.constraints:
        try:
            v = np.max(np.asarray(con.violation(), dtype=float), initial=0.0)
        except (ValueError, TypeError):  # pragma: no cover - constraint without a residual
            continue
        out = max(out, float(v))
    return out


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
    A = np.ascontiguousarray(A, dtype=float)
    b = np.ascontiguousarray(b, dtype=float)
    n = A.shape[1]
    lo = np.empty(n)
    hi = np.empty(n)
    X = np.empty((2 * n, n))
    count = 0
    if solver.lower() == "highs":
        box = _LP(np.zeros(n), A, b, np.zeros((0, n)), np.zeros(0), np.full(n, -np.inf), np.full(n, np.inf))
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
                    try:
                        _check_point(box, x, "bounding_box")
                    except _NotAnAnswer:
                        pass
                    else:
                        out[k] = x[k]
                        X[2 * k + (sign < 0)] = x
                        continue
                # not a definite answer (or an ambiguous one): the fallback chain of solve_lp decides
                sol = solve_lp(cost, A, b, solver="highs", what="bounding_box")
                if sol.status == "infeasible":
                    raise EmptySetError("bounding_box: the polyhedron is empty")
                if sol.status == "unbounded":
                    raise UnboundedSetError(f"bounding_box: the polyhedron is unbounded along axis {k}")
                out[k] = float(sol.x[k])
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


@dataclasses.dataclass(frozen=True)
class MarginSolution:
    """Outcome of :func:`solve_margin_lp`.

    Attributes
    ----------
    status : str
        ``"optimal"``, ``"infeasible"`` (only with a finite ``r_lower``) or ``"unbounded"``.
    x : numpy.ndarray or None
        The maximizing point (``None`` unless optimal).
    r : float
        The optimal margin (``-inf`` if infeasible, ``inf`` if unbounded).
    solver : str
        The solver / fallback step of the last LP solved; ``"+rescaled"`` when the refinement ran.
    """

    status: str
    x: np.ndarray | None
    r: float
    solver: str


def solve_margin_lp(An, bn, w=None, *, r_lower: float = -np.inf, r_upper: float = np.inf,
                    solver: str = "highs", solver_options: Mapping[str, Any] | None = None,
                    what: str = "margin LP", refine_below: float = 1e-4) -> MarginSolution:
    """``max r  s.t.  â_i^T x + w_i r <= b̂_i,  r_lower <= r <= r_upper`` (unit rows ``â_i``), scale-aware.

    The LP of the Chebyshev centre (``w_i = 1``, ``0`` for an all-zero row, ``r >= 0``) and of the
    intersection margin (:mod:`gcsbridge.overlap`). Solvers' feasibility tolerances are absolute (HiGHS:
    ``1e-7``), so for a set of size ``1e-4`` a gap of ``1e-7`` is below what the first solve resolves. When
    the first optimum has a small margin (``|r| <= refine_below (1 + ||x||_inf)``, below ``r_upper``; ``0``
    turns this off) the LP is solved once more in the frame ``y = (x - x1) / s`` around the first optimum
    ``x1``, with ``s`` the median slack ``b̂_i - â_i^T x1`` (the size of the set there): the answer is then
    accurate relative to the set's own size. Both solves go through
    :func:`solve_lp` and its fallback chain.
    """
    An = np.ascontiguousarray(An, dtype=float)
    bn = np.ascontiguousarray(bn, dtype=float)
    m, n = An.shape
    w = np.ones(m) if w is None else np.asarray(w, dtype=float)
    A_ub = np.empty((m, n + 1))
    A_ub[:, :n] = An
    A_ub[:, n] = w
    c = np.zeros(n + 1)
    c[n] = -1.0
    lb = np.full(n + 1, -np.inf)
    ub = np.full(n + 1, np.inf)
    lb[n], ub[n] = r_lower, r_upper
    sol = solve_lp(c, A_ub, bn, lb, ub, solver=solver, solver_options=solver_options, what=what)
    if sol.status != "optimal":
        return MarginSolution(sol.status, None, -np.inf if sol.status == "infeasible" else np.inf, sol.solver)
    x1, r1 = sol.x[:n], float(sol.x[n])
    if r1 >= r_upper or abs(r1) > refine_below * (1.0 + float(np.max(np.abs(x1), initial=0.0))):
        # a margin at its cap (intersects: r <= 0 reached) is exact; a large one is accurate enough
        return MarginSolution("optimal", x1.copy(), r1, sol.solver)
    slack = bn - An @ x1
    pos = slack[(w > 0) & (slack > 0)]
    s = float(np.median(pos)) if pos.size else 0.0
    if not (np.isfinite(s) and s > 0):
        return MarginSolution("optimal", x1.copy(), r1, sol.solver)
    A_ub2 = A_ub.copy()  # y = (x - x1) / s, r' = r / s: rows â_i^T y + w_i r' <= slack_i / s
    lb2, ub2 = lb.copy(), ub.copy()
    lb2[n], ub2[n] = r_lower / s, r_upper / s
    sol2 = solve_lp(c, A_ub2, slack / s, lb2, ub2, solver=solver, solver_options=solver_options,
                    what=f"{what} (rescaled by {s:.3g})")
    label = sol2.solver + "+rescaled"
    if sol2.status == "infeasible":
        return MarginSolution("infeasible", None, -np.inf, label)
    if sol2.status != "optimal":  # pragma: no cover - the first solve found the LP bounded and feasible
        return MarginSolution("optimal", x1.copy(), r1, sol.solver)
    return MarginSolution("optimal", x1 + s * sol2.x[:n], s * float(sol2.x[n]), label)


def margin_lps_batched(blocks, upper: float = 0.0) -> np.ndarray:
    """Solve independent margin LPs ``max r_k  s.t.  Â_k x_k + r_k 1 <= b̂_k,  r_k <= upper`` in one HiGHS
    call.

    The LPs share no variable, so the block-diagonal LP ``max sum_k r_k`` decomposes: its optimal ``r_k`` are
    the optima of the individual LPs. One call for a batch of small LPs saves HiGHS's per-call set-up time
    (~25% for batches of ~10 LPs with 60 rows and 8 columns). ``blocks`` is a sequence of ``(Â_k, b̂_k)`` with
    a common number of columns ``n``.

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
    status = h.passModel(ncol, rows, rows * w, 2, 1, 0.0, c, np.full(ncol, -np.inf), ub,
                         np.full(rows, -np.inf), b, start, index, vals.ravel(),
                         np.zeros(ncol, dtype=np.int32))
    if int(status) < 0:
        raise SolverError(f"HiGHS could not load the batched LP (status {status})")
    h.run()
    if _highs_status(h, "margin_lps_batched") != "optimal":
        raise SolverError("margin_lps_batched: the batch was not solved to optimality")
    x = np.asarray(h.getSolution().col_value, dtype=float)
    return x[n::w].copy()
