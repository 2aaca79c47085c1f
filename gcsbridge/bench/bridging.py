"""``gcsbridge bench bridging``: the paper's Table II (Section IV.C) — reconnection strategies on randomized scenes.

For each trial ``t`` (seeded by ``(seed, t)`` only, see :func:`gcsbridge.bench.harness.trial_seed`):

1. generate a randomized scene of the family (``gcsbridge.scenes.generate_scene(family, rng)`` for the
   MotionBenchMaker families; the 2-D/3-D toy families use ``gcsbridge.scenes.toys``) and its collision checker;
2. build the initial map by the documented protocol of
   :func:`gcsbridge.bridging.initial_map.build_initial_map` (regions at start and goal plus randomly sampled
   collision-free seeds, IRIS-ZO by default, inflator selectable);
3. if start and goal are already connected, write a *skip* record (counted and excluded, as in the paper);
4. otherwise run each strategy (``direct_line``, ``rrtc``, ``hybrid``) on the identical initial map with the
   identical random stream — a paired comparison — and write one JSON line per strategy: success (start and goal
   connected), ``N_R^init``, ``N_V^init``, ``ΔN_R``, the reconnection time and its ``R + I + C`` split, ``[O, R, I]``.

The sweep is resumable (rerun the same command), runs on a process pool (``--jobs``) or a Dask cluster
(``--executor``), and ends with a summary in Table II's columns (``table2.md``, ``table2.csv``, ``table2.png``)
in ``--out``. Several scenes (``--scene cage,box``) run one sweep each (``--out/<scene>/``) and a combined summary.

Example (a few minutes on 2 cores)::

    gcsbridge bench bridging --scene cage --trials 3 --strategies direct_line,rrtc,hybrid --seed 0 --out runs/t2
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import sys
import time
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FileFormatError, InvalidInputError
from . import harness, summary

__all__ = ["SCENES", "MBM_FAMILIES", "TOY_FAMILIES", "STRATEGIES", "make_config", "parse_strategies", "parse_scenes",
           "TrialProblem", "make_problem", "make_trial_inflator", "bridging_options", "options_from_dict",
           "build_initial", "bridging_trial", "run_bridging_sweep", "add_arguments", "prepare_args", "run"]

logger = logging.getLogger(__name__)

NAME = "bridging"
PROTOCOL_VERSION = 1

MBM_FAMILIES = ("cage", "box", "table_pick", "table_under_pick", "bookshelf_small", "bookshelf_tall",
                "bookshelf_thin")
"""Single-arm Panda scene families (MotionBenchMaker); the paper's Table II uses the first four."""
TOY_FAMILIES = ("maze_2d", "narrow_passage_2d", "narrow_passage_3d", "two_rooms_2d")
"""Point-robot toy families (seconds per trial; for quick checks and the tests)."""
SCENES = MBM_FAMILIES + TOY_FAMILIES
STRATEGIES = ("direct_line", "rrtc", "hybrid")


# ----------------------------------------------------------------------------------------------------------------
# configuration
# ----------------------------------------------------------------------------------------------------------------
def make_config(
    scene: str,
    *,
    seed: int = 0,
    inflator: str = "iris_zo",
    inflator_options: Mapping[str, Any] | None = None,
    num_random_seeds: int | None = None,
    bridging_options: Mapping[str, Any] | None = None,
    quick: bool = False,
) -> dict:
    """The hashed configuration of one scene's sweep (validated; unknown scene -> InvalidInputError)."""
    if scene not in SCENES:
        raise InvalidInputError(f"unknown scene {scene!r}; choose from {', '.join(SCENES)}")
    if quick and inflator == "iris_zo" and not inflator_options:
        inflator_options = QUICK_IRIS_ZO  # stored in the config, so the hash changes with these options
    if quick:
        bridging_options = {**QUICK_BRIDGING, **dict(bridging_options or {})}
    return {
        "protocol": PROTOCOL_VERSION,
        "scene": scene,
        "seed": int(seed),
        "inflator": inflator,
        "inflator_options": dict(inflator_options or {}),
        "num_random_seeds": num_random_seeds,
        "bridging_options": dict(bridging_options or {}),
        "quick": bool(quick),
    }


