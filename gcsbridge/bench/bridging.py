"""``gcsbridge bench bridging``: the paper's Table II (Section IV.C): reconnection strategies, random scenes.

For each trial ``t`` (seeded by ``(seed, t)`` only, see :func:`gcsbridge.bench.harness.trial_seed`):

1. generate a randomized scene of the family (``gcsbridge.scenes.generate_scene(family, rng)`` for the
   MotionBenchMaker families; ``dual_iiwa``: the bimanual shelves with the milestones q0 -> q1 -> q2 -> q3;
   ``dual_panda``: ``dual_panda_scene(rng)``; the 2-D/3-D toy families use ``gcsbridge.scenes.toys``) and its
   collision checker;
2. build the initial map by the documented protocol of
   :func:`gcsbridge.bridging.initial_map.build_initial_map` (regions at start and goal plus ``K`` randomly
   sampled collision-free seeds, IRIS-ZO by default, inflator selectable; :func:`build_sequence_initial_map`
   for a milestone sequence), ``K`` drawn per trial by :func:`seed_count_distribution`
   (``num_random_seeds="paper"``, the default) so that ``N_R^init`` has the paper's per-scene mean and std;
   the seeds are uniform in the joint limits, or with ``--seed-distribution near_path`` drawn around the
   start–goal segment (:func:`~gcsbridge.bridging.initial_map.sample_near_path_seeds`, our protocol option);
3. if start and goal (all milestones) are already connected, write a *skip* record (counted and excluded, as
   in the paper);
4. otherwise run each strategy (``direct_line``, ``rrtc``, ``hybrid``) on the identical initial map with the
   identical random stream — a paired comparison — and write one JSON line per strategy: success (start and
   goal connected), ``N_R^init``, ``N_V^init``, ``ΔN_R``, the reconnection time and its ``R + I + C`` split,
   ``[O, R, I]``.

Default fidelity: the inflator's default options (``iris_zo``: Drake's ``IrisZoOptions`` defaults) and the
default bridging budgets; ``--quick`` is the labelled fast mode (:data:`QUICK_IRIS_ZO`,
:data:`QUICK_BRIDGING`). The sweep is resumable (rerun the same command; each sitting appends its command,
commit and machine to ``sessions.jsonl``), runs on a process pool (``--jobs``) or a Dask cluster
(``--executor``), and ends with a summary in Table II's columns (``table2.md``, ``table2.csv``,
``table2.png``) in ``--out``. Several scenes (``--scene cage,box``) run one sweep each (``--out/<scene>/``)
and a combined summary.

Example (a few minutes on 2 cores)::

    gcsbridge bench bridging --scene cage --trials 3 --strategies direct_line,rrtc,hybrid --seed 0 \
        --out runs/t2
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

from .._validation import check_scalar
from ..errors import FileFormatError, InvalidInputError, MarginError
from . import harness, summary

__all__ = ["SCENES", "MBM_FAMILIES", "DUAL_FAMILIES", "TOY_FAMILIES", "STRATEGIES", "PAPER_SEEDS",
           "seed_count_distribution", "draw_num_random_seeds", "seed_distribution_config",
           "build_sequence_initial_map",
           "initial_map_trial", "write_session", "make_config", "parse_strategies", "parse_scenes",
           "TrialProblem", "make_problem", "make_trial_inflator", "bridging_options", "options_from_dict",
           "build_initial", "bridging_trial", "run_bridging_sweep", "add_arguments", "prepare_args", "run"]

logger = logging.getLogger(__name__)

NAME = "bridging"
PROTOCOL_VERSION = 2
"""2: paper-calibrated seed count (``num_random_seeds="paper"``), dual-arm scenes, fidelity in the config."""

MBM_FAMILIES = ("cage", "box", "table_pick", "table_under_pick", "bookshelf_small", "bookshelf_tall",
                "bookshelf_thin")
"""Single-arm Panda scene families (MotionBenchMaker); the paper's Table II uses the first four."""
TOY_FAMILIES = ("maze_2d", "narrow_passage_2d", "narrow_passage_3d", "two_rooms_2d")
"""Point-robot toy families (seconds per trial; for quick checks and the tests)."""
DUAL_FAMILIES = ("dual_iiwa", "dual_panda")
"""Dual-arm rows of Table II: (e) dual iiwa on the bimanual shelves, start q0 then the three goals q1 -> q2 ->
q3 (``gcsbridge.scenes.bimanual_shelves_scene``; the scene is fixed, the initial map's random seeds vary per
trial);
(f) dual Panda pick (``gcsbridge.scenes.bimanual.dual_panda_scene(rng)``: goals drawn per trial; goal 0)."""
SCENES = MBM_FAMILIES + DUAL_FAMILIES + TOY_FAMILIES
STRATEGIES = ("direct_line", "rrtc", "hybrid")
PAPER_SEEDS = "paper"
"""``num_random_seeds="paper"`` (the default protocol): the number of random seeds of each trial's initial map
is drawn from :func:`seed_count_distribution` so that ``N_R^init`` follows the paper's per-scene mean and
std."""


