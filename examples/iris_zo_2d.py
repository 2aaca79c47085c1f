"""IRIS-ZO on Drake's 2-D "cross" C-space: the region, its separating planes and the last round's particles.

Run ``python examples/iris_zo_2d.py [OUT_DIR]``; writes ``OUT_DIR/iris_zo_2d.png`` (default ``examples_out``).
"""

from __future__ import annotations

import os
import sys

import numpy as np

from gcsbridge.iris import IrisZoOptions, iris_zo
from gcsbridge.iris.zo import hit_and_run_samples
from gcsbridge.scenes.toys import cross_cspace
from gcsbridge.sets import HPolyhedron


def polygon_vertices(P: HPolyhedron) -> np.ndarray:
    """Vertices of a bounded 2-D polytope in counter-clockwise order (pairwise line intersections)."""
    A, b = P.A, P.b
    pts = []
    for i in range(len(b)):
        for j in range(i + 1, len(b)):
            M = A[[i, j]]
            if abs(np.linalg.det(M)) < 1e-12:
                continue
            x = np.linalg.solve(M, b[[i, j]])
            if P.contains(x, tol=1e-9):
                pts.append(x)
    V = np.unique(np.round(np.array(pts), 12), axis=0)
    c = V.mean(axis=0)
    return V[np.argsort(np.arctan2(V[:, 1] - c[1], V[:, 0] - c[0]))]


def main(out_dir: str = "examples_out", seed=(-1.8, 0.0), rng: int = 0) -> str:
    """Grow a region at ``seed`` in the cross C-space and save the figure; returns the PNG path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Ellipse, FancyBboxPatch, Polygon, Rectangle

    scene = cross_cspace()
    checker = scene.checker
    domain = HPolyhedron.from_box(checker.lower, checker.upper)
    q = np.asarray(seed, dtype=float)
    res = iris_zo(q, domain, checker, options=IrisZoOptions(max_iterations=2), rng=rng)

    fig, ax = plt.subplots(figsize=(6, 6))
    for cx in (-1.0, 1.0):  # the four unit boxes and their 0.1 C-space inflation
        for cy in (-1.0, 1.0):
            ax.add_patch(FancyBboxPatch((cx - 0.5, cy - 0.5), 1.0, 1.0, boxstyle="round,pad=0.1",
                                        color="0.85", zorder=0))
            ax.add_patch(Rectangle((cx - 0.5, cy - 0.5), 1.0, 1.0, color="0.55", zorder=1))
    ax.add_patch(Polygon(polygon_vertices(res.region), closed=True, fc="tab:blue", alpha=0.3, ec="tab:blue",
                         lw=2, zorder=2, label=f"region ({res.region.num_faces} faces)"))
    # separating planes (rows after the 4 domain rows) as lines
    t = np.linspace(-3, 3, 2)
    for a, beta in zip(res.region.A[4:], res.region.b[4:]):
        p0 = a * beta
        d = np.array([-a[1], a[0]])
        ax.plot(p0[0] + t * d[0], p0[1] + t * d[1], "--", color="tab:red", lw=1, zorder=3)
    # particles of a first round (samples of the domain, as IRIS-ZO draws them): free (black) /
    # colliding (red)
    S = hit_and_run_samples(domain, 800, rng=np.random.default_rng(rng + 1))
    free = checker.are_free(S)
    ax.scatter(*S[free].T, s=3, color="k", alpha=0.5, zorder=4, label="particles (free)")
    ax.scatter(*S[~free].T, s=8, color="tab:red", zorder=4, label="particles (colliding)")
    E = res.ellipsoid
    w, V = np.linalg.eigh(E.metric)
    ang = np.degrees(np.arctan2(V[1, 0], V[0, 0]))
    ax.add_patch(Ellipse(E.center, 2 / np.sqrt(w[0]), 2 / np.sqrt(w[1]), angle=ang, fill=False,
                         ec="tab:green", lw=2, zorder=5, label="MVE"))
    ax.add_patch(Circle(q, 0.04, color="tab:orange", zorder=6, label="seed"))
    ax.set_xlim(-2, 2)
    ax.set_ylim(-2, 2)
    ax.set_aspect("equal")
    ax.set_title(f"IRIS-ZO, {res.status.value}, certified={res.certified}")
    ax.legend(loc="upper right", fontsize=7)
    os.makedirs(out_dir, exist_ok=True)
    path = os.path.join(out_dir, "iris_zo_2d.png")
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


if __name__ == "__main__":
    print(main(*(sys.argv[1:2])))
