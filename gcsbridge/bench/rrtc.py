"""``gcsbridge bench rrtc``: start-to-goal RRT-Connect on MotionBenchMaker Panda problems (and generated
scenes), gcsbridge's :func:`~gcsbridge.rrt.rrt_connect` against OMPL's ``RRTConnect`` with the SAME checker.

For every problem and trial both planners get the same
:class:`~gcsbridge.collision.spheres.SphereRobotChecker` (Panda sphere model), the same joint limits, the same
step ``range`` and the same edge-check ``resolution`` (C-space, rad): OMPL's
``setStateValidityCheckingResolution`` takes a fraction of the space's maximum extent, so it is set to
``resolution / maximum_extent``. OMPL's validity checker is a Python function calling ``checker.is_free(q)``
(one configuration per call, as OMPL asks), ours sends batches; that difference is the point of the
comparison. Neither path is simplified unless ``--shortcut`` is given (then only ours, documented). OMPL's
random seed can be set once per process only (``ompl.util.RNG.setSeed`` before any planner is created), so its
trials are seeded from ``--seed`` once; ours are seeded per trial.

Reported per planner and scene family: success rate, median and P95 solve time over all runs (a failed run
counts with its elapsed time, i.e. about the time budget), median configurations checked, and median checker
calls. Results go to ``--out`` (``rrtc_runs.jsonl`` and ``rrtc_summary.md``), never into the source tree.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

DEFAULT_SCENES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
                  "table_under_pick")
GENERATED_FAMILIES = ("cage", "box", "table_pick", "table_under_pick", "bookshelf_small", "bookshelf_tall",
                      "bookshelf_thin")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Command-line options of ``gcsbridge bench rrtc``."""
    parser.add_argument("--out", default="bench_out/rrtc", help="output folder (default: %(default)s)")
    parser.add_argument("--scenes", nargs="*", default=list(DEFAULT_SCENES),
                        help="MotionBenchMaker scene families")
    parser.add_argument("--problems", type=int, default=5, help="problems per MBM family (max 5)")
    parser.add_argument("--generated", type=int, default=0,
                        help="generated scenes per family (gcsbridge.scenes.generators; 0: none)")
    parser.add_argument("--trials", type=int, default=1, help="seeded trials per problem")
    parser.add_argument("--range", type=float, default=0.5, help="RRT step length, rad (both planners)")
    parser.add_argument("--resolution", type=float, default=0.05,
                        help="edge-check resolution, rad (both planners)")
    parser.add_argument("--max-seconds", type=float, default=10.0, help="time budget per solve, s")
    parser.add_argument("--max-iterations", type=int, default=100_000, help="iteration budget (ours)")
    parser.add_argument("--planners", nargs="*", default=["gcsbridge", "gcsbridge-batched", "ompl"],
                        choices=["gcsbridge", "gcsbridge-batched", "ompl"],
                        help="gcsbridge: default RRTConnectOptions (classic); gcsbridge-batched: batch_size "
                             "targets per round (--batch-size); ompl: OMPL's RRTConnect")
    parser.add_argument("--shortcut", action="store_true",
                        help="shortcut our paths (OMPL's are never simplified)")
    parser.add_argument("--connect-chunk", type=int, default=None,
                        help="ours: CONNECT steps in the first checker call (default: RRTConnectOptions')")
    parser.add_argument("--batch-size", type=int, default=8,
                        help="gcsbridge-batched: targets per round (RRTConnectOptions.batch_size)")
    parser.add_argument("--no-fuse", action="store_true",
                        help="ours: separate EXTEND and CONNECT checker calls")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--quick", action="store_true", help="2 problems per family, 5 s budget")


# ------------------------------------------------------------------------------------------------------------
def _scene_checker(scene, resolution: float):
    try:  # the scenes layer's factory (cylinder model, ignored links, limits) when present
        from ..scenes.generators import make_checker
    except ImportError:
        make_checker = None
    if make_checker is not None:
        return make_checker(scene, resolution=resolution)
    from ..collision.spheres import SphereRobotChecker

    base = None if scene.base_pose is None else getattr(scene.base_pose, "matrix", scene.base_pose)
    kw: dict[str, Any] = dict(base_pose=base, resolution=resolution)
    if scene.joint_limits is not None:
        kw["lower"], kw["upper"] = scene.joint_limits
    return SphereRobotChecker(scene.robot, scene.obstacles, **kw)