def parse_strategies(text: str | Sequence[str]) -> list[str]:
    """``"direct_line,rrtc"`` -> list; unknown names -> InvalidInputError naming them."""
    items = [s.strip() for s in (text.split(",") if isinstance(text, str) else text) if s.strip()]
    bad = [s for s in items if s not in STRATEGIES]
    if bad or not items:
        raise InvalidInputError(f"unknown strategy {bad or text!r}; choose from {', '.join(STRATEGIES)}")
    return list(dict.fromkeys(items))


def parse_scenes(text: str) -> list[str]:
    items = [s.strip() for s in text.split(",") if s.strip()]
    bad = [s for s in items if s not in SCENES]
    if bad or not items:
        raise InvalidInputError(f"unknown scene {bad or text!r}; choose from {', '.join(SCENES)}")
    return list(dict.fromkeys(items))


# ----------------------------------------------------------------------------------------------------------------
# one trial
# ----------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class TrialProblem:
    """A generated planning problem: collision checker, start, goal and the obstacles for convex IRIS."""

    name: str
    robot: str
    checker: Any
    start: np.ndarray
    goal: np.ndarray
    scene: Any = None


def make_problem(family: str, rng: np.random.Generator) -> TrialProblem:
    """Generate trial's scene of ``family`` from ``rng`` and build its collision checker."""
    if family in MBM_FAMILIES:
        from ..scenes import generate_scene, make_checker

        scene = generate_scene(family, rng)
        checker = make_checker(scene)
        goal = scene.goals[0] if len(scene.goals) else None
        return TrialProblem(family, str(scene.robot), checker, np.asarray(scene.start, float),
                            np.asarray(goal, float), scene)
    if family in TOY_FAMILIES:
        from ..scenes import toys

        if family == "maze_2d":
            ts = toys.maze_2d(rng, rows=4, cols=4)
        elif family == "narrow_passage_2d":
            ts = toys.narrow_passage_2d(width=0.15, rng=rng)
        elif family == "narrow_passage_3d":
            ts = toys.narrow_passage_3d(rng=rng)
        else:
            ts = toys.two_rooms_2d(rng)
        return TrialProblem(family, "point", ts.checker, np.asarray(ts.start), np.asarray(ts.goal), ts)
    raise InvalidInputError(f"unknown scene {family!r}; choose from {', '.join(SCENES)}")


def make_trial_inflator(config: Mapping[str, Any], problem: TrialProblem):
    """The region generator named in the config, built for this trial's checker."""
    from ..iris.registry import make_inflator

    opts = dict(config.get("inflator_options") or {})
    return make_inflator(config["inflator"], problem.checker, **opts)


QUICK_IRIS_ZO = {"max_iterations": 1, "num_particles": 200, "epsilon": 0.05, "max_iterations_separating_planes": 8,
                 "mixing_steps": 20, "relax_margin": True}
"""IRIS-ZO options of ``--quick``: one outer iteration, 200 particles, epsilon 0.05, 8 inner rounds (the modest
options of ``examples/panda_bridging_mbm.py``: about 1–2 s per Panda region on one core, against minutes with
Drake's defaults; smaller, less certain regions)."""

QUICK_BRIDGING = {"max_iterations": 20, "max_time": 120.0,
                  "local_rrtc": {"n_maxiter": 3, "n_restart": 2, "witness_step": 0.02, "max_witness_repairs": 50,
                                 "rrt": {"max_iterations": 1500, "max_seconds": 4.0}}}
"""GCS-Bridging budgets of ``--quick`` (those of ``examples/panda_bridging_mbm.py``, plus at most 20 pairs): at most
120 s per strategy and trial, RRT-Connect calls of at most 1500 iterations / 4 s, 3 box doublings x 2 restarts."""


