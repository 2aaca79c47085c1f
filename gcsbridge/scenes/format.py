"""The gcsbridge scene: a robot, its base pose, obstacles, a start and goals; JSON format
``gcsbridge-scene/1``.

A :class:`Scene` holds everything a planning problem needs besides the algorithms: which robot (a name known
to :func:`gcsbridge.robots.load_robot`, e.g. ``"panda"``, or a URDF path), where its base sits in the world,
the obstacles (:class:`~gcsbridge.geometry.Obstacle`: box, sphere, cylinder, capsule, world frame), the start
configuration, one or more goal configurations, optional joint limits overriding the robot's, optional seed
configurations for region inflation, and free-form JSON metadata. SI units throughout: metres and radians.

The JSON layout is documented in ``docs/scenes.md``. Reading validates every field and raises
:class:`~gcsbridge.errors.FileFormatError` naming the offending field (``goals[1]``,
``obstacles[3].quat_wxyz``,
...); writing is atomic (a temporary file in the same folder, then :func:`os.replace`), so a failed write
leaves no half-written file behind.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np

from .._io import atomic_write_text
from ..errors import FileFormatError, InvalidInputError
from ..geometry import Obstacle, quat_wxyz_to_rotation, rotation_to_quat_wxyz
from ..robots import load_robot, robot_names
from .checkers import make_checker

__all__ = ["Pose", "Scene", "SCENE_FORMAT", "read_scene", "write_scene"]

SCENE_FORMAT = "gcsbridge-scene/1"
"""Value of the ``format`` field of a scene file."""

_UNITS = {"length": "m", "angle": "rad"}
_TOP_LEVEL = {
    "format", "name", "robot", "base_pose", "units", "joint_limits", "start", "goals", "seeds", "obstacles",
    "metadata",
}


def _array(value, field: str, *, ndim: int, dim: int | None = None, exc=InvalidInputError) -> np.ndarray:
    """A finite float array of ``ndim`` dimensions (and ``dim`` columns / entries), read-only; errors name the
    field."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as err:
        raise exc(f"scene field {field!r}: expected numbers, got {value!r}") from err
    if ndim == 2 and arr.size == 0:
        arr = arr.reshape(0, dim or 0)
    if arr.ndim != ndim:
        shape = "a list of numbers" if ndim == 1 else "a list of lists of numbers"
        raise exc(f"scene field {field!r}: expected {shape}, got shape {arr.shape}")
    if dim is not None and arr.shape[-1] != dim:
        raise exc(f"scene field {field!r}: expected {dim} values per configuration, got {arr.shape[-1]}")
    if not np.all(np.isfinite(arr)):
        raise exc(f"scene field {field!r}: contains NaN or inf")
    arr.setflags(write=False)
    return arr


