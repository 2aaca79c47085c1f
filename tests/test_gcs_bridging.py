"""Tests of Algorithm 1 (gcs_bridging): invariants on random toy worlds, safety by construction, stopping
rules, determinism across executors, bad input, and inputs left unchanged by a failing worker."""

from __future__ import annotations

import dataclasses

import numpy as np
from _oracles import lp_chebyshev_radius
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _bridging_worlds import FailingInflator, TinyInflator, random_box_world, small_free_boxes
from gcsbridge.bridging import (
    BinaryInflationOptions,
    BridgingStatus,
    GcsBridgingOptions,
    InflationPool,
    LocalRRTCOptions,
    PairOutcome,
    ParallelInflationError,
    gcs_bridging,
)
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.errors import InvalidInputError
from gcsbridge.graph import RegionGraph
from gcsbridge.iris.convex import ConvexIrisOptions, ConvexObstacleIris
from gcsbridge.rrt import RRTConnectOptions
from gcsbridge.sets import HPolyhedron
from _shims import import_shim

FAST_RRT = LocalRRTCOptions(n_maxiter=2, n_restart=2,
                            rrt=RRTConnectOptions(max_iterations=400, max_seconds=5.0))
FAST = GcsBridgingOptions(local_rrtc=FAST_RRT, binary_inflation=BinaryInflationOptions(batch_size=2))
FINE = dataclasses.replace(FAST, binary_inflation=BinaryInflationOptions(batch_size=4, max_step=0.15))
IRIS2 = ConvexIrisOptions(max_iterations=2)  # two plane/ellipsoid rounds: exact regions, fast for tests


_lp_chebyshev_radius = lp_chebyshev_radius  # scipy oracle (tests/_oracles.py)


def _segment_hits_box(a, b, box, shrink=0.0):
    """Exact: whether the closed segment ``a -> b`` meets the (rotated) box with half extents reduced by
    ``shrink`` (slab clipping in the box frame)."""
    h = np.asarray(box.half_extents, float) - shrink
    if np.any(h < 0):
        return False
    ua = (np.asarray(a, float) - box.center) @ box.rotation
    ub = (np.asarray(b, float) - box.center) @ box.rotation
    d = ub - ua
    t0, t1 = 0.0, 1.0
    for l in range(len(h)):
        if abs(d[l]) < 1e-15:
            if abs(ua[l]) > h[l]:
                return False
            continue
        ta, tb = sorted(((-h[l] - ua[l]) / d[l], (h[l] - ua[l]) / d[l]))
        t0, t1 = max(t0, ta), min(t1, tb)
        if t0 > t1:
            return False
    return True


def _area_2d(A, b):
    """Exact area of the 2-D polytope ``{x : A x <= b}`` (scipy halfspace intersection + convex hull); 0 if
    thin."""
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    A, b = np.asarray(A, float), np.asarray(b, float)
    norms = np.linalg.norm(A, axis=1)
    out = linprog([0, 0, -1], A_ub=np.hstack([A, norms[:, None]]), b_ub=b,
                  bounds=[(None, None)] * 2 + [(None, 1e3)], method="highs")
    if out.status == 2 or out.x[-1] <= 1e-9:
        return 0.0
    hs = HalfspaceIntersection(np.hstack([A, -b[:, None]]), out.x[:2])
    return float(ConvexHull(hs.intersections).volume)


def _box_polytope(box):
    """``(A, b)`` of a Box written here from its centre, rotation and half extents."""
    R, c, h = box.rotation, box.center, box.half_extents
    return np.vstack([R.T, -R.T]), np.concatenate([h + R.T @ c, h - R.T @ c])


def _collision_fraction_2d(R, world):
    """Exact fraction of the area of the 2-D region ``R`` inside the world's (disjoint) box obstacles."""
    total = _area_2d(R.A, R.b)
    inside = sum(_area_2d(np.vstack([R.A, Ab[0]]), np.concatenate([R.b, Ab[1]]))
                 for Ab in (_box_polytope(O) for O in world.obstacles))
    return inside / total


