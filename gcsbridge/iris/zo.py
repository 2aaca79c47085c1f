"""IRIS-ZO: zero-order, probabilistically certified region inflation (Werner et al. 2024).

Werner, Cohn, Jiang, Seyde, Simchowitz, Tedrake and Rus, "Faster algorithms for growing collision-free convex
polytopes in robot configuration space" (``werner2024faster`` in the GCS-Bridging paper's references).

A re-implementation of the control flow of Drake's ``IrisZo`` (pydrake 1.51.1), with the quirks of Drake's
implementation fixed by default and each reproducible behind a ``drake_compat_*`` flag, so side-by-side runs
can be made like for like (``docs/algorithms/iris_zo.md``, "Drake's QUIRKS and what gcsbridge does").

The algorithm alternates two steps (outer iterations ``i = 0, 1, ...``):

1. **Separating planes** (rounds ``k = 1, 2, ...``): draw ``N_draw = max(N_test, num_particles)`` particles in
   the current polytope ``P`` by hit-and-run (by default in the rounded frame of ``P``'s maximum-volume
   inscribed ellipsoid, so that they are near-uniform on thin polytopes; ``IrisZoOptions.sampler``), check
   them in ONE batched collision call, accept ``P`` if the number of in-collision particles
   ``X <= (1 - tau) epsilon N_test`` (the unadaptive test of Werner et al., Def. 1), and otherwise bisect the
   in-collision particles toward the ellipsoid centre (one batched call per bisection step) and add tangent
   planes of the ellipsoid metric, nearest particle first.
2. **Ellipsoid update**: the maximum-volume inscribed ellipsoid (MVE) of ``P``; stop when its volume stops
   growing.

Sample counts follow a Basel split of the admissible failure probability ``delta`` over outer and inner
iterations, ``delta_k = delta 6/(pi^2 (i+1)^2) 6/(pi^2 k^2)``, so the union bound over every test ever run is
at most ``delta``; see :func:`sample_count` and :func:`iris_zo_schedule`.

The driver :func:`iris_zo` reads as the pseudocode of ``docs/algorithms/iris_zo.md`` (its line numbers):

=======  ===========================================================================================
line     function
=======  ===========================================================================================
1        ``_start`` (inputs; the seed and the containment points must be free)
3–15     ``_separating_plane_rounds``; one round is ``_draw_and_test`` (5–8: :func:`sample_count`,
         :func:`hit_and_run_samples`, :func:`unadaptive_test`), ``_plane_candidates`` (9),
         ``_separating_planes`` (10–13: :func:`bisect_toward_center`, :func:`greedy_separating_planes`,
         :func:`tangent_plane`), ``_rounds_done`` (14), ``_next_round_kind`` (15)
16       :meth:`gcsbridge.sets.HPolyhedron.max_volume_inscribed_ellipsoid` (through ``_MveCache``)
17–22    ``_outer_stop`` (:class:`IrisZoStatus`)
24       :func:`choose_region`
=======  ===========================================================================================

Drake's quirks, fixed by default, each with a compatibility flag:

* ``drake_compat_uint8_argsort``: Drake sorts candidate particles with a ``uint8`` index vector, so only the
  first 256 in-collision particles can ever become planes. We sort all of them.
* ``drake_compat_return_current``: when the MVE volume shrinks, Drake returns the current (smaller) polytope.
  We return the best polytope found (certified first, then largest MVE volume).
* ``drake_compat_seed_check``: Drake checks that the seed is contained only on the "continue" path. We check
  it on every exit (when ``require_sample_point_is_contained``).
* ``drake_compat_no_retest``: with ``remove_all_collisions_possible`` Drake adds planes after the test passed
  and returns the resulting polytope untested (and likewise after the last failed round). We re-test whatever
  polytope we return, using the next ``delta_k`` of the same Basel series (still inside the budget ``delta``),
  so the certificate belongs to the returned polytope.
"""

from __future__ import annotations

import dataclasses
import enum
import itertools
import logging
import math
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
from scipy.spatial import ConvexHull

from .._lp import solve_cvxpy
from .._repr import seconds as _fmt_seconds
from .._timing import StageClock
from .._validation import check_instance, check_options_fields
from ..errors import (EmptySetError, InCollisionError, InvalidInputError, MarginError, SolverError,
                      UnboundedSetError)
from ..progress import heartbeat
from ..sets import HPolyhedron, Hyperellipsoid
from ..typing import RngLike, as_config, as_configs, as_rng
from .base import InflationResult

if TYPE_CHECKING:  # pragma: no cover
    from ..collision.base import CollisionChecker

__all__ = [
    "IrisZoOptions",
    "IrisZoStatus",
    "IrisZoRound",
    "IrisZoCertificate",
    "IrisZoTimings",
    "IrisZoResult",
    "iris_zo",
    "sample_count",
    "outer_delta",
    "inner_delta",
    "iris_zo_schedule",
    "unadaptive_test",
    "hit_and_run_samples",
    "bisect_toward_center",
    "tangent_plane",
    "ContainmentHull",
    "greedy_separating_planes",
    "OuterIteration",
    "choose_region",
    "IrisZoInflator",
]

logger = logging.getLogger(__name__)

_BASEL = 6.0 / math.pi**2

SAMPLERS = ("rounded", "independent_chains", "drake_single_chain")
"""Values of :attr:`IrisZoOptions.sampler`."""

_STAGES = ("sampling", "rounding", "particle_checks", "bisection", "planes", "ellipsoid")
"""The stages of :class:`IrisZoTimings` (names of the :class:`~gcsbridge._timing.StageClock` stages)."""


