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
import contextlib
import dataclasses
import json
import logging
import signal
import sys
import threading
import time
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, InvalidInputError
from .harness import Progress, config_hash, region_arrays, to_jsonable, write_npz

__all__ = ["INFLATORS", "available", "inflator_options", "Table1Problem", "bimanual_problem", "run_generator",
           "Checkpoint", "save_checkpoint", "load_checkpoint", "resumable_failed_pairs", "format_table1",
           "add_arguments", "run", "PAPER_TABLE_I"]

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


CHECKPOINT_FORMAT = "gcsbridge-table1-checkpoint/1"


@dataclasses.dataclass(frozen=True)
class Checkpoint:
    """A saved Table I row in progress (:func:`save_checkpoint`): the regions so far (the initial ones, then
    the map as committed, in region-id order), their seeds, and ``meta`` (JSON: phase, per-seed records,
    failed pairs as positions in ``regions``, counters and times summed over the sittings)."""

    regions: tuple
    seeds: tuple
    meta: dict


def save_checkpoint(path, regions, seeds, meta: dict) -> Path:
    """Write a :class:`Checkpoint` (``.npz``, compressed; ``A_k``, ``b_k``, ``seed_k`` per region, ``meta`` as
    JSON) through a temporary file, so a stop while writing leaves the previous checkpoint intact."""
    regions, seeds = list(regions), list(seeds)
    if len(regions) != len(seeds):
        raise InvalidInputError(f"save_checkpoint: {len(regions)} regions but {len(seeds)} seeds")
    arrays = region_arrays(regions)
    arrays.update({f"seed_{k}": np.asarray(q, float) for k, q in enumerate(seeds)})
    return write_npz(path, format=np.array(CHECKPOINT_FORMAT), num_regions=np.array(len(regions)),
                     meta=np.array(json.dumps(to_jsonable(meta))), **arrays)


def load_checkpoint(path) -> Checkpoint:
    """Read a :func:`save_checkpoint` file (exact float64 round trip).

    Raises
    ------
    FileFormatError
        Not such a file, or one that is truncated or inconsistent.
    """
    from ..sets import HPolyhedron

    try:
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z.files or str(z["format"]) != CHECKPOINT_FORMAT:
                raise FileFormatError(f"{path}: not a {CHECKPOINT_FORMAT} file")
            n = int(z["num_regions"])
            regions = tuple(HPolyhedron(z[f"A_{k}"], z[f"b_{k}"]) for k in range(n))
            seeds = tuple(np.array(z[f"seed_{k}"], float) for k in range(n))
            meta = json.loads(str(z["meta"]))
    except FileFormatError:
        raise
    except (OSError, ValueError, KeyError, zipfile.BadZipFile, EOFError) as exc:
        raise FileFormatError(f"{path}: unreadable Table I checkpoint ({type(exc).__name__}: {exc})") from exc
    if not isinstance(meta, dict) or meta.get("phase") not in ("initial", "bridging", "done"):
        raise FileFormatError(f"{path}: checkpoint without a valid phase")
    return Checkpoint(regions, seeds, meta)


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


@dataclasses.dataclass(frozen=True)
class Table1Problem:
    """What one Table I row runs on: the checker, the milestones (``q0`` first), the other seeds and the
    velocity bounds of the GCS stage. :func:`bimanual_problem` is the paper's; tests pass a small one."""

    name: str
    checker: Any
    milestones: tuple[np.ndarray, ...]
    seeds: np.ndarray  # (26, n) for the paper's: the 4 milestones, then the 22 other seeds
    vmax: np.ndarray


def bimanual_problem() -> Table1Problem:
    """The paper's Table I problem: the bimanual iiwa shelves scene (14 DoF), its 4 milestones and 26 seeds
    (:func:`gcsbridge.scenes.bimanual_shelves_scene`), velocity limits 0.6 x the iiwa limits."""
    from ..robots import load_robot
    from ..scenes import bimanual_shelves_scene, make_checker

    scene = bimanual_shelves_scene()
    milestones = tuple([np.asarray(scene.start, float)] + [np.asarray(g, float) for g in scene.goals])
    seeds = np.vstack(list(milestones) + list(np.asarray(scene.seeds, float)))
    vmax = 0.6 * np.asarray(load_robot(scene.robot).velocity_limits, float)
    return Table1Problem(scene.name, make_checker(scene), milestones, seeds, vmax)


