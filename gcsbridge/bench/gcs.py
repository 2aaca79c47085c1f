"""``gcsbridge bench gcs``: GCS trajectory optimization build and solve time, side by side with Drake.

Cases (each with the paper's cost ``L + T`` of Eq. (11) unless stated):

* ``simple2d-o1``: Drake's SimpleEnv2D, order 1, path length only, ``h_min = 1`` (Drake's BasicShortestPath);
* ``simple2d-o3``: SimpleEnv2D, order 3, ``L + T``, ``|v| <= 1`` per axis;
* ``corridor3d-8``: the issue-13 corridor of 8 overlapping 3-D boxes (:func:`gcsbridge.gcs.fixtures.corridor_3d_boxes`),
  order 3, ``L + T``, ``|v| <= 1``;
* ``chain7d-N``: a synthetic 7-D branching chain of ``N`` overlapping polytopes
  (:func:`gcsbridge.gcs.fixtures.synthetic_region_chain`), order 3, ``L + T``, ``|v| <= 1`` (stand-in for a Panda
  map).

For each case gcsbridge is timed on a first query (vertex sets, preprocessing, program build, CVXPY compilation,
relaxation solve, rounding, restrictions) and on a second query with other endpoints in the same regions (the
compiled program is reused). When ``pydrake`` is importable, Drake's ``GcsTrajectoryOptimization.SolvePath`` runs on
the same regions, the same edges, costs and bounds, with Clarabel, in the same process; its region path is read off
its trajectory and, when it differs from ours, our convex restriction on Drake's path gives the same-path cost
comparison. Results are printed and, with ``--out``, written to ``<out>/gcs_bench.json``.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="SimpleEnv2D and a 20-region 7-D chain only")
    parser.add_argument("--regions", type=int, nargs="+", default=[20, 40], help="sizes of the 7-D chains")
    parser.add_argument("--dim", type=int, default=7, help="dimension of the synthetic chains")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic chains and of the rounding")
    parser.add_argument("--solver", default="CLARABEL", help="CVXPY solver for gcsbridge (default CLARABEL)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="repeat each timing and keep the fastest (at least 3 for cases under 20 regions)")
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even when pydrake is importable")
    parser.add_argument("--corridors", type=int, default=0,
                        help="instead of the map cases: this many random 3-D box corridors "
                             "(gcs.fixtures.random_box_corridor, seeds 0..N-1), rounded cost vs Drake's")
    parser.add_argument("--calls", type=int, default=2, help="calls of ours per corridor (all must agree)")
    parser.add_argument("--out", type=Path, default=None, help="folder for gcs_bench.json")


def _cases(args):
    from ..gcs import GcsTrajoptOptions, simple_env_2d
    from ..gcs.fixtures import corridor_3d_boxes, synthetic_region_chain

    regions, s, g = simple_env_2d()
    yield ("simple2d-o1", regions, s, g, GcsTrajoptOptions(order=1, h_min=1.0, time_weight=0.0, max_rounded_paths=3))
    yield ("simple2d-o3", regions, s, g, GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0,
                                                            velocity_upper=1.0))
    regions, s, g = corridor_3d_boxes()
    yield ("corridor3d-8", regions, s, g, GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0,
                                                             velocity_upper=1.0))
    sizes = [20] if args.quick else args.regions
    for n in sizes:
        regions, s, g = synthetic_region_chain(args.dim, n, rng=args.seed)
        yield (f"chain{args.dim}d-{n}", regions, s, g,
               GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0, velocity_upper=1.0))


def _second_endpoints(opt, s, g, rng):
    """Other endpoints inside the same start/goal regions (a second query that can reuse the program)."""
    S, T = opt.regions_containing(s), opt.regions_containing(g)
    out = []
    for q, regs in ((s, S), (g, T)):
        for _ in range(50):
            cand = q + rng.normal(0, 0.05, q.shape)
            if opt.regions_containing(cand) == regs:
                out.append(cand)
                break
        else:
            out.append(q)
    return out


def _ours(regions, pairs, s, g, opts, solver, seed, repeats):
    from ..gcs import GcsTrajectoryOptimizer

    best = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        opt = GcsTrajectoryOptimizer(regions, edges=pairs, options=opts, solver=solver)
        res = opt.solve(s, g, rng=seed)
        wall = time.perf_counter() - t0
        s2, g2 = _second_endpoints(opt, s, g, np.random.default_rng(seed))
        t1 = time.perf_counter()
        res2 = opt.solve(s2, g2, rng=seed)
        wall2 = time.perf_counter() - t1
        rec = dict(
            status=res.status.name, cost=res.cost, relaxation_cost=res.relaxation_cost, gap=res.gap,
            region_path=list(res.region_path), wall_s=wall, setup_s=opt.setup_seconds, build_s=res.build_seconds,
            solve_s=res.solve_seconds, preprocessing_s=res.preprocessing_seconds, paths=res.num_paths_tried,
            edges=res.num_edges, pruned=res.num_edges_pruned, second_wall_s=wall2, second_build_s=res2.build_seconds,
            second_solve_s=res2.solve_seconds, second_status=res2.status.name,
        )
        if best is None or rec["wall_s"] < best["wall_s"]:
            best = rec
            best["_opt"] = opt
    return best


def _drake(regions, directed, s, g, opts, repeats):
    from pydrake.geometry.optimization import GraphOfConvexSetsOptions
    from pydrake.geometry.optimization import HPolyhedron as DH
    from pydrake.geometry.optimization import Point
    from pydrake.planning import GcsTrajectoryOptimization
    from pydrake.solvers import ClarabelSolver

    n = regions[0].ambient_dimension
    best = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        gcs = GcsTrajectoryOptimization(n)
        regs = gcs.AddRegions([DH(R.A, R.b) for R in regions], directed, order=opts.order, h_min=opts.h_min,
                              h_max=opts.h_max)
        src = gcs.AddRegions([Point(s)], order=0, h_min=0.0)
        tgt = gcs.AddRegions([Point(g)], order=0, h_min=0.0)
        gcs.AddEdges(src, regs)
        gcs.AddEdges(regs, tgt)
        if opts.time_weight:
            gcs.AddTimeCost(opts.time_weight)
        if opts.path_length_weight:
            gcs.AddPathLengthCost(opts.path_length_weight)
        lb, ub = opts.velocity_bounds(n)
        if lb is not None or ub is not None:
            lb = np.full(n, -np.inf) if lb is None else lb
            ub = np.full(n, np.inf) if ub is None else ub
            gcs.AddVelocityBounds(lb, ub)
        o = GraphOfConvexSetsOptions()
        o.solver = ClarabelSolver()
        o.convex_relaxation = True
        o.preprocessing = opts.preprocessing
        o.max_rounded_paths = opts.max_rounded_paths
        o.max_rounding_trials = opts.max_rounding_trials
        o.flow_tolerance = opts.flow_tolerance
        t1 = time.perf_counter()
        traj, result = gcs.SolvePath(src, tgt, o)
        t2 = time.perf_counter()
        path = []
        if result.is_success():  # Drake's vertex path (flows of the winning restriction), as region indices
            ids = {v.id(): k for k, v in enumerate(regs.Vertices())}
            G = gcs.graph_of_convex_sets()
            for e in G.GetSolutionPath(src.Vertices()[0], tgt.Vertices()[0], result, 0.5):
                if e.v().id() in ids:
                    path.append(ids[e.v().id()])
        rec = dict(success=bool(result.is_success()), cost=float(result.get_optimal_cost()), build_s=t1 - t0,
                   solve_s=t2 - t1, wall_s=t2 - t0, region_path=path)
        if best is None or rec["wall_s"] < best["wall_s"]:
            best = rec
    return best


def corridor_case(seed: int):
    """Regions, start, goal and options of random corridor ``seed`` (order 3, ``h_min = 1e-6``, ``|v| <= 1``, L+T)."""
    from ..gcs import GcsTrajoptOptions
    from ..gcs.fixtures import random_box_corridor
    from ..sets import HPolyhedron

    lo, hi, s, g = random_box_corridor(rng=seed)
    regions = [HPolyhedron.from_box(a, b) for a, b in zip(lo, hi)]
    return regions, s, g, GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0, velocity_upper=1.0)


def run_corridors(args, have_drake: bool) -> int:
    """Random corridors: every call of ours vs Drake's ``SolvePath`` (same regions, edges, costs, bounds)."""
    from ..gcs import GcsTrajectoryOptimizer, solve_gcs_trajopt

    rows = []
    print(f"gcsbridge bench gcs --corridors {args.corridors}: {args.calls} calls of ours per corridor, "
          f"drake={'yes' if have_drake else 'no'}")
    print(f"{'seed':>4s} {'ours cost':>11s} {'relax':>10s} {'calls agree':>11s} {'ours s':>7s} | "
          f"{'drake cost':>11s} {'drake s':>7s} {'ours-drake':>11s}")
    for seed in range(args.corridors):
        regions, s, g, opts = corridor_case(seed)
        costs, walls = [], []
        for _ in range(max(1, args.calls)):
            t0 = time.perf_counter()
            res = solve_gcs_trajopt(regions, s, g, options=opts, solver=args.solver)
            walls.append(time.perf_counter() - t0)
            costs.append(res.cost)
        rec = dict(seed=seed, ours_costs=costs, relaxation_cost=res.relaxation_cost, ours_wall_s=min(walls),
                   region_path=list(res.region_path), agree=bool(np.ptp(costs) == 0.0))
        tail = ""
        if have_drake:
            directed = GcsTrajectoryOptimizer(regions, options=opts).directed_edges
            dr = _drake(regions, directed, s, g, opts, 1)
            rec["drake"] = dr
            rec["diff"] = max(costs) - dr["cost"]
            tail = f"{dr['cost']:11.6f} {dr['wall_s']:7.3f} {rec['diff']:+11.2e}"
        rows.append(rec)
        print(f"{seed:4d} {costs[0]:11.6f} {res.relaxation_cost:10.6f} {'yes' if rec['agree'] else 'NO':>11s} "
              f"{rec['ours_wall_s']:7.3f} | {tail}")
    n = len(rows)
    agree = sum(r["agree"] for r in rows)
    print(f"{agree}/{n} corridors: all {args.calls} calls of ours returned the identical cost")
    if have_drake:
        d = np.array([r["diff"] for r in rows])
        ours_t = sum(r["ours_wall_s"] for r in rows)
        dr_t = sum(r["drake"]["wall_s"] for r in rows)
        print(f"ours - drake: max {d.max():+.2e}, min {d.min():+.2e}; worse than drake by > 1e-4: "
              f"{int(np.sum(d > 1e-4))}/{n}; better by > 1e-4: {int(np.sum(d < -1e-4))}/{n}; "
              f"total wall ours {ours_t:.2f} s vs drake {dr_t:.2f} s (ratio {ours_t / dr_t:.2f})")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "gcs_corridors.json"
        path.write_text(json.dumps(rows, indent=2, default=float))
        print(f"wrote {path}")
    return 0


