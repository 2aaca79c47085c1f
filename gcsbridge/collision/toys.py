"""Toy collision worlds with exact answers: point / ball robots among convex obstacles, and a planar arm.

Two checkers, both :class:`~gcsbridge.collision.base.BatchCollisionChecker` subclasses (batched numpy, no loop
over configurations; the only Python loop runs over obstacles):

* :class:`PointWorld` -- the configuration *is* the robot's position in ``R^dim`` (any ``dim``); the robot is
  a ball of radius ``robot_radius >= 0`` (a point when 0). A configuration ``q`` is in collision iff
  ``dist(q, O) <= robot_radius`` for some obstacle ``O`` (touching counts as collision). Obstacles are
  :class:`Ball`, :class:`Box` (axis-aligned or rotated, any ``dim``) or convex
  :class:`~gcsbridge.sets.HPolyhedron`. Distances are exact: closed form for balls and boxes,
  vertex/edge/facet enumeration for bounded polytopes in 1-D/2-D/3-D, and a documented QP fallback (CVXPY +
  Clarabel, one small QP per *ambiguous* configuration) for polytopes in more than three dimensions.
* :class:`PlanarArm` -- a 2- or 3-link planar serial arm with its base at the origin; joint ``i`` rotates link
  ``i`` relative to link ``i - 1`` (so link ``i`` points along the angle ``q_0 + ... + q_i``). Links are
  segments (optionally thickened to capsules of radius ``link_radius``). Obstacles are discs (:class:`Ball` in
  2-D), :class:`Box` in 2-D and convex polygons (2-D :class:`~gcsbridge.sets.HPolyhedron`, bounded).
  Segment--disc distance, segment--polygon intersection (Liang--Barsky clipping against every half-plane) and
  segment--polygon distance are exact and vectorized over configurations. Self-collision is not modelled. The
  C-space obstacles are non-convex: a teaching example for IRIS-ZO on a world whose free space no
  convex-obstacle method describes.
"""

from __future__ import annotations

import dataclasses
from typing import Sequence, Union

import numpy as np

from .._validation import check_scalar
from ..errors import EmptySetError, InvalidInputError, SolverError, UnboundedSetError
from ..sets import HPolyhedron
from ..typing import as_config, as_configs
from .base import BatchCollisionChecker

__all__ = ["Ball", "Box", "PointWorld", "PlanarArm", "point_segment_distance", "polytope_vertices"]


# ------------------------------------------------------------------------------------------------------------
# Obstacle types
# ------------------------------------------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Ball:
    """The closed Euclidean ball ``{x : ||x - center|| <= radius}`` in ``R^dim``.

    Parameters
    ----------
    center : array_like, shape (dim,)
        Centre (world units, e.g. m).
    radius : float
        Radius, ``> 0``.
    """

    center: np.ndarray
    radius: float

    def __post_init__(self) -> None:
        c = as_config(self.center, name="Ball.center").copy()
        c.setflags(write=False)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "radius",
                           check_scalar(self.radius, "Ball.radius", min_val=0, include_min=False))

    @property
    def dim(self) -> int:
        """Ambient dimension."""
        return int(self.center.shape[0])

    def distance(self, Q) -> np.ndarray:
        """Exact Euclidean distance ``max(||q - c|| - r, 0)`` from each row of ``Q`` (shape ``(n, dim)``)."""
        Q = as_configs(Q, dim=self.dim, name="Q")
        return np.maximum(np.linalg.norm(Q - self.center, axis=1) - self.radius, 0.0)

    def contains(self, Q) -> np.ndarray:
        """``bool[n]``: rows of ``Q`` inside the closed ball."""
        Q = as_configs(Q, dim=self.dim, name="Q")
        return np.linalg.norm(Q - self.center, axis=1) <= self.radius


