"""GCS trajectory optimization: known answers, brute force over simple paths, properties, errors (issue 7)."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import cvxpy as cp
import networkx as nx
import numpy as np
import pytest
import scipy.optimize
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.errors import InvalidInputError, UnboundedSetError
from gcsbridge.gcs import (
    SOURCE,
    TARGET,
    GcsTrajectoryOptimizer,
    GcsTrajoptOptions,
    GcsTrajoptStatus,
    mixed_integer_solvers,
    preprocess_edges,
    sample_paths,
    simple_env_2d,
    solve_convex_restrictions,
    solve_gcs_trajopt,
)
from gcsbridge.gcs.fixtures import SIMPLE_ENV_2D_REFERENCE, synthetic_region_chain
from gcsbridge.gcs.rounding import cheapest_relaxed_path, max_flow_path
from gcsbridge.sets import HPolyhedron

REF_PATH = SIMPLE_ENV_2D_REFERENCE["region_path"]
CONIC_SOLVERS = [s for s in ("CLARABEL", "SCS", "ECOS") if s in cp.installed_solvers()]
# looser tolerances for first-order solvers
SOLVER_OPTIONS = {"SCS": {"eps_abs": 1e-7, "eps_rel": 1e-7, "max_iters": 200000}}
SOLVER_RTOL = {"CLARABEL": 1e-6, "ECOS": 1e-5, "SCS": 1e-3}


# ------------------------------------------------------------------ fixtures
def ring():
    """Five boxes around a hole: start in R0, goal in R2 and R4; two homotopy classes of different cost."""
    boxes = [([0, 0], [1, 1]), ([0.8, 0], [4, 1]), ([3, 0], [4, 4]), ([0, 0.8], [1, 4]), ([0, 3], [4, 4])]
    regions = [HPolyhedron.from_box(lo, hi) for lo, hi in boxes]
    return regions, np.array([0.5, 0.5]), np.array([3.5, 3.2])


def overlap_graph_by_linprog(regions):
    """Region graph from scipy's LP feasibility test (independent of gcsbridge.overlap): R_i ∩ R_j ≠ ∅."""
    G = nx.Graph()
    G.add_nodes_from(range(len(regions)))
    for i in range(len(regions)):
        for j in range(i + 1, len(regions)):
            A = np.vstack([regions[i].A, regions[j].A])
            b = np.concatenate([regions[i].b, regions[j].b])
            res = scipy.optimize.linprog(np.zeros(A.shape[1]), A_ub=A, b_ub=b + 1e-9,
                                         bounds=[(None, None)] * A.shape[1],
                                         method="highs")
            if res.status == 0:
                G.add_edge(i, j)
    return G


def independent_path_cost(regions, path, q_s, q_g, opts):
    """The trajectory program on a FIXED region sequence, written here from the paper's Eq. (5) and Drake's
    cost definitions without any gcsbridge code: one Bézier segment of order N per region (control points P_j,
    duration h_j), control points in their region, h_min <= h_j <= h_max, velocity bounds lb h <= N (p_{k+1} -
    p_k) <= ub h, position continuity and continuity of the path derivatives r^(d) (d <= continuity_order),
    cost a sum ||Δp|| + b sum h + w sum ||Δp||^2. Returns the optimal cost (inf if infeasible)."""
    N, n = opts.order, len(q_s)
    P = [cp.Variable((N + 1, n)) for _ in path]
    h = cp.Variable(len(path))
    cons = [h >= opts.h_min, h <= opts.h_max, P[0][0] == q_s, P[-1][N] == q_g]
    lb = None if opts.velocity_lower is None else np.broadcast_to(opts.velocity_lower, (n,))
    ub = None if opts.velocity_upper is None else np.broadcast_to(opts.velocity_upper, (n,))
    cost = opts.time_weight * cp.sum(h)
    for j, (Pj, i) in enumerate(zip(P, path)):
        cons.append(Pj @ regions[i].A.T <= np.tile(regions[i].b, (N + 1, 1)))
        dP = Pj[1:] - Pj[:-1]
        if ub is not None:
            cons.append(N * dP <= h[j] * np.tile(ub, (N, 1)))
        if lb is not None:
            cons.append(N * dP >= h[j] * np.tile(lb, (N, 1)))
        cost = (cost + opts.path_length_weight * cp.sum(cp.norm(dP, 2, axis=1))
                + opts.energy_weight * cp.sum_squares(dP))
    for j in range(len(path) - 1):
        A, B = P[j], P[j + 1]
        # r^(d) control points are N!/(N-d)! times the d-th differences
        for d in range(opts.continuity_order + 1):
            dA, dB = A, B
            for _ in range(d):
                dA, dB = dA[1:] - dA[:-1], dB[1:] - dB[:-1]
            cons.append(dA[-1] == dB[0])
    prob = cp.Problem(cp.Minimize(cost), cons)
    prob.solve(solver="CLARABEL")
    return prob.value if prob.status in ("optimal", "optimal_inaccurate") else np.inf


