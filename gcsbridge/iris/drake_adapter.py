"""Optional adapter to Drake's ``IrisZo`` and ``IrisNp2`` (pydrake imported only inside the functions here).

Drake's region generators need a Drake ``CollisionChecker`` (a C++ object; a Python checker cannot be passed),
so :func:`build_drake_checker` rebuilds the same geometry as a ``SceneGraphCollisionChecker``:

* :class:`~gcsbridge.collision.toys.PointWorld` in 2-D or 3-D: a sphere of ``robot_radius`` (``1e-6`` for a
  point) on prismatic x/y(/z) joints among the world's boxes (rotated allowed) and balls; 2-D obstacles are
  extruded to 1 m along z. General ``HPolyhedron`` obstacles are not supported (Drake would need meshes).
* sphere-model robot checkers (``SphereRobotChecker``: ``robot`` with ``urdf_path``, ``base_link``,
  ``primitives``, ``collision_link_pairs``; ``obstacles`` as :class:`~gcsbridge.geometry.Obstacle`): the
  robot's spherized URDF welded at ``base_pose`` plus one welded body per obstacle, self-collision restricted
  to the robot model's enabled link pairs (the same construction as ``gcsbridge bench collision``).
* or pass your own pydrake checker (``drake_checker=``), e.g. one built from a full Drake model.

:class:`DrakeInflator` implements :class:`~gcsbridge.iris.base.RegionInflator` and is picklable: the Drake
objects are rebuilt lazily in every process.
"""

from __future__ import annotations

import copy
import dataclasses
import importlib.util
import time
from typing import TYPE_CHECKING

import numpy as np

from .._validation import check_instance, check_scalar
from ..errors import InCollisionError, InvalidInputError, MarginError
from ..sets import HPolyhedron
from ..typing import RngLike, as_config, as_rng
from .base import InflationResult
from .zo import IrisZoOptions

if TYPE_CHECKING:  # pragma: no cover
    from ..collision.base import CollisionChecker

__all__ = ["drake_available", "build_drake_checker", "to_drake_iris_zo_options", "to_drake_iris_np2_options",
           "DrakeInflator"]


def drake_available() -> bool:
    """Whether ``pydrake`` can be imported (without importing it)."""
    return importlib.util.find_spec("pydrake") is not None


def _require_drake() -> None:
    if not drake_available():
        raise ImportError("pydrake is not installed: `pip install drake` to use the Drake inflators")


_INERTIAL = ('<inertial><mass value="1"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="1e-3"/>'
             "</inertial>")


def _rpy_from_rotation(R: np.ndarray) -> tuple[float, float, float]:
    """URDF roll-pitch-yaw (fixed-axis XYZ) of a rotation matrix."""
    sy = -R[2, 0]
    pitch = float(np.arcsin(np.clip(sy, -1.0, 1.0)))
    if abs(sy) < 1 - 1e-9:
        roll = float(np.arctan2(R[2, 1], R[2, 2]))
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
    else:  # gimbal lock
        roll = float(np.arctan2(-R[1, 2], R[1, 1]))
        yaw = 0.0
    return roll, pitch, yaw


def _origin(xyz, R=None) -> str:
    rpy = (0.0, 0.0, 0.0) if R is None else _rpy_from_rotation(np.asarray(R, float))
    return (f'<origin xyz="{xyz[0]:.17g} {xyz[1]:.17g} {xyz[2]:.17g}" '
            f'rpy="{rpy[0]:.17g} {rpy[1]:.17g} {rpy[2]:.17g}"/>')


