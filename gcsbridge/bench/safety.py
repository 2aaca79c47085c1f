"""``gcsbridge bench safety``: are the trajectories :func:`gcsbridge.api.plan` returns collision-free?

For each problem (the shipped MotionBenchMaker Panda problems, generated scenes of every family, the
point-robot toy families), :func:`~gcsbridge.api.plan` runs end to end (inflate start, goal and the scene's
seeds; GCS-Bridging when disconnected; GCSTrajOpt; dense verification; repair — see
``docs/algorithms/repair.md``) and every trajectory it returns is re-checked independently of the planner:

* with a fresh sphere checker of the scene at 1/64 rad (``are_free`` on points at most 1/64 apart, endpoints
  included), both the first GCS trajectory (what the code before repair returned as SUCCESS) and the final
  one;
* the final one again with the same sphere checker at 1/1024 rad (``FINE_RECHECK_STEP``: collisions the
  trajectory enters for less than the verification step can pass the verification);
* certified at every instant for the sphere model (:func:`gcsbridge.verification.certify_trajectory`: the
  checker padded by its motion bound times the 1/1024 rad sample step), a property stronger than any
  discrete check;
* with FCL on the Panda's collision meshes (:class:`~gcsbridge.collision.fcl_checker.FclChecker`,
  ``geometry="meshes"``) on the same points, reported separately (the planner never sees the meshes).

One JSON line per problem (resumable: rerun the same command), and a summary (``safety.md``, ``safety.json``):
success rate (a verified trajectory) overall and on the problems the old code planned (a GCS trajectory
existed), trajectories in collision before and after repair, repair rounds, and repair's added time
(verification + repair seconds; median plan time with and without them, same runs).

Example (the 35 shipped Panda problems with the ``--quick`` budgets; tens of minutes on 2 cores)::

    gcsbridge bench safety --problems mbm --quick --out runs/safety
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, InvalidInputError
from . import harness

__all__ = ["problem_ids", "make_config", "load_problem", "safety_trial", "recheck", "summarize",
           "run_safety_sweep", "add_arguments", "run"]

logger = logging.getLogger(__name__)

NAME = "safety"
PROTOCOL_VERSION = 1
RECHECK_STEP = 1.0 / 64.0
"""Step of the independent re-check (rad on the Panda)."""
FINE_RECHECK_STEP = 1.0 / 1024.0
"""Step of the second, finer re-check of the returned trajectory: a collision that the trajectory enters for
less than the verification step (an arc shorter than it between two checked configurations) can pass the
verification; this re-check finds those down to 1/1024 rad."""


# ------------------------------------------------------------------------------------------------------------
# problems
# ------------------------------------------------------------------------------------------------------------
def problem_ids(sources: Sequence[str], *, generated_per_family: int = 1,
                toys_per_family: int = 1) -> list[str]:
    """Problem ids of the sources: ``"mbm"`` (every shipped problem, ``mbm:<family>:<k>``), ``"gen"``
    (generated scenes of every MotionBenchMaker family, ``gen:<family>:<k>``), ``"toy"``
    (``toy:<family>:<k>``)."""
    from ..scenes.mbm import load_mbm_problems, mbm_scene_names
    from .bridging import MBM_FAMILIES, TOY_FAMILIES

    out: list[str] = []
    for src in sources:
        if src == "mbm":
            out += [f"mbm:{f}:{k}" for f in mbm_scene_names() for k in range(len(load_mbm_problems(f)))]
        elif src == "gen":
            out += [f"gen:{f}:{k}" for k in range(int(generated_per_family)) for f in MBM_FAMILIES]
        elif src == "toy":
            out += [f"toy:{f}:{k}" for k in range(int(toys_per_family)) for f in TOY_FAMILIES]
        else:
            raise InvalidInputError(f"unknown problem source {src!r}; choose from mbm, gen, toy")
    return out


@dataclasses.dataclass(frozen=True)
class SafetyProblem:
    """A problem of the sweep: the scene (``Scene`` or ``ToyScene``), its checker, start, goal and seeds."""

    pid: str
    family: str
    scene: Any
    checker: Any
    start: np.ndarray
    goal: np.ndarray
    seeds: Any
    robot: str


def load_problem(pid: str, seed: int = 0) -> SafetyProblem:
    """The problem of an id (see :func:`problem_ids`); generated ones are seeded by ``(seed, k, family)``."""
    from ..scenes import load_mbm_problem, make_checker
    from .bridging import make_problem

    try:
        src, family, k = pid.split(":")
        k = int(k)
    except ValueError:
        raise InvalidInputError(f"bad problem id {pid!r} (expected source:family:index)") from None
    if src == "mbm":
        sc = load_mbm_problem(family, k)
        return SafetyProblem(pid, family, sc, make_checker(sc), np.asarray(sc.start, float),
                             np.asarray(sc.goals[0], float), getattr(sc, "seeds", None), str(sc.robot))
    if src in ("gen", "toy"):
        rng = np.random.default_rng(np.random.SeedSequence([int(seed), k, sum(map(ord, family))]))
        tp = make_problem(family, rng)
        seeds = getattr(tp.scene, "seeds", None)
        return SafetyProblem(pid, family, tp.scene, tp.checker, tp.start, tp.goal, seeds, tp.robot)
    raise InvalidInputError(f"unknown problem source in {pid!r}")


def make_config(problems: Sequence[str], *, seed: int = 0, quick: bool = False, max_time: float | None = None,
                repair: bool = True, repair_rounds: int | None = None, repair_seconds: float | None = None,
                fcl: bool = True) -> dict:
    """The hashed configuration of a sweep."""
    from .bridging import QUICK_BRIDGING, QUICK_IRIS_ZO

    bopts: dict[str, Any] = dict(QUICK_BRIDGING) if quick else {}
    if max_time is not None:
        bopts["max_time"] = float(max_time)
    ropts: dict[str, Any] = {}
    if repair_rounds is not None:
        ropts["max_rounds"] = int(repair_rounds)
    if repair_seconds is not None:
        ropts["max_seconds"] = float(repair_seconds)
    return {
        "protocol": PROTOCOL_VERSION,
        "problems": list(problems),
        "seed": int(seed),
        "inflator": "iris_zo",
        "inflator_options": dict(QUICK_IRIS_ZO) if quick else {},
        "bridging_options": bopts,
        "repair": bool(repair),
        "repair_options": ropts,
        "fcl": bool(fcl),
        "recheck_step": RECHECK_STEP,
        "fine_recheck_step": FINE_RECHECK_STEP,
    }


# ------------------------------------------------------------------------------------------------------------
# one problem
# ------------------------------------------------------------------------------------------------------------
def recheck(traj: Any, checker: Any, step: float = RECHECK_STEP) -> dict:
    """``{"n", "colliding"}``: configurations of ``traj`` at most ``step`` apart (endpoints included) and how
    many of them ``checker.are_free`` rejects."""
    Q = traj.verification_points(step)
    free = np.asarray(checker.are_free(Q), dtype=bool)
    return {"n": int(Q.shape[0]), "colliding": int((~free).sum())}


def _fcl_checker(problem: SafetyProblem):
    if problem.robot == "point":
        return None
    from ..scenes import make_checker

    try:
        return make_checker(problem.scene, backend="fcl", geometry="meshes")
    except InvalidInputError as exc:  # no mesh model
        logger.warning("%s: no FCL mesh checker (%s)", problem.pid, exc)
        return None


def safety_trial(config: Mapping[str, Any], trial: int, units: Sequence[str]) -> Iterator[dict]:
    """Plan problem ``config["problems"][trial]`` end to end and re-check what :func:`plan` returned."""
    from ..api import plan
    from ..repair import RepairOptions
    from ..scenes import make_checker
    from ..verification import can_certify, certify_trajectory
    from .bridging import bridging_options, options_from_dict

    pid = config["problems"][trial]
    problem = load_problem(pid, int(config["seed"]))
    rec: dict[str, Any] = {"kind": "result", "unit": units[0], "problem": pid, "family": problem.family,
                           "source": pid.split(":")[0], "robot": problem.robot}
    repair: Any = False
    if config.get("repair", True):
        repair = options_from_dict(RepairOptions, dict(config.get("repair_options") or {}))
    t0 = time.perf_counter()
    c0 = time.process_time()
    try:
        res = plan(checker=problem.checker, start=problem.start, goal=problem.goal, seeds=problem.seeds,
                   inflator=config["inflator"],
                   inflator_options=dict(config.get("inflator_options") or {}) or None,
                   strategy="hybrid", bridging_options=bridging_options(config), executor="serial",
                   rng=np.random.default_rng(harness.trial_seed(int(config["seed"]), trial, 0)),
                   repair=repair)
    except Exception as exc:  # a failure of the method on this problem, recorded
        logger.exception("%s raised", pid)
        rec.update(status="error", success=False, planned_old=False, error=f"{type(exc).__name__}: {exc}",
                   seconds=time.perf_counter() - t0)
        yield rec
        return
    sec = dict(res.seconds)
    rec.update(
        status=res.status.value, success=bool(res.success), message=res.message,
        # a GCS trajectory existed: the old code said SUCCESS
        planned_old=res.initial_verification is not None,
        n_regions_init=res.num_regions_initial, n_components_init=res.num_components_initial,
        delta_regions=res.num_added, seconds=sec["total"], cpu_seconds=time.process_time() - c0,
        seconds_verify=sec.get("verify", 0.0), seconds_repair=sec.get("repair", 0.0),
        seconds_base=sec["total"] - sec.get("verify", 0.0) - sec.get("repair", 0.0),
        seconds_split=sec, cost=None if not np.isfinite(res.cost) else float(res.cost),
    )
    if res.initial_verification is None:
        yield rec
        return
    iv = res.initial_verification
    rec.update(verify_step=iv.step, verify_method=iv.method, collided_before=not iv.success,
               n_colliding_before=iv.num_colliding, n_colliding_edges_before=int(iv.colliding_edges.size),
               n_edges_before=iv.num_edges)
    rep = res.repair
    if rep is not None:
        rec.update(repair_status=rep.status.value, repair_rounds=rep.num_rounds,
                   repair_planes=len(rep.planes),
                   repair_patches=len(rep.patches), repair_rebridged=sum(r.rebridged for r in rep.rounds),
                   repair_seconds_rounds=rep.seconds_rounds, repair_seconds_fallback=rep.seconds_fallback)
    else:
        rec.update(repair_rounds=0, repair_planes=0, repair_patches=0)
    initial = rep.initial_trajectory if rep is not None else res.trajectory
    final = res.trajectory
    sphere = make_checker(problem.scene) if problem.robot != "point" else problem.checker
    rec["sphere_before"] = recheck(initial, sphere)
    rec["sphere_after"] = recheck(final, sphere)
    rec["sphere_after_fine"] = recheck(final, sphere, FINE_RECHECK_STEP)
    if can_certify(sphere):
        cert = certify_trajectory(final, sphere)
        rec["certified_after"] = {"success": bool(cert.success), "n": cert.num_points,
                                  "near": int(cert.colliding_edges.size), "method": cert.method}
    rec["final_verified"] = bool(res.verification is not None and res.verification.success)
    if config.get("fcl", True):
        fcl = _fcl_checker(problem)
        if fcl is not None:
            rec["fcl_before"] = recheck(initial, fcl)
            rec["fcl_after"] = recheck(final, fcl)
    yield rec


# ------------------------------------------------------------------------------------------------------------
# summary
# ------------------------------------------------------------------------------------------------------------
def summarize(records: Sequence[Mapping[str, Any]]) -> dict:
    """The sweep's numbers (see the module docstring) from its result records."""
    recs = [r for r in records if r.get("kind") == "result"]
    planned = [r for r in recs if r.get("planned_old")]
    succ = [r for r in recs if r.get("success")]
    with_traj = [r for r in recs if "sphere_after" in r]
    bad_success = [r["problem"] for r in succ if r.get("sphere_after", {}).get("colliding", 0) > 0]
    fcl_after = [r for r in with_traj if "fcl_after" in r]
    fine = [r for r in with_traj if "sphere_after_fine" in r]
    cert = [r for r in with_traj if "certified_after" in r]
    base = np.array([r["seconds_base"] for r in planned]) if planned else np.zeros(0)
    total = np.array([r["seconds"] for r in planned]) if planned else np.zeros(0)
    extra = np.array([r["seconds_verify"] + r["seconds_repair"] for r in planned]) if planned else np.zeros(0)

    def med(x):
        return float(np.median(x)) if len(x) else float("nan")

    statuses: dict[str, int] = {}
    for r in recs:
        statuses[r.get("status", "?")] = statuses.get(r.get("status", "?"), 0) + 1
    return {
        "problems": len(recs),
        "statuses": statuses,
        "planned_old": len(planned),
        "success": len(succ),
        "success_rate": len(succ) / max(len(recs), 1),
        "success_rate_of_planned_old": sum(bool(r.get("success")) for r in planned) / max(len(planned), 1),
        "collided_before_sphere": sum(r["sphere_before"]["colliding"] > 0 for r in with_traj),
        "collided_after_sphere": sum(r["sphere_after"]["colliding"] > 0 for r in with_traj),
        "success_colliding_sphere": bad_success,
        "certify_checked": len(cert),
        "certified_after": sum(bool(r["certified_after"]["success"]) for r in cert),
        "fine_checked": len(fine),
        "collided_after_sphere_fine": sum(r["sphere_after_fine"]["colliding"] > 0 for r in fine),
        "success_colliding_sphere_fine": [r["problem"] for r in fine if r.get("success")
                                          and r["sphere_after_fine"]["colliding"] > 0],
        "fcl_checked": len(fcl_after),
        "collided_before_fcl": sum(r["fcl_before"]["colliding"] > 0 for r in fcl_after),
        "collided_after_fcl": sum(r["fcl_after"]["colliding"] > 0 for r in fcl_after),
        "repaired_problems": sum(r.get("collided_before", False) for r in planned),
        "repair_rounds_total": int(sum(r.get("repair_rounds", 0) for r in planned)),
        "repair_rounds_median_when_collided": med([r.get("repair_rounds", 0) for r in planned
                                                   if r.get("collided_before")]),
        "fallback_problems": sum(r.get("status") == "success_with_fallback" for r in recs),
        "median_seconds_without_repair": med(base),
        "median_seconds_with_repair": med(total),
        "median_added_fraction": ((med(total) / med(base) - 1.0) if len(base) and med(base) > 0
                                  else float("nan")),
        "median_per_problem_added_fraction": (med(extra / np.maximum(base, 1e-9)) if len(base)
                                              else float("nan")),
        "max_seconds_added": float(extra.max()) if len(extra) else float("nan"),
        "errors": [r["problem"] for r in recs if r.get("status") == "error"],
    }


