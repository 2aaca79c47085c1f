"""python-fcl collision checker over a URDF's collision geometry (:class:`FclChecker`).

The exact reference for :class:`~gcsbridge.collision.SphereRobotChecker` (``geometry="spheres"``: the same
sphere / box / cylinder primitives) and the mesh-level re-check (``geometry="meshes"``: the robot's collision
meshes as ``fcl.BVHModel`` triangle soups). The sphere model approximates the meshes and does not cover them
(Panda: mesh surface points lie up to ~6 cm outside the spheres on link 5), so a path validated with spheres
should be re-checked here on meshes when mesh-level safety matters.

Per configuration the robot's collision objects are moved to their forward-kinematics poses (computed for the
whole batch at once) and checked with two broad-phase managers (``fcl.DynamicAABBTreeCollisionManager``):
robot vs environment, and robot vs itself filtered to the enabled self-collision link pairs. This is a Python
loop over configurations, much slower than the sphere checker (rates: ``gcsbridge bench collision``).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .._validation import check_scalar
from ..errors import FileFormatError, InvalidInputError
from ..geometry import CYLINDER_MODELS, Obstacle, as_obstacles
from ..robots import RobotModel, as_pose, load_robot
from .base import BatchCollisionChecker
from .fcl_geometry import obstacle_geometry, primitive_geometry

__all__ = ["FclChecker", "primitive_geometry", "obstacle_geometry", "GEOMETRIES"]

GEOMETRIES = ("spheres", "meshes")

class FclChecker(BatchCollisionChecker):
    """Collision checker on python-fcl with broad-phase managers.

    Parameters
    ----------
    robot : RobotModel or str
        The robot (its kinematics; its collision geometry for ``geometry="spheres"``).
    obstacles : sequence of Obstacle (or dicts)
        World-frame obstacles.
    geometry : {"spheres", "meshes"}
        ``"spheres"``: the robot's URDF primitives (spheres, boxes, cylinders); ``"meshes"``: the collision
        meshes of ``robot.mesh_urdf_path`` (same kinematics; e.g. the Panda's ``panda_meshes.urdf``).
    padding : float
        Margin (m) per robot-obstacle and robot-robot pair, as in :class:`SphereRobotChecker` (primitives
        only).
    self_collision, cylinder_model, resolution, base_pose, lower, upper, check_limits, ignored_obstacle_links
        As in :class:`~gcsbridge.collision.SphereRobotChecker`.

    Notes
    -----
    FCL reports touching shapes as colliding, the sphere checker reports them free: the two differ only at
    exact contact.
    """

    def __init__(self, robot, obstacles: Sequence[Obstacle] = (), *, geometry: str = "spheres",
                 padding: float = 0.0, self_collision: bool = True, cylinder_model: str = "capsule",
                 resolution: float = 0.05, base_pose=None, lower=None, upper=None, check_limits: bool = True,
                 ignored_obstacle_links: Sequence[tuple[str, str]] = ()) -> None:
        import fcl

        if not isinstance(robot, RobotModel):
            robot = load_robot(robot)
        if geometry not in GEOMETRIES:
            raise InvalidInputError(f"geometry must be one of {GEOMETRIES}, got {geometry!r}")
        if cylinder_model not in CYLINDER_MODELS:
            raise InvalidInputError(
                f"cylinder_model must be one of {CYLINDER_MODELS}, got {cylinder_model!r}")
        padding = check_scalar(padding, "padding")
        super().__init__(robot.lower if lower is None else lower, robot.upper if upper is None else upper,
                         resolution)
        self.robot = robot
        self.geometry = geometry
        self.padding = float(padding)
        self.self_collision = bool(self_collision)
        self.cylinder_model = cylinder_model
        self.check_limits = bool(check_limits)
        self.base_pose = as_pose(base_pose)
        self.obstacles = as_obstacles(obstacles)
        ignored = frozenset((str(o), str(l)) for o, l in ignored_obstacle_links)
        if geometry == "meshes":
            if robot.mesh_urdf_path is None:
                raise InvalidInputError(f"robot {robot.name!r} has no mesh collision model (mesh_urdf_path)")
            same = robot.urdf_path == robot.mesh_urdf_path
            geom_robot = robot if same else load_robot(robot.mesh_urdf_path)
            if geom_robot.link_names != robot.link_names:
                raise FileFormatError("the mesh URDF's links differ from the robot's")
            prims = [p for p in geom_robot.primitives if p.kind == "mesh"]
            if self.padding != 0:
                raise InvalidInputError("FclChecker(geometry='meshes') does not support padding")
        else:
            prims = [p for p in robot.primitives if p.kind != "mesh"]
        if not prims:
            raise InvalidInputError(f"robot {robot.name!r} has no {geometry} collision geometry")
        self._prims = prims
        self._link_idx = np.array([robot.link_index(p.link) for p in prims], dtype=np.int64)
        self._local = np.array([p.origin for p in prims])
        # environment
        self._env_objs = []
        self._env_names = {}
        for o in self.obstacles:
            g, T = obstacle_geometry(o, cylinder_model)
            self._env_objs.append(fcl.CollisionObject(g, fcl.Transform(T[:3, :3], T[:3, 3])))
            self._env_names[id(g)] = o.name
        self._env_manager = fcl.DynamicAABBTreeCollisionManager()
        if self._env_objs:
            self._env_manager.registerObjects(self._env_objs)
        self._env_manager.setup()
        # robot objects: one set inflated by padding (vs environment), one by padding / 2 (vs itself)
        self._geom_link: dict[int, str] = {}
        self._robot_env, self._robot_self = [], []
        for p in prims:
            g = primitive_geometry(p, self.padding)
            self._geom_link[id(g)] = p.link
            self._robot_env.append(fcl.CollisionObject(g, fcl.Transform()))
            if self.padding != 0:
                g2 = primitive_geometry(p, self.padding / 2)
                self._geom_link[id(g2)] = p.link
                self._robot_self.append(fcl.CollisionObject(g2, fcl.Transform()))
        if self.padding == 0:
            self._robot_self = self._robot_env
        self._keep = [self._robot_env, self._robot_self]  # keep geometries alive (ids stay valid)
        self._m_env = fcl.DynamicAABBTreeCollisionManager()
        self._m_env.registerObjects(self._robot_env)
        self._m_env.setup()
        if self._robot_self is self._robot_env:
            self._m_self = self._m_env
        else:
            self._m_self = fcl.DynamicAABBTreeCollisionManager()
            self._m_self.registerObjects(self._robot_self)
            self._m_self.setup()
        self._enabled = {frozenset(p) for p in robot.collision_link_pairs}
        self._ignored = ignored

    def _contacts(self, manager, other=None):
        import fcl

        req = fcl.CollisionRequest(num_max_contacts=100000, enable_contact=True)
        data = fcl.CollisionData(request=req)
        if other is None:
            manager.collide(data, fcl.defaultCollisionCallback)
        else:
            manager.collide(other, data, fcl.defaultCollisionCallback)
        return data.result.contacts

    def _are_free(self, Q: np.ndarray) -> np.ndarray:
        import fcl

        if self.check_limits:
            bad = (Q < self.lower - 1e-5) | (Q > self.upper + 1e-5)
            if np.any(bad):
                r, c = np.argwhere(bad)[0]
                raise InvalidInputError(f"Q[{r}]: joint {self.robot.joint_names[c]!r} = {Q[r, c]!r} is "
                                        "outside "
                                        f"the joint limits [{self.lower[c]!r}, {self.upper[c]!r}]")
        T_links = self.robot.fk(Q, base_pose=self.base_pose)  # (N, L, 4, 4)
        T = np.einsum("nlij,ljk->nlik", T_links[:, self._link_idx], self._local)
        out = np.ones(Q.shape[0], dtype=bool)
        sets = [self._robot_env] if self._robot_self is self._robot_env else [self._robot_env,
                                                                              self._robot_self]
        for n in range(Q.shape[0]):
            for objs in sets:
                for k, ob in enumerate(objs):
                    ob.setTransform(fcl.Transform(T[n, k, :3, :3], T[n, k, :3, 3]))
            self._m_env.update()
            if self._m_self is not self._m_env:
                self._m_self.update()
            if self._env_objs:
                for c in self._contacts(self._m_env, self._env_manager):
                    a, b = id(c.o1), id(c.o2)
                    link = self._geom_link.get(a, self._geom_link.get(b))
                    name = self._env_names.get(b, self._env_names.get(a, ""))
                    if (name, link) not in self._ignored:
                        out[n] = False
                        break
                if not out[n]:
                    continue
            if self.self_collision:
                for c in self._contacts(self._m_self):
                    la, lb = self._geom_link[id(c.o1)], self._geom_link[id(c.o2)]
                    if la != lb and frozenset((la, lb)) in self._enabled:
                        out[n] = False
                        break
        return out

    def __repr__(self) -> str:
        return (f"FclChecker({self.robot.name!r}, {len(self.obstacles)} obstacles, "
                f"geometry={self.geometry!r}, "
                f"padding={self.padding})")
