"""FclChecker: agreement with SphereRobotChecker on the same geometry; meshes; bad input."""

from __future__ import annotations

import numpy as np
import pytest

from gcsbridge.bench.collision import mbm_problem
from gcsbridge.collision import FclChecker, SphereRobotChecker
from gcsbridge.errors import InvalidInputError
from gcsbridge.robots import load_robot
from gcsbridge.geometry import Obstacle

PANDA = load_robot("panda")


@pytest.mark.parametrize("family", ["bookshelf_tall", "table_pick", "cage"])
def test_sphere_checker_agrees_with_fcl_on_sphere_geometry(family):
    obs, model = mbm_problem(family, 2)
    Q = PANDA.sample_uniform(1200, rng=21)
    fcl_free = FclChecker(PANDA, obs, cylinder_model=model).are_free(Q)
    sph = SphereRobotChecker(PANDA, obs, cylinder_model=model, dtype=np.float64)
    ours = sph.are_free(Q)
    assert 0.05 < ours.mean() < 0.99
    assert np.mean(ours == fcl_free) >= 0.999
    # any disagreement sits within 1e-9 m of contact: it flips with a padding of +-1e-9
    for q in Q[ours != fcl_free]:
        lo = SphereRobotChecker(PANDA, obs, cylinder_model=model, dtype=np.float64, padding=-1e-9).is_free(q)
        hi = SphereRobotChecker(PANDA, obs, cylinder_model=model, dtype=np.float64, padding=1e-9).is_free(q)
        assert lo != hi


def test_cylinder_obstacles_exact_model_agrees_with_fcl():
    obs = [Obstacle("cylinder", [0.45, 0.1, 0.4], [np.cos(0.4), np.sin(0.4), 0, 0], radius=0.08, length=0.5),
           Obstacle("sphere", [0.3, -0.4, 0.6], radius=0.12),
           Obstacle("capsule", [-0.3, 0.4, 0.5], [np.cos(0.7), 0, np.sin(0.7), 0], radius=0.05, length=0.4)]
    Q = PANDA.sample_uniform(800, rng=3)
    a = SphereRobotChecker(PANDA, obs, cylinder_model="cylinder", dtype=np.float64).are_free(Q)
    b = FclChecker(PANDA, obs, cylinder_model="cylinder").are_free(Q)
    assert np.mean(a == b) >= 0.998


def test_meshes_run_and_differ_from_spheres_only_sometimes():
    obs, model = mbm_problem("bookshelf_small", 0)
    mesh = FclChecker(PANDA, obs, geometry="meshes", cylinder_model=model)
    ready = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    assert mesh.is_free(ready)
    Q = PANDA.sample_uniform(200, rng=8)
    m = mesh.are_free(Q)
    assert np.array_equal(m, mesh.are_free(Q))
    s = SphereRobotChecker(PANDA, obs, cylinder_model=model).are_free(Q)
    # they differ sometimes (4 of 200 when written: meshes collide where the spheres do not), not often
    differ = m != s
    assert 1 <= differ.sum() <= 20, int(differ.sum())
    # and the differences come from the geometry, not from the checker kernels: FCL on the same spheres agrees
    # with the sphere checker there
    fcl_spheres = FclChecker(PANDA, obs, cylinder_model=model).are_free(Q[differ])
    assert np.array_equal(fcl_spheres, s[differ])
    # an arm inside a big box collides with meshes too
    big = FclChecker(PANDA, [Obstacle("box", [0.3, 0, 0.6], half_extents=[0.2, 0.2, 0.2])], geometry="meshes")
    assert not big.is_free([0, 0.3, 0, -1.5, 0, 1.8, 0])


def test_protocol_kit():
    from gcsbridge.testing import check_collision_checker

    obs, model = mbm_problem("cage", 0)
    check_collision_checker(FclChecker(PANDA, obs), num_samples=16, num_edges=4)


def test_bad_input():
    with pytest.raises(InvalidInputError, match="geometry"):
        FclChecker(PANDA, [], geometry="voxels")
    with pytest.raises(InvalidInputError, match="mesh"):
        FclChecker("iiwa14", [], geometry="meshes")
    with pytest.raises(InvalidInputError, match="padding"):
        FclChecker(PANDA, [], geometry="meshes", padding=0.01)
    with pytest.raises(InvalidInputError, match="panda_joint4"):
        FclChecker(PANDA, []).is_free([0, 0, 0, 0.5, 0, 1, 0])
