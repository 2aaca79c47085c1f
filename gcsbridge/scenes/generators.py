"""Seeded generators of randomized Panda scenes in the MotionBenchMaker families.

MotionBenchMaker (Chamzas et al., RA-L 2021) builds each problem of a family by perturbing a nominal scene:
the whole piece of furniture (box, cage, table, bookshelf) is placed at a random azimuth around the robot with
small pose noise, and the loose objects (cans, cubes, table clutter) are moved on their support. A goal is an
IK solution grasping a target object. :func:`generate_scene` follows the same recipe with the shipped sample
problems as nominal scenes, in the *same geometry ranges as the samples*:

1. pick one of the family's sample problems ``k`` (its obstacles, start and goal are a valid problem);
2. rotate the whole scene about the world z axis (through the robot base) by ``Delta``, chosen so that the
   furniture's azimuth stays within the range spanned by the family's samples, and add ``Delta`` to joint 1 of
   the start and goal (the Panda's first joint turns the whole arm about the same axis, so the problem stays
   valid up to the fixed base link) -- kept within the joint limits;
3. jitter the furniture's pose by a few millimetres / centi-radians (``pose_noise``);
4. move each loose object, with probability ``move_probability``, to a pose drawn uniformly in the box spanned
   by that object's poses (relative to the furniture) across the family's samples;
5. keep the scene only if the start and every goal are collision-free under ``checker_factory`` (default:
   :func:`make_checker`, the 59-sphere Panda model), otherwise try again (up to ``max_attempts``).

Everything random comes from ``rng`` (same seed, same scene).
"""

from __future__ import annotations

import functools
from typing import Any, Callable

import numpy as np

from .._validation import check_scalar
from ..collision import CollisionChecker
from ..errors import InCollisionError, InvalidInputError
from ..geometry import Obstacle, rotation_to_quat_wxyz
from ..typing import RngLike, as_rng
from .checkers import make_checker
from .format import Scene
from .mbm import load_mbm_problems

__all__ = ["FAMILIES", "generate_scene", "make_checker", "family_ranges"]

FAMILIES = ("cage", "box", "table_pick", "table_under_pick", "bookshelf_small", "bookshelf_tall",
            "bookshelf_thin")
"""Scene families :func:`generate_scene` knows."""

_REFERENCE = {
    "box": "base",
    "cage": "base",
    "table_pick": "table_top",
    "table_under_pick": "table_top",
    "bookshelf_small": "shelf_bottom",
    "bookshelf_tall": "shelf_bottom",
    "bookshelf_thin": "shelf_bottom",
}


def _rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _yaw(R: np.ndarray) -> float:
    return float(np.arctan2(R[1, 0], R[0, 0]))


@functools.lru_cache(maxsize=None)
def family_ranges(family: str) -> dict[str, Any]:
    """The geometry ranges of a family, measured on its shipped sample problems.

    Returns a dictionary with ``reference`` (the furniture obstacle whose frame the others are expressed in),
    ``azimuth`` ``(min, max)`` of the furniture centre around the robot (rad), and ``objects``: for each
    obstacle name, ``lo`` / ``hi`` of its local ``[x, y, z, yaw]`` relative to the furniture frame (m, rad)
    across samples, and whether it is ``upright`` (only upright objects have their yaw varied).
    """
    if family not in FAMILIES:
        raise InvalidInputError(f"unknown scene family {family!r}; expected one of {FAMILIES}")
    ref = _REFERENCE[family]
    problems = load_mbm_problems(family)
    az, local = [], {}
    for p in problems:
        obs = {o.name: o for o in p.obstacles}
        R0, c0 = obs[ref].rotation, obs[ref].center
        az.append(float(np.arctan2(c0[1], c0[0])))
        for name, o in obs.items():
            Rl = R0.T @ o.rotation
            upright = bool(abs(Rl[2, 2] - 1.0) < 1e-9)
            v = np.r_[R0.T @ (o.center - c0), _yaw(Rl) if upright else 0.0]
            local.setdefault(name, {"values": [], "upright": True})
            local[name]["values"].append(v)
            local[name]["upright"] &= upright
    objects = {}
    for name, d in local.items():
        V = np.array(d["values"])
        objects[name] = {"lo": V.min(axis=0), "hi": V.max(axis=0), "upright": d["upright"]}
    return {"reference": ref, "azimuth": (min(az), max(az)), "objects": objects}


