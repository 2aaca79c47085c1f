"""Exact IRIS for a point robot among convex obstacles (Deits & Tedrake 2015, "Computing large convex regions
of obstacle-free space through semidefinite programming").

Given convex obstacles ``O_j = {x : A_j x <= b_j}`` (C-space obstacles of a point robot), IRIS alternates

1. **SeparatingHyperplanes** (Deits & Tedrake, Alg. 2; :func:`separating_hyperplanes`): with the current
   ellipsoid ``E = {x : ||A(x - c)|| <= 1}``, find each obstacle's closest point in the ellipsoid metric,
   ``x_j* = argmin_{x in O_j} ||A (x - c)||^2`` (a QP, :class:`ClosestPointQP`); visit obstacles nearest
   first, add the plane tangent to the scaled ellipsoid at ``x_j*``, ``a = normalize(A^T A (x_j* - c))``,
   ``beta = a^T x_j* - margin``, and drop every obstacle that plane already separates
   (``min_{x in O_l} a^T x >= beta``, :func:`is_separated`);
2. **InscribedEllipsoid** (Alg. 1): the maximum-volume ellipsoid inscribed in ``P = domain ∩ planes``;

until the ellipsoid volume grows by less than ``termination_threshold`` (relative). Unlike IRIS-ZO the region
is exactly free of the given obstacles (up to solver tolerances), so it serves as the exact generator for
2-D/3-D toys and as the second generator in ablations (``docs/algorithms/iris_zo.md``, "Exact IRIS among
convex obstacles").
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from .._lp import solve_cvxpy, solve_lp
from .._validation import check_instance, check_options_fields
from ..errors import InCollisionError, InvalidInputError, SolverError, UnboundedSetError
from ..sets import HPolyhedron, Hyperellipsoid
from ..typing import RngLike, as_config
from .base import InflationResult

if TYPE_CHECKING:  # pragma: no cover
    from ..collision.base import CollisionChecker

__all__ = [
    "ConvexIrisOptions",
    "ConvexIrisStatus",
    "ConvexIrisResult",
    "convex_iris",
    "separating_hyperplanes",
    "ClosestPointQP",
    "is_separated",
    "ConvexObstacleIris",
]


@dataclasses.dataclass(frozen=True, kw_only=True)
class ConvexIrisOptions:
    """Options of :func:`convex_iris` (names follow Drake's ``IrisOptions`` where the concept is the same).

    Attributes
    ----------
    max_iterations : int
        Outer iterations (planes <-> ellipsoid), ``>= 1``. Default 100.
    termination_threshold : float
        Stop when the ellipsoid volume grows by less than this fraction (Deits & Tedrake use 2e-2). Default
        2e-2.
    require_sample_point_is_contained : bool
        If a new polytope loses the seed, return the previous one. Default True.
    configuration_space_margin : float
        Planes retreat this far (configuration units) from the obstacles. Default 0.0.
    starting_ellipsoid_radius : float
        Radius of the initial ball around the seed. Default 0.01.
    solver, solver_options :
        CVXPY solver of the maximum-volume inscribed ellipsoid. Default ``"CLARABEL"``.
    qp_solver, qp_solver_options :
        CVXPY solver of the closest-point QPs. Default ``"CLARABEL"``.
    lp_solver : str
        First solver of :func:`gcsbridge._lp.solve_lp` for the separation LPs and the boundedness check of the
        domain (``"highs"``: HiGHS through highspy; a SciPy ``linprog`` method or a CVXPY solver name).
        Default ``"highs"``.
    """

    max_iterations: int = 100
    termination_threshold: float = 2e-2
    require_sample_point_is_contained: bool = True
    configuration_space_margin: float = 0.0
    starting_ellipsoid_radius: float = 0.01
    solver: str = "CLARABEL"
    solver_options: Mapping[str, Any] | None = None
    qp_solver: str = "CLARABEL"
    qp_solver_options: Mapping[str, Any] | None = None
    lp_solver: str = "highs"

    def __post_init__(self) -> None:
        check_options_fields(
            self,
            max_iterations=dict(kind=int, min_val=1),
            termination_threshold=dict(min_val=0.0),
            configuration_space_margin=dict(min_val=0.0),
            starting_ellipsoid_radius=dict(min_val=0.0, include_min=False),
        )
        for name in ("solver", "qp_solver", "lp_solver"):
            check_instance(getattr(self, name), f"ConvexIrisOptions.{name}", str)
        for name in ("solver_options", "qp_solver_options"):
            check_instance(getattr(self, name), f"ConvexIrisOptions.{name}", Mapping, optional=True)


class ConvexIrisStatus(enum.Enum):
    """Why :func:`convex_iris` stopped."""

    CONVERGED = "converged"
    MAX_ITERATIONS = "max_iterations"
    SEED_NOT_CONTAINED = "seed_not_contained"


@dataclasses.dataclass(frozen=True)
class ConvexIrisResult:
    """Output of :func:`convex_iris`: the region (domain rows first), its MVE, status and counters."""

    region: HPolyhedron
    ellipsoid: Hyperellipsoid
    status: ConvexIrisStatus
    seed: np.ndarray
    num_iterations: int
    num_qps: int
    num_lps: int
    volumes: tuple
    seconds: float


class ClosestPointQP:
    """The closest point of one obstacle to an ellipsoid's centre, in the ellipsoid's metric (Deits & Tedrake,
    Alg. 2): the DPP-parametrized QP ``min ||A_E x - d||^2  s.t.  A_O x <= b_O`` (``d = A_E c``),
    built once per obstacle and re-solved for every ellipsoid.

    Parameters
    ----------
    obstacle : HPolyhedron
    solver, solver_options
        CVXPY solver of the QP (through :func:`gcsbridge._lp.solve_cvxpy` and its fallback chain).
    """

    def __init__(self, obstacle: HPolyhedron, solver: str, solver_options: Mapping[str, Any] | None) -> None:
        import cvxpy as cp  # lazy: CVXPY loads in about a second, and gcsbridge.iris is imported everywhere

        n = obstacle.ambient_dimension
        self._x = cp.Variable(n)
        self._AE = cp.Parameter((n, n))
        self._d = cp.Parameter(n)
        self._prob = cp.Problem(
            cp.Minimize(cp.sum_squares(self._AE @ self._x - self._d)), [obstacle.A @ self._x <= obstacle.b]
        )
        self._solver = solver
        self._opts = dict(solver_options or {})
        self._shape = tuple(obstacle.A.shape)

    def solve(self, E: Hyperellipsoid) -> tuple[np.ndarray | None, float]:
        """Closest point of the obstacle to ``E``'s centre in ``E``'s metric and its distance
        ``||A (x - c)||`` (``(None, inf)`` for an empty obstacle), through :func:`gcsbridge._lp.solve_cvxpy`
        (its fallback chain; warnings logged at DEBUG on ``"gcsbridge.solvers"``).

        Raises
        ------
        SolverFailedError
            No solver of the chain gave a definite answer (a subclass of :class:`SolverError`).
        """
        A = E.A
        if A.shape[0] != A.shape[1]:  # reduce a tall A to a square factor of the same metric
            A = np.linalg.cholesky(E.metric).T
        self._AE.value = A
        self._d.value = A @ E.center
        sol = solve_cvxpy(self._prob, solver=self._solver, solver_options=self._opts,
                          what="convex_iris: closest-point QP", shape=self._shape)
        if sol.status == "infeasible":
            return None, math.inf  # an empty obstacle never collides
        if sol.status not in ("optimal", "optimal_inaccurate") or self._x.value is None:
            raise SolverError(f"convex_iris: closest-point QP returned status {sol.status} ({sol.solver})")
        x = np.asarray(self._x.value, float)
        return x, float(np.linalg.norm(A @ (x - E.center)))


def is_separated(
    obstacle: HPolyhedron, a: np.ndarray, beta: float, solver: str = "highs"
) -> tuple[bool, int]:
    """Whether the plane ``a^T x <= beta`` already separates ``obstacle``:
    ``min_{x in obstacle} a^T x >= beta`` (Deits & Tedrake, Alg. 2). A bounding-box shortcut first,
    then one LP through :func:`gcsbridge._lp.solve_lp` (``solver`` first, then its fallback chain).

    Returns
    -------
    separated : bool
        An empty obstacle is separated, one unbounded below along ``a`` is not.
    num_lps : int
        LPs solved (0 or 1).
    """
    lo, hi = obstacle.bounding_box()
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    if float(a @ mid - np.abs(a) @ half) >= beta:
        return True, 0
    sol = solve_lp(a, obstacle.A, obstacle.b, solver=solver, what="convex_iris: separation LP")
    if sol.status == "infeasible":
        return True, 1
    if sol.status == "unbounded":
        return False, 1
    return bool(sol.fun >= beta - 1e-9), 1


def separating_hyperplanes(
    ellipsoid: Hyperellipsoid,
    obstacles: Sequence[HPolyhedron],
    qps: Sequence[ClosestPointQP],
    *,
    margin: float,
    lp_solver: str,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Deits & Tedrake (2015), Alg. 2: planes separating the ellipsoid's centre from every obstacle, nearest
    first.

    Every obstacle's closest point (:meth:`ClosestPointQP.solve`); then, nearest obstacle first, the plane
    tangent to the scaled ellipsoid there, ``a = normalize(A^T A (x* - c))``, ``beta = a^T x* - margin``; an
    obstacle that an earlier plane already separates (:func:`is_separated`) gets no plane.

    Returns ``(A_new, b_new, num_qps, num_lps)``. Raises :class:`InCollisionError` if the centre is inside an
    obstacle.
    """
    c = ellipsoid.center
    n = ellipsoid.ambient_dimension
    closest: list[np.ndarray | None] = []
    dists = np.empty(len(obstacles))
    for j, qp in enumerate(qps):
        x, d = qp.solve(ellipsoid)
        closest.append(x)
        dists[j] = d
    if np.any(dists <= 1e-9):
        j = int(np.argmin(dists))
        raise InCollisionError(f"convex_iris: the point {c.tolist()} is inside obstacle {j}")
    separated = ~np.isfinite(dists)
    rows, offs = [], []
    num_lps = 0
    M = ellipsoid.metric
    for j in np.argsort(dists, kind="stable"):
        if separated[j]:
            continue
        x = closest[j]
        g = M @ (x - c)
        a = g / np.linalg.norm(g)
        beta = float(a @ x) - margin
        rows.append(a)
        offs.append(beta)
        separated[j] = True
        for m in np.flatnonzero(~separated):
            if float(a @ closest[m]) < beta:  # a point of O_m on the kept side: not separated
                continue
            sep, k = is_separated(obstacles[m], a, beta, lp_solver)
            num_lps += k
            separated[m] = sep
    return np.asarray(rows).reshape(-1, n), np.asarray(offs, float), len(qps), num_lps


def _check_inputs(seed, domain, obstacles, o: ConvexIrisOptions, starting_ellipsoid):
    """Returns ``(seed, obstacles as a list, starting ellipsoid)``; raises on a bad domain, a seed outside it
    or inside an obstacle, or a starting ellipsoid of the wrong type or dimension."""
    if not isinstance(domain, HPolyhedron):
        raise InvalidInputError(f"convex_iris: domain must be an HPolyhedron, got {type(domain)!r}")
    n = domain.ambient_dimension
    seed = as_config(seed, dim=n, name="seed")
    obstacles = list(obstacles)
    for j, O in enumerate(obstacles):
        if not isinstance(O, HPolyhedron) or O.ambient_dimension != n:
            raise InvalidInputError(f"convex_iris: obstacle {j} must be an HPolyhedron of dimension {n}")
    if not domain.is_bounded(solver=o.lp_solver):
        raise UnboundedSetError("convex_iris: the domain must be bounded")
    if not domain.contains(seed, tol=1e-9):
        raise InvalidInputError(f"convex_iris: the seed {seed.tolist()} is outside the domain")
    for j, O in enumerate(obstacles):
        if O.contains(seed, tol=0.0):
            raise InCollisionError(f"convex_iris: the seed {seed.tolist()} is inside obstacle {j}")
    if starting_ellipsoid is None:
        return seed, obstacles, Hyperellipsoid.from_ball(seed, o.starting_ellipsoid_radius)
    if not isinstance(starting_ellipsoid, Hyperellipsoid) or starting_ellipsoid.ambient_dimension != n:
        raise InvalidInputError(f"convex_iris: starting_ellipsoid must be a Hyperellipsoid of dimension {n}")
    return seed, obstacles, starting_ellipsoid


def _volume_growth(previous: Hyperellipsoid | None, new: Hyperellipsoid) -> float:
    """Relative growth ``vol(new) / vol(previous) - 1`` of the ellipsoid volume (``inf`` on the first
    iteration), computed from log-volumes (the stop test of Deits & Tedrake, Alg. 1)."""
    return math.inf if previous is None else math.expm1(new.log_volume() - previous.log_volume())


def convex_iris(
    seed,
    domain: HPolyhedron,
    obstacles: Sequence[HPolyhedron],
    *,
    options: ConvexIrisOptions | None = None,
    starting_ellipsoid: Hyperellipsoid | None = None,
) -> ConvexIrisResult:
    """IRIS of Deits & Tedrake (2015), Alg. 1: a large polytope in ``domain`` free of the convex
    ``obstacles``.

    Parameters
    ----------
    seed : array_like, shape (dim,)
        A point inside ``domain`` and outside every obstacle.
    domain : HPolyhedron
        Bounded; its rows come first in the output.
    obstacles : sequence of HPolyhedron
        Convex C-space obstacles (point robot).
    options : ConvexIrisOptions, optional
    starting_ellipsoid : Hyperellipsoid, optional
        Default: the ball of radius ``options.starting_ellipsoid_radius`` at the seed.

    Returns
    -------
    ConvexIrisResult

    Examples
    --------
    >>> from gcsbridge.sets import HPolyhedron
    >>> box = HPolyhedron.from_box([0.5, -0.5], [1.0, 0.5])
    >>> res = convex_iris([0.0, 0.0], HPolyhedron.from_box([-1, -1], [1, 1]), [box])
    >>> bool(res.region.contains([0.45, 0.0])), bool(res.region.contains([0.55, 0.0]))
    (True, False)
    """
    t0 = time.perf_counter()
    o = check_instance(ConvexIrisOptions() if options is None else options, "convex_iris: options",
                       ConvexIrisOptions)
    seed, obstacles, E = _check_inputs(seed, domain, obstacles, o, starting_ellipsoid)
    qps = [ClosestPointQP(O, o.qp_solver, o.qp_solver_options) for O in obstacles]
    num_qps = num_lps = 0
    prev_P: HPolyhedron | None = None
    prev_E: Hyperellipsoid | None = None
    volumes: list[float] = []
    status = ConvexIrisStatus.MAX_ITERATIONS
    P = domain
    for num_iterations in range(1, o.max_iterations + 1):
        A_new, b_new, nq, nl = separating_hyperplanes(                            # SeparatingHyperplanes
            E, obstacles, qps, margin=o.configuration_space_margin, lp_solver=o.lp_solver
        )
        num_qps, num_lps = num_qps + nq, num_lps + nl
        P = domain.add_halfspaces(A_new, b_new) if A_new.shape[0] else domain
        if o.require_sample_point_is_contained and prev_P is not None and not P.contains(seed, tol=1e-8):
            P, E = prev_P, prev_E
            status = ConvexIrisStatus.SEED_NOT_CONTAINED
            break
        E_new = P.max_volume_inscribed_ellipsoid(solver=o.solver, solver_options=o.solver_options)
        volumes.append(math.exp(E_new.log_volume()))                              # InscribedEllipsoid
        growth = _volume_growth(prev_E, E_new)
        prev_P, prev_E, E = P, E_new, E_new
        if growth < o.termination_threshold:
            status = ConvexIrisStatus.CONVERGED
            break
    return ConvexIrisResult(
        region=P, ellipsoid=E, status=status, seed=seed, num_iterations=num_iterations, num_qps=num_qps,
        num_lps=num_lps, volumes=tuple(volumes), seconds=time.perf_counter() - t0,
    )


class ConvexObstacleIris:
    """:class:`~gcsbridge.iris.base.RegionInflator` running :func:`convex_iris` among fixed convex obstacles.

    Parameters
    ----------
    obstacles : sequence of HPolyhedron
        C-space obstacles of a point robot (for a ball robot pass them inflated by its radius, e.g.
        ``PointWorld.obstacle_polytopes(inflate=True)``; see :meth:`from_checker`).
    options : ConvexIrisOptions, optional

    Picklable (the CVXPY problems are rebuilt in each process).
    """

    name = "convex"

    def __init__(self, obstacles: Sequence[HPolyhedron], options: ConvexIrisOptions | None = None) -> None:
        self.obstacles = tuple(obstacles)
        for j, O in enumerate(self.obstacles):
            if not isinstance(O, HPolyhedron):
                raise InvalidInputError(
                    f"ConvexObstacleIris: obstacle {j} is not an HPolyhedron ({type(O)!r})"
                )
        options = ConvexIrisOptions() if options is None else options
        self.options = check_instance(options, "ConvexObstacleIris: options", ConvexIrisOptions)

    @classmethod
    def from_checker(
        cls, checker: CollisionChecker, options: ConvexIrisOptions | None = None
    ) -> "ConvexObstacleIris":
        """Build from a toy world exposing ``obstacle_polytopes(inflate=True)`` (e.g. ``PointWorld``).

        For a ball robot the faces are pushed out by its radius (a convex outer bound of the rounded
        C-obstacle, so the regions stay free). Raises :class:`InvalidInputError` if the world has non-polytope
        obstacles.
        """
        get = getattr(checker, "obstacle_polytopes", None)
        if get is None:
            raise InvalidInputError(
                f"ConvexObstacleIris.from_checker: {type(checker)!r} has no obstacle_polytopes()"
            )
        try:
            polys = list(get(inflate=True))
        except TypeError:
            polys = list(get())
        n_all = len(getattr(checker, "obstacles", polys))
        if len(polys) != n_all:
            raise InvalidInputError(
                f"ConvexObstacleIris.from_checker: only {len(polys)} of {n_all} obstacles are polytopes; "
                "the exact convex IRIS needs every obstacle as an HPolyhedron"
            )
        return cls(polys, options)

    def inflate(self, seed, domain: HPolyhedron, *, rng: RngLike = None) -> InflationResult:
        """Grow a region around ``seed`` (``rng`` is unused: the algorithm is deterministic)."""
        res = convex_iris(seed, domain, self.obstacles, options=self.options)
        return InflationResult(
            region=res.region, seed=res.seed, certificate=res, num_checks=0, seconds=res.seconds,
            generator=self.name,
        )

    def __repr__(self) -> str:
        return f"ConvexObstacleIris(obstacles={len(self.obstacles)})"