def to_markdown(s: Mapping[str, Any], command: str = "") -> str:
    pct = lambda a, b: f"{a}/{b} ({100.0 * a / b:.1f} %)" if b else f"{a}/{b}"  # noqa: E731
    lines = ["| quantity | value |", "|---|---|",
             f"| problems | {s['problems']} (statuses: "
             f"{', '.join(f'{k} {v}' for k, v in sorted(s['statuses'].items()))}) |",
             f"| old code planned (a GCS trajectory existed) | {s['planned_old']} |",
             f"| verified trajectory (success) | {pct(s['success'], s['problems'])} |",
             f"| success on the problems the old code planned | {100 * s['success_rate_of_planned_old']:.1f} "
             "% |",
             f"| first GCS trajectory in collision (sphere, 1/64 rad) | {s['collided_before_sphere']} |",
             f"| returned trajectory in collision (sphere, 1/64 rad) | {s['collided_after_sphere']} |",
             f"| SUCCESS-like statuses colliding (sphere, 1/64 rad) | {len(s['success_colliding_sphere'])} |",
             f"| returned / SUCCESS-like trajectory in collision (sphere, 1/1024 rad) | "
             f"{s['collided_after_sphere_fine']} / {len(s['success_colliding_sphere_fine'])} of "
             f"{s['fine_checked']} |",
             f"| returned trajectory certified free at every instant (sphere model, "
             f"`certify_trajectory`) | {s['certified_after']} of {s['certify_checked']} |",
             f"| FCL meshes, first / returned trajectory in collision | {s['collided_before_fcl']} / "
             f"{s['collided_after_fcl']} of {s['fcl_checked']} |",
             f"| repaired (collided before) / via fallback | {s['repaired_problems']} / "
             f"{s['fallback_problems']} |",
             f"| repair rounds (total; median when collided) | {s['repair_rounds_total']}; "
             f"{s['repair_rounds_median_when_collided']} |",
             "| median plan time without / with verification+repair (s) | "
             f"{s['median_seconds_without_repair']:.1f} / {s['median_seconds_with_repair']:.1f} "
             f"({100 * s['median_added_fraction']:+.1f} %) |",
             f"| median per-problem added fraction | {100 * s['median_per_problem_added_fraction']:.1f} % |",
             f"| max added seconds | {s['max_seconds_added']:.1f} |"]
    if s["errors"]:
        lines.append(f"| errors | {', '.join(s['errors'])} |")
    head = f"Command: `{command}`\n\n" if command else ""
    return head + "\n".join(lines) + "\n"


