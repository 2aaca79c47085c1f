"""The main 2-D demo: its figures show what their captions say (plotted artists checked, not only files)."""

from __future__ import annotations

import numpy as np
from _oracles import lp_chebyshev_radius
import pytest
from matplotlib.colors import to_rgb

from gcsbridge.demo_bridging import demo_world_2d, run_demo_2d
from gcsbridge.viz import artists_with_gid
from gcsbridge.viz.plots import trajectory_points


_lp_chebyshev_radius = lp_chebyshev_radius  # scipy oracle (tests/_oracles.py)


def _obstacle_polytope(O):
    """``(A, b)`` of a demo obstacle: a Box from its centre/rotation/half extents, or an HPolyhedron as is."""
    from gcsbridge.collision.toys import Box

    if isinstance(O, Box):
        R, c, h = O.rotation, O.center, O.half_extents
        return np.vstack([R.T, -R.T]), np.concatenate([h + R.T @ c, h - R.T @ c])
    return np.asarray(O.A, float), np.asarray(O.b, float)


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo")
    return run_demo_2d(out, verbose=False)


def test_world_is_disconnected_by_construction():
    w = demo_world_2d()
    assert w.checker.are_free(w.seeds).all()
    assert not w.checker.edge_free(w.start, w.goal)


def test_demo_result(demo):
    g0, res, tr = demo.initial_graph, demo.bridging, demo.trajopt
    assert g0.num_components >= 2
    assert not g0.connected(g0.region_containing(demo.world.start), g0.region_containing(demo.world.goal))
    assert res.success and res.num_components_after == 1 and res.num_added >= 1
    assert tr.trajectory is not None and np.isfinite(tr.cost)
    Q = trajectory_points(tr.trajectory, 200)
    assert np.allclose(Q[0], demo.world.start, atol=1e-5) and np.allclose(Q[-1], demo.world.goal, atol=1e-5)
    assert set(demo.paths) == {"1_components", "2_witness_pairs", "3_bridge_paths", "4_binary_order",
                               "5_trajectory"}
    for p in demo.paths.values():
        assert p.exists() and p.stat().st_size > 10_000


def test_components_figure(demo):
    ax = demo.figures["1_components"].axes[0]
    g0 = demo.initial_graph
    patches = artists_with_gid(ax, "region:")
    assert len(patches) == len(g0)
    colour = {int(p.get_gid().split(":")[1]): tuple(np.round(p.get_facecolor()[:3], 3)) for p in patches}
    # one colour per component, different components different colours
    for comp in g0.components():
        assert len({colour[i] for i in comp}) == 1
    assert len(set(colour.values())) == g0.num_components
    assert len(artists_with_gid(ax, "obstacle:")) == len(demo.world.obstacles)
    assert f"{g0.num_components} components" in ax.get_title()


def test_witness_pairs_figure(demo):
    ax = demo.figures["2_witness_pairs"].axes[0]
    lines = artists_with_gid(ax, "witness:")
    ranked = demo.ranked_pairs[: len(lines)]
    assert len(lines) == min(6, len(demo.ranked_pairs)) and lines
    for ln, p in zip(lines, ranked):
        assert np.allclose(ln.get_xydata(), [p.q_a, p.q_b])
    # closest first
    assert [p.distance for p in ranked] == sorted(p.distance for p in ranked)


def test_bridge_and_order_figures(demo):
    res = demo.bridging
    ax = demo.figures["3_bridge_paths"].axes[0]
    with_path = [p for p in res.pair_log if p.path is not None]
    paths = artists_with_gid(ax, "bridge-path")
    assert len(paths) == len(with_path) >= 1
    for ln, p in zip(paths, with_path):
        assert np.allclose(ln.get_xydata(), p.path)
    assert len(artists_with_gid(ax, "highlight:")) == res.num_added
    added = artists_with_gid(ax, "region:")
    gold = [a for a in added if int(a.get_gid().split(":")[1]) in res.added_ids]
    assert gold and all(np.allclose(a.get_facecolor()[:3], to_rgb("gold")) for a in gold)

    fig = demo.figures["4_binary_order"]
    inflated = [p for p in res.pair_log if p.inflation is not None and p.path is not None]
    assert len(fig.axes) == len(inflated)
    for ax, p in zip(fig.axes, inflated):
        marks = artists_with_gid(ax, "inflation-order:")
        assert len(marks) == len(p.inflation.order)
        first = marks[0].get_offsets()[0]
        assert np.allclose(first, p.inflation.path[p.inflation.order[0]])  # the midpoint comes first
        filled = [m for m in marks if m.get_facecolor().size and m.get_facecolor()[0][3] > 0]
        assert len(filled) == len(p.inflation.inflated_indices)


def test_trajectory_figure(demo):
    ax = demo.figures["5_trajectory"].axes[0]
    (tr,) = artists_with_gid(ax, "trajectory")
    xy = tr.get_xydata()
    assert np.allclose(xy[0], demo.world.start, atol=1e-5) and np.allclose(xy[-1], demo.world.goal, atol=1e-5)
    # the drawn points and a dense re-check of the curve are all free
    assert demo.world.checker.are_free(xy).all()
    traj = demo.trajopt.trajectory
    assert traj.verify(demo.world.checker, step=0.005) == 0.0
    # exact certificate, independent of the checker: each Bezier piece lies in the convex hull of its
    # control points, those lie in the piece's (convex-IRIS, exact) region, and that region meets no
    # obstacle (scipy LP)
    ids = demo.bridging.graph.ids()
    regions = [demo.bridging.graph.region(i) for i in ids]
    obstacles = [_obstacle_polytope(O) for O in demo.world.checker.obstacles]
    assert traj.region_sequence is not None and len(traj.region_sequence) == traj.num_segments
    for P, k in zip(traj.control_points, traj.region_sequence):
        R = regions[k]
        assert np.all(P @ R.A.T <= R.b + 1e-6)
        for OA, Ob in obstacles:
            assert _lp_chebyshev_radius(np.vstack([R.A, OA]), np.concatenate([R.b, Ob])) <= 1e-6
    assert "cost L + T" in ax.get_title()