def _check_invariants(res, regions_in, world, inflator_name, *, exact_obstacles=None,
                      max_collision_fraction=None):

    """The safety and consistency properties of the end of Section III, checked independently of the code."""
    n0 = len(regions_in)
    # the input regions come first, unchanged, in order
    assert res.regions[:n0] == tuple(regions_in)
    assert len(res.regions) == n0 + res.num_added
    # components never increase along the run
    counts = ([res.num_components_before] + [p.num_components for p in res.pair_log]
              + [res.num_components_after])
    assert all(b <= a for a, b in zip(counts[:-1], counts[1:]))
    assert res.num_components_after == res.graph.num_components
    # [O, R, I] and R + I + C are the sums of the per-pair log
    assert res.iterations.outer == len(res.pair_log)
    assert res.iterations.rrt == sum(p.num_rrt_calls for p in res.pair_log)
    assert res.iterations.inflation == sum(p.num_batches for p in res.pair_log)
    assert res.num_inflations == sum(p.num_inflations for p in res.pair_log)
    assert sum(res.times.as_tuple()) <= res.times.total + 1e-6
    # every committed region comes from the inflator with its certificate
    assert len(res.added_inflations) == res.num_added
    for R, inf in zip(res.added_regions, res.added_inflations):
        assert R is inf.region and inf.generator == inflator_name
    # every edge of the final graph is a real overlap (re-verified by scipy's LP here, not gcsbridge's)
    for i, j in res.graph.edges():
        Ri, Rj = res.graph.region(i), res.graph.region(j)
        assert _lp_chebyshev_radius(np.vstack([Ri.A, Rj.A]), np.concatenate([Ri.b, Rj.b])) >= -1e-9
    # each added region lies on a chain connecting the pair it was made for; failures commit nothing
    added_by_pairs = []
    for p in res.pair_log:
        if p.outcome is PairOutcome.BRIDGED:
            chain = p.inflation.chain
            assert chain[0] == p.pair[0] and chain[-1] == p.pair[1]
            for i, j in zip(chain[:-1], chain[1:]):
                Ri, Rj = res.graph.region(i), res.graph.region(j)
                assert _lp_chebyshev_radius(np.vstack([Ri.A, Rj.A]), np.concatenate([Ri.b, Rj.b])) >= -1e-9
            assert set(p.added_ids) <= set(chain) and len(p.added_ids) >= 1
            added_by_pairs.extend(p.added_ids)
            # the bridge path is collision-free, decided exactly: no segment meets an obstacle shrunk by just
            # over half the checking resolution (a dense check at that step cannot miss such a crossing)
            P = p.path
            assert all(isinstance(O, Box) for O in world.obstacles)
            for a, b in zip(P[:-1], P[1:]):
                assert not any(_segment_hits_box(a, b, O, shrink=0.51 * world.resolution)
                               for O in world.obstacles)
        else:
            assert p.added_ids == ()
    assert tuple(added_by_pairs) == res.added_ids
    # exact free space for the convex inflator: no added region overlaps an obstacle (beyond touching);
    # exact_obstacles are (A, b) pairs written by the test (_box_polytope), not gcsbridge's conversions
    if exact_obstacles is not None:
        for R in res.added_regions:
            for OA, Ob in exact_obstacles:
                assert _lp_chebyshev_radius(np.vstack([R.A, OA]), np.concatenate([R.b, Ob])) <= 1e-6
    # probabilistic inflators (IRIS-ZO): the exact fraction of each added region's area in collision
    if max_collision_fraction is not None:
        for R in res.added_regions:
            assert _collision_fraction_2d(R, world) <= max_collision_fraction
    # success means connected, checked on a graph rebuilt from scratch
    connected = res.status in (BridgingStatus.CONNECTED, BridgingStatus.ALREADY_CONNECTED)
    if connected and res.start_goal_connected is None:
        assert RegionGraph(res.regions).num_components == 1