def _perturbed(family: str, base: Scene, gen: np.random.Generator, pose_noise: tuple[float, float],
               move_probability: float) -> tuple[Scene, dict[str, Any]] | None:
    """One randomized copy of the sample problem ``base`` (steps 2--4 of the module docstring)."""
    info = family_ranges(family)
    obs = {o.name: o for o in base.obstacles}
    ref = obs[info["reference"]]
    R0, c0 = ref.rotation, ref.center
    lower, upper = base.joint_limits
    # 2. rotation about the world z axis, within the samples' azimuth range and the joint-1 limits
    phi = float(np.arctan2(c0[1], c0[0]))
    q0 = np.array([base.start[0]] + [g[0] for g in base.goals])
    lo = max(info["azimuth"][0] - phi, float(lower[0] - q0.min()))
    hi = min(info["azimuth"][1] - phi, float(upper[0] - q0.max()))
    if lo > hi:
        return None
    delta = float(gen.uniform(lo, hi))
    # 3. furniture pose noise: translation (m) and yaw (rad) about its own centre
    dxyz = gen.uniform(-pose_noise[0], pose_noise[0], size=3)
    dyaw = float(gen.uniform(-pose_noise[1], pose_noise[1]))
    Rz = _rz(delta)
    R0n = Rz @ R0 @ _rz(dyaw)
    c0n = Rz @ c0 + dxyz
    new_obs = []
    for o in base.obstacles:
        rng_o = info["objects"][o.name]
        Rl = R0.T @ o.rotation
        p_loc = R0.T @ (o.center - c0)
        width = rng_o["hi"] - rng_o["lo"]
        movable = bool(np.any(width > 1e-6))
        if movable and gen.random() < move_probability:
            v = rng_o["lo"] + gen.random(4) * width
            p_loc = np.where(width[:3] > 1e-6, v[:3], p_loc)
            if rng_o["upright"] and width[3] > 1e-6:
                Rl = _rz(v[3] - _yaw(Rl)) @ Rl
        R = R0n @ Rl
        new_obs.append(Obstacle(o.type, c0n + R0n @ p_loc, rotation_to_quat_wxyz(R), o.half_extents, o.radius,
                                o.length, o.name))
    start = base.start.copy()
    start[0] += delta
    goals = []
    for g in base.goals:
        g = g.copy()
        g[0] += delta
        goals.append(g)
    return base.replace(obstacles=new_obs, start=start, goals=goals), {"delta": delta, "dyaw": dyaw,
                                                                      "dxyz": dxyz.tolist()}


def generate_scene(
    family: str,
    rng: RngLike = None,
    *,
    checker_factory: Callable[[Scene], CollisionChecker] | None = make_checker,
    max_attempts: int = 100,
    pose_noise: tuple[float, float] = (0.01, 0.02),
    move_probability: float = 0.5,
) -> Scene:
    """A randomized Panda scene of a MotionBenchMaker family with a collision-free start and goal.

    Parameters
    ----------
    family : str
        One of :data:`FAMILIES`: ``cage``, ``box``, ``table_pick``, ``table_under_pick``, ``bookshelf_small``,
        ``bookshelf_tall``, ``bookshelf_thin``.
    rng : int, Generator or None
        Randomness (:func:`gcsbridge.typing.as_rng`); the same seed gives the same scene.
    checker_factory : callable or None
        ``checker_factory(scene) -> CollisionChecker`` used to accept only scenes whose start and goals are
        collision-free (default :func:`make_checker`: the 59-sphere Panda model). ``None`` skips validation.
    max_attempts : int
        Number of randomized candidates tried before giving up.
    pose_noise : (float, float)
        Half-widths of the uniform noise on the furniture's position (m, each axis) and yaw (rad).
    move_probability : float
        Probability that each loose object is moved to a random pose within the samples' range.

    Returns
    -------
    Scene
        ``name`` ``"gen/<family>/<k>"``; ``metadata`` has ``family``, ``base_problem`` (index of the sample
        problem it perturbs), the perturbation (``delta`` = rotation about z, ``dyaw``, ``dxyz``),
        ``attempts``, ``cylinder_model`` and ``validated``.

    Raises
    ------
    InvalidInputError
        Unknown family or bad parameters.
    InCollisionError
        If no candidate had a collision-free start and goal within ``max_attempts``.
    """
    info = family_ranges(family)  # validates the family
    max_attempts = check_scalar(max_attempts, "max_attempts", int, min_val=1)
    move_probability = check_scalar(move_probability, "move_probability", min_val=0, max_val=1)
    if len(pose_noise) != 2:
        raise InvalidInputError(f"pose_noise must be two non-negative numbers (m, rad), got {pose_noise!r}")
    pose_noise = tuple(check_scalar(v, f"pose_noise[{i}]", min_val=0) for i, v in enumerate(pose_noise))
    gen = as_rng(rng)
    problems = load_mbm_problems(family)
    for attempt in range(1, max_attempts + 1):
        k = int(gen.integers(len(problems)))
        out = _perturbed(family, problems[k], gen, pose_noise, move_probability)
        if out is None:
            continue
        scene, pert = out
        if checker_factory is not None:
            checker = checker_factory(scene)
            if not np.all(checker.are_free(np.vstack([scene.start[None], *[g[None] for g in scene.goals]]))):
                continue
        meta = {
            "family": family,
            "generator": "gcsbridge.scenes.generators.generate_scene",
            "source": "perturbation of a MotionBenchMaker sample problem (Chamzas et al., RA-L 2021)",
            "base_problem": k,
            "base_problem_index": problems[k].metadata["index"],
            "attempts": attempt,
            "cylinder_model": problems[k].metadata["cylinder_model"],
            "validated": checker_factory is not None,
            "reference": info["reference"],
            **pert,
        }
        return scene.replace(name=f"gen/{family}/{k}", metadata=meta)
    raise InCollisionError(
        f"generate_scene({family!r}): no candidate with a collision-free start and goal in {max_attempts} "
        "attempts"
    )