def brute_force(regions, q_s, q_g, options):
    """Optimum over every simple region path (independent model and independent overlap graph)."""
    G = overlap_graph_by_linprog(regions)
    S = [i for i, R in enumerate(regions) if np.all(R.A @ q_s <= R.b + 1e-9)]
    T = [i for i, R in enumerate(regions) if np.all(R.A @ q_g <= R.b + 1e-9)]
    paths = set()
    for s in S:
        for t in T:
            paths |= {(s,)} if s == t else {tuple(p) for p in nx.all_simple_paths(G, s, t)}
    costs = {p: independent_path_cost(regions, p, q_s, q_g, options) for p in sorted(paths)}
    best = min(costs, key=costs.get)
    return costs[best], best, costs


def drake_solve_path(regions, q_s, q_g, opts):
    """Drake's GcsTrajectoryOptimization.SolvePath on the same regions/edges/costs/bounds (Clarabel)."""
    from gcsbridge.bench.gcs import _drake

    directed = GcsTrajectoryOptimizer(regions, options=opts).directed_edges
    return _drake(regions, directed, q_s, q_g, opts, 1)


# ------------------------------------------------------------------ known answers (Drake, reference §3.7)
@pytest.mark.parametrize("solver", CONIC_SOLVERS)
def test_simple_env_order1_path_length(solver):
    regions, s, g = simple_env_2d()
    opts = GcsTrajoptOptions(order=1, h_min=1.0, time_weight=0.0, path_length_weight=1.0, max_rounded_paths=3)
    res = solve_gcs_trajopt(regions, s, g, options=opts, solver=solver,
                            solver_options=SOLVER_OPTIONS.get(solver), rng=0)
    assert res.success, res.message
    assert res.region_path == REF_PATH
    assert res.cost == pytest.approx(SIMPLE_ENV_2D_REFERENCE["order1_path_length_hmin1"],
                                     rel=max(1e-4, SOLVER_RTOL[solver]))
    assert res.relaxation_cost <= res.cost + 1e-6
    np.testing.assert_allclose(res.trajectory.value(res.trajectory.start_time), s, atol=1e-6)
    np.testing.assert_allclose(res.trajectory.value(res.trajectory.end_time), g, atol=1e-6)


def test_simple_env_order3_length_plus_time_velocity_bounds():
    regions, s, g = simple_env_2d()
    opts = GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0, velocity_upper=[1.0, 1.0])
    res = solve_gcs_trajopt(regions, s, g, options=opts, rng=0)
    assert res.success and res.region_path == REF_PATH
    assert res.cost == pytest.approx(SIMPLE_ENV_2D_REFERENCE["order3_length_plus_time_v1"], rel=1e-4)
    traj = res.trajectory
    # cost = control-polygon length + T; velocity bounds hold at sampled times
    assert res.cost == pytest.approx(traj.control_polygon_length() + traj.duration, rel=1e-6)
    _, V = traj.derivative(1).sample(0.01)
    assert np.max(np.abs(V)) <= 1.0 + 1e-5
    assert 0.0 <= res.gap < 0.1
    assert res.build_seconds > 0 and res.solve_seconds > 0 and res.num_paths_tried >= 1


