"""Tests of Algorithm 3 (BinaryInflation, gcsbridge.bridging.inflation) and of parallel inflation
(gcsbridge.bridging.parallel)."""

from __future__ import annotations

import concurrent.futures

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from _bridging_worlds import (
    CollidingInflator,
    FailingInflator,
    RandomBoxInflator,
    RefusingInflator,
    TinyInflator,
)
from gcsbridge.bridging import (
    BinaryInflationOptions,
    BinaryInflationStatus,
    InflationPool,
    ParallelInflationError,
    binary_inflation,
    binary_midpoint_order,
    consecutive_batches,
    resample_path,
    resolve_executor,
)
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.errors import InvalidInputError
from gcsbridge.graph import RegionGraph
from gcsbridge.iris.convex import ConvexObstacleIris
from gcsbridge.overlap import intersection_chebyshev_radius, intersects
from gcsbridge.sets import HPolyhedron
from _shims import import_shim


# -------------------------------------------------------------------------------------- binary midpoint order
def _reference_order(m: int) -> list[int]:
    """Independent reference: keep the sorted list of emitted indices; the next one is the floor-midpoint of
    the widest gap between consecutive emitted indices (ties: leftmost)."""
    if m < 3:
        return []
    pts = [0, m - 1]
    out = []
    while True:
        gaps = [(pts[k + 1] - pts[k], -pts[k], k) for k in range(len(pts) - 1)]
        span, neg_u, k = max(gaps)
        if span < 2:
            return out
        u, v = pts[k], pts[k + 1]
        t = (u + v) // 2
        out.append(t)
        pts.insert(k + 1, t)


def test_binary_midpoint_order_worked_examples():
    assert binary_midpoint_order(0) == []
    assert binary_midpoint_order(2) == []
    assert binary_midpoint_order(3) == [1]
    assert binary_midpoint_order(5) == [2, 1, 3]
    # [0,8] -> 4; [0,4] -> 2; [4,8] -> 6; then the four spans of 2, left to right
    assert binary_midpoint_order(9) == [4, 2, 6, 1, 3, 5, 7]
    # [0,5] -> 2; [2,5] (span 3) -> 3; [0,2] -> 1; [3,5] -> 4
    assert binary_midpoint_order(6) == [2, 3, 1, 4]


@given(st.integers(min_value=0, max_value=300))
def test_binary_midpoint_order_is_a_permutation_in_widest_gap_order(m):
    order = binary_midpoint_order(m)
    assert sorted(order) == list(range(1, max(m - 1, 1)))  # interior indices only, each once; ends excluded
    assert order == _reference_order(m)
    if m >= 3:
        assert order[0] == (m - 1) // 2


def test_binary_midpoint_order_rejects_bad_input():
    for bad in (-1, 2.5, True, "3"):
        with pytest.raises((InvalidInputError, TypeError, ValueError)):
            binary_midpoint_order(bad)


@given(st.lists(st.integers(0, 100), max_size=40), st.integers(1, 10))
def test_consecutive_batches(order, b):
    batches = consecutive_batches(order, b)
    assert [k for batch in batches for k in batch] == order
    assert all(1 <= len(batch) <= b for batch in batches)
    assert all(len(batch) == b for batch in batches[:-1])
    with pytest.raises(InvalidInputError):
        consecutive_batches(order, 0)


@given(st.integers(0, 2**31), st.integers(2, 6), st.integers(1, 3),
       st.one_of(st.none(), st.floats(0.05, 1.0)),
       st.integers(3, 20))
