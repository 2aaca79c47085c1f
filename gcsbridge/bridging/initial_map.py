"""The paper's initial-map protocol (Sections IV.A, IV.C and IV.D): the disconnected map GCS-Bridging starts
from.

"Convex regions containing the start [and] goal [...] are first generated. Additional convex regions are then
randomly initialized [...], producing an initial GCS map in which the start-to-goal regions are not fully
connected" (Section IV.D); trials whose start and goal are already connected are "initialization failures"
that Table II excludes and counts. :func:`build_initial_map` implements this protocol once, so that the tests,
the end-to-end runs and the benchmark harness (``gcsbridge bench bridging``) use the same one:

1. inflate a region at ``start`` and one at ``goal`` (:func:`_start_goal_regions`);
2. draw configurations uniformly in the joint limits, keep the collision-free ones (rejection sampling;
   optionally also rejecting those already inside a region) until ``num_random_seeds`` seeds are found or
   ``max_samples`` draws are spent (:func:`sample_free_seeds`);
3. inflate a region at each seed, all seeds of step 2 in one parallel batch (:func:`_seed_regions`);
4. build the overlap graph and report whether start and goal are already connected (the caller excludes and
   counts such trials).
"""

from __future__ import annotations

import dataclasses
import logging

import numpy as np

from .. import _repr
from .._timing import StageClock
from .._validation import check_scalar
from ..collision.base import CollisionChecker
from ..errors import InCollisionError, InvalidInputError
from ..graph import RegionGraph
from ..iris.base import InflationResult, RegionInflator
from ..sets import HPolyhedron
from ..typing import RngLike, as_config, as_rng
from .parallel import (
    ExecutorLike,
    InflationOutcome,
    InflationTask,
    Runner,
    resolve_executor,
    run_inflation_tasks,
)

__all__ = ["InitialMap", "build_initial_map", "sample_free_seeds"]

stage_log = logging.getLogger("gcsbridge.inflate")
"""The inflation stage's logger (INFO: start/goal regions, random seeds, the finished map)."""


@dataclasses.dataclass(frozen=True)
class InitialMap:
    """An initial map built by :func:`build_initial_map`.

    Attributes
    ----------
    graph : RegionGraph
        The regions (start region id 0, goal region id 1, then the random seeds' regions) with their seeds.
    inflations : tuple of InflationResult
        The inflator's results, aligned with the graph ids.
    start, goal : numpy.ndarray
    start_id, goal_id : int
        Ids of the start and goal regions (0 and 1).
    start_goal_connected : bool
        Whether start and goal are already connected (a Table II "initialization failure": exclude and count).
    num_samples : int
        Uniform draws spent in step 2.
    num_rejected_collision, num_rejected_covered : int
        Draws rejected because in collision / already inside a region.
    num_failed_inflations : int
        Random seeds the inflator refused (in collision, or another input error such as IRIS-ZO's margin
        check): dropped, no region made.
    seconds : float
        Wall time (s); ``seconds_inflation`` of it in the inflator.
    """

    graph: RegionGraph
    inflations: tuple[InflationResult, ...]
    start: np.ndarray
    goal: np.ndarray
    start_id: int
    goal_id: int
    start_goal_connected: bool
    num_samples: int
    num_rejected_collision: int
    num_rejected_covered: int
    num_failed_inflations: int
    seconds: float
    seconds_inflation: float

    @property
    def regions(self) -> list[HPolyhedron]:
        """The regions in id order."""
        return self.graph.regions

    @property
    def num_regions(self) -> int:
        """``N_R^init``."""
        return len(self.graph)

    def __repr__(self) -> str:
        return (f"InitialMap(regions={self.num_regions}, components={self.num_components}, "
                f"start_goal_connected={self.start_goal_connected}, samples={self.num_samples}, "
                f"failed_inflations={self.num_failed_inflations}, {_repr.seconds(self.seconds)})")

    def summary(self) -> str:
        """A few lines: regions, components, seeds drawn and rejected, times."""
        s = _repr.seconds
        return "\n".join([
            f"initial map: {self.num_regions} regions, {self.num_components} components; start and goal "
            f"{'connected' if self.start_goal_connected else 'disconnected'}",
            f"  seeds: {self.num_samples} draws, rejected {self.num_rejected_collision} in collision and "
            f"{self.num_rejected_covered} covered; {self.num_failed_inflations} inflations refused",
            f"  time: {s(self.seconds)} ({s(self.seconds_inflation)} inflating)",
        ])

    def plot(self, ax=None, *, dims=(0, 1)):
        """Draw the regions coloured by component (2-D/3-D; bounding boxes above 3-D) and start/goal."""
        from ..viz import plots

        ax = plots.plot_regions(self.graph, ax, dims=dims)
        P = np.vstack([self.start, self.goal])[:, list(dims)[: 3 if self.graph.dim == 3 else 2]]
        ax.scatter(*P.T, c=["green", "red"], zorder=5)
        return ax

    @property
    def num_components(self) -> int:
        """``N_V^init``."""
        return self.graph.num_components


