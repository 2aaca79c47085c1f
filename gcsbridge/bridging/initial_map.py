"""The paper's initial-map protocol (Sections IV.A, IV.C and IV.D): the disconnected map GCS-Bridging starts
from.

"Convex regions containing the start [and] goal [...] are first generated. Additional convex regions are then
randomly initialized [...], producing an initial GCS map in which the start-to-goal regions are not fully
connected" (Section IV.D); trials whose start and goal are already connected are "initialization failures"
that Table II excludes and counts. :func:`build_initial_map` implements this protocol once, so that the tests,
the end-to-end runs and the benchmark harness (``gcsbridge bench bridging``) use the same one:

1. inflate a region at ``start`` and one at ``goal`` (:func:`_start_goal_regions`);
2. draw configurations uniformly in the joint limits (the default, :func:`sample_free_seeds`) or, with
   ``seed_distribution="near_path"``, around the segment ``start -> goal`` (:func:`sample_near_path_seeds`),
   keep the collision-free ones (rejection sampling; optionally also rejecting those already inside a region)
   until ``num_random_seeds`` seeds are found or ``max_samples`` draws are spent;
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

__all__ = ["InitialMap", "build_initial_map", "sample_free_seeds", "sample_near_path_seeds",
           "sample_initial_seeds", "check_seed_distribution", "SEED_DISTRIBUTIONS", "NEAR_PATH_SIGMA"]

stage_log = logging.getLogger("gcsbridge.inflate")
"""The inflation stage's logger (INFO: start/goal regions, random seeds, the finished map)."""

SEED_DISTRIBUTIONS = ("uniform", "near_path")
"""Where an initial map's random seeds are drawn: ``"uniform"`` in the joint limits (the paper's protocol as
we read it, and the default; :func:`sample_free_seeds`) or ``"near_path"`` around the start–goal segment
(:func:`sample_near_path_seeds`; our protocol option, not the paper's)."""
NEAR_PATH_SIGMA = 0.1
"""Default noise of ``"near_path"`` seeds, as a fraction of each joint's range (that of the DirectLine
experiment, docs/results/directline-gap-2026-12-18/run.py ``--sigma``)."""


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
    seed_distribution : str
        Where the random seeds were drawn (:data:`SEED_DISTRIBUTIONS`).
    num_rejected_outside : int
        ``"near_path"`` draws rejected because outside the joint limits (0 for uniform draws).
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
    seed_distribution: str = "uniform"
    num_rejected_outside: int = 0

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
            f"  seeds ({self.seed_distribution}): {self.num_samples} draws, rejected "
            + (f"{self.num_rejected_outside} outside the limits, " if self.num_rejected_outside else "")
            + f"{self.num_rejected_collision} in collision and {self.num_rejected_covered} covered; "
            f"{self.num_failed_inflations} inflations refused",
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


def check_seed_distribution(name, sigma=None) -> tuple[str, float | None]:
    """Check a seed distribution and its noise; return ``(name, sigma)`` (``sigma`` is None for ``"uniform"``,
    :data:`NEAR_PATH_SIGMA` for ``"near_path"`` when not given).

    Raises
    ------
    InvalidInputError
        An unknown name (the choices are named), a ``sigma`` that is not a finite number > 0, or a ``sigma``
        given with ``"uniform"`` (which has no noise to set).
    """
    if not isinstance(name, str) or name not in SEED_DISTRIBUTIONS:
        raise InvalidInputError(f"unknown seed distribution {name!r}; choose from "
                                f"{', '.join(SEED_DISTRIBUTIONS)}")
    if name == "uniform":
        if sigma is not None:
            raise InvalidInputError(f"near_path_sigma={sigma!r} is only used with the 'near_path' seed "
                                    f"distribution, not 'uniform'")
        return name, None
    sigma = NEAR_PATH_SIGMA if sigma is None else sigma
    return name, check_scalar(sigma, "near_path_sigma", float, min_val=0.0, include_min=False)