def _point_world_urdfs(world) -> tuple[str, str]:
    """URDF strings (robot, obstacles) for a ``PointWorld`` in 2-D or 3-D."""
    from ..collision.toys import Ball, Box

    n = int(world.dim)
    if n not in (2, 3):
        raise InvalidInputError(f"build_drake_checker: a PointWorld must be 2-D or 3-D for Drake, got {n}-D")
    r = max(float(world.robot_radius), 1e-6)
    axes = ["1 0 0", "0 1 0", "0 0 1"][:n]
    links = ['<link name="base"/>']
    joints = ['<joint name="weld" type="fixed"><parent link="world"/><child link="base"/></joint>']
    parent = "base"
    for k in range(n):
        child = f"slider{k}" if k < n - 1 else "ball"
        geom = (
            f'<collision name="ball"><geometry><sphere radius="{r:.17g}"/></geometry></collision>'
            if child == "ball" else ""
        )
        links.append(f'<link name="{child}">{_INERTIAL}{geom}</link>')
        joints.append(
            f'<joint name="q{k}" type="prismatic"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="{axes[k]}"/><limit lower="{world.lower[k]:.17g}" upper="{world.upper[k]:.17g}" '
            'effort="1" velocity="1"/></joint>'
        )
        parent = child
    robot = '<?xml version="1.0"?><robot name="point_robot">' + "".join(links + joints) + "</robot>"
    geoms = []
    for j, obs in enumerate(world.obstacles):
        if isinstance(obs, Ball):
            c = np.zeros(3)
            c[:n] = obs.center
            g = f'<sphere radius="{obs.radius:.17g}"/>'
            R = None
        elif isinstance(obs, Box):
            c = np.zeros(3)
            c[:n] = obs.center
            h = np.full(3, 0.5)
            h[:n] = obs.half_extents
            R = np.eye(3)
            R[:n, :n] = obs.rotation
            g = f'<box size="{2 * h[0]:.17g} {2 * h[1]:.17g} {2 * h[2]:.17g}"/>'
        else:
            raise InvalidInputError(
                f"build_drake_checker: obstacle {j} is a {type(obs).__name__}; only Box and Ball convert to "
                "Drake"
            )
        geoms.append(f'<collision name="obs{j}">{_origin(c, R)}<geometry>{g}</geometry></collision>')
    obstacles = (
        '<?xml version="1.0"?><robot name="obstacles"><link name="obstacles">' + "".join(geoms)
        + '</link><joint name="weld_obstacles" type="fixed"><parent link="world"/><child link="obstacles"/>'
        "</joint></robot>"
    )
    return robot, obstacles


def build_drake_checker(checker: CollisionChecker, *, edge_step_size: float | None = None):
    """A pydrake ``SceneGraphCollisionChecker`` with the same geometry as ``checker`` (see the module
    docstring).

    Parameters
    ----------
    checker : PointWorld or a sphere-model robot checker
    edge_step_size : float, optional
        Drake's edge step (default ``checker.resolution``).

    Returns
    -------
    pydrake.planning.SceneGraphCollisionChecker
    """
    _require_drake()
    from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker

    step = float(edge_step_size if edge_step_size is not None else getattr(checker, "resolution", 0.01))
    builder = RobotDiagramBuilder(time_step=0.0)
    parser = builder.parser()
    parser.SetAutoRenaming(True)
    robot_instances = []
    robot_model = getattr(checker, "robot", None)
    if hasattr(checker, "robot_radius") and hasattr(checker, "obstacles") and robot_model is None:
        robot_urdf, obst_urdf = _point_world_urdfs(checker)
        robot_instances = list(parser.AddModelsFromString(robot_urdf, "urdf"))
        parser.AddModelsFromString(obst_urdf, "urdf")
    elif robot_model is not None and getattr(robot_model, "urdf_path", None):
        return _sphere_robot_drake_checker(checker, step)
    else:
        raise InvalidInputError(
            f"build_drake_checker: cannot convert {type(checker).__name__} to Drake; pass drake_checker= "
            "instead"
        )
    diagram = builder.Build()
    dchecker = SceneGraphCollisionChecker(
        model=diagram, robot_model_instances=robot_instances, edge_step_size=step,
        env_collision_padding=float(getattr(checker, "padding", 0.0) or 0.0), self_collision_padding=0.0,
    )
    return dchecker


