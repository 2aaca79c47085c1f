"""gcsbridge.testing.check_collision_checker passes good checkers and catches every kind of violation."""

from __future__ import annotations

import numpy as np
import pytest

from gcsbridge.collision.base import BatchCollisionChecker
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.scenes.toys import cross_cspace, planar_arm_scene
from gcsbridge.testing import CheckerReport, check_collision_checker


def cross_world(cls=PointWorld, **kw):
    boxes = [Box([sx, sy], [0.5, 0.5]) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0)]
    return cls([-2.0, -2.0], [2.0, 2.0], boxes, robot_radius=0.1, **kw)


def test_passes_on_toys():
    for checker in (cross_cspace().checker, planar_arm_scene(2).checker):
        before = checker.num_checks
        report = check_collision_checker(checker, rng=3)
        assert isinstance(report, CheckerReport)
        assert 0.0 < report.free_fraction < 1.0
        assert checker.num_checks > before


def test_deterministic_under_rng():
    a = check_collision_checker(cross_world(), rng=5)
    b = check_collision_checker(cross_world(), rng=5)
    assert a == b


# ---------------------------------------------------------------- deliberately broken checkers
class ReturnsList(PointWorld):
    def are_free(self, Q):
        return super().are_free(Q).tolist()


class ReturnsFloats(PointWorld):
    def are_free(self, Q):
        return super().are_free(Q).astype(float)


class WrongShape(PointWorld):
    def are_free(self, Q):
        return super().are_free(Q)[:, None]


class DoesNotCount(PointWorld):
    def are_free(self, Q):
        out = super().are_free(Q)
        self.num_checks -= np.asarray(Q).shape[0]
        return out


class CountsTwice(PointWorld):
    def are_free(self, Q):
        self.num_checks += np.asarray(Q).shape[0]
        return super().are_free(Q)


class Random(PointWorld):
    def _are_free(self, Q):
        return np.random.default_rng().random(Q.shape[0]) < 0.5


class OrderDependent(PointWorld):
    def _are_free(self, Q):
        out = super()._are_free(Q)
        out[::3] = True  # the first row of every triple is declared free
        return out


class IsFreeInverted(PointWorld):
    def is_free(self, q):
        return not super().is_free(q)


class IsFreeReturnsArray(PointWorld):
    def is_free(self, q):
        return super().are_free(np.asarray(q)[None])


class EndpointsOnlyEdges(PointWorld):
    def edges_free(self, Qa, Qb, step=None):
        return self.are_free(Qa) & self.are_free(Qb)


class AlwaysFreeEdges(PointWorld):
    def edges_free(self, Qa, Qb, step=None):
        return np.ones(np.asarray(Qa).shape[0], dtype=bool)


class IgnoresStep(PointWorld):
    def edges_free(self, Qa, Qb, step=None):
        return super().edges_free(Qa, Qb, 10.0)


class DefaultStepWrong(PointWorld):
    def edges_free(self, Qa, Qb, step=None):
        return super().edges_free(Qa, Qb, 0.5 if step is None else step)


class MutatesInput(PointWorld):
    def are_free(self, Q):
        out = super().are_free(Q)
        if isinstance(Q, np.ndarray) and Q.flags.writeable and Q.size:
            Q[0, 0] += 1.0
        return out


class NoValidation(BatchCollisionChecker):
    def __init__(self):
        super().__init__([-1.0, -1.0], [1.0, 1.0], 0.05)

    def are_free(self, Q):
        Q = np.asarray(Q, dtype=float).reshape(-1, 2) if np.asarray(Q).size % 2 == 0 else np.zeros((0, 2))
        self.num_checks += Q.shape[0]
        return np.linalg.norm(np.nan_to_num(Q), axis=1) > 0.5


class MissingAttribute:
    dim = 2
    lower = np.zeros(2)
    upper = np.ones(2)
    num_checks = 0

    def are_free(self, Q):
        return np.ones(len(Q), dtype=bool)

    def is_free(self, q):
        return True

    def edges_free(self, Qa, Qb, step=None):
        return np.ones(len(Qa), dtype=bool)


class BadLimits(MissingAttribute):
    resolution = 0.1
    lower = np.ones(2)
    upper = np.zeros(2)


class IntLimits(MissingAttribute):
    resolution = 0.1
    lower = np.zeros(2, dtype=int)
    upper = np.ones(2, dtype=int)


class BadResolution(MissingAttribute):
    resolution = -0.1


class FloatCounter(MissingAttribute):
    resolution = 0.1
    num_checks = 0.0


BROKEN = [
    (lambda: cross_world(ReturnsList), "are_free return type"),
    (lambda: cross_world(ReturnsFloats), "are_free dtype"),
    (lambda: cross_world(WrongShape), "are_free shape"),
    (lambda: cross_world(DoesNotCount), "counting"),
    (lambda: cross_world(CountsTwice), "counting"),
    (lambda: cross_world(Random), "determinism"),
    (lambda: cross_world(OrderDependent), "batch independence"),
    (lambda: cross_world(IsFreeInverted), "is_free == are_free"),
    (lambda: cross_world(IsFreeReturnsArray), "is_free return type"),
    (lambda: cross_world(EndpointsOnlyEdges), "edges_free vs are_free at interpolation points"),
    (lambda: cross_world(AlwaysFreeEdges), "edges_free vs end points"),
    (lambda: cross_world(IgnoresStep), "edges_free vs are_free at interpolation points"),
    (lambda: cross_world(DefaultStepWrong, resolution=0.01), "edges_free default step"),
    (lambda: cross_world(MutatesInput), "modified its input"),
    (NoValidation, "errors"),
    (MissingAttribute, "missing attribute 'resolution'"),
    (BadLimits, "lower > upper"),
    (IntLimits, "finite floats"),
    (BadResolution, "resolution"),
    (FloatCounter, "num_checks"),
]


@pytest.mark.parametrize("make, rule", BROKEN, ids=[r for _, r in BROKEN])
def test_catches_violation(make, rule):
    with pytest.raises(AssertionError, match=rule.replace("(", r"\(").replace(")", r"\)")):
        check_collision_checker(make(), rng=0)


def test_non_strict_edges_accepts_conservative_edge_checker():
    # a checker certifying edges more finely than the interpolation points is allowed without strict_edges
    class Finer(PointWorld):
        def edges_free(self, Qa, Qb, step=None):
            return super().edges_free(Qa, Qb, (self.resolution if step is None else step) / 4)

    check_collision_checker(cross_world(Finer), strict_edges=False)
    # but the end-point rule still holds without strict_edges
    with pytest.raises(AssertionError, match="end points"):
        check_collision_checker(cross_world(AlwaysFreeEdges), strict_edges=False)


# ---------------------------------------------------------------- third-party-style checkers of the package
@pytest.mark.parametrize("which", ["cage", "bimanual"])
def test_passes_on_sphere_robot_checkers(which):
    from gcsbridge.scenes import bimanual_shelves_scene, load_mbm_problem, make_checker

    scene = load_mbm_problem("cage", 0) if which == "cage" else bimanual_shelves_scene()
    report = check_collision_checker(make_checker(scene), rng=1, num_samples=48, num_edges=16)
    assert 0.0 < report.free_fraction < 1.0


def test_passes_on_fcl_checker():
    import gcsbridge.collision.fcl_checker as fcl_mod
    from gcsbridge.scenes import load_mbm_problem

    scene = load_mbm_problem("cage", 0)
    checker = fcl_mod.FclChecker("panda", scene.obstacles)
    check_collision_checker(checker, rng=2, num_samples=24, num_edges=8)