def sample_near_path_seeds(checker: CollisionChecker, path, num: int, *, sigma: float = NEAR_PATH_SIGMA,
                           rng: RngLike = None, max_samples: int = 100_000, batch: int = 256,
                           exclude: list[HPolyhedron] | None = None):
    """Collision-free configurations near the path ``q_s -> q_g`` by rejection sampling (``"near_path"``).

    Each draw is ``q = p(u) + sigma (Q_max - Q_min) * z`` (per joint) with ``u ~ U(0, 1)`` and
    ``z ~ N(0, I)``, where ``p`` runs along ``path`` by arc length: ``p(u) = q_s + u (q_g - q_s)`` for the
    two rows ``(q_s, q_g)``, the polyline through the rows for more (a milestone sequence). Draws outside the
    joint limits ``[checker.lower, checker.upper]`` are rejected (not clipped, which would pile them onto the
    box faces), as are draws in collision and, with ``exclude``, draws inside any of those regions. Draws are
    made ``batch`` at a time, ``u`` then ``z`` from ``rng`` (one batched ``are_free`` call each, on the draws
    inside the limits) and kept in draw order; with the same generator the seeds are those of
    ``near_path_seeds`` in docs/results/directline-gap-2026-12-18/run.py, the experiment that defined this
    distribution.

    At most ``max_samples`` draws are made: when they run out first, fewer than ``num`` seeds are returned
    (as :func:`sample_free_seeds` does), and the counts say where the draws went.

    Parameters
    ----------
    checker : CollisionChecker
    path : array_like, shape (m, dim), m >= 2
        ``(start, goal)``, or the milestones in order.
    num : int
        Seeds wanted, >= 0.
    sigma : float
        Noise per joint as a fraction of its range, > 0 (default :data:`NEAR_PATH_SIGMA`).
    rng : int, Generator or None
    max_samples, batch : int
        Draw budget and batch size, >= 1.
    exclude : list of HPolyhedron, optional

    Returns
    -------
    seeds : numpy.ndarray, shape (k, dim), ``k <= num``
    num_samples, num_rejected_collision, num_rejected_covered, num_rejected_outside : int

    Raises
    ------
    InvalidInputError
        ``sigma`` not a finite number > 0, ``path`` not finite or of the wrong shape, bad counts.
    """
    dim = int(checker.dim)
    P = np.asarray(path, dtype=float)
    if P.ndim != 2 or P.shape[0] < 2 or P.shape[1] != dim:
        raise InvalidInputError(f"sample_near_path_seeds: path must have shape (m >= 2, {dim}), "
                                f"got {P.shape}")
    if not np.all(np.isfinite(P)):
        raise InvalidInputError("sample_near_path_seeds: path contains NaN or inf")
    _, sigma = check_seed_distribution("near_path", sigma)
    num = check_scalar(num, "sample_near_path_seeds: num", int, min_val=0)
    max_samples = check_scalar(max_samples, "sample_near_path_seeds: max_samples", int, min_val=1)
    batch = check_scalar(batch, "sample_near_path_seeds: batch", int, min_val=1)
    gen = as_rng(rng)
    lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    scale = sigma * (hi - lo)
    cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
    frac = cum / cum[-1] if cum[-1] > 0 else np.linspace(0.0, 1.0, len(P))  # [0, 1] exactly for two rows
    out: list[np.ndarray] = []
    num_samples = num_collision = num_covered = num_outside = 0
    while len(out) < num and num_samples < max_samples:
        k = min(batch, max_samples - num_samples)
        u = gen.random((k, 1))
        z = gen.standard_normal((k, dim))
        j = np.clip(np.searchsorted(frac, u[:, 0], side="right") - 1, 0, len(P) - 2)
        w = frac[j + 1] - frac[j]
        t = np.divide(u[:, 0] - frac[j], w, out=np.zeros(k), where=w > 0)[:, None]
        Q = P[j] + t * (P[j + 1] - P[j]) + scale * z
        num_samples += k
        Q = Q[np.all((Q >= lo) & (Q <= hi), axis=1)]
        num_outside += k - len(Q)
        if len(Q) == 0:
            continue
        free = np.asarray(checker.are_free(Q), dtype=bool)
        covered = np.zeros(len(Q), dtype=bool)
        for region in exclude or ():
            covered |= np.asarray(region.contains(Q), dtype=bool)
        num_collision += int(np.sum(~free))
        num_covered += int(np.sum(free & covered))
        out.extend(Q[free & ~covered][: num - len(out)])
    seeds = np.array(out) if out else np.empty((0, dim))
    return seeds, num_samples, num_collision, num_covered, num_outside


