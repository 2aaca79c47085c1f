"""Continuous-time certificates (:func:`gcsbridge.verification.certify_trajectory`) and the motion bound
of sphere-model robots (:meth:`SphereRobotChecker.motion_bound`), against exact geometry computed here."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.collision.spheres import SphereRobotChecker
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.errors import InvalidInputError
from gcsbridge.gcs.trajectory import Trajectory
from gcsbridge.geometry import Obstacle
from gcsbridge.robots import load_robot
from gcsbridge.verification import can_certify, certification_padding, certify_trajectory, verify_trajectory

ARM = 1.0  # the toy's sphere centre is ARM from the joint axis
R_SPHERE = 0.05


def one_joint_robot(tmp_path):
    """A link turning about z, carrying one sphere of radius R_SPHERE at (ARM, 0, 0)."""
    urdf = ('<robot name="one"><link name="base"/>'
            f'<link name="arm"><collision><origin xyz="{ARM} 0 0"/><geometry><sphere radius="{R_SPHERE}"/>'
            '</geometry></collision></link>'
            '<joint name="j" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/>'
            '<limit lower="-3" upper="3" velocity="1" effort="1"/></joint></robot>')
    path = tmp_path / "one.urdf"
    path.write_text(urdf)
    return load_robot(path)


def grazing_checker(robot, gap: float, rho: float = 0.1) -> SphereRobotChecker:
    """An obstacle sphere of radius rho at (d, 0, 0): the robot's sphere (at angle theta) collides iff
    |theta| < theta_c, the obstacle entered by ``gap`` at theta = 0."""
    d = ARM + R_SPHERE + rho - gap
    return SphereRobotChecker(robot, [Obstacle("sphere", [d, 0.0, 0.0], radius=rho)], self_collision=False,
                              dtype=np.float64, resolution=0.05)


def exact_clearance(theta: np.ndarray, gap: float, rho: float = 0.1) -> np.ndarray:
    """Distance between the two spheres' surfaces (negative: overlap), by the law of cosines."""
    d = ARM + R_SPHERE + rho - gap
    return np.sqrt(ARM**2 + d**2 - 2 * ARM * d * np.cos(theta)) - (R_SPHERE + rho)


def exact_collides(theta: np.ndarray, gap: float, rho: float = 0.1) -> np.ndarray:
    return exact_clearance(theta, gap, rho) < 0


def test_certificate_fails_on_a_collision_between_two_checked_configurations(tmp_path):
    robot = one_joint_robot(tmp_path)
    gap = 1e-7  # collides for |theta| < about 1e-3: shorter than the 1/256 step
    checker = grazing_checker(robot, gap)
    # straight in theta, samples at (k + 0.3)/256 - 0.5: none within 1e-3 of 0
    traj = Trajectory.from_polyline(np.array([[-0.5 + 0.3 / 256], [0.5 + 0.3 / 256]]), 1)
    fine = np.linspace(traj.start_time, traj.end_time, 200_001)
    assert exact_collides(traj.value(fine)[:, 0], gap).any()  # the trajectory does collide (exact)
    assert verify_trajectory(traj, checker, step=1 / 256).success  # the discrete check misses it
    cert = certify_trajectory(traj, checker)
    assert not cert.success and "certified" in cert.method


@settings(deadline=None, max_examples=40)
@given(gap=st.floats(-0.02, 0.02), a=st.floats(-1.0, 1.0), length=st.floats(0.001, 1.0))
def test_a_certified_trajectory_never_collides(tmp_path_factory, gap, a, length):
    robot = one_joint_robot(tmp_path_factory.mktemp("urdf"))
    checker = grazing_checker(robot, gap)
    traj = Trajectory.from_polyline(np.array([[a], [a + length]]), 1)
    cert = certify_trajectory(traj, checker, step=1 / 256)
    theta = traj.value(np.linspace(traj.start_time, traj.end_time, 20_001))[:, 0]
    if cert.success:
        assert not exact_collides(theta, gap).any()
    # and it is not vacuous: clearance above the padding everywhere (exact) is certified
    if np.min(exact_clearance(theta, gap)) > certification_padding(checker, 1 / 256) + 1e-9:
        assert cert.success


def test_motion_bound_of_the_toy_is_its_lever_arm(tmp_path):
    robot = one_joint_robot(tmp_path)
    L = grazing_checker(robot, 0.0).motion_bound()
    assert ARM <= L <= ARM + 2 * R_SPHERE + 1e-9


@pytest.mark.parametrize("name", ["panda", "dual_iiwa14"])
@settings(deadline=None, max_examples=25)
@given(seed=st.integers(0, 2**32 - 1), scale=st.sampled_from([1e-3, 0.05, 1.0]))
def test_no_sphere_moves_farther_than_the_motion_bound(name, seed, scale):
    checker = _checker(name)
    L = checker.motion_bound()
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    q0 = rng.uniform(lo, hi, (64, checker.dim))
    q1 = np.clip(q0 + scale * rng.normal(size=q0.shape), lo, hi)
    X0, _ = checker.sphere_centers(q0)
    X1, _ = checker.sphere_centers(q1)
    moved = np.linalg.norm(X1 - X0, axis=2).max(axis=1)
    assert np.all(moved <= L * np.linalg.norm(q1 - q0, axis=1) + 1e-9)
    assert L < 3.0  # a bound of the arms' size (reach about 1.2 m), not a vacuous one


_CHECKERS: dict = {}


def _checker(name):
    if name not in _CHECKERS:
        _CHECKERS[name] = SphereRobotChecker(load_robot(name), [])
    return _CHECKERS[name]


def test_padded_checker_is_more_conservative_and_leaves_the_original_alone():
    from gcsbridge.scenes import make_checker
    from gcsbridge.scenes.mbm import load_mbm_problem

    checker = make_checker(load_mbm_problem("cage", 0))
    padded = checker.padded(0.01)
    assert padded.padding == checker.padding + 0.01 and checker.padding == 0.0
    Q = np.random.default_rng(0).uniform(checker.lower, checker.upper, (2000, checker.dim))
    free, free_p = checker.are_free(Q), padded.are_free(Q)
    assert not np.any(free_p & ~free) and np.any(free & ~free_p)


def test_certification_needs_a_sphere_model_checker():
    world = PointWorld([0, 0], [1, 1], [Box.from_bounds([0.4, 0.4], [0.6, 0.6])])
    traj = Trajectory.from_polyline(np.array([[0.1, 0.1], [0.2, 0.1]]), 1)
    assert not can_certify(world) and can_certify(_checker("panda"))
    with pytest.raises(InvalidInputError, match="motion_bound"):
        certify_trajectory(traj, world)
    with pytest.raises(InvalidInputError, match="step"):
        certification_padding(_checker("panda"), step=0.0)
