"""SphereRobotChecker: MotionBenchMaker flags, equality with a brute-force reference, semantics, bad input."""

from __future__ import annotations

import functools
import json
from importlib import resources

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.collision import SphereRobotChecker
from gcsbridge.errors import InvalidInputError
from gcsbridge.robots import load_robot
from gcsbridge.geometry import Obstacle

PANDA = load_robot("panda")
MBM = resources.files("gcsbridge.scenes").joinpath("data", "mbm_sample")
FAMILIES = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
            "table_under_pick"]


def mbm_problems(family):
    d = json.loads(MBM.joinpath(f"{family}.json").read_text())
    out = []
    for p in d["problems"]:
        obs = [Obstacle.from_dict(o) for o in p["obstacles"]]
        models = {o["vamp_model"] for o in p["obstacles"] if o["type"] == "cylinder"}
        assert len(models) <= 1
        out.append((p, obs, models.pop() if models else "capsule"))
    return out


# ------------------------------------------------------------------------------------------------------------
# an independent, slow reference: every sphere vs every obstacle and every enabled sphere pair, float64
# ------------------------------------------------------------------------------------------------------------
_REF_PAIRS: dict = {}


def reference_free(robot, obstacles, Q, cylinder_model="capsule", padding=0.0, self_collision=True):
    li, C, r = robot.spheres
    T = robot.fk(Q)[:, li]
    X = np.einsum("nsij,sj->nsi", T[:, :, :3, :3], C) + T[:, :, :3, 3]
    coll = np.zeros(len(Q), dtype=bool)
    for o in obstacles:
        loc = (X - o.center) @ o.rotation  # world -> obstacle frame
        kind = o.type if o.type != "cylinder" else cylinder_model
        if kind == "box":
            h = o.half_extents if o.type == "box" else np.array([o.radius, o.radius, o.length / 2])
            s, thr = (np.maximum(np.abs(loc) - h, 0) ** 2).sum(-1), r + padding
        elif kind == "sphere":
            s, thr = (loc**2).sum(-1), r + o.radius + padding
        elif kind == "capsule":
            z = np.clip(loc[..., 2], -o.length / 2, o.length / 2)
            s, thr = loc[..., 0] ** 2 + loc[..., 1] ** 2 + (loc[..., 2] - z) ** 2, r + o.radius + padding
        else:
            dr = np.maximum(np.hypot(loc[..., 0], loc[..., 1]) - o.radius, 0)
            dz = np.maximum(np.abs(loc[..., 2]) - o.length / 2, 0)
            s, thr = dr**2 + dz**2, r + padding
        coll |= np.any(s < thr**2, axis=1)
    if self_collision:
        if robot.name not in _REF_PAIRS:  # (the pair list is a pure function of the robot's files)
            _REF_PAIRS[robot.name] = robot.self_collision_sphere_pairs()
        P = _REF_PAIRS[robot.name]
        d = X[:, P[:, 0]] - X[:, P[:, 1]]
        coll |= np.any((d**2).sum(-1) < (r[P[:, 0]] + r[P[:, 1]] + padding) ** 2, axis=1)
    return ~coll


@pytest.mark.parametrize("family", FAMILIES)
def test_mbm_starts_and_goals_agree_with_file_flags(family):
    for p, obs, model in mbm_problems(family):
        for dtype in (np.float32, np.float64):
            ch = SphereRobotChecker(PANDA, obs, cylinder_model=model, dtype=dtype)
            assert ch.is_free(p["start"]) == p["start_valid"], (family, p["index"], "start")
            got = ch.are_free(np.array(p["goals"]))
            assert got.tolist() == list(p["goals_valid"]), (family, p["index"], "goals")


def test_mbm_goals_are_close_to_obstacles():
    """Not vacuous: a few cm of padding puts some goals in collision (they sit mm from obstacles)."""
    hit = 0
    for family in FAMILIES:
        for p, obs, model in mbm_problems(family):
            ch = SphereRobotChecker(PANDA, obs, cylinder_model=model, padding=0.03, self_collision=False)
            hit += int(not ch.are_free(np.array(p["goals"])).all())
    assert hit >= 20