# --------------------------------------------------------------------------------------------------- options
@dataclasses.dataclass(frozen=True, kw_only=True)
class IrisZoOptions:
    """Options of :func:`iris_zo`; names and defaults are Drake's ``IrisZoOptions`` /
    ``CommonSampledIrisOptions``.

    Attributes
    ----------
    num_particles : int
        Minimum number of samples per inner round (``N_draw = max(N_test, num_particles)``) and the cap on the
        number of in-collision particles that can become planes. Default 1000.
    tau : float
        Decision threshold of the unadaptive test, ``0 < tau < 1``. Default 0.5.
    delta : float
        Admissible probability that the returned region violates the ``epsilon`` bound, ``0 < delta < 1``.
        Default 0.05.
    epsilon : float
        Admissible fraction of the region's volume in collision, ``0 < epsilon < 1``. Default 0.01.
    max_iterations : int
        Outer iterations (planes <-> ellipsoid). Values ``<= 0`` behave like 1 (as in Drake); note that the
        Basel split of ``delta`` over outer iterations is skipped only when ``max_iterations == 1`` exactly.
        Default 3.
    max_iterations_separating_planes : int
        Inner rounds per outer iteration, ``> 0``. Default 20.
    max_separating_planes_per_iteration : int
        Planes added per inner round; ``<= 0`` means unlimited. Default 10.
    require_sample_point_is_contained : bool
        The returned region must contain the seed. Default True.
    configuration_space_margin : float
        Distance (configuration units) each plane retreats from the found collision toward the centre. Default
        0.01.
    relax_margin : bool
        If a plane would cut off the current centre, move it halfway between the collision and the centre
        instead of raising. Default False.
    termination_threshold : float
        Stop when the MVE volume grows by at most this much (absolute, units^dim; ``-1`` disables). Default
        0.02.
    relative_termination_threshold : float
        Stop when the MVE volume grows by at most this fraction. Default 0.001.
    remove_all_collisions_possible : bool
        Still add planes for the collisions found in a round whose test passed. Default True.
    mixing_steps : int
        Hit-and-run steps per sample. Default 50.
    sampler : {"rounded", "independent_chains", "drake_single_chain"}
        How the particles of a round are drawn in the current polytope ``P`` (:func:`hit_and_run_samples`).
        ``"rounded"`` (default): independent hit-and-run chains of ``mixing_steps`` steps in the rounded frame
        of the maximum-volume inscribed ellipsoid of ``P`` (computed each round that changed ``P``; it is also
        the ellipsoid update when the last round added no planes), started at its centre: near-uniform on
        thin, elongated polytopes. ``"independent_chains"``: gcsbridge 0.1.0's sampler, independent chains
        from the Chebyshev centre without rounding (fast, but chains of a few dozen steps do not leave the
        centre of a thin polytope, so the test under-counts collisions there). ``"drake_single_chain"``:
        Drake's sampler, ONE correlated chain from the Chebyshev centre, sample ``j`` ``mixing_steps`` steps
        after sample ``j - 1`` (a Python loop over steps, far slower than the batched chains). Default
        ``"rounded"``.
    bisection_steps : int
        Bisection steps toward the ellipsoid centre. Default 10.
    starting_ellipsoid_radius : float
        Radius of the seed ball used when no ``starting_ellipsoid`` is given (Drake's tests use 1e-2). Default
        0.01.
    parameterization : callable, optional
        ``f(Q) -> Q_checker``, batched (``(n, m) -> (n, d)``): regions grow in the ``m``-dimensional space of
        ``Q`` and collisions are checked at ``f(Q)`` (Drake's ``parameterization``). Must be picklable to ship
        the options to worker processes. Default None (identity).
    solver, solver_options : str, mapping
        CVXPY solver for the maximum-volume inscribed ellipsoid (log-det cone). Default ``"CLARABEL"``.
    qp_solver, qp_solver_options : str, mapping
        CVXPY solver for the containment-point projection QP. Default ``"CLARABEL"``.
    lp_solver : str
        SciPy ``linprog`` method for the Chebyshev centres that start hit-and-run. Default ``"highs"``.
    verbose : bool
        Log every round at INFO level (Drake's ``verbose``). Default False.
    drake_compat_uint8_argsort, drake_compat_return_current : bool
        See below.
    drake_compat_seed_check, drake_compat_no_retest : bool
        These four flags reproduce Drake's quirks (the module docstring; ``docs/algorithms/iris_zo.md``). All
        default False.
    """

    num_particles: int = 1000
    tau: float = 0.5
    delta: float = 0.05
    epsilon: float = 0.01
    max_iterations: int = 3
    max_iterations_separating_planes: int = 20
    max_separating_planes_per_iteration: int = 10
    require_sample_point_is_contained: bool = True
    configuration_space_margin: float = 0.01
    relax_margin: bool = False
    termination_threshold: float = 0.02
    relative_termination_threshold: float = 0.001
    remove_all_collisions_possible: bool = True
    mixing_steps: int = 50
    bisection_steps: int = 10
    starting_ellipsoid_radius: float = 0.01
    parameterization: Callable[[np.ndarray], np.ndarray] | None = None
    solver: str = "CLARABEL"
    solver_options: Mapping[str, Any] | None = None
    qp_solver: str = "CLARABEL"
    qp_solver_options: Mapping[str, Any] | None = None
    lp_solver: str = "highs"
    sampler: str = "rounded"
    verbose: bool = False
    drake_compat_uint8_argsort: bool = False
    drake_compat_return_current: bool = False
    drake_compat_seed_check: bool = False
    drake_compat_no_retest: bool = False

    def __post_init__(self) -> None:
        open01 = dict(min_val=0.0, max_val=1.0, include_min=False, include_max=False)
        check_options_fields(
            self,
            num_particles=dict(kind=int, min_val=1),
            tau=open01,
            delta=open01,
            epsilon=open01,
            max_iterations=dict(kind=int),
            max_iterations_separating_planes=dict(kind=int, min_val=1),
            max_separating_planes_per_iteration=dict(kind=int),
            mixing_steps=dict(kind=int, min_val=1),
            bisection_steps=dict(kind=int, min_val=0),
            configuration_space_margin=dict(min_val=0.0),
            termination_threshold=dict(),
            relative_termination_threshold=dict(),
            starting_ellipsoid_radius=dict(min_val=0.0, include_min=False),
        )
        if self.parameterization is not None and not callable(self.parameterization):
            raise InvalidInputError("IrisZoOptions.parameterization must be callable or None")
        for name in ("solver", "qp_solver", "lp_solver"):
            check_instance(getattr(self, name), f"IrisZoOptions.{name}", str)
        if self.sampler not in SAMPLERS:
            raise InvalidInputError(f"IrisZoOptions.sampler must be one of {SAMPLERS}, got {self.sampler!r}")
        for name in ("solver_options", "qp_solver_options"):
            check_instance(getattr(self, name), f"IrisZoOptions.{name}", Mapping, optional=True)

    @classmethod
    def drake_compatible(cls, **kwargs: Any) -> "IrisZoOptions":
        """Drake 1.51.1 behaviour: every ``drake_compat_*`` flag on and Drake's single-chain sampler
        (``sampler="drake_single_chain"``); other fields (or overrides of these) from ``kwargs``."""
        flags = dict(
            sampler="drake_single_chain",
            drake_compat_uint8_argsort=True,
            drake_compat_return_current=True,
            drake_compat_seed_check=True,
            drake_compat_no_retest=True,
        )
        flags.update(kwargs)
        return cls(**flags)


# --------------------------------------------------------------------------------------------------- results
class IrisZoStatus(enum.Enum):
    """Why :func:`iris_zo` stopped (the exits of the outer loop, lines 18–22, in Drake's order)."""

    CONVERGED = "converged"
    """The MVE volume grew by at most ``termination_threshold`` (absolute)."""
    CONVERGED_RELATIVE = "converged_relative"
    """The MVE volume grew by at most ``relative_termination_threshold`` (relative)."""
    MAX_ITERATIONS = "max_iterations"
    """``max_iterations`` outer iterations were run."""
    CENTER_IN_COLLISION = "center_in_collision"
    """The new MVE centre is in collision (lower ``epsilon`` / ``delta`` to avoid this)."""
    SEED_NOT_CONTAINED = "seed_not_contained"
    """The new polytope lost the seed; an earlier polytope was returned."""


@dataclasses.dataclass(frozen=True)
class IrisZoRound:
    """One statistical test (one inner round) of IRIS-ZO.

    Attributes
    ----------
    outer_iteration, round : int
        ``i`` (from 0) and ``k`` (from 1); ``k`` may exceed ``max_iterations_separating_planes`` by the
        re-test rounds (still inside the Basel budget).
    delta : float
        ``delta_k`` spent on this test.
    num_test, num_draw : int
        ``N_test = N(epsilon, delta_k, tau)`` and ``N_draw = max(N_test, num_particles)``.
    num_collisions : int
        In-collision samples among all ``N_draw``.
    num_counted : int
        ``X = min(num_collisions, N_test)``, the statistic of the test.
    threshold : float
        ``(1 - tau) epsilon N_test``.
    passed : bool
        ``X <= threshold``.
    num_candidates : int
        In-collision particles eligible for planes.
    num_planes_added : int
        Planes added after this test (the tested polytope is the one *before* them).
    kind : str
        ``"search"`` (a regular round), ``"retest"`` (re-test after a clean-up pass) or ``"verify"`` (a final
        test of a polytope that no regular round tested).
    rounding : str
        Frame of this round's hit-and-run directions: ``"mve"`` (the MVE of the tested polytope),
        ``"ellipsoid"`` (that MVE failed; IRIS-ZO's current ellipsoid was used, still an unbiased sampler) or
        ``"none"``.
    num_avoid : int
        ``avoid_points`` still inside the tested polytope; they join the candidates for planes (not the test).
    """

    outer_iteration: int
    round: int
    delta: float
    num_test: int
    num_draw: int
    num_collisions: int
    num_counted: int
    threshold: float
    passed: bool
    num_candidates: int
    num_planes_added: int
    kind: str = "search"
    rounding: str = "none"
    num_avoid: int = 0

    def __repr__(self) -> str:
        return (f"IrisZoRound(i={self.outer_iteration}, k={self.round}, {self.kind}, X={self.num_counted}/"
                f"{self.num_test} (threshold {self.threshold:.4g}), {'passed' if self.passed else 'failed'}, "
                f"+{self.num_planes_added} planes)")


