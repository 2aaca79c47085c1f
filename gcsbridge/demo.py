"""``gcsbridge demo``: the main demo — GCS-Bridging end to end, with pictures.

``gcsbridge demo`` runs the embedded 2-D scenario of :func:`gcsbridge.demo_bridging.run_demo_2d`: an initial
map of exact convex-IRIS regions that is disconnected (start and goal in different components), GCS-Bridging
(hybrid strategy), and the GCS trajectory; it prints a short summary (regions, components before and after,
the bridge log, the trajectory cost) and writes five PNGs to ``--out``: regions coloured by component, witness
pairs, bridge paths, binary-inflation order, final trajectory. ``gcsbridge demo --robot panda --scene cage``
does the same for the 7-DoF Panda in a MotionBenchMaker scene and writes a self-contained HTML animation
(``--check-html`` then loads it in headless Chromium and reports console errors).

Stage 1 (foundation, :func:`foundation_stage`, ``--stage foundation``): a 2-D set of convex regions, its
overlap graph (Eq. 4; Algorithm 1 lines 3–4), the connected components, and the ranked cross-component witness
pairs (Algorithm 1 line 8), printed and drawn to ``<out>/foundation.png``.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from .graph import CandidatePair, RegionGraph
from .overlap import intersection_chebyshev_radius
from .sets import HPolyhedron

__all__ = ["add_arguments", "prepare_args", "run", "demo_regions", "foundation_stage",
           "FoundationStage", "draw_foundation"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("gcsbridge-out"), help="folder for the figures")
    parser.add_argument("--seed", type=int, default=0, help="random seed")
    parser.add_argument("--no-figures", action="store_true", help="print only, write no figures")
    parser.add_argument("--robot", default=None, choices=["panda"], help="run the 7-DoF demo for this robot")
    parser.add_argument("--scene", default="cage", help="MotionBenchMaker scene of the robot demo")
    parser.add_argument("--strategy", default="hybrid", choices=["hybrid", "rrtc", "direct_line"],
                        help="bridge strategy of the 2-D demo")
    parser.add_argument("--stage", default="full", choices=["full", "foundation"],
                        help="'foundation': only stage 1 (region graph, components, witness pairs)")
    parser.add_argument("--check-html", action="store_true",
                        help="robot demo: load the HTML page in headless Chromium and report console errors")
    parser.add_argument("--no-progress", action="store_true",
                        help="no live progress line on stderr (stage, regions, pairs, components, elapsed)")


def prepare_args(args: argparse.Namespace) -> None:
    """Check the demo's arguments before anything runs (``gcsbridge demo`` calls it; InvalidInputError).

    ``--scene`` must name a MotionBenchMaker family when ``--robot`` is given; ``--out`` is checked for
    writing (by :func:`gcsbridge.cli.validate_args`) unless nothing is written (``--no-figures`` without
    ``--robot``).
    """
    from .errors import InvalidInputError

    if args.robot is not None:
        from .scenes.mbm import mbm_scene_names

        if args.scene not in mbm_scene_names():
            raise InvalidInputError(f"argument --scene: unknown MotionBenchMaker scene {args.scene!r}; "
                                    f"choose from {', '.join(mbm_scene_names())}")
    elif args.check_html:
        raise InvalidInputError("argument --check-html: only for the robot demo (--robot panda)")
    args.writes_output = not (args.no_figures and args.robot is None)


def demo_regions() -> tuple[list[HPolyhedron], list[np.ndarray]]:
    """Seven convex regions in ``[0, 10]^2`` forming three components, and the seeds they were "grown" from.

    Components: {0, 1, 2} (two boxes and a triangle, the triangle touching box 1 at a vertex), {3, 4} (a
    slanted quadrilateral and a box) and {5, 6} (a hexagon and a box sharing a face).
    """
    regions = [
        HPolyhedron.from_box([0.5, 0.5], [3.0, 3.0]),
        HPolyhedron.from_box([2.5, 1.0], [5.0, 2.0]),
        HPolyhedron.from_vertices(np.array([[5.0, 2.0], [6.5, 2.0], [5.5, 4.0]])),  # touches box 1 at (5, 2)
        HPolyhedron.from_vertices(np.array([[6.5, 5.0], [9.5, 5.0], [9.0, 6.5], [7.0, 6.0]])),
        HPolyhedron.from_box([8.0, 5.5], [9.0, 9.5]),
        HPolyhedron.from_vertices(
            np.array([[1.0, 6.0], [2.0, 5.2], [3.4, 5.6], [3.4, 7.0], [2.4, 7.8], [1.2, 7.2]])
        ),
        HPolyhedron.from_box([3.4, 6.2], [5.5, 6.8]),  # shares part of the face x = 3.4 of the hexagon
    ]
    seeds = [R.chebyshev_center()[0] for R in regions]
    return regions, seeds


@dataclasses.dataclass(frozen=True)
class FoundationStage:
    """What stage 1 of the demo computed (reusable by later stages)."""

    graph: RegionGraph
    ranked: list[CandidatePair]
    edge_radii: dict[tuple[int, int], float]
    seconds: float

    def __repr__(self) -> str:
        return (f"FoundationStage(graph={self.graph!r}, ranked pairs={len(self.ranked)}, "
                f"edges={len(self.edge_radii)}, {self.seconds:.2g} s)")


def foundation_stage(
    regions=None, seeds=None, *, max_pairs: int = 5, out: Path | None = None, verbose: bool = True
) -> FoundationStage:
    """Stage 1 of the demo: region graph, components and ranked witness pairs (Algorithm 1, lines 3–4 and 8).

    Parameters
    ----------
    regions, seeds : optional
        Defaults to :func:`demo_regions`.
    max_pairs : int
        How many cross-component pairs to rank (the box-distance bound prunes the rest).
    out : pathlib.Path, optional
        Folder for ``foundation.png`` (no figure when ``None`` or matplotlib is missing).
    verbose : bool
        Print the summary.
    """
    t0 = time.perf_counter()
    if regions is None:
        regions, seeds = demo_regions()
    G = RegionGraph(regions, seeds)  # Algorithm 1, line 3
    comps = G.components()  # Algorithm 1, line 4
    ranked = G.rank_cross_component_pairs(max_pairs=max_pairs)  # Algorithm 1, line 8
    radii = {e: intersection_chebyshev_radius(G.region(e[0]), G.region(e[1])) for e in G.edges()}
    seconds = time.perf_counter() - t0
    if verbose:
        print(f"[stage 1: foundation] {len(G)} convex regions in {G.dim}-D")
        for i in G.ids():
            R = G.region(i)
            c, r = R.chebyshev_center()
            print(f"  R{i}: {R.num_faces} faces, area {R.volume():.3f}, Chebyshev centre "
                  f"{np.round(c, 2).tolist()}, radius {r:.3f}")
        print(f"  overlap graph: {len(G.edges())} edges (touching counts):")
        for (i, j), r in radii.items():
            kind = "touch" if r <= 1e-9 else f"overlap, Chebyshev radius {r:.3f}"
            print(f"    R{i} - R{j} ({kind})")
        print(f"  {len(comps)} connected components: " + ", ".join("{" + ", ".join(map(str, sorted(c))) + "}"
                                                             for c in comps))
        print(f"  closest cross-component pairs (Algorithm 1 line 8), top {max_pairs}:")
        for c in ranked:
            print(f"    R{c.i} - R{c.j}: distance {c.distance:.3f}, q_{c.i} = {np.round(c.q_a, 3).tolist()}, "
                  f"q_{c.j} = {np.round(c.q_b, 3).tolist()}")
        print(f"  LPs: {G.num_box_lps} bounding-box + {G.num_lps} intersection; QPs: {G.num_qps} "
              f"({G.num_qps_pruned} pruned by box distance); {seconds:.2f} s")
    stage = FoundationStage(graph=G, ranked=ranked, edge_radii=radii, seconds=seconds)
    if out is not None:
        path = draw_foundation(stage, Path(out) / "foundation.png")
        if verbose and path is not None:
            print(f"  wrote {path}")
    return stage


def draw_foundation(stage: FoundationStage, path: Path) -> Path | None:
    """Draw the regions (coloured by component), the overlap edges and the witness pairs to ``path`` (PNG)."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.patches import Polygon
    except ImportError:
        print("matplotlib is not installed: no figures (pip install 'gcsbridge[viz]')")
        return None
    from scipy.spatial import ConvexHull, HalfspaceIntersection

    G = stage.graph
    comps = G.components()
    colour = {i: plt.cm.tab10(k % 10) for k, c in enumerate(comps) for i in c}
    fig, ax = plt.subplots(figsize=(6, 6))
    centres = {}
    for i in G.ids():
        R = G.region(i)
        c, _ = R.chebyshev_center()
        centres[i] = c
        V = HalfspaceIntersection(np.hstack([R.A, -R.b[:, None]]), c).intersections
        V = V[ConvexHull(V).vertices]
        ax.add_patch(Polygon(V, closed=True, alpha=0.35, facecolor=colour[i], edgecolor="k", lw=0.8))
        ax.text(*c, f"R{i}", ha="center", va="center", fontsize=9)
    for i, j in G.edges():
        ax.plot(*np.array([centres[i], centres[j]]).T, "k-", lw=1.5, alpha=0.7)
    for k, cp in enumerate(stage.ranked):
        ax.plot(*np.array([cp.q_a, cp.q_b]).T, "r--", lw=1.2, alpha=1.0 if k == 0 else 0.5)
        ax.plot(*np.array([cp.q_a, cp.q_b]).T, "r.", ms=6)
    ax.set_xlim(0, 10)
    ax.set_ylim(0, 10)
    ax.set_aspect("equal")
    ax.set_title(f"{len(G)} regions, {len(G.edges())} edges, {len(comps)} components; red: witness pairs")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def run(args: argparse.Namespace) -> int:
    """``gcsbridge demo``: run the chosen demo, a live progress line on stderr (unless ``--no-progress``)."""
    from .progress import show_progress

    with show_progress("gcsbridge demo", enabled=not getattr(args, "no_progress", False)):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    from .errors import InvalidInputError

    print("gcsbridge demo")
    if args.stage == "foundation":
        foundation_stage(out=None if args.no_figures else args.out)
        return 0
    from .demo_bridging import run_demo_2d, run_demo_robot

    if args.robot is not None:
        try:
            out = run_demo_robot(args.robot, args.scene, args.out, seed=args.seed)
        except InvalidInputError as exc:
            print(f"gcsbridge demo: {exc}")
            return 2
        if args.check_html and out["html"] is not None:
            from .viz.browser import find_chromium, load_in_chromium

            if find_chromium() is None:
                print("--check-html: no chromium installed (apt-get install chromium)")
            else:
                r = load_in_chromium(out["html"])
                print(f"headless Chromium: {len(r['errors'])} console errors, render {r['render']}")
                return 1 if r["errors"] else 0
        return 0 if out["plan"].success else 1
    res = run_demo_2d(None if args.no_figures else args.out, seed=args.seed, strategy=args.strategy)
    return 0 if res.bridging.success and res.trajopt.trajectory is not None else 1
