"""Collision checking: the :class:`CollisionChecker` protocol, toy worlds, sphere-robot and FCL checkers."""

from .base import BatchCollisionChecker, CollisionChecker, interpolate_edges
from .fcl_checker import FclChecker
from .spheres import SphereRobotChecker

__all__ = ["BatchCollisionChecker", "CollisionChecker", "interpolate_edges", "SphereRobotChecker",
           "FclChecker"]