@dataclasses.dataclass(frozen=True)
class IrisZoTimings:
    """Wall time (s) per phase of :func:`iris_zo` (``rounding``: the per-round MVEs of the ``"rounded"``
    sampler; ``sampling`` excludes it)."""

    sampling: float = 0.0
    rounding: float = 0.0
    particle_checks: float = 0.0
    bisection: float = 0.0
    planes: float = 0.0
    ellipsoid: float = 0.0
    total: float = 0.0

    def __repr__(self) -> str:
        return "IrisZoTimings(" + ", ".join(f"{f.name}={_fmt_seconds(getattr(self, f.name))}"
                                           for f in dataclasses.fields(self)) + ")"


@dataclasses.dataclass(frozen=True)
class IrisZoCertificate:
    """Evidence that the returned region is at most ``epsilon`` in collision with probability
    ``>= 1 - delta``.

    Attributes
    ----------
    epsilon, delta, tau : float
        The test's parameters.
    rounds : tuple of IrisZoRound
        Every test run, in order (all outer iterations).
    final_round : IrisZoRound or None
        The test run on exactly the returned polytope (None if no test was run on it: only possible with
        ``drake_compat_no_retest``).
    certified : bool
        ``final_round`` exists and passed.
    delta_spent : float
        Sum of ``delta_k`` over all tests (``<= delta`` by the Basel split).
    num_checks : int
        Collision checks spent by the whole call (particles, bisection, centres, seed, containment points).
    timings : IrisZoTimings
    ellipsoid : Hyperellipsoid
        The maximum-volume inscribed ellipsoid of the returned region.
    status : IrisZoStatus
    """

    epsilon: float
    delta: float
    tau: float
    rounds: tuple
    final_round: IrisZoRound | None
    certified: bool
    delta_spent: float
    num_checks: int
    timings: IrisZoTimings
    ellipsoid: Hyperellipsoid
    status: IrisZoStatus

    def __repr__(self) -> str:
        return (f"IrisZoCertificate(certified={self.certified}, epsilon={self.epsilon:.4g}, "
                f"delta={self.delta:.4g}, tau={self.tau:.4g}, tests={len(self.rounds)}, "
                f"delta_spent={self.delta_spent:.4g}, num_checks={self.num_checks}, "
                f"status={self.status.name})")


@dataclasses.dataclass(frozen=True)
class IrisZoResult:
    """Output of :func:`iris_zo`.

    Attributes
    ----------
    region : HPolyhedron
        Domain rows first, then the separating planes in creation order (unit-norm rows).
    ellipsoid : Hyperellipsoid
        MVE of ``region``.
    certificate : IrisZoCertificate
    status : IrisZoStatus
    seed : numpy.ndarray
    num_outer_iterations : int
        Outer iterations run.
    returned_iteration : int
        Which outer iteration produced ``region``.
    mve_volumes : tuple of float
        MVE volume after each outer iteration.
    num_checks : int
    seconds : float
    options : IrisZoOptions
    avoid_points_inside : int
        How many of the caller's ``avoid_points`` the returned region still contains (0 unless the plane
        budget ran out or a containment point forced a plane past one; a warning is logged then).
    """

    region: HPolyhedron
    ellipsoid: Hyperellipsoid
    certificate: IrisZoCertificate
    status: IrisZoStatus
    seed: np.ndarray
    num_outer_iterations: int
    returned_iteration: int
    mve_volumes: tuple
    num_checks: int
    seconds: float
    options: IrisZoOptions
    avoid_points_inside: int = 0

    @property
    def certified(self) -> bool:
        """Shortcut for ``certificate.certified``."""
        return self.certificate.certified

    def __repr__(self) -> str:
        ok = 0 <= self.returned_iteration < len(self.mve_volumes)
        vol = self.mve_volumes[self.returned_iteration] if ok else float("nan")
        return (f"IrisZoResult(status={self.status.name}, certified={self.certified}, "
                f"region={self.region!r}, outer iterations={self.num_outer_iterations} "
                f"(returned {self.returned_iteration}), tests={len(self.certificate.rounds)}, "
                f"MVE volume={vol:.4g}, num_checks={self.num_checks}, {_fmt_seconds(self.seconds)})")

    def summary(self) -> str:
        """A few lines: status and certificate, the region, the MVE volumes per iteration, the time split."""
        c = self.certificate
        fr = c.final_round
        return "\n".join([
            f"IRIS-ZO: {self.status.name}; certified {c.certified} (epsilon {c.epsilon:.4g}, "
            f"delta {c.delta:.4g}, delta spent {c.delta_spent:.4g})",
            f"  region: {self.region.num_faces} faces in {self.region.ambient_dimension}-D; seed "
            f"{np.round(self.seed, 4).tolist() if self.seed.size <= 7 else f'{self.seed.size}-D'}",
            f"  outer iterations: {self.num_outer_iterations} (returned {self.returned_iteration}); "
            f"MVE volumes {[float(f'{v:.4g}') for v in self.mve_volumes]}",
            f"  tests: {len(c.rounds)}; final: {fr!r}",
            f"  collision checks: {self.num_checks}; time: {c.timings!r}",
        ])

    def plot(self, ax=None, *, dims=(0, 1)):
        """Draw the region and its seed (2-D/3-D; the bounding box's projection above 3-D)."""
        from ..viz import plots

        ax = plots.plot_regions([self.region], ax, dims=dims, components=None)
        d = list(dims)[: 3 if self.region.ambient_dimension == 3 else 2]
        ax.scatter(*self.seed[d], color="black", marker="x", zorder=5)
        return ax


# --------------------------------------------------------------------------------------------------- schedule
def sample_count(epsilon: float, delta: float, tau: float) -> int:
    """Number of samples of the unadaptive test (line 5),
    ``N(epsilon, delta, tau) = floor(2 ln(1/delta) / (tau^2 epsilon) + 1/2)``.

    Werner et al. (2024), Def. 1 (``docs/algorithms/iris_zo.md``, "The guarantee and the sample counts"): with
    ``N`` samples and acceptance rule ``X <= (1 - tau) epsilon N`` a region more than ``epsilon`` in collision
    is accepted with probability ``<= delta``.

    Examples
    --------
    >>> sample_count(0.01, 0.05 * (6 / 3.141592653589793**2) ** 2, 0.5)
    3193
    """
    if not (0 < epsilon < 1 and 0 < delta < 1 and 0 < tau < 1):
        raise InvalidInputError(
            f"sample_count: need 0 < epsilon, delta, tau < 1, got {epsilon}, {delta}, {tau}"
        )
    return int(math.floor(2.0 * math.log(1.0 / delta) / (tau * tau * epsilon) + 0.5))


def outer_delta(delta: float, i: int, max_iterations: int) -> float:
    """``delta_outer(i) = delta 6 / (pi^2 (i+1)^2)``, or ``delta`` when ``max_iterations == 1`` (Drake's Basel
    split over outer iterations; ``docs/algorithms/iris_zo.md``)."""
    if max_iterations == 1:
        return float(delta)
    return float(delta) * _BASEL / float(i + 1) ** 2


def inner_delta(delta_outer: float, k: int) -> float:
    """``delta_k = delta_outer 6 / (pi^2 k^2)`` for round ``k >= 1`` (the Basel split over rounds, line 5)."""
    if k < 1:
        raise InvalidInputError(f"inner_delta: k must be >= 1, got {k}")
    return float(delta_outer) * _BASEL / float(k) ** 2


def iris_zo_schedule(options: IrisZoOptions | None = None) -> np.ndarray:
    """``N_test`` for every outer iteration ``i`` (rows) and inner round ``k`` (columns) of ``options``.

    Returns
    -------
    numpy.ndarray of int, shape (max(1, max_iterations), max_iterations_separating_planes)

    Examples
    --------
    >>> iris_zo_schedule()[0, :5].tolist()
    [3193, 4302, 4951, 5411, 5768]
    """
    o = options or IrisZoOptions()
    rows = max(1, o.max_iterations)
    out = np.empty((rows, o.max_iterations_separating_planes), dtype=np.int64)
    for i in range(rows):
        d_o = outer_delta(o.delta, i, o.max_iterations)
        for k in range(1, o.max_iterations_separating_planes + 1):
            out[i, k - 1] = sample_count(o.epsilon, inner_delta(d_o, k), o.tau)
    return out


