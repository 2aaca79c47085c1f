"""``gcsbridge bench iris-compat``: the paper's Table I (Section IV.B) — GCS-Bridging with different region
generators on the bimanual KUKA iiwa shelves scene (14 DoF; Marcucci et al. 2023).

For each region generator (IRIS-ZO, ours; Drake's ``IrisZo`` and ``IrisNp2`` when pydrake is installed):

1. inflate a region at each of the same seeds — the 4 milestones and the 22 seeds of
   :func:`gcsbridge.scenes.bimanual_shelves_scene` (26, as in the paper) — and time it (``T_inflate``);
2. run GCS-Bridging (Algorithm 1, RRT-C strategy, inflation batches of 8 as in the paper) until the map has
   one component, or until the budget (``--max-time`` s per generator) is spent;
3. plan through the 4 milestones (q0 -> q1 -> q2 -> q3) with GCS trajectory optimization, cost ``L + T``
   (Eq. 11), velocity limits 0.6 x the iiwa limits (as in Marcucci et al.).

Columns (Table I): ``N_R init -> final``, ``N_V init -> final``, ``T_inflate`` (min), ``[O, R, I]``,
``T_bridge [R + I + C]`` (min), GCS cost ``L + T``. Results go to ``--out/table1.json`` and ``table1.md``; a
generator already in ``table1.json`` for the same configuration is not run again (delete the file to rerun).

This experiment is long at the paper's fidelity (their Table I: 20 min to 8 h of inflation per generator on 16
cores); ``--quick`` uses small IRIS budgets and a 10-minute bridging budget.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, InvalidInputError
from .harness import Progress, config_hash, to_jsonable

__all__ = ["INFLATORS", "available", "inflator_options", "run_generator", "format_table1", "add_arguments",
           "run", "PAPER_TABLE_I"]

logger = logging.getLogger(__name__)

INFLATORS = ("iris_zo", "drake_iris_zo", "drake_iris_np2")
LABELS = {"iris_zo": "IRIS-ZO (gcsbridge)", "drake_iris_zo": "IRIS-ZO (Drake)",
          "drake_iris_np2": "IRIS-NP2 (Drake)"}

PAPER_TABLE_I = {
    "IRIS-NP": {"N_R": (24, 30), "N_V": (8, 1), "T_inflate": 507.70, "ORI": (5, 14, 5),
                "T_bridge": (3.13, 159.85, 0.92), "cost": 23.94},
    "IRIS-NP2": {"N_R": (24, 28), "N_V": (6, 1), "T_inflate": 180.35, "ORI": (4, 7, 4),
                 "T_bridge": (0.73, 106.40, 0.20), "cost": 19.26},
    "IRIS-ZO": {"N_R": (25, 87), "N_V": (17, 1), "T_inflate": 20.82, "ORI": (16, 102, 28),
                "T_bridge": (35.65, 110.19, 83.53), "cost": 34.29},
    "IRIS-ZO-CUDA": {"N_R": (25, 90), "N_V": (18, 1), "T_inflate": 2.28, "ORI": (17, 57, 28),
                     "T_bridge": (22.75, 24.91, 116.39), "cost": 31.34},
}
"""The paper's Table I (times in minutes)."""


def available() -> list[str]:
    """The generators of Table I that can run here (the Drake ones need pydrake)."""
    from ..iris.registry import available_inflators

    have = set(available_inflators())
    return [n for n in INFLATORS if n in have]


def inflator_options(quick: bool) -> dict:
    """IRIS options of the run: Drake's defaults (high fidelity), or small budgets with ``quick``."""
    if quick:
        from .bridging import QUICK_IRIS_ZO

        return dict(QUICK_IRIS_ZO)
    return {}


