"""GCS-Bridging (Algorithm 1) worked example on a 2-D toy, with one figure per step.

A point robot lives in ``[0, 10] x [0, 6]`` among five boxes. The initial map is five small collision-free
squares around five seeds; none overlap, so the map has five components. GCS-Bridging (strategy ``"rrtc"``,
exact convex IRIS as the region generator) ranks the cross-component pairs by distance, bridges the witness
points with LocalRRTC and inflates regions along each bridge in binary midpoint order until the pair connects,
committing only the regions on the shortest overlap chain. The figures:

1. ``bridging_2d_1_components.png`` — the initial regions coloured by connected component (Algorithm 1,
   lines 3–4);
2. ``bridging_2d_2_ranked_pairs.png`` — the closest cross-component pairs and their witness points (line 8);
3. ``bridging_2d_3_bridge.png`` — the first bridge path ``P`` (line 10, Algorithm 2);
4. ``bridging_2d_4_binary_inflation.png`` — the binary inflation order on ``P``, the staged regions (dashed:
   discarded) and the committed chain (Algorithm 3; Eq. 10);
5. ``bridging_2d_5_final.png`` — the final, connected map.

Run ``python examples/bridging_2d.py [out_dir]``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gcsbridge.bridging import (
    BinaryInflationOptions,
    GcsBridgingOptions,
    LocalRRTCOptions,
    PairOutcome,
    gcs_bridging,
)
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.graph import RegionGraph
from gcsbridge.iris.convex import ConvexIrisOptions, ConvexObstacleIris
from gcsbridge.rrt import RRTConnectOptions
from gcsbridge.sets import HPolyhedron


def build_problem():
    """The world, the five seeds and the initial map (small free squares around the seeds)."""
    boxes = [Box.from_bounds([2.0, 0.0], [2.6, 4.0]), Box.from_bounds([4.6, 2.0], [5.2, 6.0]),
             Box.from_bounds([7.0, 0.0], [7.6, 3.6]), Box.from_bounds([3.2, 4.6], [4.0, 5.4]),
             Box.from_bounds([8.4, 4.4], [9.2, 5.2])]
    world = PointWorld([0.0, 0.0], [10.0, 6.0], boxes, resolution=0.02)
    seeds = np.array([[1.0, 1.0], [3.6, 1.6], [6.0, 4.6], [8.6, 1.2], [9.4, 5.6]])
    d = world.distance_to_obstacles(seeds)
    h = np.minimum(0.5, 0.9 * d / np.sqrt(2))
    regions = [HPolyhedron.from_box(np.maximum(s - r, world.lower), np.minimum(s + r, world.upper))
               for s, r in zip(seeds, h)]
    return world, seeds, regions


def run(rng: int = 0):
    """Run GCS-Bridging on the toy; returns ``(world, seeds, regions, result, events)``."""
    world, seeds, regions = build_problem()
    inflator = ConvexObstacleIris.from_checker(world, ConvexIrisOptions(max_iterations=3))
    # small RRT budgets: a failed RRT-Connect run in a too-small local box B(rho) ends quickly and the
    # margin doubles
    options = GcsBridgingOptions(
        local_rrtc=LocalRRTCOptions(n_maxiter=5, n_restart=1, rrt=RRTConnectOptions(max_iterations=300)),
        binary_inflation=BinaryInflationOptions(batch_size=4, max_step=0.5),
    )
    events = []
    result = gcs_bridging(regions, world, inflator, seeds=seeds, strategy="rrtc", options=options,
                          executor="serial", rng=rng, callback=events.append, start=seeds[0], goal=seeds[-1])
    return world, seeds, regions, result, events


def main(out_dir: str | Path = ".", *, rng: int = 0) -> list[Path]:
    """Run the example and write the five figures into ``out_dir``; returns their paths."""
    return draw(out_dir, run(rng))


def draw(out_dir: str | Path, run_output) -> list[Path]:
    """Write the five figures of a :func:`run` output into ``out_dir``; returns their paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Polygon

    from gcsbridge.viz.plots import plot_bridge, plot_obstacles, plot_regions, polytope_vertices

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    world, seeds, regions, res, events = run_output
    initial = RegionGraph(regions, seeds)
    ranked = next(e.data for e in events if e.kind == "ranked")
    first = next(p for p in res.pair_log if p.outcome is PairOutcome.BRIDGED)
    obstacles = world.obstacle_polytopes()
    paths = []

    def axes(title):
        fig, ax = plt.subplots(figsize=(7, 4.4))
        plot_obstacles(obstacles, ax)
        ax.set_xlim(world.lower[0], world.upper[0])
        ax.set_ylim(world.lower[1], world.upper[1])
        ax.set_aspect("equal", adjustable="box")
        ax.set_title(title, fontsize=10)
        return fig, ax

    def save(fig, name):
        p = out / name
        fig.tight_layout()
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)

    # 1. initial components
    fig, ax = axes(f"1. initial map: {len(regions)} regions, {initial.num_components} components (Alg. 1, l. "
                   "3-4)")
    plot_regions(initial, ax)
    ax.plot(*seeds.T, "k+", ms=8)
    save(fig, "bridging_2d_1_components.png")

    # 2. ranked pairs and witness points
    fig, ax = axes("2. closest cross-component pairs and witness points (Alg. 1, l. 8)")
    plot_regions(initial, ax, labels=True)
    top = ranked[:4]
    plot_bridge(ax, witness_pairs=[(c.q_a, c.q_b) for c in top])
    for k, c in enumerate(top):
        m = 0.5 * (np.asarray(c.q_a) + np.asarray(c.q_b))
        ax.text(*m, f" #{k + 1}: R{c.i}-R{c.j}, d={c.distance:.2f}", fontsize=7)
    save(fig, "bridging_2d_2_ranked_pairs.png")

    # 3. the first bridge path
    a, b = first.pair
    fig, ax = axes(f"3. bridge path for (R{a}, R{b}) by {first.method} (Alg. 1, l. 10; Alg. 2)")
    plot_regions(initial, ax, highlight=[a, b])
    plot_bridge(ax, witness_pairs=[(first.q_a, first.q_b)], path=first.path)
    save(fig, "bridging_2d_3_bridge.png")

    # 4. binary inflation order, staged vs committed
    bi = first.inflation
    fig, ax = axes(f"4. binary inflation: {bi.num_inflations} inflated in {bi.num_batches} batch(es), "
                   f"{len(bi.committed)} committed (Alg. 3)")
    plot_regions(initial, ax, labels=False)
    committed = {id(r) for r in bi.committed}
    for r in bi.staged:
        V = polytope_vertices(r.region)
        if id(r) in committed:
            ax.add_patch(Polygon(V, closed=True, facecolor="gold", edgecolor="black", alpha=0.5))
        else:
            ax.add_patch(Polygon(V, closed=True, fill=False, edgecolor="gray", ls="--"))
    plot_bridge(ax, path=bi.path, order=list(bi.order), seeds_inflated=list(bi.inflated_indices))
    save(fig, "bridging_2d_4_binary_inflation.png")

    # 5. the final map
    fig, ax = axes(f"5. final map: {res.num_regions_after} regions (+{res.num_added}), "
                   f"{res.num_components_after} component(s); status {res.status.value}")
    plot_regions(res.graph, ax, highlight=res.added_ids)
    for p in res.pair_log:
        if p.path is not None and p.outcome is PairOutcome.BRIDGED:
            ax.plot(*np.asarray(p.path).T, color="crimson", lw=1)
    save(fig, "bridging_2d_5_final.png")
    return paths


if __name__ == "__main__":  # pragma: no cover
    for p in main(sys.argv[1] if len(sys.argv) > 1 else "."):
        print(p)