def unadaptive_test(
    num_collisions: int, num_test: int, epsilon: float, tau: float
) -> tuple[int, float, bool]:
    """The unadaptive test (line 8; Werner et al. 2024, Def. 1): ``X = min(num_collisions, N_test)``, accept
    iff ``X <= (1 - tau) epsilon N_test``.

    Returns ``(X, threshold, passed)``.
    """
    x = min(int(num_collisions), int(num_test))
    thr = (1.0 - tau) * epsilon * num_test
    return x, thr, bool(x <= thr)


# --------------------------------------------------------------------------------------------------- steps
def hit_and_run_samples(
    P: HPolyhedron,
    n: int,
    *,
    rng: np.random.Generator,
    mixing_steps: int = 50,
    lp_solver: str = "highs",
    sampler: str = "rounded",
    rounding: Hyperellipsoid | None = None,
) -> np.ndarray:
    """``n`` approximately uniform samples of the polytope ``P`` by hit-and-run (line 6; Smith 1984).

    :meth:`HPolyhedron.hit_and_run <gcsbridge.sets.HPolyhedron.hit_and_run>` with one of the :data:`SAMPLERS`:

    * ``"rounded"``: ``n`` independent chains of ``mixing_steps`` steps in the frame of ``rounding`` (default:
      the maximum-volume inscribed ellipsoid of ``P``, cached on ``P``), started at its centre (the Chebyshev
      centre, computed with ``lp_solver``, if that centre is not inside ``P``);
    * ``"independent_chains"``: ``n`` independent chains from the Chebyshev centre, isotropic directions;
    * ``"drake_single_chain"``: one chain from the Chebyshev centre, ``mixing_steps`` steps between samples
      (Drake's sampler).

    ``docs/algorithms/iris_zo.md`` ("The sampler") shows why the rounded frame matters on thin polytopes.

    Returns
    -------
    numpy.ndarray, shape (n, dim)
    """
    if sampler not in SAMPLERS:
        raise InvalidInputError(f"hit_and_run_samples: sampler must be one of {SAMPLERS}, got {sampler!r}")
    try:
        if sampler == "rounded":
            R = "mve" if rounding is None else rounding
            x0 = None
            if rounding is not None and not P.contains(rounding.center, tol=0.0):
                x0, _ = P.chebyshev_center(solver=lp_solver)
            return P.hit_and_run(n, rng=rng, mixing_steps=mixing_steps, start=x0, rounding=R)
        x0, _ = P.chebyshev_center(solver=lp_solver)
        chain = "single" if sampler == "drake_single_chain" else "independent"
        return P.hit_and_run(n, rng=rng, mixing_steps=mixing_steps, start=x0, rounding=None, chain=chain)
    except UnboundedSetError as exc:
        raise UnboundedSetError(f"iris_zo: {exc} (the polytope is unbounded)") from exc


def bisect_toward_center(
    center: np.ndarray, particles: np.ndarray, free_fn: Callable[[np.ndarray], np.ndarray], steps: int
) -> np.ndarray:
    """Move in-collision particles toward the (collision-free) centre by bisection (line 10).

    ``lo = center``, ``hi = particle``; each of ``steps`` steps checks every candidate's midpoint in ONE
    batched call and moves ``lo`` (free) or ``hi`` (in collision). Returns ``hi``: in-collision points within
    ``||p - c|| / 2^steps`` of the boundary along each ray.
    """
    hi = np.array(particles, dtype=float, copy=True)
    if hi.shape[0] == 0 or steps == 0:
        return hi
    lo = np.repeat(np.asarray(center, float)[None, :], hi.shape[0], axis=0)
    for _ in range(steps):
        mid = 0.5 * (lo + hi)
        ok = free_fn(mid)
        lo[ok] = mid[ok]
        hi[~ok] = mid[~ok]
    return hi


def tangent_plane(
    ellipsoid: Hyperellipsoid, p: np.ndarray, margin: float, relax_margin: bool
) -> tuple[np.ndarray, float]:
    """Tangent plane of the ellipsoid metric at the in-collision point ``p`` (line 12).

    ``a = normalize(A^T A (p - c))``, ``beta = a^T p - margin``; if ``a^T c > beta`` the plane would cut off
    the centre: with ``relax_margin`` it moves to ``beta = (a^T p + a^T c) / 2``, otherwise a
    :class:`~gcsbridge.errors.MarginError` (an :class:`InvalidInputError`) is raised.
    """
    c = ellipsoid.center
    g = ellipsoid.metric @ (p - c)
    nrm = float(np.linalg.norm(g))
    if nrm <= 0.0:
        raise SolverError("tangent_plane: the collision point coincides with the ellipsoid centre")
    a = g / nrm
    beta = float(a @ p) - margin
    if float(a @ c) > beta:
        if relax_margin:
            beta = 0.5 * (float(a @ p) + float(a @ c))
        else:
            raise MarginError(
                "iris_zo: the ellipsoid centre is within configuration_space_margin "
                f"({margin:g}) of being infeasible; lower the margin or set relax_margin=True"
            )
    return a, beta


class ContainmentHull:
    """Containment points (Drake's ``containment_points``): the vertices of their convex hull and a projection
    program built once (DPP), for the planes of line 12 that must keep every point.

    Parameters
    ----------
    points : numpy.ndarray, shape (m, dim)
        The containment points (collision-free; their hull contains the seed).
    solver, solver_options
        CVXPY solver of the projection (:meth:`project`).
    """

    def __init__(self, points: np.ndarray, solver: str, solver_options: Mapping[str, Any] | None) -> None:
        import cvxpy as cp  # lazy: CVXPY loads in about a second, and most calls have no containment points

        n = points.shape[1]
        V = points
        if points.shape[0] >= n + 2 and n >= 2:  # minimal V-representation when the hull is full-dimensional
            try:
                V = points[np.sort(ConvexHull(points).vertices)]
            except Exception:  # degenerate hull: keep every point
                V = points
        self.V = V
        self._lam = cp.Variable(V.shape[0], nonneg=True)
        self._p = cp.Parameter(n)
        self._prob = cp.Problem(cp.Minimize(cp.norm(V.T @ self._lam - self._p, 2)), [cp.sum(self._lam) == 1])
        self._solver = solver
        self._solver_options = dict(solver_options or {})

    def project(self, p: np.ndarray) -> np.ndarray:
        """Closest point of the hull to ``p`` (Euclidean), by an SOCP through
        :func:`gcsbridge._lp.solve_cvxpy` (its fallback chain; solver warnings logged at DEBUG on
        ``"gcsbridge.solvers"``).

        Raises
        ------
        SolverFailedError
            No solver of the chain gave a definite answer (a subclass of :class:`SolverError`).
        """
        self._p.value = np.asarray(p, float)
        sol = solve_cvxpy(self._prob, solver=self._solver, solver_options=self._solver_options,
                          what="iris_zo: containment QP", shape=self.V.shape)
        if sol.status not in ("optimal", "optimal_inaccurate") or self._lam.value is None:
            raise SolverError(f"iris_zo: containment QP returned status {sol.status} ({sol.solver})")
        return self.V.T @ self._lam.value

    def plane(self, ellipsoid: Hyperellipsoid, p: np.ndarray, margin: float) -> tuple[np.ndarray, float]:
        """Line 12 with containment points: the tangent normal at ``p`` unless that plane cuts a point of the
        hull, else ``a = p - proj(p)``; then ``beta`` rises until every point is inside (``relax_margin`` is
        ignored)."""
        c = ellipsoid.center
        a = ellipsoid.metric @ (p - c)
        nrm = float(np.linalg.norm(a))
        if nrm <= 0.0:
            raise SolverError("iris_zo: the collision point coincides with the ellipsoid centre")
        a = a / nrm
        if float(np.max(self.V @ a)) > float(a @ p) - margin:  # the tangent plane cuts a containment point
            x = self.project(p)
            d = p - x
            dn = float(np.linalg.norm(d))
            if dn > 1e-9:  # p outside the hull: separate p from the hull instead
                a = d / dn
        beta = float(a @ p) - margin
        excess = float(np.max(self.V @ a)) - beta
        if excess > 0:
            beta += excess
        return a, beta