def test_resample_path_keeps_vertices_and_spacing(seed, k, dim, max_step, min_points):
    rng = np.random.default_rng(seed)
    P = rng.uniform(-1, 1, (k, dim))
    Q = resample_path(P, max_step=max_step, min_num_points=min_points)
    assert Q.shape[1] == dim and Q.shape[0] >= min_points  # the docstring's guarantee (positive length)
    # the exact count, from the docstring's rule: ceil(L_i / h) pieces per segment, h lowered to L / (m - 1)
    # only when that would leave fewer than m points
    L = np.linalg.norm(np.diff(P, axis=0), axis=1)
    pieces = np.ones(k - 1, int) if max_step is None else np.maximum(1, np.ceil(L / max_step)).astype(int)
    if pieces.sum() + 1 < min_points:
        h = L.sum() / (min_points - 1) if max_step is None else min(max_step, L.sum() / (min_points - 1))
        pieces = np.maximum(1, np.ceil(L / h - 1e-12)).astype(int)
    assert Q.shape[0] == pieces.sum() + 1
    # every original vertex appears, in order
    idx = [int(np.flatnonzero(np.all(np.isclose(Q, p), axis=1))[0]) for p in P]
    assert idx == sorted(idx) and idx[0] == 0 and idx[-1] == Q.shape[0] - 1
    seg = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    if max_step is not None:
        assert np.all(seg <= max_step + 1e-9)
    # points between two vertices lie on that segment
    for a, b in zip(idx[:-1], idx[1:]):
        for q in Q[a + 1:b]:
            d1, d2 = np.linalg.norm(q - Q[a]), np.linalg.norm(Q[b] - q)
            assert abs(d1 + d2 - np.linalg.norm(Q[b] - Q[a])) < 1e-9


def test_options_are_validated():
    for bad in (dict(batch_size=0), dict(batch_size=1.5), dict(max_step=-1.0), dict(min_num_points=2),
                dict(max_inflations=0), dict(endpoint_tolerance=-1.0)):
        with pytest.raises(InvalidInputError):
            BinaryInflationOptions(**bad)
    with pytest.raises(TypeError):
        BinaryInflationOptions(8)  # keyword-only


# --------------------------------------------------------------------------------------- a worked 2-D example
def _corridor():
    """[0,4] x [0,1] with a wall below y = 0.6 at x in [1.8, 2.2]; regions at both ends, a path over the
    wall."""
    world = PointWorld([0.0, 0.0], [4.0, 1.0], [Box.from_bounds([1.8, 0.0], [2.2, 0.6])], resolution=0.01)
    R_a = HPolyhedron.from_box([0.0, 0.0], [0.5, 1.0])
    R_b = HPolyhedron.from_box([3.5, 0.0], [4.0, 1.0])
    graph = RegionGraph([R_a, R_b], [[0.25, 0.5], [3.75, 0.5]])
    path = np.array([[0.5, 0.5], [1.5, 0.8], [2.5, 0.8], [3.5, 0.5]])
    assert bool(np.all(world.edges_free(path[:-1], path[1:])))
    return world, graph, path


DOM = HPolyhedron.from_box([0.0, 0.0], [4.0, 1.0])