def bridging_options(config: Mapping[str, Any]):
    """:class:`~gcsbridge.bridging.GcsBridgingOptions` of the config: stop as soon as start and goal connect (the
    paper's success criterion), plus the user's overrides (``max_time``, ``max_iterations``, ...)."""
    from ..bridging import GcsBridgingOptions

    kw: dict[str, Any] = {"stop_when_start_goal_connected": True}
    kw.update(config.get("bridging_options") or {})
    return options_from_dict(GcsBridgingOptions, kw)


def options_from_dict(cls, values: Mapping[str, Any], base: Any = None):
    """Build an options dataclass from a JSON dict of overrides over ``base`` (default ``cls()``); a dict value for
    a field whose value is itself an options dataclass overrides that nested dataclass field by field, keeping its
    other defaults (``{"local_rrtc": {"rrt": {"max_iterations": 2000}}}`` keeps the default ``batch_size``)."""
    base = cls() if base is None else base
    kw: dict[str, Any] = {}
    for key, v in values.items():
        if not hasattr(base, key):
            raise InvalidInputError(f"{cls.__name__} has no option {key!r}")
        cur = getattr(base, key)
        if isinstance(v, Mapping) and dataclasses.is_dataclass(cur):
            v = options_from_dict(type(cur), v, base=cur)
        kw[key] = v
    return dataclasses.replace(base, **kw)


def build_initial(config: Mapping[str, Any], problem: TrialProblem, inflator, rng: np.random.Generator):
    """The initial map of a trial (Section IV's protocol): see :func:`gcsbridge.bridging.initial_map.build_initial_map`.

    Returns the :class:`~gcsbridge.bridging.initial_map.InitialMap`.
    """
    from ..bridging.initial_map import build_initial_map

    kw: dict[str, Any] = {}
    if config.get("num_random_seeds") is not None:
        kw["num_random_seeds"] = int(config["num_random_seeds"])
    return build_initial_map(problem.checker, problem.start, problem.goal, inflator, rng=rng,
                             executor="serial", **kw)


def bridging_trial(config: Mapping[str, Any], trial: int, units: Sequence[str]) -> Iterator[dict]:
    """One trial of Table II (see the module docstring). Yields a skip record or one record per strategy."""
    from ..bridging import gcs_bridging

    seed = int(config["seed"])
    problem = make_problem(config["scene"], np.random.default_rng(harness.trial_seed(seed, trial, 0)))
    inflator = make_trial_inflator(config, problem)
    init = build_initial(config, problem, inflator, np.random.default_rng(harness.trial_seed(seed, trial, 1)))
    graph = init.graph
    base = {
        "scene": config["scene"],
        "robot": problem.robot,
        "n_regions_init": len(graph),
        "n_components_init": graph.num_components,
        "seconds_initial_map": init.seconds,
        "num_failed_inflations_init": init.num_failed_inflations,
    }
    if init.start_goal_connected:
        yield {"kind": "skip", "reason": "already_connected", **base}
        return
    options = bridging_options(config)
    for strategy in units:
        t0 = time.perf_counter()
        rec: dict[str, Any] = {"kind": "result", "unit": strategy, "strategy": strategy, **base}
        try:
            res = gcs_bridging(graph, problem.checker, inflator, strategy=strategy, options=options,
                               executor="serial", rng=np.random.default_rng(harness.trial_seed(seed, trial, 2)),
                               start=problem.start, goal=problem.goal)
        except Exception as exc:  # a failure of the method on this trial, recorded (not a harness error)
            logger.exception("trial %d, strategy %s raised", trial, strategy)
            rec.update(status="error", success=False, error=f"{type(exc).__name__}: {exc}",
                       delta_regions=0, seconds=time.perf_counter() - t0)
            yield rec
            continue
        outcomes: dict[str, int] = {}
        for p in res.pair_log:
            outcomes[p.outcome.value] = outcomes.get(p.outcome.value, 0) + 1
        rec.update(
            status=res.status.value,
            success=bool(res.success),
            n_regions_final=res.num_regions_after,
            n_components_final=res.num_components_after,
            delta_regions=res.num_added,
            seconds=res.times.total,
            seconds_rrt=res.times.rrt,
            seconds_inflation=res.times.inflation,
            seconds_connectivity=res.times.connectivity,
            iterations=[res.iterations.outer, res.iterations.rrt, res.iterations.inflation],
            num_inflations=res.num_inflations,
            pair_outcomes=outcomes,
        )
        yield rec