@dataclasses.dataclass(frozen=True)
class Box:
    """A (possibly rotated) box ``{c + R u : |u_i| <= h_i}`` in ``R^dim``.

    Parameters
    ----------
    center : array_like, shape (dim,)
        Centre ``c``.
    half_extents : array_like, shape (dim,)
        Half side lengths ``h`` along the box's own axes, all ``> 0``.
    rotation : array_like, shape (dim, dim), optional
        Orthogonal matrix ``R`` whose columns are the box axes in world coordinates (default: identity,
        axis-aligned). Checked to be orthogonal to 1e-6 (then re-orthogonalized).
    """

    center: np.ndarray
    half_extents: np.ndarray
    rotation: np.ndarray | None = None

    def __post_init__(self) -> None:
        c = as_config(self.center, name="Box.center").copy()
        n = c.shape[0]
        h = as_config(self.half_extents, dim=n, name="Box.half_extents").copy()
        if np.any(h <= 0):
            raise InvalidInputError(f"Box.half_extents must be positive, got {h.tolist()}")
        if self.rotation is None:
            R = np.eye(n)
        else:
            R = np.array(self.rotation, dtype=float)
            if R.shape != (n, n) or not np.all(np.isfinite(R)):
                raise InvalidInputError(f"Box.rotation must be a finite ({n}, {n}) matrix, got shape "
                                        f"{R.shape}")
            if not np.allclose(R.T @ R, np.eye(n), atol=1e-6):
                raise InvalidInputError("Box.rotation must be orthogonal (R^T R = I to 1e-6)")
            u, _, vt = np.linalg.svd(R)
            R = u @ vt
        for arr in (c, h, R):
            arr.setflags(write=False)
        object.__setattr__(self, "center", c)
        object.__setattr__(self, "half_extents", h)
        object.__setattr__(self, "rotation", R)

    @classmethod
    def from_angle(cls, center, half_extents, angle: float) -> "Box":
        """A 2-D box rotated counter-clockwise by ``angle`` (rad) about its centre."""
        c, s = np.cos(angle), np.sin(angle)
        return cls(center, half_extents, np.array([[c, -s], [s, c]]))

    @classmethod
    def from_bounds(cls, lower, upper) -> "Box":
        """The axis-aligned box ``lower <= x <= upper``."""
        lower = as_config(lower, name="lower")
        upper = as_config(upper, dim=lower.shape[0], name="upper")
        return cls((lower + upper) / 2.0, (upper - lower) / 2.0)

    @property
    def dim(self) -> int:
        """Ambient dimension."""
        return int(self.center.shape[0])

    def local(self, Q) -> np.ndarray:
        """Coordinates ``u = R^T (q - c)`` of the rows of ``Q`` in the box frame, shape ``(n, dim)``."""
        return (np.asarray(Q, dtype=float) - self.center) @ self.rotation

    def distance(self, Q) -> np.ndarray:
        """Exact Euclidean distance ``|| max(|u| - h, 0) ||`` (``u`` the local coordinates); 0 inside."""
        Q = as_configs(Q, dim=self.dim, name="Q")
        return np.linalg.norm(np.maximum(np.abs(self.local(Q)) - self.half_extents, 0.0), axis=1)

    def contains(self, Q) -> np.ndarray:
        """``bool[n]``: rows of ``Q`` inside the closed box."""
        Q = as_configs(Q, dim=self.dim, name="Q")
        return np.all(np.abs(self.local(Q)) <= self.half_extents, axis=1)

    def to_hpolyhedron(self) -> HPolyhedron:
        """The box as ``{x : A x <= b}`` with ``A = [R^T; -R^T]``, ``b = [h + R^T c; h - R^T c]``."""
        Rt = self.rotation.T
        rc = Rt @ self.center
        return HPolyhedron(np.vstack([Rt, -Rt]),
                           np.concatenate([self.half_extents + rc, self.half_extents - rc]))

    def vertices(self) -> np.ndarray:
        """The ``2^dim`` corners, shape ``(2^dim, dim)`` (in counter-clockwise order when ``dim == 2``)."""
        n = self.dim
        if n == 2:
            signs = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
        else:
            signs = np.array(np.meshgrid(*([[-1.0, 1.0]] * n), indexing="ij")).reshape(n, -1).T
        return self.center + (signs * self.half_extents) @ self.rotation.T


ToyObstacle = Union[HPolyhedron, Ball, Box]


