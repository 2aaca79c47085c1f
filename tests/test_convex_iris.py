"""Exact IRIS among convex obstacles (Deits & Tedrake 2015): regions avoid every obstacle exactly."""

from __future__ import annotations

import pickle

import numpy as np
from _oracles import lp_overlap_radius
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.errors import InCollisionError, InvalidInputError, UnboundedSetError
from gcsbridge.iris import ConvexIrisOptions, ConvexIrisStatus, ConvexObstacleIris, convex_iris
from gcsbridge.iris.base import InflationResult, RegionInflator
from gcsbridge.sets import HPolyhedron
from _shims import import_shim


def _overlap_radius(P: HPolyhedron, Q: HPolyhedron) -> float:
    """Chebyshev radius of P ∩ Q (-1 if empty): > 0 means a full-dimensional overlap."""
    from gcsbridge.errors import EmptySetError

    try:
        return P.intersection(Q).chebyshev_center()[1]
    except EmptySetError:
        return -1.0


_lp_overlap_radius = lp_overlap_radius  # scipy oracle (tests/_oracles.py)


def test_single_box_known_answer():
    dom = HPolyhedron.from_box([-1.0, -1.0], [1.0, 1.0])
    box = HPolyhedron.from_box([0.5, -0.5], [1.0, 0.5])
    res = convex_iris([0.0, 0.0], dom, [box])
    assert res.status is ConvexIrisStatus.CONVERGED
    # the only non-trivial plane is x <= 0.5 (tangent to the seed ball, then to the MVE)
    np.testing.assert_allclose(res.region.A[4], [1.0, 0.0], atol=1e-6)
    assert res.region.b[4] == pytest.approx(0.5, abs=1e-6)
    assert res.ellipsoid.volume() == pytest.approx(np.pi * 0.75 * 1.0, rel=1e-3)  # MVE of [-1,0.5]x[-1,1]
    assert res.num_qps >= 1


def test_cross_with_inflated_boxes_is_free():
    from gcsbridge.scenes.toys import cross_cspace

    sc = cross_cspace()
    inf = ConvexObstacleIris.from_checker(sc.checker)
    dom = HPolyhedron.from_box(sc.checker.lower, sc.checker.upper)
    for seed in ([0.0, 0.0], [-1.8, 0.0], [0.0, 1.0]):
        out = inf.inflate(np.array(seed), dom)
        assert isinstance(out, InflationResult) and out.generator == "convex"
        # exact: the region misses each box grown to a square by the robot radius 0.1 (a superset of the true
        # C-space obstacle, the rounded box), decided by scipy's LP, not by sampling the region
        for cx in (-1.0, 1.0):
            for cy in (-1.0, 1.0):
                grown = HPolyhedron.from_box([cx - 0.6, cy - 0.6], [cx + 0.6, cy + 0.6])
                assert _lp_overlap_radius(out.region, grown) <= 1e-6
        assert out.region.contains(seed)
    out = inf.inflate(np.array([-1.8, 0.0]), dom)
    assert out.region.max_volume_inscribed_ellipsoid().volume() > 2.0  # the whole horizontal arm


def _world(seed: int, dim: int):
    rng = np.random.default_rng(seed)
    obstacles = []
    for _ in range(int(rng.integers(1, 6))):
        c = rng.uniform(-1.5, 1.5, dim)
        h = rng.uniform(0.05, 0.5, dim)
        obstacles.append(HPolyhedron.from_box(c - h, c + h))
    cand = rng.uniform(-2.0, 2.0, (400, dim))
    inside = np.zeros(len(cand), bool)
    for O in obstacles:
        inside |= O.contains(cand, tol=1e-3)
    return obstacles, cand[~inside]


