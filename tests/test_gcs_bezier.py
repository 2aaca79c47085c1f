"""Bézier algebra and the piecewise-Bézier Trajectory (gcsbridge.gcs.bezier, gcsbridge.gcs.trajectory)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.errors import InvalidInputError
from gcsbridge.gcs import Trajectory, bernstein_basis, bezier_value, derivative_control_points
from gcsbridge.gcs.bezier import derivative_matrix, difference_matrix


@st.composite
def trajectories(draw, max_segments=3, max_order=4, max_dim=3):
    seed = draw(st.integers(0, 2**31 - 1))
    S = draw(st.integers(1, max_segments))
    N = draw(st.integers(1, max_order))
    d = draw(st.integers(1, max_dim))
    rng = np.random.default_rng(seed)
    P = rng.uniform(-2, 2, (S, N + 1, d))
    P[1:, 0] = P[:-1, -1]  # continuous
    h = rng.uniform(0.2, 2.0, S)
    return Trajectory(P, h, start_time=float(rng.uniform(-1, 1)))


@given(st.integers(0, 6), st.lists(st.floats(0, 1), min_size=1, max_size=10))
def test_bernstein_partition_of_unity(N, s):
    B = bernstein_basis(N, s)
    assert B.shape == (len(s), N + 1)
    assert np.all(B >= -1e-15)
    np.testing.assert_allclose(B.sum(axis=1), 1.0, atol=1e-12)


def test_bezier_endpoints_and_known_value():
    P = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 0.0]])
    np.testing.assert_allclose(bezier_value(P, [0.0, 0.5, 1.0]), [[0, 0], [1, 1], [2, 0]])


def test_matrices_match_array_versions():
    rng = np.random.default_rng(0)
    N, n = 4, 3
    P = rng.standard_normal((N + 1, n))
    for d in range(N + 1):
        M = derivative_matrix(N, n, d)
        np.testing.assert_allclose(M @ P.ravel(), derivative_control_points(P, d).ravel(), atol=1e-12)
    np.testing.assert_allclose(difference_matrix(N, n) @ P.ravel(), np.diff(P, axis=0).ravel())
    with pytest.raises(InvalidInputError):
        derivative_matrix(N, n, N + 1)


@given(trajectories())
def test_derivative_matches_finite_differences(traj):
    dq = traj.derivative(1)
    # interior times of each segment, away from the breaks
    br = traj.breaks
    t = (br[:-1] + 0.37 * np.diff(br))
    eps = 1e-6
    fd = (traj.value(t + eps) - traj.value(t - eps)) / (2 * eps)
    np.testing.assert_allclose(dq.value(t), fd, rtol=1e-4, atol=1e-4)
    assert traj.derivative(0) is traj


@given(trajectories())
def test_trajectory_shape_endpoints_and_length(traj):
    Q = traj.value(np.linspace(traj.start_time, traj.end_time, 7))
    assert Q.shape == (7, traj.dim)
    np.testing.assert_allclose(traj.value(traj.start_time), traj.control_points[0, 0], atol=1e-12)
    np.testing.assert_allclose(traj.value(traj.end_time), traj.control_points[-1, -1], atol=1e-12)
    assert traj.duration == pytest.approx(traj.durations.sum())
    L = traj.path_length()
    # arc length is at most the control-polygon length and at least the chord
    assert L <= traj.control_polygon_length() + 1e-9
    assert L >= np.linalg.norm(traj.value(traj.end_time) - traj.value(traj.start_time)) - 1e-9
    times, S = traj.sample(0.1)
    assert times[0] == traj.start_time and times[-1] == traj.end_time
    assert np.all(np.diff(times) > 0)
    np.testing.assert_allclose(S, traj.value(times))


@given(trajectories(), st.floats(0.01, 0.5))
def test_verification_points_are_dense_enough(traj, step):
    Q = traj.verification_points(step)
    assert np.max(np.linalg.norm(np.diff(Q, axis=0), axis=1)) <= step + 1e-9
    np.testing.assert_allclose(Q[0], traj.value(traj.start_time))
    np.testing.assert_allclose(Q[-1], traj.value(traj.end_time))


def test_line_length_and_verify_fraction():
    traj = Trajectory([[[0.0, 0.0], [2.0, 0.0]]], [1.0])
    assert traj.path_length() == pytest.approx(2.0, rel=1e-12)

    class HalfPlane:  # free iff x < 1
        resolution = 0.01

        def are_free(self, Q):
            return np.asarray(Q)[:, 0] < 1.0

    frac = traj.verify(HalfPlane())
    assert 0.45 <= frac <= 0.55
    assert traj.verify(HalfPlane(), step=0.5) > 0


def test_concatenate_shifts_time():
    a = Trajectory([[[0.0], [1.0]]], [1.0], region_sequence=[0])
    b = Trajectory([[[1.0], [3.0]]], [2.0], region_sequence=[1])
    c = Trajectory.concatenate([a, b])
    assert c.duration == 3.0 and c.region_sequence == (0, 1)
    np.testing.assert_allclose(c.value([0.0, 1.0, 2.0, 3.0]).ravel(), [0.0, 1.0, 2.0, 3.0])


def test_bad_input():
    with pytest.raises(InvalidInputError):
        Trajectory(np.zeros((2, 3)), [1.0])
    with pytest.raises(InvalidInputError):
        Trajectory(np.zeros((1, 2, 2)), [1.0, 2.0])
    with pytest.raises(InvalidInputError):
        Trajectory(np.full((1, 2, 2), np.nan), [1.0])
    with pytest.raises(InvalidInputError):
        Trajectory(np.zeros((1, 2, 2)), [-1.0])
    t = Trajectory(np.zeros((1, 2, 2)), [1.0])
    with pytest.raises(InvalidInputError):
        t.sample(0.0)
    with pytest.raises(InvalidInputError):
        t.value([np.nan])
    with pytest.raises(InvalidInputError):
        t.derivative(-1)