def run_generator(name: str, *, quick: bool = False, max_time: float | None = None, batch_size: int = 8,
                  seed: int = 0, executor: Any = "serial", gcs: bool = True, progress: bool = True,
                  save_map: Path | None = None, drake_gcs: bool = False) -> dict:
    """One row of Table I for the region generator ``name``; returns a JSON-ready dict.

    ``save_map``: write the bridged map, the 4 milestones and the velocity bounds of the GCS stage to this
    ``.npz`` file (:func:`gcsbridge.bench.gcs.save_gcs_map`; replay it with
    ``gcsbridge bench gcs --map FILE``). ``drake_gcs``: also time Drake's ``GcsTrajectoryOptimization`` on the
    same map and legs, in this process (:func:`gcsbridge.bench.gcs.compare_waypoint_gcs`; the row gets a
    ``gcs_compare`` record).
    """
    from ..bridging import BinaryInflationOptions, GcsBridgingOptions, gcs_bridging
    from ..gcs import GcsTrajoptOptions, solve_gcs_trajopt
    from ..graph import RegionGraph
    from ..iris.base import as_inflation_result
    from ..iris.registry import make_inflator
    from ..robots import load_robot
    from ..scenes import bimanual_shelves_scene, make_checker
    from ..sets import HPolyhedron

    scene = bimanual_shelves_scene()
    checker = make_checker(scene)
    opts = inflator_options(quick)
    if name.startswith("drake_"):
        from ..iris.zo import IrisZoOptions

        inflator = make_inflator(name, checker, options=IrisZoOptions(**opts))
    else:
        inflator = make_inflator(name, checker, **opts)
    milestones = [np.asarray(scene.start, float)] + [np.asarray(g, float) for g in scene.goals]
    seeds = np.vstack(milestones + list(np.asarray(scene.seeds, float)))
    domain = HPolyhedron.from_box(checker.lower, checker.upper)
    streams = np.random.default_rng(seed).spawn(len(seeds) + 2)

    # 1. initial inflations (T_inflate)
    t0 = time.perf_counter()
    regions, used, failed = [], [], 0
    bar = Progress(len(seeds), f"{name} inflate", enabled=progress)
    for s, g in zip(seeds, streams):
        try:
            r = as_inflation_result(inflator.inflate(s, domain, rng=g), s, name)
        except InvalidInputError as exc:  # a seed in collision for this checker
            logger.warning("%s: seed not inflated: %s", name, exc)
            failed += 1
        else:
            regions.append(r.region)
            used.append(s)
        bar.update()
    bar.close()
    t_inflate = time.perf_counter() - t0
    graph = RegionGraph(regions, used)
    n_r0, n_v0 = len(graph), graph.num_components

    # 2. GCS-Bridging until one component (or the budget)
    if max_time is None and quick:
        max_time = 600.0
    options = GcsBridgingOptions(binary_inflation=BinaryInflationOptions(batch_size=batch_size),
                                 max_time=max_time)
    res = gcs_bridging(graph, checker, inflator, strategy="rrtc", options=options, executor=executor,
                       rng=streams[-2])
    row: dict[str, Any] = {
        "generator": name, "label": LABELS.get(name, name), "quick": quick, "seeds": len(seeds),
        "failed_seeds": failed, "N_R": [n_r0, res.num_regions_after], "N_V": [n_v0, res.num_components_after],
        "T_inflate_s": t_inflate, "ORI": [res.iterations.outer, res.iterations.rrt, res.iterations.inflation],
        "T_bridge_s": [res.times.rrt, res.times.inflation, res.times.connectivity], "bridging_status":
            res.status.value,
    }

    # 3. GCS through the 4 milestones
    row["cost"] = None
    row["gcs_status"] = "not run"
    g = res.graph
    ids = g.ids()
    index = {i: k for k, i in enumerate(ids)}
    robot = load_robot(scene.robot)
    vmax = 0.6 * np.asarray(robot.velocity_limits, float)
    if save_map is not None:
        from .gcs import save_gcs_map

        save_gcs_map(save_map, [g.region(i) for i in ids], [(index[i], index[j]) for i, j in g.edges()],
                     np.vstack(milestones), velocity_lower=-vmax, velocity_upper=vmax,
                     meta={"scene": scene.name, "generator": name, "quick": quick, "seed": seed,
                           "max_time": max_time, "batch_size": batch_size,
                           "bridging_status": res.status.value,
                           "N_R": row["N_R"], "N_V": row["N_V"], "order": 3,
                           "velocity": "0.6 x iiwa velocity limits", "command": " ".join(sys.argv)})
        row["map_file"] = str(save_map)
    if gcs:
        topts = GcsTrajoptOptions(order=3, velocity_lower=tuple(-vmax), velocity_upper=tuple(vmax))
        t0 = time.perf_counter()
        try:
            tr = solve_gcs_trajopt([g.region(i) for i in ids], milestones[0], goals=milestones[1:],
                                   options=topts, edges=[(index[i], index[j]) for i, j in g.edges()],
                                   rng=streams[-1])
            row["gcs_status"] = tr.status.value
            row["cost"] = float(tr.cost) if tr.trajectory is not None else None
        except InvalidInputError as exc:  # a milestone outside every region
            row["gcs_status"] = f"error: {exc}"
        row["T_gcs_s"] = time.perf_counter() - t0
    if drake_gcs:
        from .gcs import compare_waypoint_gcs

        row["gcs_compare"] = compare_waypoint_gcs([g.region(i) for i in ids],
                                                  [(index[i], index[j]) for i, j in g.edges()],
                                                  np.vstack(milestones), GcsTrajoptOptions(
                                                      order=3, velocity_lower=tuple(-vmax),
                                                      velocity_upper=tuple(vmax)), checker=checker)
    return row


def _min(s: float) -> str:
    return f"{s / 60:.2f}"


