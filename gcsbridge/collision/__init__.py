"""Collision checking: the :class:`CollisionChecker` protocol, toy worlds, sphere-robot and FCL checkers.

Modules, bottom up: :mod:`~gcsbridge.collision.base` (the protocol and :class:`BatchCollisionChecker`),
:mod:`~gcsbridge.collision.toys` (exact toy worlds), :mod:`~gcsbridge.collision.kernels` (point--primitive
distances, separating-axis tests, obstacle tables), :mod:`~gcsbridge.collision.fcl_geometry` (python-fcl
shapes), then the two robot checkers :mod:`~gcsbridge.collision.spheres` and
:mod:`~gcsbridge.collision.fcl_checker`. They build on :mod:`gcsbridge.geometry` (obstacle primitives) and
:mod:`gcsbridge.robots` and import nothing of :mod:`gcsbridge.scenes` (which sits above them:
:func:`gcsbridge.scenes.make_checker`).
"""

from .base import BatchCollisionChecker, CollisionChecker, interpolate_edges
from .fcl_checker import FclChecker
from .spheres import SphereRobotChecker

__all__ = ["BatchCollisionChecker", "CollisionChecker", "interpolate_edges", "SphereRobotChecker",
           "FclChecker"]