@dataclasses.dataclass(frozen=True)
class Pose:
    """A rigid pose: translation ``xyz`` (m) and unit quaternion ``quat_wxyz`` (Hamilton, ``[w, x, y, z]``).

    A point ``p`` of the posed frame is at ``R(quat) p + xyz`` in the world.
    """

    xyz: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))
    quat_wxyz: np.ndarray = dataclasses.field(default_factory=lambda: np.array([1.0, 0.0, 0.0, 0.0]))

    def __post_init__(self) -> None:
        xyz = _array(self.xyz, "base_pose.xyz", ndim=1, dim=3)
        q = _array(self.quat_wxyz, "base_pose.quat_wxyz", ndim=1, dim=4)
        try:
            quat_wxyz_to_rotation(q)
        except InvalidInputError as err:
            raise InvalidInputError(f"scene field 'base_pose.quat_wxyz': {err}") from err
        q = q / np.linalg.norm(q)
        q.setflags(write=False)
        object.__setattr__(self, "xyz", xyz)
        object.__setattr__(self, "quat_wxyz", q)

    @classmethod
    def coerce(cls, value) -> "Pose":
        """A :class:`Pose` from a Pose, ``None`` (identity) or a mapping
        ``{"xyz": ..., "quat_wxyz": ...}``."""
        if value is None:
            return cls()
        if isinstance(value, Pose):
            return value
        if isinstance(value, Mapping):
            unknown = set(value) - {"xyz", "quat_wxyz"}
            if unknown:
                raise InvalidInputError(f"scene field 'base_pose': unknown keys {sorted(unknown)}")
            return cls(value.get("xyz", [0.0, 0.0, 0.0]), value.get("quat_wxyz", [1.0, 0.0, 0.0, 0.0]))
        raise InvalidInputError("scene field 'base_pose': expected a mapping {xyz, quat_wxyz}, got "
                                f"{value!r}")

    @property
    def rotation(self) -> np.ndarray:
        """3x3 rotation matrix."""
        return quat_wxyz_to_rotation(self.quat_wxyz)

    @property
    def matrix(self) -> np.ndarray:
        """4x4 homogeneous transform."""
        T = np.eye(4)
        T[:3, :3] = self.rotation
        T[:3, 3] = self.xyz
        return T

    @property
    def is_identity(self) -> bool:
        """Whether the pose is the identity (to 1e-12)."""
        return bool(np.allclose(self.xyz, 0.0, atol=1e-12) and np.allclose(self.quat_wxyz, [1, 0, 0, 0],
                                                                           atol=1e-12))

    def to_dict(self) -> dict[str, list[float]]:
        """``{"xyz": [...], "quat_wxyz": [...]}``."""
        return {"xyz": self.xyz.tolist(), "quat_wxyz": self.quat_wxyz.tolist()}


def _jsonable(value: Any, field: str) -> Any:
    """Convert numpy scalars / arrays inside metadata to plain JSON types; reject anything else."""
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), field)
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            raise InvalidInputError(f"scene field {field!r}: NaN or inf cannot be written to JSON")
        return v
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise InvalidInputError(f"scene field {field!r}: keys must be strings, got {k!r}")
            out[k] = _jsonable(v, f"{field}.{k}")
        return out
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{field}[{i}]") for i, v in enumerate(value)]
    raise InvalidInputError(f"scene field {field!r}: {type(value).__name__} is not JSON-serializable")


