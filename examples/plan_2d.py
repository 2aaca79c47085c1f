"""The one-call facade: ``gcsbridge.api.plan`` on a 2-D door world, and a figure of the result.

A point robot in ``[0, 4] x [0, 2]`` with a wall at ``x = 2`` and a door ``0.85 <= y <= 1.15``. ``plan``
inflates regions at start and goal (exact convex IRIS), finds them disconnected, bridges them with
GCS-Bridging (hybrid strategy: the straight line through the door succeeds) and solves the GCS trajectory
(cost ``L + T``).

Run ``python examples/plan_2d.py [OUT_DIR]``; writes ``plan_2d.png``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np


def main(out_dir: str | Path = ".", *, rng: int = 0) -> Path:
    """Plan, print a summary, and save the figure; returns its path."""
    from matplotlib.figure import Figure

    from gcsbridge.api import plan
    from gcsbridge.bridging import BinaryInflationOptions, GcsBridgingOptions
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.viz import plot_obstacles, plot_regions, plot_trajectory

    world = PointWorld([0, 0], [4, 2], [Box.from_bounds([1.7, 0.0], [2.3, 0.85]),
                                        Box.from_bounds([1.7, 1.15], [2.3, 2.0])])
    start, goal = np.array([0.4, 0.4]), np.array([3.6, 1.6])
    res = plan(checker=world, start=start, goal=goal, inflator="convex", strategy="hybrid", rng=rng,
               bridging_options=GcsBridgingOptions(stop_when_start_goal_connected=True,
                                                   binary_inflation=BinaryInflationOptions(batch_size=2)))
    print(f"{res.status.value}: {res.num_regions_initial} regions in {res.num_components_initial} "
          f"components, +{res.num_added} by bridging; cost L + T = {res.cost:.3f}; "
          f"{res.seconds['total']:.1f} s")
    fig = Figure(figsize=(6, 3.2))
    ax = fig.add_subplot()
    plot_obstacles(world.obstacle_polytopes(), ax)
    added = res.graph.ids()[res.num_regions_initial:]
    plot_regions(res.graph, ax, highlight=added)
    if res.trajectory is not None:
        plot_trajectory(res.trajectory, ax)
    ax.set_title(f"plan(): {res.status.value}, +{res.num_added} region(s), L + T = {res.cost:.2f}",
                 fontsize=9)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "plan_2d.png"
    fig.savefig(path, dpi=100)
    return path


if __name__ == "__main__":
    print(main(sys.argv[1] if len(sys.argv) > 1 else "."))