def test_simple_env_same_answer_with_and_without_preprocessing():
    regions, s, g = simple_env_2d()
    opts = GcsTrajoptOptions(order=1, h_min=1.0, time_weight=0.0)
    a = solve_gcs_trajopt(regions, s, g, options=opts, rng=1)
    b = solve_gcs_trajopt(regions, s, g, options=GcsTrajoptOptions(order=1, h_min=1.0, time_weight=0.0,
                                                                    preprocessing=False), rng=1)
    assert a.num_edges_pruned > 0 and b.num_edges_pruned == 0
    assert a.cost == pytest.approx(b.cost, rel=1e-6)
    assert a.relaxation_cost == pytest.approx(b.relaxation_cost, rel=1e-5)


# ------------------------------------------------------------------ hand-made fixture: optimum by enumeration
RING_OPTIONS = [
    GcsTrajoptOptions(order=1, h_min=0.1, time_weight=0.0),
    GcsTrajoptOptions(order=2, velocity_lower=-2.0, velocity_upper=2.0),
    GcsTrajoptOptions(order=3, time_weight=0.5, energy_weight=0.2, continuity_order=1),
]


@pytest.mark.parametrize("opts", RING_OPTIONS)
def test_ring_matches_brute_force(opts):
    regions, s, g = ring()
    best, path, costs = brute_force(regions, s, g, opts)
    finite = sorted(c for c in costs.values() if np.isfinite(c))
    assert len(costs) >= 4
    # the ring has two homotopy classes of clearly different cost: picking a wrong path cannot pass
    assert finite[-1] > best * 1.05
    res = solve_gcs_trajopt(regions, s, g, options=opts)
    assert res.success
    assert res.region_path == path
    assert res.cost == pytest.approx(best, rel=1e-5)
    assert res.relaxation_cost <= best + 1e-6


# Drake has no un-squared scalar energy weight (see options)
@pytest.mark.parametrize("opts", RING_OPTIONS[:2])
def test_ring_matches_drake(opts):
    pytest.importorskip("pydrake")
    regions, s, g = ring()
    dr = drake_solve_path(regions, s, g, opts)
    assert dr["success"]
    res = solve_gcs_trajopt(regions, s, g, options=opts)
    best, _, _ = brute_force(regions, s, g, opts)
    assert dr["cost"] >= best - 1e-5 * best  # Drake's rounded trajectory is feasible: never below the optimum
    assert res.cost <= dr["cost"] + 1e-4
    assert res.cost == pytest.approx(best, rel=1e-5)


MILP_SOLVERS = [s for s in mixed_integer_solvers(conic=False)
                if s in ("HIGHS", "SCIPY", "SCIP", "GLPK_MI", "CBC")]


@pytest.mark.parametrize("solver",
                         MILP_SOLVERS or [pytest.param("HIGHS", marks=pytest.mark.skip("no MILP solver"))])
def test_exact_micp_with_milp_solver_matches_brute_force(solver):
    # time cost with velocity bounds and no path length: the exact program is a MILP
    regions, s, g = ring()
    opts = GcsTrajoptOptions(order=1, path_length_weight=0.0, time_weight=1.0, velocity_lower=-1.0,
                             velocity_upper=1.0, convex_relaxation=False)
    best, _, _ = brute_force(regions, s, g, opts)
    res = solve_gcs_trajopt(regions, s, g, options=opts, solver=solver)
    assert res.success, res.message
    assert res.cost == pytest.approx(best, rel=1e-5)
    assert res.gap == pytest.approx(0.0, abs=1e-9)