# max_examples=12, below the profile's count: each example is a full GCS-Bridging run with convex IRIS plus
# the exact re-checks (about 1.2 s per example on a loaded 2-core machine, 48 s at the CI profile's 40)
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(seed=st.integers(0, 2**31), dim=st.sampled_from([2, 3]),
       strategy=st.sampled_from(["rrtc", "direct_line", "hybrid"]))
def test_random_toy_worlds_invariants(seed, dim, strategy):
    rng = np.random.default_rng(seed)
    world, seeds = random_box_world(rng, dim, num_boxes=3 if dim == 2 else 2, num_seeds=4)
    regions = small_free_boxes(world, seeds)
    inflator = ConvexObstacleIris.from_checker(world, IRIS2)
    start, goal = seeds[0], seeds[1]
    regions_copy = [HPolyhedron(R.A.copy(), R.b.copy()) for R in regions]
    res = gcs_bridging(regions, world, inflator, seeds=seeds, strategy=strategy, options=FAST,
                       executor="serial", rng=seed, start=start, goal=goal)
    assert [R == S for R, S in zip(regions, regions_copy)] == [True] * len(regions)  # inputs untouched
    _check_invariants(res, regions, world, "convex",
                      exact_obstacles=[_box_polytope(O) for O in world.obstacles])
    if res.success:
        G = RegionGraph(res.regions)
        si = G.regions_containing(start, tol=1e-6)
        gi = G.regions_containing(goal, tol=1e-6)
        assert any(G.connected(i, j) for i in si for j in gi)
    if res.status is BridgingStatus.NO_UNTRIED_PAIRS:
        assert res.num_components_after > 1 and len(res.failed_pairs) >= 1


def _three_islands():
    """An obstacle-free strip with three separated regions: A (start) and B (goal) close, C far away."""
    world = PointWorld([0.0, 0.0], [6.0, 1.0], [], resolution=0.01)
    regions = [HPolyhedron.from_box([0.0, 0.3], [0.4, 0.7]), HPolyhedron.from_box([1.0, 0.3], [1.4, 0.7]),
               HPolyhedron.from_box([5.6, 0.3], [6.0, 0.7])]
    seeds = [[0.2, 0.5], [1.2, 0.5], [5.8, 0.5]]
    return world, regions, seeds


def test_worked_example_connects_everything():
    world, regions, seeds = _three_islands()
    inflator = ConvexObstacleIris([], None)
    res = gcs_bridging(regions, world, inflator, seeds=seeds, strategy="direct_line", executor="serial",
                       rng=0)
    assert res.status is BridgingStatus.CONNECTED and res.success
    assert res.num_components_before == 3 and res.num_components_after == 1
    # obstacle-free: one inflation gives the whole domain, which overlaps all regions; two pairs bridged
    assert [p.outcome for p in res.pair_log] == [PairOutcome.BRIDGED]
    assert res.pair_log[0].pair == (0, 1) and res.pair_log[0].method == "direct_line"
    assert res.iterations.as_list() == [1, 0, 1]
    _check_invariants(res, regions, world, "convex")
    assert res.options["strategy"] == "direct_line" and "binary_inflation" in res.options


def test_stop_when_start_goal_connected():
    world, regions, seeds = _three_islands()
    # small regions: each bridge connects only its pair
    opts = dataclasses.replace(FINE, stop_when_start_goal_connected=True)
    from _bridging_worlds import RandomBoxInflator

    inflator = RandomBoxInflator(0.17, 0.22)
    dom = HPolyhedron.from_box(world.lower, world.upper)
    res = gcs_bridging(regions, world, inflator, seeds=seeds, strategy="rrtc", options=opts,
                       executor="serial", rng=0, start=[0.1, 0.5], goal=[1.3, 0.5], domain=dom)
    assert res.status is BridgingStatus.START_GOAL_CONNECTED and res.start_goal_connected and res.success
    assert res.num_components_after == 2 and res.iterations.outer == 1
    # without the option the run goes on to one component
    res2 = gcs_bridging(regions, world, inflator, seeds=seeds, strategy="rrtc", options=FINE,
                        executor="serial", rng=0, start=[0.1, 0.5], goal=[1.3, 0.5], domain=dom)
    assert res2.status is BridgingStatus.CONNECTED and res2.num_components_after == 1


