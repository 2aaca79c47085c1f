"""LocalRRTC (Algorithm 2) on a 2-D toy: the local boxes B(2^k rho) of Eq. (8) and both RRT-Connect trees.

Two box regions sit on either side of a wall with a gap at the top. The witness points are too close for the
first box B_0 to reach the gap, so LocalRRTC doubles the margin (Algorithm 2, line 7) until RRT-Connect finds
a path. The figure shows the obstacles, the regions with their seeds and witness points, every box tried
(dashed), the two trees of the successful run and the returned, densely checked path.

Run ``python examples/local_rrtc_2d.py [out_dir]``; writes ``local_rrtc_2d.png``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gcsbridge.bridging.connect import LocalRRTCOptions, initial_local_margin, local_box, local_rrtc
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.rrt import RRTConnectOptions
from gcsbridge.sets import HPolyhedron


def build_problem():
    """The toy: a wall x in [4.8, 5.2], y in [0, 7] in [0, 10]^2, two regions facing each other across it."""
    checker = PointWorld([0, 0], [10, 10], [Box.from_bounds([4.8, 0.0], [5.2, 7.0])], resolution=0.02)
    R_a = HPolyhedron.from_box([2.5, 3.0], [4.6, 6.0])
    R_b = HPolyhedron.from_box([5.4, 3.0], [7.5, 6.0])
    s_a, s_b = np.array([3.5, 4.5]), np.array([6.5, 4.5])
    q_a, q_b = np.array([4.6, 5.0]), np.array([5.4, 5.0])  # closest points of the two regions
    return checker, R_a, R_b, s_a, s_b, q_a, q_b


def main(out_dir: str | Path = ".", *, rng: int = 0, show: bool = False) -> Path:
    """Run LocalRRTC on the toy and draw it; return the path of the PNG written into ``out_dir``."""
    import matplotlib

    if not show:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    checker, R_a, R_b, s_a, s_b, q_a, q_b = build_problem()
    options = LocalRRTCOptions(n_maxiter=5, n_restart=2, rrt=RRTConnectOptions(range=0.4, max_iterations=300))
    res = local_rrtc(q_a, q_b, R_a, R_b, checker, seeds=(s_a, s_b), options=options, rng=rng)
    rho = initial_local_margin(q_a, q_b, checker.lower, checker.upper)

    fig, ax = plt.subplots(figsize=(6.5, 6.5))
    for obs in checker.obstacles:
        lo = obs.center - obs.half_extents
        ax.add_patch(Rectangle(lo, *(2 * obs.half_extents), color="0.35", zorder=1))
    for R, s, name, col in ((R_a, s_a, "R_a", "tab:blue"), (R_b, s_b, "R_b", "tab:orange")):
        lo, hi = R.bounding_box()
        ax.add_patch(Rectangle(lo, *(hi - lo), facecolor=col, alpha=0.25, edgecolor=col, zorder=2))
        ax.plot(*s, "x", color=col, ms=8, zorder=5)
        ax.annotate(name, lo + 0.1, color=col)
    last_k = res.stats.margin_level if res.stats.margin_level >= 0 else options.n_maxiter - 1
    for k in range(last_k + 1):
        lo, hi = local_box(q_a, q_b, 2.0**k * rho, checker.lower, checker.upper)
        ax.add_patch(Rectangle(lo, *(hi - lo), fill=False, ls="--", lw=1.2, edgecolor=plt.cm.viridis(k / 5),
                               zorder=3, label=f"B_{k} = B(2^{k} rho)"))
    if res.rrt is not None:
        for tree, col in zip(res.rrt.trees, ("tab:blue", "tab:orange")):
            Qa, Qb = tree.edges()
            for a, b in zip(Qa, Qb):
                ax.plot([a[0], b[0]], [a[1], b[1]], color=col, lw=0.6, alpha=0.7, zorder=4)
            ax.plot(tree.nodes[:, 0], tree.nodes[:, 1], ".", color=col, ms=2, zorder=4)
    if res.path is not None:
        ax.plot(res.path[:, 0], res.path[:, 1], "-o", color="crimson", lw=2, ms=3, zorder=6, label="path")
    ax.plot(*q_a, "o", color="tab:blue", ms=6, zorder=7)
    ax.plot(*q_b, "o", color="tab:orange", ms=6, zorder=7)
    ax.set_xlim(checker.lower[0], checker.upper[0])
    ax.set_ylim(checker.lower[1], checker.upper[1])
    ax.set_aspect("equal")
    ax.set_title(f"LocalRRTC: {res.status.name}, level k={res.stats.margin_level}, restart "
                 f"r={res.stats.restart}")
    ax.legend(loc="lower left", fontsize=8)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "local_rrtc_2d.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    if show:  # pragma: no cover
        plt.show()
    plt.close(fig)
    return path


if __name__ == "__main__":  # pragma: no cover
    print(main(sys.argv[1] if len(sys.argv) > 1 else "."))