# max_examples=12, below the profile's count: each example runs convex IRIS twice (5 rounds of QPs and an
# MVE SDP) plus the LP re-checks (about 0.75 s per example on a loaded 2-core machine, 30 s at the CI
# profile's 40)
@settings(max_examples=12, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), dim=st.sampled_from([2, 3]))
def test_property_region_is_obstacle_free_and_contains_seed(seed, dim):
    obstacles, free = _world(seed, dim)
    if len(free) == 0:
        return
    dom = HPolyhedron.from_box([-2.0] * dim, [2.0] * dim)
    res = convex_iris(free[0], dom, obstacles, options=ConvexIrisOptions(max_iterations=5))
    assert res.region.contains(free[0], tol=1e-7)
    lo, hi = res.region.bounding_box()
    assert np.all(lo >= -2 - 1e-7) and np.all(hi <= 2 + 1e-7)
    for O in obstacles:  # exact: at most touching (gcsbridge's LP and scipy's agree)
        assert _overlap_radius(res.region, O) <= 1e-5
        assert _lp_overlap_radius(res.region, O) <= 1e-5
    assert res.ellipsoid.log_volume() > -np.inf
    again = convex_iris(free[0], dom, obstacles, options=ConvexIrisOptions(max_iterations=5))
    assert again.region == res.region  # deterministic


def test_seed_not_contained_returns_previous():
    # a seed in a corner pocket: the third round's planes (from the MVE, which moved into the open space) cut
    # the seed off; convex_iris must stop with SEED_NOT_CONTAINED and return the second round's region
    dom = HPolyhedron.from_box([-2.0, -2.0], [2.0, 2.0])
    obs = [HPolyhedron.from_box([0.84, -0.09], [2.0, 0.84]),
           HPolyhedron.from_box([-1.33, -0.55], [0.19, -0.07])]
    seed = [1.85, 0.98]
    res = convex_iris(seed, dom, obs)
    assert res.status is ConvexIrisStatus.SEED_NOT_CONTAINED and res.num_iterations == 3
    assert res.region.contains(seed)
    previous = convex_iris(seed, dom, obs, options=ConvexIrisOptions(max_iterations=2))
    assert previous.status is ConvexIrisStatus.MAX_ITERATIONS
    assert res.region == previous.region
    np.testing.assert_allclose(res.ellipsoid.center, previous.ellipsoid.center, atol=1e-9)
    # the distinguishing value: without the rule, round 3's region really loses the seed
    lost = convex_iris(seed, dom, obs, options=ConvexIrisOptions(max_iterations=3,
                                                                 require_sample_point_is_contained=False))
    assert not lost.region.contains(seed)
    for O in obs:
        assert _lp_overlap_radius(res.region, O) <= 1e-6


def test_bad_inputs():
    dom = HPolyhedron.from_box([-1.0, -1.0], [1.0, 1.0])
    box = HPolyhedron.from_box([-0.2, -0.2], [0.2, 0.2])
    with pytest.raises(InCollisionError):
        convex_iris([0.0, 0.0], dom, [box])
    with pytest.raises(InvalidInputError, match="outside the domain"):
        convex_iris([2.0, 0.0], dom, [box])
    with pytest.raises(UnboundedSetError):
        convex_iris([0.5, 0.5], HPolyhedron(np.eye(2), np.ones(2)), [box])
    with pytest.raises(InvalidInputError):
        convex_iris([0.5, 0.5, 0.5], dom, [box])
    with pytest.raises(InvalidInputError):
        convex_iris([0.5, 0.5], dom, [HPolyhedron.from_box([0.0] * 3, [1.0] * 3)])
    with pytest.raises(InvalidInputError):
        ConvexIrisOptions(max_iterations=0)
    with pytest.raises(InvalidInputError):
        ConvexObstacleIris(["not a polytope"])  # type: ignore[list-item]


def test_from_checker_rejects_balls():
    from gcsbridge.collision.toys import Ball, PointWorld

    world = PointWorld([-1.0, -1.0], [1.0, 1.0], [Ball([0.5, 0.5], 0.1)])
    with pytest.raises(InvalidInputError, match="polytopes"):
        ConvexObstacleIris.from_checker(world)


