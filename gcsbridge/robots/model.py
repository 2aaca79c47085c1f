"""Robot models: URDF (+ SRDF) parsing with yourdfpy, batched forward kinematics, collision primitives.

:func:`load_robot` returns a :class:`RobotModel`: the kinematic tree (revolute, continuous, prismatic and
fixed joints with arbitrary origins and axes; mimic joints), joint and velocity limits, the collision
primitives of every link (spheres, boxes, cylinders, capsules, meshes) and the link pairs checked for
self-collision (those an SRDF does not disable, or, without SRDF, all pairs of links not connected by a
joint).

Forward kinematics is batched numpy: :meth:`RobotModel.fk` computes the world pose of every link for ``N``
configurations at once. Each joint's constant origin rotation is folded with the rotation that maps its axis
to ``z`` at load time, so one joint costs one constant 3x3 product and one planar rotation of two columns,
evaluated on length-``N`` vectors (structure-of-arrays layout ``(link, 3, 3, N)``).
"""

from __future__ import annotations

import dataclasses
import os
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..errors import FileFormatError, InvalidInputError
from ..geometry import axis_frame, quat_wxyz_to_rotation
from ..typing import as_rng

__all__ = ["RobotModel", "CollisionPrimitive", "load_robot", "robot_names", "robot_data_path", "as_pose"]

_BUILTIN = {
    "panda": ("panda", "panda_spherized.urdf", "panda.srdf", "panda_meshes.urdf"),
    "iiwa14": ("iiwa14", "iiwa14_primitives.urdf", "iiwa14.srdf", None),
    "dual_iiwa14": ("dual_iiwa14", "dual_iiwa14_primitives.urdf", "dual_iiwa14.srdf", None),
    "dual_panda": ("dual_panda", "dual_panda_spherized.urdf", "dual_panda.srdf", "dual_panda_meshes.urdf"),
}


def robot_names() -> list[str]:
    """Names accepted by :func:`load_robot`: ``["panda", "iiwa14", "dual_iiwa14", "dual_panda"]``."""
    return list(_BUILTIN)


def robot_data_path(*parts: str) -> Path:
    """Path of a file shipped in ``gcsbridge/robots/data/``."""
    return Path(str(resources.files("gcsbridge.robots").joinpath("data", *parts)))


@dataclasses.dataclass(frozen=True)
class CollisionPrimitive:
    """One collision geometry of a link, in the link frame.

    Attributes
    ----------
    link : str
        Link name.
    kind : str
        ``"sphere" | "box" | "cylinder" | "capsule" | "mesh"``.
    origin : numpy.ndarray, shape (4, 4)
        Pose of the primitive in the link frame (cylinders and capsules along the local ``z`` axis).
    radius : float
        Sphere / cylinder / capsule radius (m); 0 otherwise.
    half_extents : numpy.ndarray or None
        Box half side lengths (m).
    length : float
        FULL cylinder length or capsule segment length (m); 0 otherwise.
    mesh : str or None
        Absolute mesh file name; ``scale`` its scale.
    """

    link: str
    kind: str
    origin: np.ndarray
    radius: float = 0.0
    half_extents: np.ndarray | None = None
    length: float = 0.0
    mesh: str | None = None
    scale: tuple = (1.0, 1.0, 1.0)

    @property
    def bounding_radius(self) -> float:
        """Radius of a sphere about ``origin[:3, 3]`` containing the primitive (inf for meshes)."""
        if self.kind == "sphere":
            return self.radius
        if self.kind == "box":
            return float(np.linalg.norm(self.half_extents))
        if self.kind == "cylinder":
            return float(np.hypot(self.radius, self.length / 2))
        if self.kind == "capsule":
            return self.radius + self.length / 2
        return float("inf")


