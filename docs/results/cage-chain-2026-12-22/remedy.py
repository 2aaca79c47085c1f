"""Do BinaryInflation's extensions (``refine_gaps``, ``relax_refused_seeds``) close the captured cage pair?

Reruns :func:`gcsbridge.bridging.binary_inflation` on the captured pair (the map as it was when the pair was
tried, the RRT-C bridge path before resampling, the trial's IRIS-ZO inflator at Drake's default options) in
four variants: the paper's Algorithm 3, each extension alone, and both. Every variant draws from the same
stream (``--seed``), so they share the regions of the points they have in common.

Then, for a connected variant, checks with code that is not the bridging code's:

* the chain: every consecutive pair of regions on it overlaps by the signed-depth LP of ``analyse.py``
  (``scipy.optimize.linprog``, HiGHS, on the raw rows);
* every committed region's collision fraction, by **rejection sampling** (uniform points of the region's
  bounding box, kept when inside; not the hit-and-run sampler IRIS-ZO uses), checked with the trial's checker.

Usage (main's code; one core)::

    OPENBLAS_NUM_THREADS=1 python docs/results/cage-chain-2026-12-22/remedy.py \\
        docs/results/cage-chain-2026-12-22/capture_trial2.npz
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from analyse import bounding_box, region_rows, signed_depth  # same folder

from gcsbridge.bench import harness
from gcsbridge.bench.bridging import make_config, make_problem, make_trial_inflator
from gcsbridge.bridging import BinaryInflationOptions, binary_inflation
from gcsbridge.graph import RegionGraph
from gcsbridge.sets import HPolyhedron

VARIANTS = {
    "paper": {},
    "relax_refused_seeds": {"relax_refused_seeds": True},
    "refine_gaps=2": {"refine_gaps": 2},
    "both": {"relax_refused_seeds": True, "refine_gaps": 2},
}


def rejection_collision_fraction(R: HPolyhedron, checker, rng, want: int = 2000,
                                 max_draws: int = 20_000_000) -> tuple[float, int]:
    """Fraction of ``want`` uniform points of ``R`` (rejection from its bounding box) in collision."""
    A, b = np.asarray(R.A, float), np.asarray(R.b, float)
    lo, hi = bounding_box((A, b))
    kept, drawn = [], 0
    while sum(len(k) for k in kept) < want and drawn < max_draws:
        X = rng.uniform(lo, hi, size=(200_000, len(lo)))
        drawn += len(X)
        kept.append(X[np.all(X @ A.T <= b, axis=1)])
    Q = np.vstack(kept)[:want]
    return float(np.mean(~np.asarray(checker.are_free(Q)))), int(len(Q))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("npz", type=Path)
    ap.add_argument("--seed", type=int, default=7)
    ap.add_argument("--variants", default=",".join(VARIANTS))
    args = ap.parse_args()
    z = np.load(args.npz, allow_pickle=False)
    trial = int(z["trial"])
    config = make_config("cage")
    problem = make_problem("cage", np.random.default_rng(harness.trial_seed(0, trial, 0)))
    inflator = make_trial_inflator(config, problem)
    checker = problem.checker
    domain = HPolyhedron.from_box(checker.lower, checker.upper)
    gids = [int(i) for i in z["graph_ids"]]
    rows = [region_rows(z["graph_A"], z["graph_b"], z["graph_rows"], k) for k in range(len(gids))]
    graph = RegionGraph([HPolyhedron(A, b) for A, b in rows], seeds=list(z["graph_seeds"]))
    a, b = gids.index(int(z["pair"][0])), gids.index(int(z["pair"][1]))
    out_path = args.npz.with_name(args.npz.stem + "_remedy.json")
    summary = json.loads(out_path.read_text()) if out_path.exists() else {}
    for name in args.variants.split(","):
        opts = BinaryInflationOptions(batch_size=8, **VARIANTS[name])
        c0, t0 = time.process_time(), time.perf_counter()
        res = binary_inflation(z["path_raw"], a, b, graph, inflator, domain=domain, options=opts,
                               executor="serial", rng=args.seed)
        rec = {"status": res.status.value, "inflations": res.num_inflations, "batches": res.num_batches,
               "failed": len(res.failed_indices), "relaxed": len(res.relaxed_indices),
               "refined_points": len(res.refined_parameters),
               "refined_t": [round(t, 3) for t in res.refined_parameters],
               "cpu_s": time.process_time() - c0, "wall_s": time.perf_counter() - t0}
        if res.success:
            chain = list(res.chain)
            g = res.graph
            ab = [(np.asarray(g.region(i).A) / np.linalg.norm(g.region(i).A, axis=1)[:, None],
                   np.asarray(g.region(i).b) / np.linalg.norm(g.region(i).A, axis=1)) for i in chain]
            rec["chain_length"] = len(chain)
            rec["chain_depths_independent_lp"] = [signed_depth([ab[k], ab[k + 1]])[0]
                                                  for k in range(len(chain) - 1)]
            rng = np.random.default_rng(12345)
            rec["committed"] = []
            for r in res.committed:
                frac, n = rejection_collision_fraction(r.region, checker, rng)
                rec["committed"].append({"chebyshev_radius": signed_depth([
                    (np.asarray(r.region.A) / np.linalg.norm(r.region.A, axis=1)[:, None],
                     np.asarray(r.region.b) / np.linalg.norm(r.region.A, axis=1))])[0],
                    "collision_fraction_rejection": frac, "samples": n,
                    "certified": bool(getattr(r.certificate, "certified", False))})
        summary[name] = rec
        print(name, json.dumps({k: v for k, v in rec.items() if k != "committed"}), flush=True)
        for c in rec.get("committed", []):
            print("   ", c, flush=True)
        out_path.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    print(f"summary {out_path}")


if __name__ == "__main__":
    main()
