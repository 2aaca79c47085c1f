"""``gcsbridge demo``: the main demo. It shows what the library can do at each stage of the pipeline.

Currently: a 2-D set of convex regions, printed with their Chebyshev centres and radii. Later stages (overlap graph,
components, witness pairs, bridging, the GCS trajectory) are added as they land.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from .sets import HPolyhedron


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("gcsbridge-out"), help="folder for the figures")
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    parser.add_argument("--no-figures", action="store_true", help="print only, write no figures")


def demo_regions() -> list[HPolyhedron]:
    """Five boxes in [0, 10]^2 that form two groups (the first three overlap, the last two overlap)."""
    boxes = [
        ([0.5, 0.5], [3.0, 3.0]),
        ([2.5, 1.0], [5.0, 2.0]),
        ([4.5, 0.5], [5.5, 4.0]),
        ([6.5, 5.0], [9.5, 6.0]),
        ([8.0, 5.5], [9.0, 9.5]),
    ]
    return [HPolyhedron.from_box(lo, hi) for lo, hi in boxes]


def run(args: argparse.Namespace) -> int:
    regions = demo_regions()
    print(f"gcsbridge demo: {len(regions)} convex regions in 2-D")
    for i, R in enumerate(regions):
        c, r = R.chebyshev_center()
        print(f"  R{i}: {R.num_faces} faces, Chebyshev centre {np.round(c, 3).tolist()}, radius {r:.3f}")
    if not args.no_figures:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no figures (pip install 'gcsbridge[viz]')")
            return 0
        args.out.mkdir(parents=True, exist_ok=True)
        fig, ax = plt.subplots(figsize=(5, 5))
        for i, R in enumerate(regions):
            lo, hi = R.bounding_box()
            ax.add_patch(plt.Rectangle(lo, *(hi - lo), alpha=0.4, label=f"R{i}"))
        ax.set_xlim(0, 10)
        ax.set_ylim(0, 10)
        ax.set_aspect("equal")
        ax.legend()
        path = args.out / "regions.png"
        fig.savefig(path, dpi=100)
        plt.close(fig)
        print(f"wrote {path}")
    return 0
