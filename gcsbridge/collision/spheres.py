"""Vectorized collision checking of a sphere-model robot among primitive obstacles
(:class:`SphereRobotChecker`).

Collision semantics (those of VAMP and of the MotionBenchMaker files shipped in ``gcsbridge/scenes/data``): a
robot sphere of radius ``r`` at ``x`` hits an obstacle iff ``dist(x, obstacle)^2 - (r + padding)^2 < 0``
(strict: touching is free), where ``dist`` is the exact Euclidean distance to the obstacle's solid (box,
sphere, capsule, finite cylinder); two robot spheres hit iff ``|x1 - x2|^2 - (r1 + r2 + padding)^2 < 0``.
Cylinder obstacles are checked as the ``cylinder_model`` says: ``"capsule"`` (segment of the cylinder's length
along its axis, radius r; VAMP's model), ``"box"`` (half extents ``(r, r, length/2)``) or ``"cylinder"`` (the
exact finite cylinder).

Algorithm (per chunk of configurations, everything batched over the chunk):

1. forward kinematics of the *bodies* (links merged with everything welded to them) in float32 (or float64);
2. coarse pass: one bounding sphere per body against every obstacle (exact distance to the obstacle), and one
   bounding sphere pair per body pair for self-collision;
3. fine pass: only for the (configuration, body, obstacle) and (configuration, body pair) triples the coarse
   pass flags, all spheres of the body against that obstacle / all enabled sphere pairs of the body pair;
4. configurations already found in collision are dropped from later passes.

Obstacles that no body can reach (farther from the body's static pivot than its reach) are discarded per body
at construction; bodies rigidly attached to the world (e.g. a welded base) are checked against the obstacles
once, at construction. Non-sphere robot primitives (boxes and cylinders, e.g. the iiwa's base cylinder and WSG
gripper boxes) are checked exactly: sphere-box and sphere-cylinder in closed form, box-box by the
separating-axis theorem, and the remaining rare pairs (box or cylinder vs capsule/cylinder) by python-fcl on
the flagged instances.

Small batches (``dense_max``) take a float64 path with a fixed number of numpy calls (``_dense_free``), and
one configuration (``is_free``, ``are_free`` of one row) a path of about 25 numpy calls into per-thread
buffers (``_single_free``: kinematics as one ``[cos q, sin q, 1] @ K`` product plus one product per tree
level, all centres in one product, the small-batch kernels; the primitives' exact tests only where their
prefilters fire). All paths give the same answers (tests/test_spheres.py).
"""

from __future__ import annotations

import math
import threading
from typing import Sequence

import numpy as np

from .._validation import check_scalar
from ..errors import InvalidInputError
from ..geometry import CYLINDER_MODELS, Obstacle, as_obstacles, axis_frame
from ..robots import RobotModel, as_pose, load_robot
from .base import BatchCollisionChecker
from .fcl_geometry import obstacle_geometry, primitive_geometry
from .kernels import (
    ObstacleSet,
    obb_overlap,
    sat_overlap,
    sat_overlap_one,
    sq_box_local,
    sq_capsule,
    sq_cylinder_local,
    sq_sphere,
)

__all__ = ["SphereRobotChecker", "CYLINDER_MODELS", "as_obstacles"]

_PRUNE_CACHE: dict = {}  # (robot files, bodies, padding, limits, step) -> bool mask of kept sphere pairs


_ONES3 = np.ones(3)
_ONES4 = np.ones(4)


class _Frames:
    """FK result of one chunk (``R`` (L, 3, 3, n), ``p`` (L, 3, n)) with a cache of derived per-body
    arrays."""

    __slots__ = ("R", "p", "cache")

    def __init__(self, R, p) -> None:
        self.R, self.p, self.cache = R, p, {}

    def __iter__(self):
        return iter((self.R, self.p))