@dataclasses.dataclass(frozen=True, eq=False)
class Scene:
    """A motion-planning scene (SI units: m, rad; obstacles in the world frame).

    Parameters
    ----------
    robot : str
        A robot name for :func:`gcsbridge.robots.load_robot` (``"panda"``, ``"iiwa14"``, ``"dual_iiwa14"``,
        ``"dual_panda"``) or a path to a URDF file.
    base_pose : Pose, mapping or None
        Pose of the robot's base (root link) in the world; ``None`` is the identity.
    obstacles : sequence of Obstacle
        World-frame obstacles.
    start : array_like, shape (dim,), optional
        Start configuration (rad / m per joint).
    goals : sequence of array_like, each shape (dim,)
        Goal configurations (any of them is a goal; MotionBenchMaker has exactly one).
    name : str
        Scene name.
    joint_limits : (lower, upper) or mapping {"lower", "upper"}, optional
        Joint limits overriding the robot's, each shape ``(dim,)`` with ``lower <= upper``. When given, start,
        goals and seeds must lie within them (to 1e-9).
    seeds : array_like, shape (k, dim), optional
        Seed configurations for region inflation (default: none).
    metadata : mapping
        Free-form JSON-serializable information (source, flags such as MotionBenchMaker's ``valid``).

    Raises
    ------
    InvalidInputError
        Naming the field: wrong dimensions, NaN / inf, non-unit quaternion, values outside the joint limits.
    """

    robot: str
    base_pose: Pose | Mapping[str, Any] | None = None
    obstacles: Sequence[Obstacle] = ()
    start: np.ndarray | None = None
    goals: Sequence[np.ndarray] = ()
    name: str = ""
    joint_limits: tuple[np.ndarray, np.ndarray] | None = None
    seeds: np.ndarray | None = None
    metadata: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.robot, (str, os.PathLike)) or not str(self.robot):
            raise InvalidInputError("scene field 'robot': expected a robot name or URDF path, got "
                                    f"{self.robot!r}")
        object.__setattr__(self, "robot", str(self.robot))
        robot_dim, robot_limits = _robot_facts(self.robot)  # validates the name; (None, None) for a URDF path
        if not isinstance(self.name, str):
            raise InvalidInputError(f"scene field 'name': expected a string, got {self.name!r}")
        object.__setattr__(self, "base_pose", Pose.coerce(self.base_pose))
        obstacles = list(self.obstacles)
        for i, o in enumerate(obstacles):
            if not isinstance(o, Obstacle):
                raise InvalidInputError(f"scene field 'obstacles[{i}]': expected an Obstacle, got "
                                        f"{type(o).__name__}")
        object.__setattr__(self, "obstacles", obstacles)
        dim: int | None = robot_dim
        limits = self.joint_limits
        if limits is not None:
            if isinstance(limits, Mapping):
                if set(limits) != {"lower", "upper"}:
                    raise InvalidInputError("scene field 'joint_limits': expected exactly the keys 'lower', "
                                            "'upper'")
                lo, hi = limits["lower"], limits["upper"]
            else:
                try:
                    lo, hi = limits
                except (TypeError, ValueError) as err:
                    raise InvalidInputError("scene field 'joint_limits': expected (lower, upper)") from err
            lo = _array(lo, "joint_limits.lower", ndim=1, dim=dim)
            hi = _array(hi, "joint_limits.upper", ndim=1, dim=lo.shape[0])
            if np.any(lo > hi):
                raise InvalidInputError(
                    f"scene field 'joint_limits': lower > upper at indices {np.flatnonzero(lo > hi).tolist()}"
                )
            limits = (lo, hi)
            dim = lo.shape[0]
        object.__setattr__(self, "joint_limits", limits)
        start = self.start
        if start is not None:
            start = _array(start, "start", ndim=1, dim=dim)
            dim = start.shape[0]
        object.__setattr__(self, "start", start)
        if isinstance(self.goals, np.ndarray) and self.goals.ndim == 1:
            raise InvalidInputError("scene field 'goals': expected a list of configurations, got one "
                                    "configuration")
        goals = []
        for i, g in enumerate(self.goals):
            g = _array(g, f"goals[{i}]", ndim=1, dim=dim)
            dim = g.shape[0]
            goals.append(g)
        object.__setattr__(self, "goals", goals)
        seeds = self.seeds
        if seeds is not None:
            seeds = _array(seeds, "seeds", ndim=2, dim=dim)
            dim = seeds.shape[1] if seeds.shape[0] else dim
        object.__setattr__(self, "seeds", seeds)
        check_limits, whose = (limits, "joint_limits") if limits is not None else (
            robot_limits, f"the joint limits of robot {self.robot!r}")
        if check_limits is not None:
            lo, hi = check_limits
            for field, arr in [("start", start)] + [(f"goals[{i}]", g) for i, g in enumerate(goals)] + [
                (f"seeds[{i}]", s) for i, s in enumerate(seeds if seeds is not None else [])
            ]:
                if arr is not None and (np.any(arr < lo - 1e-9) or np.any(arr > hi + 1e-9)):
                    bad = np.flatnonzero((arr < lo - 1e-9) | (arr > hi + 1e-9)).tolist()
                    j = bad[0]
                    more = f" (and {len(bad) - 1} more joint(s): {bad[1:]})" if len(bad) > 1 else ""
                    raise InvalidInputError(
                        f"scene field {field!r}: joint {j} = {float(arr[j]):.6g} is outside {whose} "
                        f"[{float(lo[j]):.6g}, {float(hi[j]):.6g}]{more}")
        if not isinstance(self.metadata, Mapping):
            raise InvalidInputError("scene field 'metadata': expected a mapping, got "
                                    f"{type(self.metadata).__name__}")
        object.__setattr__(self, "metadata", _jsonable(dict(self.metadata), "metadata"))

    # ------------------------------------------------------------------ properties
    @property
    def dim(self) -> int | None:
        """Configuration dimension (from start, goals, seeds or joint limits), or None if none is given."""
        if self.start is not None:
            return int(self.start.shape[0])
        if self.goals:
            return int(self.goals[0].shape[0])
        if self.joint_limits is not None:
            return int(self.joint_limits[0].shape[0])
        if self.seeds is not None and self.seeds.shape[0]:
            return int(self.seeds.shape[1])
        return None

    @functools.cached_property
    def checker(self):
        """The scene's default collision checker, ``make_checker(self)`` (built on first access, then cached).

        A :class:`~gcsbridge.collision.spheres.SphereRobotChecker` with the scene's base pose, joint limits
        and collision filters; call :func:`gcsbridge.scenes.make_checker` directly for other options.
        """
        return make_checker(self)

    def replace(self, **changes) -> "Scene":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def obstacles_in_base_frame(self) -> list[Obstacle]:
        """The obstacles expressed in the robot's base frame (identical objects when the base pose is
        identity)."""
        if self.base_pose.is_identity:
            return list(self.obstacles)
        R0, t0 = self.base_pose.rotation, self.base_pose.xyz
        out = []
        for o in self.obstacles:
            R = R0.T @ o.rotation
            out.append(dataclasses.replace(o, center=R0.T @ (o.center - t0),
                                           quat_wxyz=rotation_to_quat_wxyz(R)))
        return out

    # ------------------------------------------------------------------ JSON
    def to_dict(self) -> dict[str, Any]:
        """The JSON-ready dictionary of the ``gcsbridge-scene/1`` format."""
        d: dict[str, Any] = {
            "format": SCENE_FORMAT,
            "name": self.name,
            "robot": self.robot,
            "base_pose": self.base_pose.to_dict(),
            "units": dict(_UNITS),
            "joint_limits": None
            if self.joint_limits is None
            else {"lower": self.joint_limits[0].tolist(), "upper": self.joint_limits[1].tolist()},
            "start": None if self.start is None else self.start.tolist(),
            "goals": [g.tolist() for g in self.goals],
            "seeds": None if self.seeds is None else self.seeds.tolist(),
            "obstacles": [o.to_dict() for o in self.obstacles],
            "metadata": self.metadata,
        }
        return d

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> "Scene":
        """Validate and build a scene from a ``gcsbridge-scene/1`` dictionary (FileFormatError names the
        field)."""
        if not isinstance(d, Mapping):
            raise FileFormatError(f"a scene must be a JSON object, got {type(d).__name__}")
        fmt = d.get("format")
        if fmt != SCENE_FORMAT:
            raise FileFormatError(f"scene field 'format': expected {SCENE_FORMAT!r}, got {fmt!r}")
        unknown = set(d) - _TOP_LEVEL
        if unknown:
            raise FileFormatError(f"scene: unknown fields {sorted(unknown)} (expected a subset of "
                                  f"{sorted(_TOP_LEVEL)})")
        for field in ("robot", "goals", "obstacles"):
            if field not in d:
                raise FileFormatError(f"scene is missing the field {field!r}")
        units = d.get("units", _UNITS)
        if units is not None and dict(units) != _UNITS:
            raise FileFormatError(f"scene field 'units': only SI {_UNITS} is supported, got {units!r}")
        if not isinstance(d["robot"], str):
            raise FileFormatError(f"scene field 'robot': expected a string, got {d['robot']!r}")
        if not isinstance(d["goals"], list):
            raise FileFormatError("scene field 'goals': expected a list of configurations, got "
                                  f"{d['goals']!r}")
        if d["goals"] and not all(isinstance(g, list) for g in d["goals"]):
            raise FileFormatError("scene field 'goals': expected a list of configurations (lists of numbers)")
        if not isinstance(d["obstacles"], list):
            raise FileFormatError("scene field 'obstacles': expected a list, got "
                                  f"{type(d['obstacles']).__name__}")
        obstacles = []
        for i, od in enumerate(d["obstacles"]):
            try:
                obstacles.append(Obstacle.from_dict(od))
            except InvalidInputError as err:
                raise FileFormatError(f"scene field 'obstacles[{i}]': {err}") from err
        try:
            return cls(
                robot=d["robot"],
                base_pose=d.get("base_pose"),
                obstacles=obstacles,
                start=d.get("start"),
                goals=d["goals"],
                name=d.get("name", "") or "",
                joint_limits=d.get("joint_limits"),
                seeds=d.get("seeds"),
                metadata=d.get("metadata") or {},
            )
        except FileFormatError:
            raise
        except InvalidInputError as err:
            raise FileFormatError(str(err)) from err

    def to_json(self, *, indent: int | None = 1) -> str:
        """The scene as a JSON string (``allow_nan=False``)."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    @classmethod
    def from_json(cls, text: str) -> "Scene":
        """Parse a JSON string; NaN / Infinity literals and malformed JSON raise FileFormatError."""
        def _reject(const: str):
            raise FileFormatError(f"scene JSON contains the non-finite literal {const}")

        try:
            d = json.loads(text, parse_constant=_reject)
        except json.JSONDecodeError as err:
            raise FileFormatError(f"scene JSON is malformed: {err}") from err
        return cls.from_dict(d)

    def save(self, path) -> Path:
        """Write the scene to ``path`` atomically (temporary file + rename); returns the path."""
        return write_scene(self, path)

    @classmethod
    def load(cls, path) -> "Scene":
        """Read a scene file; a relative URDF path in ``robot`` is resolved against the file's folder."""
        return read_scene(path)

    # ------------------------------------------------------------------ comparison
    def __eq__(self, other: object) -> bool:
        """Same fields, every number equal to 1e-12 (quaternions are re-normalized when read back)."""
        if not isinstance(other, Scene):
            return NotImplemented
        return _close(self.to_dict(), other.to_dict())

    def __repr__(self) -> str:
        return (
            f"Scene(name={self.name!r}, robot={self.robot!r}, dim={self.dim}, "
            f"obstacles={len(self.obstacles)}, goals={len(self.goals)}, "
            f"seeds={0 if self.seeds is None else len(self.seeds)})"
        )


