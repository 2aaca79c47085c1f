"""``gcsbridge bench overlap``: region-graph construction (Algorithm 1, line 3) and pair ranking (line 8).

For each size ``N`` (default 10, 30, 100, 300) it draws ``N`` random bounded polytopes in ``dim`` (7)
dimensions with ``faces`` (30) rows each, around centres uniform in ``[-spread, spread]^dim``, and reports:

* ``RegionGraph(regions)``: seconds, bounding-box LPs, intersection LPs, pairs pruned (no LP), edges,
  components; the same with the optional certificate prefilter (``prefilter=True``, columns ``PF``);
* the naive SciPy path for ``N <= --baseline-max`` (``linprog`` for every LP, no prefilter);
* ``rank_cross_component_pairs(max_pairs=10)``: seconds, QPs solved, QPs pruned;
* when ``pydrake`` is importable, Drake's ``ComputePairwiseIntersections`` on the same sets in the same run,
  with 1 thread and with Drake's default (2 threads): seconds, whether the edge sets are equal, time ratio.

Every run starts from fresh polytope objects (no cached boxes). Results go to ``<out>/overlap.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from ..graph import RegionGraph
from ..overlap import pairwise_intersections_with_stats
from ..sets import HPolyhedron
from ..typing import as_rng

__all__ = ["add_arguments", "run", "random_polytopes"]


def random_polytopes(n: int, dim: int = 7, faces: int = 30, *, rng=None, spread: float = 2.0,
                     min_offset: float = 0.5, max_offset: float = 1.5) -> list[HPolyhedron]:
    """``n`` bounded random polytopes with ``faces`` rows each.

    Each has a centre ``c ~ U[-spread, spread]^dim``; its normals are a randomly rotated fan of ``dim + 1``
    directions that positively span ``R^dim`` (so it is bounded) plus ``faces - dim - 1`` random unit normals,
    at distances ``U[min_offset, max_offset]`` from ``c``.
    """
    gen = as_rng(rng)
    if faces < dim + 1:
        raise ValueError(f"random_polytopes: need faces >= dim + 1 = {dim + 1}, got {faces}")
    out = []
    for _ in range(n):
        c = gen.uniform(-spread, spread, dim)
        Qm, R = np.linalg.qr(gen.standard_normal((dim, dim)))
        Qm = Qm * np.sign(np.diag(R))
        fan = (np.vstack([np.eye(dim), -np.ones((1, dim)) / np.sqrt(dim)]) if dim > 1
               else np.array([[1.0], [-1.0]]))
        fan = fan @ Qm.T
        extra = gen.standard_normal((faces - fan.shape[0], dim))
        extra /= np.linalg.norm(extra, axis=1)[:, None]
        A = np.vstack([fan, extra])
        out.append(HPolyhedron(A, A @ c + gen.uniform(min_offset, max_offset, A.shape[0])))
    return out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--sizes", type=str, default="10,30,100,300", help="comma-separated region counts")
    parser.add_argument("--dim", type=int, default=7, help="ambient dimension")
    parser.add_argument("--faces", type=int, default=30, help="rows per polytope")
    parser.add_argument("--spread", type=float, default=2.0, help="centres uniform in [-spread, spread]^dim")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--repeats", type=int, default=3,
                        help="timing repeats for N <= 100 (the minimum is reported; N > 100 runs once)")
    parser.add_argument("--baseline-max", type=int, default=100, help="run the naive SciPy path up to this N")
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even if installed")
    parser.add_argument("--rank-spread", type=float, default=6.0,
                        help="spread of the sparser sets used for the ranking benchmark (many components)")
    parser.add_argument("--rank-pairs", type=int, default=10, help="max_pairs of the ranking benchmark")
    parser.add_argument("--quick", action="store_true", help="sizes 10,30,100 only")
    parser.add_argument("--out", type=Path, default=Path("gcsbridge-out/bench"),
                        help="folder for overlap.json")


def _fresh(regions):
    return [HPolyhedron(R.A, R.b) for R in regions]


def _time(fn, repeats):
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def _drake(regions, threads):
    from pydrake.common import Parallelism
    from pydrake.geometry.optimization import ComputePairwiseIntersections, HPolyhedron as DHP

    sets = [DHP(R.A, R.b) for R in regions]
    edges, _ = ComputePairwiseIntersections(sets, [], preprocess_bbox=True, parallelism=Parallelism(threads))
    return sorted({(min(i, j), max(i, j)) for i, j in edges})


def run(args: argparse.Namespace) -> int:
    sizes = [10, 30, 100] if args.quick else [int(s) for s in args.sizes.split(",") if s.strip()]
    have_drake = False
    if not args.no_drake:
        try:
            import pydrake.geometry.optimization  # noqa: F401

            have_drake = True
        except ImportError:
            print("pydrake not importable: Drake columns skipped")
    rows = []
    print(f"gcsbridge bench overlap: dim={args.dim}, faces={args.faces}, spread={args.spread}, "
          f"seed={args.seed}")
    hdr = (f"{'N':>5} {'edges':>6} {'comp':>5} {'ours s':>8} {'boxLP':>6} {'LPs':>6} {'pruned':>7} "
           f"{'PF s':>8} {'PF LPs':>8} {'scipy s':>8} {'rank s':>7} {'QPs':>5} {'QPprun':>7}")
    if have_drake:
        hdr += f" {'drake1 s':>9} {'drake2 s':>9} {'same':>5} {'ours/d1':>8} {'ours/d2':>8}"
    print(hdr)
    warm = random_polytopes(6, args.dim, args.faces, rng=1, spread=args.spread)  # first-call costs, untimed
    RegionGraph(_fresh(warm)).rank_cross_component_pairs(max_pairs=2)
    RegionGraph(_fresh(warm), prefilter=True)
    if have_drake:
        _drake(warm, 1)
    for N in sizes:
        reps = args.repeats if N <= 100 else 1
        base = random_polytopes(N, args.dim, args.faces, rng=np.random.default_rng([args.seed, N]),
                                spread=args.spread)
        row: dict = {"N": N, "dim": args.dim, "faces": args.faces}
        t, G = _time(lambda: RegionGraph(_fresh(base)), reps)
        row.update(seconds=t, num_box_lps=G.num_box_lps, num_lps=G.num_lps, num_pairs=N * (N - 1) // 2,
                   num_pairs_pruned=G.num_pairs_pruned, num_edges=len(G.edges()),
                   num_components=G.num_components)
        t2, G2 = _time(lambda: RegionGraph(_fresh(base), prefilter=True), reps)
        assert G2.edges() == G.edges(), "prefilter changed the edge set"
        row.update(seconds_prefilter=t2, num_lps_prefilter=G2.num_lps)
        if N <= args.baseline_max:
            t3, (e3, _) = _time(lambda: pairwise_intersections_with_stats(_fresh(base), solver="scipy",
                                                                            prefilter=False), 1)
            row.update(seconds_scipy=t3, scipy_edges_equal=e3 == G.edges())
        t4, ranked = _time(lambda: G.copy().rank_cross_component_pairs(max_pairs=10), 1)
        Gr = G.copy()
        Gr.rank_cross_component_pairs(max_pairs=10)
        row.update(seconds_rank=t4, num_qps=Gr.num_qps, num_qps_pruned=Gr.num_qps_pruned,
                   num_cross_pairs=Gr.num_qps + Gr.num_qps_pruned)
        if have_drake:
            td1, ed1 = _time(lambda: _drake(base, 1), reps)
            td2, ed2 = _time(lambda: _drake(base, 2), reps)
            row.update(seconds_drake_1thread=td1, seconds_drake_2threads=td2,
                       drake_edges_equal=ed1 == G.edges(),
                       num_drake_edges=len(ed1), ratio_ours_over_drake_1thread=t / td1,
                       ratio_ours_over_drake_2threads=t / td2)
            if ed1 != G.edges():
                a, b = set(G.edges()), set(ed1)
                row.update(only_ours=sorted(a - b)[:20], only_drake=sorted(b - a)[:20])
        rows.append(row)
        line = (f"{N:>5} {row['num_edges']:>6} {row['num_components']:>5} {t:>8.3f} {row['num_box_lps']:>6} "
                f"{row['num_lps']:>6} {row['num_pairs_pruned']:>7} {t2:>8.3f} {row['num_lps_prefilter']:>8} "
                f"{row.get('seconds_scipy', float('nan')):>8.3f} {t4:>7.3f} {row['num_qps']:>5} "
                f"{row['num_qps_pruned']:>7}")
        if have_drake:
            line += (f" {td1:>9.3f} {td2:>9.3f} {str(row['drake_edges_equal']):>5} "
                     f"{t / td1:>8.2f} {t / td2:>8.2f}")
        print(line, flush=True)
    # ranking (Algorithm 1 line 8) on sparser sets with many components: QPs solved vs all cross pairs
    print(f"\nrank_cross_component_pairs(max_pairs={args.rank_pairs}) on sets with spread={args.rank_spread}")
    print(f"{'N':>5} {'comp':>5} {'cross':>7} {'QPs':>5} {'pruned':>7} {'rank s':>7} {'2nd call s':>10} "
          f"{'best d':>8}")
    rank_rows = []
    for N in [n for n in sizes if n <= 300]:
        base = random_polytopes(N, args.dim, args.faces, rng=np.random.default_rng([args.seed, N, 1]),
                                spread=args.rank_spread)
        G = RegionGraph(base)
        t0 = time.perf_counter()
        L = G.rank_cross_component_pairs(max_pairs=args.rank_pairs)
        t1 = time.perf_counter()
        n_qps = G.num_qps
        G.rank_cross_component_pairs(max_pairs=args.rank_pairs)  # cached witness pairs
        t2 = time.perf_counter()
        assert G.num_qps == n_qps, "the second call should solve no new QP"
        cross = (N * N - sum(len(c) ** 2 for c in G.components())) // 2
        rr = {"N": N, "num_components": G.num_components, "num_cross_pairs": cross, "num_qps": G.num_qps,
              "num_qps_pruned_first_call": cross - G.num_qps, "seconds_rank": t1 - t0,
              "seconds_rank_cached": t2 - t1, "best_distance": L[0].distance if L else None}
        rank_rows.append(rr)
        print(f"{N:>5} {G.num_components:>5} {cross:>7} {G.num_qps:>5} {cross - G.num_qps:>7} "
              f"{t1 - t0:>7.3f} {t2 - t1:>10.3f} {(L[0].distance if L else float('nan')):>8.3f}", flush=True)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "overlap.json"
    meta = {"python": platform.python_version(), "machine": platform.machine(), "args": {
        k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items()}}
    path.write_text(json.dumps({"meta": meta, "rows": rows, "rank_rows": rank_rows}, indent=2))
    print(f"wrote {path}")
    return 0