def test_binary_inflation_commits_exactly_the_chain_and_leaves_the_graph_unchanged():
    world, graph, path = _corridor()
    before = (graph.ids(), graph.edges(), graph.num_components)
    inflator = ConvexObstacleIris.from_checker(world)
    opts = BinaryInflationOptions(batch_size=4, min_num_points=9)
    res = binary_inflation(path, 0, 1, graph, inflator, domain=DOM, options=opts, executor="serial", rng=0)
    assert res.status is BinaryInflationStatus.CONNECTED and res.success
    assert (graph.ids(), graph.edges(), graph.num_components) == before  # input untouched
    G = res.graph
    assert G.connected(0, 1)
    assert set(G.ids()) == {0, 1} | set(res.committed_ids)
    # Eq. (10): a chain R_a <-> ... <-> R_b of pairwise overlapping regions, LP-verified again here
    assert res.chain[0] == 0 and res.chain[-1] == 1
    for i, j in zip(res.chain[:-1], res.chain[1:]):
        assert intersects(G.region(i), G.region(j))
    assert [i for i in res.chain if i not in (0, 1)] == list(res.committed_ids)
    # committed regions come from the inflator, with the certificate, grown at path points
    for r, i in zip(res.committed, res.committed_ids):
        assert G.region(i) is r.region and r.generator == "convex" and r.certificate is not None
        assert np.any(np.all(np.isclose(res.path, r.seed), axis=1))
    # the staged set contains the committed regions; the rest were discarded
    assert len(res.staged) >= len(res.committed)
    assert res.num_inflations == len(res.inflated_indices) <= len(res.order)
    assert res.num_batches == -(-res.num_inflations // 4)
    # every edge of the new graph is a real overlap
    for i, j in G.edges():
        assert intersects(G.region(i), G.region(j))
    # exact free space: no committed region overlaps the wall (beyond touching)
    wall = world.obstacle_polytopes()[0]
    for r in res.committed:
        assert intersection_chebyshev_radius(r.region, wall) <= 1e-6


def test_binary_inflation_failure_commits_nothing():
    world, graph, path = _corridor()
    res = binary_inflation(path, 0, 1, graph, TinyInflator(),
                           domain=HPolyhedron.from_box(world.lower, world.upper),
                           executor="serial", rng=1)
    assert res.status is BinaryInflationStatus.PATH_EXHAUSTED and not res.success
    assert res.graph is None and res.committed == () and res.chain == ()
    assert res.num_inflations == len(res.order) == res.path.shape[0] - 2
    assert graph.ids() == [0, 1]


def test_binary_inflation_budget_and_colliding_seeds():
    world, graph, path = _corridor()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    res = binary_inflation(path, 0, 1, graph, TinyInflator(), domain=dom,
                           options=BinaryInflationOptions(max_inflations=3, batch_size=2), executor="serial")
    assert res.status is BinaryInflationStatus.BUDGET_EXHAUSTED
    assert res.num_inflations == 3 and res.num_batches == 2
    # a time budget: checked after each batch, so max_seconds=0 inflates exactly one batch, commits nothing
    res = binary_inflation(path, 0, 1, graph, TinyInflator(), domain=dom,
                           options=BinaryInflationOptions(max_seconds=0.0, batch_size=2), executor="serial")
    assert res.status is BinaryInflationStatus.BUDGET_EXHAUSTED and not res.success
    assert res.num_batches == 1 and res.num_inflations == 2 and res.committed == ()
    with pytest.raises(InvalidInputError, match="max_seconds"):
        BinaryInflationOptions(max_seconds=-1.0)
    res = binary_inflation(path, 0, 1, graph, CollidingInflator(), domain=dom, executor="serial")
    assert res.status is BinaryInflationStatus.PATH_EXHAUSTED
    assert res.failed_indices == res.inflated_indices and res.staged == ()
    # other input errors of the inflator are skipped by default (recorded as failed points) ...
    res = binary_inflation(path, 0, 1, graph, RefusingInflator(), domain=dom, executor="serial")
    assert res.status is BinaryInflationStatus.PATH_EXHAUSTED and res.failed_indices == res.inflated_indices
    assert graph.ids() == [0, 1]
    # ... and fatal when skip_invalid_seeds=False
    with pytest.raises(ParallelInflationError, match="configuration_space_margin"):
        binary_inflation(path, 0, 1, graph, RefusingInflator(), domain=dom, executor="serial",
                         options=BinaryInflationOptions(skip_invalid_seeds=False))


def test_skip_covered_points():
    world, graph, path = _corridor()
    inflator = ConvexObstacleIris.from_checker(world)
    # a path whose first interior points lie inside R_a
    P = np.vstack([[0.1, 0.5], [0.3, 0.5], [0.45, 0.5], path[1:]])
    res = binary_inflation(P, 0, 1, graph, inflator, domain=DOM,
                           options=BinaryInflationOptions(skip_covered_points=True, max_step_fraction=None),
                           executor="serial")  # the path's own points (no resampling)
    assert res.success
    for k in res.skipped_indices:
        assert graph.region(0).contains(res.path[k]) or any(
            r.region.contains(res.path[k]) for r in res.staged)
    assert not set(res.skipped_indices) & set(res.inflated_indices)
    assert len(res.skipped_indices) >= 1


def test_binary_inflation_bad_input():
    world, graph, path = _corridor()
    inflator = ConvexObstacleIris.from_checker(world)
    with pytest.raises(InvalidInputError, match="R_a"):
        binary_inflation(path[::-1], 0, 1, graph, inflator, domain=DOM, executor="serial")
    with pytest.raises(InvalidInputError):
        binary_inflation(path[:, :1], 0, 1, graph, inflator, domain=DOM, executor="serial")
    with pytest.raises(InvalidInputError, match="not a region id"):
        binary_inflation(path, 0, 7, graph, inflator, domain=DOM, executor="serial")
    with pytest.raises(InvalidInputError, match="domain"):
        binary_inflation(path, 0, 1, graph, TinyInflator(), executor="serial")  # no checker, no domain
    with pytest.raises(InvalidInputError, match="executor"):
        binary_inflation(path, 0, 1, graph, inflator, domain=DOM, executor="threads")
    # an HPolyhedron of the graph is accepted in place of its id
    res = binary_inflation(path, graph.region(0), graph.region(1), graph, inflator, domain=DOM,
                           executor="serial")
    assert res.success


def test_already_connected_pair_inflates_nothing():
    R = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    S = HPolyhedron.from_box([0.5, 0.0], [2.0, 1.0])
    graph = RegionGraph([R, S])
    res = binary_inflation([[0.2, 0.5], [1.5, 0.5]], 0, 1, graph, TinyInflator(),
                           domain=HPolyhedron.from_box([0, 0], [2, 1]), executor="serial")
    assert res.status is BinaryInflationStatus.ALREADY_CONNECTED and res.num_inflations == 0


# ------------------------------------------------------------------------------------------ executors
def _free_world_case():
    world = PointWorld([0.0, 0.0], [3.0, 1.0], [], resolution=0.01)
    graph = RegionGraph([HPolyhedron.from_box([0, 0], [0.2, 1]), HPolyhedron.from_box([2.8, 0], [3, 1])])
    path = np.array([[0.2, 0.5], [2.8, 0.5]])
    return world, graph, path


def _signature(res):
    return [(r.region.A.tobytes(), r.region.b.tobytes()) for r in res.staged], res.committed_ids, res.status


def test_same_regions_whatever_the_executor_and_batch_size():
    world, graph, path = _free_world_case()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    inflator = RandomBoxInflator()
    opts = BinaryInflationOptions(batch_size=3, min_num_points=17)
    ref = binary_inflation(path, 0, 1, graph, inflator, domain=dom, options=opts, executor="serial", rng=42)
    assert ref.success
    with concurrent.futures.ThreadPoolExecutor(2) as ex:
        thr = binary_inflation(path, 0, 1, graph, inflator, domain=dom, options=opts, executor=ex, rng=42)
    assert _signature(thr) == _signature(ref)
    # the stream of a path point does not depend on the batch it is in
    one = binary_inflation(path, 0, 1, graph, inflator, domain=dom,
                           options=BinaryInflationOptions(batch_size=1, min_num_points=17),
                           executor="serial", rng=42)
    n = min(len(one.staged), len(ref.staged))
    assert _signature(one)[0][:n] == _signature(ref)[0][:n]
    other = binary_inflation(path, 0, 1, graph, inflator, domain=dom, options=opts, executor="serial", rng=43)
    assert _signature(other)[0] != _signature(ref)[0]


def test_process_pool_matches_serial_and_worker_errors_propagate():
    world, graph, path = _free_world_case()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    inflator = RandomBoxInflator()
    opts = BinaryInflationOptions(batch_size=4, min_num_points=17)
    ref = binary_inflation(path, 0, 1, graph, inflator, domain=dom, options=opts, executor="serial", rng=5)
    with InflationPool(inflator, max_workers=2) as pool:
        assert not pool.started
        par = binary_inflation(path, 0, 1, graph, inflator, domain=dom, options=opts, executor=pool, rng=5)
        assert pool.started
    assert _signature(par) == _signature(ref)
    # a worker exception is re-raised, chained, naming the task; the graph is unchanged
    bad = FailingInflator(fail_at=0)
    before = (graph.ids(), graph.edges())
    with InflationPool(bad, max_workers=2, mp_context="fork") as pool:
        with pytest.raises(ParallelInflationError, match="boom") as info:
            binary_inflation(path, 0, 1, graph, bad, domain=dom, options=opts, executor=pool, rng=5)
    assert "inflation task" in str(info.value) and isinstance(info.value.__cause__, RuntimeError)
    assert (graph.ids(), graph.edges()) == before
    with pytest.raises(InvalidInputError, match="different inflator"):
        binary_inflation(path, 0, 1, graph, inflator, domain=dom, executor=InflationPool(bad))


def test_serial_error_propagates_after_some_successes():
    world, graph, path = _free_world_case()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    with pytest.raises(ParallelInflationError, match="boom"):
        binary_inflation(path, 0, 1, graph, FailingInflator(fail_at=3), domain=dom, executor="serial")
    assert graph.ids() == [0, 1] and graph.num_components == 2


def test_resolve_executor():
    inf = TinyInflator()
    runner, owned = resolve_executor(None, inf)
    assert isinstance(runner, InflationPool) and owned and not runner.started
    assert resolve_executor("serial", inf) == ("serial", False)
    with concurrent.futures.ThreadPoolExecutor(1) as ex:
        assert resolve_executor(ex, inf) == (ex, False)
    with pytest.raises(InvalidInputError):
        resolve_executor(3, inf)
    with pytest.raises(InvalidInputError):
        InflationPool(inf, max_workers=0)


def test_max_step_fraction_sets_the_spacing_of_inflation_points():
    world, graph, path = _corridor()
    inflator = ConvexObstacleIris.from_checker(world)
    lo, hi = DOM.bounding_box()
    L = np.linalg.norm(np.diff(path, axis=0), axis=1)  # 1.044, 1.0, 1.044; the domain diagonal is sqrt(17)
    for frac in (0.02, 0.05):
        res = binary_inflation(path, 0, 1, graph, inflator, domain=DOM,
                               options=BinaryInflationOptions(max_step_fraction=frac), executor="serial")
        steps = np.linalg.norm(np.diff(res.path, axis=0), axis=1)
        h = frac * np.linalg.norm(hi - lo)
        assert steps.max() <= h + 1e-12
        assert res.path.shape[0] == 1 + int(np.sum(np.ceil(L / h)))  # exactly that spacing, not a finer one
    explicit = binary_inflation(path, 0, 1, graph, inflator, domain=DOM,
                                options=BinaryInflationOptions(max_step=0.3, max_step_fraction=0.01),
                                executor="serial")
    steps = np.linalg.norm(np.diff(explicit.path, axis=0), axis=1)
    # max_step wins: 4 + 4 + 4 pieces of 0.261, 0.25, 0.261 (the fraction would give 0.041 and 77 points)
    assert steps.max() <= 0.3 + 1e-12 and steps.min() >= 0.25 - 1e-12
    assert explicit.path.shape[0] == 1 + int(np.sum(np.ceil(L / 0.3))) == 13
    for bad in (0.0, -0.1, 2.0, float("nan")):
        with pytest.raises(InvalidInputError, match="max_step_fraction"):
            BinaryInflationOptions(max_step_fraction=bad)


# ------------------------------------------------------------------------------------------ deprecations
def test_connected_is_a_deprecated_alias_of_success():
    world, graph, path = _corridor()
    res = binary_inflation(path, 0, 1, graph, ConvexObstacleIris.from_checker(world), domain=DOM,
                           options=BinaryInflationOptions(batch_size=4), executor="serial", rng=0)
    assert res.success
    with pytest.warns(DeprecationWarning, match=r"BinaryInflationResult\.connected is deprecated"):
        assert res.connected is True


def test_old_module_path_is_a_deprecated_shim(monkeypatch):
    """``gcsbridge.bridging.binary_inflation`` (renamed ``inflation``) warns, re-exports, stays callable."""
    import gcsbridge.bridging as pkg
    from gcsbridge.bridging import inflation

    shim = import_shim(monkeypatch, "gcsbridge.bridging.binary_inflation", inflation)
    assert pkg.binary_inflation is shim and callable(pkg.binary_inflation)
    world, graph, path = _corridor()
    kw = dict(domain=DOM, options=BinaryInflationOptions(batch_size=4), executor="serial", rng=0)
    via_shim = pkg.binary_inflation(path, 0, 1, graph, ConvexObstacleIris.from_checker(world), **kw)
    direct = inflation.binary_inflation(path, 0, 1, graph, ConvexObstacleIris.from_checker(world), **kw)
    assert via_shim.success and via_shim.committed_ids == direct.committed_ids
    for r, s in zip(via_shim.regions, direct.regions):
        assert np.array_equal(r.A, s.A) and np.array_equal(r.b, s.b)