def run(args) -> int:
    from ..gcs import GcsTrajectoryOptimizer, solve_convex_restrictions

    try:
        if args.no_drake:
            raise ImportError
        import pydrake  # noqa: F401

        have_drake = True
    except ImportError:
        have_drake = False
    if getattr(args, "corridors", 0):
        return run_corridors(args, have_drake)
    rows = []
    print(f"gcsbridge bench gcs: solver={args.solver}, drake={'yes' if have_drake else 'no'}")
    hdr = (f"{'case':14s} {'edges':>5s} {'ours cost':>11s} {'relax':>9s} {'wall s':>7s} {'build':>6s} {'solve':>6s}"
           f" {'2nd s':>6s} | {'drake cost':>11s} {'wall s':>7s} {'same':>4s} {'rel.diff':>9s} {'ratio':>6s}")
    print(hdr)
    for name, regions, s, g, opts in _cases(args):
        probe = GcsTrajectoryOptimizer(regions, options=opts)
        pairs = probe.pairs
        # small cases: best of 3 (first calls pay one-time import and initialization costs on both sides)
        reps = max(args.repeats, 3) if len(regions) < 20 else args.repeats
        ours = _ours(regions, pairs, s, g, opts, args.solver, args.seed, reps)
        opt = ours.pop("_opt")
        rec = dict(case=name, num_regions=len(regions), dim=regions[0].ambient_dimension, num_pairs=len(pairs),
                   ours=ours)
        if have_drake:
            dr = _drake(regions, probe.directed_edges, s, g, opts, reps)
            rec["drake"] = dr
            same = dr["region_path"] == ours["region_path"]
            ref = dr["cost"]
            ours_same = ours["cost"]
            if not same and dr["success"] and -1 not in dr["region_path"] and dr["region_path"]:
                sols, _, _ = solve_convex_restrictions(opt.formulation, [tuple(dr["region_path"])], s, g,
                                                       solver=args.solver)
                ours_same = sols[0].cost if sols[0].ok else float("nan")
            rec["same_path"] = same
            rec["ours_cost_on_drake_path"] = ours_same
            rec["rel_diff_same_path"] = abs(ours_same - ref) / max(abs(ref), 1e-12)
            rec["wall_ratio"] = ours["wall_s"] / dr["wall_s"]
            tail = (f"{dr['cost']:11.6f} {dr['wall_s']:7.3f} {'yes' if same else 'no':>4s} "
                    f"{rec['rel_diff_same_path']:9.2e} {rec['wall_ratio']:6.2f}")
        else:
            tail = "(drake not installed)"
        rows.append(rec)
        print(f"{name:14s} {ours['edges']:5d} {ours['cost']:11.6f} {ours['relaxation_cost']:9.4f} "
              f"{ours['wall_s']:7.3f} {ours['build_s'] + ours['preprocessing_s']:6.3f} {ours['solve_s']:6.3f} "
              f"{ours['second_wall_s']:6.3f} | {tail}")
    print("wall = first query end to end; build = vertex sets + preprocessing + program assembly (+ CVXPY compile"
          " for solvers other than Clarabel);"
          " 2nd = second query on the same map (compiled program reused); ratio = ours/drake wall time;"
          " rel.diff = cost difference on the same region path")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "gcs_bench.json"
        path.write_text(json.dumps(rows, indent=2, default=float))
        print(f"wrote {path}")
    return 0