@pytest.mark.parametrize("family", ["cage", "box", "bookshelf_thin", "table_under_pick"])
def test_equals_reference_on_random_configurations(family):
    p, obs, model = mbm_problems(family)[1]
    Q = PANDA.sample_uniform(1500, rng=11)
    ref = reference_free(PANDA, obs, Q, model)
    assert 0.05 < ref.mean() < 0.99  # both outcomes occur
    for dtype in (np.float32, np.float64):
        got = SphereRobotChecker(PANDA, obs, cylinder_model=model, dtype=dtype, chunk_size=333).are_free(Q)
        assert np.array_equal(got, ref), (family, dtype, int((got != ref).sum()))


@st.composite
def obstacle_lists(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    out = []
    for k in range(draw(st.integers(1, 6))):
        kind = ["box", "sphere", "capsule", "cylinder"][int(rng.integers(4))]
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        c = rng.uniform([-0.8, -0.8, -0.1], [0.8, 0.8, 1.1])
        if kind == "box":
            out.append(Obstacle("box", c, q, half_extents=rng.uniform(0.02, 0.3, 3)))
        elif kind == "sphere":
            out.append(Obstacle("sphere", c, q, radius=rng.uniform(0.02, 0.2)))
        else:
            out.append(Obstacle(kind, c, q, radius=rng.uniform(0.02, 0.15), length=rng.uniform(0.05, 0.6)))
    return out


@settings(deadline=None)
@given(obs=obstacle_lists(), seed=st.integers(0, 2**16),
       model=st.sampled_from(["capsule", "box", "cylinder"]),
       padding=st.sampled_from([0.0, 0.02]))
def test_random_obstacles_equal_reference(obs, seed, model, padding):
    Q = PANDA.sample_uniform(300, rng=seed)
    ref = reference_free(PANDA, obs, Q, model, padding)
    got = SphereRobotChecker(PANDA, obs, cylinder_model=model, padding=padding, dtype=np.float64).are_free(Q)
    assert np.array_equal(got, ref)


@settings(deadline=None)
@given(seed=st.integers(0, 2**16))
def test_padding_and_self_collision_monotone(seed):
    p, obs, model = mbm_problems("table_pick")[0]
    Q = PANDA.sample_uniform(400, rng=seed)
    f0 = SphereRobotChecker(PANDA, obs).are_free(Q)
    f1 = SphereRobotChecker(PANDA, obs, padding=0.02).are_free(Q)
    fs = SphereRobotChecker(PANDA, obs, self_collision=False).are_free(Q)
    assert not np.any(f1 & ~f0)  # more padding never frees a configuration
    assert not np.any(f0 & ~fs)  # dropping self-collision never adds a collision


def test_strict_contact_semantics():
    """A sphere obstacle at exactly r1 + r2 from a robot sphere is free; 1 um closer is not."""
    q = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
    ch0 = SphereRobotChecker(PANDA, [], dtype=np.float64)
    X, r = ch0.sphere_centers(q[None])
    k = int(np.argmax(X[0, :, 0]))  # the sphere farthest along +x
    for gap, free in ((1e-6, True), (-1e-6, False)):
        c = X[0, k] + np.array([r[k] + 0.05 + gap, 0, 0])
        ch = SphereRobotChecker(PANDA, [Obstacle("sphere", c, radius=0.05)], dtype=np.float64,
                                self_collision=False)
        assert ch.is_free(q) == free


def test_chunking_and_determinism():
    p, obs, model = mbm_problems("cage")[0]
    Q = PANDA.sample_uniform(500, rng=5)
    a = SphereRobotChecker(PANDA, obs, chunk_size=7).are_free(Q)
    b = SphereRobotChecker(PANDA, obs, chunk_size=4096).are_free(Q)
    assert np.array_equal(a, b)
    ch = SphereRobotChecker(PANDA, obs)
    assert np.array_equal(ch.are_free(Q), ch.are_free(Q))
    assert ch.num_checks == 1000


def test_protocol_kit():
    from gcsbridge.testing import check_collision_checker

    p, obs, model = mbm_problems("bookshelf_small")[0]
    check_collision_checker(SphereRobotChecker(PANDA, obs))


def test_base_pose_shifts_world():
    obs = [Obstacle("box", [0.5, 0.0, 0.5], half_extents=[0.05, 0.3, 0.5])]
    Q = PANDA.sample_uniform(300, rng=2)
    moved = SphereRobotChecker(PANDA, [Obstacle("box", [1.5, 2.0, 0.5], half_extents=[0.05, 0.3, 0.5])],
                               base_pose=[1.0, 2.0, 0.0])
    assert np.array_equal(SphereRobotChecker(PANDA, obs).are_free(Q), moved.are_free(Q))


def test_static_base_collision_makes_everything_collide():
    ch = SphereRobotChecker(PANDA, [Obstacle("sphere", [0, 0, 0.05], radius=0.01)])
    assert not ch.are_free(PANDA.sample_uniform(10, rng=0)).any()


def test_dual_iiwa_bimanual_neutral_free_and_fcl_agreement():
    from gcsbridge.bench.collision import bimanual_world
    from gcsbridge.collision.fcl_checker import FclChecker

    r = load_robot("dual_iiwa14")
    obs, filters = bimanual_world()
    ch = SphereRobotChecker(r, obs, ignored_obstacle_links=filters)
    neutral = np.tile([0, -0.2, 0, -1.2, 0, 1.6, 0], 2)
    assert ch.is_free(neutral)
    # without the scene's filters the base cylinders sink into the table top (z < 0)
    assert not SphereRobotChecker(r, obs).is_free(neutral)
    Q = r.sample_uniform(300, rng=4)
    a = SphereRobotChecker(r, obs, ignored_obstacle_links=filters, dtype=np.float64).are_free(Q)
    b = FclChecker(r, obs, ignored_obstacle_links=filters).are_free(Q)
    assert 0.1 < a.mean() < 0.9
    assert (a != b).sum() <= 1
    # single configurations (dense path, also for the gripper boxes and base cylinders) = batched chunks
    ch.dense_max = 48
    single = np.array([ch.is_free(q) for q in Q[:150]])
    ch.dense_max = 0
    assert np.array_equal(single, ch.are_free(Q[:150]))


def test_bad_input():
    with pytest.raises(InvalidInputError, match="cylinder_model"):
        SphereRobotChecker(PANDA, [], cylinder_model="cone")
    with pytest.raises(InvalidInputError, match="dtype"):
        SphereRobotChecker(PANDA, [], dtype=np.int32)
    with pytest.raises(InvalidInputError, match="type"):
        SphereRobotChecker(PANDA, [{"type": "cone", "center": [0, 0, 0]}])
    with pytest.raises(InvalidInputError, match="unit quaternion"):
        SphereRobotChecker(PANDA, [{"type": "box", "center": [0, 0, 0], "quat_wxyz": [1, 1, 0, 0],
                                    "half_extents": [1, 1, 1]}])
    ch = SphereRobotChecker(PANDA, [])
    with pytest.raises(InvalidInputError, match="columns"):
        ch.are_free(np.zeros((3, 6)))
    with pytest.raises(InvalidInputError, match="NaN"):
        ch.are_free(np.full((1, 7), np.nan))
    with pytest.raises(InvalidInputError, match="panda_joint4"):
        ch.is_free([0, 0, 0, 0.5, 0, 1, 0])
    assert SphereRobotChecker(PANDA, [], check_limits=False).are_free([[0, 0, 0, 0.5, 0, 1, 0]]).shape == (1,)
    with pytest.raises(InvalidInputError, match="no link"):
        SphereRobotChecker(PANDA, [], ignored_obstacle_links=[("a", "ghost")])


def test_ignored_obstacle_links_on_every_path():
    """Filters apply to single configurations (dense path) and batches alike."""
    q = np.array([0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.0])
    ch0 = SphereRobotChecker(PANDA, [])
    X, r = ch0.sphere_centers(q[None])
    hand = PANDA.link_index("panda_hand")
    li = np.concatenate([[b["root"]] * len(b["C"]) for b in ch0._bodies])
    k = int(np.flatnonzero(li == PANDA.link_index("panda_link7"))[0])
    box = Obstacle("box", X[0, k], half_extents=[0.01, 0.01, 0.01], name="peg")
    assert hand > 0
    links = ["panda_link7", "panda_hand", "panda_leftfinger", "panda_rightfinger"]
    full = SphereRobotChecker(PANDA, [box])
    filt = SphereRobotChecker(PANDA, [box], ignored_obstacle_links=[("peg", ln) for ln in links])
    Q = np.tile(q, (40, 1))
    assert not full.is_free(q) and not full.are_free(Q).any()
    assert filt.is_free(q) and filt.are_free(Q).all()


def test_pair_pruning_and_free_cells_are_exact_near_self_contact():
    """Configurations sampled near the joint-6/7 limits (where link 5 meets the hand) equal the brute
    force."""
    rng = np.random.default_rng(9)
    Q = PANDA.sample_uniform(3000, rng=rng)
    Q[:, 5] = rng.choice([PANDA.lower[5], PANDA.upper[5]], 3000) + rng.normal(0, 0.3, 3000)
    Q[:, 5] = np.clip(Q[:, 5], PANDA.lower[5], PANDA.upper[5])
    ref = reference_free(PANDA, [], Q)
    ch = SphereRobotChecker(PANDA, [])
    assert ch.num_self_sphere_pairs < 690  # provably-never-colliding pairs were removed
    assert 0.05 < ref.mean() < 0.99
    assert np.array_equal(ch.are_free(Q), ref)
    # outside the joint limits (check_limits=False) the free-cell table is not used
    Qo = Q[:200].copy()
    Qo[:, 5] = PANDA.upper[5] + 0.3
    ch2 = SphereRobotChecker(PANDA, [], check_limits=False)
    assert np.array_equal(ch2.are_free(Qo), reference_free(PANDA, [], Qo))


# ------------------------------------------------------------------------------------------------------------
# the small-batch path (_dense_free: fast FK, every sphere against every obstacle) equals the reference
# ------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("family", ["cage", "box", "bookshelf_thin", "table_pick"])
def test_small_batch_path_equals_reference(family):
    p, obs, model = mbm_problems(family)[2]
    Q = PANDA.sample_uniform(600, rng=21)
    ref = reference_free(PANDA, obs, Q, model)
    assert 0.05 < ref.mean() < 0.99
    for dtype in (np.float32, np.float64):
        ch = SphereRobotChecker(PANDA, obs, cylinder_model=model, dtype=dtype)
        assert ch._dense is not None
        single = np.array([ch.is_free(q) for q in Q[:200]])  # N = 1
        hundred = np.concatenate([ch.are_free(Q[i:i + 100]) for i in range(0, 600, 100)])  # N = 100
        assert np.array_equal(single, ref[:200]), (family, dtype)
        assert np.array_equal(hundred, ref), (family, dtype)
    assert ch.num_checks == 800


def test_small_batch_path_padding_and_obstacle_kinds():
    """Every obstacle kernel (box, sphere, capsule, cylinder as capsule/box/cylinder), with padding."""
    rng = np.random.default_rng(5)
    unit = lambda q: np.asarray(q, float) / np.linalg.norm(q)  # noqa: E731
    obs = [Obstacle("box", [0.5, 0.1, 0.5], unit([0.9, 0.1, 0.2, 0.3]), half_extents=[0.05, 0.1, 0.05]),
           Obstacle("sphere", [-0.4, 0.3, 0.6], radius=0.08),
           Obstacle("capsule", [0.2, -0.5, 0.3], unit([0.7, 0.7, 0.0, 0.0]), radius=0.04, length=0.3),
           Obstacle("cylinder", [-0.3, -0.4, 0.8], [0.5, 0.5, 0.5, 0.5], radius=0.05, length=0.3)]
    Q = PANDA.sample_uniform(400, rng=rng)
    for model in ("capsule", "box", "cylinder"):
        # with padding the adjacent links' spheres always touch
        for padding, selfc in ((0.0, True), (0.03, False)):
            ref = reference_free(PANDA, obs, Q, model, padding, self_collision=selfc)
            ch = SphereRobotChecker(PANDA, obs, cylinder_model=model, padding=padding, self_collision=selfc)
            got = np.concatenate([ch.are_free(Q[i:i + 50]) for i in range(0, 400, 50)])
            assert 0.05 < ref.mean() < 0.99
            assert np.array_equal(got, ref), (model, padding)


def test_small_batch_path_dual_arms_equal_chunked_path_and_fcl():
    from gcsbridge.bench.collision import bimanual_world
    from gcsbridge.collision.fcl_checker import FclChecker

    r = load_robot("dual_iiwa14")
    obs, filters = bimanual_world()
    Q = r.sample_uniform(400, rng=8)
    chunk = SphereRobotChecker(r, obs, ignored_obstacle_links=filters, dtype=np.float64)
    chunk.dense_max = 0
    ref = chunk.are_free(Q)
    ch = SphereRobotChecker(r, obs, ignored_obstacle_links=filters)
    single = np.array([ch.is_free(q) for q in Q[:150]])
    assert np.array_equal(single, ref[:150])
    assert np.array_equal(ch.are_free(Q), ref)  # one small batch (dense_max is 1024 with gripper boxes)
    assert (FclChecker(r, obs, ignored_obstacle_links=filters).are_free(Q[:200]) != ref[:200]).sum() <= 1
    rp = load_robot("dual_panda")
    Qp = rp.sample_uniform(300, rng=9)
    assert np.array_equal(SphereRobotChecker(rp, []).are_free(Qp), reference_free(rp, [], Qp))


@pytest.mark.parametrize("name", ["panda", "iiwa14", "dual_iiwa14", "dual_panda"])
def test_fast_fk_equals_fk(name):
    from gcsbridge.robots.model import as_pose

    r = load_robot(name)
    Q = r.sample_uniform(30, rng=3)
    base = as_pose(([0.1, -0.2, 0.3],
                    np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])))
    n = len(r.link_names)
    for links in (list(range(n)), [n - 1], [0, n // 2]):
        plan = r._fk_plan(links, base)
        ref = r.fk(Q, base_pose=base)[:, links]
        assert np.allclose(r._fk_fast(Q, plan), ref, atol=1e-12)
        assert np.allclose(r._fk_fast(Q[:1], plan), ref[:1], atol=1e-12)


def _random_box_pairs(K, seed, rot_a, rot_b):
    """``K`` random oriented box pairs ``(ca, Ra, ha, cb, Rb, hb)`` (centres, rotations, half extents), about
    half of them overlapping."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(seed)
    Ra = Rotation.random(K, random_state=rot_a).as_matrix()
    Rb = Rotation.random(K, random_state=rot_b).as_matrix()
    ca, cb = rng.normal(size=(K, 3)) * 0.4, rng.normal(size=(K, 3)) * 0.4
    ha, hb = rng.uniform(0.05, 0.4, (K, 3)), rng.uniform(0.05, 0.4, (K, 3))
    return ca, Ra, ha, cb, Rb, hb


def test_vectorized_separating_axis_test_equals_fcl():
    import fcl

    from gcsbridge.collision.kernels import sat_overlap

    K = 400
    ca, Ra, ha, cb, Rb, hb = _random_box_pairs(K, 2, 3, 4)
    got = sat_overlap(ca, Ra, ha, cb, Rb, hb)
    ref = np.array([fcl.collide(fcl.CollisionObject(fcl.Box(*(2 * ha[k])), fcl.Transform(Ra[k], ca[k])),
                                fcl.CollisionObject(fcl.Box(*(2 * hb[k])), fcl.Transform(Rb[k], cb[k])),
                                fcl.CollisionRequest(), fcl.CollisionResult()) > 0 for k in range(K)])
    assert 0.1 < ref.mean() < 0.9
    assert np.array_equal(got, ref)


# ------------------------------------------------------------------------------------------------------------
# the one-configuration path (_single_free: is_free and N = 1 batches) equals the reference, the small-batch
# and chunked paths, python-fcl and Drake, also on both sides of contact
# ------------------------------------------------------------------------------------------------------------
def _bisect_contact(free_fn, qa, qb, tol=1e-10):
    """Points ``(q_free, q_hit)`` within ``tol`` (segment parameter) of the boundary between ``qa`` (free by
    ``free_fn``) and ``qb`` (not free)."""
    lo, hi = 0.0, 1.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        if free_fn(qa + mid * (qb - qa)):
            lo = mid
        else:
            hi = mid
    return qa + lo * (qb - qa), qa + hi * (qb - qa)


def _contact_pairs(robot, ref, seed, n=40, k=6):
    """Up to ``k`` (free, colliding) pairs of nearby random configurations (by the oracle ``ref``)."""
    rng = np.random.default_rng(seed)
    Qa = robot.sample_uniform(n, rng=rng)
    Qb = np.clip(Qa + rng.normal(0, 0.4, Qa.shape), robot.lower, robot.upper)
    fa, fb = ref(Qa), ref(Qb)
    idx = np.flatnonzero(fa != fb)[:k]
    return [(Qa[i], Qb[i]) if fa[i] else (Qb[i], Qa[i]) for i in idx]


@settings(deadline=None)
@given(obs=obstacle_lists(), seed=st.integers(0, 2**16),
       model=st.sampled_from(["capsule", "box", "cylinder"]),
       padding=st.sampled_from([0.0, 0.02]))
def test_single_path_equals_reference_and_batches(obs, seed, model, padding):
    """Every obstacle kernel, cylinder model and padding: is_free (the one-configuration path) = the
    brute-force reference = the small-batch path = the chunked path, on random configurations and on both
    sides
    of contact points found by bisection with the reference."""
    ch = SphereRobotChecker(PANDA, obs, cylinder_model=model, padding=padding, dtype=np.float64)
    assert (ch._single is not None) != ch._always_colliding  # (an obstacle on the static base: all collide)
    ref = lambda Q: reference_free(PANDA, obs, np.atleast_2d(Q), model, padding)  # noqa: E731
    Q = PANDA.sample_uniform(60, rng=seed)
    pts = [Q]
    for qf, qh in _contact_pairs(PANDA, ref, seed, k=3):
        qf, qh = _bisect_contact(lambda q: bool(ref(q)[0]), qf, qh)
        pts.append(np.stack([qf, qh]))
    Q = np.concatenate(pts)
    expect = ref(Q)
    single = np.array([ch.is_free(q) for q in Q])
    ones = np.concatenate([ch.are_free(q[None]) for q in Q])  # N = 1 batches take the same path
    assert np.array_equal(single, expect)
    assert np.array_equal(ones, expect)
    assert np.array_equal(ch.are_free(Q), expect)  # small-batch path
    ch.dense_max = 0
    assert np.array_equal(ch.are_free(Q), expect)  # chunked path
    assert np.array_equal([ch.is_free(q) for q in Q], expect)  # dense_max = 0: is_free takes it too


@pytest.mark.parametrize("family", FAMILIES)
def test_single_path_equals_reference_in_every_scene_family(family):
    p, obs, model = mbm_problems(family)[3]
    Q = PANDA.sample_uniform(300, rng=17)
    ref = reference_free(PANDA, obs, Q, model)
    assert 0.05 < ref.mean() < 0.99
    ch = SphereRobotChecker(PANDA, obs, cylinder_model=model)
    assert np.array_equal([ch.is_free(q) for q in Q], ref)


@functools.lru_cache(maxsize=None)
def _dual_checkers():
    """(dual iiwa, its checker in the bimanual scene, its chunked float64 twin, dual Panda, its checker)."""
    from gcsbridge.bench.collision import bimanual_world

    r = load_robot("dual_iiwa14")
    obs, filters = bimanual_world()
    chunk = SphereRobotChecker(r, obs, ignored_obstacle_links=filters, dtype=np.float64)
    chunk.dense_max = 0
    rp = load_robot("dual_panda")
    ch = SphereRobotChecker(r, obs, ignored_obstacle_links=filters)
    return r, ch, chunk, rp, SphereRobotChecker(rp, [])


@settings(deadline=None)
@given(seed=st.integers(0, 2**16))
def test_single_path_dual_arms_near_contact(seed):
    """Dual iiwa with the WSG gripper boxes and base cylinders (the primitives' prefilters and exact tests of
    the one-configuration path): equal to the small-batch path on random configurations and within 1e-10
    (segment parameter) of its contacts, and to the chunked float64 path on the random ones. (The chunked path
    is no oracle this close to contact: its gripper-box vs base-cylinder pairs go to python-fcl as (cylinder,
    box), and fcl's box-cylinder answer depends on the argument order up to ~1e-5 m of penetration (measured);
    the small-batch and one-configuration paths call it as (box, cylinder).) Dual Panda (spheres only)
    against the brute-force reference, at contact too."""
    r, ch, chunk, rp, chp = _dual_checkers()
    assert ch._single is not None and ch._single["extras"]
    small = lambda Q: ch._dense_free(np.atleast_2d(Q))  # noqa: E731  (the path of batches of 2..1024)
    Q = [r.sample_uniform(60, rng=seed)]
    for qf, qh in _contact_pairs(r, small, seed, n=40, k=3):
        Q.append(np.stack(_bisect_contact(lambda q: bool(small(q)[0]), qf, qh)))
    Q = np.concatenate(Q)
    expect = small(Q)
    assert np.array_equal(expect[60:], np.tile([True, False], (len(Q) - 60) // 2))
    assert np.array_equal([ch.is_free(q) for q in Q], expect)
    assert np.array_equal(ch.are_free(Q), expect)
    assert np.array_equal(chunk.are_free(Q[:60]), expect[:60])
    ref = lambda Q: reference_free(rp, [], np.atleast_2d(Q))  # noqa: E731
    Qp = [rp.sample_uniform(40, rng=seed)]
    for qf, qh in _contact_pairs(rp, ref, seed, k=2):
        Qp.append(np.stack(_bisect_contact(lambda q: bool(ref(q)[0]), qf, qh)))
    Qp = np.concatenate(Qp)
    assert np.array_equal([chp.is_free(q) for q in Qp], ref(Qp))


def test_single_path_dual_arms_equal_fcl_and_exercise_every_exact_test():
    """python-fcl (an independent geometry library) on random dual-iiwa configurations; the exact tests behind
    the primitives' prefilters all run (separating axes against obstacle and robot boxes, point-primitive
    distances, the fcl fallback)."""
    from gcsbridge.bench.collision import bimanual_world
    from gcsbridge.collision.fcl_checker import FclChecker

    r = load_robot("dual_iiwa14")
    obs, filters = bimanual_world()
    ch = SphereRobotChecker(r, obs, ignored_obstacle_links=filters)
    kinds = set()
    orig = ch._single_extras_hit

    def spy(X, TT, env_idx, self_idx):
        T = ch._single
        kinds.update(T["env_desc"][i][0] for i in env_idx)
        kinds.update(T["self_desc"][k][0] for k in self_idx)
        return orig(X, TT, env_idx, self_idx)

    ch._single_extras_hit = spy
    Q = r.sample_uniform(1500, rng=12)
    single = np.array([ch.is_free(q) for q in Q])
    assert kinds == {"sat_env", "sat_rob", "point", "fcl"}
    assert 0.1 < single.mean() < 0.9
    chunk = SphereRobotChecker(r, obs, ignored_obstacle_links=filters, dtype=np.float64)
    chunk.dense_max = 0
    assert np.array_equal(single, chunk.are_free(Q))
    # fcl's own tolerances: the existing batch test allows one disagreement in 300 as well
    fcl = FclChecker(r, obs, ignored_obstacle_links=filters).are_free(Q[:300])
    assert (fcl != single[:300]).sum() <= 1


@pytest.mark.parametrize("scene", ["cage", "bimanual"])
def test_single_path_equals_drake(scene):
    """Drake's SceneGraphCollisionChecker on the same sphere model (skipped without pydrake)."""
    pytest.importorskip("pydrake")
    from gcsbridge.bench.collision import bimanual_world, mbm_problem
    from gcsbridge.iris.drake_adapter import build_drake_checker

    if scene == "bimanual":
        r = load_robot("dual_iiwa14")
        obs, filters = bimanual_world()
        ch = SphereRobotChecker(r, obs, ignored_obstacle_links=filters)
    else:
        r = PANDA
        obs, model = mbm_problem(scene)
        ch = SphereRobotChecker(r, obs, cylinder_model=model)
    dk = build_drake_checker(ch, edge_step_size=0.05)
    Q = r.sample_uniform(400, rng=6)
    ours = np.array([ch.is_free(q) for q in Q])
    drake = np.array([dk.CheckConfigCollisionFree(q) for q in Q])
    assert 0.1 < ours.mean() < 0.95
    assert np.array_equal(ours, drake)


def test_single_path_threads_pickle_and_copies():
    """Per-thread buffers: concurrent is_free calls from several threads give the sequential answers; a
    pickled or copied checker gets its own buffers."""
    import copy
    import pickle
    from concurrent.futures import ThreadPoolExecutor

    p, obs, model = mbm_problems("table_pick")[1]
    ch = SphereRobotChecker(PANDA, obs, cylinder_model=model)
    Q = PANDA.sample_uniform(400, rng=3)
    seq = [ch.is_free(q) for q in Q]
    with ThreadPoolExecutor(4) as ex:
        parts = list(ex.map(lambda k: [ch.is_free(q) for q in Q[k::4]], range(4)))
    par = np.empty(len(Q), dtype=bool)
    for k in range(4):
        par[k::4] = parts[k]
    assert np.array_equal(par, seq)
    assert 0.05 < np.mean(seq) < 0.99
    for other in (pickle.loads(pickle.dumps(ch)), copy.copy(ch), copy.deepcopy(ch)):
        assert other._tls is not ch._tls
        assert [other.is_free(q) for q in Q[:100]] == seq[:100]


@pytest.mark.parametrize("name", ["panda", "dual_iiwa14", "dual_panda"])
def test_single_path_kinematics_equal_fk(name):
    """The one-product kinematics of the one-configuration path (both buffer layouts) = RobotModel.fk."""
    from gcsbridge.robots.model import as_pose

    r = load_robot(name)
    quat = np.array([0.9, 0.1, -0.3, 0.2])
    base = as_pose(([0.1, -0.2, 0.3], quat / np.linalg.norm(quat)))
    ch = SphereRobotChecker(r, [], base_pose=base)
    plan = ch._dense["plan"]
    for blocked in (True, False):
        fk = SphereRobotChecker._single_fk_tables(plan, r.dim, blocked=blocked)
        for q in r.sample_uniform(5, rng=1):
            J = len(plan["cols"])
            buf = np.zeros(fk["buf"])
            buf[fk["loc"]] = np.concatenate([np.cos(q), np.sin(q), [1.0]]) @ fk["K"]
            view = lambda s: buf[s[0]:s[0] + int(np.prod(s[1]))].reshape(s[1])  # noqa: E731
            for f, a, b, c in fk["steps"]:
                view(c)[...] = f(view(a), view(b))
            T = view(fk["tt"]).reshape(J, 4, 4).transpose(0, 2, 1)  # pose of plan row k
            rows = np.arange(J) if plan["rows"] is None else plan["rows"]
            ref = r.fk(q[None], base_pose=base)[0][ch._fk_links]
            assert np.allclose(T[rows], ref, atol=1e-12), (name, blocked)


def test_sat_overlap_one_equals_sat_overlap():
    from gcsbridge.collision.kernels import sat_overlap, sat_overlap_one

    K = 3000
    ca, Ra, ha, cb, Rb, hb = _random_box_pairs(K, 8, 5, 6)
    ref = sat_overlap(ca, Ra, ha, cb, Rb, hb)
    got = [sat_overlap_one(ca[k].tolist(), Ra[k].tolist(), ha[k].tolist(), cb[k].tolist(), Rb[k].tolist(),
                           hb[k].tolist()) for k in range(K)]
    assert 0.1 < ref.mean() < 0.9
    assert np.array_equal(got, ref)
