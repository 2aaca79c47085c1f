"""Registry of region generators and the Drake adapter (Drake cross-checks skip when pydrake is missing)."""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from gcsbridge.errors import InvalidInputError
from gcsbridge.iris import (
    ConvexObstacleIris,
    IrisZoInflator,
    IrisZoOptions,
    available_inflators,
    iris_zo,
    make_inflator,
    register_inflator,
)
from gcsbridge.iris.base import RegionInflator, as_inflation_result
from gcsbridge.sets import HPolyhedron


@pytest.fixture(scope="module")
def cross():
    from gcsbridge.scenes.toys import cross_cspace

    sc = cross_cspace()
    return sc.checker, HPolyhedron.from_box(sc.checker.lower, sc.checker.upper)


def test_available_and_make(cross):
    checker, dom = cross
    names = available_inflators()
    assert {"iris_zo", "convex"} <= set(names)
    zo = make_inflator("iris_zo", checker, num_particles=200, epsilon=0.05, max_iterations=1)
    assert isinstance(zo, IrisZoInflator) and isinstance(zo, RegionInflator)
    assert zo.options.num_particles == 200
    cv = make_inflator("convex", checker)
    assert isinstance(cv, ConvexObstacleIris)
    for inf in (zo, cv):
        copy = pickle.loads(pickle.dumps(inf))
        out = as_inflation_result(copy.inflate(np.zeros(2), dom, rng=0), np.zeros(2))
        assert out.region.contains(np.zeros(2))
        assert out.generator == inf.name


def test_make_errors(cross):
    checker, _ = cross
    with pytest.raises(InvalidInputError, match="unknown inflator"):
        make_inflator("nope", checker)
    with pytest.raises(InvalidInputError, match="checker"):
        make_inflator("iris_zo")
    with pytest.raises(InvalidInputError, match="not both"):
        make_inflator("iris_zo", checker, options=IrisZoOptions(), tau=0.3)
    with pytest.raises(InvalidInputError):
        make_inflator("iris_zo", checker, tau=3.0)


def test_register_custom():
    class Boxer:
        name = "boxer"

        def inflate(self, seed, domain, *, rng=None):
            return HPolyhedron.from_box(np.asarray(seed) - 0.1, np.asarray(seed) + 0.1)

    from gcsbridge.iris.registry import _REGISTRY

    register_inflator("boxer", lambda checker, **kw: Boxer())
    try:
        inf = make_inflator("boxer")
        assert "boxer" in available_inflators()
        out = as_inflation_result(inf.inflate([0.0, 0.0], None), [0.0, 0.0], "boxer")
        assert out.region.contains([0.05, 0.05])
    finally:
        _REGISTRY.pop("boxer", None)
    with pytest.raises(InvalidInputError):
        register_inflator("", lambda checker: None)


@pytest.mark.peers
def test_drake_iris_zo_matches_ours_on_the_cross(cross):
    pytest.importorskip("pydrake")
    checker, dom = cross
    ours = iris_zo([0.0, 0.0], dom, checker, rng=0)
    d = make_inflator("drake_iris_zo", checker, parallelism=1)
    out = pickle.loads(pickle.dumps(d)).inflate(np.zeros(2), dom, rng=0)
    assert out.generator == "drake_iris_zo"
    assert out.region.num_faces == ours.region.num_faces == 8
    vol_d = out.region.max_volume_inscribed_ellipsoid().volume()
    assert vol_d == pytest.approx(ours.ellipsoid.volume(), rel=0.05)
    np.testing.assert_array_equal(out.region.A[:4], dom.A)


@pytest.mark.peers
def test_drake_checker_agrees_with_point_world_3d():
    pytest.importorskip("pydrake")
    from scipy.spatial.transform import Rotation

    from gcsbridge.collision.toys import Ball, Box, PointWorld
    from gcsbridge.iris.drake_adapter import build_drake_checker

    R = Rotation.from_euler("xyz", [0.3, -0.2, 0.7]).as_matrix()
    obstacles = [Box([0.3, 0.2, 0.0], [0.2, 0.3, 0.25], R), Ball([-0.4, -0.3, 0.2], 0.25)]
    world = PointWorld([-1.0] * 3, [1.0] * 3, obstacles, robot_radius=0.05)
    d = build_drake_checker(world)
    Q = np.random.default_rng(0).uniform(-1.0, 1.0, (3000, 3))
    ours = world.are_free(Q)
    theirs = np.array(d.CheckConfigsCollisionFree(Q, parallelize=False))
    dist = world.distance_to_obstacles(Q)
    clear = np.abs(dist - 0.05) > 1e-6  # ignore configurations within round-off of touching
    assert 0.5 < ours.mean() < 0.99 and (~ours).sum() > 50
    np.testing.assert_array_equal(ours[clear], theirs[clear])


@pytest.mark.peers
def test_drake_margin_refusal_is_a_margin_error_and_relaxing_it_gives_a_free_region():
    """Drake refuses a seed within configuration_space_margin of a wall as our IRIS-ZO does: a MarginError
    (which BinaryInflation counts as a refused point), not a RuntimeError that stops the run; the relaxed copy
    inflates it. The region is checked by rejection sampling with the toy's exact test, not Drake's."""
    pytest.importorskip("pydrake")
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.errors import MarginError

    world = PointWorld([-2, -2], [2, 2], [Box([0.75, 0.0], [0.25, 1.0])])  # a wall at 0.5 <= x <= 1
    dom = HPolyhedron.from_box([-2, -2], [2, 2])
    opts = IrisZoOptions(num_particles=200, max_iterations=1, configuration_space_margin=0.05)
    d = make_inflator("drake_iris_zo", world, options=opts, parallelism=1)
    near = np.array([0.48, 0.0])  # 0.02 from the wall
    with pytest.raises(MarginError, match="configuration_space_margin"):
        d.inflate(near, dom, rng=0)
    relaxed = d.with_relaxed_margin()
    assert relaxed.options.relax_margin and not d.options.relax_margin
    region = relaxed.inflate(near, dom, rng=0).region
    assert region.contains(near) and not region.contains(np.array([0.75, 0.0]))
    X = np.random.default_rng(1).uniform(-2, 2, size=(20000, 2))
    inside = X[region.contains(X)]
    assert len(inside) > 100 and (~world.are_free(inside)).mean() < 0.05
    far = d.inflate(np.array([-1.0, 0.0]), dom, rng=0).region  # an ordinary seed still inflates
    assert far.contains([-1.0, 0.0])
