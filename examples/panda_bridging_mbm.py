"""GCS-Bridging end to end on the Panda MotionBenchMaker sample problems (Section IV.C protocol, small scale).

For each scene family and each shipped problem (in order) until ``trials`` usable trials are found:

1. build the initial map with :func:`gcsbridge.bridging.initial_map.build_initial_map` — IRIS-ZO regions at
   the start, the goal and ``num_random_seeds`` random collision-free seeds;
2. if start and goal are already connected, count the trial as an initialization failure and exclude it (as
   the paper's Table II does);
3. otherwise run the three strategies (``direct_line``, ``rrtc``, ``hybrid``) on the identical initial map
   with the identical random stream, stopping as soon as start and goal are connected (the paper's success
   criterion), and record success, regions added, ``[O, R, I]`` and the ``R + I + C`` time split.

IRIS-ZO runs with modest options (one outer iteration, few particles) so that a full run over the seven
families takes minutes on two cores; the regions are then smaller and less certain than with Drake's defaults.

Run ``python examples/panda_bridging_mbm.py OUT_DIR [--full]``; writes ``panda_bridging_mbm.json`` and
``panda_bridging_mbm.md`` (and ``panda_bridging_mbm.png``). ``main()`` without ``full`` is a quick smoke run
(one family, one trial, DirectLine only).
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from gcsbridge.bridging import GcsBridgingOptions, LocalRRTCOptions, gcs_bridging
from gcsbridge.bridging.initial_map import build_initial_map
from gcsbridge.iris.zo import IrisZoInflator, IrisZoOptions
from gcsbridge.rrt import RRTConnectOptions
from gcsbridge.scenes.generators import make_checker
from gcsbridge.scenes.mbm import load_mbm_problems, mbm_scene_names

MODEST_IRIS_ZO = IrisZoOptions(max_iterations=1, num_particles=200, epsilon=0.05,
                               max_iterations_separating_planes=8, mixing_steps=20, relax_margin=True)
"""IRIS-ZO options of this run: one outer iteration, 200 particles, epsilon 0.05, 8 inner rounds (about 1–2 s
per region on one core; the regions pass IRIS-ZO's statistical test). ``relax_margin=True`` (Drake's option)
because bridge-path points and random seeds may lie closer than ``configuration_space_margin`` to an
obstacle."""

BRIDGING = GcsBridgingOptions(
    local_rrtc=LocalRRTCOptions(n_maxiter=3, n_restart=2, witness_step=0.02, max_witness_repairs=50,
                                rrt=RRTConnectOptions(max_iterations=1500, max_seconds=4.0)),
    stop_when_start_goal_connected=True,
    max_time=120.0,
)
"""Stop when start and goal connect; at most 120 s per strategy and trial (checked between pairs). Witness
points of sampled regions may sit in collision, so the Eq. (6) repair may retract them up to 1 rad towards the
seed."""


def run_trial(problem, strategies, *, num_random_seeds: int, rng: int, executor="serial") -> dict:
    """Initial map + every strategy on one MotionBenchMaker problem; returns a JSON-able record."""
    checker = make_checker(problem)
    inflator = IrisZoInflator(checker, MODEST_IRIS_ZO)
    start, goal = np.asarray(problem.start, float), np.asarray(problem.goals[0], float)
    init = build_initial_map(checker, start, goal, inflator, num_random_seeds=num_random_seeds, rng=rng,
                             executor=executor)
    rec = {"problem": problem.name, "n_regions_init": init.num_regions,
           "n_components_init": init.num_components,
           "seconds_initial_map": init.seconds}
    if init.start_goal_connected:
        rec["skipped"] = "already_connected"
        return rec
    rec["results"] = {}
    for strategy in strategies:
        res = gcs_bridging(init.graph, checker, inflator, strategy=strategy, options=BRIDGING,
                           executor=executor, rng=rng + 1, start=start, goal=goal)
        rec["results"][strategy] = {
            "status": res.status.value, "success": bool(res.success), "delta_regions": res.num_added,
            "n_components_final": res.num_components_after, "iterations_ORI": res.iterations.as_list(),
            "seconds": res.times.total, "seconds_RIC": list(res.times.as_tuple()),
            "num_inflations": res.num_inflations,
            "outcomes": [p.outcome.value for p in res.pair_log],
            "details": [p.detail for p in res.pair_log],
        }
    return rec


def summarize(records: list[dict], strategies) -> str:
    """A Markdown table in Table II's columns (success/trials excludes already-connected trials)."""
    lines = ["| scene | strategy | N_R init | N_V init | ΔN_R mean | success/trials | time median (s) | "
             "[O,R,I] sum | R+I+C (s) |", "|---|---|---|---|---|---|---|---|---|"]
    by_scene: dict[str, list[dict]] = {}
    for r in records:
        by_scene.setdefault(r["scene"], []).append(r)
    for scene, recs in by_scene.items():
        used = [r for r in recs if "results" in r]
        skipped = len(recs) - len(used)
        for s in strategies:
            rs = [r["results"][s] for r in used if s in r["results"]]
            if not rs:
                lines.append(f"| {scene} | {s} | – | – | – | 0/0 (skipped {skipped}) | – | – | – |")
                continue
            nr = np.mean([r["n_regions_init"] for r in used])
            nv = np.mean([r["n_components_init"] for r in used])
            succ = sum(x["success"] for x in rs)
            dn = np.mean([x["delta_regions"] for x in rs])
            t = np.median([x["seconds"] for x in rs])
            ori = np.sum([x["iterations_ORI"] for x in rs], axis=0).tolist()
            ric = np.sum([x["seconds_RIC"] for x in rs], axis=0)
            lines.append(f"| {scene} | {s} | {nr:.1f} | {nv:.1f} | {dn:.2f} | {succ}/{len(rs)} (skipped "
                         f"{skipped}) | {t:.1f} | {ori} | {ric[0]:.1f}+{ric[1]:.1f}+{ric[2]:.1f} |")
    return "\n".join(lines) + "\n"