def test_already_connected_and_budget_and_no_untried_pairs():
    world, regions, seeds = _three_islands()
    one = gcs_bridging(regions[:1], world, TinyInflator(), executor="serial")
    assert one.status is BridgingStatus.ALREADY_CONNECTED and one.iterations.as_list() == [0, 0, 0]
    # budget: one outer iteration only
    res = gcs_bridging(regions, world, TinyInflator(), seeds=seeds,
                       options=dataclasses.replace(FAST, max_iterations=1),
                       executor="serial", rng=0, domain=HPolyhedron.from_box(world.lower, world.upper))
    assert res.status is BridgingStatus.BUDGET_EXHAUSTED and res.iterations.outer == 1 and res.num_added == 0
    # tiny regions never chain: every pair fails, nothing is added
    res = gcs_bridging(regions, world, TinyInflator(), seeds=seeds, strategy="direct_line", options=FAST,
                       executor="serial", rng=0, domain=HPolyhedron.from_box(world.lower, world.upper))
    assert res.status is BridgingStatus.NO_UNTRIED_PAIRS
    assert set(res.failed_pairs) == {(0, 1), (0, 2), (1, 2)} and res.num_added == 0
    assert all(p.outcome is PairOutcome.INFLATION_FAILED for p in res.pair_log)


def test_skip_pairs_resume_a_stopped_run():
    """``skip_pairs`` (a resumed run's failed pairs) start in FailedPairs: never ranked, never tried; a run
    stopped after each pair and resumed with its failed pairs tries the pairs of one uninterrupted run."""
    world, regions, seeds = _three_islands()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    kw = dict(strategy="direct_line", executor="serial", rng=0, domain=dom)
    whole = gcs_bridging(regions, world, TinyInflator(), seeds=seeds, options=FAST, **kw)
    assert whole.status is BridgingStatus.NO_UNTRIED_PAIRS
    # every cross pair skipped: nothing to try
    none = gcs_bridging(regions, world, TinyInflator(), seeds=seeds, options=FAST,
                        skip_pairs=[(1, 0), (0, 2), (2, 1)], **kw)
    assert none.status is BridgingStatus.NO_UNTRIED_PAIRS and none.iterations.outer == 0
    assert set(none.failed_pairs) == {(0, 1), (0, 2), (1, 2)}
    # one pair per call, resumed with the pairs that failed so far
    failed, tried = [], []
    for _ in range(5):
        part = gcs_bridging(regions, world, TinyInflator(), seeds=seeds,
                            options=dataclasses.replace(FAST, max_iterations=1), skip_pairs=failed, **kw)
        tried += [p.pair for p in part.pair_log]
        failed = list(part.failed_pairs)
        if part.status is not BridgingStatus.BUDGET_EXHAUSTED:
            break
    assert part.status is BridgingStatus.NO_UNTRIED_PAIRS and len(tried) == len(set(tried)) == 3
    assert sorted(tried) == sorted(p.pair for p in whole.pair_log)
    for bad, match in (([(0, 0)], "two different"), ([(0, 7)], "two different"), ([(0,)], "pairs of region"),
                       (["ab"], "pairs of region")):
        with pytest.raises(InvalidInputError, match=match):
            gcs_bridging(regions, world, TinyInflator(), seeds=seeds, options=FAST, skip_pairs=bad, **kw)