def _sphere_robot_drake_checker(checker, step: float):
    """Drake checker for a sphere-model robot checker (``SphereRobotChecker``): the robot's URDF primitives
    (its spherized URDF) welded at ``base_pose``, one welded body per obstacle (cylinders as the checker
    models them), self-collision only between the link pairs the robot model enables, and the checker's
    ignored (obstacle, link) pairs filtered."""
    from pydrake.geometry import Box, Capsule, Cylinder, Sphere
    from pydrake.math import RigidTransform, RotationMatrix
    from pydrake.multibody.plant import CoulombFriction
    from pydrake.multibody.tree import SpatialInertia
    from pydrake.planning import RobotDiagramBuilder, SceneGraphCollisionChecker

    robot = checker.robot
    cylinder_model = getattr(checker, "cylinder_model", "capsule")
    builder = RobotDiagramBuilder(time_step=0.0)
    plant = builder.plant()
    (inst,) = builder.parser().AddModels(str(robot.urdf_path))
    base_link = getattr(robot, "base_link", None)
    pose = getattr(checker, "base_pose", None)
    pose = np.eye(4) if pose is None else np.asarray(getattr(pose, "matrix", pose), float)
    if base_link and base_link != "world":
        plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(base_link, inst), RigidTransform(pose))
    env = plant.AddModelInstance("environment")
    bodies: dict[str, list] = {}
    for k, o in enumerate(checker.obstacles):
        name = o.name or f"obstacle_{k}"
        body = plant.AddRigidBody(f"{name}_{k}", env, SpatialInertia.SolidBoxWithMass(1.0, 0.1, 0.1, 0.1))
        X_WB = RigidTransform(RotationMatrix(o.rotation), o.center)
        plant.WeldFrames(plant.world_frame(), body.body_frame(), X_WB)
        if o.type == "box" or (o.type == "cylinder" and cylinder_model == "box"):
            h = o.half_extents if o.type == "box" else np.array([o.radius, o.radius, o.length / 2])
            shape = Box(*(2 * np.asarray(h, float)))
        elif o.type == "sphere":
            shape = Sphere(o.radius)
        elif o.type == "capsule" or cylinder_model == "capsule":
            shape = Capsule(o.radius, o.length)
        else:
            shape = Cylinder(o.radius, o.length)
        plant.RegisterCollisionGeometry(body, RigidTransform(), shape, f"{name}_{k}", CoulombFriction())
        bodies.setdefault(o.name, []).append(body)
    plant.Finalize()
    diagram = builder.Build()
    padding = float(getattr(checker, "padding", 0.0) or 0.0)
    dchecker = SceneGraphCollisionChecker(model=diagram, robot_model_instances=[inst], edge_step_size=step,
                                          env_collision_padding=padding, self_collision_padding=0.0)
    if getattr(checker, "self_collision", True):
        enabled = {frozenset(p) for p in robot.collision_link_pairs}
    else:
        enabled = set()
    with_geom = sorted({p.link for p in robot.primitives if p.kind != "mesh"})
    for i, a in enumerate(with_geom):
        for b in with_geom[i + 1:]:
            if frozenset((a, b)) not in enabled:
                body_a, body_b = plant.GetBodyByName(a, inst), plant.GetBodyByName(b, inst)
                dchecker.SetCollisionFilteredBetween(body_a, body_b, True)
    for oname, link in getattr(checker, "ignored_obstacle_links", ()):
        for body in bodies.get(oname, []):
            dchecker.SetCollisionFilteredBetween(body, plant.GetBodyByName(link, inst), True)
    return dchecker


def _fill_sampled(dst, o: IrisZoOptions, random_seed: int) -> None:
    for name in (
        "num_particles", "tau", "delta", "epsilon", "max_iterations", "max_iterations_separating_planes",
        "max_separating_planes_per_iteration", "require_sample_point_is_contained",
        "configuration_space_margin", "relax_margin", "termination_threshold",
        "relative_termination_threshold", "remove_all_collisions_possible", "mixing_steps", "verbose",
    ):
        setattr(dst, name, getattr(o, name))
    dst.random_seed = int(random_seed)


def to_drake_iris_zo_options(options: IrisZoOptions | None = None, *, random_seed: int = 1234,
                             parallelism: int | None = None):
    """pydrake ``IrisZoOptions`` with the same values as our :class:`IrisZoOptions` (solver options
    excepted)."""
    _require_drake()
    from pydrake.planning import IrisZoOptions as DrakeIrisZoOptions

    o = options or IrisZoOptions()
    d = DrakeIrisZoOptions()
    d.bisection_steps = o.bisection_steps
    _fill_sampled(d.sampled_iris_options, o, random_seed)
    if parallelism is not None:
        from pydrake.common import Parallelism

        d.sampled_iris_options.parallelism = Parallelism(int(parallelism))
    return d


def to_drake_iris_np2_options(options: IrisZoOptions | None = None, *, random_seed: int = 1234,
                              parallelism: int | None = None):
    """pydrake ``IrisNp2Options`` sharing the sampled-IRIS values of ``options``."""
    _require_drake()
    from pydrake.planning import IrisNp2Options

    o = options or IrisZoOptions()
    d = IrisNp2Options()
    _fill_sampled(d.sampled_iris_options, o, random_seed)
    if parallelism is not None:
        from pydrake.common import Parallelism

        d.sampled_iris_options.parallelism = Parallelism(int(parallelism))
    return d