def run_generator(name: str, *, quick: bool = False, max_time: float | None = None, batch_size: int = 8,
                  seed: int = 0, executor: Any = "serial", gcs: bool = True, progress: bool = True,
                  save_map: Path | None = None, drake_gcs: bool = False, checkpoint: Path | None = None,
                  sitting_time: float | None = None, sitting_pairs: int | None = None,
                  problem: Table1Problem | None = None, drake_threads: int | None = None) -> dict:
    """One row of Table I for the region generator ``name``; returns a JSON-ready dict.

    ``save_map``: write the bridged map, the 4 milestones and the velocity bounds of the GCS stage to this
    ``.npz`` file (:func:`gcsbridge.bench.gcs.save_gcs_map`; replay it with
    ``gcsbridge bench gcs --map FILE``). ``drake_gcs``: also time Drake's ``GcsTrajectoryOptimization`` on the
    same map and legs, in this process (:func:`gcsbridge.bench.gcs.compare_waypoint_gcs`; the row gets a
    ``gcs_compare`` record).

    **Sittings.** With ``checkpoint`` (a ``.npz`` path), the row can be computed over several calls, on
    several machines (:func:`save_checkpoint`):

    * the initial inflations are saved after every seed; a later call inflates only the seeds not yet done,
      each from its own random stream, so the initial map is the one an uninterrupted run makes;
    * GCS-Bridging runs for at most ``sitting_time`` seconds and ``sitting_pairs`` pair attempts per call
      (and never past ``max_time``, the total bridging budget summed over the calls). A call that stops on the
      sitting budget, or on Ctrl-C / SIGTERM, saves the map as committed so far with the pairs that failed
      (they are never tried again; a pair whose inflation the sitting's budget cut short is,
      :func:`resumable_failed_pairs`) and returns a row with ``complete = False``; the next call resumes from
      it. The bridging of sitting ``k >= 1`` draws from its own stream, so a run over several sittings is
      not the one an uninterrupted run makes (``row["sittings"]`` records each sitting);
    * the GCS stage runs once, in the call that finishes the bridging; its trajectory is then checked densely
      (:func:`gcsbridge.verification.verify_trajectory`, ``row["gcs_verified"]``), because the IRIS-ZO
      regions are only probabilistically free (and uncertified ones not even that).

    ``problem``: what to run on (default :func:`bimanual_problem`, the paper's). ``drake_threads``: threads
    of Drake's generators (their ``Parallelism``; default Drake's, all cores), recorded as
    ``row["drake_threads"]``; ignored for ours, which runs in this process.
    """
    from ..iris.registry import make_inflator
    from ..sets import HPolyhedron

    problem = bimanual_problem() if problem is None else problem
    checker = problem.checker
    opts = inflator_options(quick)
    if name.startswith("drake_"):
        from ..iris.zo import IrisZoOptions

        inflator = make_inflator(name, checker, options=IrisZoOptions(**opts), parallelism=drake_threads)
    else:
        inflator = make_inflator(name, checker, **opts)
    milestones = [np.asarray(q, float) for q in problem.milestones]
    seeds = np.asarray(problem.seeds, float)
    domain = HPolyhedron.from_box(checker.lower, checker.upper)
    streams = np.random.default_rng(seed).spawn(len(seeds) + 2)
    if max_time is None and quick:
        max_time = 600.0
    key = {"generator": name, "quick": quick, "seed": seed, "max_time": max_time, "batch_size": batch_size,
           "problem": problem.name, "num_seeds": int(len(seeds))}
    state = _resume_state(checkpoint, key)

    # 1. initial inflations (T_inflate), one checkpoint per seed
    if state["phase"] == "initial":
        _initial_inflations(state, inflator, name, seeds, domain, streams, checkpoint, progress)
    regions = list(state["regions"])
    graph = _graph_of(regions, state["seeds"])

    # 2. GCS-Bridging until one component (or the budget), one sitting per call
    if state["phase"] == "bridging":
        graph = _bridging_sitting(state, graph, checker, inflator, max_time, batch_size, executor, seed,
                                  len(seeds), streams, checkpoint, sitting_time, sitting_pairs)
    meta = state["meta"]
    row: dict[str, Any] = {
        "generator": name, "label": LABELS.get(name, name), "quick": quick, "seeds": len(seeds),
        "failed_seeds": sum(not r["ok"] for r in meta["initial"]),
        "certified_initial": [sum(r.get("certified") is True for r in meta["initial"]),
                              sum(r["ok"] for r in meta["initial"])],
        "N_R": [meta["N_R0"], len(graph)], "N_V": [meta["N_V0"], graph.num_components],
        "T_inflate_s": sum(r["wall_s"] for r in meta["initial"]),
        "T_inflate_cpu_s": sum(r["cpu_s"] for r in meta["initial"]),
        "ORI": list(meta["ORI"]), "T_bridge_s": list(meta["T_bridge"]),
        "bridging_status": meta.get("status", "in progress"), "sittings": list(meta["sittings"]),
        "complete": state["phase"] == "done",
    }
    if name.startswith("drake_"):
        row["drake_threads"] = drake_threads  # None: Drake's default (all cores); this call's value
    row["cost"] = None
    row["gcs_status"] = "not run"
    if state["phase"] != "done":
        return row

    # 3. GCS through the 4 milestones
    ids = graph.ids()
    index = {i: k for k, i in enumerate(ids)}
    edges = [(index[i], index[j]) for i, j in graph.edges()]
    vmax = np.asarray(problem.vmax, float)
    if save_map is not None:
        from .gcs import save_gcs_map

        save_gcs_map(save_map, [graph.region(i) for i in ids], edges, np.vstack(milestones),
                     velocity_lower=-vmax, velocity_upper=vmax,
                     meta={"scene": problem.name, "generator": name, "quick": quick, "seed": seed,
                           "max_time": max_time, "batch_size": batch_size,
                           "bridging_status": row["bridging_status"], "N_R": row["N_R"], "N_V": row["N_V"],
                           "order": 3, "velocity": "0.6 x iiwa velocity limits",
                           "command": " ".join(sys.argv)})
        row["map_file"] = str(save_map)
    if gcs:
        from ..gcs import GcsTrajoptOptions, solve_gcs_trajopt

        topts = GcsTrajoptOptions(order=3, velocity_lower=tuple(-vmax), velocity_upper=tuple(vmax))
        t0 = time.perf_counter()
        try:
            tr = solve_gcs_trajopt([graph.region(i) for i in ids], milestones[0], goals=milestones[1:],
                                   options=topts, edges=edges, rng=streams[-1])
            row["gcs_status"] = tr.status.value
            row["cost"] = float(tr.cost) if tr.trajectory is not None else None
        except InvalidInputError as exc:  # a milestone outside every region
            row["gcs_status"] = f"error: {exc}"
            tr = None
        row["T_gcs_s"] = time.perf_counter() - t0
        if tr is not None and tr.trajectory is not None:  # a cost is not a safe plan: check it densely
            from ..verification import can_certify, certify_trajectory, verify_trajectory

            v = verify_trajectory(tr.trajectory, checker)
            row["gcs_verified"] = {"collision_free": bool(v.success), "step": v.step, "edges": v.num_edges,
                                   "colliding_edges": int(len(v.colliding_edges)),
                                   "colliding_stretches": len(v.stretches)}
            if can_certify(checker):  # sphere model: certified at every instant?
                c = certify_trajectory(tr.trajectory, checker)
                row["gcs_verified"].update(certified=bool(c.success), certification=c.method,
                                           within_padding=int(len(c.colliding_edges)))
    if drake_gcs:
        from ..gcs import GcsTrajoptOptions
        from .gcs import compare_waypoint_gcs

        row["gcs_compare"] = compare_waypoint_gcs(
            [graph.region(i) for i in ids], edges, np.vstack(milestones),
            GcsTrajoptOptions(order=3, velocity_lower=tuple(-vmax), velocity_upper=tuple(vmax)),
            checker=checker)
    return row