# ----------------------------------------------------------------------------------------------------------------
# sweep + summary (Python API)
# ----------------------------------------------------------------------------------------------------------------
def run_bridging_sweep(
    scene: str,
    *,
    trials: int,
    strategies: Sequence[str] = STRATEGIES,
    seed: int = 0,
    out: str | Path,
    inflator: str = "iris_zo",
    inflator_options: Mapping[str, Any] | None = None,
    num_random_seeds: int | None = None,
    bridging_options: Mapping[str, Any] | None = None,
    quick: bool = False,
    executor=None,
    jobs: int = 1,
    progress: bool = True,
    figure: bool = True,
) -> summary.SummaryFiles:
    """Run (or resume) the Table II sweep of one scene and write its summary; see the module docstring.

    ``executor`` may be any :class:`concurrent.futures.Executor` (e.g. a Dask ``client.get_executor()``).
    """
    strategies = parse_strategies(strategies)
    config = make_config(scene, seed=seed, inflator=inflator, inflator_options=inflator_options,
                         num_random_seeds=num_random_seeds, bridging_options=bridging_options, quick=quick)
    rep = harness.run_sweep(NAME, bridging_trial, config, trials=trials, units=strategies, out=out,
                            executor=executor, jobs=jobs, progress=progress)
    if rep.num_errors:
        logger.warning("%d trial(s) raised (tracebacks in %s); a rerun retries them", rep.num_errors, rep.log_path)
    sf = harness.read_results(rep.path)
    sf = harness.SweepFile(sf.path, sf.header, [r for r in sf.records if r["trial"] < trials])
    return summary.write_summary(sf, strategies=strategies, figure=figure)