def test_max_time_bounds_each_binary_inflation(monkeypatch):
    """BinaryInflation gets what is left of max_time as its max_seconds (it was checked only between pairs,
    so one pair's inflation could run far past the budget); without max_time it gets the options as given."""
    from gcsbridge.bridging import outer_loop

    seen = []
    real = outer_loop.binary_inflation

    def spy(*a, **kw):
        seen.append(kw["options"].max_seconds)
        return real(*a, **kw)

    monkeypatch.setattr(outer_loop, "binary_inflation", spy)
    world, regions, seeds = _three_islands()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    gcs_bridging(regions, world, TinyInflator(), seeds=seeds, strategy="direct_line", executor="serial",
                 rng=0, options=dataclasses.replace(FAST, max_time=1000.0), domain=dom)
    assert seen and all(0 < m <= 1000.0 for m in seen) and seen == sorted(seen, reverse=True)
    seen.clear()
    gcs_bridging(regions, world, TinyInflator(), seeds=seeds, strategy="direct_line", executor="serial",
                 rng=0, options=dataclasses.replace(FAST, max_time=None), domain=dom)
    assert seen and all(m is None for m in seen)


def test_one_loop_over_ranked_pairs_and_the_order_of_the_stop_rules():
    """The loop over L (Algorithm 1, lines 8-9 and 25): with tiny regions every pair fails, so the pairs are
    tried by distance, which the three boxes give exactly (A-B 0.6, B-C 4.2, A-C 5.2), whether L holds all
    of them or is ranked again one pair at a time (max_ranked_pairs=1); a budget spent by the last pair
    stops the run before L is ranked again."""
    world, regions, seeds = _three_islands()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    runs = {}
    for limit in (None, 1):
        events = []
        runs[limit] = gcs_bridging(regions, world, TinyInflator(), seeds=seeds, strategy="direct_line",
                                   options=dataclasses.replace(FAST, max_ranked_pairs=limit),
                                   executor="serial", rng=0, domain=dom, callback=events.append)
        res = runs[limit]
        assert [p.pair for p in res.pair_log] == [(0, 1), (1, 2), (0, 2)]
        assert [p.distance for p in res.pair_log] == pytest.approx([0.6, 4.2, 5.2])
        assert res.status is BridgingStatus.NO_UNTRIED_PAIRS and res.iterations.outer == 3
        ranked = [e.data for e in events if e.kind == "ranked"]
        assert ranked[-1] == []  # L came back empty: the loop ends
        assert [len(r) for r in ranked] == ([3, 0] if limit is None else [1, 1, 1, 0])
    assert runs[1].regions == runs[None].regions and runs[1].failed_pairs == runs[None].failed_pairs
    # the budget is spent by the third (last) pair: BUDGET_EXHAUSTED, although no untried pair is left either
    res = gcs_bridging(regions, world, TinyInflator(), seeds=seeds, strategy="direct_line",
                       options=dataclasses.replace(FAST, max_iterations=3), executor="serial", rng=0,
                       domain=dom)
    assert res.status is BridgingStatus.BUDGET_EXHAUSTED and len(res.failed_pairs) == 3


def test_interrupt_returns_the_map_committed_so_far():
    world, regions, seeds = _three_islands()
    from _bridging_worlds import RandomBoxInflator

    def stop_at_second_pair(event):
        if event.kind == "pair_start" and event.iteration == 2:
            raise KeyboardInterrupt

    args = (regions, world, RandomBoxInflator(0.17, 0.22))
    kw = dict(seeds=seeds, options=FINE, executor="serial", rng=7,
              domain=HPolyhedron.from_box(world.lower, world.upper))
    full = gcs_bridging(*args, **kw)
    assert full.pair_log[0].outcome is PairOutcome.BRIDGED and len(full.pair_log) >= 2
    with pytest.raises(KeyboardInterrupt):
        gcs_bridging(*args, callback=stop_at_second_pair, **kw)
    res = gcs_bridging(*args, callback=stop_at_second_pair, on_interrupt="return", **kw)
    assert res.status is BridgingStatus.INTERRUPTED
    assert len(res.pair_log) == 1 and res.added_ids == full.pair_log[0].added_ids  # first commit kept
    assert res.regions == full.regions[:len(regions) + len(res.added_ids)]
    with pytest.raises(InvalidInputError, match="on_interrupt"):
        gcs_bridging(*args, on_interrupt="ignore", **kw)


