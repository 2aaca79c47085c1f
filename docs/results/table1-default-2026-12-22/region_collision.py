"""Collision fraction of Table I regions by exact uniform sampling (rejection), independent of IRIS-ZO.

For each chosen region ``{q : A q <= b}`` of ``map-<generator>.npz``: the smaller (by volume) of two bounding
boxes, the axis-aligned one and the one aligned with the principal axes of the region's maximum-volume
inscribed ellipsoid, each from two LPs per axis (SciPy/HiGHS); uniform proposals in that box are kept when
``A q <= b`` holds, which makes the kept points exactly uniform in the region (no Markov chain, no mixing,
none of the generators' own samplers). Every kept point is checked with our sphere-model checker and with
Drake's ``SceneGraphCollisionChecker`` built from the same spheres (two engines). The box of a 14-D region is
much larger than the region (acceptance 1e-6 to 1e-4 here), so the count of kept points per region is small;
the script reports it with the Wilson 95 % interval, and pools the counts over the regions.

Writes ``region_collision-<generator>.json`` beside this script (``--out`` to change). Needs pydrake.

Usage::

    OPENBLAS_NUM_THREADS=1 python docs/results/table1-default-2026-12-22/region_collision.py \\
        --generator drake_iris_zo --regions 0-25 --proposals 10000000
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

from gcsbridge.bench.gcs import load_gcs_map
from gcsbridge.bench.iris_compat import bimanual_problem
from gcsbridge.iris.drake_adapter import build_drake_checker

HERE = Path(__file__).resolve().parent


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    mid = (p + z * z / (2 * n)) / d
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, mid - half), min(1.0, mid + half))


def bounding_box(A: np.ndarray, b: np.ndarray, axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """min and max of ``v . q`` over the region for every column ``v`` of ``axes`` (2 LPs each)."""
    lo, hi = [], []
    for v in axes.T:
        r1 = linprog(v, A_ub=A, b_ub=b, bounds=(None, None), method="highs")
        r2 = linprog(-v, A_ub=A, b_ub=b, bounds=(None, None), method="highs")
        if r1.status != 0 or r2.status != 0:
            raise RuntimeError(f"bounding LP failed: {r1.message} / {r2.message}")
        lo.append(r1.fun)
        hi.append(-r2.fun)
    return np.array(lo), np.array(hi)


def parse_regions(text: str, n: int) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, c = part.split("-")
            out.extend(range(int(a), int(c) + 1))
        elif part.strip():
            out.append(int(part))
    bad = [k for k in out if not 0 <= k < n]
    if bad:
        raise SystemExit(f"region indices {bad} out of range 0..{n - 1}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--generator", default="iris_zo")
    ap.add_argument("--regions", default="0-25", help="indices, e.g. 0-25,44")
    ap.add_argument("--proposals", type=int, default=10_000_000, help="box proposals per region")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    m = load_gcs_map(HERE / f"map-{args.generator}.npz")
    regions = parse_regions(args.regions, len(m.regions))
    problem = bimanual_problem()
    ours_checker = problem.checker
    drake = build_drake_checker(ours_checker)
    rng = np.random.default_rng(args.seed)
    rows = []
    t_all = time.perf_counter()
    for k in regions:
        t0 = time.perf_counter()
        R = m.regions[k]
        A, b = np.asarray(R.A, float), np.asarray(R.b, float)
        E = R.max_volume_inscribed_ellipsoid()
        _, V = np.linalg.eigh(np.asarray(E.metric, float))
        boxes = {"axis-aligned": np.eye(A.shape[1]), "ellipsoid axes": V}
        best = None
        for name, axes in boxes.items():
            lo, hi = bounding_box(A, b, axes)
            logvol = float(np.sum(np.log(hi - lo)))
            if best is None or logvol < best[0]:
                best = (logvol, name, axes, lo, hi)
        _, box_name, axes, lo, hi = best
        kept = []
        left = args.proposals
        while left > 0:
            n = min(left, 500_000)
            X = rng.uniform(lo, hi, size=(n, len(lo))) @ axes.T
            kept.append(X[np.all(X @ A.T <= b, axis=1)])
            left -= n
        Q = np.vstack(kept)
        ours = np.asarray(ours_checker.are_free(Q), bool) if len(Q) else np.zeros(0, bool)
        theirs = np.array([drake.CheckConfigCollisionFree(q) for q in Q], bool)
        c = int((~ours).sum())
        lo_ci, hi_ci = wilson(c, len(Q))
        rows.append({"region": k, "initial": k < len(problem.seeds), "box": box_name,
                     "proposals": args.proposals, "kept": int(len(Q)), "colliding_ours": c,
                     "colliding_drake": int((~theirs).sum()), "disagreements": int((ours != theirs).sum()),
                     "fraction": c / len(Q) if len(Q) else None, "wilson95": [lo_ci, hi_ci],
                     "seconds": time.perf_counter() - t0})
        print(json.dumps(rows[-1]), flush=True)
    kept = sum(r["kept"] for r in rows)
    coll = sum(r["colliding_ours"] for r in rows)
    out = {"generator": args.generator, "map": f"map-{args.generator}.npz", "seed": args.seed,
           "proposals_per_region": args.proposals, "regions": rows,
           "pooled": {"kept": kept, "colliding": coll, "fraction": coll / kept if kept else None,
                      "wilson95": list(wilson(coll, kept)),
                      "regions_with_a_colliding_point": sum(r["colliding_ours"] > 0 for r in rows),
                      "regions_with_no_kept_point": sum(r["kept"] == 0 for r in rows)},
           "disagreements": sum(r["disagreements"] for r in rows),
           "seconds": time.perf_counter() - t_all}
    path = args.out or HERE / f"region_collision-{args.generator}.json"
    path.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(json.dumps({k: v for k, v in out.items() if k != "regions"}, indent=1))


if __name__ == "__main__":
    main()