# ------------------------------------------------------------------------------------------------------------
# Geometry helpers (vectorized)
# ------------------------------------------------------------------------------------------------------------
def point_segment_distance(P, A, B) -> np.ndarray:
    """Exact distances between points and segments, broadcast over leading axes.

    Parameters
    ----------
    P, A, B : array_like, shape (..., d)
        Points ``p`` and segment end points ``a``, ``b`` (broadcast together).

    Returns
    -------
    numpy.ndarray, shape (...)
        ``min_{t in [0, 1]} ||p - (a + t (b - a))||``.
    """
    P, A, B = (np.asarray(x, dtype=float) for x in (P, A, B))
    D = B - A
    dd = np.sum(D * D, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(dd > 0, np.sum((P - A) * D, axis=-1) / np.where(dd > 0, dd, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    return np.linalg.norm(P - (A + t[..., None] * D), axis=-1)


def polytope_vertices(P: HPolyhedron) -> np.ndarray:
    """Vertices of a bounded, full-dimensional polytope (``scipy.spatial.HalfspaceIntersection``),
    deduplicated.

    In 2-D they are returned in counter-clockwise order.

    Raises
    ------
    EmptySetError, UnboundedSetError
        If ``P`` is empty / has no interior, or is unbounded.
    """
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    center, radius = P.chebyshev_center()
    if radius <= 1e-12:
        raise EmptySetError("polytope_vertices: the polytope has no interior")
    if not P.is_bounded():
        raise UnboundedSetError("polytope_vertices: the polytope is unbounded")
    n = P.ambient_dimension
    if n == 1:
        a, b = P.A[:, 0], P.b
        hi = np.min(b[a > 0] / a[a > 0])
        lo = np.max(b[a < 0] / a[a < 0])
        return np.array([[lo], [hi]])
    hs = HalfspaceIntersection(np.hstack([P.A, -P.b[:, None]]), center)
    V = hs.intersections
    hull = ConvexHull(V)
    V = V[hull.vertices]  # 2-D: counter-clockwise
    return V


# ------------------------------------------------------------------------------------------------------------
# Exact point-to-polytope distance
# ------------------------------------------------------------------------------------------------------------
class _PolytopeDistance:
    """Exact distance from points to one convex polytope ``{x : A x <= b}``.

    * any dimension, inside test: ``A q <= b`` (tol 0) gives distance 0;
    * 1-D: the interval end points; 2-D: min over the polygon's edges of the point--segment distance;
      3-D: min over the hull triangles of (edge distances, and the plane distance where the projection falls
      inside the triangle); every candidate is the distance to a point of the polytope and the closest point
      is on a face, an edge or a vertex, so the minimum is exact;
    * more than 3-D, or an unbounded polytope: the Euclidean projection QP ``min ||x - q||^2 s.t. A x <= b``
      in CVXPY with an explicit solver (Clarabel by default), one per point not decided by the half-space
      lower bound ``max_i (a_i q - b_i) / ||a_i||``.
    """

    def __init__(self, P: HPolyhedron, *, solver: str = "CLARABEL") -> None:
        self.P = P
        self.solver = solver
        n = P.ambient_dimension
        self.norms = np.linalg.norm(P.A, axis=1)
        if np.any(self.norms == 0):
            keep = self.norms > 0
            if np.any(P.b[~keep] < 0):
                raise EmptySetError("PointWorld: an obstacle polytope is empty (a row 0 . x <= b with b < 0)")
            self.A, self.b, self.norms = P.A[keep], P.b[keep], self.norms[keep]
        else:
            self.A, self.b = P.A, P.b
        self.mode = "qp"
        if P.is_empty():
            raise EmptySetError("PointWorld: an obstacle polytope is empty")
        if n <= 3 and P.is_bounded():
            V = polytope_vertices(P)
            if n == 1:
                self.mode = "interval"
                self.lo, self.hi = float(V.min()), float(V.max())
            elif n == 2:
                self.mode = "polygon"
                self.V0 = V
                self.V1 = np.roll(V, -1, axis=0)
            else:
                from scipy.spatial import ConvexHull

                hull = ConvexHull(V)
                T = V[hull.simplices]  # (t, 3, 3)
                self.mode = "mesh"
                self.T = T
                edges = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]], axis=0)
                self.E0, self.E1 = edges[:, 0], edges[:, 1]

    def inside(self, Q: np.ndarray) -> np.ndarray:
        return np.all(Q @ self.A.T <= self.b, axis=1)

    def lower_bound(self, Q: np.ndarray) -> np.ndarray:
        """``max(0, max_i (a_i q - b_i)/||a_i||)``: a lower bound on the distance (exact for one face)."""
        return np.maximum(np.max((Q @ self.A.T - self.b) / self.norms, axis=1), 0.0)

    def distance(self, Q: np.ndarray) -> np.ndarray:
        d = np.zeros(Q.shape[0])
        out = ~self.inside(Q)
        if not np.any(out):
            return d
        Qo = Q[out]
        if self.mode == "interval":
            d[out] = np.maximum(np.maximum(self.lo - Qo[:, 0], Qo[:, 0] - self.hi), 0.0)
        elif self.mode == "polygon":
            d[out] = point_segment_distance(Qo[:, None, :], self.V0[None], self.V1[None]).min(axis=1)
        elif self.mode == "mesh":
            d[out] = self._mesh_distance(Qo)
        else:
            d[out] = self._qp_distance(Qo)
        return d

    def _mesh_distance(self, Q: np.ndarray) -> np.ndarray:
        dist = point_segment_distance(Q[:, None, :], self.E0[None], self.E1[None]).min(axis=1)
        a, b, c = self.T[:, 0], self.T[:, 1], self.T[:, 2]  # (t, 3)
        e1, e2 = b - a, c - a
        nrm = np.cross(e1, e2)
        nn = np.sum(nrm * nrm, axis=1)
        ok = nn > 1e-24
        a, e1, e2, nrm, nn = a[ok], e1[ok], e2[ok], nrm[ok], nn[ok]
        # barycentric coordinates of the projection of q onto each triangle's plane
        w = Q[:, None, :] - a[None]  # (n, t, 3)
        s = np.sum(w * nrm[None], axis=2) / nn[None]  # signed distance / |nrm|
        proj = w - s[..., None] * nrm[None]
        d00, d01, d11 = np.sum(e1 * e1, 1), np.sum(e1 * e2, 1), np.sum(e2 * e2, 1)
        denom = d00 * d11 - d01 * d01
        p0 = np.sum(proj * e1[None], axis=2)
        p1 = np.sum(proj * e2[None], axis=2)
        v = (d11 * p0 - d01 * p1) / denom
        u = (d00 * p1 - d01 * p0) / denom
        inside = (v >= 0) & (u >= 0) & (u + v <= 1)
        plane = np.abs(s) * np.sqrt(nn)[None]
        plane = np.where(inside, plane, np.inf).min(axis=1)
        return np.minimum(dist, plane)

    def _qp_distance(self, Q: np.ndarray) -> np.ndarray:
        import cvxpy as cp

        out = np.empty(Q.shape[0])
        n = self.A.shape[1]
        x = cp.Variable(n)
        q = cp.Parameter(n)
        prob = cp.Problem(cp.Minimize(cp.sum_squares(x - q)), [self.A @ x <= self.b])
        for k in range(Q.shape[0]):
            q.value = Q[k]
            try:
                prob.solve(solver=self.solver)
            except cp.error.SolverError as exc:  # pragma: no cover - solver trouble
                raise SolverError(f"PointWorld: projection QP failed ({exc})") from exc
            if prob.status not in ("optimal", "optimal_inaccurate"):
                raise SolverError(f"PointWorld: projection QP status {prob.status}")
            out[k] = float(np.linalg.norm(np.asarray(x.value) - Q[k]))
        return out