def _graph_of(regions, seeds):
    from ..graph import RegionGraph

    return RegionGraph(regions, seeds)


def _resume_state(checkpoint: Path | None, key: dict) -> dict:
    """The state of a row: a fresh one (phase ``"initial"``), or the one saved in ``checkpoint``, whose
    ``key`` (generator, budgets, seed, problem) must equal this call's."""
    fresh = {"phase": "initial", "regions": [], "seeds": [],
             "meta": {"key": key, "initial": [], "sittings": [], "failed_pairs": [], "ORI": [0, 0, 0],
                      "T_bridge": [0.0, 0.0, 0.0], "bridge_wall_s": 0.0}}
    if checkpoint is None or not Path(checkpoint).exists():
        return fresh
    ck = load_checkpoint(checkpoint)
    saved = ck.meta.get("key")
    if saved != json.loads(json.dumps(key)):
        raise InvalidInputError(f"iris-compat: {checkpoint} is a checkpoint of another run ({saved}); "
                                f"choose another --out or delete it")
    return {"phase": ck.meta["phase"], "regions": list(ck.regions), "seeds": list(ck.seeds), "meta": ck.meta}


def _save_state(checkpoint: Path | None, state: dict, regions, seeds) -> None:
    if checkpoint is not None:
        state["meta"]["phase"] = state["phase"]
        save_checkpoint(checkpoint, regions, seeds, state["meta"])