# ------------------------------------------------------------------------------------------------------------
# configuration
# ------------------------------------------------------------------------------------------------------------
def make_config(
    scene: str,
    *,
    seed: int = 0,
    inflator: str = "iris_zo",
    inflator_options: Mapping[str, Any] | None = None,
    num_random_seeds: int | str | None = PAPER_SEEDS,
    bridging_options: Mapping[str, Any] | None = None,
    quick: bool = False,
    seed_distribution: str = "uniform",
    near_path_sigma: float | None = None,
) -> dict:
    """The hashed configuration of one scene's sweep (validated; unknown scene -> InvalidInputError).

    ``num_random_seeds``: ``"paper"`` (default; per-trial count from :func:`seed_count_distribution`), an
    integer (that many seeds in every trial), or None
    (:func:`~gcsbridge.bridging.initial_map.build_initial_map`'s default). ``quick`` selects
    :data:`QUICK_IRIS_ZO` and :data:`QUICK_BRIDGING`; otherwise the regions use the inflator's default options
    (for ``iris_zo``: Drake's ``IrisZoOptions`` defaults, the paper's fidelity) and the default
    :class:`~gcsbridge.bridging.GcsBridgingOptions`. The config records ``"fidelity"``.

    ``seed_distribution``: where the random seeds are drawn (:func:`seed_distribution_config`): ``"uniform"``
    (default) adds nothing to the config, so a default config and its hash are those of earlier versions;
    ``"near_path"`` adds ``"seed_distribution": {"kind": "near_path", "sigma": near_path_sigma}`` (default
    sigma :data:`~gcsbridge.bridging.initial_map.NEAR_PATH_SIGMA`).
    """
    if scene not in SCENES:
        raise InvalidInputError(f"unknown scene {scene!r}; choose from {', '.join(SCENES)}")
    seed_dist = seed_distribution_config(seed_distribution, near_path_sigma)
    if num_random_seeds is not None and num_random_seeds != PAPER_SEEDS:
        if isinstance(num_random_seeds, bool) or not isinstance(num_random_seeds, (int, np.integer)) \
                or num_random_seeds < 0:
            raise InvalidInputError(f"num_random_seeds must be an integer >= 0, {PAPER_SEEDS!r} or None, got "
                                    f"{num_random_seeds!r}")
        num_random_seeds = int(num_random_seeds)
    if num_random_seeds == PAPER_SEEDS and scene not in _PAPER_COUNTS:
        num_random_seeds = None  # toys: the paper has no numbers; the builder's default
    if quick and inflator == "iris_zo" and not inflator_options:
        inflator_options = QUICK_IRIS_ZO  # stored in the config, so the hash changes with these options
    if quick:
        bridging_options = {**QUICK_BRIDGING, **dict(bridging_options or {})}
    cfg = {
        "protocol": PROTOCOL_VERSION,
        "scene": scene,
        "seed": int(seed),
        "inflator": inflator,
        "inflator_options": dict(inflator_options or {}),
        "num_random_seeds": num_random_seeds,
        "bridging_options": dict(bridging_options or {}),
        "quick": bool(quick),
        "fidelity": "quick" if quick else "default",
    }
    if num_random_seeds == PAPER_SEEDS:
        cfg["seed_count_distribution"] = seed_count_distribution(scene)
    if seed_dist is not None:
        cfg["seed_distribution"] = seed_dist
    return cfg


def seed_distribution_config(name: str = "uniform", sigma: float | None = None) -> dict | None:
    """The config entry of the seed distribution: None for ``"uniform"`` (the default, no key, so the config
    of a plain run is unchanged), ``{"kind": "near_path", "sigma": sigma}`` for ``"near_path"``. Bad names
    or sigmas raise InvalidInputError
    (:func:`~gcsbridge.bridging.initial_map.check_seed_distribution`)."""
    from ..bridging.initial_map import check_seed_distribution

    name, sigma = check_seed_distribution(name, sigma)
    return None if name == "uniform" else {"kind": name, "sigma": sigma}


def _seed_distribution_kwargs(config: Mapping[str, Any]) -> dict[str, Any]:
    """``seed_distribution`` / ``near_path_sigma`` keywords of the initial-map builders from the config."""
    d = config.get("seed_distribution")
    return {} if d is None else {"seed_distribution": d["kind"], "near_path_sigma": d["sigma"]}


# ------------------------------------------------------------------------------------------------------------
# the paper-calibrated number of random seeds
# ------------------------------------------------------------------------------------------------------------
_FIXED_REGIONS = {"dual_iiwa": 4}
"""Regions at fixed configurations per scene: start and goal (2), the dual iiwa's four milestones (4)."""
_PAPER_COUNTS = {k: (v[0], v[1], _FIXED_REGIONS.get(k, 2)) for k, v in summary.PAPER_INIT.items()}
"""scene: (the paper's N_R^init mean, std, regions at fixed configurations)."""


