"""The solver fallback chain of the GCS conic programs (``gcsbridge.gcs.conic``, ``docs/numerics.md``).

Clarabel's failures are forced by replacing :meth:`ConicProgram._solve_clarabel` (the one place that calls
Clarabel's Python API); the answer of the chain is checked against the normal solve of the same problem.
"""

import math

import cvxpy as cp
import numpy as np
import pytest

from gcsbridge._lp import CONIC_RETRY_SETTINGS
from gcsbridge.gcs.conic import ConicProgram, ConicSolution
from gcsbridge.gcs.fixtures import simple_env_2d
from gcsbridge.gcs.relaxation import RelaxationSolution
from gcsbridge.gcs.rounding import RestrictionSolution
from gcsbridge.gcs.trajopt import GcsTrajectoryOptimizer, GcsTrajoptOptions, GcsTrajoptStatus

_RETRY_KEYS = {k for extra in CONIC_RETRY_SETTINGS["CLARABEL"] for k in extra}
_ORIG = ConicProgram._solve_clarabel


def _fail(status="solver_error", why="NumericalError"):
    return ConicSolution(status, None, float("nan"), 0.0, 0.0, f"Clarabel: {why}", solver="CLARABEL")


def _solve():
    regions, s, g = simple_env_2d()
    opt = GcsTrajectoryOptimizer(regions, options=_options())
    return opt.solve(s, g)


def _options():  # the bench's simple2d-o3 case: order 3, cost L + T, |v| <= 1 per axis
    return GcsTrajoptOptions(order=3, velocity_lower=-np.ones(2), velocity_upper=np.ones(2))


@pytest.fixture(scope="module")
def reference():
    res = _solve()
    assert res.status is GcsTrajoptStatus.SUCCESS and res.solver == "CLARABEL"
    return res


def test_first_clarabel_failure_is_retried_with_other_settings(monkeypatch, reference):
    calls = []

    def first_fails(self, opts, t0):
        calls.append(dict(opts))
        if not (set(opts) & _RETRY_KEYS):  # the caller's settings: numerical failure
            return _fail()
        return _ORIG(self, opts, t0)

    monkeypatch.setattr(ConicProgram, "_solve_clarabel", first_fails)
    res = _solve()
    assert res.status is GcsTrajoptStatus.SUCCESS
    assert len(calls) >= 2
    label = "CLARABEL(max_step_fraction=0.95)"
    assert res.solver == label
    assert math.isclose(res.cost, reference.cost, rel_tol=1e-6)
    assert math.isclose(res.relaxation_cost, reference.relaxation_cost, rel_tol=1e-6)


def test_almost_solved_is_not_accepted_while_a_retry_answers(monkeypatch, reference):
    def almost(self, opts, t0):
        res = _ORIG(self, opts, t0)
        if not (set(opts) & _RETRY_KEYS):
            return ConicSolution("optimal_inaccurate", res.x + 1e-3, res.cost + 1.0, res.solve_seconds,
                                 res.setup_seconds, "Clarabel: AlmostSolved", solver="CLARABEL")
        return res

    monkeypatch.setattr(ConicProgram, "_solve_clarabel", almost)
    res = _solve()
    assert res.status is GcsTrajoptStatus.SUCCESS
    assert res.solver.startswith("CLARABEL(")
    assert math.isclose(res.cost, reference.cost, rel_tol=1e-6)


def test_clarabel_always_failing_falls_back_to_another_conic_solver(monkeypatch, reference):
    monkeypatch.setattr(ConicProgram, "_solve_clarabel", lambda self, opts, t0: _fail())
    res = _solve()
    print(f"fallback {res.solver}: cost {res.cost!r} relaxation {res.relaxation_cost!r}; "
          f"Clarabel: cost {reference.cost!r} relaxation {reference.relaxation_cost!r}")
    assert res.status is GcsTrajoptStatus.SUCCESS, res.message
    assert "CLARABEL" not in res.solver and res.solver  # answered through CVXPY by ECOS or SCS
    # "ECOS(...)", or "relaxation: SCS(...); restriction: SCS" when the two stages used different settings
    used = [part.split(": ")[-1].split("(")[0] for part in res.solver.split("; ")]
    assert used and set(used) <= {"ECOS", "SCS"}, res.solver
    # an independent solver (first-order or another interior-point method) on the same matrices
    assert math.isclose(res.relaxation_cost, reference.relaxation_cost, rel_tol=1e-4)
    assert math.isclose(res.cost, reference.cost, rel_tol=1e-4)
    np.testing.assert_allclose(res.trajectory.value(res.trajectory.end_time), reference.trajectory.value(
        reference.trajectory.end_time), atol=1e-6)