def as_pose(pose) -> np.ndarray:
    """A 4x4 homogeneous transform from ``None`` (identity), a 4x4 array, ``(xyz, quat_wxyz)``, a 3-vector
    (pure translation), or a mapping with ``xyz``/``position``/``translation`` and optional ``quat_wxyz``."""
    if pose is None:
        return np.eye(4)
    if isinstance(pose, Mapping):
        xyz = next((pose[k] for k in ("xyz", "position", "translation", "center") if k in pose),
                   (0.0, 0.0, 0.0))
        quat = pose.get("quat_wxyz", (1.0, 0.0, 0.0, 0.0))
        pose = (xyz, quat)
    if isinstance(pose, (tuple, list)) and len(pose) == 2:
        xyz = np.asarray(pose[0], dtype=float)
        if xyz.shape != (3,) or not np.all(np.isfinite(xyz)):
            raise InvalidInputError(f"base pose translation must be 3 finite numbers, got {pose[0]!r}")
        T = np.eye(4)
        T[:3, :3] = quat_wxyz_to_rotation(pose[1])
        T[:3, 3] = xyz
        return T
    arr = np.asarray(pose, dtype=float)
    if arr.shape == (3,):
        T = np.eye(4)
        T[:3, 3] = arr
        arr = T
    if arr.shape != (4, 4) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"base pose must be a finite 4x4 transform, got shape {arr.shape}")
    R = arr[:3, :3]
    if (not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) < 0
            or not np.allclose(arr[3], [0, 0, 0, 1])):
        raise InvalidInputError("base pose: the 4x4 transform is not a rigid motion")
    return arr.copy()


@dataclasses.dataclass(frozen=True)
class _JointStep:
    link: int  # child link index
    parent: int  # parent link index
    kind: str  # "revolute" | "prismatic" | "fixed"
    M: np.ndarray  # revolute: R_origin @ A ; others: R_origin
    At: np.ndarray | None  # revolute: A^T (None if identity)
    t: np.ndarray  # origin translation
    axis: np.ndarray  # prismatic axis (child frame)
    dof: int  # index into q (-1 if fixed); for mimic, the mimicked dof
    multiplier: float
    offset: float