def seed_count_distribution(scene: str) -> dict:
    """The distribution of the number ``K`` of random seeds of a trial's initial map (our protocol choice).

    The paper does not state its seed count; its Table II states ``N_R^init`` (mean ± std) per scene. A map
    has ``N_R^init = F + K - f`` regions: ``F`` at the fixed configurations (start and goal; the four
    milestones of the dual iiwa), ``K`` at random seeds, minus the ``f`` random seeds whose inflation is
    refused (0 in our calibration runs, see docs/reproduction.md). So ``K`` gets mean ``m = mean - F`` and
    variance ``v = std^2``:

    * ``v > m``: negative binomial with ``r = m^2 / (v - m)`` and ``p = m / v`` (mean ``m``, variance ``v``);
    * ``v < m``: binomial with ``n = round(m^2 / (m - v))`` and ``p = m / n`` (mean ``m``, variance about
      ``v``);
    * ``v == m``: Poisson with mean ``m``.

    Returns a JSON-able dict: ``kind``, its parameters, ``fixed`` (``F``), and the paper's ``target`` mean and
    std.
    """
    if scene not in _PAPER_COUNTS:
        raise InvalidInputError(f"no paper seed count for scene {scene!r}; choose from "
                                f"{', '.join(_PAPER_COUNTS)}")
    mean, std, fixed = _PAPER_COUNTS[scene]
    m, v = mean - fixed, std * std
    out: dict[str, Any] = {"fixed": fixed, "target": [mean, std]}
    if v > m:
        out.update(kind="negative_binomial", r=m * m / (v - m), p=m / v)
    elif v < m:
        n = int(round(m * m / (m - v)))
        out.update(kind="binomial", n=n, p=m / n)
    else:
        out.update(kind="poisson", lam=m)
    return out


def draw_num_random_seeds(dist: Mapping[str, Any], rng: np.random.Generator) -> int:
    """One draw of ``K`` from a :func:`seed_count_distribution` dict."""
    kind = dist["kind"]
    if kind == "negative_binomial":
        return int(rng.negative_binomial(dist["r"], dist["p"]))
    if kind == "binomial":
        return int(rng.binomial(dist["n"], dist["p"]))
    if kind == "poisson":
        return int(rng.poisson(dist["lam"]))
    raise InvalidInputError(f"unknown seed count distribution {kind!r}")


def _num_random_seeds(config: Mapping[str, Any], trial: int) -> int | None:
    """The trial's seed count: drawn from its own stream ``(seed, trial, 3)`` under the paper protocol."""
    k = config.get("num_random_seeds")
    if k == PAPER_SEEDS:
        gen = np.random.default_rng(harness.trial_seed(int(config["seed"]), trial, 3))
        return draw_num_random_seeds(config["seed_count_distribution"], gen)
    return None if k is None else int(k)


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


# ------------------------------------------------------------------------------------------------------------
# one trial
# ------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class TrialProblem:
    """A generated planning problem: collision checker, start, goal and the obstacles for convex IRIS."""

    name: str
    robot: str
    checker: Any
    start: np.ndarray
    goal: np.ndarray
    scene: Any = None
    milestones: tuple = ()
    """All configurations to connect, in order (start, goals...); empty means ``(start, goal)``."""

    @property
    def sequence(self) -> tuple:
        """``(start, goal)``, or the milestone sequence (dual iiwa: q0 -> q1 -> q2 -> q3)."""
        return tuple(self.milestones) if self.milestones else (self.start, self.goal)


def make_problem(family: str, rng: np.random.Generator) -> TrialProblem:
    """Generate trial's scene of ``family`` from ``rng`` and build its collision checker."""
    if family in MBM_FAMILIES:
        from ..scenes import generate_scene, make_checker

        scene = generate_scene(family, rng)
        checker = make_checker(scene)
        goal = scene.goals[0] if len(scene.goals) else None
        return TrialProblem(family, str(scene.robot), checker, np.asarray(scene.start, float),
                            np.asarray(goal, float), scene)
    if family in DUAL_FAMILIES:
        from ..scenes import make_checker
        from ..scenes.bimanual import bimanual_shelves_scene, dual_panda_scene

        if family == "dual_iiwa":  # fixed scene; the three goals in sequence
            scene = bimanual_shelves_scene()
            ms = tuple(np.asarray(q, float) for q in [scene.start, *scene.goals])
        else:  # goals drawn per trial; goal 0 (arm 1 lower / arm 2 upper compartment)
            scene = dual_panda_scene(rng)
            ms = (np.asarray(scene.start, float), np.asarray(scene.goals[0], float))
        return TrialProblem(family, str(scene.robot), make_checker(scene), ms[0], ms[-1], scene,
                            ms if len(ms) > 2 else ())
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


QUICK_IRIS_ZO = {"max_iterations": 1, "num_particles": 200, "epsilon": 0.05,
                 "max_iterations_separating_planes": 8, "mixing_steps": 20, "relax_margin": True}
"""IRIS-ZO options of ``--quick``: one outer iteration, 200 particles, epsilon 0.05, 8 inner rounds (the
modest options of ``examples/panda_bridging_mbm.py``: about 1–2 s per Panda region on one core, against
minutes with Drake's defaults; smaller, less certain regions)."""

QUICK_BRIDGING = {"max_iterations": 20, "max_time": 120.0,
                  "local_rrtc": {"n_maxiter": 3, "n_restart": 2, "witness_step": 0.02,
                                 "max_witness_repairs": 50,
                                 "rrt": {"max_iterations": 1500, "max_seconds": 4.0}}}
