"""python-fcl geometries of robot collision primitives and obstacles (shared by both checkers).

:class:`~gcsbridge.collision.FclChecker` builds every robot and obstacle shape here;
:class:`~gcsbridge.collision.SphereRobotChecker` uses the same functions for its rare fallback pairs (a box or
cylinder robot primitive against a capsule or cylinder). python-fcl and trimesh are imported inside the
functions, so importing the collision package does not load them.
"""

from __future__ import annotations

import numpy as np

from ..errors import FileFormatError, InvalidInputError
from ..geometry import Obstacle

__all__ = ["mesh_geometry", "obstacle_geometry", "primitive_geometry"]

_MESH_CACHE: dict = {}


def mesh_geometry(path: str, scale):
    """An ``fcl.BVHModel`` of the triangle mesh file ``path`` scaled by ``scale`` (vertices and faces are read
    once per ``(path, scale)`` and cached)."""
    import fcl
    import trimesh

    key = (path, tuple(scale))
    if key not in _MESH_CACHE:
        try:
            mesh = trimesh.load(path, force="mesh", process=False)
        except Exception as exc:
            raise FileFormatError(f"collision mesh {path!r} cannot be loaded: {exc}") from exc
        V = np.asarray(mesh.vertices, dtype=float) * np.asarray(scale, dtype=float)
        F = np.asarray(mesh.faces, dtype=np.int64)
        _MESH_CACHE[key] = (V, F)
    V, F = _MESH_CACHE[key]
    m = fcl.BVHModel()
    m.beginModel(len(V), len(F))
    m.addSubModel(V, F)
    m.endModel()
    return m


def primitive_geometry(prim, padding: float = 0.0):
    """An ``fcl`` geometry for a :class:`~gcsbridge.robots.CollisionPrimitive`, inflated by ``padding`` (m;
    boxes by their half extents, round shapes by their radius; meshes cannot be inflated)."""
    import fcl

    if prim.kind == "sphere":
        return fcl.Sphere(prim.radius + padding)
    if prim.kind == "box":
        return fcl.Box(*(2 * (np.asarray(prim.half_extents) + padding)))
    if prim.kind == "cylinder":
        return fcl.Cylinder(prim.radius + padding, prim.length + 2 * padding)
    if prim.kind == "capsule":
        return fcl.Capsule(prim.radius + padding, prim.length)
    if padding != 0:
        raise InvalidInputError("FclChecker: padding is not supported for mesh geometry")
    return mesh_geometry(prim.mesh, prim.scale)


def obstacle_geometry(o: Obstacle, cylinder_model: str = "capsule"):
    """``(fcl geometry, 4x4 world pose)`` of an obstacle, cylinders as ``cylinder_model`` says."""
    import fcl

    T = np.eye(4)
    T[:3, :3] = o.rotation
    T[:3, 3] = o.center
    if o.type == "box":
        return fcl.Box(*(2 * o.half_extents)), T
    if o.type == "sphere":
        return fcl.Sphere(o.radius), T
    if o.type == "capsule" or (o.type == "cylinder" and cylinder_model == "capsule"):
        return fcl.Capsule(o.radius, o.length), T
    if cylinder_model == "box":
        return fcl.Box(2 * o.radius, 2 * o.radius, o.length), T
    return fcl.Cylinder(o.radius, o.length), T