class RobotModel:
    """A kinematic tree with collision primitives and self-collision pairs; batched forward kinematics.

    Build with :func:`load_robot`. Attributes (read-only by convention): ``name``, ``urdf_path``,
    ``srdf_path``, ``mesh_urdf_path`` (a mesh-geometry twin, for :class:`~gcsbridge.collision.FclChecker`, or
    None), ``link_names`` (topological order, root first), ``base_link``, ``joint_names`` (the actuated
    joints, in URDF order = the configuration order), ``dim``, ``lower``, ``upper`` (rad or m),
    ``velocity_limits`` (rad/s or m/s; inf if absent), ``primitives`` (tuple of :class:`CollisionPrimitive`),
    ``collision_link_pairs`` (sorted pairs of link names checked for self-collision, both having geometry),
    ``static_links`` (links rigidly attached to the root).
    """

    def __init__(self, urdf, *, name: str, urdf_path: str | None, srdf_path: str | None = None,
                 mesh_urdf_path: str | None = None) -> None:
        self.name = name
        self.urdf_path = urdf_path
        self.srdf_path = srdf_path
        self.mesh_urdf_path = mesh_urdf_path
        robot = urdf.robot
        links = [lk.name for lk in robot.links]
        if not links or any(not n for n in links):
            raise FileFormatError(f"URDF {urdf_path!r}: every <link> needs a name (found {len(links)} links)")
        if len(set(links)) != len(links):
            raise FileFormatError(f"URDF {urdf_path!r}: duplicate link names")
        link_set = set(links)
        joints = list(robot.joints)
        child_of: dict[str, object] = {}
        for j in joints:
            for role in ("parent", "child"):
                ln = getattr(j, role)
                if ln not in link_set:
                    raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} names {role} link {ln!r}, "
                                          "which is not defined")
            if j.child in child_of:
                raise FileFormatError(f"URDF {urdf_path!r}: link {j.child!r} has two parent joints")
            child_of[j.child] = j
        roots = [ln for ln in links if ln not in child_of]
        if len(roots) != 1:
            raise FileFormatError(f"URDF {urdf_path!r}: expected one root link, found {roots}")
        self.base_link = roots[0]
        children: dict[str, list] = {ln: [] for ln in links}
        for j in joints:
            children[j.parent].append(j)
        order = [self.base_link]
        k = 0
        while k < len(order):
            for j in children[order[k]]:
                order.append(j.child)
            k += 1
        if len(order) != len(links):
            raise FileFormatError(f"URDF {urdf_path!r}: the joints do not form a tree (cycle or detached "
                                  "links)")
        self.link_names = tuple(order)
        self._link_index = {n: i for i, n in enumerate(order)}

        # actuated joints, in URDF order
        actuated = []
        for j in joints:
            if j.type in ("floating", "planar"):
                raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} has unsupported type {j.type!r}")
            if j.type not in ("revolute", "continuous", "prismatic", "fixed"):
                raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} has unknown type {j.type!r}")
            if j.type != "fixed" and j.mimic is None:
                actuated.append(j)
        self.joint_names = tuple(j.name for j in actuated)
        self.dim = len(actuated)
        dof_of = {j.name: i for i, j in enumerate(actuated)}
        lower, upper, vel = [], [], []
        for j in actuated:
            lim = j.limit
            if j.type == "continuous":
                lo, hi = -np.pi, np.pi
            else:
                if lim is None or lim.lower is None or lim.upper is None:
                    raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} needs <limit lower upper>")
                lo, hi = float(lim.lower), float(lim.upper)
            if not (np.isfinite(lo) and np.isfinite(hi) and lo <= hi):
                raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} has bad limits [{lo}, {hi}]")
            lower.append(lo)
            upper.append(hi)
            v = lim.velocity if lim is not None and lim.velocity is not None else np.inf
            vel.append(float(v) if float(v) > 0 else np.inf)
        self.lower = np.array(lower, dtype=float)
        self.upper = np.array(upper, dtype=float)
        self.velocity_limits = np.array(vel, dtype=float)
        for a in (self.lower, self.upper, self.velocity_limits):
            a.setflags(write=False)

        # FK steps in topological order
        steps = []
        for ln in order[1:]:
            j = child_of[ln]
            T = np.eye(4) if j.origin is None else np.asarray(j.origin, dtype=float)
            axis = np.array([1.0, 0.0, 0.0]) if j.axis is None else np.asarray(j.axis, dtype=float)
            kind = {"continuous": "revolute"}.get(j.type, j.type)
            if kind != "fixed":
                if not (np.all(np.isfinite(axis)) and np.linalg.norm(axis) > 0):
                    raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} has a zero axis")
                axis = axis / np.linalg.norm(axis)
            if j.mimic is not None:
                if j.mimic.joint not in dof_of:
                    raise FileFormatError(f"URDF {urdf_path!r}: joint {j.name!r} mimics {j.mimic.joint!r}, "
                                          "which is not an actuated joint")
                dof = dof_of[j.mimic.joint]
                mult = 1.0 if j.mimic.multiplier is None else float(j.mimic.multiplier)
                off = 0.0 if j.mimic.offset is None else float(j.mimic.offset)
            else:
                dof = dof_of.get(j.name, -1)
                mult, off = 1.0, 0.0
            if kind == "fixed":
                dof = -1
            Ro = T[:3, :3]
            if kind == "revolute":
                A = axis_frame(axis)
                M, At = Ro @ A, (None if np.array_equal(A, np.eye(3)) else A.T.copy())
            else:
                M, At = Ro.copy(), None
            steps.append(_JointStep(self._link_index[ln], self._link_index[j.parent], kind, M, At,
                                    T[:3, 3].copy(), axis, dof, mult, off))
        self._steps = tuple(steps)
        moving = {self._link_index[self.base_link]: False}
        for s in steps:
            moving[s.link] = moving[s.parent] or s.kind != "fixed"
        self.static_links = tuple(n for n in order if not moving[self._link_index[n]])

        # collision primitives
        prims = []
        base_dir = os.path.dirname(urdf_path) if urdf_path else ""
        for lk in robot.links:
            for c in lk.collisions:
                T = np.eye(4) if c.origin is None else np.asarray(c.origin, dtype=float)
                g = c.geometry
                if g.sphere is not None:
                    prims.append(CollisionPrimitive(lk.name, "sphere", T, radius=float(g.sphere.radius)))
                elif g.box is not None:
                    prims.append(CollisionPrimitive(lk.name, "box", T,
                                                    half_extents=np.asarray(g.box.size, dtype=float) / 2))
                elif g.cylinder is not None:
                    prims.append(CollisionPrimitive(lk.name, "cylinder", T, radius=float(g.cylinder.radius),
                                                    length=float(g.cylinder.length)))
                elif getattr(g, "capsule", None) is not None:
                    prims.append(CollisionPrimitive(lk.name, "capsule", T, radius=float(g.capsule.radius),
                                                    length=float(g.capsule.length)))
                elif g.mesh is not None:
                    fn = g.mesh.filename
                    if fn.startswith("package://"):
                        fn = fn[len("package://"):]
                    if fn.startswith("file://"):
                        fn = fn[len("file://"):]
                    fn = os.path.normpath(os.path.join(base_dir, fn)) if not os.path.isabs(fn) else fn
                    scale = g.mesh.scale
                    scale = (1.0, 1.0, 1.0) if scale is None else tuple(np.broadcast_to(scale, (3,)).tolist())
                    prims.append(CollisionPrimitive(lk.name, "mesh", T, mesh=fn, scale=scale))
        for p in prims:
            if p.kind != "mesh" and not (p.radius >= 0 and np.isfinite(p.bounding_radius)):
                raise FileFormatError(f"URDF {urdf_path!r}: link {p.link!r} has a bad {p.kind} geometry")
        self.primitives = tuple(prims)

        # self-collision pairs
        with_geom = sorted({p.link for p in prims}, key=self._link_index.get)
        if srdf_path is not None:
            disabled = _read_srdf_disabled(srdf_path, link_set)
        else:
            disabled = {frozenset((j.parent, j.child)) for j in joints}
        pairs = []
        for i, a in enumerate(with_geom):
            for b in with_geom[i + 1:]:
                if frozenset((a, b)) not in disabled:
                    pairs.append((a, b))
        self.collision_link_pairs = tuple(pairs)

    # --------------------------------------------------------------------------------------------------------
    def __repr__(self) -> str:
        return (f"RobotModel({self.name!r}, dim={self.dim}, links={len(self.link_names)}, "
                f"primitives={len(self.primitives)}, self_pairs={len(self.collision_link_pairs)})")

    def link_index(self, name: str) -> int:
        """Index of a link in :attr:`link_names` (and in the second axis of :meth:`fk`)."""
        try:
            return self._link_index[name]
        except KeyError:
            raise InvalidInputError(f"robot {self.name!r} has no link {name!r}") from None

    @property
    def spheres(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(link_index int[S], centre (S, 3) in the link frame, radius (S,))`` of all sphere primitives."""
        sp = [p for p in self.primitives if p.kind == "sphere"]
        return (np.array([self._link_index[p.link] for p in sp], dtype=np.int64),
                np.array([p.origin[:3, 3] for p in sp], dtype=float).reshape(-1, 3),
                np.array([p.radius for p in sp], dtype=float))

    def self_collision_sphere_pairs(self) -> np.ndarray:
        """``(P, 2)`` indices into :attr:`spheres` of the sphere pairs checked for self-collision."""
        li, _, _ = self.spheres
        names = [self.link_names[i] for i in li]
        enabled = {frozenset(p) for p in self.collision_link_pairs}
        out = [(i, j) for i in range(len(li)) for j in range(i + 1, len(li))
               if names[i] != names[j] and frozenset((names[i], names[j])) in enabled]
        return np.array(out, dtype=np.int64).reshape(-1, 2)

    def validate_configs(self, Q, *, check_limits: bool = True, tol: float = 1e-9,
                         name: str = "Q") -> np.ndarray:
        """``(N, dim)`` float array from ``Q`` (a ``(dim,)`` vector is promoted); raises
        :class:`~gcsbridge.errors.InvalidInputError` for a wrong dimension, NaN/inf, or values outside the
        joint limits (by more than ``tol``), naming the joint."""
        arr = np.asarray(Q, dtype=float)
        if arr.ndim == 1:
            arr = arr[None, :]
        if arr.ndim != 2 or arr.shape[1] != self.dim:
            raise InvalidInputError(f"{name}: robot {self.name!r} has {self.dim} joints, got an array of "
                                    "shape "
                                    f"{np.shape(Q)}")
        if not np.all(np.isfinite(arr)):
            raise InvalidInputError(f"{name} contains NaN or inf")
        if check_limits:
            bad = (arr < self.lower - tol) | (arr > self.upper + tol)
            if np.any(bad):
                r, c = np.argwhere(bad)[0]
                raise InvalidInputError(
                    f"{name}[{r}]: joint {self.joint_names[c]!r} = {arr[r, c]!r} is outside its limits "
                    f"[{self.lower[c]!r}, {self.upper[c]!r}]")
        return arr

    # --------------------------------------------------------------------------------------------------------
    def _fk_soa(self, Q: np.ndarray, dtype=np.float64, base_pose: np.ndarray | None = None,
                links: Sequence[int] | None = None, zero_tol: float = 0.0):
        """Forward kinematics in structure-of-arrays layout (no validation).

        Returns ``R`` of shape ``(L, 3, 3, N)`` and ``p`` of shape ``(L, 3, N)`` (world frame, ``dtype``).
        Entries of the constant matrices with ``|m| <= zero_tol`` are skipped (use 0 for exact results; ~1e-9
        for float32). ``links`` (optional) restricts the work to the ancestors of those links (other entries
        are left undefined).
        """
        Q = np.asarray(Q)
        N = Q.shape[0]
        L = len(self.link_names)
        R = np.empty((L, 3, 3, N), dtype=dtype)
        p = np.empty((L, 3, N), dtype=dtype)
        T0 = np.eye(4) if base_pose is None else base_pose
        R[0] = T0[:3, :3, None]
        p[0] = T0[:3, 3, None]
        need = None if links is None else self._need(links)
        Qt = np.ascontiguousarray(Q.T, dtype=dtype)
        for s in self._steps:
            if need is not None and s.link not in need:
                continue
            Rp, pp = R[s.parent], p[s.parent]
            out = p[s.link]
            out[...] = pp
            for k in range(3):
                if abs(s.t[k]) > zero_tol:
                    out += Rp[:, k] * dtype(s.t[k])
            B = R[s.link] if (s.kind != "revolute" or s.At is None) else np.empty((3, 3, N), dtype=dtype)
            _const_mul(Rp, s.M, B, zero_tol, dtype)
            if s.kind == "revolute":
                th = (Qt[s.dof] if s.multiplier == 1.0 and s.offset == 0.0
                      else Qt[s.dof] * dtype(s.multiplier) + dtype(s.offset))
                c, sn = np.cos(th), np.sin(th)
                b0 = B[:, 0].copy()
                B[:, 0] *= c
                B[:, 0] += sn * B[:, 1]
                B[:, 1] *= c
                B[:, 1] -= sn * b0
                if s.At is not None:
                    _const_mul(B, s.At, R[s.link], zero_tol, dtype)
            elif s.kind == "prismatic":
                d = Qt[s.dof] * dtype(s.multiplier) + dtype(s.offset)
                for k in range(3):
                    if abs(s.axis[k]) > zero_tol:
                        out += R[s.link][:, k] * (d * dtype(s.axis[k]))
        return R, p

    def _need(self, links) -> frozenset:
        """The links whose poses are needed to get those of ``links`` (their ancestors, themselves
        included)."""
        key = tuple(links)
        cache = self.__dict__.setdefault("_need_cache", {})
        if key not in cache:
            need = set()
            parent = {s.link: s.parent for s in self._steps}
            for li in links:
                while li in parent and li not in need:
                    need.add(li)
                    li = parent[li]
            cache[key] = frozenset(need)
        return cache[key]

    def _fk_plan(self, links: Sequence[int], base_pose: np.ndarray | None = None) -> dict:
        """Precomputed tables of :meth:`_fk_fast` for the poses of ``links`` (cached per links and base pose).

        Every moving joint's local transform, with the base pose and the fixed joints above it folded in, is
        an affine function of ``(cos θ, sin θ)`` (revolute; ``θ = multiplier q + offset``) or of ``d``
        (prismatic): ``F C Rz(θ) A^T = K0 + cos θ K1 + sin θ K2`` and ``F C Tr(d axis) = K0 + d K1`` with
        constant 4x4 ``K``. Links rigidly attached to the world get constant poses. The plan lists, in
        topological order, the moving links with the *slot* of the pose they are multiplied onto (-1: their
        ``K`` already contains it).
        """
        B = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
        key = (tuple(int(i) for i in links), B.tobytes())
        cache = self.__dict__.setdefault("_fk_plan_cache", {})
        if key in cache:
            return cache[key]
        need = self._need(links) | {0}
        anchor = {0: (-1, B)}  # link -> (slot of the moving ancestor or -1 for the world, constant offset F)
        slot_of: dict[int, int] = {}
        K, cols, mult, off, parent_slot, is_rev = [], [], [], [], [], []
        P0, Pc, Ps = np.diag([0.0, 0.0, 1.0, 1.0]), np.diag([1.0, 1.0, 0.0, 0.0]), np.zeros((4, 4))
        Ps[1, 0], Ps[0, 1] = 1.0, -1.0
        for s in self._steps:
            if s.link not in need:
                continue
            a, F = anchor[s.parent]
            C = np.eye(4)
            C[:3, :3] = s.M
            C[:3, 3] = s.t
            if s.kind == "fixed":
                anchor[s.link] = (a, F @ C)
                continue
            FC = F @ C
            if s.kind == "revolute":
                At = np.eye(4)
                if s.At is not None:
                    At[:3, :3] = s.At
                K.append(np.stack([FC @ P0 @ At, FC @ Pc @ At, FC @ Ps @ At]))
            else:
                Tr = np.zeros((4, 4))
                Tr[:3, 3] = s.axis
                K.append(np.stack([FC, FC @ Tr, np.zeros((4, 4))]))
            slot_of[s.link] = len(K) - 1
            anchor[s.link] = (len(K) - 1, np.eye(4))
            cols.append(s.dof)
            mult.append(s.multiplier)
            off.append(s.offset)
            parent_slot.append(a)
            is_rev.append(s.kind == "revolute")
        # the requested links: a moving joint's row itself, or an extra row with a constant K0 = F (K1 = K2 =
        # 0) on top of its anchor row (or of the world: a constant pose)
        rows = []
        zero = np.zeros((4, 4))
        for li in links:
            a, F = anchor[int(li)]
            if a >= 0 and np.array_equal(F, np.eye(4)):
                rows.append(a)
                continue
            K.append(np.stack([F, zero, zero]))
            cols.append(0)
            mult.append(1.0)
            off.append(0.0)
            parent_slot.append(a)
            is_rev.append(True)
            rows.append(len(K) - 1)
        # order the rows by depth (world rows first), children of one level in the order of their parents, so
        # that a level whose parents are consecutive rows is one product of two contiguous slices
        n_rows = len(K)
        depth = []
        for j in range(n_rows):
            depth.append(0 if parent_slot[j] < 0 else depth[parent_slot[j]] + 1)
        order: list[int] = []
        new_of: dict[int, int] = {}
        for d in range(max(depth, default=0) + 1):
            level = [j for j in range(n_rows) if depth[j] == d]
            level.sort(key=lambda j: (new_of.get(parent_slot[j], -1), j))
            for j in level:
                new_of[j] = len(order)
                order.append(j)
        par = [-1 if parent_slot[j] < 0 else new_of[parent_slot[j]] for j in order]
        steps: list[tuple[int, int, int, int]] = []  # (child start, child stop, parent start, parent stop)
        for d in range(1, max(depth, default=0) + 1):
            rows_d = [new_of[j] for j in range(n_rows) if depth[j] == d]
            c0, c1 = min(rows_d), max(rows_d) + 1
            ps = [par[c] for c in range(c0, c1)]
            if ps == list(range(ps[0], ps[0] + len(ps))):
                steps.append((c0, c1, ps[0], ps[0] + len(ps)))
            else:
                steps += [(c, c + 1, par[c], par[c] + 1) for c in range(c0, c1)]
        n_world = sum(1 for x in par if x < 0)
        sel = np.array(order, dtype=np.int64)
        mult_a, off_a = np.array(mult, dtype=float)[sel], np.array(off, dtype=float)[sel]
        rows = [new_of[j] for j in rows]
        plan = dict(K=np.array(K, dtype=float).reshape(-1, 3, 16)[sel][:, None],
                    cols=np.array(cols, np.int64)[sel],
                    mult=mult_a, off=off_a, trivial=bool(np.all(mult_a == 1.0) and np.all(off_a == 0.0)),
                    all_rev=bool(all(is_rev)), is_rev=np.array(is_rev, dtype=bool)[sel], steps=tuple(steps),
                    n_world=n_world,
                    rows=None if rows == list(range(n_rows)) else np.array(rows, dtype=np.int64))
        cache[key] = plan
        return plan

    def _fk_fast(self, Q: np.ndarray, plan: dict, raw: bool = False) -> np.ndarray:
        """Poses ``(N, len(links), 4, 4)`` (float64) of the links of ``plan`` (:meth:`_fk_plan`); no
        validation. ``raw=True`` returns all rows of the plan instead (link ``k`` is row ``plan["rows"][k]``,
        or ``k`` when ``plan["rows"]`` is None), saving a gather for callers that index the rows themselves.

        A fixed number of small numpy calls (one product for all local transforms, then one 4x4 product per
        tree level, or per joint where a level's parents are not consecutive rows): the fast choice for small
        batches (RRT-Connect, bisection, single checks). Rows are stored ``(row, N, 4, 4)`` so that every
        product writes a contiguous block that overlaps none of its inputs.
        """
        N = Q.shape[0]
        J = len(plan["cols"])
        th = Q.T[plan["cols"]]  # (J, N)
        if not plan["trivial"]:
            th = th * plan["mult"][:, None] + plan["off"][:, None]
        coef = np.empty((J, N, 1, 3))
        coef[..., 0] = 1.0
        if plan["all_rev"]:
            np.cos(th, out=coef[:, :, 0, 1])
            np.sin(th, out=coef[:, :, 0, 2])
        else:
            r = plan["is_rev"][:, None]
            coef[:, :, 0, 1] = np.where(r, np.cos(th), th)
            coef[:, :, 0, 2] = np.where(r, np.sin(th), 0.0)
        local = np.matmul(coef, plan["K"]).reshape(J, N, 4, 4)  # local transforms; world poses for world rows
        T = np.empty_like(local)
        w = plan["n_world"]
        T[:w] = local[:w]
        for c0, c1, p0, p1 in plan["steps"]:
            np.matmul(T[p0:p1], local[c0:c1], out=T[c0:c1])
        T = T.transpose(1, 0, 2, 3)
        return T if raw or plan["rows"] is None else T[:, plan["rows"]]

    def fk(self, Q, *, base_pose=None, check_limits: bool = False) -> np.ndarray:
        """World poses of all links for a batch of configurations.

        Parameters
        ----------
        Q : array_like, shape (N, dim) or (dim,)
            Joint values (rad for revolute, m for prismatic joints), in :attr:`joint_names` order.
        base_pose : optional
            Pose of the root link in the world (see :func:`as_pose`); identity by default.
        check_limits : bool
            Raise if a value is outside the joint limits.

        Returns
        -------
        numpy.ndarray, shape (N, L, 4, 4) (or (L, 4, 4) for a 1-D ``Q``)
            ``T[n, l]`` = pose of link ``link_names[l]`` in the world.
        """
        single = np.ndim(Q) == 1
        Q = self.validate_configs(Q, check_limits=check_limits)
        R, p = self._fk_soa(Q, np.float64, None if base_pose is None else as_pose(base_pose))
        N, L = Q.shape[0], len(self.link_names)
        T = np.zeros((N, L, 4, 4))
        T[:, :, :3, :3] = R.transpose(3, 0, 1, 2)
        T[:, :, :3, 3] = p.transpose(2, 0, 1)
        T[:, :, 3, 3] = 1.0
        return T[0] if single else T

    def fk_dict(self, Q, *, base_pose=None) -> dict[str, np.ndarray]:
        """``{link name: (N, 4, 4) poses}`` (see :meth:`fk`)."""
        T = self.fk(np.atleast_2d(np.asarray(Q, dtype=float)), base_pose=base_pose)
        return {n: T[:, i] for i, n in enumerate(self.link_names)}

    def sample_uniform(self, n: int, rng=None) -> np.ndarray:
        """``n`` configurations uniform in the joint limits (``rng`` as in
        :func:`gcsbridge.typing.as_rng`)."""
        return as_rng(rng).uniform(self.lower, self.upper, size=(int(n), self.dim))


def _const_mul(P: np.ndarray, M: np.ndarray, out: np.ndarray, zero_tol: float, dtype) -> None:
    """``out = P @ M`` for ``P`` of shape (3, 3, N) (SoA) and a constant 3x3 ``M``; skips the entries with
    ``|M[k, j]| <= zero_tol``."""
    for j in range(3):
        first = True
        for k in range(3):
            m = M[k, j]
            if abs(m) <= zero_tol:
                continue
            if first:
                if m == 1.0:
                    out[:, j] = P[:, k]
                elif m == -1.0:
                    np.negative(P[:, k], out=out[:, j])
                else:
                    np.multiply(P[:, k], dtype(m), out=out[:, j])
                first = False
            else:
                if m == 1.0:
                    out[:, j] += P[:, k]
                elif m == -1.0:
                    out[:, j] -= P[:, k]
                else:
                    out[:, j] += P[:, k] * dtype(m)
        if first:
            out[:, j] = 0


def _read_srdf_disabled(path: str, links: set[str]) -> set[frozenset]:
    try:
        root = ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise FileFormatError(f"SRDF {path!r} cannot be read: {exc}") from exc
    out = set()
    for el in root.iter("disable_collisions"):
        a, b = el.get("link1"), el.get("link2")
        for ln in (a, b):
            if ln is None:
                raise FileFormatError(f"SRDF {path!r}: <disable_collisions> needs link1 and link2")
            if ln not in links:
                raise FileFormatError(f"SRDF {path!r}: <disable_collisions> names link {ln!r}, which is not "
                                      "in "
                                      "the URDF")
        out.add(frozenset((a, b)))
    return out


def load_robot(name_or_urdf_path: str | os.PathLike, *, srdf: str | os.PathLike | None = None) -> RobotModel:
    """Load a robot: a built-in name (:func:`robot_names`) or the path of a URDF file (with an optional SRDF).

    Built-ins: ``"panda"`` (Franka Panda, 7 DoF, 59 spheres, fingers fixed at 0.065 m, SRDF self-collision
    pairs), ``"iiwa14"`` (KUKA iiwa14 with a welded WSG-50: 13 primitives + 3 gripper boxes),
    ``"dual_iiwa14"`` (14 DoF; bases at the origin and at (0, 0.5, 0)), ``"dual_panda"`` (14 DoF; bases at the
    origin and at (0, 0.8, 0)). Sources and conventions: ``gcsbridge/robots/data/README.md``.

    Raises
    ------
    FileFormatError
        The URDF/SRDF is missing, malformed, or inconsistent (the message names the file and the element).
    """
    import yourdfpy

    key = str(name_or_urdf_path)
    mesh_path = None
    if key in _BUILTIN:
        folder, urdf_file, srdf_file, mesh_file = _BUILTIN[key]
        path = str(robot_data_path(folder, urdf_file))
        if srdf is None:
            srdf = str(robot_data_path(folder, srdf_file))
        mesh_path = None if mesh_file is None else str(robot_data_path(folder, mesh_file))
        name = key
    else:
        path = os.fspath(name_or_urdf_path)
        if not os.path.isfile(path):
            raise FileFormatError(f"unknown robot {key!r}: not one of {robot_names()} and not a URDF file")
        name = None
    try:
        urdf = yourdfpy.URDF.load(path, build_scene_graph=False, load_meshes=False)
    except Exception as exc:  # yourdfpy raises assorted exception types for malformed XML
        raise FileFormatError(f"URDF {path!r} cannot be parsed: {exc}") from exc
    if name is None:
        name = urdf.robot.name or Path(path).stem
        meshes = (c.geometry.mesh for lk in urdf.robot.links for c in lk.collisions)
        if any(p for p in meshes if p is not None):
            mesh_path = path
    if srdf is not None and not os.path.isfile(os.fspath(srdf)):
        raise FileFormatError(f"SRDF {os.fspath(srdf)!r} does not exist")
    return RobotModel(urdf, name=name, urdf_path=path, srdf_path=None if srdf is None else os.fspath(srdf),
                      mesh_urdf_path=mesh_path)
