"""Scene format (JSON round trip, validation, atomic writes), MotionBenchMaker loader, generators, bimanual scenes."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from gcsbridge.errors import FileFormatError, InvalidInputError
from gcsbridge.scenes import (
    SCENE_FORMAT,
    Obstacle,
    Pose,
    Scene,
    load_mbm_problem,
    load_mbm_problems,
    mbm_scene_names,
    read_scene,
    write_scene,
)

finite = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


@st.composite
def obstacles(draw):
    kind = draw(st.sampled_from(["box", "sphere", "cylinder", "capsule"]))
    center = draw(st.lists(finite, min_size=3, max_size=3))
    q = np.array(draw(st.lists(st.floats(-1, 1), min_size=4, max_size=4)))
    if np.linalg.norm(q) < 0.1:
        q = np.array([1.0, 0, 0, 0])
    q = q / np.linalg.norm(q)
    pos = st.floats(0.01, 2.0)
    kw = {}
    if kind == "box":
        kw["half_extents"] = draw(st.lists(pos, min_size=3, max_size=3))
    else:
        kw["radius"] = draw(pos)
    if kind in ("cylinder", "capsule"):
        kw["length"] = draw(pos)
    return Obstacle(kind, center, q, name=draw(st.text(max_size=5)), **kw)


@st.composite
def scenes(draw):
    dim = draw(st.integers(1, 8))
    cfg = st.lists(st.floats(-3, 3, allow_nan=False), min_size=dim, max_size=dim)
    has_limits = draw(st.booleans())
    return Scene(
        robot=draw(st.sampled_from(["panda", "iiwa14", "dual_iiwa14"])),
        base_pose=Pose(draw(st.lists(finite, min_size=3, max_size=3)), [np.cos(0.3), 0, 0, np.sin(0.3)]),
        obstacles=draw(st.lists(obstacles(), max_size=4)),
        start=draw(cfg),
        goals=draw(st.lists(cfg, min_size=1, max_size=3)),
        name=draw(st.text(max_size=8)),
        joint_limits=([-3.0] * dim, [3.0] * dim) if has_limits else None,
        seeds=draw(st.lists(cfg, max_size=3)) or None,
        metadata={"k": draw(st.integers()), "flags": [True, None]},
    )


# ------------------------------------------------------------------------------------------------ format
@settings(max_examples=30)
@given(scene=scenes())
def test_json_round_trip(scene):
    again = Scene.from_json(scene.to_json())
    assert again == scene
    assert again.to_dict() == scene.to_dict()
    for a, b in zip(again.obstacles, scene.obstacles):
        np.testing.assert_array_equal(a.rotation, b.rotation)
    if scene.start is not None:
        np.testing.assert_array_equal(again.start, scene.start)


def test_save_load_round_trip_and_atomic(tmp_path, monkeypatch):
    scene = load_mbm_problem("table_pick", 0)
    path = scene.save(tmp_path / "sub" / "scene.json")
    assert read_scene(path) == scene == Scene.load(path)
    assert json.loads(path.read_text())["format"] == SCENE_FORMAT
    before = path.read_text()
    other = load_mbm_problem("cage", 0)
    # a failure while replacing the file leaves the old file intact and no temporary behind
    import gcsbridge.scenes.format as fmt

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(fmt.os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        write_scene(other, path)
    monkeypatch.undo()
    assert path.read_text() == before
    assert sorted(os.listdir(path.parent)) == ["scene.json"]
    write_scene(other, path)
    assert read_scene(path) == other


def test_relative_urdf_path_resolved(tmp_path):
    scene = Scene("robots/arm.urdf", goals=[[0.0]])
    p = scene.save(tmp_path / "s.json")
    assert read_scene(p).robot == str((tmp_path / "robots" / "arm.urdf").resolve())


def test_obstacles_in_base_frame():
    c, s = np.cos(np.pi / 4), np.sin(np.pi / 4)
    scene = Scene("panda", {"xyz": [0, 0.5, 0], "quat_wxyz": [c, 0, 0, s]},
                  [Obstacle("box", [1.0, 0.0, 0.2], half_extents=[0.1, 0.2, 0.3])], goals=[[0.0] * 7])
    (o,) = scene.obstacles_in_base_frame()
    np.testing.assert_allclose(o.center, [-0.5, -1.0, 0.2], atol=1e-12)
    # world = base_pose * local: composing back gives the original pose
    R = scene.base_pose.rotation @ o.rotation
    np.testing.assert_allclose(R, np.eye(3), atol=1e-12)
    assert Scene("panda", goals=[[0.0]]).obstacles_in_base_frame() == []


def _doc(**over):
    d = {"format": SCENE_FORMAT, "robot": "panda", "start": [0.0, 0.0], "goals": [[1.0, 1.0]], "obstacles": []}
    d.update(over)
    return json.dumps(d)


@pytest.mark.parametrize(
    "text, field",
    [
        ("{not json", "malformed"),
        (json.dumps({"robot": "panda"}), "'format'"),
        (_doc(format="gcsbridge-scene/0"), "'format'"),
        (_doc(obstacles=[{"type": "cone", "center": [0, 0, 0]}]), "obstacles\\[0\\].*unknown obstacle type"),
        (_doc(obstacles=[{"type": "box", "center": [0, 0, 0], "half_extents": [1, 1, 1], "quat_wxyz": [1, 1, 0, 0]}]),
         "obstacles\\[0\\].*unit quaternion"),
        (_doc(obstacles=[{"type": "sphere", "center": [0, 0]}]), "obstacles\\[0\\]"),
        (_doc(obstacles=[{"type": "sphere", "center": [0, 0, 0]}]), "obstacles\\[0\\].*radius"),
        (_doc(base_pose={"xyz": [0, 0, 0], "quat_wxyz": [2, 0, 0, 0]}), "base_pose.quat_wxyz"),
        (_doc(goals=[[1.0, 2.0, 3.0]]), "goals\\[0\\]"),
        (_doc(goals=[1.0, 2.0]), "'goals'"),
        (_doc(start=[0.0, "a"]), "'start'"),
        (_doc(seeds=[[0.0]]), "'seeds'"),
        (_doc(goals=[[float("nan"), 0.0]]).replace("NaN", "NaN"), "NaN"),
        (_doc(start=[0.0, 5.0], joint_limits={"lower": [-1, -1], "upper": [1, 1]}), "'start'.*outside"),
        (_doc(joint_limits={"lower": [1, 1], "upper": [0, 0]}), "joint_limits"),
        (_doc(units={"length": "mm", "angle": "rad"}), "units"),
        (_doc(colour="red"), "unknown fields"),
        (json.dumps({"format": SCENE_FORMAT, "robot": "panda", "obstacles": []}), "'goals'"),
        (json.dumps({"format": SCENE_FORMAT, "goals": [], "obstacles": []}), "'robot'"),
    ],
)
def test_bad_files_raise_file_format_error_naming_the_field(text, field):
    with pytest.raises(FileFormatError, match=field):
        Scene.from_json(text)


def test_bad_python_input_names_the_field():
    with pytest.raises(InvalidInputError, match="goals"):
        Scene("panda", start=[0.0, 0.0], goals=[0.0, 0.0])
    with pytest.raises(InvalidInputError, match="obstacles\\[0\\]"):
        Scene("panda", obstacles=["box"], goals=[])
    with pytest.raises(InvalidInputError, match="robot"):
        Scene("", goals=[])
    with pytest.raises(InvalidInputError, match="metadata"):
        Scene("panda", goals=[], metadata={"x": float("nan")})


def test_read_missing_file(tmp_path):
    with pytest.raises(FileFormatError, match="cannot read"):
        read_scene(tmp_path / "nope.json")


# ------------------------------------------------------------------------------------------------ MotionBenchMaker
FAMILIES = ["bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick"]


def test_mbm_scene_names():
    assert list(mbm_scene_names()) == FAMILIES


@pytest.mark.parametrize("family", FAMILIES)
def test_mbm_problems_load_with_vamp_cylinders(family):
    problems = load_mbm_problems(family)
    assert len(problems) == 5
    raw = json.loads(
        (__import__("importlib").resources.files("gcsbridge.scenes") / f"data/mbm_sample/{family}.json").read_text()
    )
    for scene, p in zip(problems, raw["problems"]):
        assert scene.robot == "panda" and scene.dim == 7 and len(scene.goals) == 1
        assert scene.metadata["valid"] == p["valid"] and scene.metadata["goals_valid"] == p["goals_valid"]
        assert scene.metadata["index"] == p["index"]
        np.testing.assert_array_equal(scene.start, p["start"])
        assert len(scene.obstacles) == len(p["obstacles"])
        for o, r in zip(scene.obstacles, p["obstacles"]):
            assert o.name == r["name"]
            np.testing.assert_allclose(o.rotation, np.array(r["rotation"]), atol=1e-9)
            if r["type"] == "cylinder":
                if family == "box":
                    assert o.type == "box"
                    np.testing.assert_allclose(o.half_extents, r["vamp_half_extents"])
                    np.testing.assert_allclose(o.half_extents, [r["radius"], r["radius"], r["length"] / 2])
                else:
                    assert o.type == "capsule" and o.radius == r["radius"] and o.length == r["length"]
            else:
                assert o.type == "box"
                np.testing.assert_allclose(2 * o.half_extents, r["size"])
    kept = load_mbm_problems(family, cylinders="cylinder")
    assert all(o.type in ("box", "cylinder") for s in kept for o in s.obstacles)


def test_mbm_problem_index_and_errors():
    s = load_mbm_problem("cage", 2)
    assert s.metadata["index"] == 3 and s.name == "mbm/cage/0003"
    with pytest.raises(InvalidInputError, match="index"):
        load_mbm_problem("cage", 5)
    with pytest.raises(InvalidInputError, match="unknown MotionBenchMaker scene"):
        load_mbm_problem("kitchen", 0)
    with pytest.raises(InvalidInputError, match="cylinders"):
        load_mbm_problems("cage", cylinders="mesh")