class DrakeInflator:
    """:class:`~gcsbridge.iris.base.RegionInflator` calling Drake's ``IrisZo`` (``kind="iris_zo"``) or
    ``IrisNp2``.

    Parameters
    ----------
    kind : {"iris_zo", "iris_np2"}
    checker : CollisionChecker, optional
        Our checker, converted by :func:`build_drake_checker` (lazily, once per process).
    drake_checker : pydrake CollisionChecker, optional
        Use this one instead (not picklable; the inflator then is not either).
    options : IrisZoOptions, optional
        Converted with :func:`to_drake_iris_zo_options` / :func:`to_drake_iris_np2_options`.
    parallelism : int, optional
        Drake threads (default: Drake's ``Parallelism.Max()``).
    edge_step_size : float, optional

    The seed ball is ``options.starting_ellipsoid_radius``; Drake's ``random_seed`` is drawn from ``rng``.
    The ``certificate`` of the result is None (Drake reports none).
    """

    def __init__(self, kind: str = "iris_zo", checker: CollisionChecker | None = None, *,
                 drake_checker=None,
                 options: IrisZoOptions | None = None, parallelism: int | None = None,
                 edge_step_size: float | None = None) -> None:
        if kind not in ("iris_zo", "iris_np2"):
            raise InvalidInputError(f"DrakeInflator: kind must be 'iris_zo' or 'iris_np2', got {kind!r}")
        if checker is None and drake_checker is None:
            raise InvalidInputError(
                "DrakeInflator: give checker= (ours, converted) or drake_checker= (pydrake)"
            )
        _require_drake()
        self.kind = kind
        self.name = "drake_" + kind
        self.checker = checker
        options = IrisZoOptions() if options is None else options
        self.options = check_instance(options, "DrakeInflator: options", IrisZoOptions)
        self.parallelism = check_scalar(parallelism, "DrakeInflator: parallelism", int, min_val=1,
                                        optional=True)
        self.edge_step_size = check_scalar(edge_step_size, "DrakeInflator: edge_step_size", min_val=0.0,
                                           include_min=False, optional=True)
        self._drake_checker = drake_checker

    def __getstate__(self):
        state = dict(self.__dict__)
        if self.checker is None:
            raise TypeError(
                "DrakeInflator built from a pydrake checker cannot be pickled; pass checker= instead"
            )
        state["_drake_checker"] = None
        return state

    @property
    def drake_checker(self):
        """The pydrake ``CollisionChecker`` (built on first use)."""
        if self._drake_checker is None:
            self._drake_checker = build_drake_checker(self.checker, edge_step_size=self.edge_step_size)
        return self._drake_checker

    def inflate(self, seed, domain: HPolyhedron, *, rng: RngLike = None) -> InflationResult:
        """Run Drake's generator at ``seed``; returns the region as an :class:`InflationResult`.

        Raises :class:`~gcsbridge.errors.InCollisionError` for a seed in collision (Drake's checker) and
        :class:`~gcsbridge.errors.MarginError` where Drake refuses the seed because it lies within
        ``configuration_space_margin`` of a collision (as :class:`~gcsbridge.iris.IrisZoInflator` does), so
        BinaryInflation counts the point as refused instead of stopping."""
        from pydrake.geometry.optimization import HPolyhedron as DHPolyhedron
        from pydrake.geometry.optimization import Hyperellipsoid as DHyperellipsoid

        seed = as_config(seed, dim=domain.ambient_dimension, name="seed")
        dc = self.drake_checker
        if not dc.CheckConfigCollisionFree(seed):
            raise InCollisionError(
                f"DrakeInflator: the seed {seed.tolist()} is in collision (Drake's checker)"
            )
        random_seed = int(as_rng(rng).integers(0, 2**31 - 1))
        E0 = DHyperellipsoid.MakeHypersphere(self.options.starting_ellipsoid_radius, seed)
        D = DHPolyhedron(np.asarray(domain.A), np.asarray(domain.b))
        t0 = time.perf_counter()
        try:
            if self.kind == "iris_zo":
                from pydrake.planning import IrisZo

                opts = to_drake_iris_zo_options(self.options, random_seed=random_seed,
                                                parallelism=self.parallelism)
                P = IrisZo(dc, E0, D, opts)
            else:
                from pydrake.planning import IrisNp2

                opts = to_drake_iris_np2_options(self.options, random_seed=random_seed,
                                                 parallelism=self.parallelism)
                P = IrisNp2(dc, E0, D, opts)
        except RuntimeError as exc:
            # Drake refuses a centre within configuration_space_margin of a collision, as our IRIS-ZO does
            # (MarginError); any other RuntimeError of Drake is passed on unchanged.
            if "configuration_space_margin of being infeasible" not in str(exc):
                raise
            raise MarginError(
                f"{self.name}: the ellipsoid centre is within configuration_space_margin "
                f"({self.options.configuration_space_margin:g}) of being infeasible (Drake: {exc}); "
                f"lower the margin or set relax_margin=True"
            ) from exc
        seconds = time.perf_counter() - t0
        return InflationResult(region=HPolyhedron(P.A(), P.b()), seed=seed, certificate=None, num_checks=0,
                               seconds=seconds, generator=self.name)

    def with_relaxed_margin(self) -> "DrakeInflator":
        """A copy with ``relax_margin=True`` (Drake's ``sampled_iris_options.relax_margin``), as
        :meth:`gcsbridge.iris.IrisZoInflator.with_relaxed_margin`."""
        out = copy.copy(self)
        out.options = dataclasses.replace(self.options, relax_margin=True)
        return out

    def __repr__(self) -> str:
        return f"DrakeInflator(kind={self.kind!r})"
