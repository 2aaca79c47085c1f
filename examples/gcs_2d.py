"""GCS trajectory optimization on Drake's SimpleEnv2D: plan from (0.2, 0.2) to (4.8, 4.8) and plot.

Run ``python examples/gcs_2d.py [out_dir]``; writes ``gcs_2d.png`` (regions, control points, trajectory)
there.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from gcsbridge.gcs import GcsTrajoptOptions, simple_env_2d, solve_gcs_trajopt


def main(out_dir: str | Path = ".") -> Path:
    """Solve the paper's L + T problem (order 3, |v| <= 1 per axis) and save the figure; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from scipy.spatial import HalfspaceIntersection

    regions, q_s, q_g = simple_env_2d()
    opts = GcsTrajoptOptions(order=3, velocity_lower=-1.0, velocity_upper=1.0)
    res = solve_gcs_trajopt(regions, q_s, q_g, options=opts, rng=0)
    if not res.success:
        raise RuntimeError(f"GCS failed: {res.status.name} {res.message}")
    print(f"{res.status.name}: cost {res.cost:.4f} (relaxation {res.relaxation_cost:.4f}, gap "
          f"{res.gap:.2%}), regions {res.region_path}, T = {res.trajectory.duration:.2f} s, build "
          f"{res.build_seconds:.3f} s, solve {res.solve_seconds:.3f} s")

    fig, ax = plt.subplots(figsize=(6, 6))
    for i, R in enumerate(regions):
        c, _ = R.chebyshev_center()
        hs = HalfspaceIntersection(np.hstack([R.A, -R.b[:, None]]), c)
        V = hs.intersections
        ang = np.arctan2(V[:, 1] - V[:, 1].mean(), V[:, 0] - V[:, 0].mean())
        V = V[np.argsort(ang)]
        on = i in res.region_path
        ax.fill(V[:, 0], V[:, 1], alpha=0.35 if on else 0.15, color="tab:blue" if on else "tab:gray", lw=0)
        ax.text(*V.mean(axis=0), str(i), fontsize=8, ha="center", va="center")
    traj = res.trajectory
    _, Q = traj.sample(0.02)
    ax.plot(Q[:, 0], Q[:, 1], "k-", lw=2, label="trajectory")
    P = traj.control_points.reshape(-1, 2)
    ax.plot(P[:, 0], P[:, 1], "o", ms=3, color="tab:orange", label="control points")
    ax.plot(*q_s, "g^", ms=9, label="start")
    ax.plot(*q_g, "r*", ms=12, label="goal")
    ax.set_aspect("equal")
    ax.set_xlim(0, 5)
    ax.set_ylim(0, 5)
    ax.legend(loc="lower right", fontsize=8)
    ax.set_title(f"SimpleEnv2D, order 3, L + T = {res.cost:.4f}")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "gcs_2d.png"
    fig.savefig(path, dpi=120, bbox_inches="tight")
    plt.close(fig)
    return path


if __name__ == "__main__":  # pragma: no cover
    print(main(sys.argv[1] if len(sys.argv) > 1 else "."))