"""GCS-Bridging budgets of ``--quick`` (those of ``examples/panda_bridging_mbm.py``, plus at most 20 pairs):
at most 120 s per strategy and trial, RRT-Connect calls of at most 1500 iterations / 4 s, 3 box doublings x 2
restarts."""


def bridging_options(config: Mapping[str, Any]):
    """:class:`~gcsbridge.bridging.GcsBridgingOptions` of the config: stop as soon as start and goal connect
    (the paper's success criterion), plus the user's overrides (``max_time``, ``max_iterations``, ...)."""
    from ..bridging import GcsBridgingOptions

    kw: dict[str, Any] = {"stop_when_start_goal_connected": True}
    kw.update(config.get("bridging_options") or {})
    return options_from_dict(GcsBridgingOptions, kw)


def options_from_dict(cls, values: Mapping[str, Any], base: Any = None):
    """Build an options dataclass from a JSON dict of overrides over ``base`` (default ``cls()``); a dict
    value for a field whose value is itself an options dataclass overrides that nested dataclass field by
    field, keeping its other defaults (``{"local_rrtc": {"rrt": {"max_iterations": 2000}}}`` keeps the default
    ``batch_size``)."""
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


def build_initial(config: Mapping[str, Any], problem: TrialProblem, inflator, rng: np.random.Generator,
                  num_random_seeds: int | None = None):
    """The initial map of a trial (Section IV's protocol): see
    :func:`gcsbridge.bridging.initial_map.build_initial_map` (start and goal), or
    :func:`build_sequence_initial_map` (a milestone sequence).

    ``num_random_seeds`` (the trial's drawn count) overrides the config's; returns the
    :class:`~gcsbridge.bridging.initial_map.InitialMap`.
    """
    from ..bridging.initial_map import build_initial_map

    k = num_random_seeds
    if k is None and config.get("num_random_seeds") not in (None, PAPER_SEEDS):
        k = int(config["num_random_seeds"])
    dist = _seed_distribution_kwargs(config)
    if len(problem.sequence) > 2:
        return build_sequence_initial_map(problem.checker, problem.sequence, inflator,
                                          num_random_seeds=10 if k is None else k, rng=rng, **dist)
    kw: dict[str, Any] = {} if k is None else {"num_random_seeds": k}
    return build_initial_map(problem.checker, problem.start, problem.goal, inflator, rng=rng,
                             executor="serial", **kw, **dist)


@dataclasses.dataclass(frozen=True)
class SequenceInitialMap:
    """Initial map of a milestone sequence (fields as :class:`~gcsbridge.bridging.initial_map.InitialMap`)."""

    graph: Any
    milestones: tuple
    num_failed_inflations: int
    seconds: float

    @property
    def start_goal_connected(self) -> bool:
        """All milestones already in one component (every leg connected): an initialization failure."""
        return _legs_connected(self.graph, self.milestones)


def _containing(graph, q, tol: float = 1e-6) -> list[int]:
    return [i for i in graph.ids() if graph.region(i).contains(q, tol=tol)]


def _legs_connected(graph, milestones) -> bool:
    ids = [_containing(graph, q) for q in milestones]
    if any(not x for x in ids):
        return False
    return all(any(graph.connected(a, b) for a in ids[k] for b in ids[k + 1]) for k in range(len(ids) - 1))


def build_sequence_initial_map(checker: Any, milestones: Sequence[np.ndarray], inflator, *,
                               num_random_seeds: int,
                               rng: np.random.Generator, max_samples: int = 100_000,
                               seed_distribution: str = "uniform",
                               near_path_sigma: float | None = None) -> SequenceInitialMap:
    """Initial map for a sequence of milestones (the dual iiwa's q0 -> q1 -> q2 -> q3): one region at each
    milestone, then ``num_random_seeds`` collision-free seeds outside them (uniform, or ``"near_path"``:
    around the polyline through the milestones,
    :func:`~gcsbridge.bridging.initial_map.sample_near_path_seeds`), inflated in this process, and the
    overlap graph. The same protocol as
    :func:`~gcsbridge.bridging.initial_map.build_initial_map` with more than two fixed configurations.

    Raises
    ------
    InCollisionError
        A milestone is in collision or its region does not contain it.
    """
    from ..bridging.initial_map import check_seed_distribution, sample_initial_seeds
    from ..bridging.parallel import InflationTask, run_inflation_tasks
    from ..errors import InCollisionError
    from ..graph import RegionGraph
    from ..sets import HPolyhedron

    t0 = time.perf_counter()
    seed_distribution, near_path_sigma = check_seed_distribution(seed_distribution, near_path_sigma)
    ms = [np.asarray(q, float) for q in milestones]
    dom = HPolyhedron.from_box(checker.lower, checker.upper)
    sample_rng, ms_rng, seed_rng = rng.spawn(3)
    tasks = [InflationTask(index=k, path_index=k, seed=q, domain=dom, rng=r)
             for k, (q, r) in enumerate(zip(ms, ms_rng.spawn(len(ms))))]
    base = []
    for k, o in enumerate(run_inflation_tasks(inflator, tasks, "serial")):
        if o.result is None or not o.result.region.contains(ms[k], tol=1e-6):
            raise InCollisionError(f"build_sequence_initial_map: no region contains milestone {k}")
        base.append(o.result)
    seeds = sample_initial_seeds(checker, int(num_random_seeds), distribution=seed_distribution, path=ms,
                                 sigma=near_path_sigma, rng=sample_rng, max_samples=max_samples,
                                 exclude=[r.region for r in base])[0]
    streams = seed_rng.spawn(len(seeds)) if len(seeds) else []
    tasks = [InflationTask(index=k, path_index=k, seed=q, domain=dom, rng=streams[k])
             for k, q in enumerate(seeds)]
    outs = run_inflation_tasks(inflator, tasks, "serial", skip_invalid_seeds=True)
    made = base + [o.result for o in outs if o.result is not None]
    graph = RegionGraph([r.region for r in made], [np.asarray(r.seed, float) for r in made])
    return SequenceInitialMap(graph, tuple(ms), sum(1 for o in outs if o.result is None),
                              time.perf_counter() - t0)