def greedy_separating_planes(
    ellipsoid: Hyperellipsoid,
    candidates: np.ndarray,
    *,
    margin: float,
    relax_margin: bool,
    max_planes: int,
    containment: ContainmentHull | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Greedy nearest-first planes through bisected collision points (lines 11–13).

    Candidates are visited in increasing ellipsoid distance ``(p - c)^T A^T A (p - c)``; a candidate already
    cut off (``a^T p - beta >= 0`` for a plane added since) is skipped; at most ``max_planes`` planes
    (``<= 0``: unlimited) are added. Each plane is :func:`tangent_plane`, or :meth:`ContainmentHull.plane`
    when there are containment points.

    Returns
    -------
    A_new : numpy.ndarray, shape (r, dim)
    b_new : numpy.ndarray, shape (r,)
    """
    dim = ellipsoid.ambient_dimension
    if candidates.shape[0] == 0:
        return np.zeros((0, dim)), np.zeros(0)
    D = candidates - ellipsoid.center
    dist2 = np.einsum("ij,jk,ik->i", D, ellipsoid.metric, D)
    order = np.argsort(dist2, kind="stable")
    redundant = np.zeros(candidates.shape[0], dtype=bool)
    rows: list[np.ndarray] = []
    offs: list[float] = []
    for j in order:
        if redundant[j]:
            continue
        p = candidates[j]
        if containment is not None:
            a, beta = containment.plane(ellipsoid, p, margin)
        else:
            a, beta = tangent_plane(ellipsoid, p, margin, relax_margin)
        rows.append(a)
        offs.append(beta)
        if max_planes > 0 and len(rows) == max_planes:
            break
        redundant[j] = True
        redundant |= candidates @ a - beta >= 0.0
    return np.asarray(rows).reshape(-1, dim), np.asarray(offs, dtype=float)


# --------------------------------------------------------------------------------------------------- one call
@dataclasses.dataclass
class OuterIteration:
    """What one finished outer iteration ``i`` leaves for the final choice (line 24,
    :func:`choose_region`)."""

    index: int
    region: HPolyhedron
    ellipsoid: Hyperellipsoid
    volume: float
    final_round: IrisZoRound | None
    contains_seed: bool

    @property
    def certified(self) -> bool:
        """A test was run on exactly ``region`` and it passed."""
        return self.final_round is not None and self.final_round.passed


class _Checks:
    """The collision checker as IRIS-ZO calls it: batched, through ``parameterization``, counted."""

    def __init__(self, checker: CollisionChecker, parameterization: Callable | None) -> None:
        self.checker = checker
        self.parameterization = parameterization
        self.num_checks = 0

    def are_free(self, Q: np.ndarray) -> np.ndarray:
        """``bool[N]`` for the ``(N, n)`` batch ``Q`` (one ``checker.are_free`` call at ``f(Q)``)."""
        self.num_checks += Q.shape[0]
        f = self.parameterization
        out = np.asarray(self.checker.are_free(Q if f is None else f(Q)), dtype=bool)
        if out.shape != (Q.shape[0],):
            raise InvalidInputError(
                f"iris_zo: checker.are_free returned shape {out.shape}, expected ({Q.shape[0]},)"
            )
        return out

    def is_free(self, q: np.ndarray) -> bool:
        """One configuration, as a batch of one."""
        return bool(self.are_free(q[None, :])[0])


_DOMAIN_MVES: dict[tuple, Hyperellipsoid] = {}
"""Maximum-volume inscribed ellipsoids of domains, across :func:`iris_zo` calls (every call of a map
inflates in the same joint-limit box): key ``(A bytes, b bytes, solver, solver_options)``, at most 8 entries.
The program is deterministic, so a memoized answer is the one a new solve would give (bit-identical)."""


class _MveCache:
    """Maximum-volume inscribed ellipsoids already solved: the domain's (the first round of every outer
    iteration samples in it; also kept across calls, :data:`_DOMAIN_MVES`) and the last polytope's (the
    rounding MVE of the last tested ``P`` is also the ellipsoid update of line 16 when that round added no
    planes)."""

    def __init__(self, domain: HPolyhedron, solver: str, solver_options: Mapping[str, Any] | None) -> None:
        self.domain = domain
        self.solver = solver
        self.solver_options = solver_options
        self._memo: list[tuple[HPolyhedron, Hyperellipsoid]] = []

    def _domain_key(self) -> tuple:
        opts = repr(sorted(dict(self.solver_options or {}).items()))
        return (self.domain.A.tobytes(), self.domain.b.tobytes(), self.domain.A.shape, self.solver, opts)

    def __call__(self, P: HPolyhedron) -> Hyperellipsoid:
        for Pm, Em in self._memo:
            if Pm is P:
                return Em
        key = self._domain_key() if P is self.domain else None
        out = _DOMAIN_MVES.get(key) if key is not None else None
        if out is None:
            out = P.max_volume_inscribed_ellipsoid(solver=self.solver, solver_options=self.solver_options)
            if key is not None:
                if len(_DOMAIN_MVES) >= 8:
                    _DOMAIN_MVES.pop(next(iter(_DOMAIN_MVES)))
                _DOMAIN_MVES[key] = out
        self._memo[:] = [m for m in self._memo if m[0] is self.domain][:1] + [(P, out)]
        return out


@dataclasses.dataclass
class _Run:
    """The fixed inputs of one :func:`iris_zo` call and its records (rounds, stage times, check count)."""

    options: IrisZoOptions
    domain: HPolyhedron
    seed: np.ndarray
    checks: _Checks
    mve: _MveCache
    containment: ContainmentHull | None
    avoid: np.ndarray | None
    rng: np.random.Generator
    clock: StageClock
    rounds: list[IrisZoRound] = dataclasses.field(default_factory=list)

    @property
    def num_avoid(self) -> int:
        return 0 if self.avoid is None else int(self.avoid.shape[0])

    def record(self, rnd: IrisZoRound, num_faces: int) -> None:
        """Keep the round for the certificate; log it (``verbose``) and update the progress line."""
        self.rounds.append(rnd)
        if self.options.verbose:
            logger.info(
                "iris_zo: outer %d round %d (%s): N_test %d, N_col %d, thresh %g, passed %s, planes %d",
                rnd.outer_iteration, rnd.round, rnd.kind, rnd.num_test, rnd.num_counted, rnd.threshold,
                rnd.passed, rnd.num_planes_added,
            )
        heartbeat(f"iris_zo: iteration {rnd.outer_iteration + 1}, round {rnd.round}: {rnd.num_counted}/"
                  f"{rnd.num_test} samples in collision, {num_faces} faces")


@dataclasses.dataclass(frozen=True)
class _Test:
    """One round's particles and the unadaptive test on them (lines 5–8)."""

    delta: float
    num_test: int
    num_draw: int
    Q: np.ndarray
    collisions: np.ndarray
    num_counted: int
    threshold: float
    passed: bool
    rounding: str


@dataclasses.dataclass(frozen=True)
class _Candidates:
    """The points planes may be added for in one round (line 9): particles first, then ``avoid_points``."""

    points: np.ndarray
    num_particles: int
    num_avoid: int


def _check_avoid_points(avoid_points, seed: np.ndarray, margin: float) -> np.ndarray | None:
    """``avoid_points`` as an ``(m, dim)`` float array (a copy), or None; names the argument in every
    error."""
    if avoid_points is None:
        return None
    n = seed.shape[0]
    V = np.array(avoid_points, dtype=float, copy=True)
    if V.ndim == 1 and V.shape[0] == n:
        V = V[None, :]
    if V.ndim != 2 or V.shape[1] != n:
        raise InvalidInputError(
            f"iris_zo: avoid_points must have shape (m, {n}) (one point per row), got {V.shape}"
        )
    if not np.all(np.isfinite(V)):
        bad = np.flatnonzero(~np.all(np.isfinite(V), axis=1)).tolist()
        raise InvalidInputError(f"iris_zo: avoid_points rows {bad} contain NaN or inf")
    near = np.linalg.norm(V - seed, axis=1) <= max(margin, 1e-12)
    if np.any(near):
        raise InvalidInputError(
            f"iris_zo: avoid_points rows {np.flatnonzero(near).tolist()} lie within "
            f"configuration_space_margin ({margin:g}) of the seed, so no region around the seed can exclude "
            "them"
        )
    return V


