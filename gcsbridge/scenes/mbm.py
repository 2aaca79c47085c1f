"""MotionBenchMaker sample problems (Panda) shipped as package data, loaded as
:class:`~gcsbridge.scenes.format.Scene`.

Source: MotionBenchMaker (Chamzas et al., "MotionBenchMaker: A Tool to Generate and Benchmark Motion Planning
Datasets", RA-L 2021), the Panda problems as redistributed with the VAMP planner (vamp-planner 0.6.4,
Apache-2.0), converted from MoveIt YAML to the ``gcsbridge-mbm-json/1`` JSON files in
``gcsbridge/scenes/data/mbm_sample/`` (five problems per scene family; the schema is in each file).

Cylinders are converted as VAMP collision-checks them (the file's ``cylinder.vamp_model``): a **capsule** of
the same radius around the segment ``+-length/2`` along the local z axis in every family except ``box``, where
a cylinder is a **box** with half extents ``[r, r, length/2]``. Pass ``cylinders="cylinder"`` to keep true
cylinders (e.g. for an FCL re-check). The file's ``valid`` / ``start_valid`` / ``goals_valid`` flags (computed
by an independent 59-sphere checker) are kept in ``Scene.metadata`` so a collision checker can be tested
against them.
"""

from __future__ import annotations

import functools
import json
from importlib import resources
from typing import Any

from .._validation import check_scalar
from ..errors import InvalidInputError
from ..geometry import Obstacle
from .format import Scene

__all__ = ["mbm_scene_names", "load_mbm_problems", "load_mbm_problem", "MBM_FORMAT"]

MBM_FORMAT = "gcsbridge-mbm-json/1"
_DATA = "data/mbm_sample"


@functools.lru_cache(maxsize=None)
def _raw(scene_name: str) -> dict[str, Any]:
    names = mbm_scene_names()
    if scene_name not in names:
        raise InvalidInputError(f"unknown MotionBenchMaker scene {scene_name!r}; expected one of "
                                f"{list(names)}")
    path = resources.files("gcsbridge.scenes").joinpath(f"{_DATA}/{scene_name}.json")
    text = path.read_text(encoding="utf-8")
    d = json.loads(text)
    if d.get("format") != MBM_FORMAT:
        raise InvalidInputError(f"{scene_name}.json: expected format {MBM_FORMAT!r}, got {d.get('format')!r}")
    return d


@functools.lru_cache(maxsize=None)
def mbm_scene_names() -> tuple[str, ...]:
    """Names of the shipped MotionBenchMaker scene families, sorted (``bookshelf_small``, ...,
    ``table_under_pick``)."""
    folder = resources.files("gcsbridge.scenes").joinpath(_DATA)
    return tuple(sorted(p.name[: -len(".json")] for p in folder.iterdir() if p.name.endswith(".json")))


def _obstacle(o: dict[str, Any], cylinders: str) -> Obstacle:
    """One MBM obstacle entry as an :class:`Obstacle` (cylinders per ``vamp_model`` unless kept as
    cylinders)."""
    kind = o["type"]
    common = dict(center=o["center"], quat_wxyz=o["quat_wxyz"], name=o.get("name", ""))
    if kind == "box":
        return Obstacle("box", half_extents=o["half_extents"], **common)
    if kind == "sphere":
        return Obstacle("sphere", radius=o["radius"], **common)
    if kind == "cylinder":
        model = o.get("vamp_model", "capsule") if cylinders == "vamp" else "cylinder"
        r, length = float(o["radius"]), float(o["length"])
        if model == "box":
            return Obstacle("box", half_extents=[r, r, length / 2.0], **common)
        if model == "capsule":
            return Obstacle("capsule", radius=r, length=length, **common)
        if model == "cylinder":
            return Obstacle("cylinder", radius=r, length=length, **common)
        raise InvalidInputError(f"MBM obstacle {o.get('name')!r}: unknown vamp_model {model!r}")
    raise InvalidInputError(f"MBM obstacle {o.get('name')!r}: unknown type {kind!r}")


def load_mbm_problems(scene_name: str, *, cylinders: str = "vamp") -> list[Scene]:
    """All shipped problems of one MotionBenchMaker family, in file order.

    Parameters
    ----------
    scene_name : str
        One of :func:`mbm_scene_names`.
    cylinders : {"vamp", "cylinder"}
        ``"vamp"`` (default): cylinders become capsules, or boxes in the ``box`` family, as VAMP checks them;
        ``"cylinder"``: keep true cylinders.

    Returns
    -------
    list of Scene
        Robot ``"panda"``, identity base pose, the file's joint limits, start and goals; ``metadata`` holds
        ``source``, ``family``, ``index`` (1-based MBM problem number), ``valid``, ``start_valid``,
        ``goals_valid`` and ``cylinder_model``.
    """
    if cylinders not in ("vamp", "cylinder"):
        raise InvalidInputError(f"cylinders must be 'vamp' or 'cylinder', got {cylinders!r}")
    d = _raw(scene_name)
    limits = (d["joint_limits"]["lower"], d["joint_limits"]["upper"])
    out = []
    for p in d["problems"]:
        cyl_model = "cylinder" if cylinders == "cylinder" else ("box" if scene_name == "box" else "capsule")
        meta = {
            "source": "MotionBenchMaker (Chamzas et al., RA-L 2021) via VAMP 0.6.4 (Apache-2.0)",
            "family": scene_name,
            "index": int(p["index"]),
            "valid": p.get("valid"),
            "start_valid": p.get("start_valid"),
            "goals_valid": p.get("goals_valid"),
            "cylinder_model": cyl_model,
            "joint_names": list(d["joint_names"]),
        }
        out.append(
            Scene(
                robot=d.get("robot", "panda"),
                base_pose=None,
                obstacles=[_obstacle(o, cylinders) for o in p["obstacles"]],
                start=p["start"],
                goals=p["goals"],
                name=f"mbm/{scene_name}/{int(p['index']):04d}",
                joint_limits=limits,
                metadata=meta,
            )
        )
    return out


def load_mbm_problem(scene_name: str, index: int, *, cylinders: str = "vamp") -> Scene:
    """One shipped MotionBenchMaker problem; ``index`` is the 0-based position among the shipped problems.

    The original MotionBenchMaker problem number is in ``scene.metadata["index"]`` (1-based).
    """
    problems = load_mbm_problems(scene_name, cylinders=cylinders)
    index = check_scalar(index, f"load_mbm_problem({scene_name!r}): index", int, min_val=0,
                         max_val=len(problems) - 1)
    return problems[index]