# ------------------------------------------------------------------------------------------------------------
# PointWorld
# ------------------------------------------------------------------------------------------------------------
class PointWorld(BatchCollisionChecker):
    """A point (or ball) robot in ``R^dim`` among convex obstacles, with exact collision answers.

    Parameters
    ----------
    lower, upper : array_like, shape (dim,)
        The box of configurations (world units).
    obstacles : sequence of HPolyhedron, Ball or Box
        Convex obstacles, each of dimension ``dim``; closed sets.
    robot_radius : float, keyword-only
        Radius ``r >= 0`` of the robot's ball. ``q`` is in collision iff ``dist(q, O) <= r`` for some ``O``.
    resolution : float, keyword-only
        Default step of dense edge checks (world units).
    qp_solver : str, keyword-only
        CVXPY solver of the projection QP used only for polytopes in more than 3-D (or unbounded) with
        ``r > 0``.

    Examples
    --------
    >>> world = PointWorld([-2, -2], [2, 2], [Box([1.0, 1.0], [0.5, 0.5])], robot_radius=0.1)
    >>> world.are_free([[0.0, 0.0], [0.45, 1.0], [0.35, 1.0]]).tolist()
    [True, False, True]
    """

    def __init__(
        self,
        lower,
        upper,
        obstacles: Sequence[ToyObstacle] = (),
        *,
        robot_radius: float = 0.0,
        resolution: float = 0.01,
        qp_solver: str = "CLARABEL",
    ) -> None:
        super().__init__(lower, upper, resolution)
        self.robot_radius = check_scalar(robot_radius, "PointWorld: robot_radius", min_val=0)
        self.obstacles: list[ToyObstacle] = list(obstacles)
        self._polys: dict[int, _PolytopeDistance] = {}
        for k, obs in enumerate(self.obstacles):
            if isinstance(obs, (Ball, Box)):
                od = obs.dim
            elif isinstance(obs, HPolyhedron):
                od = obs.ambient_dimension
            else:
                raise InvalidInputError(
                    f"PointWorld: obstacle {k} must be an HPolyhedron, Ball or Box, got {type(obs).__name__}"
                )
            if od != self.dim:
                raise InvalidInputError(f"PointWorld: obstacle {k} has dimension {od}, the world has "
                                        f"{self.dim}")
            if isinstance(obs, HPolyhedron):
                self._polys[k] = _PolytopeDistance(obs, solver=qp_solver)
        self._build_groups()

    def obstacle_polytopes(self, *, inflate: bool = False) -> list[HPolyhedron]:
        """The polytopic obstacles (boxes converted) as HPolyhedra, in order; balls are excluded.

        With ``inflate=True`` every face is pushed out by ``robot_radius`` (``b_i + r ||a_i||``): a convex
        outer approximation of the configuration-space obstacle ``O + B_r`` (exact at faces, conservative at
        corners).
        """
        out = []
        for obs in self.obstacles:
            if isinstance(obs, Ball):
                continue
            P = obs.to_hpolyhedron() if isinstance(obs, Box) else obs
            if inflate and self.robot_radius > 0:
                P = HPolyhedron(P.A, P.b + self.robot_radius * np.linalg.norm(P.A, axis=1))
            out.append(P)
        return out

    def _obstacle_distance(self, k: int, Q: np.ndarray) -> np.ndarray:
        obs = self.obstacles[k]
        if isinstance(obs, HPolyhedron):
            return self._polys[k].distance(Q)
        return obs.distance(Q)

    def distances(self, Q) -> np.ndarray:
        """Exact Euclidean distance from every row of ``Q`` to every obstacle: shape ``(n, num_obstacles)``.

        Distances are measured from the configuration (the ball's centre), 0 inside an obstacle; the robot
        radius is not subtracted. Does not count as collision checks.
        """
        Q = as_configs(Q, dim=self.dim, name="Q")
        if not self.obstacles:
            return np.zeros((Q.shape[0], 0))
        return np.stack([self._obstacle_distance(k, Q) for k in range(len(self.obstacles))], axis=1)

    def distance_to_obstacles(self, Q) -> np.ndarray:
        """Exact Euclidean distance from each row of ``Q`` to the nearest obstacle (``inf`` without
        obstacles).

        Returns ``(n,)``; ``Q`` of shape ``(dim,)`` gives a float. The robot radius is not subtracted: ``q``
        is in collision iff ``distance_to_obstacles(q) <= robot_radius``.
        """
        arr = np.asarray(Q, dtype=float)
        single = arr.ndim == 1
        Q2 = arr[None, :] if single else arr
        D = self.distances(Q2)
        d = D.min(axis=1) if D.shape[1] else np.full(D.shape[0], np.inf)
        return float(d[0]) if single else d

    def _build_groups(self) -> None:
        """Stack balls and boxes into arrays so each kind is tested for all obstacles in one numpy
        expression."""
        balls = [o for o in self.obstacles if isinstance(o, Ball)]
        boxes = [o for o in self.obstacles if isinstance(o, Box)]
        self._ball_c = np.array([o.center for o in balls]).reshape(len(balls), self.dim)
        self._ball_r = np.array([o.radius for o in balls])
        self._box_c = np.array([o.center for o in boxes]).reshape(len(boxes), self.dim)
        self._box_h = np.array([o.half_extents for o in boxes]).reshape(len(boxes), self.dim)
        self._box_R = np.array([o.rotation for o in boxes]).reshape(len(boxes), self.dim, self.dim)
        self._box_aligned = bool(np.all(self._box_R == np.eye(self.dim)))

    def _hits_balls_boxes(self, Q: np.ndarray) -> np.ndarray:
        """``bool[n]``: configurations whose ball touches some Ball or Box obstacle.

        Works on chunks of 8192 configurations and one coordinate at a time, so every temporary is a
        ``(chunk, num_obstacles)`` array (cache-friendly, bounded memory).
        """
        r = self.robot_radius
        n, dim = Q.shape
        hit = np.zeros(n, dtype=bool)
        nb, nx = self._ball_c.shape[0], self._box_c.shape[0]
        chunk = 8192
        for s in range(0, n, chunk):
            X = Q[s : s + chunk]
            h = np.zeros(X.shape[0], dtype=bool)
            if nb:
                d2 = np.zeros((X.shape[0], nb))
                for d in range(dim):
                    d2 += (X[:, d : d + 1] - self._ball_c[None, :, d]) ** 2
                h |= np.any(d2 <= (self._ball_r + r) ** 2, axis=1)
            if nx:
                D = [X[:, d : d + 1] - self._box_c[None, :, d] for d in range(dim)]  # each (chunk, m)
                if self._box_aligned:
                    U = D
                else:  # local coordinates u_e = sum_d D_d R[d, e]
                    U = [sum(D[d] * self._box_R[None, :, d, e] for d in range(dim)) for e in range(dim)]
                if r == 0:
                    inside = np.ones((X.shape[0], nx), dtype=bool)
                    for e in range(dim):
                        inside &= np.abs(U[e]) <= self._box_h[None, :, e]
                    h |= np.any(inside, axis=1)
                else:
                    ex2 = np.zeros((X.shape[0], nx))
                    for e in range(dim):
                        ex2 += np.maximum(np.abs(U[e]) - self._box_h[None, :, e], 0.0) ** 2
                    h |= np.any(ex2 <= r * r, axis=1)
            hit[s : s + chunk] = h
        return hit

    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        r = self.robot_radius
        hit = self._hits_balls_boxes(Q)
        for k, obs in enumerate(self.obstacles):
            if not isinstance(obs, HPolyhedron):
                continue
            todo = ~hit
            if not np.any(todo):
                break
            Qt = Q[todo]
            pd = self._polys[k]
            if r == 0:
                h = pd.inside(Qt)
            else:
                # the face lower bound decides most points without the exact distance
                lb = pd.lower_bound(Qt)
                h = np.zeros(Qt.shape[0], dtype=bool)
                amb = lb <= r
                if np.any(amb):
                    h[amb] = pd.distance(Qt[amb]) <= r
            hit[todo] = h
        return ~hit

    def __repr__(self) -> str:
        return (f"PointWorld(dim={self.dim}, obstacles={len(self.obstacles)}, "
                f"robot_radius={self.robot_radius})")