def _initial_inflations(state: dict, inflator, name: str, seeds: np.ndarray, domain, streams,
                        checkpoint: Path | None, progress: bool) -> None:
    """Step 1 of the row: a region at every seed not inflated yet, each from its own stream ``streams[k]``;
    the checkpoint is rewritten after each, so a stopped run loses at most the seed in progress."""
    from ..graph import RegionGraph
    from ..iris.base import as_inflation_result

    meta = state["meta"]
    done = {r["index"] for r in meta["initial"]}
    bar = Progress(len(seeds), f"{name} inflate", enabled=progress)
    bar.update(len(done))
    for k, (s, g) in enumerate(zip(seeds, streams)):
        if k in done:
            continue
        rec: dict[str, Any] = {"index": k}
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            r = as_inflation_result(inflator.inflate(s, domain, rng=g), s, name)
        except InvalidInputError as exc:  # a seed in collision for this checker
            logger.warning("%s: seed not inflated: %s", name, exc)
            rec.update(ok=False, error=str(exc))
        else:
            state["regions"].append(r.region)
            state["seeds"].append(np.asarray(s, float))
            cert = getattr(r.certificate, "certified", None)
            rec.update(ok=True, faces=int(r.region.A.shape[0]),
                       certified=None if cert is None else bool(cert))
        rec.update(wall_s=time.perf_counter() - t0, cpu_s=time.process_time() - c0)
        meta["initial"].append(rec)
        _save_state(checkpoint, state, state["regions"], state["seeds"])
        bar.update()
    bar.close()
    graph = RegionGraph(state["regions"], state["seeds"])
    meta["N_R0"], meta["N_V0"] = len(graph), graph.num_components
    state["phase"] = "bridging"
    _save_state(checkpoint, state, state["regions"], state["seeds"])