# ------------------------------------------------------------------ properties on random box chains
@st.composite
def box_chains(draw):
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    k = draw(st.integers(2, 4))
    lo = np.zeros(2)
    regions = []
    for i in range(k):
        size = rng.uniform(0.6, 1.5, 2)
        regions.append(HPolyhedron.from_box(lo, lo + size))
        lo = lo + size * rng.uniform(0.3, 0.8, 2)  # next box overlaps this one
    s = regions[0].chebyshev_center()[0] + rng.uniform(-0.1, 0.1, 2)
    g = regions[-1].chebyshev_center()[0] + rng.uniform(-0.1, 0.1, 2)
    order = draw(st.integers(1, 3))
    vmax = draw(st.sampled_from([None, 1.5]))
    opts = GcsTrajoptOptions(order=order, velocity_lower=None if vmax is None else -vmax,
                             velocity_upper=vmax, h_min=1e-3)
    return regions, s, g, opts


@given(box_chains(), st.integers(0, 100))
def test_properties_on_random_chains(case, seed):
    regions, s, g, opts = case
    res = solve_gcs_trajopt(regions, s, g, options=opts, rng=seed)
    assert res.success, res.message
    traj = res.trajectory
    # every control point lies in its region
    for P, i in zip(traj.control_points, traj.region_sequence):
        assert np.all(regions[i].contains(P, tol=1e-6))
    np.testing.assert_allclose(traj.value(traj.start_time), s, atol=1e-6)
    np.testing.assert_allclose(traj.value(traj.end_time), g, atol=1e-6)
    assert res.cost >= res.relaxation_cost - 1e-6 * max(1.0, abs(res.cost))
    if opts.velocity_upper is not None:
        _, V = traj.derivative(1).sample(0.01)
        assert np.max(np.abs(V)) <= 1.5 + 1e-5
    # determinism under a seed
    again = solve_gcs_trajopt(regions, s, g, options=opts, rng=seed)
    assert again.region_path == res.region_path and again.cost == pytest.approx(res.cost, rel=1e-9)
    # preprocessing removes only edges no simple path uses: it can only tighten the relaxation
    loose = solve_gcs_trajopt(regions, s, g, options=dataclasses.replace(opts, preprocessing=False), rng=seed)
    assert res.relaxation_cost >= loose.relaxation_cost - 1e-6 * max(1.0, abs(res.cost))


# ------------------------------------------------------------------ reuse, sequences, disconnected
def test_second_query_reuses_the_compiled_program():
    regions, s, g = simple_env_2d()
    opt = GcsTrajectoryOptimizer(regions,
                                 options=GcsTrajoptOptions(order=3, velocity_lower=-1, velocity_upper=1))
    first = opt.solve(s, g, rng=0)
    prog = next(iter(opt._programs.values()))[0]
    second = opt.solve(s + 0.05, g - 0.05, rng=0)
    assert len(opt._programs) == 1 and next(iter(opt._programs.values()))[0] is prog
    fresh = solve_gcs_trajopt(regions, s + 0.05, g - 0.05, options=opt.options, rng=0)
    assert second.cost == pytest.approx(fresh.cost, rel=1e-6)
    assert second.cost != pytest.approx(first.cost, rel=1e-3)


def test_goal_sequence_visits_every_goal():
    regions, s, g = simple_env_2d()
    mid = np.array([2.3, 4.0])  # in region 4
    opts = GcsTrajoptOptions(order=1, h_min=0.1, time_weight=0.0)
    res = solve_gcs_trajopt(regions, s, goals=[mid, g], options=opts, rng=0)
    assert res.success and len(res.legs) == 2
    traj = res.trajectory
    t_mid = res.legs[0].trajectory.duration
    np.testing.assert_allclose(traj.value(t_mid), mid, atol=1e-6)
    np.testing.assert_allclose(traj.value(traj.end_time), g, atol=1e-6)
    assert res.cost == pytest.approx(sum(leg.cost for leg in res.legs))
    legs = [solve_gcs_trajopt(regions, a, b, options=opts, rng=0).cost for a, b in ((s, mid), (mid, g))]
    assert res.cost == pytest.approx(sum(legs), rel=1e-6)
    # a 2-D array as q_goal is the same sequence
    res2 = solve_gcs_trajopt(regions, s, np.array([mid, g]), options=opts, rng=0)
    assert res2.cost == pytest.approx(res.cost, rel=1e-9)