def run_safety_sweep(problems: Sequence[str], *, out: str | Path, seed: int = 0, quick: bool = False,
                     max_time: float | None = None, repair: bool = True, repair_rounds: int | None = None,
                     repair_seconds: float | None = None, fcl: bool = True, progress: bool = True,
                     jobs: int = 1, command: str = "") -> dict:
    """Run (or resume) the sweep; writes ``results.jsonl``, ``safety.json`` and ``safety.md`` in ``out``."""
    config = make_config(problems, seed=seed, quick=quick, max_time=max_time, repair=repair,
                         repair_rounds=repair_rounds, repair_seconds=repair_seconds, fcl=fcl)
    rep = harness.run_sweep(NAME, safety_trial, config, trials=len(problems), units=["plan"], out=out,
                            jobs=jobs, progress=progress)
    if rep.num_errors:
        logger.warning("%d problem(s) raised (see %s); rerun to retry them", rep.num_errors, rep.log_path)
    sf = harness.read_results(rep.path)
    s = summarize(sf.records)
    out = Path(out)
    (out / "safety.json").write_text(json.dumps(harness.to_jsonable(s), indent=1), encoding="utf-8")
    (out / "safety.md").write_text("# bench safety (measured)\n\n" + to_markdown(s, command),
                                   encoding="utf-8")
    return s