def test_walled_off_regions_fail_without_adding_regions():
    # a wall across the whole strip: no bridge exists
    world = PointWorld([0.0, 0.0], [2.0, 1.0], [Box.from_bounds([0.9, 0.0], [1.1, 1.0])], resolution=0.01)
    regions = [HPolyhedron.from_box([0.2, 0.3], [0.5, 0.7]), HPolyhedron.from_box([1.5, 0.3], [1.8, 0.7])]
    for strategy in ("direct_line", "hybrid"):
        res = gcs_bridging(regions, world, ConvexObstacleIris.from_checker(world, IRIS2), strategy=strategy,
                           options=FAST, executor="serial", rng=0)
        assert res.status is BridgingStatus.NO_UNTRIED_PAIRS and not res.success
        assert res.pair_log[0].outcome is PairOutcome.NO_PATH and res.num_added == 0


def test_callback_events_and_determinism():
    world, regions, seeds = _three_islands()
    events = []
    from _bridging_worlds import RandomBoxInflator

    inflator = RandomBoxInflator(0.17, 0.22)
    dom = HPolyhedron.from_box(world.lower, world.upper)
    res = gcs_bridging(regions, world, inflator, seeds=seeds, options=FINE, executor="serial", rng=7,
                       callback=events.append, domain=dom)
    kinds = [e.kind for e in events]
    assert kinds[0] == "start" and kinds[-1] == "finish" and "ranked" in kinds and "inflation_batch" in kinds
    assert kinds.count("pair_done") == res.iterations.outer
    # pair_done carries the map as committed after the attempt (a checkpoint can be written from it): the
    # last one is the result's map, and each holds the regions before it plus its own commits
    done = [e for e in events if e.kind == "pair_done"]
    assert all(e.graph is None for e in events if e.kind != "pair_done")
    assert done[-1].graph.ids() == res.graph.ids()
    assert all(np.array_equal(done[-1].graph.region(i).A, res.graph.region(i).A) for i in res.graph.ids())
    sizes = [len(e.graph) for e in done]
    added = np.cumsum([len(d.data.added_ids) for d in done])
    assert sizes == [len(regions) + int(n) for n in added]
    again = gcs_bridging(regions, world, inflator, seeds=seeds, options=FINE, executor="serial", rng=7,
                         domain=dom)
    assert again.regions == res.regions and again.added_ids == res.added_ids
    other = gcs_bridging(regions, world, inflator, seeds=seeds, options=FINE, executor="serial", rng=8,
                         domain=dom)
    assert other.regions != res.regions


def test_serial_and_process_executors_give_the_same_result():
    world, regions, seeds = _three_islands()
    from _bridging_worlds import RandomBoxInflator

    inflator = RandomBoxInflator(0.17, 0.22)
    dom = HPolyhedron.from_box(world.lower, world.upper)
    ref = gcs_bridging(regions, world, inflator, seeds=seeds, options=FINE, executor="serial", rng=3,
                       domain=dom)
    assert ref.success and ref.num_added >= 2
    with InflationPool(inflator, max_workers=2, mp_context="fork") as pool:  # fork: fast start in tests
        par = gcs_bridging(regions, world, inflator, seeds=seeds, options=FINE, executor=pool, rng=3,
                           domain=dom)
    assert par.regions == ref.regions and par.added_ids == ref.added_ids and par.status is ref.status
    assert par.iterations == ref.iterations