def _problems(args) -> list[tuple[str, str, Any]]:
    """``(family, name, scene)`` for the MBM problems and (if asked and available) generated scenes."""
    out = []
    from ..scenes.mbm import load_mbm_problems

    for fam in args.scenes:
        scenes = load_mbm_problems(fam)[: args.problems]
        for i, sc in enumerate(scenes):
            out.append((f"mbm/{fam}", f"{fam}#{i}", sc))
    if args.generated > 0:
        try:
            from ..scenes.generators import generate_scene
        except ImportError as exc:
            print(f"[rrtc] generated scenes skipped: gcsbridge.scenes.generators not available ({exc})")
        else:
            root = np.random.default_rng(args.seed + 1)
            for fam in GENERATED_FAMILIES:
                for i, rng in enumerate(root.spawn(args.generated)):
                    try:
                        sc = generate_scene(fam, rng)
                    except Exception as exc:  # noqa: BLE001 - report and go on
                        print(f"[rrtc] generate_scene({fam!r}) failed: {exc}")
                        break
                    out.append((f"gen/{fam}", f"gen-{fam}#{i}", sc))
    return out


class _CallCounter:
    """Wraps a checker to count ``are_free`` calls (batches) besides configurations."""

    def __init__(self, checker) -> None:
        self._c = checker
        self.calls = 0
        self.dim, self.lower, self.upper, self.resolution = (checker.dim, checker.lower, checker.upper,
                                                             checker.resolution)

    @property
    def num_checks(self) -> int:
        return self._c.num_checks

    def are_free(self, Q):
        self.calls += 1
        return self._c.are_free(Q)

    def is_free(self, q) -> bool:
        self.calls += 1
        return self._c.is_free(q)

    def edges_free(self, Qa, Qb, step=None):
        self.calls += 1
        return self._c.edges_free(Qa, Qb, step)


def _run_ours(checker, q0, q1, args, seed, batched: bool = False) -> dict:
    from ..rrt import RRTConnectOptions, rrt_connect

    cc = _CallCounter(checker)
    extra: dict[str, Any] = {}
    if getattr(args, "connect_chunk", None):
        extra["connect_chunk_steps"] = int(args.connect_chunk)
    if batched:
        extra["batch_size"] = int(args.batch_size)
    if getattr(args, "no_fuse", False):
        extra["fuse_extend_connect"] = False
    opts = RRTConnectOptions(range=args.range, resolution=args.resolution, max_seconds=args.max_seconds,
                             max_iterations=args.max_iterations, shortcut=args.shortcut, **extra)
    t0 = time.perf_counter()
    res = rrt_connect(q0, q1, cc, lower=checker.lower, upper=checker.upper, options=opts, rng=seed)
    dt = time.perf_counter() - t0
    ok = res.success
    valid = bool(ok and np.all(checker.edges_free(res.path[:-1], res.path[1:], args.resolution)))
    return dict(success=ok, valid=valid if ok else None, seconds=dt, checks=res.stats.checks, calls=cc.calls,
                iterations=res.stats.iterations, nodes=sum(res.stats.nodes),
                waypoints=None if res.path is None else int(res.path.shape[0]), status=res.status.value)


def _run_ompl(checker, q0, q1, args) -> dict:
    from ompl import base as ob
    from ompl import geometric as og

    dim = checker.dim
    space = ob.RealVectorStateSpace(dim)
    bounds = ob.RealVectorBounds(dim)
    for i in range(dim):
        bounds.setLow(i, float(checker.lower[i]))
        bounds.setHigh(i, float(checker.upper[i]))
    space.setBounds(bounds)
    ss = og.SimpleSetup(space)
    calls = [0]
    buf = np.empty(dim)

    def valid(state) -> bool:
        calls[0] += 1
        for i in range(dim):
            buf[i] = state[i]
        return checker.is_free(buf)

    ss.setStateValidityChecker(valid)
    start = space.allocState()
    goal = space.allocState()
    for i in range(dim):
        start[i] = float(q0[i])
        goal[i] = float(q1[i])
    ss.setStartAndGoalStates(start, goal)
    si = ss.getSpaceInformation()
    si.setStateValidityCheckingResolution(args.resolution / space.getMaximumExtent())
    planner = og.RRTConnect(si)
    planner.setRange(args.range)
    ss.setPlanner(planner)
    ss.setup()
    c0 = checker.num_checks
    t0 = time.perf_counter()
    status = ss.solve(args.max_seconds)
    dt = time.perf_counter() - t0
    checks = checker.num_checks - c0
    ok = bool(ss.haveExactSolutionPath())
    waypoints = None
    valid_path = None
    if ok:
        path = ss.getSolutionPath()
        P = np.array([[path.getState(k)[i] for i in range(dim)] for k in range(path.getStateCount())])
        waypoints = int(P.shape[0])
        valid_path = bool(np.all(checker.edges_free(P[:-1], P[1:], args.resolution)))
    return dict(success=ok, valid=valid_path, seconds=dt, checks=checks, calls=calls[0],
                iterations=None, nodes=None, waypoints=waypoints, status=str(status))