def test_disconnected_start_and_goal_are_reported_quickly():
    regions = [HPolyhedron.from_box([0, 0], [1, 1]), HPolyhedron.from_box([0.5, 0], [2, 1]),
               HPolyhedron.from_box([3, 0], [4, 1])]
    opt = GcsTrajectoryOptimizer(regions, options=GcsTrajoptOptions(order=1))
    t0 = time.perf_counter()
    res = opt.solve([0.2, 0.5], [3.5, 0.5])
    assert time.perf_counter() - t0 < 0.5
    assert res.status is GcsTrajoptStatus.DISCONNECTED and not res.success
    assert res.start_components == (frozenset({0, 1}),) and res.goal_components == (frozenset({2}),)
    assert "[0, 1]" in res.message and "[2]" in res.message
    assert opt._programs == {} and res.trajectory is None


# ------------------------------------------------------------------ infeasible and bad input
def test_infeasible_velocity_bounds_give_typed_status():
    regions, s, g = ring()
    opts = GcsTrajoptOptions(order=1, h_max=0.1, velocity_lower=-1.0, velocity_upper=1.0)
    res = solve_gcs_trajopt(regions, s, g, options=opts)
    assert res.status is GcsTrajoptStatus.INFEASIBLE and res.trajectory is None


def test_bad_input_raises_clear_errors():
    regions, s, g = ring()
    with pytest.raises(InvalidInputError, match="q_start"):
        solve_gcs_trajopt(regions, [10.0, 10.0], g)
    with pytest.raises(InvalidInputError, match="q_goal"):
        solve_gcs_trajopt(regions, s, [-5.0, 2.0])
    with pytest.raises(InvalidInputError, match=r"goals\[1\]"):
        solve_gcs_trajopt(regions, s, goals=[g, [9.0, 9.0]])
    with pytest.raises(InvalidInputError, match="h_min"):
        GcsTrajoptOptions(order=3, h_min=0.0)
    with pytest.raises(InvalidInputError, match="h_min"):
        GcsTrajoptOptions(order=1, h_min=-1.0)
    GcsTrajoptOptions(order=0, h_min=0.0, path_length_weight=0.0)  # fine: order 0 allows h_min = 0
    with pytest.raises(InvalidInputError, match="must match"):
        GcsTrajoptOptions(velocity_lower=[-1, -1, -1], velocity_upper=[1, 1])
    with pytest.raises(InvalidInputError, match="2-D"):
        solve_gcs_trajopt(regions, s, g, options=GcsTrajoptOptions(velocity_upper=[1, 1, 1]))
    with pytest.raises(InvalidInputError, match="<="):
        GcsTrajoptOptions(velocity_lower=[-1, 2], velocity_upper=[1, 1])
    with pytest.raises(InvalidInputError):
        GcsTrajoptOptions(continuity_order=4, order=3)
    with pytest.raises(InvalidInputError):
        GcsTrajoptOptions(max_rounding_trials=0)
    with pytest.raises(InvalidInputError, match="dimension"):
        solve_gcs_trajopt(regions, [0.5, 0.5, 0.5], g)
    with pytest.raises(InvalidInputError, match="NaN"):
        solve_gcs_trajopt(regions, [np.nan, 0.5], g)
    with pytest.raises(InvalidInputError, match="HPolyhedron"):
        solve_gcs_trajopt([np.eye(2)], s, g)
    with pytest.raises(InvalidInputError, match="edge"):
        solve_gcs_trajopt(regions, s, g, edges=[(0, 7)])
    with pytest.raises(UnboundedSetError, match=r"regions\[1\]"):
        solve_gcs_trajopt([regions[0], HPolyhedron(np.array([[1.0, 0.0]]), np.array([1.0]))], s, g)
    with pytest.raises(InvalidInputError, match="not installed"):
        solve_gcs_trajopt(regions, s, g, solver="NO_SUCH_SOLVER")
    with pytest.raises(InvalidInputError, match="exactly one"):
        solve_gcs_trajopt(regions, s, g, goals=[g])