def sample_free_seeds(checker: CollisionChecker, num: int, *, rng: RngLike = None, max_samples: int = 100_000,
                      batch: int = 256, exclude: list[HPolyhedron] | None = None):
    """Uniform collision-free configurations in ``[checker.lower, checker.upper]`` by rejection sampling.

    Draws are made ``batch`` at a time (one batched ``are_free`` call each) and kept in draw order; with
    ``exclude``, draws inside any of those regions are rejected too.

    Returns
    -------
    seeds : numpy.ndarray, shape (k, dim), ``k <= num``
    num_samples, num_rejected_collision, num_rejected_covered : int
    """
    gen = as_rng(rng)
    q_min, q_max = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    out: list[np.ndarray] = []
    num_samples = num_collision = num_covered = 0
    while len(out) < num and num_samples < max_samples:
        k = min(batch, max_samples - num_samples)
        Q = q_min + (q_max - q_min) * gen.random((k, q_min.shape[0]))
        num_samples += k
        free = np.asarray(checker.are_free(Q), dtype=bool)
        covered = np.zeros(k, dtype=bool)
        for region in exclude or ():
            covered |= np.asarray(region.contains(Q), dtype=bool)
        num_collision += int(np.sum(~free))
        num_covered += int(np.sum(free & covered))
        for q in Q[free & ~covered]:
            if len(out) < num:
                out.append(q)
    seeds = np.array(out) if out else np.empty((0, q_min.shape[0]))
    return seeds, num_samples, num_collision, num_covered


def build_initial_map(
    scene_checker: CollisionChecker,
    start,
    goal,
    inflator: RegionInflator | None = None,
    *,
    num_random_seeds: int = 10,
    rng: RngLike = None,
    reject_covered_seeds: bool = True,
    max_samples: int = 100_000,
    executor: ExecutorLike = "serial",
    domain: HPolyhedron | None = None,
) -> InitialMap:
    """The initial map of the paper's experiments: regions at start, goal and random collision-free seeds.

    Parameters
    ----------
    scene_checker : CollisionChecker
        The scene's checker; its joint limits are the sampling box and (by default) the inflation domain.
    start, goal : array_like, shape (dim,)
        Collision-free start and goal configurations.
    inflator : RegionInflator
        The region generator (IRIS-ZO in the paper's Table II). Required (positional or keyword).
    num_random_seeds : int
        Random seeds besides start and goal (>= 0). Table II's maps have about 13–19 regions in total.
    rng : int, Generator or None
        Split into a sampling stream and one stream per inflation (``rng.spawn``); same seed, same map.
    reject_covered_seeds : bool
        Reject random draws already inside the start or goal region (they would mostly reproduce it).
    max_samples : int
        Budget of uniform draws for the random seeds (fewer seeds are returned if it runs out).
    executor : "serial", None, "process", InflationPool or Executor
        How the random seeds' regions are inflated (one parallel batch); default in this process.
    domain : HPolyhedron, optional
        Inflation domain (default the joint-limit box).

    Returns
    -------
    InitialMap

    Raises
    ------
    InvalidInputError
        Wrong dimensions, no inflator, negative counts.
    InCollisionError
        ``start`` or ``goal`` is in collision, or the inflator's region does not contain it.
    """
    clock = StageClock()  # wall time, and the inflator's share ("inflation")
    q_s, q_g, num_random_seeds = _check_inputs(scene_checker, start, goal, inflator, num_random_seeds)
    domain = HPolyhedron.from_box(scene_checker.lower, scene_checker.upper) if domain is None else domain
    sample_rng, start_goal_rng, seed_rng = as_rng(rng).spawn(3)
    runner, owned = resolve_executor(executor, inflator)
    try:
        base = _start_goal_regions(inflator, q_s, q_g, domain, start_goal_rng, runner, clock)  # 1.
        stage_log.info("initial map: start and goal regions inflated, %.0f s", clock.elapsed())
        exclude = [r.region for r in base] if reject_covered_seeds else None
        seeds, num_samples, num_collision, num_covered = sample_free_seeds(  # 2.
            scene_checker, num_random_seeds, rng=sample_rng, max_samples=max_samples, exclude=exclude)
        stage_log.info("initial map: inflating %d random seeds (%d draws)", len(seeds), num_samples)
        outs = _seed_regions(inflator, seeds, domain, seed_rng, runner, clock)  # 3.
    finally:
        if owned:
            runner.shutdown()
    made = base + [o.result for o in outs if o.result is not None]
    num_failed = sum(1 for o in outs if o.result is None)
    graph = RegionGraph([r.region for r in made], [np.asarray(r.seed, float) for r in made])  # 4.
    stage_log.info("initial map: %d regions, %d components, %d seeds refused, %.1f s", len(graph),
                   graph.num_components, num_failed, clock.elapsed())
    return InitialMap(
        graph=graph, inflations=tuple(made), start=q_s, goal=q_g, start_id=0, goal_id=1,
        start_goal_connected=bool(graph.connected(0, 1)), num_samples=num_samples,
        num_rejected_collision=num_collision, num_rejected_covered=num_covered,
        num_failed_inflations=num_failed, seconds=clock.elapsed(),
        seconds_inflation=clock.seconds("inflation"),
    )