def sample_initial_seeds(checker: CollisionChecker, num: int, *, distribution: str = "uniform", path=None,
                         sigma: float | None = None, rng: RngLike = None, max_samples: int = 100_000,
                         exclude: list[HPolyhedron] | None = None):
    """The random seeds of an initial map from the named distribution (:data:`SEED_DISTRIBUTIONS`):
    :func:`sample_free_seeds` (``"uniform"``) or :func:`sample_near_path_seeds` around ``path``
    (``"near_path"``, noise ``sigma``). Returns ``(seeds, num_samples, num_rejected_collision,
    num_rejected_covered, num_rejected_outside)``; InvalidInputError from :func:`check_seed_distribution`."""
    distribution, sigma = check_seed_distribution(distribution, sigma)
    if distribution == "uniform":
        return (*sample_free_seeds(checker, num, rng=rng, max_samples=max_samples, exclude=exclude), 0)
    return sample_near_path_seeds(checker, path, num, sigma=sigma, rng=rng, max_samples=max_samples,
                                  exclude=exclude)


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
    seed_distribution: str = "uniform",
    near_path_sigma: float | None = None,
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
        Budget of draws for the random seeds (fewer seeds are returned if it runs out; logged as a warning).
    executor : "serial", None, "process", InflationPool or Executor
        How the random seeds' regions are inflated (one parallel batch); default in this process.
    domain : HPolyhedron, optional
        Inflation domain (default the joint-limit box).
    seed_distribution : {"uniform", "near_path"}
        Where the random seeds are drawn: uniformly in the joint limits (default, :func:`sample_free_seeds`)
        or around the segment ``start -> goal`` (:func:`sample_near_path_seeds`, noise ``near_path_sigma``,
        default :data:`NEAR_PATH_SIGMA`). Both use the same sampling stream, and the start and goal regions do
        not depend on it, so the two maps of one ``rng`` are paired.
    near_path_sigma : float, optional
        The ``"near_path"`` noise (fraction of each joint's range, > 0); only with ``"near_path"``.

    Returns
    -------
    InitialMap

    Raises
    ------
    InvalidInputError
        Wrong dimensions, no inflator, negative counts, an unknown ``seed_distribution`` or a bad
        ``near_path_sigma`` (:func:`check_seed_distribution`).
    InCollisionError
        ``start`` or ``goal`` is in collision, or the inflator's region does not contain it.
    """
    clock = StageClock()  # wall time, and the inflator's share ("inflation")
    q_s, q_g, num_random_seeds = _check_inputs(scene_checker, start, goal, inflator, num_random_seeds)
    seed_distribution, near_path_sigma = check_seed_distribution(seed_distribution, near_path_sigma)
    domain = HPolyhedron.from_box(scene_checker.lower, scene_checker.upper) if domain is None else domain
    sample_rng, start_goal_rng, seed_rng = as_rng(rng).spawn(3)
    runner, owned = resolve_executor(executor, inflator)
    try:
        base = _start_goal_regions(inflator, q_s, q_g, domain, start_goal_rng, runner, clock)  # 1.
        stage_log.info("initial map: start and goal regions inflated, %.0f s", clock.elapsed())
        exclude = [r.region for r in base] if reject_covered_seeds else None
        seeds, num_samples, num_collision, num_covered, num_outside = sample_initial_seeds(  # 2.
            scene_checker, num_random_seeds, distribution=seed_distribution, path=(q_s, q_g),
            sigma=near_path_sigma, rng=sample_rng, max_samples=max_samples, exclude=exclude)
        _warn_if_short(len(seeds), num_random_seeds, num_samples, seed_distribution)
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
        seconds_inflation=clock.seconds("inflation"), seed_distribution=seed_distribution,
        num_rejected_outside=num_outside,
    )


def _warn_if_short(found: int, wanted: int, draws: int, distribution: str) -> None:
    """Log a warning when the draw budget ran out before ``wanted`` seeds were found."""
    if found < wanted:
        stage_log.warning("initial map: only %d of %d %s random seeds found in %d draws (max_samples)", found,
                          wanted, distribution, draws)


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