def _robot_facts(robot: str) -> tuple[int | None, tuple[np.ndarray, np.ndarray] | None]:
    """``(dof, (lower, upper))`` of a built-in robot name; ``(None, None)`` for a URDF path (checked on load).

    Raises InvalidInputError for a name that is neither a built-in robot nor a URDF path, so that a typo
    (``"pandaa"``) fails when the scene is made, not when its checker is built.
    """
    if robot in robot_names():
        return _builtin_robot_facts(robot)
    if robot.lower().endswith(".urdf") or os.path.isfile(robot):
        return None, None
    raise InvalidInputError(f"scene field 'robot': unknown robot {robot!r}; expected one of {robot_names()} "
                            "or the path of a URDF file")


@functools.lru_cache(maxsize=None)
def _builtin_robot_facts(name: str) -> tuple[int, tuple[np.ndarray, np.ndarray]]:
    r = load_robot(name)
    lo, hi = np.array(r.lower, dtype=float), np.array(r.upper, dtype=float)
    lo.setflags(write=False)
    hi.setflags(write=False)
    return int(r.dim), (lo, hi)


def _close(a: Any, b: Any, tol: float = 1e-12) -> bool:
    """Structural equality of JSON-like values with floats compared to ``tol``."""
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k], tol) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_close(x, y, tol) for x, y in zip(a, b))
    if isinstance(a, bool) or isinstance(b, bool) or a is None or b is None:
        return a is b or a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return abs(a - b) <= tol
    return a == b


def write_scene(scene: Scene, path) -> Path:
    """Write ``scene`` as JSON to ``path`` atomically: nothing is left behind if anything fails."""
    path = Path(path)
    text = scene.to_json()  # serialize first: errors here touch no file
    atomic_write_text(path, text + "\n")
    return path


def read_scene(path) -> Scene:
    """Read a ``gcsbridge-scene/1`` JSON file (FileFormatError names the file and the field on bad input)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise FileFormatError(f"cannot read scene file {str(path)!r}: {err}") from err
    try:
        scene = Scene.from_json(text)
    except FileFormatError as err:
        raise FileFormatError(f"{path}: {err}") from err
    robot = scene.robot
    if robot.lower().endswith(".urdf") and not os.path.isabs(robot):
        scene = scene.replace(robot=str((path.parent / robot).resolve()))
    return scene