# ------------------------------------------------------------------ rounding and preprocessing units
def test_sample_paths_follows_positive_flow_and_is_deterministic():
    edges = [(SOURCE, 0), (0, 1), (0, 2), (1, TARGET), (2, TARGET), (1, 2), (2, 1)]
    phi = np.array([1.0, 0.7, 0.3, 0.7, 0.3, 0.0, 0.0])
    a = sample_paths(edges, phi, np.random.default_rng(3), max_rounded_paths=5)
    b = sample_paths(edges, phi, np.random.default_rng(3), max_rounded_paths=5)
    assert a == b and set(a) == {(0, 1), (0, 2)}
    only = sample_paths(edges, np.array([1.0, 1.0, 1e-7, 1.0, 1e-7, 0, 0]), np.random.default_rng(0))
    assert only == [(0, 1)]
    assert sample_paths([(SOURCE, 0), (1, TARGET)], np.array([1.0, 1.0]), np.random.default_rng(0)) == []


def test_preprocessing_prunes_dead_ends_only():
    # s -> 0 <-> 1 -> t, and a dead-end leaf 2 hanging off 0
    edges = [(SOURCE, 0), (0, 1), (1, 0), (0, 2), (2, 0), (1, TARGET)]
    kept = set(preprocess_edges(edges).edges)
    assert kept == {(SOURCE, 0), (0, 1), (1, TARGET)}
    kept_scipy = set(preprocess_edges(edges, solver="highs-ds").edges)
    assert kept_scipy == kept


def test_synthetic_7d_chain_solves():
    regions, s, g = synthetic_region_chain(7, 12, rng=0)
    res = solve_gcs_trajopt(regions, s, g, options=GcsTrajoptOptions(order=1, h_min=0.01), rng=0)
    assert res.success and res.trajectory.dim == 7
    assert res.cost >= np.linalg.norm(g - s) - 1e-6


def test_micp_with_a_continuous_solver_is_a_typed_failure():
    regions, s, g = ring()
    res = solve_gcs_trajopt(regions, s, g, options=GcsTrajoptOptions(order=1, convex_relaxation=False))
    assert res.status is GcsTrajoptStatus.SOLVER_FAILED and res.trajectory is None
    assert "CLARABEL" in res.message


def test_example_runs(tmp_path):
    import importlib.util
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "gcs_2d.py"
    spec = importlib.util.spec_from_file_location("gcs_2d_example", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = mod.main(out_dir=tmp_path)
    assert out.exists() and out.stat().st_size > 1000


def test_path_continuity_constraints_hold_at_region_boundaries():
    regions, s, g = ring()
    res = solve_gcs_trajopt(regions, s, g, options=GcsTrajoptOptions(order=3, continuity_order=2), rng=0)
    assert res.success and res.trajectory.num_segments >= 2
    P = res.trajectory.control_points
    d1 = np.diff(P, axis=1)
    d2 = np.diff(P, n=2, axis=1)
    np.testing.assert_allclose(P[:-1, -1], P[1:, 0], atol=1e-6)
    np.testing.assert_allclose(d1[:-1, -1], d1[1:, 0], atol=1e-5)  # r' continuous
    np.testing.assert_allclose(d2[:-1, -1], d2[1:, 0], atol=1e-5)  # r'' continuous
    free = solve_gcs_trajopt(regions, s, g, options=GcsTrajoptOptions(order=3), rng=0)
    assert free.cost <= res.cost + 1e-6  # constraints can only cost more


def test_trajectory_stays_in_the_union_of_regions():
    regions, s, g = simple_env_2d()
    res = solve_gcs_trajopt(regions, s, g,
                            options=GcsTrajoptOptions(order=3, velocity_lower=-1, velocity_upper=1))

    class UnionOfRegions:  # free iff inside some region (tolerance for points on shared boundaries)
        resolution = 0.01

        def are_free(self, Q):
            return np.any([R.contains(Q, tol=1e-6) for R in regions], axis=0)

    assert res.trajectory.verify(UnionOfRegions()) == 0.0

    class Obstacle:  # a disc the trajectory must cross near (2.3, 3.7)
        resolution = 0.01

        def are_free(self, Q):
            return np.linalg.norm(np.asarray(Q) - [2.3, 3.7], axis=1) > 0.3

    assert 0.0 < res.trajectory.verify(Obstacle()) < 0.2


# ---------------------------------------------- issue 13: deterministic rounding, never worse than Drake
DATA = Path(__file__).resolve().parent / "data"
CORRIDOR_OPTS = GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0, velocity_upper=1.0)  # cost L + T


