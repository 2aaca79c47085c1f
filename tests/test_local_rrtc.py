"""Tests of gcsbridge.bridging.connect: Algorithm 2 (LocalRRTC), Eq. (6)-(8), DirectLine and the hybrid."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from _rrtc_worlds import BoxWorld, box_worlds, wall_world
from gcsbridge.bridging.connect import (
    BridgeStatus,
    LocalRRTCOptions,
    WitnessDefect,
    WitnessStatus,
    dense_collision_check,
    direct_line,
    hybrid,
    initial_local_margin,
    local_box,
    local_rrtc,
    retract_witness_point,
    validate_witness_points,
)
from gcsbridge.errors import InvalidInputError
from gcsbridge.rrt import RRTConnectOptions
from gcsbridge.sets import HPolyhedron
from _shims import import_shim

OPTS = LocalRRTCOptions(n_maxiter=3, n_restart=2, rrt=RRTConnectOptions(range=0.1, max_iterations=1500))


def _assert_exactly_free(world, P):
    """Exact oracle (``BoxWorld.segment_free_exact``, slab clipping; not the planner's checks): no segment of
    the path meets a box shrunk by just over half the world's resolution, which a dense check at that
    resolution cannot miss. Fails for a planner (or checker) that lets a colliding segment through."""
    for a, b in zip(P[:-1], P[1:]):
        assert world.segment_free_exact(a, b, margin=-0.51 * world.resolution), (a, b)


def _regions_around(qa, qb, half=0.05):
    """Two small boxes: R_a has q_a on its boundary (facing q_b), likewise R_b; seeds are their centres."""
    qa, qb = np.asarray(qa, float), np.asarray(qb, float)
    u = qb - qa
    n = np.linalg.norm(u)
    u = u / n if n > 0 else np.eye(len(qa))[0]
    sa, sb = qa - half * u, qb + half * u
    Ra = HPolyhedron.from_box(np.minimum(qa, sa) - 1e-3, np.maximum(qa, sa) + 1e-3)
    Rb = HPolyhedron.from_box(np.minimum(qb, sb) - 1e-3, np.maximum(qb, sb) + 1e-3)
    return Ra, Rb, sa, sb


limits_and_points = st.integers(1, 7).flatmap(
    lambda d: st.tuples(
        st.just(d),
        st.integers(0, 2**32 - 1),
    )
)


def _draw_limits_points(d, seed):
    rng = np.random.default_rng(seed)
    lower = rng.uniform(-4, 1, d)
    upper = lower + rng.uniform(0.1, 6, d)
    qa = rng.uniform(lower, upper)
    qb = rng.uniform(lower, upper)
    if rng.random() < 0.3:  # near-coincident points exercise the 0.005 Q_l floor
        qb = np.clip(qa + rng.normal(0, 1e-4, d), lower, upper)
    return lower, upper, qa, qb


# ----------------------------------------------------------------------------------------------- Eq. (7), (8)
@given(limits_and_points)
def test_eq7_initial_local_margin_closed_form(args):
    lower, upper, qa, qb = _draw_limits_points(*args)
    rho = initial_local_margin(qa, qb, lower, upper)
    d_ab = math.sqrt(sum((x - y) ** 2 for x, y in zip(qa, qb)))
    for l in range(len(qa)):
        Q_l = abs(upper[l] - lower[l])
        expected = min(0.1 * Q_l, max(d_ab, 0.5 * abs(qa[l] - qb[l]), 0.005 * Q_l))
        assert math.isclose(rho[l], expected, rel_tol=1e-12, abs_tol=1e-15)
        assert 0.005 * Q_l - 1e-15 <= rho[l] <= 0.1 * Q_l + 1e-15


@given(limits_and_points, st.integers(0, 6))
def test_eq8_local_box_closed_form_and_inside_limits(args, k):
    lower, upper, qa, qb = _draw_limits_points(*args)
    rho = (2.0**k) * initial_local_margin(qa, qb, lower, upper)
    lo, hi = local_box(qa, qb, rho, lower, upper)
    for l in range(len(qa)):
        assert lo[l] == max(lower[l], min(qa[l], qb[l]) - rho[l])
        assert hi[l] == min(upper[l], max(qa[l], qb[l]) + rho[l])
    assert np.all(lower <= lo) and np.all(hi <= upper)  # never leaves the joint limits
    assert np.all(lo <= np.minimum(qa, qb)) and np.all(np.maximum(qa, qb) <= hi)  # contains both endpoints
    lo2, hi2 = local_box(qa, qb, 2 * rho, lower, upper)
    assert np.all(lo2 <= lo) and np.all(hi <= hi2)  # doubling the margin only grows the box


def test_eq7_eq8_worked_example():
    rho = initial_local_margin([0.0, 0.0], [0.3, 0.4], [-1.0, -10.0], [1.0, 10.0])
    # d_ab = 0.5; axis 0: min(0.2, 0.5) = 0.2; axis 1: min(2.0, max(0.5, 0.2, 0.1)) = 0.5
    np.testing.assert_allclose(rho, [0.2, 0.5])
    lo, hi = local_box([0.0, 0.0], [0.3, 0.4], rho, [-1.0, -10.0], [0.4, 10.0])
    np.testing.assert_allclose(lo, [-0.2, -0.5])
    np.testing.assert_allclose(hi, [0.4, 0.9])


# ------------------------------------------------------------------------------------------------ Algorithm 2
@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_local_rrtc_path_properties(data, seed):
    world, qa, qb = data
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    res = local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=seed)
    assert res.status in (BridgeStatus.SUCCESS, BridgeStatus.NOT_FOUND)
    assert res.witness.status is WitnessStatus.VALID  # endpoints free and in their regions
    assert (res.path is not None) == res.success
    if res.success:
        P = res.path
        np.testing.assert_array_equal(P[0], qa)
        np.testing.assert_array_equal(P[-1], qb)
        lo, hi = res.box
        assert np.all(P >= lo - 1e-12) and np.all(P <= hi + 1e-12)  # inside B_k
        assert np.all(world.lower <= lo) and np.all(hi <= world.upper)
        assert dense_collision_check(P, world, 0.5 * world.resolution)
        _assert_exactly_free(world, P)
        assert 0 <= res.stats.margin_level < OPTS.n_maxiter and 1 <= res.stats.restart <= OPTS.n_restart
        # the returned box is exactly B(2^k rho)
        rho = initial_local_margin(qa, qb, world.lower, world.upper)
        lo_k, hi_k = local_box(qa, qb, 2.0**res.stats.margin_level * rho, world.lower, world.upper)
        np.testing.assert_array_equal(lo, lo_k)
        np.testing.assert_array_equal(hi, hi_k)
    else:
        assert res.stats.rrt_calls == OPTS.n_maxiter * OPTS.n_restart


@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_path_found_whenever_straight_segment_free(data, seed):
    world, qa, qb = data
    assume(world.segment_free_exact(qa, qb))
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    for fn in (local_rrtc, hybrid):
        res = fn(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=seed)
        assert res.success, (fn.__name__, res.status)
        assert res.stats.margin_level in (-1, 0)
    assert direct_line(qa, qb, world).success


@given(box_worlds(max_boxes=3), st.integers(0, 2**31 - 1))
def test_same_seed_same_path(data, seed):
    world, qa, qb = data
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    a = local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=seed)
    b = local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=np.random.default_rng(seed))
    assert a.status is b.status and a.stats.rrt_iterations == b.stats.rrt_iterations
    if a.success:
        np.testing.assert_array_equal(a.path, b.path)


def test_margin_doubling_reaches_the_box_that_contains_a_detour():
    # limits [0, 10]^2: Q_l = 10, rho = min(1, max(0.2, 0.1, 0.05)) = 0.2.  A wall x in [4.95, 5.05], y in
    # [4.5, 5.5] blocks B_0 (y in [4.8, 5.2]) and B_1 (y in [4.6, 5.4]) but not B_2 (y in [4.2, 5.8]).
    world = BoxWorld([0, 0], [10, 10], [[[4.95, 4.5], [5.05, 5.5]]], resolution=0.01)
    qa, qb = np.array([4.9, 5.0]), np.array([5.1, 5.0])
    Ra = HPolyhedron.from_box([4.8, 4.9], [4.9, 5.1])
    Rb = HPolyhedron.from_box([5.1, 4.9], [5.2, 5.1])
    opts = LocalRRTCOptions(n_maxiter=4, n_restart=2, rrt=RRTConnectOptions(range=0.1, max_iterations=400))
    res = local_rrtc(qa, qb, Ra, Rb, world, seeds=([4.85, 5.0], [5.15, 5.0]), options=opts, rng=0)
    np.testing.assert_allclose(res.margin, [0.2, 0.2])
    assert res.success and res.stats.margin_level == 2
    assert res.stats.rrt_calls == 2 * 2 + res.stats.restart
    lo, hi = res.box
    np.testing.assert_allclose(lo, [4.9 - 0.8, 5.0 - 0.8])
    np.testing.assert_allclose(hi, [5.1 + 0.8, 5.0 + 0.8])
    assert np.all(res.path >= lo - 1e-12) and np.all(res.path <= hi + 1e-12)
    assert res.path[:, 1].max() > 5.5 or res.path[:, 1].min() < 4.5  # went around the wall
    _assert_exactly_free(world, res.path)


def test_not_found_when_no_path_exists():
    world = wall_world()
    qa, qb = np.array([0.4, 0.5]), np.array([0.6, 0.5])
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    opts = LocalRRTCOptions(n_maxiter=2, n_restart=2, rrt=RRTConnectOptions(range=0.1, max_iterations=50))
    res = local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=opts, rng=0)
    assert res.status is BridgeStatus.NOT_FOUND and res.path is None
    assert res.stats.rrt_calls == 4 and res.stats.rrt_iterations == 200
    assert res.stats.margin_level == 1 and res.stats.restart == 2
    h = hybrid(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=opts, rng=0)
    assert h.status is BridgeStatus.NOT_FOUND and h.method == "rrtc"


def test_dense_check_rejects_a_path_that_clips_a_thin_obstacle():
    # a sliver obstacle thinner than the RRT's check spacing but thicker than dense_step
    world = BoxWorld([0, 0], [1, 1], [[[0.52, 0.0], [0.523, 0.45]]], resolution=0.05)
    qa, qb = np.array([0.2, 0.2]), np.array([0.8, 0.2])
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    rrt = RRTConnectOptions(range=0.6, max_iterations=1, shortcut=False)  # one coarse straight attempt
    opts = LocalRRTCOptions(n_maxiter=1, n_restart=1, rrt=rrt, dense_step=0.001)
    # the coarse RRT check misses the sliver at step 0.05 only if no check point lands in [0.5, 0.503]
    pts = np.linspace(0.2, 0.8, int(np.ceil(0.6 / 0.05)) + 1)
    assert not np.any((pts >= 0.52) & (pts <= 0.523))
    res = local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=opts, rng=0)
    assert res.status is BridgeStatus.NOT_FOUND and res.stats.dense_rejections == 1
    assert res.rrt.success  # the RRT itself "succeeded"
    d = direct_line(qa, qb, world, 0.001)
    assert d.status is BridgeStatus.SEGMENT_IN_COLLISION


def test_waypoint_spacing():
    world = BoxWorld([0, 0], [1, 1])
    qa, qb = np.array([0.1, 0.1]), np.array([0.9, 0.9])
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    opts = dataclasses.replace(OPTS, waypoint_spacing=0.05)
    for res in (local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=opts, rng=0),
                hybrid(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=opts, rng=0),
                direct_line(qa, qb, world, waypoint_spacing=0.05)):
        assert res.success
        assert np.all(np.linalg.norm(np.diff(res.path, axis=0), axis=1) <= 0.05 + 1e-12)
        np.testing.assert_array_equal(res.path[0], qa)
        np.testing.assert_array_equal(res.path[-1], qb)


def test_hybrid_uses_direct_line_first():
    world = wall_world(gap=True)
    qa, qb = np.array([0.1, 0.9]), np.array([0.9, 0.9])
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    h = hybrid(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=0)
    assert h.success and h.method == "direct_line" and h.path.shape == (2, 2) and h.stats.rrt_calls == 0
    qa, qb = np.array([0.3, 0.6]), np.array([0.7, 0.6])
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    opts = LocalRRTCOptions(n_maxiter=3, n_restart=1, rrt=RRTConnectOptions(range=0.1, max_iterations=300))
    h = hybrid(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=opts, rng=0)
    assert h.success and h.method == "rrtc" and h.stats.rrt_calls >= 1


# ------------------------------------------------------------------------------------------------ Eq. (6)
@given(st.integers(2, 3), st.integers(0, 2**31 - 1))
def test_witness_repair_retracts_towards_seed(dim, seed):
    rng = np.random.default_rng(seed)
    # R_a = [0, 1]^dim with an obstacle slab at x_0 >= 0.97 inside it; q_a on the face x_0 = 1, seed inside
    world = BoxWorld(np.full(dim, -1.0), np.full(dim, 2.0), [np.stack([np.r_[0.97, np.full(dim - 1, -1.0)],
                                                                     np.full(dim, 2.0)])])
    Ra = HPolyhedron.from_box(np.zeros(dim), np.ones(dim))
    qa = np.r_[1.0, rng.uniform(0.2, 0.8, dim - 1)]
    sa = np.r_[rng.uniform(0.1, 0.5), rng.uniform(0.2, 0.8, dim - 1)]
    qb = np.full(dim, -0.5)
    Rb = HPolyhedron.from_box(np.full(dim, -1.0), np.full(dim, -0.4))
    lam = 0.004
    opts = LocalRRTCOptions(witness_step=lam, max_witness_repairs=100)
    wv = validate_witness_points(qa, qb, Ra, Rb, sa, None, world, options=opts)
    assert wv.status is WitnessStatus.REPAIRED and wv.success
    assert wv.repairs_a >= 1 and wv.repairs_b == 0
    np.testing.assert_array_equal(wv.q_b, qb)
    # q* = q + m * lambda * (s - q)/||s - q||, with m the first count that clears the slab
    u = (sa - qa) / np.linalg.norm(sa - qa)
    m = wv.repairs_a
    np.testing.assert_allclose(wv.q_a, qa + m * lam * u, atol=1e-9)
    assert world.is_free(wv.q_a) and Ra.contains(wv.q_a)
    prev = qa + (m - 1) * lam * u
    # the one before was still colliding: repairs stop at the first valid point
    assert not world.is_free(prev)
    # a budget that is too small fails on that point only
    small = LocalRRTCOptions(witness_step=lam, max_witness_repairs=m - 1)
    wv2 = validate_witness_points(qa, qb, Ra, Rb, sa, None, world, options=small)
    assert wv2.status is WitnessStatus.FAILED_A and wv2.q_a is None
    assert wv2.defect_a is WitnessDefect.IN_COLLISION
    np.testing.assert_array_equal(wv2.q_b, qb)


def test_witness_statuses_exactly_when_they_apply():
    world = wall_world()  # wall x in [0.45, 0.55]
    Ra = HPolyhedron.from_box([0.3, 0.3], [0.46, 0.7])  # overlaps the wall near x = 0.46
    Rb = HPolyhedron.from_box([0.54, 0.3], [0.7, 0.7])
    opts = LocalRRTCOptions(witness_step=0.005, max_witness_repairs=10)
    # valid as given
    wv = validate_witness_points([0.44, 0.5], [0.56, 0.5], Ra, Rb, [0.35, 0.5], [0.65, 0.5], world,
                                 options=opts)
    assert wv.status is WitnessStatus.VALID and wv.checks == 2
    # both colliding, both repairable
    wv = validate_witness_points([0.46, 0.5], [0.54, 0.5], Ra, Rb, [0.35, 0.5], [0.65, 0.5], world,
                                 options=opts)
    assert wv.status is WitnessStatus.REPAIRED
    assert wv.q_a[0] < 0.45 and wv.q_b[0] > 0.55
    # seeds inside the wall: nothing along [q, s] is free -> failed
    wv = validate_witness_points([0.46, 0.5], [0.54, 0.5], Ra, Rb, [0.455, 0.5], [0.545, 0.5], world,
                                 options=opts)
    assert wv.status is WitnessStatus.FAILED_BOTH and wv.q_a is None and wv.q_b is None
    wv = validate_witness_points([0.44, 0.5], [0.54, 0.5], Ra, Rb, [0.35, 0.5], [0.545, 0.5], world,
                                 options=opts)
    assert wv.status is WitnessStatus.FAILED_B and wv.defect_b is WitnessDefect.IN_COLLISION
    # outside the original region by more than the tolerance: retracted back into it
    wv = validate_witness_points([0.30, 0.28], [0.56, 0.5], Ra, Rb, [0.35, 0.5], [0.65, 0.5], world,
                                 options=opts)
    assert wv.status is WitnessStatus.REPAIRED and Ra.contains(wv.q_a)
    # no repairs allowed -> the defect is reported
    none = LocalRRTCOptions(max_witness_repairs=0)
    wv = validate_witness_points([0.30, 0.28], [0.56, 0.5], Ra, Rb, [0.35, 0.5], [0.65, 0.5], world,
                                 options=none)
    assert wv.status is WitnessStatus.FAILED_A and wv.defect_a is WitnessDefect.OUTSIDE_REGION
    # local_rrtc stops at lines 2-3 without planning
    res = local_rrtc([0.46, 0.5], [0.54, 0.5], Ra, Rb, world, seeds=([0.455, 0.5], [0.545, 0.5]),
                     options=opts)
    assert res.status is BridgeStatus.WITNESS_INVALID and res.path is None and res.stats.rrt_calls == 0
    # repaired endpoints are where the returned path starts and ends
    gap = wall_world(gap=True)
    res = local_rrtc([0.46, 0.5], [0.54, 0.6], Ra, Rb, gap, seeds=([0.35, 0.5], [0.65, 0.5]),
                     options=dataclasses.replace(opts, n_restart=1,
                                                 rrt=RRTConnectOptions(range=0.1, max_iterations=300)),
                     rng=0)
    assert res.witness.status is WitnessStatus.REPAIRED
    assert res.success
    np.testing.assert_array_equal(res.path[0], res.witness.q_a)
    np.testing.assert_array_equal(res.path[-1], res.witness.q_b)
    _assert_exactly_free(gap, res.path)


def test_witness_outside_joint_limits_is_reported():
    world = BoxWorld([0, 0], [1, 1])
    Ra = HPolyhedron.from_box([-0.5, 0.0], [0.5, 1.0])
    Rb = HPolyhedron.from_box([0.6, 0.0], [0.9, 1.0])
    wv = validate_witness_points([-0.2, 0.5], [0.7, 0.5], Ra, Rb, [0.2, 0.5], [0.8, 0.5], world,
                                 options=LocalRRTCOptions(max_witness_repairs=0))
    assert wv.status is WitnessStatus.FAILED_A and wv.defect_a is WitnessDefect.OUTSIDE_LIMITS
    wv = validate_witness_points([-0.2, 0.5], [0.7, 0.5], Ra, Rb, [0.2, 0.5], [0.8, 0.5], world,
                                 options=LocalRRTCOptions(witness_step=0.05, max_witness_repairs=10))
    assert wv.status is WitnessStatus.REPAIRED and wv.q_a[0] >= 0.0


def test_retract_witness_point_eq6():
    q, s = np.array([1.0, 0.0]), np.array([0.0, 0.0])
    np.testing.assert_allclose(retract_witness_point(q, s, 0.25), [0.75, 0.0])
    np.testing.assert_allclose(retract_witness_point(q, s, 2.0), s)  # capped at the seed


def test_missing_seed_uses_chebyshev_centre():
    world = BoxWorld([0, 0], [1, 1], [[[0.39, 0.0], [0.5, 1.0]]])
    Ra = HPolyhedron.from_box([0.0, 0.0], [0.4, 1.0])
    Rb = HPolyhedron.from_box([0.6, 0.0], [1.0, 1.0])
    wv = validate_witness_points([0.4, 0.5], [0.6, 0.5], Ra, Rb, None, None, world)
    assert wv.status is WitnessStatus.REPAIRED and wv.q_a[0] < 0.39


# ------------------------------------------------------------------------------------------------ bad input
def test_bad_input_errors():
    world = wall_world()
    Ra, Rb, sa, sb = _regions_around([0.1, 0.1], [0.9, 0.1])
    with pytest.raises(InvalidInputError, match="q_a"):
        local_rrtc([0.1, 0.1, 0.1], [0.9, 0.1], Ra, Rb, world, seeds=(sa, sb))
    with pytest.raises(InvalidInputError, match="NaN"):
        local_rrtc([np.nan, 0.1], [0.9, 0.1], Ra, Rb, world, seeds=(sa, sb))
    with pytest.raises(InvalidInputError, match="outside the joint limits"):
        local_rrtc([1.2, 0.1], [0.9, 0.1], Ra, Rb, world, seeds=(sa, sb))
    with pytest.raises(InvalidInputError, match="dimension"):
        local_rrtc([0.1, 0.1], [0.9, 0.1], HPolyhedron.from_box([0, 0, 0], [1, 1, 1]), Rb, world,
                   seeds=(sa, sb))
    with pytest.raises(InvalidInputError, match="seeds"):
        local_rrtc([0.1, 0.1], [0.9, 0.1], Ra, Rb, world, seeds=(sa,))
    with pytest.raises(InvalidInputError, match="s_a"):
        validate_witness_points([0.1, 0.1], [0.9, 0.1], Ra, Rb, [np.nan, 0], sb, world)
    with pytest.raises(InvalidInputError, match="options"):
        local_rrtc([0.1, 0.1], [0.9, 0.1], Ra, Rb, world, seeds=(sa, sb), options=RRTConnectOptions())
    with pytest.raises(InvalidInputError, match="outside the joint limits"):
        initial_local_margin([2.0, 0.0], [0.0, 0.0], [0, 0], [1, 1])
    with pytest.raises(InvalidInputError, match="dimension"):
        initial_local_margin([0.5, 0.5], [0.5], [0, 0], [1, 1])
    with pytest.raises(InvalidInputError, match="rho"):
        local_box([0.5, 0.5], [0.6, 0.6], 0.0, [0, 0], [1, 1])
    with pytest.raises(InvalidInputError, match="rho"):
        local_box([0.5, 0.5], [0.6, 0.6], [-0.1, 0.2], [0, 0], [1, 1])
    with pytest.raises(InvalidInputError, match="rho"):
        local_box([0.5, 0.5], [0.6, 0.6], [np.nan, 0.2], [0, 0], [1, 1])
    with pytest.raises(InvalidInputError, match="lower > upper"):
        local_box([0.5, 0.5], [0.6, 0.6], 0.1, [1, 1], [0, 0])
    for bad in (0.0, -0.1, float("nan"), float("inf")):
        with pytest.raises(InvalidInputError, match="step"):
            direct_line([0.1, 0.1], [0.9, 0.1], world, bad)
        with pytest.raises(InvalidInputError, match="step"):
            dense_collision_check(np.array([[0.1, 0.1], [0.2, 0.1]]), world, bad)


@pytest.mark.parametrize(
    "kw",
    [dict(n_maxiter=0), dict(n_restart=0), dict(n_restart=1.5), dict(witness_step=0.0),
     dict(witness_step=-1.0), dict(max_witness_repairs=-1), dict(region_tolerance=-1e-3),
     dict(dense_step=0.0), dict(waypoint_spacing=-1.0), dict(rrt=None)],
)
def test_bad_options(kw):
    with pytest.raises(InvalidInputError):
        LocalRRTCOptions(**kw)


# ------------------------------------------------------------------------------------------------ toys
def test_on_pointworld():
    from gcsbridge.collision import toys

    world = toys.PointWorld([0, 0], [1, 1], [toys.Ball([0.5, 0.5], 0.2)], resolution=0.01)
    qa, qb = np.array([0.2, 0.5]), np.array([0.8, 0.5])
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    res = hybrid(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=0)
    assert res.success and res.method == "rrtc"
    assert np.all(world.distance_to_obstacles(res.path) > 0)
    assert dense_collision_check(res.path, world, 0.001)



@given(box_worlds(max_boxes=4), st.integers(0, 2**31 - 1))
def test_witness_status_valid_exactly_when_both_points_pass(data, seed):
    world, _, _ = data
    rng = np.random.default_rng(seed)
    qa, qb = rng.uniform(-0.05, 1.05, (2, world.dim))  # sometimes outside the limits
    Ra = HPolyhedron.from_box(np.full(world.dim, 0.0), np.full(world.dim, 0.6))
    Rb = HPolyhedron.from_box(np.full(world.dim, 0.4), np.full(world.dim, 1.0))
    opts = LocalRRTCOptions(witness_step=0.02, max_witness_repairs=int(rng.integers(0, 5)))
    in_lim = lambda q: bool(np.all((q >= 0) & (q <= 1)))  # noqa: E731
    ok_a = in_lim(qa) and Ra.contains(qa, tol=opts.region_tolerance) and world.is_free(qa)
    ok_b = in_lim(qb) and Rb.contains(qb, tol=opts.region_tolerance) and world.is_free(qb)
    wv = validate_witness_points(qa, qb, Ra, Rb, [0.3] * world.dim, [0.7] * world.dim, world, options=opts)
    assert (wv.status is WitnessStatus.VALID) == (ok_a and ok_b)
    if wv.status is WitnessStatus.VALID:
        np.testing.assert_array_equal(wv.q_a, qa)
        np.testing.assert_array_equal(wv.q_b, qb)
    for q, R, defect, reps in ((wv.q_a, Ra, wv.defect_a, wv.repairs_a),
                               (wv.q_b, Rb, wv.defect_b, wv.repairs_b)):
        assert reps <= opts.max_witness_repairs
        if q is not None:  # every returned point passes all three tests
            assert defect is WitnessDefect.NONE and in_lim(q) and R.contains(q, tol=opts.region_tolerance)
            assert world.is_free(q)
        else:
            assert defect is not WitnessDefect.NONE
    assert wv.success == (wv.q_a is not None and wv.q_b is not None)


# ----------------------------------------------------------------------------------------------- deprecations
def test_success_flags_and_deprecated_aliases():
    world = wall_world(gap=True)
    Ra, Rb, sa, sb = _regions_around([0.1, 0.1], [0.9, 0.1])
    wv = validate_witness_points([0.1, 0.1], [0.9, 0.1], Ra, Rb, sa, sb, world)
    assert wv.success and wv.status.success
    with pytest.warns(DeprecationWarning, match=r"WitnessValidation\.ok is deprecated"):
        assert wv.ok is True
    with pytest.warns(DeprecationWarning, match=r"WitnessStatus\.ok is deprecated"):
        assert WitnessStatus.FAILED_A.ok is False
    res = local_rrtc([0.1, 0.1], [0.9, 0.1], Ra, Rb, world, seeds=(sa, sb), options=dataclasses.replace(
        OPTS, n_maxiter=1, n_restart=1, rrt=RRTConnectOptions(max_iterations=5)), rng=0)
    np.testing.assert_allclose(res.margin, [0.1, 0.1])  # Eq. (7): min(0.1 * 1, max(0.8, 0.4, 0.005))
    with pytest.warns(DeprecationWarning, match=r"BridgeResult\.rho is deprecated"):
        assert res.rho is res.margin


def test_old_module_path_is_a_deprecated_shim(monkeypatch):
    """``gcsbridge.bridging.local_rrtc`` (renamed ``connect``) warns, re-exports, and stays callable."""
    import gcsbridge.bridging as pkg
    from gcsbridge.bridging import connect

    shim = import_shim(monkeypatch, "gcsbridge.bridging.local_rrtc", connect)
    # importing the submodule replaced the function
    assert pkg.local_rrtc is shim and callable(pkg.local_rrtc)
    world = wall_world(gap=True)
    qa, qb = [0.3, 0.85], [0.7, 0.85]  # over the wall's end (y <= 0.8): a path exists in B_0
    Ra, Rb, sa, sb = _regions_around(qa, qb)
    via_shim = pkg.local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=3)
    direct = connect.local_rrtc(qa, qb, Ra, Rb, world, seeds=(sa, sb), options=OPTS, rng=3)
    assert via_shim.success and np.array_equal(via_shim.path, direct.path)
