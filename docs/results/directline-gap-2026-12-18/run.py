"""DirectLine against the paper: a paired experiment that separates the candidate explanations of the gap.

Issue 16: our DirectLine connects start and goal far less often than the paper's Table II (46 % with
``--quick`` regions, 2/9 at default fidelity, against 87 % single-arm). This script measures, on the same
scenes and region options as ``gcsbridge bench bridging --quick`` (protocol 2: the paper-calibrated seed
count,
seed 0, so trial ``t`` has the scene, seed count and start/goal regions of that command's trial ``t``):

1. **Collision-check resolution.** Every witness segment that DirectLine rejected (captured as DirectLine is
   called) is re-checked densely at ``--profile-step`` (1e-3 rad) with our sphere checker: the fraction of the
   segment in collision, the longest colliding run (rad), the number of runs and where they lie
   (``t`` in [0, 1]); whether coarser steps (Drake/OMPL-typical 0.05 rad, 0.1 and 0.2 rad) would have passed
   it; and a second, independent checker (python-fcl) on the same sphere geometry and on the Panda's
   collision meshes at ``--fcl-step``.
2. **Where the random seeds are.** Each trial's map is built twice, paired: ``uniform`` (the bench protocol:
   seeds uniform in the joint limits) and ``near_path`` (same scene, same start and goal regions, same number
   ``K`` of seeds; seeds ``q = q_s + u (q_g - q_s) + sigma * z`` with ``u ~ U(0, 1)``,
   ``z ~ N(0, I)``, ``sigma_l = --sigma * (Q_max,l - Q_min,l)``, draws outside the joint limits, in collision
   or inside the start/goal regions rejected). DirectLine and RRT-C (reference) run on both maps, each with
   the
   bench's random stream.
3. **Map fragmentation.** Every record carries ``N_R^init``, ``N_V^init`` and the mean region volume proxy
   (log of the inscribed-ball radius), so success can be related to fragmentation per trial.

One JSON line per (scene, trial, arm, strategy), and one per rejected segment, in ``--out``; resumable (done
``(scene, trial)`` are skipped). Single process, serial inflation. Run with
``OPENBLAS_NUM_THREADS=1 nice -n 5``.

    python docs/results/directline-gap-2026-12-18/run.py --scenes table_pick,table_under_pick,box,cage \
        --trials 5 --out docs/results/directline-gap-2026-12-18
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from gcsbridge.bench import bridging as bb
from gcsbridge.bench import harness
from gcsbridge.bridging import outer_loop
from gcsbridge.bridging.parallel import InflationTask, run_inflation_tasks
from gcsbridge.graph import RegionGraph
from gcsbridge.sets import HPolyhedron

STEPS = (0.025, 0.05, 0.1, 0.2)
"""Steps (rad) at which a rejected segment is re-checked on our interpolation grid: 0.025 is ours (half the
Panda checker's 0.05 resolution), 0.05 a common Drake ``edge_step_size``, 0.1 / 0.2 coarser."""


# --------------------------------------------------------------------------------------------- seeds
def near_path_seeds(checker, q_s, q_g, num: int, sigma: float, rng: np.random.Generator, exclude,
                    max_samples: int = 100_000, batch: int = 256) -> tuple[np.ndarray, int]:
    """``num`` collision-free seeds around the segment ``q_s -> q_g`` (see the module docstring)."""
    lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    scale = sigma * (hi - lo)
    out: list[np.ndarray] = []
    drawn = 0
    while len(out) < num and drawn < max_samples:
        u = rng.random((batch, 1))
        Q = q_s + u * (q_g - q_s) + scale * rng.standard_normal((batch, lo.shape[0]))
        drawn += batch
        Q = Q[np.all((Q >= lo) & (Q <= hi), axis=1)]
        if len(Q) == 0:
            continue
        ok = np.asarray(checker.are_free(Q), bool)
        for region in exclude:
            ok &= ~np.asarray(region.contains(Q), bool)
        out.extend(Q[ok][: num - len(out)])
    return (np.array(out) if out else np.empty((0, lo.shape[0]))), drawn


def near_path_map(problem, inflator, init, num: int, sigma: float, seed: int, trial: int) -> RegionGraph:
    """The ``near_path`` arm's initial map: the uniform map's start and goal regions plus ``num`` seeds."""
    base = list(init.inflations[:2])
    seeds, _ = near_path_seeds(problem.checker, problem.start, problem.goal, num, sigma,
                               np.random.default_rng(harness.trial_seed(seed, trial, 11)),
                               [r.region for r in base])
    dom = HPolyhedron.from_box(problem.checker.lower, problem.checker.upper)
    gen = np.random.default_rng(harness.trial_seed(seed, trial, 12))
    streams = gen.spawn(len(seeds)) if len(seeds) else []
    tasks = [InflationTask(index=k, path_index=k, seed=q, domain=dom, rng=streams[k])
             for k, q in enumerate(seeds)]
    outs = run_inflation_tasks(inflator, tasks, "serial", skip_invalid_seeds=True)
    made = base + [o.result for o in outs if o.result is not None]
    return RegionGraph([r.region for r in made], [np.asarray(r.seed, float) for r in made])


def region_stats(graph: RegionGraph) -> dict:
    """Chebyshev (inscribed-ball) radius of every region: a size proxy that needs no volume estimate."""
    radii = []
    for i in graph.ids():
        try:
            radii.append(float(graph.region(i).chebyshev_center()[1]))
        except Exception:  # noqa: BLE001 - a size proxy only
            pass
    r = np.array(radii) if radii else np.array([np.nan])
    return {"cheb_radius_median": float(np.median(r)), "cheb_radius_mean": float(np.mean(r))}


# --------------------------------------------------------------------------------------------- capture
class SegmentLog:
    """Wraps ``outer_loop.direct_line`` to record every witness segment DirectLine checked and its result."""

    def __init__(self) -> None:
        self.calls: list[tuple[np.ndarray, np.ndarray, float, bool]] = []
        self._orig = outer_loop.direct_line

    def __enter__(self):
        def wrapped(q_a, q_b, checker, step=None, **kw):
            out = self._orig(q_a, q_b, checker, step, **kw)
            self.calls.append((np.array(q_a, float), np.array(q_b, float), float(step), bool(out.success)))
            return out

        outer_loop.direct_line = wrapped
        return self

    def __exit__(self, *exc):
        outer_loop.direct_line = self._orig
        return False


def runs_of(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[(start, end_exclusive), ...]`` of the True runs of ``mask``."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def profile_segment(q_a, q_b, checker, fcl_checkers: dict, step: float, fcl_step: float) -> dict:
    """Dense collision profile of one segment (see the module docstring, item 1)."""
    L = float(np.linalg.norm(q_b - q_a))
    n = max(1, int(np.ceil(L / step))) + 1
    t = np.linspace(0.0, 1.0, n)
    Q = q_a + t[:, None] * (q_b - q_a)
    coll = ~np.asarray(checker.are_free(Q), bool)
    rs = runs_of(coll)
    dt_ = L / (n - 1)
    lens = [(e - s) * dt_ for s, e in rs]  # run length: number of colliding samples times spacing
    rec = {
        "length": L, "n_samples": int(n), "frac_collision": float(coll.mean()),
        "n_runs": len(rs), "longest_run": float(max(lens) if lens else 0.0),
        "total_run": float(sum(lens)),
        "runs_t": [[float(t[s]), float(t[e - 1])] for s, e in rs][:10],
        "endpoint_collision": [bool(coll[0]), bool(coll[-1])],
        "passes_at": {f"{h:g}": bool(checker.edge_free(q_a, q_b, h)) for h in STEPS},
    }
    nf = max(1, int(np.ceil(L / fcl_step))) + 1
    Qf = q_a + np.linspace(0.0, 1.0, nf)[:, None] * (q_b - q_a)
    ours = ~np.asarray(checker.are_free(Qf), bool)
    for name, fc in fcl_checkers.items():
        c = ~np.asarray(fc.are_free(Qf), bool)
        rs = runs_of(c)
        rec[f"fcl_{name}"] = {"step": L / (nf - 1), "frac_collision": float(c.mean()),
                              "longest_run": float(max([(e - s) * L / (nf - 1) for s, e in rs], default=0.0)),
                              "agree_with_spheres": float(np.mean(c == ours)), "free": bool(not c.any())}
    return rec


# --------------------------------------------------------------------------------------------- one trial
def run_arm(arm, graph, problem, inflator, config, trial, strategies, fcl_checkers, args, write):
    seed = int(config["seed"])
    options = bb.bridging_options(config)
    start_goal = bb._legs_connected(graph, (problem.start, problem.goal))
    base = {"arm": arm, "n_regions_init": len(graph), "n_components_init": graph.num_components,
            "start_goal_connected_init": bool(start_goal), **region_stats(graph)}
    if start_goal:
        write({"kind": "skip", **base})
        return
    for strategy in strategies:
        rng = np.random.default_rng(harness.trial_seed(seed, trial, 2))
        # "direct_line_nocap": DirectLine without --quick's cap of 20 pairs (max_iterations), same 120 s
        # budget
        opts = dataclasses.replace(options, max_iterations=None) if strategy.endswith("_nocap") else options
        algo = strategy.removesuffix("_nocap")
        t0, c0 = time.perf_counter(), time.thread_time()
        with SegmentLog() as seg:
            res = outer_loop.gcs_bridging(graph, problem.checker, inflator, strategy=algo, options=opts,
                                          executor="serial", rng=rng, start=problem.start, goal=problem.goal)
        outcomes: dict[str, int] = {}
        details: dict[str, int] = {}
        for p in res.pair_log:
            outcomes[p.outcome.value] = outcomes.get(p.outcome.value, 0) + 1
            if p.outcome.value == "no_path":
                key = p.detail.split(" (")[0]
                details[key] = details.get(key, 0) + 1
        write({"kind": "result", "strategy": strategy, "status": res.status.value,
               "success": bool(res.success),
               "delta_regions": res.num_added, "seconds": time.perf_counter() - t0,
               "cpu_seconds": time.thread_time() - c0, "pair_outcomes": outcomes, "no_path_details": details,
               "n_segments_checked": len(seg.calls), "n_segments_free": sum(c[3] for c in seg.calls),
               "pair_distances": [float(p.distance) for p in res.pair_log], **base})
        if strategy != "direct_line":  # segments are profiled for the bench's DirectLine only
            continue
        n_fcl = 0
        for k, (qa, qb, step, free) in enumerate(seg.calls):
            if free:
                continue
            use = fcl_checkers if n_fcl < args.fcl_max_segments else {}
            n_fcl += bool(use)
            prof = profile_segment(qa, qb, problem.checker, use, args.profile_step, args.fcl_step)
            write({"kind": "segment", "index": k, "checked_step": step, "arm": arm, **prof})


def run_trial(scene, trial, args, write):
    config = bb.make_config(scene, seed=0, quick=True)
    c0 = time.thread_time()
    problem, inflator, init, base = bb._trial_setup(config, trial)
    write({"kind": "trial", "num_random_seeds": base["num_random_seeds"],
           "cpu_seconds_uniform_map": time.thread_time() - c0, "config_hash": harness.config_hash(config)
           if hasattr(harness, "config_hash") else None})
    fcl_checkers = {}
    if args.fcl_step > 0:
        from gcsbridge.scenes import make_checker

        fcl_checkers = {"spheres": make_checker(problem.scene, backend="fcl", geometry="spheres"),
                        "meshes": make_checker(problem.scene, backend="fcl", geometry="meshes")}
    strategies = args.strategies.split(",")
    run_arm("uniform", init.graph, problem, inflator, config, trial, strategies, fcl_checkers, args, write)
    if args.sigma > 0:
        c0 = time.thread_time()
        graph = near_path_map(problem, inflator, init, int(base["num_random_seeds"]), args.sigma, 0, trial)
        write({"kind": "near_map", "cpu_seconds_map": time.thread_time() - c0})
        run_arm("near_path", graph, problem, inflator, config, trial, strategies, fcl_checkers, args, write)


def header(args) -> dict:
    def git(*a):
        return subprocess.run(["git", *a], capture_output=True, text=True).stdout.strip()

    commit = git("rev-parse", "--short=12", "HEAD")
    if git("status", "--porcelain", "--untracked-files=no", "--", "gcsbridge"):
        commit += "+dirty(gcsbridge)"
    return {"kind": "header", "command": " ".join(["python", *sys.argv]), "commit": commit,
            "machine": {"host": platform.node(), "cpus": os.cpu_count(), "python": platform.python_version(),
                        "numpy": np.__version__, "loadavg": list(os.getloadavg())},
            "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
            "options": vars(args) | {"out": str(args.out)},
            "region_options": "--quick (QUICK_IRIS_ZO), protocol 2 paper seed count, seed 0",
            "OPENBLAS_NUM_THREADS": os.environ.get("OPENBLAS_NUM_THREADS")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--scenes", default="table_pick,table_under_pick,box,cage")
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--first-trial", type=int, default=0)
    ap.add_argument("--strategies", default="direct_line,direct_line_nocap,rrtc")
    ap.add_argument("--sigma", type=float, default=0.1, help="near-path noise, fraction of each joint range "
                    "(0: uniform arm only)")
    ap.add_argument("--profile-step", type=float, default=1e-3)
    ap.add_argument("--fcl-step", type=float, default=0.02, help="python-fcl re-check step (0: none)")
    ap.add_argument("--fcl-max-segments", type=int, default=4,
                    help="python-fcl re-checks per DirectLine run (the first rejected segments, i.e. the "
                         "closest pairs; python-fcl checks ~100-400 configurations/s)")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    ap.add_argument("--name", default="results.jsonl")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / args.name
    done = set()
    if path.exists():
        for line in path.read_text().splitlines():
            r = json.loads(line)
            if r.get("kind") == "trial_done":
                done.add((r["scene"], r["trial"]))
    with open(path, "a", encoding="utf-8") as f:
        f.write(json.dumps(header(args)) + "\n")
        f.flush()
        for trial in range(args.first_trial, args.first_trial + args.trials):
            for scene in args.scenes.split(","):
                if (scene, trial) in done:
                    continue
                c0 = time.thread_time()

                def write(rec, scene=scene, trial=trial):
                    f.write(json.dumps({"scene": scene, "trial": trial, **rec}) + "\n")
                    f.flush()

                run_trial(scene, trial, args, write)
                write({"kind": "trial_done", "cpu_seconds": time.thread_time() - c0,
                       "loadavg": list(os.getloadavg()),
                       "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")})
                print(f"{scene} trial {trial}: {time.thread_time() - c0:.0f} CPU s", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