class SphereRobotChecker(BatchCollisionChecker):
    """Collision checker of a robot's sphere (and primitive) model among box/sphere/cylinder/capsule
    obstacles.

    Parameters
    ----------
    robot : RobotModel or str
        A :class:`~gcsbridge.robots.RobotModel` or a name for :func:`~gcsbridge.robots.load_robot`.
    obstacles : sequence of Obstacle (or their dicts)
        World-frame obstacles (see :mod:`gcsbridge.scenes.obstacles`).
    padding : float
        Safety margin (m) added to every distance threshold, once per pair (robot-obstacle and robot-robot).
        Negative values shrink the robot, down to minus the smallest robot sphere radius.
    self_collision : bool
        Check the robot's enabled self-collision pairs (:attr:`RobotModel.collision_link_pairs`).
    cylinder_model : {"capsule", "box", "cylinder"}
        How cylinder obstacles are checked (see the module docstring).
    resolution : float
        Default C-space step of :meth:`edges_free` (rad).
    base_pose : optional
        Pose of the robot's root link in the world (see :func:`gcsbridge.robots.as_pose`).
    dtype : numpy.float32 or numpy.float64
        Arithmetic precision (float32, as VAMP, is the fast default).
    chunk_size : int
        Configurations per internal batch (bounds memory: O(chunk_size x spheres)).
    lower, upper : array_like, optional
        Joint limits (default: the robot's).
    check_limits : bool
        Raise :class:`~gcsbridge.errors.InvalidInputError` for configurations outside ``[lower, upper]``
        (+1e-5).
    """

    def __init__(self, robot, obstacles: Sequence[Obstacle] = (), *, padding: float = 0.0,
                 self_collision: bool = True, cylinder_model: str = "capsule", resolution: float = 0.05,
                 base_pose=None, dtype=np.float32, chunk_size: int = 2048, lower=None, upper=None,
                 check_limits: bool = True, ignored_obstacle_links: Sequence[tuple[str, str]] = ()) -> None:
        if not isinstance(robot, RobotModel):
            robot = load_robot(robot)
        if cylinder_model not in CYLINDER_MODELS:
            raise InvalidInputError(
                f"cylinder_model must be one of {CYLINDER_MODELS}, got {cylinder_model!r}")
        dtype = np.dtype(dtype).type
        if dtype not in (np.float32, np.float64):
            raise InvalidInputError(f"dtype must be float32 or float64, got {dtype!r}")
        padding = check_scalar(padding, "padding")
        chunk_size = check_scalar(chunk_size, "chunk_size", int, min_val=1)
        super().__init__(robot.lower if lower is None else lower, robot.upper if upper is None else upper,
                         resolution)
        if self.dim != robot.dim:
            raise InvalidInputError(f"lower/upper have dimension {self.dim}, robot {robot.name!r} has "
                                    f"{robot.dim}")
        self.robot = robot
        self.padding = float(padding)
        self.self_collision = bool(self_collision)
        self.cylinder_model = cylinder_model
        self.dtype = dtype
        self.chunk_size = int(chunk_size)
        self.check_limits = bool(check_limits)
        self.base_pose = as_pose(base_pose)
        self.obstacles = as_obstacles(obstacles)
        self.ignored_obstacle_links = frozenset((str(o), str(l)) for o, l in ignored_obstacle_links)
        for o, l in self.ignored_obstacle_links:
            if l not in robot.link_names:
                raise InvalidInputError(f"ignored_obstacle_links: robot {robot.name!r} has no link {l!r}")
        radii = [p.radius for p in robot.primitives if p.kind == "sphere"]
        if radii and self.padding < -min(radii):
            raise InvalidInputError(f"padding {self.padding!r} is below minus the smallest sphere radius "
                                    f"({min(radii)!r})")
        self._obs = ObstacleSet(self.obstacles, cylinder_model, dtype)
        self._build_bodies()
        self._build_pairs()
        self._precheck_static()
        self._lo_tol = self.lower - 1e-5
        self._hi_tol = self.upper + 1e-5
        self._lo_list, self._hi_list = self._lo_tol.tolist(), self._hi_tol.tolist()
        self._build_dense()
        if self._dense is not None and self._dense["extras"] is not None:
            self.dense_max = 1024  # the chunked path is slower for non-sphere primitives (measured crossover)

    # --------------------------------------------------------------------------------------------------------
    def _build_bodies(self) -> None:
        """Merge welded links into bodies; express primitives in body frames; bounding spheres; reach
        culling."""
        rb = self.robot
        parent = {s.link: s for s in rb._steps}
        body_of = {}
        for i, name in enumerate(rb.link_names):
            j = i
            T = np.eye(4)
            while j in parent and parent[j].kind == "fixed":
                s = parent[j]
                Tj = np.eye(4)
                Tj[:3, :3] = s.M
                Tj[:3, 3] = s.t
                T = Tj @ T
                j = s.parent
            body_of[i] = (j, T)  # body root link, pose of link i in the body frame
        self._link_body = body_of
        roots = sorted({b for b, _ in body_of.values()})
        static = set(rb.link_names.index(n) for n in rb.static_links)
        prims = [p for p in rb.primitives if p.kind != "mesh"]
        dt = self.dtype
        bodies = []
        for root in roots:
            sp_c, sp_r, sp_link, extras = [], [], [], []
            for p in prims:
                li = rb.link_index(p.link)
                b, T = body_of[li]
                if b != root:
                    continue
                P = T @ p.origin
                if p.kind == "sphere":
                    sp_c.append(P[:3, 3])
                    sp_r.append(p.radius)
                    sp_link.append(p.link)
                else:
                    extras.append((p, P))
            if not sp_c and not extras:
                continue
            centers = np.array(sp_c, dtype=float).reshape(-1, 3)
            radii = np.array(sp_r, dtype=float)
            pts = [centers] + [P[:3, 3][None] for _, P in extras]
            rads = [radii] + [np.array([p.bounding_radius]) for p, _ in extras]
            allc, allr = np.concatenate(pts), np.concatenate(rads)
            lo, hi = (allc - allr[:, None]).min(0), (allc + allr[:, None]).max(0)
            bc = (lo + hi) / 2
            br = float(np.max(np.linalg.norm(allc - bc, axis=1) + allr))
            bodies.append(dict(root=root, static=root in static, centers=centers, radii=radii, links=sp_link,
                               extras=extras, bc=bc, br=br,
                               C=np.asarray(centers, dtype=dt), r=np.asarray(radii, dtype=dt)))
        self._bodies = bodies
        self._body_br = np.array([b["br"] for b in bodies], dtype=dt)
        self._fk_links = sorted({b["root"] for b in bodies})
        # reach culling: a static pivot point (origin of the first moving joint above the body) and the reach
        pivot = self._pivots()
        obs = self._obs
        for b in bodies:
            piv, reach = pivot(b)
            if obs.n:
                d = np.linalg.norm(obs.bound_c - piv, axis=1) - obs.bound_r
                keep = d < reach + max(self.padding, 0) + 1e-6
            else:
                keep = np.zeros(0, dtype=bool)
            blinks = {p.link for p, _ in b["extras"]} | set(b["links"])
            for k in range(obs.n):
                name = obs.obstacles[obs.order[k]].name
                if blinks and all((name, ln) in self.ignored_obstacle_links for ln in blinks):
                    keep[k] = False
            b["obs_by_kind"] = {}
            for kind in ("box", "sphere", "capsule", "cylinder"):
                idx = [obs.local_index[k] for k in range(obs.n) if obs.kinds[k] == kind and keep[k]]
                if idx:
                    b["obs_by_kind"][kind] = np.array(idx, dtype=np.int64)

    def _chain_to(self, link: int) -> list:
        """The FK steps (joints) from the base to ``link``, base first."""
        parent = {st.link: st for st in self.robot._steps}
        chain = []
        while link in parent:
            chain.append(parent[link])
            link = parent[link].parent
        chain.reverse()
        return chain

    def _pivots(self):
        """For a body: (world point fixed for all configurations, upper bound of the distance of any body
        point)."""
        T0 = self.base_pose
        # world poses of the static links, and the chain lengths
        def static_pose_and_chain(root):
            chain = self._chain_to(root)
            T = T0.copy()
            k = 0
            while k < len(chain) and chain[k].kind == "fixed":
                Tj = np.eye(4)
                Tj[:3, :3] = chain[k].M
                Tj[:3, 3] = chain[k].t
                T = T @ Tj
                k += 1
            rest = chain[k:]
            return T, rest

        def pivot(b):
            T, rest = static_pose_and_chain(b["root"])
            if not rest:  # static body: its geometry lies within |bc| + br of its frame origin
                return T[:3, 3], float(np.linalg.norm(b["bc"]) + b["br"])
            # first moving joint: its origin is fixed in the world
            first = rest[0]
            piv = T[:3, :3] @ first.t + T[:3, 3]
            reach = sum(float(np.linalg.norm(s.t)) for s in rest[1:])
            if any(s.kind == "prismatic" for s in rest):
                span = (self.upper - self.lower)
                reach += float(np.sum(np.abs(span)))
            reach += float(np.linalg.norm(b["bc"])) + b["br"]
            return piv, reach

        return pivot

    def _build_pairs(self) -> None:
        """Self-collision work list: body pairs with their enabled sphere pairs and extra-primitive pairs."""
        rb = self.robot
        enabled = {frozenset(p) for p in rb.collision_link_pairs}
        self._pairs = []
        if not self.self_collision:
            return
        B = self._bodies
        for i in range(len(B)):
            for j in range(i + 1, len(B)):
                a, b = B[i], B[j]
                if a["static"] and b["static"]:
                    kind_static = True
                else:
                    kind_static = False
                ia, ib = [], []
                for s, la in enumerate(a["links"]):
                    for t, lb in enumerate(b["links"]):
                        if frozenset((la, lb)) in enabled:
                            ia.append(s)
                            ib.append(t)
                ex = []  # (which body holds the extra, extra index, other kind, other index)
                for e, (p, _) in enumerate(a["extras"]):
                    for t, lb in enumerate(b["links"]):
                        if frozenset((p.link, lb)) in enabled:
                            ex.append(("a", e, "sphere", t))
                    for f, (q, _) in enumerate(b["extras"]):
                        if frozenset((p.link, q.link)) in enabled:
                            ex.append(("a", e, "extra", f))
                for f, (q, _) in enumerate(b["extras"]):
                    for s, la in enumerate(a["links"]):
                        if frozenset((q.link, la)) in enabled:
                            ex.append(("b", f, "sphere", s))
                if not ia and not ex:
                    continue
                self._pairs.append(dict(a=i, b=j, ia=np.array(ia, dtype=np.int64),
                                        ib=np.array(ib, dtype=np.int64),
                                        extras=ex, static=kind_static))
        for pr in self._pairs:
            self._prune_chain_pairs(pr)
        self._pairs = [pr for pr in self._pairs if len(pr["ia"]) or pr["extras"]]
        self.num_self_sphere_pairs = int(sum(len(p["ia"]) for p in self._pairs))

    def _prune_chain_pairs(self, pr, max_joints: int = 2, step: float = 0.05) -> None:
        """Drop sphere pairs that can never collide, for body pairs joined by <= ``max_joints`` moving joints.

        The relative pose of two bodies on one chain depends only on the joints between them. Over a grid of
        those joints (spacing ``step`` rad) the smallest centre distance of each sphere pair is computed;
        between grid points a centre moves by at most ``sum_j lever_j * step / 2`` (``lever_j`` bounds its
        distance to joint ``j``'s origin), so a pair whose grid minimum minus that margin is
        >= ``r_a + r_b + padding`` is provably never in collision and is removed (exact pruning, no
        approximation of the semantics).
        """
        rb = self.robot
        if len(pr["ia"]) <= 16:
            return
        parent = {s.link: s for s in rb._steps}
        a, b = self._bodies[pr["a"]], self._bodies[pr["b"]]
        up, down = (a, b)
        chain = []
        j = down["root"]
        while j in parent and j != up["root"]:
            chain.append(parent[j])
            j = parent[j].parent
        if j != up["root"]:
            up, down = b, a
            chain = []
            j = down["root"]
            while j in parent and j != up["root"]:
                chain.append(parent[j])
                j = parent[j].parent
            if j != up["root"]:
                return
        moving = [s for s in chain if s.kind != "fixed"]
        if not moving or len(moving) > max_joints or any(s.kind != "revolute" for s in moving):
            return
        dofs = sorted({s.dof for s in moving})
        if len(dofs) != len(moving):
            return
        key = (rb.urdf_path, rb.srdf_path, rb.link_names[a["root"]], rb.link_names[b["root"]], self.padding,
               tuple(self.lower), tuple(self.upper), step)
        cache = _PRUNE_CACHE
        if key not in cache:
            axes = [np.arange(self.lower[d], self.upper[d] + step, step).clip(self.lower[d], self.upper[d])
                    for d in dofs]
            grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(dofs))
            Q = np.tile((self.lower + self.upper) / 2, (len(grid), 1))
            Q[:, dofs] = grid
            R, p = rb._fk_soa(Q, np.float64, None, links=[up["root"], down["root"]])
            Xu = np.matmul(up["centers"], R[up["root"]]) + p[up["root"]][:, None, :]
            Xd = np.matmul(down["centers"], R[down["root"]]) + p[down["root"]][:, None, :]
            margin = 0.0
            for s_ in moving:
                o = p[s_.link][:, None, :]
                lever = float(np.sqrt(((Xd - o) ** 2).sum(0)).max()) * 1.05 + 0.01
                margin += lever * step / 2
            ia, ib = pr["ia"], pr["ib"]
            iu, idn = (ia, ib) if up is a else (ib, ia)
            ru, rd = up["radii"][iu], down["radii"][idn]
            thr = ru + rd + max(self.padding, 0.0)
            d2 = np.full(len(iu), np.inf)
            slack = np.empty(len(grid))  # per grid point: min over pairs of (distance - threshold)
            for g0 in range(0, len(grid), 2048):
                D = Xu[:, iu, g0:g0 + 2048] - Xd[:, idn, g0:g0 + 2048]
                dd = np.einsum("ipg,ipg->pg", D, D)
                d2 = np.minimum(d2, dd.min(axis=1))
                slack[g0:g0 + 2048] = (np.sqrt(dd) - thr[:, None]).min(axis=0)
            keep = np.sqrt(d2) - margin < thr
            # cells whose every configuration is provably free of this body pair's collisions
            table = dict(dofs=np.array(dofs), lo=self.lower[dofs].astype(float),
                         hi=self.upper[dofs].astype(float),
                         step=step,
                         shape=tuple(len(ax) for ax in axes), free=slack - margin > 0)
            cache[key] = (keep, table)
        keep, table = cache[key]
        pr["ia"], pr["ib"] = pr["ia"][keep], pr["ib"][keep]
        pr["table"] = table

    def _precheck_static(self) -> None:
        """Static bodies vs obstacles, and static-static body pairs: constant, checked once."""
        self._always_colliding = False
        self._static_reason = ""
        Q0 = ((self.lower + self.upper) / 2)[None, :]
        frames = self._body_frames(Q0)
        for bi, b in enumerate(self._bodies):
            if not b["static"]:
                continue
            free = self._env_body(bi, frames, np.zeros(1, dtype=np.int64), np.ones(1, dtype=bool),
                                  coarse=False)
            if not free[0]:
                self._always_colliding = True
                self._static_reason = f"static body {self.robot.link_names[b['root']]!r} touches an obstacle"
        for pr in self._pairs:
            if pr["static"]:
                free = self._self_pair(pr, frames, np.zeros(1, dtype=np.int64), np.ones(1, dtype=bool),
                                       coarse=False)
                if not free[0]:
                    self._always_colliding = True
                    self._static_reason = "static bodies collide with each other"

    # --------------------------------------------------------------------------------------------------------
    def _body_frames(self, Q):
        R, p = self.robot._fk_soa(Q, self.dtype, self.base_pose, links=self._fk_links,
                                  zero_tol=1e-12 if self.dtype == np.float32 else 0.0)
        return _Frames(R, p)

    def _body_points(self, b, frames, cols=None):
        """World positions (3, S, K) of body ``b``'s spheres at configurations ``cols`` (all if None)."""
        R, p = frames
        n = R.shape[-1]
        key = ("X", id(b))
        if key in frames.cache or cols is None or 8 * len(cols) > n:
            if key not in frames.cache:
                X = np.matmul(b["C"], R[b["root"]])  # (3, S, n): X[i, s] = sum_k C[s, k] R[i, k]
                X += p[b["root"]][:, None, :]
                frames.cache[key] = X
            X = frames.cache[key]
            return X if cols is None else X[:, :, cols]
        X = np.matmul(b["C"], R[b["root"]][:, :, cols])
        X += p[b["root"]][:, None, cols]
        return X

    def _body_center(self, b, frames):
        key = ("c", id(b))
        if key not in frames.cache:
            R, p = frames
            c = b["bc"].astype(self.dtype)
            Rb = R[b["root"]]
            frames.cache[key] = p[b["root"]] + Rb[:, 0] * c[0] + Rb[:, 1] * c[1] + Rb[:, 2] * c[2]
        return frames.cache[key]

    def _env_body(self, bi, frames, cols, free, coarse=True):
        """Environment check of body ``bi`` at configurations ``cols`` (int[K], chunk-local); returns
        free[K]."""
        b = self._bodies[bi]
        obs = self._obs
        pad = self.dtype(self.padding)
        out = np.ones(len(cols), dtype=bool)
        if not b["obs_by_kind"]:
            return out
        X = None
        centre = None
        for kind, oidx in b["obs_by_kind"].items():
            if coarse:
                if centre is None:
                    centre = self._body_center(b, frames)[:, cols]
                s, ro = obs.sqdist(kind, centre, oidx, dense=True)  # (O, K)
                thr = ro + self.dtype(b["br"]) + pad
                o_loc, k_loc = np.nonzero(s < thr * thr)
            else:
                o_loc = np.repeat(np.arange(len(oidx)), len(cols))
                k_loc = np.tile(np.arange(len(cols)), len(oidx))
            if len(k_loc) == 0:
                continue
            if len(b["C"]):
                if X is None:
                    X = self._body_points(b, frames, cols)
                s, ro = obs.sqdist(kind, X[:, :, k_loc], oidx[o_loc], dense=False)  # (S, F)
                thr = ro + b["r"][:, None] + pad
                hit = np.any(s < thr * thr, axis=0)
                out[k_loc[hit]] = False
            for e, (prim, P) in enumerate(b["extras"]):
                hit = self._extra_vs_obstacles(b, prim, P, frames, cols[k_loc], kind, oidx[o_loc])
                out[k_loc[hit]] = False
        return out

    def _extra_pose(self, b, P, frames, cols):
        """World pose of an extra primitive: centre (3, K) and axes (3, 3, K)."""
        key = ("e", id(P))
        if key not in frames.cache:
            R, p = frames
            Rb, pb = R[b["root"]], p[b["root"]]
            Pr = P[:3, :3].astype(self.dtype)
            t = P[:3, 3].astype(self.dtype)
            c = pb + Rb[:, 0] * t[0] + Rb[:, 1] * t[1] + Rb[:, 2] * t[2]
            A = np.einsum("ikn,kj->ijn", Rb, Pr)
            frames.cache[key] = (c, A)
        c, A = frames.cache[key]
        return c[:, cols], A[:, :, cols]

    def _extra_vs_obstacles(self, b, prim, P, frames, cols, kind, oidx):
        """bool[F]: extra primitive ``prim`` of body ``b`` hits obstacle ``oidx[f]`` at configuration
        ``cols[f]``."""
        if len(cols) == 0:
            return np.zeros(0, dtype=bool)
        obs = self._obs
        pad = self.padding
        c, A = self._extra_pose(b, P, frames, cols)
        if prim.kind == "box" and kind == "box":
            h = (prim.half_extents + max(pad, 0)).astype(self.dtype)
            return obb_overlap(c, A, h[:, None], obs.box_c[oidx].T, np.moveaxis(obs.box_R[oidx], 0, -1),
                                obs.box_h[oidx].T)
        if kind == "sphere" and prim.kind in ("box", "cylinder"):
            At = np.swapaxes(A, 0, 1)  # world -> primitive coordinates
            X = obs.sph_c[oidx].T
            loc = np.einsum("ijn,jn->in", At, X - c)
            if prim.kind == "box":
                s = sq_box_local(loc, prim.half_extents)
            else:
                s = sq_cylinder_local(loc, prim.length / 2, prim.radius)
            thr = obs.sph_r[oidx] + pad
            return s < thr * thr
        return self._fcl_pairs(prim, c, A, [("obstacle", kind, int(o)) for o in oidx])

    def _fcl_pairs(self, prim, c, A, others, other_poses=None):
        """Fallback: python-fcl collision of a robot primitive (poses c, A over K) with K other geometries."""
        import fcl

        key = (id(prim), self.padding)
        cache = self.__dict__.setdefault("_fcl_cache", {})
        if key not in cache:
            cache[key] = (prim, primitive_geometry(prim, self.padding))
        ga = cache[key][1]
        out = np.zeros(len(others), dtype=bool)
        req = fcl.CollisionRequest()
        for k, spec in enumerate(others):
            oa = fcl.CollisionObject(ga,
                                     fcl.Transform(np.asarray(A[:, :, k], float), np.asarray(c[:, k], float)))
            if spec[0] == "obstacle":
                o = self._obs_by_kind_index(spec[1], spec[2])
                gb, Tb = obstacle_geometry(o, self.cylinder_model)
                ob = fcl.CollisionObject(gb, fcl.Transform(Tb[:3, :3], Tb[:3, 3]))
            else:
                qprim, cb, Ab = spec[1], other_poses[0][:, k], other_poses[1][:, :, k]
                kq = (id(qprim), 0.0)
                if kq not in cache:
                    cache[kq] = (qprim, primitive_geometry(qprim, 0.0))
                ob = fcl.CollisionObject(cache[kq][1],
                                         fcl.Transform(np.asarray(Ab, float), np.asarray(cb, float)))
            out[k] = fcl.collide(oa, ob, req, fcl.CollisionResult()) > 0
        return out

    def _obs_by_kind_index(self, kind, idx):
        k = [i for i in range(self._obs.n) if self._obs.kinds[i] == kind][idx]
        return self.obstacles[self._obs.order[k]]

    def _self_pair(self, pr, frames, cols, free, coarse=True):
        """Self-collision of one body pair at configurations ``cols``; returns free[K]."""
        a, b = self._bodies[pr["a"]], self._bodies[pr["b"]]
        pad = self.dtype(self.padding)
        out = np.ones(len(cols), dtype=bool)
        if coarse:
            ca = self._body_center(a, frames)[:, cols]
            cb = self._body_center(b, frames)[:, cols]
            s = sq_sphere(ca, cb)
            thr = self.dtype(a["br"] + b["br"]) + pad
            k_loc = np.flatnonzero(s < thr * thr)
        else:
            k_loc = np.arange(len(cols))
        if len(k_loc) == 0:
            return out
        sub = cols[k_loc]
        if len(pr["ia"]):
            Xa = self._body_points(a, frames, sub)
            Xb = self._body_points(b, frames, sub)
            ia, ib = pr["ia"], pr["ib"]
            if len(ia) <= 16:
                d = Xa[:, ia, :] - Xb[:, ib, :]
                s = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
                thr = (a["r"][ia] + b["r"][ib] + pad)[:, None]
                hit = np.any(s < thr * thr, axis=0)
            else:
                # second level: each sphere against the other body's bounding sphere, then exact pairs only
                # where both spheres pass
                R, p = frames
                ca = self._body_center(a, frames)[:, sub]
                cb = self._body_center(b, frames)[:, sub]
                ta = a["r"] + self.dtype(b["br"]) + pad
                tb = b["r"] + self.dtype(a["br"]) + pad
                ma = sq_sphere(Xa, cb[:, None, :]) < (ta * ta)[:, None]  # (Sa, K)
                mb = sq_sphere(Xb, ca[:, None, :]) < (tb * tb)[:, None]
                pi, ki = np.nonzero(ma[ia] & mb[ib])
                hit = np.zeros(len(sub), dtype=bool)
                if len(pi):
                    u, v = ia[pi], ib[pi]
                    d = Xa[:, u, ki] - Xb[:, v, ki]
                    s = d[0] * d[0] + d[1] * d[1] + d[2] * d[2]
                    thr = a["r"][u] + b["r"][v] + pad
                    hit[ki[s < thr * thr]] = True
            out[k_loc[hit]] = False
        for side, e, other, t in pr["extras"]:
            holder, partner = (a, b) if side == "a" else (b, a)
            prim, P = holder["extras"][e]
            c, A = self._extra_pose(holder, P, frames, sub)
            if other == "sphere":
                X = self._body_points(partner, frames, sub)[:, t, :]
                loc = np.einsum("jin,jn->in", A, X - c)
                r = partner["r"][t]
                if prim.kind == "box":
                    s = sq_box_local(loc, prim.half_extents)
                elif prim.kind == "cylinder":
                    s = sq_cylinder_local(loc, prim.length / 2, prim.radius)
                else:  # capsule
                    s = sq_capsule(loc, np.array([0.0, 0.0, -prim.length / 2]), np.array([0.0, 0.0, 1.0]),
                                    prim.length)
                    r = r + prim.radius
                thr = r + pad
                hit = s < thr * thr
            else:
                qprim, Q_ = partner["extras"][t]
                cb, Ab = self._extra_pose(partner, Q_, frames, sub)
                if prim.kind == "box" and qprim.kind == "box":
                    hit = obb_overlap(c, A, (prim.half_extents + max(self.padding, 0))[:, None], cb, Ab,
                                       qprim.half_extents[:, None])
                else:
                    # prefilter with exact tests against the bounding spheres, then fcl on what is left
                    rq = qprim.bounding_radius + self.padding
                    if prim.kind == "box":
                        loc = np.einsum("jin,jn->in", A, cb - c)
                        s2 = sq_box_local(loc, prim.half_extents)
                    else:
                        s2 = sq_sphere(cb, c)
                        rq += prim.bounding_radius
                    hit = np.zeros(len(sub), dtype=bool)
                    cand = np.flatnonzero(s2 < rq * rq)
                    if len(cand):
                        hit[cand] = self._fcl_pairs(prim, c[:, cand], A[:, :, cand],
                                                    [("prim", qprim)] * len(cand),
                                                    (cb[:, cand], Ab[:, :, cand]))
            out[k_loc[hit]] = False
        return out

    # --------------------------------------------------------------------------------------------------------
    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        if self.check_limits:
            bad = (Q < self.lower - 1e-5) | (Q > self.upper + 1e-5)
            if np.any(bad):
                r, c = np.argwhere(bad)[0]
                raise InvalidInputError(
                    f"Q[{r}]: joint {self.robot.joint_names[c]!r} = {Q[r, c]!r} is outside the joint limits "
                    f"[{self.lower[c]!r}, {self.upper[c]!r}] (pass check_limits=False to allow it)")
        return self._free_valid(Q)

    def _free_valid(self, Q: np.ndarray) -> np.ndarray:
        """``bool[N]`` for a validated ``(N, dim)`` float array inside the limits."""
        N = Q.shape[0]
        if self._always_colliding:
            return np.zeros(N, dtype=bool)
        if N <= self.dense_max and self._dense is not None:
            if N == 1 and self._single is not None:
                return np.array([self._single_free(Q[0])])
            return self._dense_free(Q)
        out = np.empty(N, dtype=bool)
        for s in range(0, N, self.chunk_size):
            out[s:s + self.chunk_size] = self._chunk(Q[s:s + self.chunk_size])
        return out

    def are_free(self, Q) -> np.ndarray:
        """``bool[n]``: which rows of ``Q`` (shape ``(n, dim)``) are collision-free. Counts ``n`` checks.

        A float64 ``(n, dim)`` array inside the limits goes straight to the checker (one fused bounds test,
        which NaN also fails); anything else takes the base class's full validation and its error messages.
        """
        if (self.check_limits and type(Q) is np.ndarray and Q.dtype == np.float64 and Q.ndim == 2
                and Q.shape[1] == self.dim and Q.shape[0]
                and ((Q >= self._lo_tol) & (Q <= self._hi_tol)).all()):
            self.num_checks += Q.shape[0]
            return self._free_valid(Q)
        return super().are_free(Q)

    def is_free(self, q) -> bool:
        """Whether the single configuration ``q`` (shape ``(dim,)``) is collision-free."""
        if (self.check_limits and type(q) is np.ndarray and q.dtype == np.float64 and q.shape == (self.dim,)
                and self._within(q)):
            self.num_checks += 1
            if self._single is not None and self.dense_max >= 1:
                return self._single_free(q)
            return bool(self._free_valid(q[None, :])[0])
        return super().is_free(q)

    def _within(self, q: np.ndarray) -> bool:
        """``lower - 1e-5 <= q <= upper + 1e-5`` for a float64 ``(dim,)`` array (False for NaN), in plain
        Python: cheaper than three numpy calls for one configuration."""
        for x, lo, hi in zip(q.tolist(), self._lo_list, self._hi_list):
            if not lo <= x <= hi:
                return False
        return True

    dense_max = 128
    """Batches of at most this many configurations (1024 for robots with non-sphere primitives) take the
    small-batch path (:meth:`_dense_free`: every moving sphere against every obstacle it may hit and every
    enabled sphere pair, in float64, with a fixed number of numpy calls; one configuration its own path,
    :meth:`_single_free`); larger ones the chunked coarse-to-fine path (``dense_max = 0``: every call). All
    give the same answers (tests/test_spheres.py)."""

    def _build_dense(self) -> None:
        """Precomputed float64 tables of :meth:`_dense_free` (``self._dense``; None if some non-sphere
        primitive needs the fcl fallback against obstacles, then every batch takes the chunked path)."""
        self._dense = self._single = None
        ex = self._build_dense_extras()
        if ex is False:
            return
        rb = self.robot
        pad = self.padding
        slot = {li: k for k, li in enumerate(self._fk_links)}
        plan = rb._fk_plan(self._fk_links, self.base_pose)
        offs = np.cumsum([0] + [len(b["C"]) for b in self._bodies])
        root = np.concatenate([[b["root"]] * len(b["C"]) for b in self._bodies]).astype(np.int64)
        C = np.concatenate([b["centers"] for b in self._bodies]).reshape(-1, 3).astype(float)
        r = np.concatenate([b["radii"] for b in self._bodies]).astype(float)
        moving = np.concatenate([[not b["static"]] * len(b["C"]) for b in self._bodies]).astype(bool)
        mv = np.flatnonzero(moving)
        Ch = np.concatenate([C, np.ones((len(C), 1))], axis=1)[:, :, None]  # (S, 4, 1) homogeneous centres
        ia = [offs[pr["a"]] + pr["ia"] for pr in self._pairs if not pr["static"]]
        ib = [offs[pr["b"]] + pr["ib"] for pr in self._pairs if not pr["static"]]
        ia = np.concatenate(ia).astype(np.int64) if ia else np.zeros(0, np.int64)
        ib = np.concatenate(ib).astype(np.int64) if ib else np.zeros(0, np.int64)
        # every obstacle as an affine map world -> obstacle frame, all in one (4, 3 O) matrix: loc = [x, 1] @
        # W
        o = ObstacleSet(self.obstacles, self.cylinder_model, np.float64)
        frames = []
        for k in range(len(o.box_c)):
            frames.append((o.box_R[k], o.box_c[k]))
        for k in range(len(o.sph_c)):
            frames.append((np.eye(3), o.sph_c[k]))
        for k in range(len(o.cap_a)):
            frames.append((axis_frame(o.cap_u[k]), o.cap_a[k] + o.cap_u[k] * o.cap_L[k] / 2))
        for k in range(len(o.cyl_c)):
            frames.append((axis_frame(o.cyl_u[k]), o.cyl_c[k]))
        nO = len(frames)
        W = np.zeros((4, 3 * nO))
        for k, (R, c) in enumerate(frames):
            W[:3, 3 * k:3 * k + 3] = R
            W[3, 3 * k:3 * k + 3] = -(R.T @ c)
        nb, ns, nc = len(o.box_c), len(o.sph_c), len(o.cap_a)
        # squared thresholds (moving sphere, obstacle); -1 where the pair is not checked (reach culling,
        # filters)
        ro = np.concatenate([np.zeros(nb), o.sph_r, o.cap_r, np.zeros(len(o.cyl_c))])
        thr = (r[mv][:, None] + ro[None, :] + pad) ** 2
        start = {"box": 0, "sphere": nb, "capsule": nb + ns, "cylinder": nb + ns + nc}
        keep = np.zeros((len(mv), nO), dtype=bool)
        row = 0
        for bi, b in enumerate(self._bodies):
            if b["static"]:
                continue
            for kind, idx in b["obs_by_kind"].items():
                keep[row:row + len(b["C"]), start[kind] + idx] = True
            row += len(b["C"])
        thr[~keep] = -1.0
        thr_all = np.full((len(r), nO), -1.0)  # static spheres (checked once, at construction) never hit here
        thr_all[mv] = thr
        used = np.flatnonzero(keep.any(axis=0))  # obstacles no moving sphere may hit are dropped
        kind_of = np.repeat(np.arange(4), [nb, ns, nc, len(o.cyl_c)])[used]
        sl = {k: np.flatnonzero(kind_of == j) for j, k in enumerate(("box", "sphere", "capsule", "cylinder"))}
        cols3 = (3 * used[:, None] + np.arange(3)).ravel()
        half_all = np.concatenate([o.box_h, np.zeros((ns, 3)),
                                   np.stack([np.zeros(nc), np.zeros(nc), o.cap_L / 2], axis=1).reshape(-1, 3),
                                   np.stack([o.cyl_r, np.zeros(len(o.cyl_c)), o.cyl_hl],
                                            axis=1).reshape(-1, 3)])
        half = half_all[used]
        self._dense = dict(
            plan=plan, sph_slot=_rows(plan, [slot[li] for li in root]), Ch=Ch, mv=mv,
            W=W[:, cols3], nO=len(used), thr=thr_all[:, used].ravel(),
            sl={k: v for k, v in sl.items() if len(v)}, half=half,
            ia=ia, ib=ib, thr_self=(r[ia] + r[ib] + pad) ** 2, r_all=r,
            extras=None if ex is None else self._small_extras_tables(ex, slot),
        )
        self._build_single(W, half_all, thr_all, np.repeat(np.arange(4), [nb, ns, nc, len(o.cyl_c)]), nb)

    def _dense_free(self, Q: np.ndarray) -> np.ndarray:
        """Small batches: every moving sphere against every obstacle it may hit and every enabled sphere pair,
        with a fixed number of numpy calls (one product for all obstacle frames), in float64."""
        D = self._dense
        n = Q.shape[0]
        Ts = self.robot._fk_fast(Q, D["plan"], raw=True)  # (n, rows, 4, 4); body k is row _rows(plan, k)
        Xh = np.matmul(Ts[:, D["sph_slot"]], D["Ch"])[..., 0]  # (n, S, 4) homogeneous world centres
        hit = np.zeros(n, dtype=bool)
        if D["nO"]:
            # every sphere in every obstacle frame
            loc = np.matmul(Xh, D["W"]).reshape(n, Xh.shape[1], D["nO"], 3)
            # boxes, spheres (half extents 0) and capsules (0, 0, L/2: the distance to a segment is the
            # distance to that degenerate box) share one kernel; their radii are in the thresholds
            q = np.abs(loc)
            q -= D["half"]
            np.maximum(q, 0.0, out=q)
            np.square(q, out=q)
            s2 = np.matmul(q, _ONES3)
            if "cylinder" in D["sl"]:  # exact finite cylinders (cylinder_model="cylinder"): their own kernel
                c = D["sl"]["cylinder"]
                L = loc[:, :, c]
                dr = np.maximum(np.hypot(L[..., 0], L[..., 1]) - D["half"][c, 0], 0.0)
                dz = np.maximum(np.abs(L[..., 2]) - D["half"][c, 2], 0.0)
                s2[:, :, c] = dr * dr + dz * dz
            cmp = s2.reshape(n, -1) < D["thr"]
            if n == 1:
                if cmp.any():
                    return hit
            else:
                hit |= np.logical_or.reduce(cmp, axis=1)
        if n == 1:  # one configuration: stop at the first test that finds a collision
            if len(D["ia"]):
                dlt = np.take(Xh, D["ia"], axis=1)
                dlt -= np.take(Xh, D["ib"], axis=1)
                np.square(dlt, out=dlt)
                if (np.matmul(dlt, _ONES4) < D["thr_self"]).any():
                    return ~np.ones(1, dtype=bool)
            if D["extras"] is not None:
                return ~self._dense_extras_hit(D["extras"], Ts, Xh)
            return ~hit
        # the later tests only for the configurations still free
        if len(D["ia"]) or D["extras"] is not None:
            live = np.flatnonzero(~hit)
            if len(live) == 0:
                return ~hit
            if len(live) < n:
                Ts, Xh = Ts[live], Xh[live]
            if len(D["ia"]):
                dlt = np.take(Xh, D["ia"], axis=1)
                dlt -= np.take(Xh, D["ib"], axis=1)  # homogeneous: the 4th coordinate is 0
                np.square(dlt, out=dlt)
                h = np.logical_or.reduce(np.matmul(dlt, _ONES4) < D["thr_self"], axis=1)
                if D["extras"] is not None and h.any():
                    keep = ~h
                    hit[live[h]] = True
                    live, Ts, Xh = live[keep], Ts[keep], Xh[keep]
                else:
                    hit[live] = h
            if D["extras"] is not None and len(live):
                hit[live] = self._dense_extras_hit(D["extras"], Ts, Xh)
        return ~hit

    # --------------------------------------------------------------------------------------------------------
    @staticmethod
    def _single_fk_tables(plan: dict, dim: int, blocked: bool = True) -> dict:
        """The forward kinematics of :meth:`_single_free` for a plan of :meth:`RobotModel._fk_plan` (``J``
        rows; row ``k``'s local transform is ``K0 + cos θ K1 + sin θ K2``, its pose that of its parent row
        times it), on one flat float64 buffer.

        One vector-matrix product ``[cos q, sin q, 1] @ K`` (``q`` the ``dim`` joint values; the plan must be
        all revolute with multipliers 1 and offsets 0) writes the *transposed* local transform of every row
        (``loc``: the flat slice it writes), then one product per tree level (``steps``: ``(function,
        operand, operand, output)``, each an ``(offset, shape)`` view of the buffer) writes the transposed
        poses, ``T_c^T = L_c^T T_p^T``. The world rows' locals are their poses, written in place, so that
        all poses end up contiguous: ``tt``, the ``(4 J, 4)`` view whose rows ``4k..4k+3`` are ``T_k^T``.
        Where the tree is ``m >= 2`` parallel chains of equal depth (the dual arms), the ``m`` local
        transforms of a level are stored as one block-diagonal ``4m x 4m`` matrix, so that a level is one
        ``(4m x 4m) @ (4m x 4)`` product of the level above's stacked poses (cheaper than a stacked product of
        ``m`` 4x4 matrices; ``blocked=False`` turns this off). Rows rigidly attached to the world (``K1 = K2
        = 0``, no parent) are returned as ``const`` poses (else None).
        """
        K = plan["K"][:, 0]  # (J, 3, 16) row-major 4x4
        J, w = K.shape[0], int(plan["n_world"])
        steps = plan["steps"]
        # coefficient rows of plan row k: cos and sin of its joint, and the constant 1
        coef = [(int(d), dim + int(d), 2 * dim) for d in plan["cols"]]
        const = [K[k, 0].reshape(4, 4).copy() if k < w and not K[k, 1:].any() else None for k in range(J)]
        m = steps[0][1] - steps[0][0] if steps else 0
        chained = (blocked and m >= 2 and steps[0][2:] == (0, m) and J == w + m * len(steps)
                   and all(c1 - c0 == m for c0, c1, _, _ in steps)
                   and all(s[2:] == t[:2] for t, s in zip(steps[:-1], steps[1:])))
        if chained:
            B = 4 * m
            n_loc = len(steps) * B * B  # [block-diagonal locals of levels 1..D] [poses of rows 0..J-1]
            Kb = np.zeros((2 * dim + 1, n_loc + 16 * w))
            st = []
            for k in range(w):
                for row, src in zip(coef[k], (1, 2, 0)):
                    Kb[row, n_loc + 16 * k:n_loc + 16 * k + 16] += K[k, src].reshape(4, 4).T.ravel()
            for l, (c0, c1, p0, _) in enumerate(steps):
                for a in range(m):
                    idx = (l * B * B + (4 * a + np.arange(4))[:, None] * B + 4 * a + np.arange(4)).ravel()
                    for row, src in zip(coef[c0 + a], (1, 2, 0)):
                        Kb[row, idx] += K[c0 + a, src].reshape(4, 4).T.ravel()
                st.append((np.dot, (l * B * B, (B, B)), (n_loc + 16 * p0, (B, 4)), (n_loc + 16 * c0, (B, 4))))
            return dict(K=Kb, buf=n_loc + 16 * J, loc=slice(0, n_loc + 16 * w), steps=tuple(st),
                        tt=(n_loc, (4 * J, 4)), const=const)
        # locals of the non-world rows, then the poses of all rows (the world rows': their locals)
        n_loc = 16 * (J - w)
        Kb = np.zeros((2 * dim + 1, 16 * J))
        for k in range(J):
            o = n_loc + 16 * k if k < w else 16 * (k - w)
            for row, src in zip(coef[k], (1, 2, 0)):
                Kb[row, o:o + 16] += K[k, src].reshape(4, 4).T.ravel()
        st = []
        for c0, c1, p0, p1 in steps:
            f = np.dot if c1 - c0 == 1 else np.matmul
            shp = (4, 4) if c1 - c0 == 1 else (c1 - c0, 4, 4)
            st.append((f, (16 * (c0 - w), shp), (n_loc + 16 * p0, shp), (n_loc + 16 * c0, shp)))
        return dict(K=Kb, buf=n_loc + 16 * J, loc=slice(0, 16 * J), steps=tuple(st), tt=(n_loc, (4 * J, 4)),
                    const=const)

    def _build_single(self, W_all: np.ndarray, half_all: np.ndarray, thr_all: np.ndarray,
                      kind_all: np.ndarray, n_box: int) -> None:
        """Tables of :meth:`_single_free`, the one-configuration path (``self._single``; None where the
        small-batch path is not used).

        Built from the tables of :meth:`_build_dense`: every obstacle as an affine map (columns of ``W_all``),
        its half extents ``half_all``, the squared thresholds ``thr_all`` (sphere, obstacle; -1: not
        checked), the kernel ``kind_all`` of each obstacle (0 box, 1 sphere, 2 capsule, 3 cylinder) and the
        number ``n_box`` of obstacle boxes (the sphere obstacles follow them). The tables hold:

        * ``K`` ``(2 J + 1, 16 J)``: the forward kinematics of the ``J`` rows of the plan
          (:meth:`RobotModel._fk_plan`) as one vector-matrix product ``[cos θ, sin θ, 1] @ K`` that gives
          the *transposed* local transform of every row, written into one buffer laid out as [locals of the
          non-world rows, world rows, world poses of the non-world rows], so that the world rows need no
          copy and the poses ``T_k^T`` end up contiguous; ``steps``: one 4x4 product per tree level;
        * ``C`` ``(rows, 4 J)``: every sphere centre, and every non-sphere primitive's centre, as a
          homogeneous point in its plan row's frame, so that ``X = C @ [T_0^T; ...; T_{J-1}^T]`` is every
          world centre in one product (no gather of poses); the rows that meet some obstacle come first;
        * ``W``: the obstacles that some row may meet, as one affine map (``[x, 1] @ W`` is ``x`` in every
          obstacle's frame), with the half extents ``half`` of the box kernel of :meth:`_dense_free`; exact
          finite cylinders (``cylinder_model="cylinder"``) keep their own kernel (``cyl``);
        * ``thr_env`` / ``thr_self``: the squared thresholds of :meth:`_dense_free` for the sphere rows and
          sphere pairs, followed by those of the centre-distance prefilters of :meth:`_dense_extras_hit`
          for the primitives (``env_desc`` / ``self_desc`` say which exact test each prefilter entry
          guards; :meth:`_single_extras_hit` runs those tests, unchanged).
        """
        self._single = None
        self._tls = threading.local()  # per-thread buffers of _single_free (dropped when pickled)
        D = self._dense
        if D is None or self._always_colliding:
            return
        plan = D["plan"]
        if not (plan["all_rev"] and plan["trivial"]):  # prismatic joints or joint multipliers: _dense_free
            return
        fk = self._single_fk_tables(plan, self.dim)
        J = len(plan["cols"])
        S = len(D["r_all"])
        ex = D["extras"]
        E = 0 if ex is None else len(ex["prims"])
        row_slot = np.concatenate([D["sph_slot"], [] if ex is None else ex["slots"]]).astype(np.int64)
        local = np.concatenate([D["Ch"][:, :, 0]] + ([] if ex is None else [ex["P"][:, :, 3]]))  # (S + E, 4)
        # the primitives' prefilters: (extra, obstacle) -> squared threshold and exact test; (row a, row b)
        # pairs (rows: spheres 0..S-1, primitives S..S+E-1) with their squared thresholds and exact tests
        nO_all = thr_all.shape[1]
        pre_env = np.full((E, nO_all), -1.0)
        env_test: dict = {}
        pre_self: list = []
        if ex is not None:
            sat = ex["sat"]
            if sat is not None:
                for i, e in enumerate(sat["eb"]):
                    for j, ob in enumerate(sat["ob"]):
                        if sat["thr_env"][i, j] >= 0:
                            pre_env[e, ob] = sat["thr_env"][i, j]
                            env_test[(int(e), int(ob))] = (
                                "sat_env", int(e), sat["ha_eb"][i].tolist(), sat["cb_env"][j].tolist(),
                                sat["Rb_env"][j].tolist(), sat["hb_env"][j].tolist())
                for k in range(len(sat["ra"])):
                    pre_self.append((S + sat["ra"][k], S + sat["rb"][k], sat["thr_rob"][k],
                                     ("sat_rob", int(sat["ra"][k]), int(sat["rb"][k]),
                                      sat["ha_ra"][k].tolist(), sat["hb_rb"][k].tolist())))
            for p, ps in enumerate(ex["point_sets"]):
                for k in range(len(ps["e"])):
                    e, j = int(ps["e"][k]), int(ps["j"][k])
                    # (primitive, obstacle sphere centre or robot sphere j, is a box, half extents, radius,
                    # half length, squared threshold)
                    test = ("point", e, None if ps["centres"] is None else ps["centres"][k].tolist(), j,
                            bool(ps["isbox"][k]), ps["h"][k].tolist(), float(ps["rc"][k]), float(ps["hl"][k]),
                            float(ps["thr"][k]))
                    if ps["centres"] is not None:  # obstacle sphere j (kind-local index)
                        pre_env[e, n_box + j] = ps["pre"][k]
                        env_test[(e, n_box + j)] = test
                    else:  # robot sphere j
                        pre_self.append((S + e, j, ps["pre"][k], test))
            fb = ex["fallback"]
            if fb is not None:
                for k in range(len(fb["ka"])):
                    pre_self.append((S + fb["ka"][k], S + fb["kb"][k], fb["pre"][k],
                                     ("fcl", int(fb["ka"][k]), int(fb["kb"][k]), bool(fb["isbox"][k]),
                                      fb["h"][k].tolist(), float(fb["rq2"][k]))))
        cols = np.flatnonzero((thr_all >= 0).any(axis=0) | (pre_env >= 0).any(axis=0))
        nO = len(cols)
        env_sph = np.flatnonzero((thr_all[:, cols] >= 0).any(axis=1))
        env_ext = np.flatnonzero((pre_env[:, cols] >= 0).any(axis=1))
        rest = np.setdiff1d(np.arange(S + E), np.concatenate([env_sph, S + env_ext]))
        is_const = np.array([fk["const"][k] is not None for k in row_slot], dtype=bool)
        # rows of X: those that meet obstacles, the other moving ones, then the constant ones (precomputed)
        order = np.concatenate([env_sph, S + env_ext, rest[~is_const[rest]], rest[is_const[rest]]])
        order = order.astype(np.int64)  # row k of X is item order[k]
        n_var = len(order) - int(is_const[rest].sum())
        row_of = np.empty(S + E, np.int64)
        row_of[order] = np.arange(S + E)
        C = np.zeros((n_var, 4 * J))
        X_const = np.zeros((S + E - n_var, 4))
        for k, it in enumerate(order):
            if k < n_var:
                C[k, 4 * row_slot[it]:4 * row_slot[it] + 4] = local[it]
            else:
                X_const[k - n_var] = fk["const"][row_slot[it]] @ local[it]
        n_env = len(env_sph) + len(env_ext)
        thr_env = np.concatenate([thr_all[env_sph][:, cols], pre_env[env_ext][:, cols]]).reshape(-1)
        env_desc = {}
        for r, e in enumerate(env_ext):
            for j, col in enumerate(cols):
                if (int(e), int(col)) in env_test:
                    env_desc[r * nO + j] = env_test[(int(e), int(col))]
        Wc = W_all[:, (3 * cols[:, None] + np.arange(3)).ravel()]
        cyl = np.flatnonzero(kind_all[cols] == 3)
        self._single = dict(
            n_cs=2 * self.dim + 1, cs=(slice(0, self.dim), slice(self.dim, 2 * self.dim)),
            K=fk["K"], buf=fk["buf"], loc=fk["loc"], tt=fk["tt"], steps=fk["steps"], const=fk["const"],
            C=C, n_var=n_var, X_const=X_const, n_env=n_env, W=Wc,
            half=np.tile(half_all[cols].reshape(-1), (n_env, 1)),
            zeros=np.zeros((n_env, 3 * nO)), thr_env=thr_env,
            n_env_sph=len(env_sph) * nO, nO=nO, cyl=cyl if len(cyl) else None,
            cyl_cols=(3 * cyl[:, None] + np.arange(3)).ravel(), cyl_r=half_all[cols][cyl, 0],
            cyl_hl=half_all[cols][cyl, 2],
            ia=np.concatenate([row_of[D["ia"]], row_of[[a for a, _, _, _ in pre_self]],
                               row_of[D["ib"]], row_of[[b for _, b, _, _ in pre_self]]]).astype(np.int64),
            thr_self=np.concatenate([D["thr_self"], np.array([t for _, _, t, _ in pre_self], float)]),
            n_self_sph=len(D["ia"]), extras=ex is not None, env_desc=env_desc,
            self_desc=[d for _, _, _, d in pre_self], sph_rows=row_of[:S], ext_rows=row_of[S:],
            ext_slot=np.asarray(row_slot[S:], np.int64))

    def _single_workspace(self) -> dict:
        """This thread's buffers of :meth:`_single_free` (made on a thread's first call): the arrays every
        product and kernel writes into and their views (the steps' operands included), so that the hot path
        allocates nothing and slices nothing. One per thread (``threading.local``): concurrent calls from
        several threads never share a buffer."""
        T = self._single
        nE, nO, nP = T["n_env"], T["nO"], len(T["ia"]) // 2
        nv = T["n_var"]
        ws = dict(cs=np.empty(T["n_cs"]), buf=np.zeros(T["buf"]),
                  X=np.concatenate([np.empty((nv, 4)), T["X_const"]]),
                  L=np.empty((nE, 3 * nO)), s2=np.empty(nE * nO),
                  fe=np.empty(nE * nO, dtype=bool), dd=np.empty((2 * nP, 4)), ss=np.empty(nP),
                  fs=np.empty(nP, dtype=bool))
        c_, s_ = T["cs"]
        ws["cs"][-1] = 1.0
        buf = ws["buf"]
        view = lambda spec: buf[spec[0]:spec[0] + int(np.prod(spec[1]))].reshape(spec[1])  # noqa: E731
        ws.update(cos=ws["cs"][c_], sin=ws["cs"][s_], locals=buf[T["loc"]],
                  steps=tuple((f, view(a), view(b), view(c)) for f, a, b, c in T["steps"]),
                  TT=view(T["tt"]), Xv=ws["X"][:nv], Xe=ws["X"][:nE], L3=ws["L"].reshape(-1, 3),
                  da=ws["dd"][:nP], db=ws["dd"][nP:])
        return ws

    def _single_free(self, q: np.ndarray) -> bool:
        """Whether one configuration (a validated float64 ``(dim,)`` array inside the limits) is free, on
        the tables of :meth:`_build_single`: the tests of :meth:`_dense_free` in about 25 numpy calls into
        this thread's buffers (:meth:`_single_workspace`), stopping at the first test that finds a
        collision."""
        T = self._single
        try:
            ws = self._tls.ws
        except AttributeError:
            ws = self._tls.ws = self._single_workspace()
        np.cos(q, out=ws["cos"])  # revolute joints, multipliers 1, offsets 0 (_build_single)
        np.sin(q, out=ws["sin"])
        np.dot(ws["cs"], T["K"], out=ws["locals"])  # the transposed local transforms of all plan rows
        for f, a, b, c in ws["steps"]:  # one product per tree level
            f(a, b, out=c)
        TT = ws["TT"]  # (4 J, 4): the transposed world poses of the plan rows
        X = ws["X"]  # (rows, 4): homogeneous world centres (the constant ones filled in once)
        np.dot(T["C"], TT, out=ws["Xv"])
        env_idx = self_idx = None
        n_env = T["n_env"]
        if n_env:
            Xe = ws["Xe"]
            L = np.dot(Xe, T["W"], out=ws["L"])  # (rows, 3 O): every centre in every obstacle frame
            if T["cyl"] is not None:  # exact finite cylinders: their own kernel, before |.|
                Lc = L[:, T["cyl_cols"]].reshape(n_env, -1, 3)
                dr = np.maximum(np.hypot(Lc[..., 0], Lc[..., 1]) - T["cyl_r"], 0.0)
                dz = np.maximum(np.abs(Lc[..., 2]) - T["cyl_hl"], 0.0)
            np.abs(L, out=L)
            np.subtract(L, T["half"], out=L)  # (full-size operands: broadcasting costs more than the work)
            np.maximum(L, T["zeros"], out=L)
            np.square(L, out=L)
            # squared distances to boxes; spheres and capsules are boxes of half extents 0 and (0, 0, L/2)
            s2 = np.dot(ws["L3"], _ONES3, out=ws["s2"])
            if T["cyl"] is not None:
                s2.reshape(n_env, -1)[:, T["cyl"]] = dr * dr + dz * dz
            flag = np.less(s2, T["thr_env"], out=ws["fe"])
            if np.count_nonzero(flag):
                if not T["extras"]:
                    return False
                n = T["n_env_sph"]
                if np.count_nonzero(flag[:n]):
                    return False
                env_idx = np.flatnonzero(flag[n:]).tolist()
        if len(T["ia"]):
            X.take(T["ia"], 0, out=ws["dd"])  # both ends of every pair
            d = np.subtract(ws["da"], ws["db"], out=ws["da"])  # homogeneous: the 4th coordinate is 0
            np.square(d, out=d)
            flag = np.less(np.dot(d, _ONES4, out=ws["ss"]), T["thr_self"], out=ws["fs"])
            if np.count_nonzero(flag):
                if not T["extras"]:
                    return False
                n = T["n_self_sph"]
                if np.count_nonzero(flag[:n]):
                    return False
                self_idx = np.flatnonzero(flag[n:]).tolist()
        if env_idx or self_idx:
            return not self._single_extras_hit(X, TT, env_idx or (), self_idx or ())
        return True

    def _single_extras_hit(self, X: np.ndarray, TT: np.ndarray, env_idx, self_idx) -> bool:
        """Whether a non-sphere primitive collides, for one configuration whose primitives' prefilters fired
        at entries ``env_idx`` / ``self_idx`` of :meth:`_build_single`'s tables: the exact tests of
        :meth:`_dense_extras_hit` (separating axes, point-box and point-cylinder distances, fcl) on those
        pairs only (every other pair is rejected by the same prefilter there), in plain Python floats."""
        T = self._single
        P = self._dense["extras"]["P"]
        poses: dict = {}

        def pose(e):  # world centre (3 floats) and axes (3x3 nested list, columns = axes) of primitive e
            if e not in poses:
                k = int(T["ext_slot"][e])
                R = TT[4 * k:4 * k + 3, :3].T
                poses[e] = (X[T["ext_rows"][e], :3].tolist(), np.dot(R, P[e, :3, :3]).tolist())
            return poses[e]

        fcl_tests = []
        for test in [T["env_desc"][i] for i in env_idx] + [T["self_desc"][k] for k in self_idx]:
            kind = test[0]
            if kind == "sat_env":
                c, A = pose(test[1])
                if sat_overlap_one(c, A, test[2], test[3], test[4], test[5]):
                    return True
            elif kind == "sat_rob":
                (ca, Aa), (cb, Ab) = pose(test[1]), pose(test[2])
                if sat_overlap_one(ca, Aa, test[3], cb, Ab, test[4]):
                    return True
            elif kind == "point":
                _, e, x, j, isbox, h, rc, hl, thr = test
                c, A = pose(e)
                if x is None:
                    x = X[T["sph_rows"][j], :3].tolist()
                d0, d1, d2 = x[0] - c[0], x[1] - c[1], x[2] - c[2]
                loc = [d0 * A[0][i] + d1 * A[1][i] + d2 * A[2][i] for i in range(3)]  # A^T (x - c)
                if isbox:
                    s2 = sum(max(abs(loc[i]) - h[i], 0.0) ** 2 for i in range(3))
                else:
                    dr = max(math.hypot(loc[0], loc[1]) - rc, 0.0)
                    dz = max(abs(loc[2]) - hl, 0.0)
                    s2 = dr * dr + dz * dz
                if s2 < thr:
                    return True
            else:
                fcl_tests.append(test)
        prims = self._dense["extras"]["prims"]
        for _, a, b, isbox, h, rq2 in fcl_tests:  # (box, other) / (other, other): exact prefilter, then fcl
            (ca, Aa), (cb, Ab) = pose(a), pose(b)
            d = [cb[i] - ca[i] for i in range(3)]
            loc = [d[0] * Aa[0][i] + d[1] * Aa[1][i] + d[2] * Aa[2][i] for i in range(3)]
            if isbox:
                s2 = sum(max(abs(loc[i]) - h[i], 0.0) ** 2 for i in range(3))
            else:
                s2 = loc[0] * loc[0] + loc[1] * loc[1] + loc[2] * loc[2]
            if s2 < rq2 and self._fcl_pairs(prims[a], np.array(ca)[:, None], np.array(Aa)[:, :, None],
                                            [("prim", prims[b])],
                                            (np.array(cb)[:, None], np.array(Ab)[:, :, None]))[0]:
                return True
        return False

    def _build_dense_extras(self):
        """Tables of the non-sphere primitives for the dense path: None if there are none, False if some pair
        needs the fcl fallback against obstacles (then the dense path is not used)."""
        E = [(bi, e, prim, P) for bi, b in enumerate(self._bodies) for e, (prim, P) in enumerate(b["extras"])]
        if not E:
            return None
        obs = self._obs
        gid = {(bi, e): k for k, (bi, e, _, _) in enumerate(E)}
        env_bb, env_bs = [], []  # (extra id, obstacle kind-local index)
        for k, (bi, e, prim, P) in enumerate(E):
            b = self._bodies[bi]
            if b["static"]:
                continue
            for kind, idx in b["obs_by_kind"].items():
                if prim.kind == "box" and kind == "box":
                    env_bb += [(k, int(i)) for i in idx]
                elif prim.kind in ("box", "cylinder") and kind == "sphere":
                    env_bs += [(k, int(i)) for i in idx]
                else:
                    return False
        xs, xx = [], []  # extra-vs-sphere (extra id, global sphere index); extra-vs-extra (id, id)
        offs = np.cumsum([0] + [len(b["C"]) for b in self._bodies])
        for pr in self._pairs:
            if pr["static"]:
                continue
            for side, e, other, t in pr["extras"]:
                holder, partner = (pr["a"], pr["b"]) if side == "a" else (pr["b"], pr["a"])
                if other == "sphere":
                    xs.append((gid[(holder, e)], int(offs[partner] + t)))
                else:
                    xx.append((gid[(holder, e)], gid[(partner, t)]))
        roots = np.array([self._bodies[bi]["root"] for bi, _, _, _ in E], dtype=np.int64)
        P = np.array([P for _, _, _, P in E])
        prims = [prim for _, _, prim, _ in E]
        dt = self.dtype
        # one separating-axis batch: robot box vs obstacle box, robot box vs robot box
        bb = [(ka, kb) for ka, kb in xx if prims[ka].kind == "box" and prims[kb].kind == "box"]
        sa = [k for k, _ in env_bb] + [a for a, _ in bb]
        n_env = len(env_bb)
        sat = None
        if sa:
            ha = np.array([prims[k].half_extents for k in sa]) + max(self.padding, 0)
            hb = np.array([obs.box_h[o] for _, o in env_bb] + [prims[b].half_extents for _,
                                                               b in bb]).reshape(-1, 3)
            sat = dict(a=np.array(sa, np.int64), b_rob=np.array([b for _, b in bb], np.int64), n_env=n_env,
                       cb_env=obs.box_c[[o for _, o in env_bb]].astype(dt).reshape(-1, 3),
                       Rb_env=obs.box_R[[o for _, o in env_bb]].astype(dt).reshape(-1, 3, 3),
                       ha=ha.astype(dt), hb=hb.astype(dt))
        return dict(E=E, roots=roots, P=P, env_bb=np.array(env_bb, np.int64).reshape(-1, 2),
                    env_bs=np.array(env_bs, np.int64).reshape(-1, 2),
                    xs=np.array(xs, np.int64).reshape(-1, 2),
                    xx=xx, prims=prims, sat=sat)

    def _small_extras_tables(self, ex: dict, slot: dict) -> dict:
        """float64 index tables of the non-sphere primitives for :meth:`_dense_extras_hit` (from
        :meth:`_build_dense_extras`, whose rows index the primitives ``E``)."""
        prims = ex["prims"]
        o = self._obs
        pad = self.padding
        # separating-axis tests, each behind an exact, conservative prefilter (boxes that intersect have the
        # bounding sphere of one within reach of the other): robot box centre vs obstacle box (squared
        # distance < |h_a|^2) and robot box vs robot box (centre distance < |h_a| + |h_b|)
        sat = None
        env_bb = ex["env_bb"]
        bbx = [(ka, kb) for ka, kb in ex["xx"] if prims[ka].kind == "box" and prims[kb].kind == "box"]
        if len(env_bb) or bbx:
            pmax = max(pad, 0.0)
            ha = {k: np.asarray(prims[k].half_extents, float) + pmax for k in range(len(prims))
                  if prims[k].kind == "box"}
            rho = {k: float(np.linalg.norm(h)) + 1e-9 for k, h in ha.items()}
            eb = sorted({int(k) for k, _ in env_bb})
            ob = sorted({int(o) for _, o in env_bb})
            Wb = np.zeros((4, 3 * len(ob)))
            for j, oi in enumerate(ob):
                R, c = o.box_R[oi].astype(float), o.box_c[oi].astype(float)
                Wb[:3, 3 * j:3 * j + 3] = R
                Wb[3, 3 * j:3 * j + 3] = -(R.T @ c)
            thr = -np.ones((len(eb), len(ob)))
            for k, oi in env_bb:
                thr[eb.index(int(k)), ob.index(int(oi))] = rho[int(k)] ** 2
            sat = dict(eb=np.array(eb, np.int64), ob=np.array(ob, np.int64), Wb=Wb,
                       hb_env=o.box_h.astype(float)[ob].reshape(-1, 3), thr_env=thr,
                       cb_env=o.box_c.astype(float)[ob].reshape(-1, 3),
                       Rb_env=o.box_R.astype(float)[ob].reshape(-1, 3, 3),
                       ha_eb=np.array([ha[k] for k in eb]).reshape(-1, 3),
                       ra=np.array([a for a, _ in bbx], np.int64), rb=np.array([b for _, b in bbx], np.int64),
                       ha_ra=np.array([ha[a] for a, _ in bbx]).reshape(-1, 3),
                       hb_rb=np.array([prims[b].half_extents for _, b in bbx], float).reshape(-1, 3),
                       thr_rob=np.array([(rho[a] + np.linalg.norm(prims[b].half_extents) + 1e-9) ** 2
                                         for a, b in bbx]))
        # (extra ids, obstacle-sphere or robot-sphere index, is_obstacle, per-kind selections)
        point_sets = []
        for rows, is_obs in ((ex["env_bs"], True), (ex["xs"], False)):
            if not len(rows):
                continue
            e, j = rows[:, 0], rows[:, 1]
            kinds = np.array([prims[k].kind for k in e])
            if is_obs:
                centres = o.sph_c[j].astype(float)
                rr = o.sph_r[j].astype(float)
            else:
                centres = None
                rr = self._dense_r_all()[j]
            rho = np.array([prims[k].bounding_radius for k in e], dtype=float)
            point_sets.append(dict(
                e=e, j=j, centres=centres, thr=(rr + pad) ** 2, isbox=kinds == "box",
                pre=(rho + rr + pad + 1e-9) ** 2,  # centre within reach of the primitive's bounding sphere
                h=np.array([prims[k].half_extents if prims[k].kind == "box" else np.zeros(3) for k in e],
                           dtype=float).reshape(-1, 3),
                rc=np.array([prims[k].radius for k in e], dtype=float),
                hl=np.array([prims[k].length / 2 for k in e], dtype=float)))
        bo = []
        for ka, kb in ex["xx"]:
            if prims[ka].kind == "box" and prims[kb].kind == "box":
                continue
            bo.append((kb, ka) if prims[ka].kind != "box" else (ka, kb))
        fallback = None
        # a box padded by p per side reaches sqrt(3) p beyond its corners
        padc = 2.0 * pad if pad > 0 else pad
        if bo:
            ka = np.array([a for a, _ in bo])
            kb = np.array([b for _, b in bo])
            fallback = dict(pairs=bo, ka=ka, kb=kb, isbox=np.array([prims[a].kind == "box" for a in ka]),
                            h=np.array([prims[a].half_extents if prims[a].kind == "box" else np.zeros(3)
                                        for a in ka]),
                            rq2=(np.array([prims[b].bounding_radius + (0 if prims[a].kind == "box" else
                                                                       prims[a].bounding_radius)
                                           for a, b in bo]) + padc) ** 2,
                            pre=(np.array([prims[a].bounding_radius + prims[b].bounding_radius for a,
                                           b in bo])
                                 + max(padc, 0.0) + 1e-9) ** 2)
        plan = self.robot._fk_plan(self._fk_links, self.base_pose)
        return dict(slots=_rows(plan, [slot[int(li)] for li in ex["roots"]]), P=ex["P"].astype(float),
                    prims=prims, sat=sat, point_sets=point_sets, fallback=fallback)

    def _dense_r_all(self) -> np.ndarray:
        return np.concatenate([b["radii"] for b in self._bodies]).astype(float)

    def _dense_extras_hit(self, D, Ts, Xh) -> np.ndarray:
        """bool[n]: a non-sphere primitive collides (obstacle boxes and spheres, robot spheres, other
        primitives); small-batch path, float64, precomputed tables (:meth:`_small_extras_tables`)."""
        n = Ts.shape[0]
        TE = np.matmul(Ts[:, D["slots"]], D["P"])  # (n, E, 4, 4) world poses of the primitives
        hit = np.zeros(n, dtype=bool)
        sat = D["sat"]
        if sat is not None:
            # (configuration, robot box centre, axes, half extents, other centre, axes, half extents)
            cand = []
            if len(sat["eb"]):
                Te = TE[:, sat["eb"]]
                loc = np.matmul(Te[:, :, :, 3], sat["Wb"]).reshape(n, len(sat["eb"]), len(sat["ob"]), 3)
                q = np.abs(loc)
                q -= sat["hb_env"]
                np.maximum(q, 0.0, out=q)
                ni, ei, oi = np.nonzero(np.einsum("nkoi,nkoi->nko", q, q) < sat["thr_env"])
                if len(ni):
                    Ta = Te[ni, ei]
                    cand.append((ni, Ta[:, :3, 3], Ta[:, :3, :3], sat["ha_eb"][ei], sat["cb_env"][oi],
                                 sat["Rb_env"][oi], sat["hb_env"][oi]))
            if len(sat["ra"]):
                Ta_, Tb_ = TE[:, sat["ra"]], TE[:, sat["rb"]]
                dlt = Ta_[:, :, :3, 3] - Tb_[:, :, :3, 3]
                ni, ki = np.nonzero(np.einsum("nki,nki->nk", dlt, dlt) < sat["thr_rob"])
                if len(ni):
                    Ta, Tb = Ta_[ni, ki], Tb_[ni, ki]
                    cand.append((ni, Ta[:, :3, 3], Ta[:, :3, :3], sat["ha_ra"][ki], Tb[:, :3, 3],
                                 Tb[:, :3, :3],
                                 sat["hb_rb"][ki]))
            for ni, ca, Ra, ha, cb, Rb, hb in cand:
                hit[ni[sat_overlap(ca, Ra, ha, cb, Rb, hb)]] = True
        for ps in D["point_sets"]:  # box / cylinder primitives vs obstacle or robot spheres
            Te = TE[:, ps["e"]]
            pts = ps["centres"][None] if ps["centres"] is not None else Xh[:, ps["j"], :3]
            d = pts - Te[:, :, :3, 3]  # (n, K, 3)
            ni, ki = np.nonzero(np.matmul(d * d, _ONES3) < ps["pre"])  # exact test only within reach
            if len(ni) == 0:
                continue
            loc = np.matmul(d[ni, ki][:, None, :], Te[ni, ki, :3, :3])[:, 0]  # A^T (x - c), (K', 3)
            isb = ps["isbox"][ki]
            s2 = np.empty(len(ni))
            if isb.any():
                q = np.maximum(np.abs(loc[isb]) - ps["h"][ki[isb]], 0.0)
                s2[isb] = (q * q).sum(-1)
            if not isb.all():
                L, kc = loc[~isb], ki[~isb]
                dr = np.maximum(np.hypot(L[:, 0], L[:, 1]) - ps["rc"][kc], 0.0)
                dz = np.maximum(np.abs(L[:, 2]) - ps["hl"][kc], 0.0)
                s2[~isb] = dr * dr + dz * dz
            hit[ni[s2 < ps["thr"][ki]]] = True
        fb = D["fallback"]
        if fb is not None:  # (box, other) / (other, other): exact bounding-sphere prefilter, then fcl
            prims = D["prims"]
            Ta, Tb_ = TE[:, fb["ka"]], TE[:, fb["kb"]]
            dlt = Tb_[:, :, :3, 3] - Ta[:, :, :3, 3]
            ni, pi = np.nonzero(np.matmul(dlt * dlt, _ONES3) < fb["pre"])  # bounding spheres within reach
            if len(ni):
                loc = np.matmul(dlt[ni, pi][:, None, :], Ta[ni, pi, :3, :3])[:, 0]
                q = np.maximum(np.abs(loc) - fb["h"][pi], 0.0)
                s2 = np.where(fb["isbox"][pi], (q * q).sum(-1), (loc * loc).sum(-1))
                keep = (s2 < fb["rq2"][pi]) & ~hit[ni]
                ni, pi = ni[keep], pi[keep]
            for i, k in zip(ni, pi):
                if hit[i]:
                    continue
                a, b = fb["pairs"][k]
                hit[i] = self._fcl_pairs(prims[a], TE[i, a, :3, 3][:, None], TE[i, a, :3, :3][:, :, None],
                                         [("prim", prims[b])],
                                         (TE[i, b, :3, 3][:, None], TE[i, b, :3, :3][:, :, None]))[0]
        return hit

    def _coarse_tables(self):
        """Per obstacle kind: the obstacles any moving body may hit, and the (body, obstacle) mask."""
        if "_ct" not in self.__dict__:
            mb = [bi for bi, b in enumerate(self._bodies) if not b["static"] and b["obs_by_kind"]]
            tables = {}
            for kind in ("box", "sphere", "capsule", "cylinder"):
                U = sorted({int(i) for bi in mb for i in self._bodies[bi]["obs_by_kind"].get(kind, ())})
                if not U:
                    continue
                pos = {o: j for j, o in enumerate(U)}
                M = np.zeros((len(U), len(mb)), dtype=bool)
                for j, bi in enumerate(mb):
                    for o in self._bodies[bi]["obs_by_kind"].get(kind, ()):
                        M[pos[int(o)], j] = True
                tables[kind] = (np.array(U, dtype=np.int64), M[:, :, None])
            br = np.array([self._bodies[bi]["br"] for bi in mb], dtype=self.dtype)[None, :, None]
            self._ct = (mb, tables, br)
        return self._ct

    def _env_all(self, frames, free):
        """Environment pass of all moving bodies: one coarse test of every body's bounding sphere against
        every obstacle per kind, then the fine pass per body on the flagged (configuration, obstacle)
        pairs."""
        mb, tables, br = self._coarse_tables()
        if not mb:
            return free
        obs = self._obs
        pad = self.dtype(self.padding)
        n = free.shape[0]
        C = np.stack([self._body_center(self._bodies[bi], frames) for bi in mb], axis=1)  # (3, Bm, n)
        Cf = C.reshape(3, -1)
        for kind, (U, M) in tables.items():
            s, ro = obs.sqdist(kind, Cf, U, dense=True)  # (O, Bm * n)
            s = s.reshape(len(U), len(mb), n)
            thr = (ro[..., None] if np.ndim(ro) else ro) + br + pad
            F = (s < thr * thr) & M
            F &= free
            o_i, b_i, k_i = np.nonzero(F)
            if len(k_i) == 0:
                continue
            for j in np.unique(b_i):
                sel = b_i == j
                b = self._bodies[mb[j]]
                oo, kk = U[o_i[sel]], k_i[sel]
                live = free[kk]
                oo, kk = oo[live], kk[live]
                if len(kk) == 0:
                    continue
                if len(b["C"]):
                    X = self._body_points(b, frames, kk)
                    s2, ro2 = obs.sqdist(kind, X, oo, dense=False)  # (S, F)
                    t2 = ro2 + b["r"][:, None] + pad
                    hit = np.any(s2 < t2 * t2, axis=0)
                    free[kk[hit]] = False
                for prim, P in b["extras"]:
                    live = free[kk]
                    hit = self._extra_vs_obstacles(b, prim, P, frames, kk[live], kind, oo[live])
                    free[kk[live][hit]] = False
        return free

    def _chunk(self, Q):
        n = Q.shape[0]
        frames = self._body_frames(Q)
        free = np.ones(n, dtype=bool)
        free = self._env_all(frames, free)
        pairs = [pr for pr in self._pairs if not pr["static"]]
        if not pairs:
            return free
        cols = np.flatnonzero(free)
        if len(cols) == 0:
            return free
        # coarse pass over all body pairs at once
        C = np.stack([self._body_center(b, frames)[:, cols] for b in self._bodies])  # (B, 3, K)
        pa = np.array([pr["a"] for pr in pairs])
        pb = np.array([pr["b"] for pr in pairs])
        d = C[pa] - C[pb]
        s = np.einsum("pik,pik->pk", d, d)
        thr = self._body_br[pa] + self._body_br[pb] + self.dtype(self.padding)
        flag = s < (thr * thr)[:, None]
        for k in np.flatnonzero(flag.any(axis=1)):
            tab = pairs[k].get("table")
            if tab is not None:  # drop configurations in provably free cells of the joints between the bodies
                qd = Q[cols][:, tab["dofs"]]
                idx = np.rint((qd - tab["lo"]) / tab["step"]).astype(np.int64)
                np.clip(idx, 0, np.array(tab["shape"]) - 1, out=idx)
                # the table covers the limits only
                inside = np.all((qd >= tab["lo"]) & (qd <= tab["hi"]), axis=1)
                flag[k] &= ~(tab["free"][np.ravel_multi_index(idx.T, tab["shape"])] & inside)
            sel = np.flatnonzero(flag[k] & free[cols])
            if len(sel) == 0:
                continue
            sub = cols[sel]
            free[sub] = self._self_pair(pairs[k], frames, sub, free, coarse=False)
        return free

    # --------------------------------------------------------------------------------------------------------
    def motion_bound(self) -> float:
        """``L``: no point of the robot's geometry moves farther than ``L l`` along a joint-space path of
        length ``l`` (Euclidean; metres per configuration unit; configuration-independent).

        For a body ``b`` and a revolute joint ``j`` above it, a point ``x`` of ``b`` moves at speed
        ``|dq_j| dist(x, axis_j) <= |dq_j| r_{j,b}``, with ``r_{j,b}`` the sum of the joint offsets ``|t|``
        below ``j`` on the chain to ``b`` plus the radius of ``b``'s geometry about its frame origin (the
        joint's origin lies on its axis); a prismatic joint moves it at ``|dq_j|``, and lengthens the lever
        arms above it by at most its travel. Summed per degree of freedom (mimic joints add their multiplier)
        and bounded by Cauchy-Schwarz: ``|dx| <= sqrt(sum_dof r_dof^2) |dq|``; ``L`` is the largest over the
        bodies. Used by :func:`gcsbridge.verification.certify_trajectory`.
        """
        rb = self.robot
        span = np.abs(np.asarray(self.upper, float) - np.asarray(self.lower, float))
        best = 0.0
        for b in self._bodies:
            chain = self._chain_to(b["root"])
            own = float(np.linalg.norm(b["bc"])) + float(b["br"])
            per_dof = np.zeros(rb.dim)
            for k, st in enumerate(chain):
                if st.kind == "fixed" or st.dof < 0:
                    continue
                below = chain[k + 1:]
                if st.kind == "revolute":
                    arm = own + sum(float(np.linalg.norm(x.t)) for x in below)
                    arm += sum(float(span[x.dof]) * abs(x.multiplier) for x in below
                               if x.kind == "prismatic" and x.dof >= 0)
                else:
                    arm = 1.0
                per_dof[st.dof] += abs(st.multiplier) * arm
            best = max(best, float(np.linalg.norm(per_dof)))
        return best

    def padded(self, extra: float) -> "SphereRobotChecker":
        """The same checker with ``padding + extra`` (a new checker, kept for the next call with the same
        ``extra``; this one is unchanged)."""
        extra = check_scalar(extra, "extra padding")
        cache = self.__dict__.setdefault("_padded_cache", {})
        if extra not in cache:
            cache.clear()  # one padded copy at a time (each holds its own tables)
            cache[extra] = self._make_padded(extra)
        return cache[extra]

    def _make_padded(self, extra: float) -> "SphereRobotChecker":
        return SphereRobotChecker(
            self.robot, self.obstacles, padding=self.padding + extra, self_collision=self.self_collision,
            cylinder_model=self.cylinder_model, resolution=self.resolution, base_pose=self.base_pose,
            dtype=self.dtype, chunk_size=self.chunk_size, lower=self.lower, upper=self.upper,
            check_limits=self.check_limits,
            ignored_obstacle_links=sorted(self.ignored_obstacle_links))

    # --------------------------------------------------------------------------------------------------------
    def sphere_centers(self, Q) -> tuple[np.ndarray, np.ndarray]:
        """World centres ``(N, S, 3)`` and radii ``(S,)`` of all robot spheres (body order), float64."""
        Q = self.robot.validate_configs(Q, check_limits=False)
        R, p = self.robot._fk_soa(Q, np.float64, self.base_pose)
        Xs, rs = [], []
        for b in self._bodies:
            X = np.matmul(b["centers"], R[b["root"]]) + p[b["root"]][:, None, :]
            Xs.append(X)
            rs.append(b["radii"])
        return np.concatenate(Xs, axis=1).transpose(2, 1, 0), np.concatenate(rs)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state.pop("_tls", None)  # per-thread buffers: neither picklable nor to be shared by copies
        state.pop("_padded_cache", None)  # a padded copy is rebuilt on demand, not shipped to workers
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._tls = threading.local()

    def __repr__(self) -> str:
        return (f"SphereRobotChecker({self.robot.name!r}, {len(self.obstacles)} obstacles, "
                f"padding={self.padding}, "
                f"self_collision={self.self_collision}, cylinder_model={self.cylinder_model!r}, "
                f"dtype={np.dtype(self.dtype).name})")


def _rows(plan: dict, slots) -> np.ndarray:
    """Rows of :meth:`RobotModel._fk_fast` (``raw=True``) holding the poses of the plan's links ``slots``."""
    slots = np.asarray(slots, dtype=np.int64)
    return slots if plan["rows"] is None else plan["rows"][slots]