# ------------------------------------------------------------------------------------------------------------
# CLI
# ------------------------------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--problems", default="mbm",
                        help="comma-separated sources: mbm (the 35 shipped Panda problems), gen (generated "
                             "scenes of every MotionBenchMaker family), toy (point-robot toy families)")
    parser.add_argument("--generated", type=int, default=1, help="generated scenes per family (gen)")
    parser.add_argument("--toys", type=int, default=1, help="scenes per toy family (toy)")
    parser.add_argument("--limit", type=int, default=None, help="only the first N problems")
    parser.add_argument("--only", default=None, help="only problems whose id contains this text (e.g. cage)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="QUICK_IRIS_ZO and QUICK_BRIDGING budgets")
    parser.add_argument("--max-time", type=float, default=None, help="bridging budget per leg (s)")
    parser.add_argument("--no-repair", action="store_true", help="ablation: verification only, no repair")
    parser.add_argument("--repair-rounds", type=int, default=None, help="RepairOptions.max_rounds")
    parser.add_argument("--repair-seconds", type=float, default=None, help="RepairOptions.max_seconds")
    parser.add_argument("--no-fcl", action="store_true", help="skip the FCL mesh re-check")
    parser.add_argument("--jobs", type=int, default=1, help="worker processes")
    parser.add_argument("--out", type=Path, default=Path("bench-results/safety"))
    parser.add_argument("--no-progress", action="store_true")


def run(args: argparse.Namespace) -> int:
    try:
        sources = [s.strip() for s in args.problems.split(",") if s.strip()]
        pids = problem_ids(sources, generated_per_family=args.generated, toys_per_family=args.toys)
        if args.only:
            pids = [p for p in pids if args.only in p]
        if args.limit is not None:
            pids = pids[: args.limit]
        if not pids:
            raise InvalidInputError("no problems selected")
        command = "gcsbridge bench safety " + " ".join(sys.argv[3:] if len(sys.argv) > 3 else [])
        s = run_safety_sweep(pids, out=args.out, seed=args.seed, quick=args.quick, max_time=args.max_time,
                             repair=not args.no_repair, repair_rounds=args.repair_rounds,
                             repair_seconds=args.repair_seconds, fcl=not args.no_fcl,
                             progress=not args.no_progress, jobs=args.jobs, command=command.strip())
    except (InvalidInputError, FileFormatError) as exc:
        print(f"gcsbridge bench safety: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("\ninterrupted: finished problems are saved; rerun the same command to resume", file=sys.stderr)
        return 130
    print(to_markdown(s))
    print(f"results: {args.out / harness.RESULTS_NAME}, summary: {args.out / 'safety.md'}")
    return 0