def _check_inputs(scene_checker: CollisionChecker, start, goal, inflator: RegionInflator | None,
                  num_random_seeds) -> tuple[np.ndarray, np.ndarray, int]:
    """``start`` and ``goal`` as configurations (both collision-free), and ``num_random_seeds`` as an int."""
    if inflator is None or not hasattr(inflator, "inflate"):
        raise InvalidInputError(f"build_initial_map: inflator must be a RegionInflator, "
                                f"got {type(inflator)!r}")
    dim = int(scene_checker.dim)
    q_s = as_config(start, dim=dim, name="start")
    q_g = as_config(goal, dim=dim, name="goal")
    num_random_seeds = check_scalar(num_random_seeds, "build_initial_map: num_random_seeds", int, min_val=0)
    free = np.asarray(scene_checker.are_free(np.vstack([q_s, q_g])), dtype=bool)
    if not free[0]:
        raise InCollisionError("build_initial_map: start is in collision")
    if not free[1]:
        raise InCollisionError("build_initial_map: goal is in collision")
    return q_s, q_g, num_random_seeds


def _tasks(points, domain: HPolyhedron, rng: np.random.Generator) -> list[InflationTask]:
    """One inflation task per point, each with its own stream spawned from ``rng``."""
    streams = rng.spawn(len(points)) if len(points) else []
    return [InflationTask(index=k, path_index=k, seed=q, domain=domain, rng=streams[k])
            for k, q in enumerate(points)]


def _start_goal_regions(inflator: RegionInflator, q_s: np.ndarray, q_g: np.ndarray, domain: HPolyhedron,
                        rng: np.random.Generator, runner: Runner, clock: StageClock) -> list[InflationResult]:
    """Step 1: the regions at ``start`` and ``goal`` (ids 0 and 1); each must exist and contain its point."""
    with clock("inflation"):
        outs = run_inflation_tasks(inflator, _tasks((q_s, q_g), domain, rng), runner)
    for name, q, o in zip(("start", "goal"), (q_s, q_g), outs):
        if o.result is None:
            raise InCollisionError(f"build_initial_map: the inflator found the {name} in collision "
                                   f"({o.reason})")
        if not o.result.region.contains(q, tol=1e-6):
            raise InCollisionError(f"build_initial_map: the {name} region does not contain the {name}")
    return [o.result for o in outs]


def _seed_regions(inflator: RegionInflator, seeds: np.ndarray, domain: HPolyhedron, rng: np.random.Generator,
                  runner: Runner, clock: StageClock) -> list[InflationOutcome]:
    """Step 3: a region at each random seed, in one batch; a seed the inflator refuses is dropped."""
    with clock("inflation"):
        return run_inflation_tasks(inflator, _tasks(seeds, domain, rng), runner, skip_invalid_seeds=True)
