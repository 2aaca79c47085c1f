"""The checker of a scene: :func:`make_checker` builds a collision checker from a
:class:`~gcsbridge.scenes.Scene`.

This is the one place where scenes meet the collision layer: it reads the scene's robot, obstacles, base pose,
joint limits and the checker-related metadata, and passes them to
:class:`~gcsbridge.collision.SphereRobotChecker` or :class:`~gcsbridge.collision.FclChecker`. It only reads
the scene's attributes, so it imports no other scene module (:attr:`Scene.checker` calls it).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from ..collision.fcl_checker import FclChecker
from ..collision.spheres import SphereRobotChecker
from ..errors import InvalidInputError

if TYPE_CHECKING:
    from .format import Scene

__all__ = ["make_checker"]


def make_checker(scene: Scene, *, backend: str = "spheres", **kw):
    """A collision checker for ``scene``: :class:`~gcsbridge.collision.spheres.SphereRobotChecker` by default.

    Passes the scene's robot, obstacles, base pose, joint limits (when given), ``metadata["cylinder_model"]``
    (default ``"capsule"``) and ``metadata["ignored_obstacle_links"]`` (``[obstacle name, link name]`` pairs
    that are not checked, e.g. the bimanual scene's collision filters); keyword arguments override any of them
    (``padding=...``, ``dtype=...``, ``resolution=...``).

    Parameters
    ----------
    scene : Scene
    backend : {"spheres", "fcl"}
        ``"spheres"``: the vectorized sphere checker; ``"fcl"``:
        :class:`~gcsbridge.collision.fcl_checker.FclChecker` (pass ``geometry="meshes"`` for the mesh
        re-check).
    """
    if backend == "spheres":
        Checker = SphereRobotChecker
    elif backend == "fcl":
        Checker = FclChecker
    else:
        raise InvalidInputError(f"make_checker: backend must be 'spheres' or 'fcl', got {backend!r}")
    opts: dict[str, Any] = {
        "base_pose": scene.base_pose.matrix,
        "cylinder_model": scene.metadata.get("cylinder_model", "capsule"),
    }
    ignored = scene.metadata.get("ignored_obstacle_links")
    if ignored:
        opts["ignored_obstacle_links"] = [tuple(p) for p in ignored]
    if scene.joint_limits is not None:
        opts["lower"], opts["upper"] = scene.joint_limits
    opts.update(kw)
    return Checker(scene.robot, scene.obstacles, **opts)