class FixedSeedMarginRetry:
    """The trial's inflator for the initial map, retrying a *fixed* configuration (start, goal,
    milestone) whose inflation is refused with :class:`~gcsbridge.errors.MarginError` (it lies within
    ``configuration_space_margin`` of a collision), with ``inflator.with_relaxed_margin()``
    (``relax_margin=True``). An inflator without that method, one already relaxed, and any other error
    are passed through unchanged.

    With Drake's default IRIS-ZO options (``relax_margin=False``, margin 0.01) a goal that grasps an
    object a few millirad from the table (MotionBenchMaker's table scenes) has no region, so the
    trial could not exist. The retry builds its region with the tangent plane moved half-way to the
    ellipsoid centre (IRIS-ZO's own ``relax_margin``); random seeds are not retried (a refused random
    seed is counted, as before) and the bridging inflations use the inflator unchanged.
    ``num_relaxed`` counts the retries.
    """

    def __init__(self, inflator, fixed: Sequence[np.ndarray]) -> None:
        self.inflator = inflator
        self.fixed = [np.asarray(q, float) for q in fixed]
        self.num_relaxed = 0

    @property
    def name(self) -> str:
        return getattr(self.inflator, "name", type(self.inflator).__name__)

    def _is_fixed(self, seed) -> bool:
        q = np.asarray(seed, float)
        return any(q.shape == f.shape and np.array_equal(q, f) for f in self.fixed)

    def inflate(self, seed, domain, **kw):
        try:
            return self.inflator.inflate(seed, domain, **kw)
        except MarginError:
            relax = getattr(self.inflator, "with_relaxed_margin", None)
            opts = getattr(self.inflator, "options", None)
            if relax is None or not self._is_fixed(seed) or getattr(opts, "relax_margin", True):
                raise
            self.num_relaxed += 1
            logger.info("fixed configuration within the margin of a collision: "
                        "inflated with relax_margin=True")
            return relax().inflate(seed, domain, **kw)


def _trial_setup(config: Mapping[str, Any], trial: int):
    seed = int(config["seed"])
    problem = make_problem(config["scene"], np.random.default_rng(harness.trial_seed(seed, trial, 0)))
    inflator = make_trial_inflator(config, problem)
    k = _num_random_seeds(config, trial)
    init_inflator = FixedSeedMarginRetry(inflator, problem.sequence)
    init = build_initial(config, problem, init_inflator,
                         np.random.default_rng(harness.trial_seed(seed, trial, 1)), k)
    graph = init.graph
    base = {
        "scene": config["scene"],
        "robot": problem.robot,
        "num_random_seeds": k,
        "n_regions_init": len(graph),
        "n_components_init": graph.num_components,
        "seconds_initial_map": init.seconds,
        "num_failed_inflations_init": init.num_failed_inflations,
        "num_relaxed_fixed_seeds": init_inflator.num_relaxed,
    }
    return problem, inflator, init, base


def initial_map_trial(config: Mapping[str, Any], trial: int, units: Sequence[str]) -> Iterator[dict]:
    """Calibration trial (``--initial-maps-only``): build the trial's initial map only and record its size,
    components and whether it is an initialization failure (unit ``"initial_map"``)."""
    problem, inflator, init, base = _trial_setup(config, trial)
    yield {"kind": "result", "unit": "initial_map", "strategy": "initial_map", "success": False,
           "start_goal_connected": bool(init.start_goal_connected), "delta_regions": 0, "seconds": 0.0,
           **base}


def _bridge_sequence(graph, problem: TrialProblem, inflator, strategy: str, options,
                     rng: np.random.Generator):
    """Bridge each leg of the milestone sequence in turn (q0 -> q1, then q1 -> q2, ...) on the growing map,
    with ``stop_when_start_goal_connected`` per leg; returns the per-leg results (a leg already connected is
    skipped)."""
    from ..bridging import gcs_bridging

    legs = []
    ms = problem.sequence
    for k in range(len(ms) - 1):
        if _legs_connected(graph, (ms[k], ms[k + 1])):
            legs.append(None)
            continue
        res = gcs_bridging(graph, problem.checker, inflator, strategy=strategy, options=options,
                           executor="serial", rng=rng.spawn(1)[0], start=ms[k], goal=ms[k + 1])
        legs.append(res)
        graph = res.graph
        if not res.success:
            break
    return legs, graph


