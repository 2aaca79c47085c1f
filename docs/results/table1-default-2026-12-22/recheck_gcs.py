"""Re-check the Table I GCS trajectory with a second collision checker (Drake's).

Solves the GCS stage again on the committed map ``map-<generator>.npz`` exactly as the row did (same options,
the same random stream for the rounding), confirms the cost matches ``table1.json``, then samples the
trajectory at ``--samples`` uniform times and checks every sample with

* our sphere-model checker (``SphereRobotChecker.are_free``), and
* Drake's ``SceneGraphCollisionChecker`` built from the same spheres and obstacles
  (:func:`gcsbridge.iris.drake_adapter.build_drake_checker`): the same geometry, another collision engine.

For the samples in collision it also lists which regions of the map contain them (``A q <= b``,
tolerance 1e-9, a test outside the GCS code) and whether each region is one of the 26 initial regions or was
added by the bridging.

Writes ``recheck_gcs.json`` (generator ``iris_zo``) or ``recheck_gcs-<generator>.json`` beside this script.
Needs pydrake.

Usage::

    OPENBLAS_NUM_THREADS=1 python docs/results/table1-default-2026-12-22/recheck_gcs.py \
        [--generator drake_iris_zo]
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from gcsbridge.bench.gcs import load_gcs_map
from gcsbridge.bench.iris_compat import bimanual_problem
from gcsbridge.gcs import GcsTrajoptOptions, solve_gcs_trajopt
from gcsbridge.iris.drake_adapter import build_drake_checker
from gcsbridge.verification import certify_trajectory, verify_trajectory

HERE = Path(__file__).resolve().parent


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=50_000)
    ap.add_argument("--generator", default="iris_zo")
    ap.add_argument("--out", default=None,
                    help="file name beside this script (default recheck_gcs[-GEN].json)")
    args = ap.parse_args()
    table = json.loads((HERE / "table1.json").read_text())
    (row,) = [r for r in table["rows"] if r["generator"] == args.generator]
    m = load_gcs_map(HERE / f"map-{args.generator}.npz")
    problem = bimanual_problem()
    vmax = np.asarray(problem.vmax, float)
    opts = GcsTrajoptOptions(order=3, velocity_lower=tuple(-vmax), velocity_upper=tuple(vmax))
    # the row's GCS stream: the last of default_rng(seed).spawn(num_seeds + 2) (iris_compat.run_generator)
    rng = np.random.default_rng(table["config"]["seed"]).spawn(len(problem.seeds) + 2)[-1]
    W = np.asarray(m.waypoints, float)
    t0, c0 = time.perf_counter(), time.process_time()
    tr = solve_gcs_trajopt(list(m.regions), W[0], goals=list(W[1:]), options=opts, edges=m.edges, rng=rng)
    out = {"generator": args.generator, "status": tr.status.value, "cost": float(tr.cost),
           "cost_in_table1": row["cost"],
           "gcs_wall_s": time.perf_counter() - t0, "gcs_cpu_s": time.process_time() - c0}
    traj = tr.trajectory
    ver = verify_trajectory(traj, problem.checker)  # the library's check at its current default step
    cert = certify_trajectory(traj, problem.checker)
    out.update(verification_step=ver.step, verified=bool(ver.success),
               verification_colliding_edges=int(len(ver.colliding_edges)), certified=bool(cert.success),
               certification=cert.method, certification_samples=int(cert.num_points),
               certification_within_padding=int(len(cert.colliding_edges)))
    T = np.linspace(traj.start_time, traj.end_time, args.samples)
    Q = np.asarray(traj.value(T), float)
    out["samples"] = int(len(Q))
    out["max_sample_spacing_rad"] = float(np.max(np.linalg.norm(np.diff(Q, axis=0), axis=1)))
    out["path_length_rad"] = float(np.sum(np.linalg.norm(np.diff(Q, axis=0), axis=1)))
    ours = np.asarray(problem.checker.are_free(Q), bool)
    drake = build_drake_checker(problem.checker)
    theirs = np.array([drake.CheckConfigCollisionFree(q) for q in Q], bool)
    out.update(ours_colliding=int((~ours).sum()), drake_colliding=int((~theirs).sum()),
               disagreements=int((ours != theirs).sum()))
    bad = np.flatnonzero(~ours | ~theirs)
    if len(bad):
        n_init = len(problem.seeds)
        where = {}
        for i in bad:
            inside = [k for k, R in enumerate(m.regions) if np.all(R.A @ Q[i] <= R.b + 1e-9)]
            for k in inside:
                where.setdefault(k, []).append(int(i))
        out["colliding_time_fraction"] = float(len(bad) / len(Q))
        out["colliding_stretches"] = int(1 + np.sum(np.diff(bad) > 1))
        out["regions_holding_colliding_samples"] = [
            {"region": k, "initial": k < n_init, "samples": len(v)} for k, v in sorted(where.items())]
        out["colliding_samples_in_no_region"] = int(sum(
            not any(np.all(R.A @ Q[i] <= R.b + 1e-9) for R in m.regions) for i in bad))
    name = "recheck_gcs.json" if args.generator == "iris_zo" else f"recheck_gcs-{args.generator}.json"
    name = args.out or name
    (HERE / name).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