def _describe(rows: list[dict]) -> dict:
    if not rows:
        return {}
    t = np.array([r["seconds"] for r in rows])
    return dict(n=len(rows), success=float(np.mean([r["success"] for r in rows])),
                median_s=float(np.median(t)), p95_s=float(np.percentile(t, 95)),
                median_checks=float(np.median([r["checks"] for r in rows])),
                median_calls=float(np.median([r["calls"] for r in rows])),
                invalid=int(sum(1 for r in rows if r["valid"] is False)))


def run(args: argparse.Namespace) -> int:
    """Run the benchmark; print a table; write ``rrtc_runs.jsonl`` and ``rrtc_summary.md`` under ``--out``."""
    if args.quick:
        args.problems = min(args.problems, 2)
        args.max_seconds = min(args.max_seconds, 5.0)
    planners = list(dict.fromkeys(args.planners))
    if "ompl" in planners:
        try:
            from ompl import util as ou

            ou.setLogLevel(ou.LogLevel.LOG_WARN)
            ou.RNG.setSeed(int(args.seed) + 1)
        except ImportError:
            print("[rrtc] ompl is not installed: running gcsbridge only")
            planners.remove("ompl")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs_path = out / "rrtc_runs.jsonl"
    problems = _problems(args)
    rows: list[dict] = []
    t_all = time.perf_counter()
    with runs_path.open("w") as fh:
        for family, name, scene in problems:
            checker = _scene_checker(scene, args.resolution)
            q0 = np.asarray(scene.start, dtype=float)
            q1 = np.asarray(scene.goals[0], dtype=float)
            if not (checker.is_free(q0) and checker.is_free(q1)):
                print(f"[rrtc] {name}: start or goal in collision for this checker; skipped")
                continue
            for trial in range(args.trials):
                seed = int(np.random.SeedSequence([args.seed, trial, len(rows)]).generate_state(1)[0])
                for planner in planners:
                    if planner == "ompl":
                        rec = _run_ompl(checker, q0, q1, args)
                    else:
                        rec = _run_ours(checker, q0, q1, args, seed, batched=planner == "gcsbridge-batched")
                    rec.update(planner=planner, family=family, problem=name, trial=trial)
                    rows.append(rec)
                    fh.write(json.dumps(rec) + "\n")
                    fh.flush()
                    print(f"{name:24s} {planner:17s} ok={int(rec['success'])} {rec['seconds']:7.3f}s "
                          f"checks={rec['checks']:7d} calls={rec['calls']:6d}")
                    sys.stdout.flush()
    families = list(dict.fromkeys(r["family"] for r in rows))
    lines = [
        f"# gcsbridge bench rrtc (range={args.range} rad, resolution={args.resolution} rad, "
        f"budget={args.max_seconds} s, shortcut={args.shortcut}, trials={args.trials})",
        "",
        "| family | planner | runs | success | median s | P95 s | median checks | median calls | invalid |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    summary: dict[str, dict] = {}
    for fam in families + ["ALL"]:
        for planner in planners:
            sel = [r for r in rows if r["planner"] == planner and (fam == "ALL" or r["family"] == fam)]
            d = _describe(sel)
            if not d:
                continue
            summary[f"{fam}/{planner}"] = d
            lines.append(f"| {fam} | {planner} | {d['n']} | {100 * d['success']:.0f}% | {d['median_s']:.3f} "
                         f"| {d['p95_s']:.3f} | {d['median_checks']:.0f} | {d['median_calls']:.0f} | "
                         f"{d['invalid']} |")
    if not summary:
        print("[rrtc] nothing ran")
        return 1
    for mine in ("gcsbridge", "gcsbridge-batched"):
        if f"ALL/{mine}" in summary and "ALL/ompl" in summary:
            ours, peer = summary[f"ALL/{mine}"], summary["ALL/ompl"]
            ratio = ours["median_s"] / peer["median_s"] if peer["median_s"] > 0 else math.nan
            lines += ["", f"median time ratio {mine} / OMPL: {ratio:.3f} (target <= 0.5); success "
                          f"{100 * ours['success']:.0f}% vs {100 * peer['success']:.0f}% (target >=)"]
    lines += ["", f"total wall time {time.perf_counter() - t_all:.1f} s"]
    text = "\n".join(lines)
    print(text)
    (out / "rrtc_summary.md").write_text(text + "\n")
    (out / "rrtc_summary.json").write_text(json.dumps(summary, indent=1))
    return 0
