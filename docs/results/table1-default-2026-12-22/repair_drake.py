"""The library's trajectory repair on the Drake IrisZo row's colliding GCS trajectory (not part of Table I).

The Table I row with Drake's IrisZo regions plans a trajectory that collides (``recheck_gcs.py``: 13 % of
its time, in 11 stretches, inside regions that are themselves about 11 % in collision). ``gcsbridge.plan``
would not report such a trajectory as a success: it runs :func:`gcsbridge.repair.repair_trajectory` (cut the
regions at the collisions, re-solve; RRT-Connect patches as the fallback). This script applies that repair to
the row's trajectory (solved again exactly as the row did), then re-checks the result on ``--samples``
uniform times with our checker and Drake's ``SceneGraphCollisionChecker`` (the same spheres, another engine).

Writes ``repair_drake.json`` (``--out``) beside this script. Needs pydrake.

Usage::

    OPENBLAS_NUM_THREADS=1 python docs/results/table1-default-2026-12-22/repair_drake.py
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from gcsbridge.bench.gcs import load_gcs_map
from gcsbridge.bench.iris_compat import bimanual_problem
from gcsbridge.gcs import GcsTrajoptOptions, solve_gcs_trajopt
from gcsbridge.iris.drake_adapter import build_drake_checker
from gcsbridge.repair import RepairOptions, repair_trajectory
from gcsbridge.rrt import RRTConnectOptions
from gcsbridge.verification import certify_trajectory

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50_000)
    ap.add_argument("--max-seconds", type=float, default=900.0)
    ap.add_argument("--rrt-max-seconds", type=float, default=None,
                    help="per-call budget of the fallback's RRT-Connect (default: RRTConnectOptions')")
    ap.add_argument("--rrt-max-iterations", type=int, default=None)
    ap.add_argument("--fallback-local-levels", type=int, default=None,
                    help="RepairOptions.fallback_local_levels (default: RepairOptions'; 0 = whole box only, "
                         "what repair_drake.json and repair_drake-rrt120.json ran with)")
    ap.add_argument("--out", default="repair_drake.json", help="file name beside this script")
    args = ap.parse_args()
    rrt = {k: v for k, v in (("max_seconds", args.rrt_max_seconds),
                             ("max_iterations", args.rrt_max_iterations)) if v is not None}
    table = json.loads((HERE / "table1.json").read_text())
    (row,) = [r for r in table["rows"] if r["generator"] == "drake_iris_zo"]
    m = load_gcs_map(HERE / "map-drake_iris_zo.npz")
    problem = bimanual_problem()
    vmax = np.asarray(problem.vmax, float)
    opts = GcsTrajoptOptions(order=3, velocity_lower=tuple(-vmax), velocity_upper=tuple(vmax))
    rng = np.random.default_rng(table["config"]["seed"]).spawn(len(problem.seeds) + 2)[-1]
    W = np.asarray(m.waypoints, float)
    tr = solve_gcs_trajopt(list(m.regions), W[0], goals=list(W[1:]), options=opts, edges=m.edges, rng=rng)
    levels = {}
    if args.fallback_local_levels is not None:
        levels["fallback_local_levels"] = args.fallback_local_levels
    ropts = RepairOptions(max_seconds=args.max_seconds, rrt_options=RRTConnectOptions(**rrt) if rrt else None,
                          **levels)
    out = {"cost_before": float(tr.cost), "cost_in_table1": row["cost"], "rrt_options": rrt,
           "fallback_local_levels": ropts.fallback_local_levels}
    t0 = time.perf_counter()
    rep = repair_trajectory(list(m.regions), problem.checker, tr.trajectory, start=W[0], goals=list(W[1:]),
                            trajopt_options=opts, trajopt=tr, velocity_limits=vmax,
                            options=ropts,
                            rng=1)
    out.update(status=rep.status.value, message=rep.message, repair_wall_s=time.perf_counter() - t0,
               seconds_rounds=float(rep.seconds_rounds), seconds_fallback=float(rep.seconds_fallback),
               rounds=[dataclasses.asdict(r) for r in rep.rounds], planes=len(rep.planes),
               patches=len(rep.patches),
               initial_colliding_edges=int(len(rep.initial_verification.colliding_edges)),
               final_verification_passed=bool(rep.verification.success),
               final_colliding_edges=int(len(rep.verification.colliding_edges)),
               cost_of_last_gcs_solve=float(rep.trajopt.cost) if rep.trajopt is not None else None)
    traj = rep.trajectory
    cert = certify_trajectory(traj, problem.checker)
    out.update(certified=bool(cert.success), certification_method=cert.method,
               certification_samples=int(cert.num_points),
               certification_within_padding=int(cert.colliding_edges.size),
               patches_certified=int(sum(bool(getattr(p, "certified", False)) for p in rep.patches)))
    T = np.linspace(traj.start_time, traj.end_time, args.samples)
    Q = np.asarray(traj.value(T), float)
    ours = np.asarray(problem.checker.are_free(Q), bool)
    drake = build_drake_checker(problem.checker)
    theirs = np.array([drake.CheckConfigCollisionFree(q) for q in Q], bool)
    reached = [float(np.min(np.linalg.norm(Q - w, axis=1))) for w in W]
    out.update(samples=int(len(Q)), duration_s=float(traj.end_time - traj.start_time),
               path_length_rad=float(np.sum(np.linalg.norm(np.diff(Q, axis=0), axis=1))),
               ours_colliding=int((~ours).sum()), drake_colliding=int((~theirs).sum()),
               disagreements=int((ours != theirs).sum()), closest_approach_to_milestones_rad=reached)
    (HERE / args.out).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