def test_iris_zo_regions_are_free_to_epsilon_by_exact_area():
    """IRIS-ZO's (epsilon, delta) claim for the regions bridging adds, decided by exact areas (scipy halfspace
    intersection of region and obstacle), not by sampling the region with IRIS-ZO's own sampler."""
    from gcsbridge.iris.zo import IrisZoInflator, IrisZoOptions

    world = PointWorld([0.0, 0.0], [2.0, 1.0], [Box.from_bounds([0.9, 0.0], [1.1, 0.6])], resolution=0.01)
    regions = [HPolyhedron.from_box([0.05, 0.3], [0.35, 0.7]), HPolyhedron.from_box([1.65, 0.3], [1.95, 0.7])]
    eps = 0.05
    inflator = IrisZoInflator(world, IrisZoOptions(epsilon=eps, max_iterations=2))
    res = gcs_bridging(regions, world, inflator, strategy="rrtc", options=FAST, executor="serial", rng=0,
                       start=[0.2, 0.5], goal=[1.8, 0.5])
    assert res.success and res.num_added >= 1
    _check_invariants(res, regions, world, "iris_zo", max_collision_fraction=eps)
    # the oracle separates: the world box is 6 % in collision (it would pass a 2-epsilon Monte Carlo
    # threshold)
    world_box = HPolyhedron.from_box(world.lower, world.upper)
    assert _collision_fraction_2d(world_box, world) == pytest.approx(0.06)


# ------------------------------------------------------------------------------------------ bad input
def test_bad_input_raises_clear_errors():
    world, regions, seeds = _three_islands()
    inf = TinyInflator()
    with pytest.raises(InvalidInputError, match="mixed dimension"):
        gcs_bridging(regions + [HPolyhedron.from_box([0, 0, 0], [1, 1, 1])], world, inf)
    world3 = PointWorld([0, 0, 0], [1, 1, 1], [])
    with pytest.raises(InvalidInputError, match="checker has dimension 3"):
        gcs_bridging(regions, world3, inf)
    with pytest.raises(InvalidInputError, match="start is not inside any region"):
        gcs_bridging(regions, world, inf, start=[3.0, 0.9], goal=[0.2, 0.5])
    with pytest.raises(InvalidInputError, match="goal is not inside any region"):
        gcs_bridging(regions, world, inf, start=[0.2, 0.5], goal=[3.0, 0.9])
    with pytest.raises(InvalidInputError, match="both start and goal"):
        gcs_bridging(regions, world, inf, start=[0.2, 0.5])
    with pytest.raises(InvalidInputError, match="needs start"):
        gcs_bridging(regions, world, inf, options=GcsBridgingOptions(stop_when_start_goal_connected=True))
    with pytest.raises(InvalidInputError, match="strategy"):
        gcs_bridging(regions, world, inf, strategy="prm")
    with pytest.raises(InvalidInputError, match="empty"):
        gcs_bridging([], world, inf)
    with pytest.raises(InvalidInputError, match="seeds"):
        gcs_bridging(regions, world, inf, seeds=seeds[:2])
    with pytest.raises(InvalidInputError, match="HPolyhedron"):
        gcs_bridging([regions[0], "box"], world, inf)
    for bad in (dict(max_iterations=0), dict(max_time=-1.0), dict(max_ranked_pairs=0), dict(local_rrtc=3)):
        with pytest.raises(InvalidInputError):
            GcsBridgingOptions(**bad)


@pytest.mark.parametrize("executor", ["serial", "process"])
def test_exception_in_worker_leaves_inputs_unchanged(executor):
    world, regions, seeds = _three_islands()
    graph = RegionGraph(regions, seeds)
    before = (graph.ids(), graph.edges(), [graph.region(i) for i in graph.ids()])
    copies = [HPolyhedron(R.A.copy(), R.b.copy()) for R in regions]
    bad = FailingInflator(fail_at=0)
    runner = InflationPool(bad, max_workers=2, mp_context="fork") if executor == "process" else "serial"
    try:
        with pytest.raises(ParallelInflationError, match="boom"):
            gcs_bridging(graph, world, bad, strategy="direct_line", options=FAST, executor=runner, rng=0,
                         domain=HPolyhedron.from_box(world.lower, world.upper))
    finally:
        if executor == "process":
            runner.shutdown()
    assert (graph.ids(), graph.edges(), [graph.region(i) for i in graph.ids()]) == before
    assert [R == S for R, S in zip(regions, copies)] == [True] * 3