def _bridging_sitting(state: dict, graph, checker, inflator, max_time, batch_size, executor, seed: int,
                      num_seeds: int, streams, checkpoint: Path | None, sitting_time, sitting_pairs):
    """Step 2 of the row, one sitting: GCS-Bridging (RRT-C strategy) on the saved map with the saved failed
    pairs skipped, for at most ``sitting_time`` s / ``sitting_pairs`` pairs and what is left of ``max_time``;
    saves the committed map and returns its graph.

    The checkpoint is also rewritten after every pair attempt (from the ``"pair_done"`` event's graph), with
    this sitting recorded as ``"cut off"`` up to that pair: a machine that stops without a signal (no Ctrl-C,
    no SIGTERM) loses at most the pair in progress, and the next call resumes from the last pair saved.
    """
    from ..bridging import (BinaryInflationOptions, BridgingStatus, GcsBridgingOptions, PairOutcome,
                            gcs_bridging)

    meta = state["meta"]
    base = json.loads(json.dumps(to_jsonable(meta)))  # the totals before this sitting
    k = len(meta["sittings"])
    left = None if max_time is None else max(0.0, max_time - meta["bridge_wall_s"])
    budget = min((t for t in (left, sitting_time) if t is not None), default=None)
    rng = streams[-2] if k == 0 else np.random.default_rng(
        np.random.SeedSequence(seed, spawn_key=(num_seeds + 1 + k,)))  # never a stream of sitting 0
    options = GcsBridgingOptions(binary_inflation=BinaryInflationOptions(batch_size=batch_size),
                                 max_time=budget, max_iterations=sitting_pairs)
    t0, c0 = time.perf_counter(), time.process_time()
    attempts: list = []

    def sitting_meta(log, g, status: str, failed: list, result=None) -> dict:
        """``meta`` with this sitting's ``log`` of pair attempts added to the totals of ``base`` and the
        ``failed`` pairs (region ids of ``g``) as the pairs to skip from now on. The sitting's ``[O, R, I]``
        and ``R + I + C`` come from ``result`` (:func:`gcs_bridging`'s, whose ``C`` also holds the graph
        builds and the rankings between pairs) or, for a sitting still running, from the pair records."""
        index = {i: n for n, i in enumerate(g.ids())}
        out = json.loads(json.dumps(base))
        if result is not None:
            ori = (result.iterations.outer, result.iterations.rrt, result.iterations.inflation)
            ric = (result.times.rrt, result.times.inflation, result.times.connectivity)
        else:
            ori = (len(log), sum(a.num_rrt_calls for a in log), sum(a.num_batches for a in log))
            ric = (sum(a.seconds_bridge for a in log), sum(a.seconds_inflation for a in log),
                   sum(a.seconds_connectivity for a in log))
        out["ORI"] = [a + b for a, b in zip(base["ORI"], ori)]
        out["T_bridge"] = [a + b for a, b in zip(base["T_bridge"], ric)]
        wall = time.perf_counter() - t0
        out["bridge_wall_s"] = base["bridge_wall_s"] + wall
        out["sittings"].append({"status": status, "wall_s": wall, "cpu_s": time.process_time() - c0,
                                "pairs": len(log), "regions_added": sum(len(a.added_ids) for a in log),
                                "components": [graph.num_components, g.num_components],
                                "budget_s": budget, "max_pairs": sitting_pairs,
                                "pairs_tried": [[index[a.pair[0]], index[a.pair[1]], a.outcome.value,
                                                 _cut_by_budget(a)] for a in log]})
        out["failed_pairs"] = [[index[i], index[j]] for i, j in failed]
        return out

    def on_event(event) -> None:
        if event.kind != "pair_done" or checkpoint is None:
            return
        attempts.append(event.data)
        g = event.graph  # its ids extend those of ``graph`` (ids = positions in the saved map)
        failed = [tuple(p) for p in base["failed_pairs"]] + [
            a.pair for a in attempts if a.outcome is not PairOutcome.BRIDGED and not _cut_by_budget(a)]
        state_meta = sitting_meta(attempts, g, f"cut off (saved after pair {len(attempts)})", failed)
        ids = g.ids()
        save_checkpoint(checkpoint, [g.region(i) for i in ids], [g.seed_or_center(i) for i in ids],
                        dict(state_meta, phase="bridging"))

    res = gcs_bridging(graph, checker, inflator, strategy="rrtc", options=options, executor=executor, rng=rng,
                       skip_pairs=[tuple(p) for p in meta["failed_pairs"]], on_interrupt="return",
                       callback=on_event)
    total_spent = max_time is not None and base["bridge_wall_s"] + (time.perf_counter() - t0) >= max_time
    paused = (res.status is BridgingStatus.INTERRUPTED
              or (res.status is BridgingStatus.BUDGET_EXHAUSTED and not total_spent))
    ids = res.graph.ids()
    state["meta"] = meta = sitting_meta(list(res.pair_log), res.graph, res.status.value,
                                        resumable_failed_pairs(res, paused), result=res)
    if not paused:
        state["phase"] = "done"
        meta["status"] = res.status.value
    _save_state(checkpoint, state, [res.graph.region(i) for i in ids],
                [res.graph.seed_or_center(i) for i in ids])
    return res.graph


def _cut_by_budget(attempt) -> bool:
    """Whether a pair attempt's BinaryInflation stopped on its time or inflation budget (not tried to the
    end)."""
    from ..bridging import BinaryInflationStatus

    inf = attempt.inflation
    return inf is not None and inf.status is BinaryInflationStatus.BUDGET_EXHAUSTED