def corridor_fixture():
    d = np.load(DATA / "gcs_corridor3d_boxes.npz")
    regions = [HPolyhedron.from_box(lo, hi) for lo, hi in zip(d["lower"], d["upper"])]
    return regions, d["q_start"], d["q_goal"], float(d["drake_cost"])


def drake_reference_cost(regions, s, g, opts, stored):
    """Drake's SolvePath cost, live when pydrake is installed, else the stored value."""
    try:
        import pydrake  # noqa: F401
    except ImportError:
        return stored
    dr = drake_solve_path(regions, s, g, opts)
    assert dr["success"]
    return dr["cost"]


def test_corridor_fixture_20_calls_match_drake_and_are_identical():
    regions, s, g, stored = corridor_fixture()
    ref = drake_reference_cost(regions, s, g, CORRIDOR_OPTS, stored)
    assert ref == pytest.approx(stored, abs=1e-6)
    results = [solve_gcs_trajopt(regions, s, g, options=CORRIDOR_OPTS) for _ in range(20)]
    costs = [r.cost for r in results]
    assert all(r.success for r in results)
    assert max(abs(c - ref) for c in costs) <= 1e-4, costs
    # deterministic by default: the same region path and bit-identical cost on every call
    assert len({r.region_path for r in results}) == 1 and len(set(costs)) == 1
    # the relaxation is tight here, so the rounded cost must equal it
    assert costs[0] == pytest.approx(results[0].relaxation_cost, rel=1e-6)


def test_corridor_fixture_discriminates_the_old_candidate_set():
    """The fixture can fail: random flow-weighted searches alone (gcsbridge 0.1.0's candidate set, Drake's
    rule) miss every optimal path for some seeds, because the relaxed flow is split over many optimal
    paths."""
    regions, s, g, stored = corridor_fixture()
    opt = GcsTrajectoryOptimizer(regions, options=CORRIDOR_OPTS)
    opt.solve(s, g)
    prog = next(iter(opt._programs.values()))[0]
    sol = prog.solve(s, g, solver=opt.solver, solver_options=opt.solver_options)
    worst = 0.0
    for seed in range(20):
        paths = sample_paths(prog.edges, sol.phi, np.random.default_rng(seed), include_max_flow=False)
        rest, _, _ = solve_convex_restrictions(opt.formulation, paths, s, g, solver="CLARABEL")
        worst = max(worst, min(r.cost for r in rest if r.success) - stored)
    assert worst > 1e-2
    # and the largest-flow path, always a candidate now, is optimal
    best, = solve_convex_restrictions(opt.formulation, [max_flow_path(prog.edges, sol.phi)], s, g,
                                      solver="CLARABEL")[0]
    assert best.cost == pytest.approx(stored, abs=1e-4)


def test_rng_still_overrides_the_default_seed():
    regions, s, g, _ = corridor_fixture()
    default = solve_gcs_trajopt(regions, s, g, options=CORRIDOR_OPTS)
    seeded = solve_gcs_trajopt(regions, s, g, options=CORRIDOR_OPTS, rng=0)
    assert seeded.cost == default.cost and seeded.region_path == default.region_path
    # a generator is consumed by the rounding: the candidates differ with the stream, the answer stays optimal
    other = solve_gcs_trajopt(regions, s, g, options=CORRIDOR_OPTS, rng=np.random.default_rng(12345))
    assert other.cost == pytest.approx(default.cost, abs=1e-4)


