"""Rigid-body geometry shared by robots, collision checkers and scenes: rotations and obstacle primitives.

This module is the bottom of the robot / collision / scene stack: it imports nothing of gcsbridge but its
errors, so :mod:`gcsbridge.robots`, :mod:`gcsbridge.collision` and :mod:`gcsbridge.scenes` can all build on
it.

Rotations: :func:`quat_wxyz_to_rotation` and its inverse :func:`rotation_to_quat_wxyz` (unit quaternions
``[w, x, y, z]``, Hamilton convention), and :func:`axis_frame` (a rotation whose ``z`` column is a given
axis).

Obstacles (SI units, world frame): an :class:`Obstacle` is a box, sphere, cylinder or capsule with a pose
(``center``, unit quaternion ``quat_wxyz`` in Hamilton convention, ``[w, x, y, z]``): a point ``p_local`` of
the primitive's own frame is at ``R(quat) @ p_local + center`` in the world.

* box: ``half_extents`` ``(hx, hy, hz)`` along the local axes;
* sphere: ``radius``;
* cylinder: ``radius`` and FULL ``length`` along the local z axis, centred at ``center``;
* capsule: ``radius`` and segment ``length`` along local z (total extent ``length + 2 radius``).
"""

from __future__ import annotations

import dataclasses
from typing import Any, Mapping

import numpy as np

from .errors import InvalidInputError

__all__ = [
    "CYLINDER_MODELS",
    "OBSTACLE_TYPES",
    "Obstacle",
    "as_obstacles",
    "axis_frame",
    "quat_wxyz_to_rotation",
    "rotation_to_quat_wxyz",
]

OBSTACLE_TYPES = ("box", "sphere", "cylinder", "capsule")
"""The obstacle primitives."""

CYLINDER_MODELS = ("capsule", "box", "cylinder")
"""How a collision checker may treat a cylinder obstacle: as the capsule of its length and radius (VAMP's
model), as the box with half extents ``(r, r, length / 2)``, or as the exact finite cylinder."""


def quat_wxyz_to_rotation(quat_wxyz, *, tol: float = 1e-6) -> np.ndarray:
    """Rotation matrix of a unit quaternion ``[w, x, y, z]``; raises if its norm differs from 1 by more than
    tol."""
    q = np.asarray(quat_wxyz, dtype=float)
    if q.shape != (4,) or not np.all(np.isfinite(q)):
        raise InvalidInputError(f"quat_wxyz must be 4 finite numbers [w, x, y, z], got {quat_wxyz!r}")
    norm = float(np.linalg.norm(q))
    if abs(norm - 1.0) > tol:
        raise InvalidInputError(f"quat_wxyz must be a unit quaternion, got norm {norm:.9g}")
    w, x, y, z = q / norm
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def rotation_to_quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion ``[w, x, y, z]`` (w >= 0) of a rotation matrix (Shepperd's method)."""
    tr = np.trace(R)
    if tr > 0:
        s = 2.0 * np.sqrt(tr + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * np.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = 2.0 * np.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.asarray(q, dtype=float)
    q /= np.linalg.norm(q)
    return q if q[0] >= 0 else -q


def axis_frame(axis: np.ndarray) -> np.ndarray:
    """A rotation ``A`` with ``A @ e_z = axis`` (identity when ``axis`` is ``+z``)."""
    z = axis / np.linalg.norm(axis)
    if np.allclose(z, [0, 0, 1], atol=0, rtol=0):
        return np.eye(3)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _vec(value, n: int, field: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise InvalidInputError(f"obstacle field {field!r} must be {n} finite numbers, got {value!r}")
    return arr


def _positive(value, field: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"obstacle field {field!r} must be a number, got {value!r}") from exc
    if not (np.isfinite(v) and v > 0):
        raise InvalidInputError(f"obstacle field {field!r} must be positive and finite, got {value!r}")
    return v


@dataclasses.dataclass(frozen=True)
class Obstacle:
    """One obstacle primitive; validated on construction (see the module docstring for conventions)."""

    type: str
    center: np.ndarray
    quat_wxyz: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))
    half_extents: np.ndarray | None = None
    radius: float | None = None
    length: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        if self.type not in OBSTACLE_TYPES:
            raise InvalidInputError(f"unknown obstacle type {self.type!r}; expected one of {OBSTACLE_TYPES}")
        object.__setattr__(self, "center", _vec(self.center, 3, "center"))
        quat = _vec(self.quat_wxyz, 4, "quat_wxyz")
        quat_wxyz_to_rotation(quat)  # validates the norm
        object.__setattr__(self, "quat_wxyz", quat / np.linalg.norm(quat))
        if self.type == "box":
            if self.half_extents is None:
                raise InvalidInputError("a box obstacle needs 'half_extents'")
            he = _vec(self.half_extents, 3, "half_extents")
            if np.any(he <= 0):
                raise InvalidInputError(f"box half_extents must be positive, got {he.tolist()}")
            object.__setattr__(self, "half_extents", he)
        else:
            if self.radius is None:
                raise InvalidInputError(f"a {self.type} obstacle needs 'radius'")
            object.__setattr__(self, "radius", _positive(self.radius, "radius"))
            if self.type in ("cylinder", "capsule"):
                if self.length is None:
                    raise InvalidInputError(f"a {self.type} obstacle needs 'length'")
                object.__setattr__(self, "length", _positive(self.length, "length"))

    @property
    def rotation(self) -> np.ndarray:
        """3x3 rotation ``R`` with ``p_world = R @ p_local + center``."""
        return quat_wxyz_to_rotation(self.quat_wxyz)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (the scene format's obstacle entry)."""
        d: dict[str, Any] = {"type": self.type, "center": self.center.tolist(),
                             "quat_wxyz": self.quat_wxyz.tolist()}
        if self.name:
            d["name"] = self.name
        if self.type == "box":
            d["half_extents"] = self.half_extents.tolist()  # type: ignore[union-attr]
        else:
            d["radius"] = self.radius
        if self.type in ("cylinder", "capsule"):
            d["length"] = self.length
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Obstacle":
        """Inverse of :meth:`to_dict`; unknown keys are ignored, missing required ones raise naming the
        field."""
        if not isinstance(d, Mapping):
            raise InvalidInputError(f"an obstacle must be a JSON object, got {type(d).__name__}")
        if "type" not in d:
            raise InvalidInputError("obstacle is missing the field 'type'")
        if "center" not in d:
            raise InvalidInputError(f"obstacle {d.get('name', '')!r} is missing the field 'center'")
        return cls(
            type=d["type"],
            center=d["center"],
            quat_wxyz=d.get("quat_wxyz", [1.0, 0.0, 0.0, 0.0]),
            half_extents=d.get("half_extents"),
            radius=d.get("radius"),
            length=d.get("length"),
            name=str(d.get("name", "")),
        )


def as_obstacles(obstacles) -> list[Obstacle]:
    """A list of :class:`Obstacle` from Obstacles or their dictionaries (``None``: no obstacles)."""
    if obstacles is None:
        return []
    out = []
    for i, o in enumerate(obstacles):
        if isinstance(o, Obstacle):
            out.append(o)
        elif isinstance(o, dict):
            out.append(Obstacle.from_dict(o))
        else:
            raise InvalidInputError(f"obstacles[{i}] must be an Obstacle or a dict, got {type(o).__name__}")
    return out
