"""gcsbridge.viz: the plotted artists (not only that files exist) and the HTML viewer in headless Chromium."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from gcsbridge.errors import InvalidInputError
from gcsbridge.sets import HPolyhedron
from gcsbridge.viz import (
    animate_robot,
    artists_with_gid,
    plot_bridge,
    plot_obstacles,
    plot_regions,
    plot_trajectory,
    polytope_vertices,
)
from gcsbridge.viz.browser import find_chromium, load_in_chromium


def _boxes():
    return [HPolyhedron.from_box([0, 0], [2, 1]), HPolyhedron.from_box([1.5, 0], [3, 2]),
            HPolyhedron.from_box([5, 5], [6, 6])]


def test_import_is_lazy():
    code = "import sys, gcsbridge.viz; print('matplotlib' in sys.modules, 'plotly' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_polytope_vertices_of_a_triangle_and_a_cube():
    T = HPolyhedron.from_vertices(np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]))
    V = polytope_vertices(T)
    assert len(V) == 3
    assert {tuple(np.round(v, 6)) for v in V} == {(0.0, 0.0), (2.0, 0.0), (0.0, 1.0)}
    # counter-clockwise: positive signed area
    x, y = V[:, 0], V[:, 1]
    assert 0.5 * np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y) == pytest.approx(1.0)
    C = polytope_vertices(HPolyhedron.from_box([0, 0, 0], [1, 1, 1]))
    assert len(C) == 8
    with pytest.raises(InvalidInputError):
        polytope_vertices(HPolyhedron.from_box(np.zeros(4), np.ones(4)))


def test_plot_regions_colours_by_component():
    ax = plot_regions(_boxes(), components=[{0, 1}, {2}])
    patches = artists_with_gid(ax, "region:")
    assert [p.get_gid() for p in patches] == ["region:0", "region:1", "region:2"]
    fc = [tuple(np.round(p.get_facecolor()[:3], 3)) for p in patches]
    assert fc[0] == fc[1] != fc[2]
    # the polygon of region 1 is its box
    V = patches[1].get_xy()
    assert np.allclose(V.min(axis=0), [1.5, 0]) and np.allclose(V.max(axis=0), [3, 2])
    assert {t.get_text() for t in ax.texts} == {"R0", "R1", "R2"}


def test_plot_regions_3d_and_high_dim():
    ax = plot_regions([HPolyhedron.from_box([0, 0, 0], [1, 1, 1])])
    assert ax.name == "3d" and len(artists_with_gid(ax, "region:0")) == 1
    ax = plot_regions([HPolyhedron.from_box(np.zeros(5), np.ones(5))], dims=(1, 3))
    assert "projection" in ax.get_title() and len(artists_with_gid(ax, "region:")) == 1
    with pytest.raises(InvalidInputError, match="mixed dimension"):
        plot_regions([HPolyhedron.from_box([0, 0], [1, 1]), HPolyhedron.from_box([0, 0, 0], [1, 1, 1])])


def test_plot_graph_draws_one_line_per_edge():
    from gcsbridge.graph import RegionGraph
    from gcsbridge.viz import plot_graph

    g = RegionGraph(_boxes())
    ax = plot_graph(g)
    edges = artists_with_gid(ax, "edge:")
    assert [e.get_gid() for e in edges] == [f"edge:{i}-{j}" for i, j in g.edges()] == ["edge:0-1"]
    assert len(artists_with_gid(ax, "region:")) == 3
    with pytest.raises(InvalidInputError):
        plot_graph(_boxes())


def test_plot_bridge_and_trajectory_artists():
    path = np.array([[2.5, 1.0], [3.5, 2.5], [4.5, 4.0], [5.5, 5.5]])
    ax = plot_regions(_boxes(), components=[{0, 1}, {2}])
    plot_bridge(ax, witness_pairs=[(path[0], path[-1])], path=path, order=[1, 2], seeds_inflated=[1])
    (w,) = artists_with_gid(ax, "witness:")
    assert np.allclose(w.get_xydata(), [path[0], path[-1]])
    (b,) = artists_with_gid(ax, "bridge-path")
    assert np.allclose(b.get_xydata(), path)
    marks = artists_with_gid(ax, "inflation-order:")
    assert len(marks) == 2 and np.allclose(marks[0].get_offsets(), [path[1]])
    assert "1" in [t.get_text().strip() for t in ax.texts]
    with pytest.raises(InvalidInputError, match="not an index"):
        plot_bridge(ax, path=path, order=[7])

    class Traj:  # a Trajectory-like object
        start_time, end_time = 0.0, 2.0

        def value(self, t):
            t = np.atleast_1d(t)
            return np.c_[t, t ** 2]

    ax = plot_trajectory(Traj(), num_samples=11)
    (tr,) = artists_with_gid(ax, "trajectory")
    assert np.allclose(tr.get_xydata()[-1], [2, 4]) and len(tr.get_xydata()) == 11
    assert np.allclose(artists_with_gid(ax, "start")[0].get_offsets(), [[0, 0]])
    ax = plot_obstacles([HPolyhedron.from_box([0, 0], [1, 1])])
    assert len(artists_with_gid(ax, "obstacle:")) == 1


def _fake_robot(Q):
    """Three spheres on a planar chain at heights 0, 0.2, 0.4: centers (n, 3, 3), radii (3,)."""
    Q = np.atleast_2d(Q)
    c = np.stack([np.c_[0.3 * np.cos(Q[:, 0]) * k, 0.3 * np.sin(Q[:, 0]) * k, 0.2 * k * np.ones(len(Q))]
                  for k in range(3)], axis=1)
    return c, np.array([0.08, 0.06, 0.05])


def _obstacles():
    from gcsbridge.geometry import Obstacle

    return [Obstacle(type="box", center=[0.5, 0.0, 0.3], half_extents=[0.05, 0.2, 0.3], name="wall"),
            Obstacle(type="sphere", center=[0.0, 0.5, 0.3], radius=0.1),
            Obstacle(type="capsule", center=[0.0, -0.5, 0.3], radius=0.05, length=0.3)]


def test_animate_robot_figure(tmp_path):
    Q = np.linspace([0.0], [np.pi], 5)
    out = tmp_path / "sub" / "anim.html"
    fig = animate_robot(_fake_robot, Q, _obstacles(), out, num_frames=12)
    names = [t.name for t in fig.data]
    assert names[:3] == ["wall", "obstacle 1", "obstacle 2"] and "robot" in names
    assert len(fig.frames) == 12
    robot = fig.data[names.index("robot")]
    assert len(robot.x) == 3 * 52  # three 52-vertex spheres
    # the last frame puts the outer sphere at angle pi: x = -0.6
    last = fig.frames[-1].data[0]
    assert min(last.x) == pytest.approx(-0.6 - 0.05, abs=1e-3)
    text = out.read_text()
    assert "<script src=\"http" not in text and len(text) > 1_000_000  # plotly.js embedded
    assert not (tmp_path / "sub" / "anim.html.part").exists()
    with pytest.raises(InvalidInputError):
        animate_robot(lambda Q: (np.zeros((len(Q), 0, 3)), np.zeros(0)), Q, (), None)


@pytest.mark.skipif(find_chromium() is None, reason="chromium is not installed (apt-get install chromium)")
def test_html_renders_in_headless_chromium(tmp_path):
    out = tmp_path / "anim.html"
    animate_robot(_fake_robot, np.linspace([0.0], [np.pi], 4), _obstacles(), out, num_frames=8)
    r = load_in_chromium(out)
    assert r["errors"] == [], r["errors"]
    assert r["summary"] is not None, "the page's render summary is missing (did the script run?)"
    assert r["summary"]["traces"] >= 4 and r["summary"]["robot_vertices"] == 3 * 52
    assert r["summary"]["frames"] == 8 and r["summary"]["webgl"]
    assert r["render"]["ok"] and r["render"]["nonwhite_pixels"] > 0.02 * r["render"]["pixels"], r["render"]


@pytest.mark.skipif(find_chromium() is None, reason="chromium is not installed (apt-get install chromium)")
def test_chromium_probe_catches_errors_and_empty_pages(tmp_path):
    bad = tmp_path / "bad.html"
    bad.write_text("<html><head></head><body><script>console.error('boom'); nope();</script></body></html>")
    r = load_in_chromium(bad, budget_ms=2000)
    assert any("boom" in e for e in r["errors"]) and any("nope" in e for e in r["errors"])
    assert r["render"]["ok"] is False and r["summary"] is None


def test_animate_a_real_panda_among_mbm_obstacles(tmp_path):
    """The Panda's sphere model (SphereRobotChecker.sphere_centers) animated in a MotionBenchMaker scene."""
    from gcsbridge.scenes import load_mbm_problem, make_checker

    scene = load_mbm_problem("cage", 0)
    checker = make_checker(scene)
    Q = np.vstack([scene.start, scene.goals[0]])
    out = tmp_path / "panda.html"
    fig = animate_robot(checker, Q, list(scene.obstacles), out, num_frames=6)
    centers, radii = checker.sphere_centers(Q[:1])
    robot = next(t for t in fig.data if t.name == "robot")
    assert len(robot.x) == 52 * len(radii) and len(fig.frames) == 6
    assert len([t for t in fig.data if t.type == "mesh3d"]) == len(scene.obstacles) + 1
    # frame 0 is the start configuration: the mesh's vertices surround the first sphere's centre
    V = np.c_[robot.x, robot.y, robot.z][:52]
    assert np.allclose(V.mean(axis=0), centers[0, 0], atol=1e-6)
    assert out.stat().st_size > 3_000_000