def _check_inputs(seed, domain, checker, options, starting_ellipsoid, containment_points):
    """Shapes and domain: returns ``(seed, starting ellipsoid, containment points or None)``."""
    if not isinstance(domain, HPolyhedron):
        raise InvalidInputError(f"iris_zo: domain must be an HPolyhedron, got {type(domain)!r}")
    n = domain.ambient_dimension
    seed = as_config(seed, name="seed")
    if seed.shape[0] != n:
        raise InvalidInputError(
            f"iris_zo: seed has dimension {seed.shape[0]} but the domain has dimension {n}"
        )
    cdim = getattr(checker, "dim", None)
    if options.parameterization is None and cdim is not None and int(cdim) != n:
        raise InvalidInputError(f"iris_zo: the checker has dimension {cdim} but the domain has dimension {n}")
    if not hasattr(checker, "are_free"):
        raise InvalidInputError(f"iris_zo: checker {type(checker)!r} has no are_free(Q) method")
    if not domain.is_bounded(solver=options.lp_solver):
        raise UnboundedSetError(
            "iris_zo: the domain must be bounded (e.g. HPolyhedron.from_box(lower, upper))"
        )
    if not domain.contains(seed, tol=1e-9):
        raise InvalidInputError(f"iris_zo: the seed {seed.tolist()} is outside the domain")
    E0 = _check_starting_ellipsoid(starting_ellipsoid, seed, options.starting_ellipsoid_radius)
    points = _check_containment_points(containment_points, domain)
    return seed, E0, points


def _check_starting_ellipsoid(starting_ellipsoid, seed: np.ndarray, radius: float) -> Hyperellipsoid:
    """The caller's starting ellipsoid (centred at the seed), or the ball of ``radius`` at the seed."""
    if starting_ellipsoid is None:
        return Hyperellipsoid.from_ball(seed, radius)
    n = seed.shape[0]
    if not isinstance(starting_ellipsoid, Hyperellipsoid):
        raise InvalidInputError(
            f"iris_zo: starting_ellipsoid must be a Hyperellipsoid, got {type(starting_ellipsoid)!r}"
        )
    if starting_ellipsoid.ambient_dimension != n:
        raise InvalidInputError(
            f"iris_zo: starting_ellipsoid has dimension {starting_ellipsoid.ambient_dimension}, expected {n}"
        )
    if not np.allclose(starting_ellipsoid.center, seed, rtol=0.0, atol=1e-9):
        raise InvalidInputError("iris_zo: the starting_ellipsoid must be centred at the seed")
    return starting_ellipsoid


def _check_containment_points(containment_points, domain: HPolyhedron) -> np.ndarray | None:
    """``containment_points`` as an ``(m, dim)`` array inside the domain, or None."""
    if containment_points is None:
        return None
    n = domain.ambient_dimension
    points = as_configs(np.atleast_2d(np.asarray(containment_points, dtype=float)), name="containment_points")
    if points.shape[1] != n:
        raise InvalidInputError(
            f"iris_zo: containment_points must have shape (m, {n}) (one point per row), got {points.shape}"
        )
    outside = ~domain.contains(points, tol=1e-9)
    if np.any(outside):
        raise InvalidInputError(
            f"iris_zo: containment points {np.flatnonzero(outside).tolist()} lie outside the domain"
        )
    return points


def _start(seed, domain, checker, options, starting_ellipsoid, containment_points, avoid_points, rng,
           clock) -> tuple[_Run, Hyperellipsoid]:
    """Check the inputs (line 1): the seed and the containment points must be free, the seed inside their
    hull.

    Returns the call's :class:`_Run` and the starting ellipsoid ``E`` (default: the ball of radius
    ``starting_ellipsoid_radius`` at the seed).
    """
    o = check_instance(IrisZoOptions() if options is None else options, "iris_zo: options", IrisZoOptions)
    seed, E, points = _check_inputs(seed, domain, checker, o, starting_ellipsoid, containment_points)
    avoid = _check_avoid_points(avoid_points, seed, o.configuration_space_margin)
    run = _Run(options=o, domain=domain, seed=seed, checks=_Checks(checker, o.parameterization),
               mve=_MveCache(domain, o.solver, o.solver_options), containment=None, avoid=avoid,
               rng=as_rng(rng), clock=clock)
    if not run.checks.is_free(seed):
        raise InCollisionError(f"iris_zo: the seed {seed.tolist()} is in collision")
    if points is not None:
        bad = ~run.checks.are_free(points)
        if np.any(bad):
            raise InCollisionError(
                f"iris_zo: containment points {np.flatnonzero(bad).tolist()} are in collision"
            )
        run.containment = ContainmentHull(points, o.qp_solver, o.qp_solver_options)
        if float(np.linalg.norm(run.containment.project(seed) - seed)) > 1e-5:
            raise InvalidInputError("iris_zo: the seed is not in the convex hull of the containment points")
    return run, E


def _rounding_frame(run: _Run, P: HPolyhedron, E: Hyperellipsoid) -> tuple[Hyperellipsoid | None, str]:
    """The frame of a round's hit-and-run directions (line 6; ``sampler="rounded"`` only): the MVE of ``P``,
    or IRIS-ZO's current ellipsoid ``E`` when that MVE fails (any invertible frame leaves hit-and-run
    unbiased; only the mixing suffers). Returns ``(frame or None, IrisZoRound.rounding)``."""
    if run.options.sampler != "rounded":
        return None, "none"
    try:
        return run.mve(P), "mve"
    except (SolverError, EmptySetError) as exc:
        logger.warning("iris_zo: the rounding MVE failed (%s); this round samples in the current ellipsoid's "
                       "frame", exc)
        return E, "ellipsoid"


def _draw_and_test(run: _Run, P: HPolyhedron, E: Hyperellipsoid, delta_k: float) -> _Test:
    """Lines 5–8: ``N_test = N(epsilon, delta_k, tau)`` (:func:`sample_count`), ``N_draw = max(N_test,
    num_particles)`` hit-and-run particles ``Q`` of ``P`` (:func:`hit_and_run_samples`), ONE batched collision
    call on them, and the unadaptive test ``X = min(#collisions, N_test) <= (1 - tau) epsilon N_test``
    (:func:`unadaptive_test`; Werner et al. 2024, Def. 1)."""
    o = run.options
    num_test = sample_count(o.epsilon, delta_k, o.tau)
    num_draw = max(num_test, o.num_particles)
    with run.clock("rounding"):
        frame, rounding = _rounding_frame(run, P, E)
    with run.clock("sampling"):
        Q = hit_and_run_samples(P, num_draw, rng=run.rng, mixing_steps=o.mixing_steps, lp_solver=o.lp_solver,
                                sampler=o.sampler, rounding=frame)
    with run.clock("particle_checks"):
        free = run.checks.are_free(Q)
    collisions = np.flatnonzero(~free)
    x, threshold, passed = unadaptive_test(collisions.shape[0], num_test, o.epsilon, o.tau)
    return _Test(delta_k, num_test, num_draw, Q, collisions, x, threshold, passed, rounding)


def _plane_candidates(run: _Run, P: HPolyhedron, test: _Test, kind: str) -> _Candidates:
    """Line 9: the in-collision particles planes may be added for, then the ``avoid_points`` still inside
    ``P``.

    The first ``num_particles`` collisions (the first 256 with ``drake_compat_uint8_argsort``, Drake's
    ``uint8`` index vector), except in a ``"verify"`` round and after a passed test in a ``"retest"`` round or
    without ``remove_all_collisions_possible``; the caller's ``avoid_points`` are candidates in every round
    (they never enter the test, whose samples stay uniform).
    """
    o = run.options
    idx = test.collisions[: o.num_particles]
    if o.drake_compat_uint8_argsort:
        idx = idx[:256]
    clean_up_done = test.passed and (kind == "retest" or not o.remove_all_collisions_possible)
    add = kind != "verify" and not clean_up_done
    points = test.Q[idx] if add else test.Q[:0]
    avoid_in = run.avoid[P.contains(run.avoid, tol=0.0)] if run.avoid is not None else test.Q[:0]
    if avoid_in.shape[0] > 0:
        points = np.vstack([points, avoid_in])
    return _Candidates(points, int(idx.shape[0]) if add else 0, int(avoid_in.shape[0]))