# ----------------------------------------------------------------------------------------------------------------
# CLI
# ----------------------------------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", default="cage",
                        help=f"scene family, or several separated by commas; one of {', '.join(SCENES)}")
    parser.add_argument("--trials", type=int, default=10, help="trials per scene, >= 1 (the paper: 100)")
    parser.add_argument("--strategies", default=",".join(STRATEGIES),
                        help="comma-separated reconnection strategies: direct_line, rrtc, hybrid")
    parser.add_argument("--seed", type=int, default=0, help="sweep seed; trial t uses SeedSequence(seed, (t, ...))")
    parser.add_argument("--out", type=Path, default=Path("bench-results/bridging"),
                        help="output folder (created; must be writable)")
    parser.add_argument("--inflator", default="iris_zo", help="region generator: iris_zo, convex (toys), "
                        "drake_iris_zo, drake_iris_np2")
    parser.add_argument("--num-random-seeds", type=int, default=None,
                        help="random collision-free seeds of the initial map, >= 0 (None: the protocol's)")
    parser.add_argument("--max-time", type=float, default=None,
                        help="bridging budget per strategy (s), > 0 (None: unlimited, or 120 with --quick)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="bridging budget: outer iterations O, >= 1 (None: unlimited, or 20 with --quick)")
    parser.add_argument("--quick", action="store_true",
                        help="small IRIS-ZO and bridging budgets (QUICK_IRIS_ZO, QUICK_BRIDGING): fast, less faithful")
    parser.add_argument("--jobs", type=int, default=1, help="local worker processes (trials run in parallel), >= 1")
    parser.add_argument("--executor", default=None,
                        help="dask.distributed scheduler address (tcp://host:8786), or local[:N] for a LocalCluster")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--no-figure", action="store_true", help="no box-plot figure")


def prepare_args(args: argparse.Namespace) -> None:
    """Check the names in the arguments before anything runs (``gcsbridge bench bridging`` calls it first; the
    numbers and ``--out`` are checked by :func:`gcsbridge.cli.validate_args`). Raises InvalidInputError."""
    try:
        parse_scenes(args.scene)
    except InvalidInputError as exc:
        raise InvalidInputError(f"argument --scene: {exc}") from None
    try:
        parse_strategies(args.strategies)
    except InvalidInputError as exc:
        raise InvalidInputError(f"argument --strategies: {exc}") from None
    from ..iris.registry import available_inflators

    if args.inflator not in available_inflators():
        raise InvalidInputError(f"argument --inflator: unknown or unavailable inflator {args.inflator!r}; "
                                f"available: {', '.join(available_inflators())}")


def _unfinished_trials(path: Path, trials: int, strategies: Sequence[str]) -> list[int]:
    """Trials ``< trials`` of a results file without a record for every strategy (and not skipped)."""
    done = harness.read_results(path).done()
    out = []
    for t in range(trials):
        d = done.get(t, set())
        if d is not None and any(u not in d for u in strategies):
            out.append(t)
    return out


def run(args: argparse.Namespace) -> int:
    try:
        scenes = parse_scenes(args.scene)
        strategies = parse_strategies(args.strategies)
        if args.trials < 1:
            raise InvalidInputError(f"--trials must be >= 1, got {args.trials}")
        bopts = {k: v for k, v in (("max_time", args.max_time), ("max_iterations", args.max_iterations))
                 if v is not None}
        from ..iris.registry import available_inflators

        if args.inflator not in available_inflators():
            raise InvalidInputError(f"unknown or unavailable inflator {args.inflator!r}; available: "
                                    f"{', '.join(available_inflators())}")
        executor, close = harness.make_executor(args.executor, args.jobs) if args.executor else (None, lambda: None)
    except (InvalidInputError, FileFormatError) as exc:
        print(f"gcsbridge bench bridging: {exc}", file=sys.stderr)
        return 2
    if args.executor is None and args.jobs > 1:
        executor, close = harness.make_executor(None, args.jobs)
    rows: list[summary.Table2Row] = []
    failed_trials: dict[str, list[int]] = {}
    try:
        for scene in scenes:
            out = args.out / scene if len(scenes) > 1 else args.out
            try:
                files = run_bridging_sweep(
                    scene, trials=args.trials, strategies=strategies, seed=args.seed, out=out,
                    inflator=args.inflator, num_random_seeds=args.num_random_seeds, bridging_options=bopts,
                    quick=args.quick, executor=executor, progress=not args.no_progress,
                    figure=not args.no_figure,
                )
            except (InvalidInputError, FileFormatError) as exc:
                print(f"gcsbridge bench bridging: {exc}", file=sys.stderr)
                return 2
            rows += files.rows
            print(f"{scene}: results {out / harness.RESULTS_NAME}, summary {files.markdown}")
            bad = _unfinished_trials(out / harness.RESULTS_NAME, args.trials, strategies)
            if bad:
                failed_trials[scene] = bad
    except KeyboardInterrupt:
        print("\ninterrupted: finished trials are saved; rerun the same command to resume", file=sys.stderr)
        return 130
    finally:
        close()
    table = summary.to_markdown(rows)
    if len(scenes) > 1:
        (args.out / "table2.md").write_text("# Table II (measured)\n\n" + table, encoding="utf-8")
        (args.out / "table2.csv").write_text(summary.to_csv(rows), encoding="utf-8")
    print()
    print(table)
    if failed_trials:
        for scene, bad in failed_trials.items():
            out = args.out / scene if len(scenes) > 1 else args.out
            print(f"gcsbridge bench bridging: {scene}: {len(bad)} trial(s) raised and have no results "
                  f"(trials {bad[:10]}{' ...' if len(bad) > 10 else ''}); the tracebacks are in "
                  f"{out / harness.LOG_NAME}", file=sys.stderr)
        return 1
    return 0
