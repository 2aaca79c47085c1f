"""Verified trajectories and automatic repair (gcsbridge.repair, plan's verification and repair stages).

The oracle is independent of the code under test: exact point-in-box and segment-vs-box geometry (slab
clipping, ``tests/_rrtc_worlds.BoxWorld.segment_free_exact``) on the obstacles' own bounds, and a dense
sampling of the returned trajectory that does not use ``Trajectory.verification_points``.

"Collision-free at the checker's resolution" is made exact this way: the verification step ``h`` bounds the
arc length between consecutive checked configurations, so a verified curve can only touch an obstacle within
``h`` of its boundary; the oracle therefore asserts that no point of the (densely sampled) curve lies in any
obstacle shrunk by ``h``, and that no straight fallback segment meets an obstacle shrunk by ``h`` (exact slab
test).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from _rrtc_worlds import BoxWorld
from gcsbridge.api import PlanStatus, plan
from gcsbridge.errors import InvalidInputError
from gcsbridge.gcs import GcsTrajoptOptions, GcsTrajoptStatus, solve_gcs_trajopt
from gcsbridge.gcs.trajectory import Trajectory
from gcsbridge.graph import RegionGraph
from gcsbridge.repair import (RepairOptions, RepairStatus, _fallback_boxes, certify_by_patching, cut_regions,
                              fallback_stretches, repair_trajectory, verification_step, verify_trajectory)
from gcsbridge.sets import HPolyhedron
from gcsbridge.verification import certify_trajectory

DATA = Path(__file__).parent / "data"
FAST_GCS = GcsTrajoptOptions(order=1, velocity_lower=-1.0, velocity_upper=1.0)


# ---------------------------------------------------------------------------------------------- the oracle
def dense_curve(traj: Trajectory, spacing: float) -> np.ndarray:
    """Points along ``traj`` at most ``spacing`` apart, by uniform times per segment (control-polygon bound on
    the speed, computed here from the control points)."""
    P, h, t0 = traj.control_points, traj.durations, traj.start_time
    breaks = t0 + np.concatenate([[0.0], np.cumsum(h)])
    out = []
    N = P.shape[1] - 1
    for j in range(P.shape[0]):
        L = N * max(np.linalg.norm(np.diff(P[j], axis=0), axis=1).max(initial=0.0), 1e-12)
        m = int(np.ceil(L / spacing)) + 2
        out.append(traj.value(np.linspace(breaks[j], breaks[j + 1], m)))
    return np.vstack(out)


def oracle_free(world: BoxWorld, traj: Trajectory, step: float, patches=()) -> tuple[bool, str]:
    """Independent check: no dense curve point inside an obstacle shrunk by ``step``; every fallback polyline
    segment misses every obstacle shrunk by ``step`` exactly."""
    Q = dense_curve(traj, step / 4)
    lo, hi = world.box_lo + step, world.box_hi - step
    deep = np.all((Q[:, None, :] > lo[None]) & (Q[:, None, :] < hi[None]), axis=2).any(axis=1)
    if deep.any():
        return False, f"{int(deep.sum())} curve points deep inside an obstacle, e.g. {Q[deep][0].tolist()}"
    for p in patches:
        if p.path is None:
            continue
        for a, b in zip(p.path[:-1], p.path[1:]):
            if not world.segment_free_exact(a, b, margin=-step):
                return False, f"fallback segment {a.tolist()} -> {b.tolist()} crosses an obstacle"
    return True, ""


def region_hash(regions) -> str:
    h = hashlib.sha256()
    for R in regions:
        h.update(np.ascontiguousarray(R.A).tobytes())
        h.update(np.ascontiguousarray(R.b).tobytes())
    return h.hexdigest()


def graph_fingerprint(G: RegionGraph):
    return (tuple(G.ids()), tuple(G.edges()), region_hash(G.regions),
            tuple(None if s is None else s.tobytes() for s in G.seeds))


# ---------------------------------------------------------------------------------------------- worlds
class PolyBoxWorld(BoxWorld):
    """BoxWorld whose boxes are also given as polytopes, so the exact convex IRIS inflator can use it."""

    def obstacle_polytopes(self, inflate: bool = True):
        return [HPolyhedron.from_box(lo, hi) for lo, hi in zip(self.box_lo, self.box_hi)]


def poke_world(dim: int = 2):
    """``[0, 1]^dim`` with a box obstacle in the middle; two hand-made regions that overlap inside the
    obstacle (left and right halves, both poking into it) and a free detour region above it."""
    olo = np.full(dim, 0.3)
    ohi = np.full(dim, 0.7)
    olo[0], ohi[0] = 0.45, 0.55
    world = PolyBoxWorld(np.zeros(dim), np.ones(dim), [np.stack([olo, ohi])], resolution=0.02)
    lo, hi = np.zeros(dim), np.ones(dim)
    left = HPolyhedron.from_box(lo, np.r_[0.6, hi[1:]])
    right = HPolyhedron.from_box(np.r_[0.4, lo[1:]], hi)
    dlo = np.r_[0.3, 0.75, lo[2:]]
    detour = HPolyhedron.from_box(dlo, np.r_[0.7, hi[1:]])
    start = np.full(dim, 0.5)
    goal = np.full(dim, 0.5)
    start[0], goal[0] = 0.1, 0.9
    return world, [left, right, detour], start, goal


# ---------------------------------------------------------------------------------------------- verification
def test_verify_reports_collisions_the_oracle_confirms():
    world, regions, start, goal = poke_world(2)
    traj = Trajectory.from_polyline([start, goal], order=3)
    v = verify_trajectory(traj, world, regions=regions)
    assert not v.success and v.method == "edges_free" and v.step == verification_step(world) == 1 / 256
    assert len(v.stretches) == 1 and v.num_colliding > 0
    # every reported configuration is inside the obstacle (exact), at the reported time, in the regions named
    inside = np.all((v.colliding_points >= world.box_lo[0]) & (v.colliding_points <= world.box_hi[0]), axis=1)
    assert inside.all()
    assert np.allclose(traj.value(v.colliding_times), v.colliding_points)
    for q, regs in zip(v.colliding_points, v.colliding_regions):
        assert set(regs) == {k for k, R in enumerate(regions) if R.contains(q)}
    a, b = v.stretches[0]
    _, Q = traj.verification_samples(v.step)
    assert world.is_free(Q[a]) and world.is_free(Q[b]) and not world.segment_free_exact(Q[a], Q[b])
    free = Trajectory.from_polyline([start, [0.1, 0.9], [0.9, 0.9], goal], order=2)
    assert verify_trajectory(free, world).success


@given(st.floats(0.3, 0.7), st.floats(0.0, 0.2))
def test_verify_catches_a_wall_thinner_than_the_old_1_64_step(x0, y0):
    # a wall 0.005 thick (thinner than 1/64, the step before 2026-12-22; thicker than 1/256) crossed at any
    # offset and angle: the default verification must find it
    from gcsbridge.collision.toys import Box, PointWorld

    world = PointWorld([0, 0], [1, 1], [Box.from_bounds([x0, 0.0], [x0 + 0.005, 1.0])], resolution=0.02)
    traj = Trajectory.from_polyline(np.array([[0.0, y0], [1.0, 1.0 - y0]]), 3)
    v = verify_trajectory(traj, world)
    assert v.step == 1 / 256 and not v.success and v.num_colliding >= 1


@given(seed=st.integers(0, 2**32 - 1))
def test_verify_never_passes_a_curve_that_goes_deep_into_a_box(seed):
    rng = np.random.default_rng(seed)
    dim = int(rng.integers(2, 4))
    lo = rng.uniform(0.1, 0.6, dim)
    world = BoxWorld(np.zeros(dim), np.ones(dim), [np.stack([lo, lo + rng.uniform(0.05, 0.3, dim)])],
                     resolution=float(rng.uniform(0.005, 0.1)))
    pts = rng.uniform(0, 1, (int(rng.integers(2, 5)), dim))
    traj = Trajectory.from_polyline(pts, order=int(rng.integers(1, 4)))
    v = verify_trajectory(traj, world)
    ok, why = oracle_free(world, traj, v.step)
    if v.success:
        assert ok, why
    exact = all(world.segment_free_exact(a, b) for a, b in zip(pts[:-1], pts[1:]))
    if exact:
        assert v.success  # no false alarms on an exactly free polyline


@given(seed=st.integers(0, 2**32 - 1))
def test_restrict_and_from_polyline_are_exact(seed):
    # Trajectory.restrict (de Casteljau subdivision) against the Bernstein evaluation of the original curve
    rng = np.random.default_rng(seed)
    S, N, d = int(rng.integers(1, 4)), int(rng.integers(1, 5)), int(rng.integers(1, 4))
    P = rng.normal(size=(S, N + 1, d))
    P[1:, 0] = P[:-1, -1]  # continuous
    traj = Trajectory(P, rng.uniform(0.1, 2.0, S), start_time=float(rng.normal()))
    t0, t1 = np.sort(rng.uniform(traj.start_time, traj.end_time, 2))
    R = traj.restrict(t0, t1)
    t = np.linspace(t0, t1, 57)
    assert R.start_time == pytest.approx(t0) and R.end_time == pytest.approx(t1)
    assert np.allclose(R.value(t), traj.value(t), atol=1e-9)
    pts = rng.normal(size=(int(rng.integers(2, 5)), d))
    v = rng.uniform(0.5, 2.0, d)
    L = Trajectory.from_polyline(pts, N, v)
    assert np.allclose(L.value(L.breaks), pts)
    speed = np.abs(L.derivative().control_points).max(axis=1)  # constant velocity per segment
    assert np.all(speed <= v[None, :] + 1e-9)


def test_solve_gcs_trajopt_with_checker_never_reports_a_colliding_success():
    world, regions, start, goal = poke_world(2)
    res = solve_gcs_trajopt(regions, start, goal, options=FAST_GCS, checker=world)
    assert res.status is GcsTrajoptStatus.IN_COLLISION and not res.success
    assert res.trajectory is not None and not res.verification.success and res.verification.num_colliding > 0
    assert all(len(r) >= 1 for r in res.verification.colliding_regions)
    assert not oracle_free(world, res.trajectory, res.verification.step)[0]  # the oracle sees it too
    plain = solve_gcs_trajopt(regions, start, goal, options=FAST_GCS)
    assert plain.status is GcsTrajoptStatus.SUCCESS and plain.verification is None


# ---------------------------------------------------------------------------------------------- repair
@pytest.mark.parametrize("dim", [2, 3])
def test_plan_repairs_regions_that_poke_into_an_obstacle(dim):
    world, regions, start, goal = poke_world(dim)
    G = RegionGraph(regions)
    before = graph_fingerprint(G)
    h_regions = region_hash(regions)
    res = plan(
        checker=world, start=start, goal=goal, regions=G, inflator="convex", trajopt_options=FAST_GCS, rng=0
    )
    assert res.initial_verification is not None and not res.initial_verification.success  # it did collide
    assert res.collided_before_repair
    assert res.status in (PlanStatus.REPAIRED, PlanStatus.SUCCESS_WITH_FALLBACK) and res.success
    assert res.verification.success
    ok, why = oracle_free(world, res.trajectory, res.verification.step, res.repair.patches)
    assert ok, why
    assert np.allclose(res.trajectory.value(res.trajectory.start_time), start)
    assert np.allclose(res.trajectory.value(res.trajectory.end_time), goal)
    assert res.status is PlanStatus.REPAIRED  # the detour region makes a GCS re-solve enough
    assert len(res.repair.planes) >= 2 and res.repair.num_rounds >= 1 and res.seconds["repair"] > 0
    for (
        p
    ) in res.repair.planes:  # every plane cuts its collision off and keeps start and goal where it applies
        assert p.a @ p.collision > p.b
        R_cut = res.graph.region(p.new_region_id) if p.new_region_id in res.graph else None
        if R_cut is not None and regions[p.region_id].contains(start):
            assert R_cut.contains(start)
    cut = [res.graph.region(i) for i in res.graph.ids()]
    assert any(R.contains(start) for R in cut) and any(R.contains(goal) for R in cut)
    assert graph_fingerprint(G) == before and region_hash(regions) == h_regions  # caller's map untouched


def test_cuts_that_disconnect_are_undone_or_rebridged():
    world, regions, start, goal = poke_world(2)
    halves = regions[:2]  # no detour: cutting both halves at the obstacle disconnects start and goal
    res = plan(checker=world, start=start, goal=goal, regions=halves, inflator="convex",
               trajopt_options=FAST_GCS, rng=0)
    assert res.success and res.verification.success and res.status is PlanStatus.SUCCESS_WITH_FALLBACK
    assert res.repair.rounds[0].num_undone >= 1 and not res.repair.bridging
    assert res.graph.num_components == 1
    assert oracle_free(world, res.trajectory, res.verification.step, res.repair.patches)[0]
    # re-bridging instead: the exact convex inflator adds free regions around the obstacle, GCS takes them
    res = plan(checker=world, start=start, goal=goal, regions=halves, inflator="convex",
               trajopt_options=FAST_GCS, repair=RepairOptions(rebridge=True), rng=0)
    assert res.success and res.verification.success and res.repair.bridging and res.repair.rounds[0].rebridged
    assert res.status is PlanStatus.REPAIRED
    assert oracle_free(world, res.trajectory, res.verification.step, res.repair.patches)[0]


def test_cut_keeps_the_start_and_the_seed_and_cuts_the_collision():
    world, regions, start, goal = poke_world(2)
    G = RegionGraph(regions[:2], [np.array([0.3, 0.5]), np.array([0.7, 0.5])])
    q = np.array([0.5, 0.5])
    planes, uncut = cut_regions(G, q[None], world, keep_points=[start, goal])
    assert not uncut and len(planes) == 2
    for i in G.ids():
        R = G.region(i)
        assert not R.contains(q)
        assert R.contains(G.seed(i))
    assert any(G.region(i).contains(start) for i in G.ids()) and any(
        G.region(i).contains(goal) for i in G.ids()
    )


def test_cut_from_the_kept_point_when_the_region_holds_the_goal_near_the_obstacle():
    # the region's centre is in the obstacle and the goal sits just right of it: the tangent plane from the
    # centre would drop the goal and the seed; the cut starts from a kept point instead
    world = BoxWorld([0, 0], [1, 1], [[[0.45, 0.3], [0.55, 0.7]]], resolution=0.02)
    R = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    goal, seed, q = np.array([0.57, 0.5]), np.array([0.8, 0.5]), np.array([0.5, 0.5])
    G = RegionGraph([R], [seed])
    planes, uncut = cut_regions(G, q[None], world, keep_points=[goal])
    Rn = G.region(G.ids()[0])
    assert not uncut and len(planes) == 1 and planes[0].origin == "keep_point"
    assert Rn.contains(goal) and Rn.contains(seed) and not Rn.contains(q)
    assert not world.is_free(planes[0].boundary_point)
    # a collision between two points the region must keep cannot be cut off by one plane: reported, not
    # dropped
    G2 = RegionGraph([R], [np.array([0.2, 0.5])])
    planes, uncut = cut_regions(G2, q[None], world, keep_points=[goal])
    assert not planes and len(uncut) == 1 and G2.region(G2.ids()[0]) is R


def test_fallback_when_no_rounds_are_allowed():
    world, regions, start, goal = poke_world(2)
    res = plan(checker=world, start=start, goal=goal, regions=regions, inflator="convex",
               trajopt_options=FAST_GCS, repair=RepairOptions(max_rounds=0), rng=1)
    assert res.status is PlanStatus.SUCCESS_WITH_FALLBACK and res.success and res.verification.success
    assert "budget is zero" in res.message and res.repair.patches
    ok, why = oracle_free(world, res.trajectory, res.verification.step, res.repair.patches)
    assert ok, why
    assert np.allclose(res.trajectory.value(res.trajectory.end_time), goal)


def test_fallback_keeps_every_goal_of_a_sequence():
    # the first goal sits within one step of the obstacle, colliding edges on both sides of it: the patched
    # trajectory must still pass through it (and end at the last goal)
    world, regions, start, _ = poke_world(2)
    goals = [np.array([0.556, 0.5]), np.array([0.1, 0.45])]
    res = plan(checker=world, start=start, goals=goals, regions=regions, inflator="convex",
               trajopt_options=FAST_GCS, repair=RepairOptions(max_rounds=0), rng=2)
    assert res.status is PlanStatus.SUCCESS_WITH_FALLBACK and res.verification.success
    assert oracle_free(world, res.trajectory, res.verification.step, res.repair.patches)[0]
    Q = dense_curve(res.trajectory, 1e-3)
    assert np.min(np.linalg.norm(Q - goals[0], axis=1)) < 1e-6  # the waypoint is visited
    assert np.allclose(res.trajectory.value(res.trajectory.end_time), goals[1])


@given(st.integers(2, 8), st.integers(0, 6), st.integers(0, 2**32 - 1))
def test_fallback_boxes_are_nested_around_the_ends_and_end_with_the_whole_box(dim, levels, seed):
    rng = np.random.default_rng(seed)
    lower = -rng.uniform(0.5, 3.0, dim)
    upper = rng.uniform(0.5, 3.0, dim)
    qa, qb = rng.uniform(lower, upper), rng.uniform(lower, upper)
    qb = qa + 0.05 * (qb - qa)  # the ends of a colliding stretch are close
    boxes = _fallback_boxes(qa, qb, lower, upper, levels)
    assert 1 <= len(boxes) <= levels + 1
    assert np.array_equal(boxes[-1][0], lower) and np.array_equal(boxes[-1][1], upper)
    for lo, hi in boxes:
        assert np.all(lower <= lo) and np.all(hi <= upper)
        assert np.all(lo <= np.minimum(qa, qb)) and np.all(np.maximum(qa, qb) <= hi)
    for (lo1, hi1), (lo2, hi2) in zip(boxes[:-1], boxes[1:]):
        assert np.all(lo2 <= lo1) and np.all(hi1 <= hi2) and (np.any(lo2 < lo1) or np.any(hi1 < hi2))
    assert _fallback_boxes(qa, qb, lower, upper, 0) == [(lower, upper)]


def test_certified_ends_are_the_nearest_the_padded_checker_passes_within_the_leg():
    from gcsbridge.repair import _certified_ends

    class Padded:  # "free with the padding" away from the middle
        def are_free(self, Q):
            return np.abs(Q[:, 0]) > 0.5

    Q = np.linspace(-1, 1, 41)[:, None]
    assert _certified_ends(19, 21, 0, [0, 40], [(19, 21)], Q, Padded(), 32) == (3, 37)
    # never before the previous patch, never past a goal: here no pair of ends is left
    assert _certified_ends(19, 21, 10, [0, 25, 40], [(19, 21)], Q, Padded(), 32) is None
    # an end inside another colliding stretch is skipped
    assert _certified_ends(19, 21, 0, [0, 40], [(19, 21), (35, 39)], Q, Padded(), 32) == (0, 40)


def test_fallback_patches_a_14_dof_stretch_of_the_table1_trajectory():
    # 41 verification samples around a colliding stretch of the Table I trajectory planned in Drake's IrisZo
    # regions (tests/data/README.md). With 1,000 RRT-Connect iterations the whole 14-D box found no detour in
    # 3 of 3 seeds; the local boxes of Eq. (7)-(8) did (docs/algorithms/repair.md).
    from gcsbridge.bench.iris_compat import bimanual_problem
    from gcsbridge.rrt import RRTConnectOptions

    problem = bimanual_problem()
    checker, vmax = problem.checker, np.asarray(problem.vmax, float)
    Q = np.load(DATA / "bimanual_colliding_stretch.npz")["Q"]
    traj = Trajectory.from_polyline(Q, 1, vmax)
    ver = verify_trajectory(traj, checker)
    assert not ver.success and len(ver.stretches) == 1
    opts = RRTConnectOptions(max_iterations=1000, max_seconds=120.0, shortcut_iterations=200, batch_size=8)
    patched, patches = fallback_stretches(traj, ver, checker, velocity_limits=vmax, rrt_options=opts, rng=0)
    assert [p.status for p in patches] == ["success"]
    assert np.allclose(patched.value(patched.start_time), Q[0])
    assert np.allclose(patched.value(patched.end_time), Q[-1])
    fine = dense_curve(patched, ver.step / 4)
    assert np.all(checker.are_free(fine))
    # the patch is certified at every instant (planned with the padded checker), and so is the trajectory
    assert patches[0].certified and certify_trajectory(patched, checker).success
    plain, plain_patches = fallback_stretches(traj, ver, checker, velocity_limits=vmax, rrt_options=opts,
                                              rng=0, certify=False)
    assert [p.certified for p in plain_patches] == [False] and verify_trajectory(plain, checker).success
    # verified but not certified: certify_by_patching patches where it comes within the padding
    assert not certify_trajectory(plain, checker).success
    out = certify_by_patching(plain, checker, velocity_limits=vmax, rrt_options=opts, rng=0)
    assert out is not None and out[1] and all(p.certified for p in out[1])
    assert certify_trajectory(out[0], checker).success and verify_trajectory(out[0], checker).success
    assert np.allclose(out[0].value(out[0].end_time), Q[-1])
    assert np.all(checker.are_free(dense_curve(out[0], ver.step / 16)))
    assert certify_by_patching(out[0], checker) == (out[0], [])  # already certified: unchanged


@pytest.mark.peers
def test_fallback_patch_in_14_dof_is_free_for_drakes_checker():
    pytest.importorskip("pydrake")
    from gcsbridge.bench.iris_compat import bimanual_problem
    from gcsbridge.iris.drake_adapter import build_drake_checker
    from gcsbridge.rrt import RRTConnectOptions

    problem = bimanual_problem()
    checker, vmax = problem.checker, np.asarray(problem.vmax, float)
    Q = np.load(DATA / "bimanual_colliding_stretch.npz")["Q"]
    traj = Trajectory.from_polyline(Q, 1, vmax)
    ver = verify_trajectory(traj, checker)
    opts = RRTConnectOptions(max_iterations=1000, max_seconds=120.0, shortcut_iterations=200, batch_size=8)
    patched, patches = fallback_stretches(traj, ver, checker, velocity_limits=vmax, rrt_options=opts, rng=1)
    assert [p.status for p in patches] == ["success"]
    drake = build_drake_checker(checker)
    fine = dense_curve(patched, ver.step / 16)
    assert not drake.CheckConfigCollisionFree(Q[len(Q) // 2])  # the original stretch collides for Drake too
    assert all(drake.CheckConfigCollisionFree(q) for q in fine)


def test_repair_off_gives_a_non_success_status():
    world, regions, start, goal = poke_world(2)
    res = plan(checker=world, start=start, goal=goal, regions=regions, inflator="convex",
               trajopt_options=FAST_GCS, repair=False, rng=0)
    assert res.status is PlanStatus.IN_COLLISION and not res.success and res.trajectory is not None
    assert not res.verification.success and "repair off" in res.message and res.repair is None


def test_large_epsilon_iris_zo_regions_are_repaired():
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.iris.zo import IrisZoInflator, IrisZoOptions

    boxes = [([0.4, 0.0], [0.6, 0.45]), ([0.4, 0.55], [0.6, 1.0])]
    pw = PointWorld([0, 0], [1, 1], [Box.from_bounds(lo, hi) for lo, hi in boxes], resolution=0.02)
    oracle_world = BoxWorld([0, 0], [1, 1], [np.stack([lo, hi]) for lo, hi in boxes], resolution=0.02)
    inflator = IrisZoInflator(pw, IrisZoOptions(epsilon=0.3, num_particles=40, max_iterations=1,
                                                 max_iterations_separating_planes=3, relax_margin=True))
    start, goal = np.array([0.1, 0.2]), np.array([0.9, 0.8])
    seeds = np.array([[0.5, 0.5], [0.2, 0.8], [0.8, 0.2]])
    res = plan(
        checker=pw, start=start, goal=goal, seeds=seeds, inflator=inflator, trajopt_options=FAST_GCS, rng=3
    )
    if res.trajectory is None:
        pytest.skip(f"no trajectory to verify ({res.status.value}: {res.message})")
    if res.success:
        ok, why = oracle_free(oracle_world, res.trajectory, res.verification.step,
                              res.repair.patches if res.repair else ())
        assert ok, why
    else:
        assert res.status is PlanStatus.IN_COLLISION and res.message


def test_avoiding_inflator_regions_exclude_the_collisions():
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.iris.zo import IrisZoInflator, IrisZoOptions
    from gcsbridge.repair import AvoidingInflator

    pw = PointWorld([0, 0], [1, 1], [Box.from_bounds([0.45, 0.3], [0.55, 0.7])], resolution=0.02)
    domain = HPolyhedron.from_box([0, 0], [1, 1])
    avoid = np.array([[0.5, 0.5], [0.46, 0.65]])  # in collision
    iz = IrisZoInflator(pw, IrisZoOptions(epsilon=0.3, num_particles=30, max_iterations=1,
                                          max_iterations_separating_planes=2, relax_margin=True))
    wrapped = AvoidingInflator(iz, avoid, pw)
    assert wrapped.passes_avoid_points  # IRIS-ZO takes avoid_points itself
    out = wrapped.inflate(np.array([0.3, 0.5]), domain, rng=0)
    assert not np.any(out.region.contains(avoid)) and out.region.contains(np.array([0.3, 0.5]))
    # an inflator without avoid_points: its region is cut at them afterwards (a box region around the
    # obstacle)
    class BoxInflator:
        name = "box"

        def inflate(self, seed, domain, *, rng=None):
            return HPolyhedron.from_box([0, 0], [1, 1])

    wrapped = AvoidingInflator(BoxInflator(), avoid, pw)
    assert not wrapped.passes_avoid_points
    out = wrapped.inflate(np.array([0.3, 0.5]), domain, rng=0)
    assert not np.any(out.region.contains(avoid)) and out.region.contains(np.array([0.3, 0.5]))


@given(seed=st.integers(0, 2**32 - 1))
def test_repaired_trajectory_is_free_or_the_status_says_why(seed):
    rng = np.random.default_rng(seed)
    dim = int(rng.integers(2, 4))
    m = int(rng.integers(1, 4))
    lo = rng.uniform(0.15, 0.7, (m, dim))
    boxes = np.stack([lo, lo + rng.uniform(0.05, 0.25, (m, dim))], axis=1)
    world = BoxWorld(np.zeros(dim), np.ones(dim), boxes, resolution=0.02)
    start, goal = np.full(dim, 0.5), np.full(dim, 0.5)
    start[0], goal[0] = 0.05, 0.95
    start[1:] += rng.uniform(-0.4, 0.4, dim - 1)
    goal[1:] += rng.uniform(-0.4, 0.4, dim - 1)
    size0 = boxes[0, 1] - boxes[0, 0]  # the first box sits on the straight line, so most trajectories collide
    boxes[0, 0] = np.clip(start + rng.uniform(0.3, 0.7) * (goal - start) - size0 / 2, 0.12, None)
    boxes[0, 1] = boxes[0, 0] + size0
    world = BoxWorld(np.zeros(dim), np.ones(dim), boxes, resolution=0.02)
    if not world._are_free(np.vstack([start, goal])).all():
        return
    cut = float(rng.uniform(0.3, 0.7))  # two hand-made halves overlapping around x_0 = cut, poking into boxes
    regions = [HPolyhedron.from_box(np.zeros(dim), np.r_[cut + 0.1, np.ones(dim - 1)]),
               HPolyhedron.from_box(np.r_[cut - 0.1, np.zeros(dim - 1)], np.ones(dim))]
    G = RegionGraph(regions)
    before = graph_fingerprint(G)
    tr = solve_gcs_trajopt(regions, start, goal, options=FAST_GCS, rng=0)
    rep = repair_trajectory(G, world, tr.trajectory, start=start, goals=[goal], trajopt_options=FAST_GCS,
                            options=RepairOptions(max_rounds=2, max_seconds=10), rng=seed % 1000, trajopt=tr)
    assert graph_fingerprint(G) == before
    if rep.success:
        assert rep.verification.success
        ok, why = oracle_free(world, rep.trajectory, rep.verification.step, rep.patches)
        assert ok, why
        assert np.allclose(rep.trajectory.value(rep.trajectory.start_time), start)
        assert np.allclose(rep.trajectory.value(rep.trajectory.end_time), goal)
    else:
        assert rep.status is RepairStatus.FAILED and rep.message and not rep.verification.success


# ---------------------------------------------------------------------------------------------- bad input
class NoEdges:
    """A checker with are_free but no edges_free."""

    dim = 2
    lower = np.zeros(2)
    upper = np.ones(2)
    resolution = 0.02
    num_checks = 0

    def are_free(self, Q):
        return np.ones(len(np.atleast_2d(Q)), bool)

    def is_free(self, q):
        return True


def test_bad_input_checker_without_edges_free():
    world, regions, start, goal = poke_world(2)
    traj = Trajectory.from_polyline([start, goal], order=1)
    with pytest.raises(InvalidInputError, match="edges_free"):
        verify_trajectory(traj, NoEdges())
    with pytest.raises(InvalidInputError, match="edges_free"):
        repair_trajectory(RegionGraph(regions), NoEdges(), traj, start=start, goals=[goal])
    with pytest.raises(InvalidInputError, match="edges_free"):
        solve_gcs_trajopt(regions, start, goal, options=FAST_GCS, checker=NoEdges())
    with pytest.raises(InvalidInputError, match="edges_free"):
        plan(checker=NoEdges(), start=start, goal=goal, regions=regions, inflator="convex")


def test_bad_input_trajectory_outside_every_region_and_zero_budget():
    world, regions, start, goal = poke_world(2)
    traj = Trajectory.from_polyline([start, goal], order=1)
    elsewhere = RegionGraph([HPolyhedron.from_box([0, 0], [0.2, 1]), HPolyhedron.from_box([0.8, 0], [1, 1])])
    before = graph_fingerprint(elsewhere)
    rep = repair_trajectory(elsewhere, world, traj, start=start, goals=[goal], rng=0)
    assert "lie in no region" in rep.message and rep.success and rep.status is RepairStatus.FALLBACK
    assert oracle_free(world, rep.trajectory, rep.verification.step, rep.patches)[0]
    assert graph_fingerprint(elsewhere) == before
    rep = repair_trajectory(RegionGraph(regions), world, traj, start=start, goals=[goal],
                            options=RepairOptions(max_rounds=0, fallback=False))
    assert (
        rep.status is RepairStatus.FAILED and "budget is zero" in rep.message and not rep.verification.success
    )
    res = plan(checker=world, start=start, goal=goal, regions=regions, inflator="convex",
               trajopt_options=FAST_GCS, repair=RepairOptions(max_seconds=0, fallback=False))
    assert res.status is PlanStatus.IN_COLLISION and "budget is zero" in res.message
    with pytest.raises(InvalidInputError, match="max_rounds"):
        RepairOptions(max_rounds=-1)
    with pytest.raises(InvalidInputError, match="max_seconds"):
        RepairOptions(max_seconds=-1.0)
    with pytest.raises(InvalidInputError, match="repair"):
        plan(checker=world, start=start, goal=goal, regions=regions, inflator="convex", repair="yes")
    with pytest.raises(InvalidInputError, match="in collision"):
        repair_trajectory(RegionGraph(regions), world, traj, start=[0.5, 0.5], goals=[goal])


# ---------------------------------------------------------------------------------------------- bench safety
def test_bench_safety_toy_problem_and_resume(tmp_path):
    from gcsbridge.bench import harness
    from gcsbridge.bench.safety import problem_ids, run_safety_sweep

    pids = problem_ids(["toy"])
    assert len(pids) == 4 and all(p.startswith("toy:") for p in pids)
    assert len(problem_ids(["mbm"])) == 35
    s = run_safety_sweep(pids[1:2], out=tmp_path, progress=False)
    assert s["problems"] == 1 and s["success_colliding_sphere"] == []
    recs = [
        r for r in harness.read_results(tmp_path / harness.RESULTS_NAME).records if r.get("kind") == "result"
    ]
    (r,) = recs
    if r["success"]:
        assert r["sphere_after"]["colliding"] == 0 and r["final_verified"]
        assert s["fine_checked"] == 1 and r["sphere_after_fine"]["n"] > r["sphere_after"]["n"]
    assert (tmp_path / "safety.md").exists() and (tmp_path / "safety.json").exists()
    s2 = run_safety_sweep(pids[1:2], out=tmp_path, progress=False)  # resumed: nothing rerun
    assert repr(s2) == repr(s)  # (repr: nan fields compare equal)


def test_bench_safety_fine_recheck_finds_a_wall_thinner_than_the_verification_step():
    from gcsbridge.bench.safety import FINE_RECHECK_STEP, RECHECK_STEP, recheck
    from gcsbridge.collision.toys import Box, PointWorld

    # a wall 0.004 thick (between 1/1024 and 1/64) placed between two configurations 1/64 apart
    x0 = 0.5 + 0.3 * RECHECK_STEP
    world = PointWorld([0, 0], [1, 1], [Box.from_bounds([x0, 0.0], [x0 + 0.004, 1.0])], resolution=0.02)
    traj = Trajectory.from_polyline(np.array([[0.0, 0.5], [1.0, 0.5]]), 1, 1.0)
    coarse, fine = recheck(traj, world), recheck(traj, world, FINE_RECHECK_STEP)
    assert coarse["colliding"] == 0  # the coarse points straddle the wall
    assert fine["colliding"] >= 3 and fine["n"] >= 1024


def test_repair_reuses_the_callers_verification_and_gives_the_same_result():
    # plan() passes GCSTrajOpt's dense check: the repair must not check the trajectory again, and the result
    # must be the one it gets when it checks for itself (a check with another step is not reused)
    world, regions, start, goal = poke_world(2)
    tr = solve_gcs_trajopt(regions, start, goal, options=FAST_GCS, checker=world)
    kw = dict(start=start, goals=[goal], trajopt_options=FAST_GCS, trajopt=tr, rng=0)
    own = repair_trajectory(RegionGraph(regions), world, tr.trajectory, **kw)
    c0 = world.num_checks
    given = repair_trajectory(RegionGraph(regions), world, tr.trajectory, verification=tr.verification, **kw)
    c_given = world.num_checks - c0
    assert given.initial_verification is tr.verification
    assert given.status is own.status and len(given.planes) == len(own.planes)
    np.testing.assert_array_equal(given.trajectory.control_points, own.trajectory.control_points)
    c0 = world.num_checks
    repair_trajectory(RegionGraph(regions), world, tr.trajectory, **kw)
    c_own = world.num_checks - c0
    assert c_own == c_given + _checks_of_one_verification(world, tr.trajectory)  # one dense check saved
    coarse = repair_trajectory(RegionGraph(regions), world, tr.trajectory, verification=tr.verification,
                               options=RepairOptions(step=0.01), **kw)
    assert coarse.initial_verification is not tr.verification and coarse.initial_verification.step == 0.01


def _checks_of_one_verification(world, traj) -> int:
    c0 = world.num_checks
    verify_trajectory(traj, world)
    return world.num_checks - c0


def test_deprecated_ok_aliases_warn_and_agree():
    world, regions, start, goal = poke_world(2)
    traj = Trajectory.from_polyline([start, goal], order=1)
    v = verify_trajectory(traj, world)
    with pytest.warns(DeprecationWarning, match="success"):
        assert v.ok is v.success is False
    rep = repair_trajectory(RegionGraph(regions), world, traj, start=start, goals=[goal], rng=0,
                            options=RepairOptions(max_rounds=0, fallback=False))
    with pytest.warns(DeprecationWarning, match="success"):
        assert rep.ok is rep.success is False
