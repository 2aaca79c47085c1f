"""What would close the chain of the captured pair? Inflate a few extra seeds on the bridge path and redo the
independent overlap search of ``analyse.py``.

Variants (the trial's own IRIS-ZO inflator, Drake's default options, and a copy with ``relax_margin=True``):

* ``mid``: midpoints ``k + 0.5`` of the path for ``k = 18 .. 24`` (a twice finer resampling there), default
  options;
* ``relaxed``: path points 19, 19.5 and 20 (where the path's clearance is below the 0.01 margin) with
  ``relax_margin=True``;
* ``both``.

Usage::

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=/work/sweep2 python docs/results/cage-chain-2026-12-22/what_if.py \
        docs/results/cage-chain-2026-12-22/capture_trial2.npz
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from analyse import bfs, bounding_box, region_rows, signed_depth  # same folder

from gcsbridge.bench import harness
from gcsbridge.bench.bridging import make_config, make_problem, make_trial_inflator
from gcsbridge.errors import InvalidInputError
from gcsbridge.sets import HPolyhedron


def path_point(Q: np.ndarray, s: float) -> np.ndarray:
    """The point at path parameter ``s`` (index ``floor(s)`` plus the fraction along the next segment)."""
    k = int(np.floor(s))
    t = s - k
    return Q[k] if t == 0 else Q[k] + t * (Q[k + 1] - Q[k])


def inflate_points(inflator, Q, params, domain, seed: int) -> dict:
    """Inflate at each path parameter; returns ``{s: (A, b) unit rows or None, seconds, reason}``."""
    out = {}
    streams = np.random.default_rng(seed).spawn(len(params))
    for s, rng in zip(params, streams):
        t0 = time.process_time()
        try:
            res = inflator.inflate(path_point(Q, s), domain, rng=rng)
            R = getattr(res, "region", res)
            n = np.linalg.norm(R.A, axis=1)
            out[s] = ((R.A / n[:, None], R.b / n), time.process_time() - t0, "")
        except InvalidInputError as exc:
            out[s] = (None, time.process_time() - t0, str(exc)[:80])
        print(
            f"  s={s}: {'region' if out[s][0] is not None else 'refused: ' + out[s][2]} "
            f"({out[s][1]:.1f} cpu s)",
            flush=True,
        )
    return out


def depth_matrix(regions: list) -> np.ndarray:
    """Signed depth of every pair (``analyse.signed_depth``), ``-inf`` where the bounding boxes are
    disjoint."""
    boxes = [bounding_box(R) for R in regions]
    N = len(regions)
    depth = np.full((N, N), -np.inf)
    for i in range(N):
        for j in range(i + 1, N):
            if np.all(boxes[i][0] <= boxes[j][1] + 1e-6) and np.all(boxes[j][0] <= boxes[i][1] + 1e-6):
                depth[i, j] = depth[j, i] = signed_depth([regions[i], regions[j]])[0]
    return depth


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("npz", type=Path)
    args = ap.parse_args()
    z = np.load(args.npz, allow_pickle=False)
    Q = z["path"]
    trial = int(z["trial"])
    cpu0 = time.process_time()
    config = make_config("cage")
    problem = make_problem("cage", np.random.default_rng(harness.trial_seed(0, trial, 0)))
    inflator = make_trial_inflator(config, problem)
    relaxed = copy.copy(inflator)
    relaxed.options = dataclasses.replace(inflator.options, relax_margin=True)
    domain = HPolyhedron.from_box(problem.checker.lower, problem.checker.upper)

    mid = [k + 0.5 for k in range(18, 25)]
    print("default options at the midpoints:", flush=True)
    got_mid = inflate_points(inflator, Q, mid, domain, seed=1)
    print("relax_margin=True at 19, 19.5, 20:", flush=True)
    got_rel = inflate_points(relaxed, Q, [19.0, 19.5, 20.0], domain, seed=2)

    gids = [int(i) for i in z["graph_ids"]]
    base = [region_rows(z["graph_A"], z["graph_b"], z["graph_rows"], k) for k in range(len(gids))]
    base += [
        region_rows(z["staged_A"], z["staged_b"], z["staged_rows"], k)
        for k in range(len(z["staged_rows"]) - 1)
    ]
    ia, ib = gids.index(int(z["pair"][0])), gids.index(int(z["pair"][1]))
    n0 = len(base)
    summary = {"cpu_seconds_inflation": None, "variants": {}}
    extra_all = [(f"mid{s}", v[0]) for s, v in got_mid.items() if v[0] is not None]
    extra_all += [(f"rel{s}", v[0]) for s, v in got_rel.items() if v[0] is not None]
    summary["cpu_seconds_inflation"] = time.process_time() - cpu0
    summary["refused"] = {f"mid{s}": v[2] for s, v in got_mid.items() if v[0] is None}
    summary["refused"].update({f"rel{s}": v[2] for s, v in got_rel.items() if v[0] is None})
    depth_all = depth_matrix(base + [r for _, r in extra_all])
    names = [n for n, _ in extra_all]
    for variant, keep in (
        ("none", []),
        ("mid", [n for n in names if n.startswith("mid")]),
        ("relaxed", [n for n in names if n.startswith("rel")]),
        ("both", names),
    ):
        idx = list(range(n0)) + [n0 + names.index(n) for n in keep]
        sub = depth_all[np.ix_(idx, idx)] >= -1e-7
        np.fill_diagonal(sub, False)
        reach = bfs(sub, ia)
        summary["variants"][variant] = {
            "added": keep,
            "connected": bool(ib in reach),
            "component_of_Ra": len(reach),
        }
        print(f"variant {variant}: +{keep}: R_a-R_b connected {ib in reach} (component of R_a: {len(reach)})")
    for n in names:
        cheb = signed_depth([extra_all[names.index(n)][1]])[0]
        print(f"  {n}: Chebyshev radius {cheb:.4f}")
        summary.setdefault("chebyshev", {})[n] = cheb
    summary["cpu_seconds_total"] = time.process_time() - cpu0
    out = args.npz.with_name(args.npz.stem + "_what_if.json")
    out.write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    print(f"cpu {summary['cpu_seconds_total']:.0f} s; summary {out}")


if __name__ == "__main__":
    main()
