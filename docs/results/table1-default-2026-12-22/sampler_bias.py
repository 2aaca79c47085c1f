"""Which hit-and-run sampler sees the collisions of a Table I region? (against exact rejection sampling)

For each chosen region of ``map-<generator>.npz``, the fraction of samples in collision (our sphere-model
checker) under

* ``drake``: Drake's own ``HPolyhedron.UniformSample``, one chain from the Chebyshev centre with
  ``mixing_steps`` steps between samples (what Drake's IrisZo draws its particles with);
* ``ours_single_chain``: our ``hit_and_run_samples(sampler="drake_single_chain")`` (the same scheme, our
  code);
* ``ours_rounded``: our default ``sampler="rounded"`` (independent chains in the frame of the region's
  maximum-volume inscribed ellipsoid);

next to the exact uniform estimate of ``region_collision.py`` (rejection from a bounding box), read from
``region_collision-<generator>.json`` when present. Writes ``sampler_bias-<generator>.json``.

Usage::

    OPENBLAS_NUM_THREADS=1 python docs/results/table1-default-2026-12-22/sampler_bias.py \\
        --generator drake_iris_zo --regions 0,20      # or --regions 0-65 --samplers drake,ours_rounded

The per-map summary counts regions whose estimate is above 1 % (IRIS-ZO's epsilon), 5 % and 10 %.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from gcsbridge.bench.gcs import load_gcs_map
from gcsbridge.bench.iris_compat import bimanual_problem
from gcsbridge.iris.zo import hit_and_run_samples

HERE = Path(__file__).resolve().parent


def drake_chain(A: np.ndarray, b: np.ndarray, n: int, mixing_steps: int, seed: int) -> np.ndarray:
    from pydrake.common import RandomGenerator
    from pydrake.geometry.optimization import HPolyhedron

    P = HPolyhedron(A, b)
    gen = RandomGenerator(seed)
    x = P.ChebyshevCenter()
    out = np.empty((n, A.shape[1]))
    for j in range(n):
        x = P.UniformSample(gen, x, mixing_steps)
        out[j] = x
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generator", default="drake_iris_zo")
    ap.add_argument("--regions", default="0,20")
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--mixing-steps", type=int, default=50, help="Drake's default IrisZo value")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--samplers", default="drake,ours_single_chain,ours_rounded")
    args = ap.parse_args()
    samplers = [s.strip() for s in args.samplers.split(",") if s.strip()]
    bad = set(samplers) - {"drake", "ours_single_chain", "ours_rounded"}
    if bad:
        raise SystemExit(f"unknown samplers {sorted(bad)}")
    m = load_gcs_map(HERE / f"map-{args.generator}.npz")
    checker = bimanual_problem().checker
    exact = {}
    rc = HERE / f"region_collision-{args.generator}.json"
    if rc.exists():
        exact = {r["region"]: r for r in json.loads(rc.read_text())["regions"]}
    rows = []
    if "-" in args.regions:
        a, c = args.regions.split("-")
        chosen = list(range(int(a), int(c) + 1))
    else:
        chosen = [int(s) for s in args.regions.split(",")]
    for k in chosen:
        R = m.regions[k]
        A, b = np.asarray(R.A, float), np.asarray(R.b, float)
        row = {"region": k}
        for name in samplers:
            t0 = time.perf_counter()
            if name == "drake":
                Q = drake_chain(A, b, args.samples, args.mixing_steps, args.seed)
            else:
                Q = hit_and_run_samples(R, args.samples, rng=np.random.default_rng(args.seed),
                                        mixing_steps=args.mixing_steps,
                                        sampler="drake_single_chain" if name == "ours_single_chain"
                                        else "rounded")
            inside = bool(np.all(Q @ A.T <= b + 1e-9))
            frac = float(np.mean(~np.asarray(checker.are_free(Q), bool)))
            row[name] = {"fraction": frac, "samples": int(len(Q)), "all_inside": inside,
                         "seconds": time.perf_counter() - t0}
        if k in exact:
            row["exact_rejection"] = {key: exact[k][key] for key in ("fraction", "kept", "wilson95")}
        rows.append(row)
        print(json.dumps(row), flush=True)
    out = {"generator": args.generator, "samples": args.samples, "mixing_steps": args.mixing_steps,
           "seed": args.seed, "regions": rows}
    for name in samplers:  # regions whose estimated fraction is above 1 % (epsilon), 5 %, 10 %
        f = [r[name]["fraction"] for r in rows]
        out[f"summary_{name}"] = {"regions": len(f), "median_fraction": float(np.median(f)),
                                  "mean_fraction": float(np.mean(f)),
                                  **{f"above_{t}": int(sum(x > t for x in f)) for t in (0.01, 0.05, 0.10)}}
    (HERE / f"sampler_bias-{args.generator}.json").write_text(json.dumps(out, indent=1) + "\n",
                                                               encoding="utf-8")


if __name__ == "__main__":
    main()