def _separating_planes(run: _Run, E: Hyperellipsoid, candidates: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Lines 10–13: bisect the candidates toward ``E``'s centre (:func:`bisect_toward_center`, one batched
    call per step), then add tangent planes of the metric ``A^T A`` nearest first
    (:func:`greedy_separating_planes`). Returns ``(A_new, b_new)`` (no rows when there are no candidates)."""
    o = run.options
    if candidates.shape[0] == 0:
        return np.zeros((0, run.domain.ambient_dimension)), np.zeros(0)
    with run.clock("bisection"):
        boundary = bisect_toward_center(E.center, candidates, run.checks.are_free, o.bisection_steps)
    with run.clock("planes"):
        return greedy_separating_planes(
            E, boundary, margin=o.configuration_space_margin, relax_margin=o.relax_margin,
            max_planes=o.max_separating_planes_per_iteration, containment=run.containment,
        )


def _rounds_done(
    run: _Run, kind: str, test: _Test, k: int, num_planes: int, num_avoid_only_rounds: int
) -> bool:
    """Line 14: stop the rounds when a round added no plane and its test passed (or it was the ``"verify"``
    round). With ``drake_compat_no_retest``, Drake's rule: stop after any passed test or the last round,
    whether planes were added after it or not. A guard: stop (the polytope untested) when rounds that add
    planes for ``avoid_points`` alone outnumber the avoid points (each such round excludes at least one)."""
    o = run.options
    passed = test.passed
    if o.drake_compat_no_retest:
        if not passed and k >= o.max_iterations_separating_planes:
            logger.warning("iris_zo: the test failed in the last separating-plane round (%d collisions of "
                           "%d, threshold %.3f); this voids the probabilistic guarantee",
                           test.num_counted, test.num_test, test.threshold)
        return passed or k >= o.max_iterations_separating_planes
    if num_planes == 0 and (kind == "verify" or passed):
        return True
    if num_avoid_only_rounds > run.num_avoid + 1:
        logger.warning("iris_zo: planes for avoid_points keep being added; stopping (untested polytope)")
        return True
    return False


def _next_round_kind(kind: str, passed: bool, k: int, K: int) -> str:
    """Line 15: ``"retest"`` after a passed test (planes were added since: test the new polytope; Drake
    returns it untested), ``"verify"`` once ``k = K = max_iterations_separating_planes`` (test the final
    polytope once more, adding no particle planes), else ``"search"``. A ``"verify"`` round stays one (planes
    for avoid points)."""
    if kind == "verify":
        return "verify"
    if passed:
        return "retest"
    if k >= K:
        return "verify"
    return "search"


def _separating_plane_rounds(run: _Run, E: Hyperellipsoid, i: int) -> tuple[HPolyhedron, IrisZoRound | None]:
    """Lines 3–15, the rounds of outer iteration ``i``: returns the polytope ``P`` and the test run on exactly
    it (None if planes were added after the last test).

    ``P`` restarts from the domain (only the ellipsoid carries over between outer iterations, as in Drake);
    round ``k`` spends ``delta_k = delta_outer(i) 6 / (pi^2 k^2)`` (:func:`outer_delta`, :func:`inner_delta`).
    """
    o = run.options
    K = o.max_iterations_separating_planes
    delta_outer = outer_delta(o.delta, i, o.max_iterations)
    P = run.domain                                                                   # line 3
    kind, num_avoid_only_rounds = "search", 0
    for k in itertools.count(1):                                                     # line 4
        test = _draw_and_test(run, P, E, inner_delta(delta_outer, k))                # lines 5-8
        candidates = _plane_candidates(run, P, test, kind)                           # line 9
        A_new, b_new = _separating_planes(run, E, candidates.points)                 # lines 10-13
        last_test = _round_record(i, k, kind, test, candidates, A_new.shape[0])
        run.record(last_test, P.num_faces + A_new.shape[0])
        if A_new.shape[0] > 0:
            P, last_test = P.add_halfspaces(A_new, b_new), None                      # the tested P is gone
            num_avoid_only_rounds += int(candidates.num_particles == 0)
        if _rounds_done(run, kind, test, k, A_new.shape[0], num_avoid_only_rounds):  # line 14
            return P, last_test
        kind = _next_round_kind(kind, test.passed, k, K)                             # line 15


def _round_record(
    i: int, k: int, kind: str, test: _Test, candidates: _Candidates, num_planes: int
) -> IrisZoRound:
    """The :class:`IrisZoRound` of round ``k`` of outer iteration ``i``."""
    return IrisZoRound(
        outer_iteration=i, round=k, delta=test.delta, num_test=test.num_test, num_draw=test.num_draw,
        num_collisions=int(test.collisions.shape[0]), num_counted=test.num_counted, threshold=test.threshold,
        passed=test.passed, num_candidates=int(candidates.points.shape[0]), num_planes_added=int(num_planes),
        kind=kind, rounding=test.rounding, num_avoid=candidates.num_avoid,
    )


def _outer_stop(run: _Run, outer: OuterIteration, prev_vol: float) -> IrisZoStatus | None:
    """Lines 17–22, in Drake's order: the MVE volume grew by at most ``termination_threshold`` (absolute) or
    ``relative_termination_threshold`` (relative to ``prev_vol + 1e-6``), ``max_iterations`` outer iterations
    (``<= 0`` behaves like 1), the new centre in collision, the seed lost. None: go on."""
    o = run.options
    dv = outer.volume - prev_vol
    if dv <= o.termination_threshold:
        return IrisZoStatus.CONVERGED
    if dv / (prev_vol + 1e-6) <= o.relative_termination_threshold:
        return IrisZoStatus.CONVERGED_RELATIVE
    if outer.index + 1 >= max(1, o.max_iterations):
        return IrisZoStatus.MAX_ITERATIONS
    if not run.checks.is_free(outer.ellipsoid.center):
        logger.info("iris_zo: the new ellipsoid centre is in collision; lower epsilon or delta to avoid this")
        return IrisZoStatus.CENTER_IN_COLLISION
    if o.require_sample_point_is_contained and not outer.contains_seed:
        return IrisZoStatus.SEED_NOT_CONTAINED
    return None


def iris_zo(
    seed,
    domain: HPolyhedron,
    checker: CollisionChecker,
    *,
    options: IrisZoOptions | None = None,
    starting_ellipsoid: Hyperellipsoid | None = None,
    containment_points=None,
    avoid_points=None,
    rng: RngLike = None,
) -> IrisZoResult:
    """Grow a probabilistically collision-free polytope around ``seed`` by IRIS-ZO (Werner et al. 2024).

    Follows the control flow of Drake's ``IrisZo`` with its quirks fixed by default (module docstring; the
    pseudocode and its line-to-function table are in ``docs/algorithms/iris_zo.md``). Every particle check of
    a round is one batched ``checker.are_free`` call, and every bisection step of a round is one more.

    Parameters
    ----------
    seed : array_like, shape (dim,)
        Collision-free configuration inside ``domain``; the centre of the starting ellipsoid.
    domain : HPolyhedron
        Bounded polytope (typically the joint-limit box); its rows come first in the output.
    checker : CollisionChecker
        Anything with ``are_free(Q) -> bool[N]`` (see :mod:`gcsbridge.collision.base`).
    options : IrisZoOptions, optional
    starting_ellipsoid : Hyperellipsoid, optional
        Centred at ``seed``; default the ball of radius ``options.starting_ellipsoid_radius``.
    containment_points : array_like, shape (m, dim), optional
        Collision-free points whose convex hull contains the seed; the region will contain all of them.
    avoid_points : array_like, shape (m, dim), optional
        Configurations known to be in collision that the region must exclude (e.g. colliding configurations of
        a trajectory, for repair). Every round, those still inside the current polytope join that round's
        in-collision particles as candidates for separating planes (bisected toward the centre like particles;
        they do not enter the statistical test, whose samples stay uniform). A round that adds planes for them
        is followed by another test, so the returned polytope is tested and excludes them;
        ``result.avoid_points_inside`` counts any left inside. Rows outside the domain are ignored; a row
        within ``configuration_space_margin`` of the seed is an error.
    rng : int, Generator or None
        Randomness for hit-and-run (:func:`gcsbridge.typing.as_rng`). Same ``rng`` seed, same region.

    Returns
    -------
    IrisZoResult

    Raises
    ------
    InvalidInputError
        Wrong shapes, seed outside the domain, containment points outside the domain or not containing the
        seed, centre within the margin of a collision (without ``relax_margin``), non-finite ``avoid_points``
        or one at the seed.
    UnboundedSetError
        Unbounded domain.
    InCollisionError
        Seed or a containment point in collision.
    SolverError
        The MVE or a QP failed.

    Examples
    --------
    >>> import numpy as np
    >>> from gcsbridge.sets import HPolyhedron
    >>> class Disc:  # free outside the unit disc at (2, 0)
    ...     dim = 2
    ...     def are_free(self, Q):
    ...         return np.linalg.norm(np.asarray(Q) - [2.0, 0.0], axis=1) > 1.0
    >>> res = iris_zo([0.0, 0.0], HPolyhedron.from_box([-2, -2], [2, 2]), Disc(),
    ...               options=IrisZoOptions(max_iterations=1), rng=0)
    >>> bool(res.region.contains([0.0, 0.0])), bool(res.region.contains([1.5, 0.0])), res.certified
    (True, False, True)
    """
    clock = StageClock()
    run, E = _start(seed, domain, checker, options, starting_ellipsoid, containment_points, avoid_points, rng,
                    clock)                                           # line 1
    outers: list[OuterIteration] = []
    prev_vol = 0.0
    for i in itertools.count():                                      # line 2: outer iteration i
        P, final_round = _separating_plane_rounds(run, E, i)         # lines 3-15
        with clock("ellipsoid"):
            E = run.mve(P)                                           # line 16 (cached if P was tested)
        outers.append(OuterIteration(i, P, E, E.volume(), final_round, bool(P.contains(run.seed, tol=1e-8))))
        status = _outer_stop(run, outers[-1], prev_vol)              # lines 17-22
        if status is not None:
            break
        prev_vol = outers[-1].volume                                 # line 23
    return _result(run, outers, choose_region(outers, status, run.options), status)   # line 24


def choose_region(outers: list[OuterIteration], status: IrisZoStatus, o: IrisZoOptions) -> OuterIteration:
    """Line 24: the outer iteration whose polytope :func:`iris_zo` returns.

    gcsbridge: the best polytope found (certified first, then the largest MVE volume, then the latest) among
    those that contain the seed (when ``require_sample_point_is_contained``), leaving out the one that lost
    it. Drake (``drake_compat_return_current``): the current polytope (the previous one if the current lost
    the seed), even when its MVE shrank; with ``drake_compat_seed_check`` the seed is not checked on that
    exit.

    Raises
    ------
    SolverError
        No eligible polytope contains the seed (numerical trouble at the margin).
    """
    current = outers[-1]
    if o.drake_compat_return_current:
        if status is IrisZoStatus.SEED_NOT_CONTAINED:
            if len(outers) < 2:
                raise SolverError("iris_zo: the first polytope lost the seed (Drake would return the domain)")
            chosen = outers[-2]
        else:
            chosen = current
        if o.drake_compat_seed_check or not o.require_sample_point_is_contained or chosen.contains_seed:
            return chosen
    eligible = outers[:-1] if status is IrisZoStatus.SEED_NOT_CONTAINED else outers
    if o.require_sample_point_is_contained and not o.drake_compat_seed_check:
        eligible = [r for r in eligible if r.contains_seed]
        if not eligible:
            raise SolverError(
                "iris_zo: no polytope found contains the seed (numerical trouble at the margin?)"
            )
    if o.drake_compat_return_current:
        return eligible[-1]
    return max(eligible, key=lambda r: (r.certified, r.volume, r.index))


def _result(
    run: _Run, outers: list[OuterIteration], chosen: OuterIteration, status: IrisZoStatus
) -> IrisZoResult:
    """The :class:`IrisZoResult` and its :class:`IrisZoCertificate`; warns when the region is uncertified or
    still contains avoid points."""
    o, clock = run.options, run.clock
    seconds = clock.elapsed()
    timings = IrisZoTimings(total=seconds, **{s: clock.seconds(s) for s in _STAGES})
    num_checks = run.checks.num_checks
    cert = IrisZoCertificate(
        epsilon=o.epsilon, delta=o.delta, tau=o.tau, rounds=tuple(run.rounds), final_round=chosen.final_round,
        certified=chosen.certified, delta_spent=float(sum(r.delta for r in run.rounds)),
        num_checks=num_checks, timings=timings, ellipsoid=chosen.ellipsoid, status=status,
    )
    if not cert.certified:
        logger.warning("iris_zo: the returned region has no passed test (certificate.certified is False)")
    inside = int(np.count_nonzero(chosen.region.contains(run.avoid, tol=0.0))) if run.avoid is not None else 0
    if inside:
        logger.warning("iris_zo: the returned region still contains %d of the avoid_points", inside)
    return IrisZoResult(
        region=chosen.region, ellipsoid=chosen.ellipsoid, certificate=cert, status=status, seed=run.seed,
        num_outer_iterations=len(outers), returned_iteration=chosen.index,
        mve_volumes=tuple(r.volume for r in outers), num_checks=num_checks, seconds=seconds, options=o,
        avoid_points_inside=inside,
    )


# --------------------------------------------------------------------------------------------------- inflator
class IrisZoInflator:
    """:class:`~gcsbridge.iris.base.RegionInflator` running :func:`iris_zo` with a fixed checker and options.

    Parameters
    ----------
    checker : CollisionChecker
    options : IrisZoOptions, optional

    Picklable whenever the checker (and ``options.parameterization``) is, so it can be shipped to worker
    processes. The :class:`~gcsbridge.iris.base.InflationResult`'s ``certificate`` is the
    :class:`IrisZoCertificate`.
    """

    name = "iris_zo"

    def __init__(self, checker: CollisionChecker, options: IrisZoOptions | None = None) -> None:
        if not hasattr(checker, "are_free"):
            raise InvalidInputError(f"IrisZoInflator: checker {type(checker)!r} has no are_free(Q) method")
        self.checker = checker
        options = IrisZoOptions() if options is None else options
        self.options = check_instance(options, "IrisZoInflator: options", IrisZoOptions)

    def inflate(self, seed, domain: HPolyhedron, *, rng: RngLike = None, containment_points=None,
                avoid_points=None) -> InflationResult:
        """Run :func:`iris_zo` at ``seed`` in ``domain``; returns an
        :class:`~gcsbridge.iris.base.InflationResult`.

        ``avoid_points`` (``(m, dim)``, optional): configurations known to be in collision that the region
        must exclude (see :func:`iris_zo`).
        """
        res = iris_zo(seed, domain, self.checker, options=self.options, containment_points=containment_points,
                      avoid_points=avoid_points, rng=rng)
        return InflationResult(
            region=res.region, seed=res.seed, certificate=res.certificate, num_checks=res.num_checks,
            seconds=res.seconds, generator=self.name,
        )

    def with_relaxed_margin(self) -> "IrisZoInflator":
        """A copy with ``relax_margin=True`` (a plane that would cut off the centre goes halfway between the
        centre and the collision point instead of refusing the seed); used by
        :class:`~gcsbridge.bridging.BinaryInflationOptions` ``relax_refused_seeds``."""
        return IrisZoInflator(self.checker, dataclasses.replace(self.options, relax_margin=True))

    def __repr__(self) -> str:
        return f"IrisZoInflator(checker={type(self.checker).__name__}, epsilon={self.options.epsilon})"
