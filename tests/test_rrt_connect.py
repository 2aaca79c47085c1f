"""Tests of gcsbridge.rrt: RRT-Connect over a box, on exact 2-D/3-D box worlds."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from _rrtc_worlds import BoxWorld, box_worlds, wall_world
from gcsbridge.errors import InvalidInputError
from gcsbridge.rrt import (
    ExtendStatus,
    RRTConnectOptions,
    RRTStatus,
    _ArrayTree,
    extend_towards,
    path_length,
    rrt_connect,
    shortcut_path,
    subdivide_path,
)
from _shims import import_shim

# classic RRT-Connect
FAST = RRTConnectOptions(range=0.1, max_iterations=3000, max_seconds=60.0, batch_size=1)


def _assert_valid_path(res, q_start, q_goal, world, lower, upper, step):
    path = res.path
    assert path is not None and path.ndim == 2 and path.shape[0] >= 2
    np.testing.assert_array_equal(path[0], q_start)
    np.testing.assert_array_equal(path[-1], q_goal)
    assert np.all(path >= np.asarray(lower) - 1e-12) and np.all(path <= np.asarray(upper) + 1e-12)
    assert world.edges_free(path[:-1], path[1:], step).all()
    assert_exactly_free(world, path, step)


def assert_exactly_free(world, path, step):
    """Exact oracle (``BoxWorld.segment_free_exact``, slab clipping; not the planner's ``edges_free``): no
    segment of ``path`` meets a box shrunk by just over ``step / 2``. A dense check at ``step`` cannot miss
    such a crossing, so this holds for every correct planner and fails for one that reports a colliding edge
    free."""
    for a, b in zip(path[:-1], path[1:]):
        assert world.segment_free_exact(a, b, margin=-0.51 * step), (a, b)


def assert_edges_exactly_free(world, Qa, Qb, step):
    """:func:`assert_exactly_free` for a set of edges ``Qa[i] -> Qb[i]`` (tree edges)."""
    for a, b in zip(Qa, Qb):
        assert world.segment_free_exact(a, b, margin=-0.51 * step), (a, b)


# ------------------------------------------------------------------------------------------------- properties
@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_success_path_properties_and_statuses(data, seed):
    world, qs, qg = data
    res = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=FAST, rng=seed)
    # endpoints are free by construction, so only SUCCESS or BUDGET_EXHAUSTED may come back
    assert res.status in (RRTStatus.SUCCESS, RRTStatus.BUDGET_EXHAUSTED)
    assert (res.path is not None) == (res.status is RRTStatus.SUCCESS)
    if res.success:
        _assert_valid_path(res, qs, qg, world, world.lower, world.upper, world.resolution)
    assert res.stats.iterations <= FAST.max_iterations
    assert res.stats.nodes == (res.trees[0].nodes.shape[0], res.trees[1].nodes.shape[0])
    assert res.stats.checks > 0 and res.stats.seconds >= 0


@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_straight_free_segment_is_found_in_first_iteration(data, seed):
    world, qs, qg = data
    if not world.segment_free_exact(qs, qg):
        return
    res = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=FAST, rng=seed)
    assert res.status is RRTStatus.SUCCESS
    assert res.stats.iterations == 1
    _assert_valid_path(res, qs, qg, world, world.lower, world.upper, world.resolution)


@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_trees_are_valid_and_inside_the_box(data, seed):
    world, qs, qg = data
    lo = np.minimum(qs, qg) - 0.1
    hi = np.maximum(qs, qg) + 0.1
    opts = dataclasses.replace(FAST, max_iterations=200)
    res = rrt_connect(qs, qg, world, lower=lo, upper=hi, options=opts, rng=seed)
    for tree, root in zip(res.trees, (qs, qg)):
        np.testing.assert_array_equal(tree.nodes[0], root)
        assert tree.parents[0] == -1
        assert np.all(tree.parents[1:] < np.arange(1, len(tree.parents)))  # parents come first
        assert np.all(tree.parents[1:] >= 0)
        assert np.all(tree.nodes >= lo - 1e-12) and np.all(tree.nodes <= hi + 1e-12)
        Qa, Qb = tree.edges()
        if len(Qa):
            lengths = np.linalg.norm(Qb - Qa, axis=1)
            assert np.all(lengths <= opts.range + 1e-9)  # every edge is one step of at most `range`
            assert world.edges_free(Qa, Qb, world.resolution).all()
            assert_edges_exactly_free(world, Qa, Qb, world.resolution)
    if res.success:
        _assert_valid_path(res, qs, qg, world, lo, hi, world.resolution)


@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_same_seed_same_result(data, seed):
    world, qs, qg = data
    a = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=FAST, rng=seed)
    b = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=FAST, rng=seed)
    assert a.status is b.status
    assert a.stats.iterations == b.stats.iterations and a.stats.nodes == b.stats.nodes
    if a.success:
        np.testing.assert_array_equal(a.path, b.path)
    np.testing.assert_array_equal(a.trees[0].nodes, b.trees[0].nodes)


@given(box_worlds(), st.integers(0, 2**31 - 1))
def test_shortcut_keeps_trees_and_never_lengthens(data, seed):
    world, qs, qg = data
    raw = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper,
                      options=dataclasses.replace(FAST, shortcut=False), rng=seed)
    short = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=FAST, rng=seed)
    assert raw.status is short.status
    np.testing.assert_array_equal(raw.trees[0].nodes, short.trees[0].nodes)  # split streams
    if raw.success:
        assert path_length(short.path) <= path_length(raw.path) + 1e-9
        assert short.path.shape[0] <= raw.path.shape[0]
        assert raw.stats.shortcut_checks == 0


def test_random_shortcut_points_are_original_vertices():
    world = wall_world(gap=True)
    res = rrt_connect([0.1, 0.1], [0.9, 0.1], world, lower=world.lower, upper=world.upper,
                      options=dataclasses.replace(FAST, shortcut=False), rng=3)
    out = shortcut_path(res.path, world, iterations=100, resolution=0.01, rng=0)
    for p in out:
        assert np.any(np.all(res.path == p, axis=1))
    assert world.edges_free(out[:-1], out[1:], 0.01).all()
    assert_exactly_free(world, out, 0.01)


@given(st.integers(2, 5), st.integers(0, 2**31 - 1), st.integers(1, 400))
def test_kdtree_nearest_equals_brute_force(dim, seed, n):
    rng = np.random.default_rng(seed)
    pts = rng.uniform(-1, 1, size=(n, dim))
    brute = _ArrayTree(pts[0], 4, None)
    kd = _ArrayTree(pts[0], 4, 8)
    for i in range(1, n, 7):  # grow in chunks, querying as we go (exercises the rebuild + tail path)
        chunk = pts[i : i + 7]
        brute.add_chain(chunk, 0)
        kd.add_chain(chunk, 0)
        q = rng.uniform(-1, 1, dim)
        d_b = np.linalg.norm(brute.nodes[brute.nearest(q)] - q)
        d_k = np.linalg.norm(kd.nodes[kd.nearest(q)] - q)
        assert math.isclose(d_b, d_k, rel_tol=0, abs_tol=1e-12)


# ----------------------------------------------------------------------------------------------- worked cases
def test_wall_with_gap_is_solved_and_blocked_wall_is_budget_exhausted():
    world = wall_world(gap=True)
    res = rrt_connect([0.1, 0.1], [0.9, 0.1], world, lower=world.lower, upper=world.upper, options=FAST,
                      rng=0)
    assert res.status is RRTStatus.SUCCESS
    assert np.max(res.path[:, 1]) > 0.8  # it had to go over the wall
    blocked = wall_world(gap=False)
    opts = dataclasses.replace(FAST, max_iterations=300)
    res = rrt_connect([0.1, 0.1], [0.9, 0.1], blocked, lower=blocked.lower, upper=blocked.upper,
                      options=opts, rng=0)
    assert res.status is RRTStatus.BUDGET_EXHAUSTED and res.path is None
    assert res.stats.iterations == 300


def test_kdtree_on_large_trees_still_solves():
    world = wall_world(gap=True, dim=3)
    opts = RRTConnectOptions(range=0.05, kdtree_min_nodes=16, max_iterations=5000)
    res = rrt_connect([0.1] * 3, [0.9, 0.1, 0.1], world, lower=world.lower, upper=world.upper, options=opts,
                      rng=1)
    assert res.success
    assert world.edges_free(res.path[:-1], res.path[1:]).all()
    assert_exactly_free(world, res.path, world.resolution)


def test_time_budget():
    world = wall_world(gap=False)
    opts = RRTConnectOptions(range=0.01, max_iterations=10**9, max_seconds=0.05, connect_first=False)
    res = rrt_connect([0.1, 0.1], [0.9, 0.1], world, lower=world.lower, upper=world.upper, options=opts,
                      rng=0)
    assert res.status is RRTStatus.BUDGET_EXHAUSTED
    assert 0.05 <= res.stats.seconds < 2.0


@pytest.mark.parametrize(
    "qs, qg, expected",
    [
        ([0.5, 0.5], [0.9, 0.1], RRTStatus.START_IN_COLLISION),
        ([0.5, 0.5], [0.5, 0.2], RRTStatus.START_IN_COLLISION),  # both collide: start is checked first
        ([0.1, 0.1], [0.5, 0.2], RRTStatus.GOAL_IN_COLLISION),
    ],
)
def test_endpoint_statuses(qs, qg, expected):
    world = wall_world()
    res = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, rng=0)
    assert res.status is expected and res.path is None and res.stats.iterations == 0
    assert res.stats.checks == 2


def test_start_equals_goal():
    world = wall_world()
    res = rrt_connect([0.1, 0.1], [0.1, 0.1], world, lower=world.lower, upper=world.upper, rng=0)
    assert res.success and res.path.shape == (2, 2)


def test_extend_and_connect_share_one_step_function():
    world = BoxWorld([0, 0], [1, 1])
    tree = _ArrayTree(np.array([0.0, 0.0]), 4, None)
    st1, i = extend_towards(tree, np.array([1.0, 0.0]), world, step=0.25, resolution=0.01, max_steps=1)
    assert st1 is ExtendStatus.ADVANCED and tree.n == 2
    np.testing.assert_allclose(tree.nodes[i], [0.25, 0.0])
    st2, j = extend_towards(tree, np.array([1.0, 0.0]), world, step=0.25, resolution=0.01, max_steps=math.inf)
    assert st2 is ExtendStatus.REACHED and tree.n == 5
    np.testing.assert_array_equal(tree.nodes[j], [1.0, 0.0])
    # a wall at x in [0.6, 0.7]: CONNECT from (0, 0.5) stops before the wall, on a whole step
    wall = BoxWorld([0, 0], [1, 1], [[[0.6, 0.0], [0.7, 1.0]]])
    t2 = _ArrayTree(np.array([0.0, 0.5]), 4, None)
    st3, k = extend_towards(t2, np.array([1.0, 0.5]), wall, step=0.25, resolution=0.01, max_steps=math.inf)
    assert st3 is ExtendStatus.ADVANCED
    np.testing.assert_allclose(t2.nodes[k], [0.5, 0.5])
    t3 = _ArrayTree(np.array([0.55, 0.5]), 4, None)
    st4, _ = extend_towards(t3, np.array([1.0, 0.5]), wall, step=0.25, resolution=0.01, max_steps=1)
    assert st4 is ExtendStatus.TRAPPED and t3.n == 1


def test_subdivide_path():
    p = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.35]])
    s = subdivide_path(p, 0.3)
    assert np.all(np.linalg.norm(np.diff(s, axis=0), axis=1) <= 0.3 + 1e-12)
    np.testing.assert_array_equal(s[0], p[0])
    np.testing.assert_array_equal(s[-1], p[-1])
    assert math.isclose(path_length(s), path_length(p))
    with pytest.raises(InvalidInputError, match="max_spacing"):
        subdivide_path(p, 0.0)


# ------------------------------------------------------------------------------------------------ bad input
def test_bad_input():
    world = wall_world()
    lo, hi = world.lower, world.upper
    with pytest.raises(InvalidInputError, match="q_start"):
        rrt_connect([0.1, 0.1, 0.1], [0.9, 0.1], world, lower=lo, upper=hi)
    with pytest.raises(InvalidInputError, match="NaN"):
        rrt_connect([np.nan, 0.1], [0.9, 0.1], world, lower=lo, upper=hi)
    with pytest.raises(InvalidInputError, match="outside the box"):
        rrt_connect([1.5, 0.1], [0.9, 0.1], world, lower=lo, upper=hi)
    with pytest.raises(InvalidInputError, match="outside the box"):
        rrt_connect([0.1, 0.1], [0.9, 0.1], world, lower=[0.2, 0.0], upper=hi)
    with pytest.raises(InvalidInputError, match="lower > upper"):
        rrt_connect([0.1, 0.1], [0.9, 0.1], world, lower=[1, 1], upper=[0, 0])
    with pytest.raises(InvalidInputError, match="options"):
        rrt_connect([0.1, 0.1], [0.9, 0.1], world, lower=lo, upper=hi, options={"range": 0.1})


@pytest.mark.parametrize(
    "kw",
    [dict(range=0.0), dict(range=-1.0), dict(range=math.inf), dict(goal_bias=1.5), dict(max_iterations=0),
     dict(max_seconds=0.0), dict(resolution=0.0), dict(resolution=float("nan")), dict(shortcut_iterations=-1),
     dict(kdtree_min_nodes=0), dict(initial_capacity=1), dict(batch_size=0), dict(connect_chunk_steps=0)],
)
def test_bad_options(kw):
    with pytest.raises(InvalidInputError):
        RRTConnectOptions(**kw)


def test_options_are_frozen_and_keyword_only():
    o = RRTConnectOptions()
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.range = 1.0  # type: ignore[misc]
    with pytest.raises(TypeError):
        RRTConnectOptions(0.1)  # type: ignore[misc]


class _CountingCalls(BoxWorld):
    calls = 0

    def _are_free(self, Q):
        self.calls += 1
        return super()._are_free(Q)


@given(box_worlds(), st.integers(0, 2**31 - 1), st.integers(1, 4))
def test_fused_extend_connect_grows_the_same_trees_with_fewer_calls(data, seed, chunk):
    world, qs, qg = data
    w1 = _CountingCalls(world.lower, world.upper, np.stack([world.box_lo, world.box_hi], axis=1),
                        world.resolution)
    w2 = _CountingCalls(world.lower, world.upper, np.stack([world.box_lo, world.box_hi], axis=1),
                        world.resolution)
    opts = dataclasses.replace(FAST, max_iterations=300, connect_chunk_steps=chunk, shortcut=False)
    fused = rrt_connect(qs, qg, w1, lower=world.lower, upper=world.upper, options=opts, rng=seed)
    plain = rrt_connect(qs, qg, w2, lower=world.lower, upper=world.upper,
                        options=dataclasses.replace(opts, fuse_extend_connect=False), rng=seed)
    assert fused.status is plain.status and fused.stats.iterations == plain.stats.iterations
    for a, b in zip(fused.trees, plain.trees):
        np.testing.assert_array_equal(a.nodes, b.nodes)
        np.testing.assert_array_equal(a.parents, b.parents)
    if fused.success:
        np.testing.assert_array_equal(fused.path, plain.path)
    assert w1.calls <= w2.calls


@given(box_worlds(max_boxes=4), st.integers(0, 2**31 - 1))
def test_endpoint_statuses_exactly_when_they_apply(data, seed):
    world, _, _ = data
    rng = np.random.default_rng(seed)
    # endpoints anywhere (often inside a box)
    qs, qg = rng.uniform(0, 1, (2, world.dim))
    if world.box_lo.shape[0] and rng.random() < 0.5:
        qs = np.clip((world.box_lo[0] + world.box_hi[0]) / 2, 0, 1)  # a box centre collides
    opts = dataclasses.replace(FAST, max_iterations=50)
    res = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=opts, rng=seed)
    s_free, g_free = world.is_free(qs), world.is_free(qg)
    if not s_free:
        assert res.status is RRTStatus.START_IN_COLLISION
    elif not g_free:
        assert res.status is RRTStatus.GOAL_IN_COLLISION
    else:
        assert res.status in (RRTStatus.SUCCESS, RRTStatus.BUDGET_EXHAUSTED)
        assert (res.status is RRTStatus.BUDGET_EXHAUSTED) == (res.stats.iterations == 50 and res.path is None)


def test_bench_rrtc_smoke(tmp_path, monkeypatch):
    import argparse
    import json

    import gcsbridge.rrt as rc
    from gcsbridge.bench import rrtc
    from gcsbridge.scenes import load_mbm_problem, make_checker

    pytest.importorskip("fcl")
    paths = []
    real = rc.rrt_connect

    def spy(q0, q1, *a, **kw):  # record the planned path for an independent re-check
        res = real(q0, q1, *a, **kw)
        path = None if res.path is None else res.path.copy()
        paths.append((np.array(q0, float), np.array(q1, float), path))
        return res

    monkeypatch.setattr(rc, "rrt_connect", spy)
    parser = argparse.ArgumentParser()
    rrtc.add_arguments(parser)
    args = parser.parse_args(["--out", str(tmp_path), "--scenes", "table_pick", "--problems", "1",
                              "--planners", "gcsbridge", "--max-seconds", "5"])
    assert rrtc.run(args) == 0
    text = (tmp_path / "rrtc_summary.md").read_text()
    assert "| ALL | gcsbridge | 1 | 100% |" in text
    lines = (tmp_path / "rrtc_runs.jsonl").read_text().splitlines()
    assert len(lines) == 1
    rec = json.loads(lines[0])
    assert rec["success"] is True and rec["valid"] is True and rec["status"] == "success"
    assert rec["problem"] == "table_pick#0" and rec["planner"] == "gcsbridge"
    # the planned path, re-checked by python-fcl on the robot's spheres every 0.01 rad (the bench checks 0.05)
    assert len(paths) == 1 and paths[0][2] is not None
    q0, q1, P = paths[0]
    sc = load_mbm_problem("table_pick", 0)
    np.testing.assert_array_equal(P[0], sc.start)
    assert any(np.array_equal(P[-1], g) for g in np.atleast_2d(sc.goals))
    fcl_checker = make_checker(sc, backend="fcl")
    n = np.maximum(np.ceil(np.linalg.norm(np.diff(P, axis=0), axis=1) / 0.01).astype(int), 1)
    Q = np.vstack([a + np.linspace(0, 1, k + 1)[:, None] * (b - a) for a, b, k in zip(P[:-1], P[1:], n)])
    assert np.all(np.linalg.norm(np.diff(Q, axis=0), axis=1) <= 0.01 + 1e-12)
    assert fcl_checker.are_free(Q).all(), f"{int((~fcl_checker.are_free(Q)).sum())} of {len(Q)} in collision"


@given(box_worlds(), st.integers(0, 2**31 - 1), st.integers(2, 8))
def test_batched_rounds_give_valid_paths_and_are_deterministic(data, seed, m):
    world, qs, qg = data
    opts = dataclasses.replace(FAST, batch_size=m, max_iterations=2000)
    a = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=opts, rng=seed)
    b = rrt_connect(qs, qg, world, lower=world.lower, upper=world.upper, options=opts, rng=seed)
    assert a.status is b.status and a.stats.iterations == b.stats.iterations
    assert a.status in (RRTStatus.SUCCESS, RRTStatus.BUDGET_EXHAUSTED)
    assert a.stats.iterations <= opts.max_iterations
    if a.success:
        np.testing.assert_array_equal(a.path, b.path)
        _assert_valid_path(a, qs, qg, world, world.lower, world.upper, world.resolution)
    if world.segment_free_exact(qs, qg):  # connect_first: the first round targets the goal
        assert a.success and a.stats.iterations <= m
    for tree in a.trees:
        Qa, Qb = tree.edges()
        if len(Qa):
            assert world.edges_free(Qa, Qb, world.resolution).all()
            assert_edges_exactly_free(world, Qa, Qb, world.resolution)
            assert np.all(np.linalg.norm(Qb - Qa, axis=1) <= opts.range + 1e-9)


def test_batched_blocked_wall_exhausts_budget():
    blocked = wall_world(gap=False)
    opts = RRTConnectOptions(range=0.1, batch_size=8, max_iterations=203)
    res = rrt_connect([0.1, 0.1], [0.9, 0.1], blocked, lower=blocked.lower, upper=blocked.upper,
                      options=opts, rng=0)
    assert res.status is RRTStatus.BUDGET_EXHAUSTED and res.stats.iterations == 203


def test_option_errors_name_the_field_and_integral_values_are_ints():
    with pytest.raises(InvalidInputError,
                       match=r"^RRTConnectOptions\.max_iterations must be an int >= 1, got 2\.5$"):
        RRTConnectOptions(max_iterations=2.5)
    with pytest.raises(InvalidInputError, match=r"^RRTConnectOptions\.batch_size must be an int"):
        RRTConnectOptions(batch_size=True)  # a bool is not a count
    o = RRTConnectOptions(max_iterations=30.0, batch_size=2.0, max_seconds=math.inf)
    assert type(o.max_iterations) is int and o.max_iterations == 30 and type(o.batch_size) is int
    assert o.max_seconds == math.inf  # no time budget


# ------------------------------------------------------------------------------------------------ old path
def test_old_module_path_is_a_deprecated_shim(monkeypatch):
    """``gcsbridge.rrt_connect`` (renamed ``gcsbridge.rrt``) warns, re-exports, and stays callable."""
    import gcsbridge
    import gcsbridge.rrt as new

    shim = import_shim(monkeypatch, "gcsbridge.rrt_connect", new)
    assert gcsbridge.rrt_connect is shim and callable(gcsbridge.rrt_connect)
    world = wall_world(gap=True)
    kw = dict(lower=world.lower, upper=world.upper, options=FAST, rng=4)
    via_shim = gcsbridge.rrt_connect([0.1, 0.1], [0.9, 0.1], world, **kw)
    direct = new.rrt_connect([0.1, 0.1], [0.9, 0.1], world, **kw)
    assert via_shim.success and np.array_equal(via_shim.path, direct.path)