# ------------------------------------------------------------------------------------------------------------
# PlanarArm
# ------------------------------------------------------------------------------------------------------------
class _Polygon:
    """A convex polygon as half-planes (for clipping) and counter-clockwise vertices (for distances)."""

    def __init__(self, A: np.ndarray, b: np.ndarray, V: np.ndarray) -> None:
        self.A, self.b, self.V0, self.V1 = A, b, V, np.roll(V, -1, axis=0)


class PlanarArm(BatchCollisionChecker):
    """A planar serial arm of 2 or 3 revolute joints, base at the origin, among discs, boxes and convex
    polygons.

    Forward kinematics: joint ``j`` is at ``p_j = sum_{i<j} l_i [cos theta_i, sin theta_i]`` with
    ``theta_i = q_0 + ... + q_i`` (rad). Link ``i`` is the segment ``p_i p_{i+1}`` (thickened to a capsule of
    radius ``link_radius``). A configuration is in collision iff some link's distance to some obstacle is
    ``<= link_radius`` (touching counts). Exact and vectorized over configurations.

    Parameters
    ----------
    link_lengths : sequence of float
        2 or 3 positive link lengths (m).
    obstacles : sequence of Ball, Box or HPolyhedron
        2-D obstacles: discs, (rotated) boxes, bounded convex polygons.
    lower, upper : array_like, shape (num_links,), keyword-only
        Joint limits (rad); default ``[-pi, pi]``.
    link_radius : float, keyword-only
        Half the link thickness (m), ``>= 0``.
    resolution : float, keyword-only
        Default step of dense edge checks (rad).
    """

    def __init__(
        self,
        link_lengths: Sequence[float],
        obstacles: Sequence[ToyObstacle] = (),
        *,
        lower=None,
        upper=None,
        link_radius: float = 0.0,
        resolution: float = 0.01,
    ) -> None:
        lengths = np.asarray(link_lengths, dtype=float)
        if lengths.ndim != 1 or lengths.shape[0] not in (2, 3):
            raise InvalidInputError(f"PlanarArm: link_lengths must be 2 or 3 numbers, got {link_lengths!r}")
        if not np.all(np.isfinite(lengths)) or np.any(lengths <= 0):
            raise InvalidInputError("PlanarArm: link_lengths must be positive and finite, got "
                                    f"{lengths.tolist()}")
        L = lengths.shape[0]
        lower = np.full(L, -np.pi) if lower is None else lower
        upper = np.full(L, np.pi) if upper is None else upper
        super().__init__(lower, upper, resolution)
        if self.dim != L:
            raise InvalidInputError(f"PlanarArm: joint limits have dimension {self.dim}, expected {L}")
        lr = check_scalar(link_radius, "PlanarArm: link_radius", min_val=0)
        lengths.setflags(write=False)
        self.link_lengths = lengths
        self.link_radius = lr
        self.obstacles: list[ToyObstacle] = list(obstacles)
        self._discs: list[Ball] = []
        self._polygons: list[_Polygon] = []
        for k, obs in enumerate(self.obstacles):
            if isinstance(obs, Ball):
                if obs.dim != 2:
                    raise InvalidInputError(f"PlanarArm: obstacle {k} (disc) must be 2-D, got {obs.dim}-D")
                self._discs.append(obs)
            elif isinstance(obs, Box):
                if obs.dim != 2:
                    raise InvalidInputError(f"PlanarArm: obstacle {k} (box) must be 2-D, got {obs.dim}-D")
                P = obs.to_hpolyhedron()
                self._polygons.append(_Polygon(P.A, P.b, obs.vertices()))
            elif isinstance(obs, HPolyhedron):
                if obs.ambient_dimension != 2:
                    raise InvalidInputError(f"PlanarArm: obstacle {k} (polygon) must be 2-D")
                self._polygons.append(_Polygon(obs.A, obs.b, polytope_vertices(obs)))
            else:
                raise InvalidInputError(
                    f"PlanarArm: obstacle {k} must be a Ball, Box or HPolyhedron, got {type(obs).__name__}"
                )

    @property
    def num_links(self) -> int:
        """Number of links (= joints = dim)."""
        return int(self.link_lengths.shape[0])

    def joint_positions(self, Q) -> np.ndarray:
        """Forward kinematics: the base, joint and tip positions, shape ``(n, num_links + 1, 2)``."""
        Q = as_configs(Q, dim=self.dim, name="Q")
        theta = np.cumsum(Q, axis=1)
        # (n, L, 2)
        steps = self.link_lengths[None, :, None] * np.stack([np.cos(theta), np.sin(theta)], axis=-1)
        P = np.zeros((Q.shape[0], self.num_links + 1, 2))
        P[:, 1:] = np.cumsum(steps, axis=1)
        return P

    # -- exact segment tests ------------------------------------------------------------------------------
    @staticmethod
    def _segment_hits_polygon(A0: np.ndarray, A1: np.ndarray, poly: _Polygon) -> np.ndarray:
        """Liang--Barsky: does the segment ``A0 -> A1`` (shape (..., 2)) meet the closed polygon?"""
        D = A1 - A0
        num = poly.b - A0 @ poly.A.T  # (..., m): a.(A0 + t D) <= b  <=>  t (a.D) <= num
        den = D @ poly.A.T
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = num / den
        t_lo = np.max(np.where(den < 0, ratio, -np.inf), axis=-1, initial=0.0)
        t_hi = np.min(np.where(den > 0, ratio, np.inf), axis=-1, initial=1.0)
        parallel_out = np.any((den == 0) & (num < 0), axis=-1)
        return (t_lo <= t_hi) & ~parallel_out

    @staticmethod
    def _segment_polygon_distance(A0: np.ndarray, A1: np.ndarray, poly: _Polygon) -> np.ndarray:
        """Exact distance between segments (..., 2) and the polygon (0 when they meet)."""
        hits = PlanarArm._segment_hits_polygon(A0, A1, poly)
        # disjoint convex sets in 2-D: the closest pair has an end point of the segment or a polygon vertex
        e0 = point_segment_distance(A0[..., None, :], poly.V0, poly.V1).min(axis=-1)
        e1 = point_segment_distance(A1[..., None, :], poly.V0, poly.V1).min(axis=-1)
        v = point_segment_distance(poly.V0, A0[..., None, :], A1[..., None, :]).min(axis=-1)
        d = np.minimum(np.minimum(e0, e1), v)
        return np.where(hits, 0.0, d)

    def link_distances(self, Q) -> np.ndarray:
        """Exact distance from each link segment to the nearest obstacle, shape ``(n, num_links)`` (``inf`` if
        none).

        Distances are to the link's centre segment (``link_radius`` not subtracted). Not counted as checks.
        """
        P = self.joint_positions(Q)
        A0, A1 = P[:, :-1], P[:, 1:]
        d = np.full(A0.shape[:2], np.inf)
        for disc in self._discs:
            d = np.minimum(d, np.maximum(point_segment_distance(disc.center, A0, A1) - disc.radius, 0.0))
        for poly in self._polygons:
            d = np.minimum(d, self._segment_polygon_distance(A0, A1, poly))
        return d

    def distance_to_obstacles(self, Q) -> np.ndarray:
        """Exact distance from the arm's centre segments to the nearest obstacle, shape ``(n,)``."""
        return self.link_distances(Q).min(axis=1)

    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        P = self.joint_positions(Q)
        A0, A1 = P[:, :-1], P[:, 1:]
        lr = self.link_radius
        hit = np.zeros(Q.shape[0], dtype=bool)
        for disc in self._discs:
            hit |= np.any(point_segment_distance(disc.center, A0, A1) <= disc.radius + lr, axis=1)
        for poly in self._polygons:
            if lr == 0:
                hit |= np.any(self._segment_hits_polygon(A0, A1, poly), axis=1)
            else:
                hit |= np.any(self._segment_polygon_distance(A0, A1, poly) <= lr, axis=1)
        return ~hit

    def __repr__(self) -> str:
        return f"PlanarArm(links={self.link_lengths.tolist()}, obstacles={len(self.obstacles)})"
