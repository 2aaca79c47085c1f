"""The closest-point programs of ``convex_iris`` and ``iris_zo``'s containment projection go through
:func:`gcsbridge._lp.solve_cvxpy` (``docs/numerics.md``): a failing first solver is replaced by the next one
of the chain, and the answer is unchanged (checked against the known region and the plain solve)."""

import logging
import sys

import cvxpy as cp
import numpy as np
import pytest

from gcsbridge.errors import SolverFailedError
from gcsbridge.iris import convex_iris
from gcsbridge.sets import HPolyhedron, Hyperellipsoid

_SOLVE = cp.Problem.solve


def _clarabel_fails(self, *args, solver=None, **kw):
    if solver == "CLARABEL" and "log_det" not in str(self.objective):  # keep the MVE (log-det) on Clarabel
        raise cp.error.SolverError("forced Clarabel failure")
    return _SOLVE(self, *args, solver=solver, **kw)


def _single_box():
    dom = HPolyhedron.from_box([-1.0, -1.0], [1.0, 1.0])
    box = HPolyhedron.from_box([0.5, -0.5], [1.0, 0.5])
    return dom, box


def test_convex_iris_closest_point_falls_back(monkeypatch, caplog):
    dom, box = _single_box()
    plain = convex_iris([0.0, 0.0], dom, [box])
    C = sys.modules["gcsbridge.iris.convex"]
    orig = C.ClosestPointQP.solve
    seen = []

    def only_qp(self, E):  # the forced failure applies to the closest-point QP only
        monkeypatch.setattr(cp.Problem, "solve", _clarabel_fails)
        try:
            return orig(self, E)
        finally:
            monkeypatch.setattr(cp.Problem, "solve", _SOLVE)
            seen.append(1)

    monkeypatch.setattr(C.ClosestPointQP, "solve", only_qp)
    with caplog.at_level(logging.DEBUG, logger="gcsbridge.solvers"):
        res = convex_iris([0.0, 0.0], dom, [box])
    assert seen
    assert any("closest-point QP" in r.getMessage() and "CLARABEL" in r.getMessage() for r in caplog.records)
    # known answer (tests/test_convex_iris.py::test_single_box_known_answer): x <= 0.5
    np.testing.assert_allclose(res.region.A[4], [1.0, 0.0], atol=1e-6)
    assert res.region.b[4] == pytest.approx(0.5, abs=1e-6)
    np.testing.assert_allclose(res.region.b, plain.region.b, atol=1e-6)


def test_convex_iris_closest_point_all_solvers_failing_is_typed(monkeypatch):
    dom, box = _single_box()
    C = sys.modules["gcsbridge.iris.convex"]
    qp = C.ClosestPointQP(box, "CLARABEL", None)

    def fails(self, *a, **k):
        raise cp.error.SolverError("forced failure")

    monkeypatch.setattr(cp.Problem, "solve", fails)
    with pytest.raises(SolverFailedError, match="closest-point QP.*CLARABEL.*SCS"):
        qp.solve(Hyperellipsoid.from_ball(np.zeros(2), 0.5))


def test_iris_zo_containment_projection_falls_back(monkeypatch):
    M = sys.modules["gcsbridge.iris.zo"]
    Q = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]])
    cont = M.ContainmentHull(Q, "CLARABEL", None)
    p = np.array([2.0, 0.5])
    plain = cont.project(p)
    monkeypatch.setattr(cp.Problem, "solve", _clarabel_fails)
    x = cont.project(p)
    np.testing.assert_allclose(plain, [1.0, 0.5], atol=1e-6)  # closest point of the unit square
    np.testing.assert_allclose(x, [1.0, 0.5], atol=1e-5)