def bridging_trial(config: Mapping[str, Any], trial: int, units: Sequence[str]) -> Iterator[dict]:
    """One trial of Table II (see the module docstring). Yields a skip record or one record per strategy.

    A milestone sequence (dual iiwa) is bridged leg by leg (:func:`_bridge_sequence`); success = every leg
    connected; times, ``ΔN_R`` and ``[O, R, I]`` are summed over the legs.
    """
    from ..bridging import gcs_bridging

    seed = int(config["seed"])
    cpu0 = time.thread_time()
    problem, inflator, init, base = _trial_setup(config, trial)
    # CPU time of this thread (the trial runs serially in one thread): on a shared machine the wall-clock
    # "seconds" grow with the load, the CPU seconds do not (BLAS threads, if any, are not counted)
    base["cpu_seconds_initial_map"] = time.thread_time() - cpu0
    graph = init.graph
    if init.start_goal_connected:
        yield {"kind": "skip", "reason": "already_connected", **base}
        return
    options = bridging_options(config)
    for strategy in units:
        t0, cpu0 = time.perf_counter(), time.thread_time()
        rec: dict[str, Any] = {"kind": "result", "unit": strategy, "strategy": strategy, **base}
        rng = np.random.default_rng(harness.trial_seed(seed, trial, 2))
        try:
            if len(problem.sequence) > 2:
                legs, final = _bridge_sequence(graph, problem, inflator, strategy, options, rng)
                ran = [r for r in legs if r is not None]
            else:
                ran = [gcs_bridging(graph, problem.checker, inflator, strategy=strategy, options=options,
                                    executor="serial", rng=rng, start=problem.start, goal=problem.goal)]
                legs, final = ran, ran[0].graph
        except Exception as exc:  # a failure of the method on this trial, recorded (not a harness error)
            logger.exception("trial %d, strategy %s raised", trial, strategy)
            rec.update(status="error", success=False, error=f"{type(exc).__name__}: {exc}",
                       delta_regions=0, seconds=time.perf_counter() - t0,
                       cpu_seconds=time.thread_time() - cpu0)
            yield rec
            continue
        outcomes: dict[str, int] = {}
        for res in ran:
            for p in res.pair_log:
                outcomes[p.outcome.value] = outcomes.get(p.outcome.value, 0) + 1
        success = len(legs) == len(problem.sequence) - 1 and all(r is None or r.success for r in legs)
        rec.update(
            status=ran[-1].status.value if ran else "connected",
            success=bool(success),
            n_regions_final=len(final),
            n_components_final=final.num_components,
            delta_regions=sum(r.num_added for r in ran),
            seconds=sum(r.times.total for r in ran),
            seconds_rrt=sum(r.times.rrt for r in ran),
            seconds_inflation=sum(r.times.inflation for r in ran),
            seconds_connectivity=sum(r.times.connectivity for r in ran),
            cpu_seconds=time.thread_time() - cpu0,
            iterations=[sum(r.iterations.outer for r in ran), sum(r.iterations.rrt for r in ran),
                        sum(r.iterations.inflation for r in ran)],
            num_inflations=sum(r.num_inflations for r in ran),
            pair_outcomes=outcomes,
        )
        if len(problem.sequence) > 2:
            rec["legs"] = ["connected_before" if r is None else r.status.value for r in legs]
        yield rec


# ------------------------------------------------------------------------------------------------------------
# sweep + summary (Python API)
# ------------------------------------------------------------------------------------------------------------
def run_bridging_sweep(
    scene: str,
    *,
    trials: int,
    strategies: Sequence[str] = STRATEGIES,
    seed: int = 0,
    out: str | Path,
    inflator: str = "iris_zo",
    inflator_options: Mapping[str, Any] | None = None,
    num_random_seeds: int | str | None = PAPER_SEEDS,
    bridging_options: Mapping[str, Any] | None = None,
    quick: bool = False,
    seed_distribution: str = "uniform",
    near_path_sigma: float | None = None,
    executor=None,
    jobs: int = 1,
    progress: bool = True,
    figure: bool = True,
    initial_maps_only: bool = False,
    command: str | None = None,
) -> summary.SummaryFiles:
    """Run (or resume) the Table II sweep of one scene and write its summary; see the module docstring.

    ``executor`` may be any :class:`concurrent.futures.Executor` (e.g. a Dask ``client.get_executor()``).
    ``initial_maps_only`` builds the initial maps only (:func:`initial_map_trial`, the seed-count calibration;
    its own config and results file). Each call appends one line to ``out/sessions.jsonl``
    (:func:`write_session`).
    """
    strategies = ["initial_map"] if initial_maps_only else parse_strategies(strategies)
    config = make_config(scene, seed=seed, inflator=inflator, inflator_options=inflator_options,
                         num_random_seeds=num_random_seeds, bridging_options=bridging_options, quick=quick,
                         seed_distribution=seed_distribution, near_path_sigma=near_path_sigma)
    if initial_maps_only:
        config["initial_maps_only"] = True
    t_session = time.time()
    rep = harness.run_sweep(NAME, initial_map_trial if initial_maps_only else bridging_trial, config,
                            trials=trials, units=strategies, out=out, executor=executor, jobs=jobs,
                            progress=progress)
    write_session(Path(out), rep, command=command, started=t_session)
    if rep.num_errors:
        logger.warning("%d trial(s) raised (tracebacks in %s); a rerun retries them", rep.num_errors,
                       rep.log_path)
    sf = harness.read_results(rep.path)
    sf = harness.SweepFile(sf.path, sf.header, [r for r in sf.records if r["trial"] < trials])
    return summary.write_summary(sf, strategies=strategies, figure=figure)


