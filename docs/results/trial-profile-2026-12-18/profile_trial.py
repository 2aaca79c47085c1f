"""Profile one full default-fidelity Table II trial (initial map + the three strategies), by stage.

Usage (from the repository root; single-threaded BLAS as the sweep runs)::

    OPENBLAS_NUM_THREADS=1 python docs/results/trial-profile-2026-12-18/profile_trial.py SCENE TRIAL \
        [--skip-covered] [--out DIR]

Runs ``gcsbridge.bench.bridging.bridging_trial`` (protocol 2, Drake's default IRIS-ZO options, 900 s budget
per strategy, as ``bench bridging --max-time 900`` runs it) under cProfile, writes the records
(``records-<tag>.jsonl``), the raw profile (``<tag>.pstats``) and a table of the CPU time by stage
(``<tag>.md``): each function's own time (cProfile's tottime; that of numpy, CVXPY and other code outside
gcsbridge handed up to its gcsbridge caller, :func:`attributed_times`) is given to the first stage whose
pattern matches its file and name (table ``STAGES``), so the stages add up to the profiled total. The
committed profiles are gzipped (``--tabulate FILE.pstats.gz`` re-tabulates one). ``--skip-covered`` runs the
same trial with ``BinaryInflationOptions.skip_covered_points=True`` (an ablation; not the paper's protocol).
"""
from __future__ import annotations

import argparse
import cProfile
import json
import pstats
import time
from pathlib import Path

from gcsbridge.bench.bridging import bridging_trial, make_config

STAGES = [  # (stage, substring of "file:function"); first match wins
    ("IRIS-ZO hit-and-run sampling", "sets.py:_hit_and_run"),
    ("IRIS-ZO hit-and-run sampling", "sets.py:sample_uniform"),
    ("IRIS-ZO hit-and-run sampling", "sets.py:_rounded"),
    ("collision checks (spheres, FK)", "collision/"),
    ("collision checks (spheres, FK)", "robots/"),
    ("IRIS-ZO other (bisection, planes, rounds)", "iris/"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "cvxpy"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "clarabel"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "scipy/optimize"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "_lp.py"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "ellipsoid"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "overlap.py"),
    ("convex programs (CVXPY, Clarabel, HiGHS: MVE, overlap LPs, witness QPs)", "witness"),
    ("RRT-Connect and path checks", "bridging/rrt.py"),
    ("RRT-Connect and path checks", "bridging/connect.py"),
    ("sets (HPolyhedron other)", "sets.py"),
    ("numpy / scipy other", "numpy"),
    ("numpy / scipy other", "scipy"),
    ("numpy / scipy other", "{"),
    ("rest (gcsbridge Python, networkx, ...)", ""),
]


def _own(file: str) -> bool:
    return "/gcsbridge/" in file and "/site-packages/" not in file


def attributed_times(stats: pstats.Stats) -> dict[tuple, float]:
    """Each function's own time, with the own time of every function outside gcsbridge (numpy, builtins,
    CVXPY, ...) handed up to its callers in proportion to the time it spent under each caller (cProfile's
    per-caller tottime), until it reaches a gcsbridge function; so ``A @ u`` inside the hit-and-run kernel
    counts for the kernel, not for "numpy". Time that never reaches gcsbridge stays with its own function."""
    raw = stats.stats
    out: dict[tuple, float] = {}
    pending = {f: v[2] for f, v in raw.items()}
    depth = 0
    while pending and depth < 50:
        nxt: dict[tuple, float] = {}
        for f, t in pending.items():
            if t <= 0:
                continue
            if _own(f[0]) or f not in raw or not raw[f][4]:
                out[f] = out.get(f, 0.0) + t
                continue
            callers = raw[f][4]
            tot = sum(c[2] for c in callers.values()) or sum(c[3] for c in callers.values())
            if tot <= 0:
                out[f] = out.get(f, 0.0) + t
                continue
            for cf, c in callers.items():
                w = (c[2] if sum(cc[2] for cc in callers.values()) > 0 else c[3]) / tot
                nxt[cf] = nxt.get(cf, 0.0) + t * w
        pending = nxt
        depth += 1
    for f, t in pending.items():
        out[f] = out.get(f, 0.0) + t
    return out


def stage_table(stats: pstats.Stats) -> list[tuple[str, float]]:
    per: dict[str, float] = {}
    for (file, _line, func), tt in attributed_times(stats).items():
        key = f"{file}:{func}"
        for name, pat in STAGES:
            if pat in key:
                per[name] = per.get(name, 0.0) + tt
                break
    return sorted(per.items(), key=lambda kv: -kv[1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("trial", type=int)
    ap.add_argument("--skip-covered", action="store_true")
    ap.add_argument("--strategies", default="direct_line,rrtc,hybrid")
    ap.add_argument("--out", default=str(Path(__file__).parent))
    ap.add_argument("--tabulate", metavar="PSTATS", help="only print the stage table of a saved profile")
    a = ap.parse_args()
    if a.tabulate:
        path = a.tabulate
        if path.endswith(".gz"):  # the committed profiles are gzipped
            import gzip
            import tempfile
            with gzip.open(path, "rb") as f, tempfile.NamedTemporaryFile(suffix=".pstats", delete=False) as g:
                g.write(f.read())
            path = g.name
        rows = stage_table(pstats.Stats(path))
        total = sum(v for _, v in rows)
        for k, v in rows:
            print(f"| {k} | {v:.1f} | {100 * v / total:.1f} % |")
        return
    bo = {"max_time": 900.0}
    if a.skip_covered:
        bo["binary_inflation"] = {"skip_covered_points": True}
    cfg = make_config(a.scene, bridging_options=bo)
    tag = f"{a.scene}-t{a.trial}" + ("-skipcovered" if a.skip_covered else "")
    out = Path(a.out)
    prof = cProfile.Profile(time.process_time)
    t0, c0 = time.perf_counter(), time.process_time()
    prof.enable()
    recs = list(bridging_trial(cfg, a.trial, a.strategies.split(",")))
    prof.disable()
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    with open(out / f"records-{tag}.jsonl", "w") as f:
        for r in recs:
            f.write(json.dumps(r) + "\n")
    prof.dump_stats(out / f"{tag}.pstats")
    st = pstats.Stats(str(out / f"{tag}.pstats"))
    rows = stage_table(st)
    total = sum(v for _, v in rows)
    lines = [f"# {tag}: CPU time by stage (cProfile, process CPU clock; time outside gcsbridge handed up to "
             "its caller)", "",
             f"wall {wall:.1f} s, CPU {cpu:.1f} s (profiled total {total:.1f} s, with cProfile's "
             "overhead)", "",
             "| stage | CPU s | share |", "|---|---|---|"]
    lines += [f"| {k} | {v:.1f} | {100 * v / total:.1f} % |" for k, v in rows]
    lines += ["", "| record | status | success | delta_regions | num_inflations | cpu_seconds |",
              "|---|---|---|---|---|---|"]
    for r in recs:
        lines.append(f"| {r.get('strategy', r.get('kind'))} | {r.get('status')} | {r.get('success')} | "
                     f"{r.get('delta_regions')} | {r.get('num_inflations')} | "
                     f"{r.get('cpu_seconds', 0):.1f} |")
    (out / f"{tag}.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