def test_inflator_protocol_and_pickle():
    inf = ConvexObstacleIris([HPolyhedron.from_box([0.5, -0.5], [1.0, 0.5])])
    assert isinstance(inf, RegionInflator)
    inf2 = pickle.loads(pickle.dumps(inf))
    out = inf2.inflate([0.0, 0.0], HPolyhedron.from_box([-1.0, -1.0], [1.0, 1.0]))
    assert out.region.contains([0.0, 0.0]) and not out.region.contains([0.6, 0.0])


def test_deprecated_module_path_convex_iris(monkeypatch):
    """``gcsbridge.iris.convex_iris`` (the module's old path) is a shim: it warns, re-exports
    :mod:`gcsbridge.iris.convex`, and the package attribute it replaces on import stays callable."""
    import gcsbridge.iris
    from gcsbridge.iris import convex as new

    old = import_shim(monkeypatch, "gcsbridge.iris.convex_iris", new)
    assert set(new.__all__) <= set(old.__all__)
    assert old.convex_iris is new.convex_iris and old.ConvexObstacleIris is new.ConvexObstacleIris
    assert gcsbridge.iris.convex_iris is old  # the import replaced the function by the module ...
    dom = HPolyhedron.from_box([-1.0, -1.0], [1.0, 1.0])
    box = HPolyhedron.from_box([0.5, -0.5], [1.0, 0.5])
    via_shim = gcsbridge.iris.convex_iris([0.0, 0.0], dom, [box])  # ... which still runs convex_iris
    np.testing.assert_array_equal(via_shim.region.b, new.convex_iris([0.0, 0.0], dom, [box]).region.b)


def test_is_separated_matches_scipy_linprog_and_goes_through_solve_lp():
    """``is_separated`` decides ``min_{x in O} a^T x >= beta`` like ``scipy.optimize.linprog`` (the oracle),
    on random polytopes with ``beta`` on both sides of the minimum; its LP is solved by ``_lp.solve_lp`` (an
    unknown solver name is refused there, naming the caller)."""
    import scipy.optimize

    from gcsbridge.iris.convex import is_separated

    rng = np.random.default_rng(7)
    num_lps = 0
    for _ in range(60):
        d = int(rng.integers(2, 4))
        c = rng.normal(size=d)
        A = np.vstack([np.eye(d), -np.eye(d), rng.normal(size=(2, d))])  # bounded: a box cut by two rows
        b = A @ c + rng.uniform(0.1, 1.0, size=A.shape[0])
        a = rng.normal(size=d)
        a /= np.linalg.norm(a)
        ref = scipy.optimize.linprog(a, A_ub=A, b_ub=b, bounds=[(None, None)] * d, method="highs")
        for beta in (ref.fun - 1e-3, ref.fun + 1e-3):
            sep, k = is_separated(HPolyhedron(A, b), a, beta)
            num_lps += k
            assert sep == (ref.fun >= beta)
    assert num_lps > 0  # the LP path was exercised, not only the bounding-box shortcut
    with pytest.raises(InvalidInputError, match="convex_iris: separation LP"):
        unit_box = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
        is_separated(unit_box, np.array([1.0, 0.0]), 0.5, solver="no-such")


@pytest.mark.parametrize("field, value", [
    ("max_iterations", 0), ("max_iterations", 1.5), ("max_iterations", True), ("termination_threshold", -1.0),
    ("termination_threshold", float("nan")), ("configuration_space_margin", float("inf")),
    ("starting_ellipsoid_radius", 0.0), ("solver", 3), ("lp_solver", None), ("solver_options", [("a", 1)]),
])
def test_options_validation_names_the_field(field, value):
    with pytest.raises(InvalidInputError, match=rf"^ConvexIrisOptions\.{field} must be .*, got "):
        ConvexIrisOptions(**{field: value})
    assert ConvexIrisOptions(max_iterations=3.0).max_iterations == 3  # an integral float is an int