# -------------------------------------------------------------------------------------- initial map protocol
def test_build_initial_map_protocol():
    from gcsbridge.bridging import build_initial_map
    from gcsbridge.errors import InCollisionError

    world = PointWorld([0.0, 0.0], [4.0, 2.0], [Box.from_bounds([1.0, 0.0], [1.4, 1.6]),
                                                 Box.from_bounds([2.6, 0.4], [3.0, 2.0])], resolution=0.01)
    inflator = ConvexObstacleIris.from_checker(world, IRIS2)
    start, goal = np.array([0.3, 0.3]), np.array([3.7, 1.7])
    m = build_initial_map(world, start, goal, inflator, num_random_seeds=3, rng=0)
    assert m.num_regions == 5 and m.start_id == 0 and m.goal_id == 1
    assert m.graph.region(0).contains(start) and m.graph.region(1).contains(goal)
    assert m.start_goal_connected == m.graph.connected(0, 1)
    seeds = np.array([m.graph.seed(i) for i in m.graph.ids()[2:]])
    assert bool(np.all(world.are_free(seeds)))
    assert not np.any(m.graph.region(0).contains(seeds)) and not np.any(m.graph.region(1).contains(seeds))
    assert m.num_samples >= 3 + m.num_rejected_collision + m.num_rejected_covered
    again = build_initial_map(world, start, goal, inflator=inflator, num_random_seeds=3, rng=0)
    assert again.regions == m.regions
    assert build_initial_map(world, start, goal, inflator, num_random_seeds=0, rng=0).num_regions == 2
    with pytest.raises(InCollisionError, match="start"):
        build_initial_map(world, [1.2, 0.5], goal, inflator, rng=0)
    with pytest.raises(InvalidInputError):
        build_initial_map(world, start, goal, None)
    with pytest.raises(InvalidInputError):
        build_initial_map(world, start, goal, inflator, num_random_seeds=-1)
    # the map feeds gcs_bridging directly (as a RegionGraph, which is copied, not modified)
    ids_before = m.graph.ids()
    res = gcs_bridging(m.graph, world, inflator, strategy="rrtc", options=dataclasses.replace(
        FAST, stop_when_start_goal_connected=True), executor="serial", rng=1, start=start, goal=goal)
    assert m.graph.ids() == ids_before
    if m.start_goal_connected:
        assert res.status is BridgingStatus.ALREADY_CONNECTED and res.success
    else:
        assert res.success == (res.status is BridgingStatus.START_GOAL_CONNECTED)


def test_example_bridging_2d(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "bridging_2d.py"
    spec = importlib.util.spec_from_file_location("bridging_2d_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.run()
    figures = mod.draw(tmp_path, out)
    assert len(figures) == 5 and all(p.exists() and p.stat().st_size > 0 for p in figures)
    world, seeds, regions, res, events = out
    assert res.status is BridgingStatus.CONNECTED and res.num_components_before == 5
    _check_invariants(res, regions, world, "convex",
                      exact_obstacles=[_box_polytope(O) for O in world.obstacles])


# ------------------------------------------------------------------------------------------ renamed module
def test_old_module_path_is_a_deprecated_callable_alias(monkeypatch):
    """``gcsbridge.bridging.gcs_bridging`` (the module) became ``outer_loop``: the old path warns, re-exports
    the names, and the package attribute ``gcsbridge.bridging.gcs_bridging`` still runs Algorithm 1."""
    import gcsbridge.bridging as pkg
    from gcsbridge.bridging import outer_loop

    old = import_shim(monkeypatch, "gcsbridge.bridging.gcs_bridging", outer_loop)
    assert old.gcs_bridging is outer_loop.gcs_bridging
    assert old.GcsBridgingResult is outer_loop.GcsBridgingResult
    assert set(old.__all__) == set(outer_loop.__all__)
    assert all(getattr(old, n) is getattr(outer_loop, n) for n in outer_loop.__all__)
    assert pkg.gcs_bridging is old and callable(pkg.gcs_bridging)  # Python bound the submodule on the package
    world, regions, _ = _three_islands()
    res = pkg.gcs_bridging(regions[:1], world, TinyInflator(), executor="serial")
    assert res.status is BridgingStatus.ALREADY_CONNECTED
