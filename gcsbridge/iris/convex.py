"""Exact IRIS for a point robot among convex obstacles (Deits & Tedrake 2015, "Computing large convex regions of
obstacle-free space through semidefinite programming").

Given convex obstacles ``O_j = {x : A_j x <= b_j}`` (C-space obstacles of a point robot), IRIS alternates

1. **SeparatingHyperplanes** (Deits & Tedrake, Alg. 2): with the current ellipsoid ``E = {x : ||A(x - c)|| <= 1}``,
   find each obstacle's closest point in the ellipsoid metric, ``x_j* = argmin_{x in O_j} ||A (x - c)||^2`` (a QP);
   visit obstacles nearest first, add the plane tangent to the scaled ellipsoid at ``x_j*``,
   ``a = normalize(A^T A (x_j* - c))``, ``beta = a^T x_j* - margin``, and drop every obstacle that plane already
   separates (``min_{x in O_l} a^T x >= beta``);
2. **InscribedEllipsoid** (Alg. 1, line 5): the maximum-volume ellipsoid inscribed in ``P = domain ∩ planes``;

until the ellipsoid volume grows by less than ``termination_threshold`` (relative). Unlike IRIS-ZO the region is
exactly free of the given obstacles (up to solver tolerances), so it serves as the exact generator for 2-D/3-D toys
and as the second generator in ablations.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from typing import Any, Mapping, Sequence

import numpy as np
import scipy.optimize

from ..errors import InCollisionError, InvalidInputError, SolverError, UnboundedSetError
from ..sets import HPolyhedron, Hyperellipsoid
from ..typing import RngLike, as_config
from .base import InflationResult

__all__ = [
    "ConvexIrisOptions",
    "ConvexIrisStatus",
    "ConvexIrisResult",
    "convex_iris",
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
        Stop when the ellipsoid volume grows by less than this fraction (Deits & Tedrake use 2e-2). Default 2e-2.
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
        SciPy ``linprog`` method of the separation LPs. Default ``"highs"``.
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
        if isinstance(self.max_iterations, bool) or not isinstance(self.max_iterations, (int, np.integer)):
            raise InvalidInputError(f"ConvexIrisOptions.max_iterations must be an int, got {self.max_iterations!r}")
        if self.max_iterations < 1:
            raise InvalidInputError(f"ConvexIrisOptions.max_iterations must be >= 1, got {self.max_iterations}")
        for name in ("termination_threshold", "configuration_space_margin", "starting_ellipsoid_radius"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise InvalidInputError(f"ConvexIrisOptions.{name} must be a finite number >= 0, got {v!r}")
        if self.starting_ellipsoid_radius <= 0:
            raise InvalidInputError("ConvexIrisOptions.starting_ellipsoid_radius must be > 0")
        for name in ("solver", "qp_solver", "lp_solver"):
            if not isinstance(getattr(self, name), str):
                raise InvalidInputError(f"ConvexIrisOptions.{name} must be a string")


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


class _ClosestPoint:
    """The DPP-parametrized QP ``min ||A_E x - d||^2  s.t.  A_O x <= b_O`` (``d = A_E c``) for one obstacle."""

    def __init__(self, obstacle: HPolyhedron, solver: str, solver_options: Mapping[str, Any] | None) -> None:
        import cvxpy as cp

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

    def solve(self, E: Hyperellipsoid) -> tuple[np.ndarray, float]:
        """Closest point of the obstacle to ``E``'s centre in ``E``'s metric, through
        :func:`gcsbridge._lp.solve_cvxpy` (its fallback chain; warnings logged at DEBUG on ``"gcsbridge.solvers"``).

        Raises
        ------
        SolverFailedError
            No solver of the chain gave a definite answer (a subclass of :class:`SolverError`).
        """
        from .._lp import solve_cvxpy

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


def _separated(obstacle: HPolyhedron, a: np.ndarray, beta: float, solver: str) -> tuple[bool, int]:
    """Whether ``min_{x in obstacle} a^T x >= beta`` (bounding-box shortcut, then one LP). Returns (sep, #LPs)."""
    lo, hi = obstacle.bounding_box()
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    if float(a @ mid - np.abs(a) @ half) >= beta:
        return True, 0
    n = obstacle.ambient_dimension
    res = scipy.optimize.linprog(a, A_ub=obstacle.A, b_ub=obstacle.b, bounds=[(None, None)] * n, method=solver)
    if res.status == 2:
        return True, 1
    if res.status != 0:
        raise SolverError(f"convex_iris: separation LP failed with status {res.status}: {res.message}")
    return bool(res.fun >= beta - 1e-9), 1


def separating_hyperplanes(
    ellipsoid: Hyperellipsoid,
    obstacles: Sequence[HPolyhedron],
    qps: Sequence[_ClosestPoint],
    *,
    margin: float,
    lp_solver: str,
) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Deits & Tedrake (2015), Alg. 2: planes separating the ellipsoid's centre from every obstacle, nearest first.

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
            sep, k = _separated(obstacles[m], a, beta, lp_solver)
            num_lps += k
            separated[m] = sep
    return np.asarray(rows).reshape(-1, n), np.asarray(offs, float), len(qps), num_lps


def convex_iris(
    seed,
    domain: HPolyhedron,
    obstacles: Sequence[HPolyhedron],
    *,
    options: ConvexIrisOptions | None = None,
    starting_ellipsoid: Hyperellipsoid | None = None,
) -> ConvexIrisResult:
    """IRIS of Deits & Tedrake (2015), Alg. 1: a large polytope in ``domain`` free of the convex ``obstacles``.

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
    o = options if options is not None else ConvexIrisOptions()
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
        E = Hyperellipsoid.from_ball(seed, o.starting_ellipsoid_radius)
    else:
        if not isinstance(starting_ellipsoid, Hyperellipsoid) or starting_ellipsoid.ambient_dimension != n:
            raise InvalidInputError(f"convex_iris: starting_ellipsoid must be a Hyperellipsoid of dimension {n}")
        E = starting_ellipsoid
    qps = [_ClosestPoint(O, o.qp_solver, o.qp_solver_options) for O in obstacles]
    num_qps = num_lps = 0
    prev_P: HPolyhedron | None = None
    prev_E: Hyperellipsoid | None = None
    volumes: list[float] = []
    status = ConvexIrisStatus.MAX_ITERATIONS
    it = 0
    P = domain
    while it < o.max_iterations:
        A_new, b_new, nq, nl = separating_hyperplanes(
            E, obstacles, qps, margin=o.configuration_space_margin, lp_solver=o.lp_solver
        )
        num_qps += nq
        num_lps += nl
        P = domain.add_halfspaces(A_new, b_new) if A_new.shape[0] else domain
        it += 1
        if o.require_sample_point_is_contained and prev_P is not None and not P.contains(seed, tol=1e-8):
            P, E = prev_P, prev_E
            status = ConvexIrisStatus.SEED_NOT_CONTAINED
            break
        E_new = P.max_volume_inscribed_ellipsoid(solver=o.solver, solver_options=o.solver_options)
        lv_new = E_new.log_volume()
        volumes.append(math.exp(lv_new))
        grew = math.inf if prev_E is None else math.expm1(lv_new - prev_E.log_volume())
        prev_P, prev_E, E = P, E_new, E_new
        if grew < o.termination_threshold:
            status = ConvexIrisStatus.CONVERGED
            break
    return ConvexIrisResult(
        region=P, ellipsoid=E, status=status, seed=seed, num_iterations=it, num_qps=num_qps, num_lps=num_lps,
        volumes=tuple(volumes), seconds=time.perf_counter() - t0,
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
                raise InvalidInputError(f"ConvexObstacleIris: obstacle {j} is not an HPolyhedron ({type(O)!r})")
        self.options = options if options is not None else ConvexIrisOptions()

    @classmethod
    def from_checker(cls, checker, options: ConvexIrisOptions | None = None) -> "ConvexObstacleIris":
        """Build from a toy world exposing ``obstacle_polytopes(inflate=True)`` (e.g. ``PointWorld``).

        For a ball robot the faces are pushed out by its radius (a convex outer bound of the rounded C-obstacle,
        so the regions stay free). Raises :class:`InvalidInputError` if the world has non-polytope obstacles.
        """
        get = getattr(checker, "obstacle_polytopes", None)
        if get is None:
            raise InvalidInputError(f"ConvexObstacleIris.from_checker: {type(checker)!r} has no obstacle_polytopes()")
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