def resumable_failed_pairs(result, paused: bool) -> list[tuple[int, int]]:
    """The ``FailedPairs`` a later sitting must skip: ``result.failed_pairs`` of :func:`gcs_bridging`,
    except, when the sitting was ``paused``, the pairs whose BinaryInflation the sitting's budget cut short.
    Those were not tried to the end (Algorithm 3 never ran out of path points for them), so the next sitting
    tries them again; in a run that ends there, they stay failed, as in an uninterrupted run."""
    cut = {a.pair for a in result.pair_log if _cut_by_budget(a)} if paused else set()
    return [p for p in result.failed_pairs if p not in cut]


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
        ver = r.get("gcs_verified")
        if ver is not None:
            cost += ", collision-free" if ver["collision_free"] else \
                f", in collision on {ver['colliding_edges']} of {ver['edges']} checked edges"
            if ver["collision_free"] and "certified" in ver:
                cost += " (certified at every instant)" if ver["certified"] else " (not certified)"
        n = len(r.get("sittings", []))
        state = "" if r.get("complete", True) else f", in progress, {n} sitting{'' if n == 1 else 's'}"
        lines.append(f"| {r['label']}{' (quick)' if r.get('quick') else ''}{state} | "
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
    parser.add_argument("--max-time", type=float, default=None,
                        help="bridging budget per generator (s), summed over the sittings")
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
    parser.add_argument("--sitting-time", type=float, default=None,
                        help="bridging seconds in this call; the run is saved in "
                             "--out/checkpoint-<generator>.npz and the same command resumes it "
                             "(--max-time stays the total budget)")
    parser.add_argument("--sitting-pairs", type=int, default=None,
                        help="pair attempts in this call (as --sitting-time)")
    parser.add_argument("--drake-threads", type=int, default=None,
                        help="threads of Drake's generators (default: Drake's, all cores); recorded in the "
                             "row, not part of the configuration")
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
    paused = []
    with _sigterm_as_interrupt():
        for name in names:
            if name in done and done[name].get("complete", True):
                print(f"{name}: already in {path}")
                continue
            ck = args.out / f"checkpoint-{name}.npz"
            print(f"{name}: {'resuming from ' + str(ck) if ck.exists() else 'inflating 26 seeds'}, bridging, "
                  f"GCS ...", flush=True)
            try:
                row = run_generator(name, quick=args.quick, max_time=args.max_time,
                                    batch_size=args.batch_size, seed=args.seed, executor=args.executor,
                                    gcs=not args.no_gcs, progress=not args.no_progress,
                                    save_map=args.out / f"map-{name}.npz" if args.save_map else None,
                                    drake_gcs=args.drake_gcs, checkpoint=ck, sitting_time=args.sitting_time,
                                    sitting_pairs=args.sitting_pairs, drake_threads=args.drake_threads)
            except (InvalidInputError, FileFormatError) as exc:
                print(f"gcsbridge bench iris-compat: {name}: {exc}", file=sys.stderr)
                return 2
            except KeyboardInterrupt:
                print(f"gcsbridge bench iris-compat: {name}: interrupted during the initial inflations; "
                      f"{ck} holds the seeds done; run the same command to resume", file=sys.stderr)
                return 130
            done[name] = row
            tmp = path.with_suffix(".json.part")
            tmp.write_text(json.dumps(
                to_jsonable({"config": config, "config_hash": h, "rows": list(done.values())}), indent=1))
            tmp.replace(path)
            if not row["complete"]:
                paused.append(name)
                print(f"{name}: paused after sitting {len(row['sittings'])} "
                      f"({row['sittings'][-1]['status']}); {ck} holds the map; "
                      f"run the same command to resume",
                      flush=True)
                break  # the next generator starts after this one is finished
    # every row of the file, not only this call's generators, in the order of INFLATORS
    rows = [done[n] for n in INFLATORS if n in done] + [r for n, r in done.items() if n not in INFLATORS]
    table = format_table1(rows)
    for r in rows:  # --drake-gcs: the GCS stage beside Drake's on the same map
        if r.get("gcs_compare"):
            from .gcs import format_map_comparison

            table += (f"\nGCS stage of {r['label']}: ours beside Drake's GcsTrajectoryOptimization on the "
                      f"same map (same process)\n\n" + format_map_comparison(r["gcs_compare"]) + "\n")
    (args.out / "table1.md").write_text("# Table I (measured)\n\n" + table, encoding="utf-8")
    print(table)
    return 3 if paused else 0


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises KeyboardInterrupt while a row runs (main thread only), so ``kill`` stops a sitting the
    way Ctrl-C does: the map committed so far is saved."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    old = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, old)
