"""Regenerate the pictures of the docs: ``python docs/make_figures.py`` (about half a minute).

``docs/img/overview.png``: the embedded 2-D demo scenario of ``gcsbridge demo`` — left, the initial map of
exact convex-IRIS regions coloured by connected component (start and goal disconnected) with the ranked
witness pairs; right, the map after GCS-Bridging (added regions in gold, bridge paths in red) and the GCS
trajectory.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from gcsbridge.demo_bridging import run_demo_2d
from gcsbridge.viz import plot_bridge, plot_obstacles, plot_regions, plot_trajectory
from gcsbridge.viz.plots import component_colors


def main(out: Path = Path(__file__).resolve().parent / "img") -> Path:
    r = run_demo_2d(None, verbose=False)
    world, g0, res, tr = r.world, r.initial_graph, r.bridging, r.trajopt
    fig = Figure(figsize=(12, 4.2))
    a, b = fig.subplots(1, 2)
    colors = component_colors(g0.ids(), g0.components())
    for ax in (a, b):
        plot_obstacles(world.obstacles, ax)
        ax.set_xlim(0, 10)
        ax.set_ylim(0, 6)
        ax.set_aspect("equal")
        ax.scatter(*world.start, s=70, color="green", zorder=6)
        ax.scatter(*world.goal, s=120, marker="*", color="red", zorder=6)
    plot_regions(g0, a, colors=colors)
    plot_bridge(a, witness_pairs=[(p.q_a, p.q_b) for p in r.ranked_pairs[:4]])
    a.set_title(f"initial map: {len(g0)} regions, {g0.num_components} components — GCS infeasible",
                fontsize=10)
    colors.update({i: "gold" for i in res.added_ids})
    plot_regions(res.graph, b, colors=colors, labels=False, highlight=res.added_ids)
    for p in res.pair_log:
        if p.path is not None:
            plot_bridge(b, path=p.path)
    plot_trajectory(tr.trajectory, b, color="navy")
    b.set_title(f"after GCS-Bridging: +{res.num_added} regions, 1 component; GCS trajectory (L + T = "
                f"{tr.cost:.1f})", fontsize=10)
    fig.tight_layout()
    out.mkdir(parents=True, exist_ok=True)
    path = out / "overview.png"
    fig.savefig(path, dpi=100)
    return path


if __name__ == "__main__":
    print(main())