def test_every_attempt_failing_is_a_typed_solver_failure(monkeypatch):
    monkeypatch.setattr(ConicProgram, "_solve_clarabel",
                        lambda self, opts, t0: _fail("user_limit", "MaxIterations"))

    def no_cvxpy(self, *a, **k):
        raise cp.error.SolverError("forced failure")

    monkeypatch.setattr(cp.Problem, "solve", no_cvxpy)
    res = _solve()
    assert res.status is GcsTrajoptStatus.SOLVER_FAILED
    assert res.trajectory is None and math.isnan(res.cost)
    for name in ["CLARABEL: Clarabel: MaxIterations", "CLARABEL(max_step_fraction=0.95)",
                 "CLARABEL(equilibrate_enable=False)", "SCS"]:
        assert name in res.message


def test_fallback_off_keeps_the_first_status(monkeypatch):
    regions, s, g = simple_env_2d()
    opt = GcsTrajectoryOptimizer(regions, options=_options())
    opt.solve(s, g)
    prog = next(iter(opt._programs.values()))[0].program
    monkeypatch.setattr(ConicProgram, "_solve_clarabel", lambda self, opts, t0: _fail())
    assert prog.solve("CLARABEL", fallback=False).status == "solver_error"
    assert prog.solve("CLARABEL").success


class _AlmostSolved:
    """A Clarabel solution reported as AlmostSolved, with the real iterate and chosen residuals."""

    def __init__(self, sol, r_prim):
        self.status, self.x = "AlmostSolved", sol.x
        self.obj_val, self.obj_val_dual = sol.obj_val, sol.obj_val_dual
        self.r_prim, self.r_dual = r_prim, sol.r_dual


@pytest.mark.parametrize("r_prim, retried", [(1e-9, False), (1e-3, True)])
def test_almost_solved_kept_only_within_the_acceptance_tolerance(monkeypatch, reference, r_prim, retried):
    import clarabel

    from gcsbridge.gcs.conic import ALMOST_SOLVED_ACCEPT

    real = clarabel.DefaultSolver
    made = []

    class Solver:
        def __init__(self, *args):
            self._s = real(*args)
            made.append(self)

        def solve(self):
            sol = self._s.solve()
            return _AlmostSolved(sol, r_prim) if len(made) == 1 else sol  # only the first solve of the query

    monkeypatch.setattr(clarabel, "DefaultSolver", Solver)
    res = _solve()
    assert res.status is GcsTrajoptStatus.SUCCESS
    assert (r_prim > ALMOST_SOLVED_ACCEPT) == retried
    if retried:
        assert res.solver.startswith("relaxation: CLARABEL(")
    else:
        assert res.solver == "CLARABEL"
    assert math.isclose(res.cost, reference.cost, rel_tol=1e-6)


def test_solution_ok_is_a_deprecated_alias_of_success():
    """``.ok`` on the GCS solution types warns and agrees with ``.success`` (the name every result uses)."""
    cases = [ConicSolution("optimal", np.zeros(1), 0.0, 0.0),
             ConicSolution("infeasible", None, math.nan, 0.0),
             RelaxationSolution("optimal_inaccurate", 1.0, None, None, None, 0.0),
             RelaxationSolution("solver_error", math.nan, None, None, None, 0.0),
             RestrictionSolution((0,), "optimal", 1.0, None),
             RestrictionSolution((0,), "infeasible", math.nan, None)]
    assert [c.success for c in cases] == [True, False, True, False, True, False]
    for c in cases:
        with pytest.warns(DeprecationWarning, match=rf"{type(c).__name__}\.ok is deprecated"):
            assert c.ok is c.success