def format_table1(rows: list[dict]) -> str:
    """Table I in Markdown (times in minutes), ours beside the paper's."""
    head = ("| Region generator | N_R init → final | N_V init → final | T_inflate (min) | [O, R, I] | "
            "T_bridge (min) [R + I + C] | GCS cost L + T |")
    lines = [head, "|---|---|---|---|---|---|---|"]
    for r in rows:
        tb = r["T_bridge_s"]
        cost = "–" if r.get("cost") is None else f"{r['cost']:.2f}"
        lines.append(f"| {r['label']}{' (quick)' if r.get('quick') else ''} | "
                     f"{r['N_R'][0]} → {r['N_R'][1]} | "
                     f"{r['N_V'][0]} → {r['N_V'][1]} | {_min(r['T_inflate_s'])} | "
                     f"{', '.join(map(str, r['ORI']))} | {_min(tb[0])} + {_min(tb[1])} + {_min(tb[2])} | "
                     f"{cost} ({r['gcs_status']}) |")
    for k, p in PAPER_TABLE_I.items():
        lines.append(f"| paper: {k} | {p['N_R'][0]} → {p['N_R'][1]} | {p['N_V'][0]} → {p['N_V'][1]} | "
                     f"{p['T_inflate']:.2f} | {', '.join(map(str, p['ORI']))} | "
                     f"{' + '.join(f'{x:.2f}' for x in p['T_bridge'])} | {p['cost']:.2f} |")
    return "\n".join(lines) + "\n"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--inflators", default=None,
                        help=f"comma-separated generators (default: all available of {', '.join(INFLATORS)})")
    parser.add_argument("--out", type=Path, default=Path("bench-results/iris-compat"), help="output folder")
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    parser.add_argument("--quick", action="store_true", help="small IRIS budgets, 10-minute bridging budget")
    parser.add_argument("--max-time", type=float, default=None, help="bridging budget per generator (s)")
    parser.add_argument("--batch-size", type=int, default=8,
                        help="inflations per BinaryInflation batch (paper: 8)")
    parser.add_argument("--executor", default="serial", choices=["serial", "process"],
                        help="how inflation batches run")
    parser.add_argument("--no-gcs", action="store_true", help="skip the GCS trajectory")
    parser.add_argument("--save-map", action="store_true",
                        help="write each bridged map with the milestones to --out/map-<generator>.npz "
                             "(replay: gcsbridge bench gcs --map FILE)")
    parser.add_argument("--drake-gcs", action="store_true",
                        help="also time Drake's GcsTrajectoryOptimization on the same map and legs "
                             "(needs pydrake)")
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    names = (available() if args.inflators is None
             else [s.strip() for s in args.inflators.split(",") if s.strip()])
    bad = [n for n in names if n not in INFLATORS]
    if bad or not names:
        print(f"gcsbridge bench iris-compat: unknown region generator {bad or names}; choose from "
              f"{', '.join(INFLATORS)}", file=sys.stderr)
        return 2
    missing = [n for n in names if n not in available()]
    if missing:
        print(f"gcsbridge bench iris-compat: not available here (pydrake missing?): {missing}",
              file=sys.stderr)
        return 2
    config = {"seed": args.seed, "quick": args.quick, "max_time": args.max_time,
              "batch_size": args.batch_size, "gcs": not args.no_gcs}
    if args.drake_gcs:  # only when set, so results files of earlier runs keep their configuration hash
        config["drake_gcs"] = True
    h = config_hash(config)
    args.out.mkdir(parents=True, exist_ok=True)
    path = args.out / "table1.json"
    done: dict[str, dict] = {}
    if path.exists():
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            print(f"gcsbridge bench iris-compat: {path} is corrupt ({exc}); move it away", file=sys.stderr)
            return 2
        if data.get("config_hash") != h:
            print(f"gcsbridge bench iris-compat: {path} holds results of another configuration "
                  f"({data.get('config')}); choose another --out", file=sys.stderr)
            return 2
        done = {r["generator"]: r for r in data.get("rows", [])}
    for name in names:
        if name in done:
            print(f"{name}: already in {path}")
            continue
        print(f"{name}: inflating {26} seeds, bridging, GCS ...", flush=True)
        try:
            done[name] = run_generator(name, quick=args.quick, max_time=args.max_time,
                                       batch_size=args.batch_size, seed=args.seed, executor=args.executor,
                                       gcs=not args.no_gcs, progress=not args.no_progress,
                                       save_map=args.out / f"map-{name}.npz" if args.save_map else None,
                                       drake_gcs=args.drake_gcs)
        except (InvalidInputError, FileFormatError) as exc:
            print(f"gcsbridge bench iris-compat: {name}: {exc}", file=sys.stderr)
            return 2
        tmp = path.with_suffix(".json.part")
        tmp.write_text(json.dumps(
            to_jsonable({"config": config, "config_hash": h, "rows": list(done.values())}), indent=1))
        tmp.replace(path)
    rows = [done[n] for n in names if n in done]
    table = format_table1(rows)
    for r in rows:  # --drake-gcs: the GCS stage beside Drake's on the same map
        if r.get("gcs_compare"):
            from .gcs import format_map_comparison

            table += (f"\nGCS stage of {r['label']}: ours beside Drake's GcsTrajectoryOptimization on the "
                      f"same map (same process)\n\n" + format_map_comparison(r["gcs_compare"]) + "\n")
    (args.out / "table1.md").write_text("# Table I (measured)\n\n" + table, encoding="utf-8")
    print(table)
    return 0