@pytest.mark.parametrize("seed", range(3))
def test_random_corridors_never_worse_than_drake(seed):
    pytest.importorskip("pydrake")
    from gcsbridge.bench.gcs import corridor_case

    regions, s, g, opts = corridor_case(seed)
    dr = drake_solve_path(regions, s, g, opts)
    assert dr["success"]
    a = solve_gcs_trajopt(regions, s, g, options=opts)
    b = solve_gcs_trajopt(regions, s, g, options=opts)
    assert a.cost == b.cost and a.region_path == b.region_path
    assert a.cost <= dr["cost"] + 1e-4


@st.composite
def small_corridors(draw):
    from gcsbridge.gcs.fixtures import random_box_corridor

    seed = draw(st.integers(0, 2**31 - 1))
    k = draw(st.integers(2, 5))
    dim = draw(st.integers(2, 3))
    lo, hi, s, g = random_box_corridor(k, dim, rng=seed)
    return [HPolyhedron.from_box(a, b) for a, b in zip(lo, hi)], s, g


@given(small_corridors(),
       st.sampled_from([CORRIDOR_OPTS, GcsTrajoptOptions(order=1, h_min=1e-3, time_weight=0.0)]))
def test_rounding_equals_relaxation_when_tight(case, opts):
    regions, s, g = case
    res = solve_gcs_trajopt(regions, s, g, options=opts)
    assert res.success, res.message
    tol = 1e-6 * max(1.0, abs(res.cost))
    assert res.cost >= res.relaxation_cost - tol
    # tightness by the oracle: some simple region path's program (independent model) attains the relaxation
    # value
    best, _, _ = brute_force(regions, s, g, opts)
    assert res.cost >= best - 1e-5 * max(1.0, best)  # no trajectory beats the best path
    if best <= res.relaxation_cost + 1e-5 * max(1.0, best):
        assert res.cost == pytest.approx(res.relaxation_cost, rel=1e-5, abs=1e-7)


def test_sample_paths_puts_the_deterministic_candidates_first():
    # s -> 0 -> {1, 2} -> t with a heavy circulation 1 <-> 2; largest flow: 0 -> 1 -> t
    edges = [(SOURCE, 0), (0, 1), (0, 2), (1, TARGET), (2, TARGET), (1, 2), (2, 1)]
    phi = np.array([1.0, 0.6, 0.4, 0.6, 0.4, 0.3, 0.3])
    costs = np.array([0.0, 0.6, 0.04, 0.6, 0.04, 0.3, 0.3])  # per unit: the 0 -> 2 -> t branch is cheap
    assert max_flow_path(edges, phi) == (0, 1)
    assert cheapest_relaxed_path(edges, phi, costs) == (0, 2)
    paths = sample_paths(edges, phi, np.random.default_rng(0), max_rounded_paths=0, edge_costs=costs)
    assert paths == [(0, 1), (0, 2)]
    paths = sample_paths(edges, phi, np.random.default_rng(0), max_rounded_paths=5)
    assert paths[0] == (0, 1) and set(paths) == {(0, 1), (0, 2), (0, 1, 2), (0, 2, 1)}


def test_bench_corridors_records_agreeing_calls(tmp_path):
    import argparse

    from gcsbridge.bench import gcs as bench_gcs

    parser = argparse.ArgumentParser()
    bench_gcs.add_arguments(parser)
    args = parser.parse_args(["--corridors", "1", "--calls", "2", "--no-drake", "--out", str(tmp_path)])
    assert bench_gcs.run(args) == 0
    import json

    (rec,) = json.loads((tmp_path / "gcs_corridors.json").read_text())
    assert rec["agree"] and len(rec["ours_costs"]) == 2
    assert rec["ours_costs"][0] >= rec["relaxation_cost"] - 1e-6
    regions, s, g, opts = bench_gcs.corridor_case(0)
    assert rec["ours_costs"][0] == solve_gcs_trajopt(regions, s, g, options=opts).cost