def write_session(out: Path, rep: harness.SweepReport, *, command: str | None = None,
                  started: float | None = None) -> None:
    """Append one line to ``out/sessions.jsonl``: who ran this sitting of the sweep, where and with what — the
    command, the git commit of the code (``git describe``-like, with ``+dirty`` for uncommitted changes), the
    machine (host, CPUs, load average, platform, Python, numpy), the UTC start and end, and the trials run.
    A sweep resumed on another machine adds its own line; the results file itself is unchanged."""
    import datetime as dt
    import json
    import os
    import platform
    import subprocess

    def git(*a: str) -> str | None:
        try:
            return subprocess.run(["git", *a], capture_output=True, text=True, timeout=10,
                                  cwd=Path(__file__).resolve().parent).stdout.strip() or None
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "--short=12", "HEAD")
    if commit and git("status", "--porcelain", "--untracked-files=no"):
        commit += "+dirty"
    iso = lambda t: dt.datetime.fromtimestamp(t, dt.timezone.utc).isoformat(timespec="seconds")  # noqa: E731
    line = {
        "command": command, "commit": commit, "gcsbridge_version": harness._version(),
        "machine": {"host": platform.node(), "cpus": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version(), "numpy": np.__version__,
                    "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None},
        "started": iso(started if started is not None else time.time() - rep.seconds),
        "ended": iso(time.time()),
        "trials_requested": rep.num_trials, "trials_done_before": rep.num_done_before,
        "trials_run": rep.num_run, "records_written": rep.num_records, "errors": rep.num_errors,
    }
    with open(out / "sessions.jsonl", "a", encoding="utf-8") as f:
        f.write(json.dumps(line, sort_keys=True) + "\n")


def _seed_count_arg(text: str) -> int | str:
    """``--num-random-seeds``: ``"paper"`` or an integer."""
    if text.strip().lower() == PAPER_SEEDS:
        return PAPER_SEEDS
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected 'paper' or an integer, got {text!r}") from None


# ------------------------------------------------------------------------------------------------------------
# CLI
# ------------------------------------------------------------------------------------------------------------
def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scene", default="cage",
                        help=f"scene family, or several separated by commas; one of {', '.join(SCENES)}")
    parser.add_argument("--trials", type=int, default=10, help="trials per scene, >= 1 (the paper: 100)")
    parser.add_argument("--strategies", default=",".join(STRATEGIES),
                        help="comma-separated reconnection strategies: direct_line, rrtc, hybrid")
    parser.add_argument("--seed", type=int, default=0,
                        help="sweep seed; trial t uses SeedSequence(seed, (t, ...))")
    parser.add_argument("--out", type=Path, default=Path("bench-results/bridging"),
                        help="output folder (created; must be writable)")
    parser.add_argument("--inflator", default="iris_zo", help="region generator: iris_zo, convex (toys), "
                        "drake_iris_zo, drake_iris_np2")
    parser.add_argument("--num-random-seeds", type=_seed_count_arg, default=PAPER_SEEDS,
                        help="random collision-free seeds of each initial map: 'paper' (a per-trial count "
                             "drawn so that N_R^init has the paper's per-scene mean and std, see "
                             "seed_count_distribution) or an integer >= 0 for every trial")
    parser.add_argument("--seed-distribution", default="uniform", metavar="{uniform,near_path}",
                        help="where the initial map's random seeds are drawn: 'uniform' in the joint limits "
                             "(default) or 'near_path' around the start-goal segment (q_s + u (q_g - q_s) + "
                             "sigma * range * z; our protocol option, not the paper's; recorded in the "
                             "config)")
    parser.add_argument("--near-path-sigma", type=float, default=None,
                        help="noise of --seed-distribution near_path, a fraction of each joint's range, > 0 "
                             "(default 0.1, the DirectLine experiment's)")
    parser.add_argument("--initial-maps-only", action="store_true",
                        help="build the initial maps only and summarize N_R^init / N_V^init beside the "
                             "paper's (calibration of the seed count; no bridging)")
    parser.add_argument("--max-time", type=float, default=None,
                        help="bridging budget per strategy (s), > 0 (None: unlimited, or 120 with --quick)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="bridging budget: outer iterations O, >= 1 (None: unlimited, or 20 with "
                             "--quick)")
    parser.add_argument("--skip-covered-points", action="store_true",
                        help="BinaryInflation skips path points already inside a region "
                             "(BinaryInflationOptions.skip_covered_points; an ablation, not the paper's "
                             "Algorithm 3; recorded in the config)")
    parser.add_argument("--refine-gaps", type=int, default=0, metavar="N",
                        help="BinaryInflation refines the gap of a pair left unconnected, up to N rounds "
                             "(BinaryInflationOptions.refine_gaps; an extension, not the paper's "
                             "Algorithm 3; recorded in the config)")
    parser.add_argument("--relax-refused-seeds", action="store_true",
                        help="BinaryInflation inflates a path point refused for the margin again with "
                             "relax_margin=True (BinaryInflationOptions.relax_refused_seeds; iris_zo "
                             "only; an extension, recorded in the config)")
    parser.add_argument("--quick", action="store_true",
                        help="small IRIS-ZO and bridging budgets (QUICK_IRIS_ZO, QUICK_BRIDGING): fast, less "
                             "faithful")
    parser.add_argument("--jobs", type=int, default=1,
                        help="local worker processes (trials run in parallel), >= 1")
    parser.add_argument("--executor", default=None,
                        help="dask.distributed scheduler address (tcp://host:8786), or local[:N] for a "
                             "LocalCluster")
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
    try:
        seed_distribution_config(getattr(args, "seed_distribution", "uniform"),
                                 getattr(args, "near_path_sigma", None))
    except InvalidInputError as exc:
        raise InvalidInputError(f"argument --seed-distribution / --near-path-sigma: {exc}") from None
    from ..iris.registry import available_inflators

    if args.inflator not in available_inflators():
        raise InvalidInputError(f"argument --inflator: unknown or unavailable inflator {args.inflator!r}; "
                                f"available: {', '.join(available_inflators())}")
    if getattr(args, "refine_gaps", 0) < 0:
        raise InvalidInputError(f"argument --refine-gaps: must be >= 0, got {args.refine_gaps}")
    if getattr(args, "relax_refused_seeds", False) and args.inflator != "iris_zo":
        raise InvalidInputError(f"argument --relax-refused-seeds: only with --inflator iris_zo (its "
                                f"relax_margin), not {args.inflator!r}")


def bridging_overrides(args: argparse.Namespace) -> dict[str, Any]:
    """The :class:`~gcsbridge.bridging.GcsBridgingOptions` overrides of the command line, as stored in the
    config (and so in its hash): ``max_time`` and ``max_iterations`` when given, and
    ``{"binary_inflation": {...}}`` with ``--skip-covered-points``, ``--refine-gaps N`` (N > 0) and
    ``--relax-refused-seeds``. Without these options it is empty, so the config of a plain run is
    unchanged."""
    out: dict[str, Any] = {k: v for k, v in (("max_time", args.max_time),
                                             ("max_iterations", args.max_iterations)) if v is not None}
    binf: dict[str, Any] = {}
    if getattr(args, "skip_covered_points", False):
        binf["skip_covered_points"] = True
    if getattr(args, "refine_gaps", 0):
        binf["refine_gaps"] = int(args.refine_gaps)
    if getattr(args, "relax_refused_seeds", False):
        binf["relax_refused_seeds"] = True
    if binf:
        out["binary_inflation"] = binf
    return out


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
        check_scalar(args.trials, "--trials", int, min_val=1)
        bopts = bridging_overrides(args)
        from ..iris.registry import available_inflators

        if args.inflator not in available_inflators():
            raise InvalidInputError(f"unknown or unavailable inflator {args.inflator!r}; available: "
                                    f"{', '.join(available_inflators())}")
        executor, close = (harness.make_executor(args.executor, args.jobs) if args.executor
                           else (None, lambda: None))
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
                    quick=args.quick, seed_distribution=getattr(args, "seed_distribution", "uniform"),
                    near_path_sigma=getattr(args, "near_path_sigma", None),
                    executor=executor, progress=not args.no_progress,
                    figure=not args.no_figure, initial_maps_only=getattr(args, "initial_maps_only", False),
                    command="gcsbridge bench bridging " + " ".join(
                        sys.argv[3:] if sys.argv[1:3] == ["bench", "bridging"] else sys.argv[1:]),
                )
            except (InvalidInputError, FileFormatError) as exc:
                print(f"gcsbridge bench bridging: {exc}", file=sys.stderr)
                return 2
            rows += files.rows
            print(f"{scene}: results {out / harness.RESULTS_NAME}, summary {files.markdown}")
            bad = _unfinished_trials(out / harness.RESULTS_NAME, args.trials,
                                     ["initial_map"] if getattr(args, "initial_maps_only", False)
                                     else strategies)
            if bad:
                failed_trials[scene] = bad
    except KeyboardInterrupt:
        print("\ninterrupted: finished trials are saved; rerun the same command to resume", file=sys.stderr)
        return 130
    finally:
        close()
    if getattr(args, "initial_maps_only", False):
        recs = [r for sc in scenes for r in harness.read_results(
            (args.out / sc if len(scenes) > 1 else args.out) / harness.RESULTS_NAME).records]
        print()
        print(summary.initial_maps_markdown(summary.initial_map_rows(recs)))
        return 0
    table = summary.to_markdown(rows)
    if len(scenes) > 1:
        (args.out / "table2.md").write_text("# Table II (measured)\n\n" + table
                                            + "\n## Beside the paper's Table II\n\n"
                                            + summary.to_markdown_vs_paper(rows), encoding="utf-8")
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