def main(out_dir: str | Path = ".", *, full: bool = False, scenes=None, trials: int = 1,
         num_random_seeds: int = 8, strategies=None, rng: int = 0, executor="serial") -> Path:
    """Run the protocol; write the JSON records, a Markdown summary and a bar chart; return the JSON path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if scenes is None:
        scenes = mbm_scene_names() if full else ("table_pick",)
    if strategies is None:
        strategies = ("direct_line", "rrtc", "hybrid") if full else ("direct_line",)
    max_problems = None
    if not full:  # smoke run: few seeds, at most two problems
        num_random_seeds = min(num_random_seeds, 2)
        max_problems = 2
    records = []
    t0 = time.perf_counter()
    for scene in scenes:
        used = 0
        for k, problem in enumerate(load_mbm_problems(scene)[:max_problems]):
            if used >= trials:
                break
            rec = run_trial(problem, strategies, num_random_seeds=num_random_seeds, rng=rng + 1000 * k,
                            executor=executor)
            rec["scene"] = scene
            records.append(rec)
            used += "results" in rec
            print(json.dumps(rec), flush=True)
    md = summarize(records, strategies)
    md += f"\nTotal wall time: {time.perf_counter() - t0:.0f} s.\n"
    (out / "panda_bridging_mbm.md").write_text(md)
    path = out / "panda_bridging_mbm.json"
    path.write_text(json.dumps(records, indent=1))
    # bar chart: regions added per scene and strategy (failures hatched)
    fig, ax = plt.subplots(figsize=(8, 3.5))
    names = sorted({r["scene"] for r in records})
    width = 0.8 / max(1, len(strategies))
    for si, s in enumerate(strategies):
        for ni, n in enumerate(names):
            rs = [r["results"][s] for r in records if r["scene"] == n and "results" in r]
            if not rs:
                continue
            ok = all(x["success"] for x in rs)
            ax.bar(ni + si * width, np.mean([x["delta_regions"] for x in rs]), width, color=f"C{si}",
                   hatch=None if ok else "//", label=s if ni == 0 else None)
    ax.set_xticks(np.arange(len(names)) + 0.4 - width / 2, names, rotation=20, fontsize=8)
    ax.set_ylabel("regions added (ΔN_R)")
    ax.set_title("GCS-Bridging on the Panda MBM sample problems (hatched: not all trials succeeded)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "panda_bridging_mbm.png", dpi=120)
    plt.close(fig)
    print(md)
    return path


if __name__ == "__main__":  # pragma: no cover
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    main(args[0] if args else ".", full="--full" in sys.argv)
