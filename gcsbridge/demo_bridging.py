"""The full GCS-Bridging demos behind ``gcsbridge demo``.

- :func:`demo_world_2d` — the embedded 2-D scenario: three rooms joined by doors, a few obstacles, and six
  seeds whose exact convex-IRIS regions form a *disconnected* initial map (4 components; start and goal
  apart).
- :func:`run_demo_2d` — inflate the initial map, run GCS-Bridging (Algorithm 1, hybrid strategy: DirectLine
  then LocalRRTC), solve the GCS trajectory (Eq. 5, cost L + T of Eq. 11), print a short summary and write
  five PNGs: ``1_components.png`` (initial regions coloured by component), ``2_witness_pairs.png`` (ranked
  cross-component witness pairs, Algorithm 1 line 8), ``3_bridge_paths.png`` (the committed bridge paths),
  ``4_binary_order.png`` (the binary-midpoint inflation order of each bridge, Algorithm 3 line 1, numbered,
  inflated points filled) and ``5_trajectory.png`` (final map and trajectory).
- :func:`run_demo_robot` — the same pipeline for a 7-DoF Panda in a MotionBenchMaker scene
  (``--robot panda --scene cage``), writing a self-contained HTML animation of the arm's collision spheres
  along the trajectory.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path
from typing import Any

import numpy as np

from .sets import HPolyhedron

__all__ = ["DemoWorld", "Demo2DResult", "demo_world_2d", "run_demo_2d", "run_demo_robot", "print_summary"]


@dataclasses.dataclass(frozen=True)
class DemoWorld:
    """The demo's 2-D world: a :class:`~gcsbridge.collision.toys.PointWorld`, start, goal and IRIS seeds."""

    checker: Any
    obstacles: tuple[HPolyhedron, ...]
    start: np.ndarray
    goal: np.ndarray
    seeds: np.ndarray


def demo_world_2d() -> DemoWorld:
    """Three rooms in ``[0, 10] x [0, 6]`` separated by walls at ``x = 4`` and ``x = 7.5`` with one door each,
    a rotated box and a square in the rooms, and a triangle. A point robot; seeds: start ``(0.7, 0.7)``, goal
    ``(9.2, 5.3)``, then ``(1, 5)``, ``(5.6, 0.6)``, ``(5, 5.2)``, ``(9, 1)``."""
    from .collision.toys import Box, PointWorld

    boxes = [
        # wall 1 with its door at y in [2.4, 3.2], wall 2 with its door at y in [3.8, 4.6]
        Box.from_bounds([3.8, 0.0], [4.2, 2.4]), Box.from_bounds([3.8, 3.2], [4.2, 6.0]),
        Box.from_bounds([7.3, 0.0], [7.7, 3.8]), Box.from_bounds([7.3, 4.6], [7.7, 6.0]),
        Box.from_angle([2.0, 3.0], [0.6, 0.3], 0.5), Box.from_angle([5.8, 2.0], [0.5, 0.5], 0.3),
    ]
    triangle = HPolyhedron.from_vertices(np.array([[5.6, 4.2], [6.5, 4.3], [6.0, 5.0]]))
    checker = PointWorld([0.0, 0.0], [10.0, 6.0], boxes + [triangle], robot_radius=0.0, resolution=0.02)
    start, goal = np.array([0.7, 0.7]), np.array([9.2, 5.3])
    seeds = np.array([start, goal, [1.0, 5.0], [5.6, 0.6], [5.0, 5.2], [9.0, 1.0]])
    return DemoWorld(checker, tuple(checker.obstacle_polytopes()), start, goal, seeds)


@dataclasses.dataclass(frozen=True)
class Demo2DResult:
    """Everything the 2-D demo computed, and its figures (``figures[name]`` is a matplotlib Figure)."""

    world: DemoWorld
    initial_graph: Any
    ranked_pairs: list
    bridging: Any
    trajopt: Any
    figures: dict
    paths: dict
    seconds: dict


def run_demo_2d(out: str | Path | None = "gcsbridge-out", *, seed: int = 0, strategy: str = "hybrid",
                verbose: bool = True) -> Demo2DResult:
    """Run the 2-D demo (see the module docstring); ``out=None`` draws the figures but writes no files."""
    from .api import inflate_seeds
    from .bridging import BinaryInflationOptions, GcsBridgingOptions, LocalRRTCOptions, gcs_bridging
    from .gcs import GcsTrajoptOptions, solve_gcs_trajopt
    from .graph import RegionGraph
    from .iris.registry import make_inflator
    from .rrt import RRTConnectOptions

    t_all = time.perf_counter()
    rng_inflate, rng_bridge, rng_gcs = np.random.default_rng(seed).spawn(3)
    world = demo_world_2d()
    inflator = make_inflator("convex", world.checker)

    t0 = time.perf_counter()
    regions, used = inflate_seeds(world.seeds, world.checker, inflator, rng=rng_inflate)
    graph0 = RegionGraph(regions, used)
    ranked = graph0.rank_cross_component_pairs()
    t_inflate = time.perf_counter() - t0

    # Algorithm 1 with the hybrid strategy; batches of 2 inflations keep the demo fast on 2 cores (paper: 8)
    # RRT-Connect's wall-clock budget is lifted (iteration budgets only) so that the demo is deterministic
    options = GcsBridgingOptions(
        binary_inflation=BinaryInflationOptions(batch_size=2, skip_covered_points=True),
        local_rrtc=LocalRRTCOptions(rrt=RRTConnectOptions(max_seconds=3600.0)),
    )
    res = gcs_bridging(graph0, world.checker, inflator, strategy=strategy, options=options, executor="serial",
                       rng=rng_bridge, start=world.start, goal=world.goal)

    t0 = time.perf_counter()
    ids = res.graph.ids()
    index = {i: k for k, i in enumerate(ids)}
    tr = solve_gcs_trajopt([res.graph.region(i) for i in ids], world.start, world.goal,
                           edges=[(index[i], index[j]) for i, j in res.graph.edges()],
                           options=GcsTrajoptOptions(order=3, velocity_lower=-1.0, velocity_upper=1.0),
                           rng=rng_gcs)
    t_gcs = time.perf_counter() - t0
    seconds = {"inflate": t_inflate, "bridge": res.times.total, "trajopt": t_gcs}

    figures = draw_demo_2d(world, graph0, ranked, res, tr)
    paths: dict[str, Path] = {}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        for name, fig in figures.items():
            p = out / f"{name}.png"
            fig.savefig(p, dpi=110)
            paths[name] = p
    seconds["total"] = time.perf_counter() - t_all
    result = Demo2DResult(world, graph0, ranked, res, tr, figures, paths, seconds)
    if verbose:
        print_summary(result)
    return result


def print_summary(r: Demo2DResult) -> None:
    """The demo's short text summary: regions, components before/after, the bridge log, trajectory cost."""
    g0, res, tr = r.initial_graph, r.bridging, r.trajopt
    print(f"initial map: {len(g0)} regions, {g0.num_components} components "
          f"{[sorted(c) for c in g0.components()]}; start in R{g0.region_containing(r.world.start)}, "
          f"goal in R{g0.region_containing(r.world.goal)}")
    print(f"ranked cross-component pairs (Algorithm 1, line 8): {len(r.ranked_pairs)}; closest: "
          + ", ".join(f"(R{p.i}, R{p.j}) d={p.distance:.2f}" for p in r.ranked_pairs[:3]))
    print(f"GCS-Bridging ({res.strategy}): {res.status.value}; components {res.num_components_before} -> "
          f"{res.num_components_after}; regions {res.num_regions_before} -> {res.num_regions_after} "
          f"(+{res.num_added}); [O, R, I] = [{res.iterations.outer}, {res.iterations.rrt}, "
          f"{res.iterations.inflation}]; R + I + C = {res.times.rrt:.1f} + {res.times.inflation:.1f} + "
          f"{res.times.connectivity:.1f} s")
    for p in res.pair_log:
        added = ", ".join(f"R{i}" for i in p.added_ids) or "-"
        print(f"  pair (R{p.pair[0]}, R{p.pair[1]}) d={p.distance:.2f}: {p.method:11s} {p.outcome.value:16s} "
              f"added {added:10s} {p.seconds:.1f} s")
    if tr.trajectory is not None:
        print(f"GCS trajectory: {tr.status.value}, cost L + T = {tr.cost:.3f} (relaxation "
              f"{tr.relaxation_cost:.3f}), duration {tr.trajectory.duration:.2f} s, through "
              f"{len(tr.region_path)} regions")
    else:
        print(f"GCS trajectory: {tr.status.value} ({tr.message})")
    for name, p in r.paths.items():
        print(f"wrote {p}")
    print(f"total {r.seconds['total']:.1f} s (inflate {r.seconds['inflate']:.1f}, bridge "
          f"{r.seconds['bridge']:.1f}, GCS {r.seconds['trajopt']:.1f})")


def draw_demo_2d(world: DemoWorld, graph0, ranked, res, tr) -> dict:
    """The five figures of the 2-D demo (matplotlib Figures, no pyplot state)."""
    from matplotlib.figure import Figure

    from .viz import plot_bridge, plot_obstacles, plot_regions, plot_trajectory
    from .viz.plots import component_colors

    def plots_component_colors(g) -> dict:
        return component_colors(g.ids(), g.components())

    def base(title: str):
        fig = Figure(figsize=(7.5, 4.8))
        ax = fig.add_subplot()
        plot_obstacles(world.obstacles, ax)
        ax.set_xlim(world.checker.lower[0], world.checker.upper[0])
        ax.set_ylim(world.checker.lower[1], world.checker.upper[1])
        ax.set_aspect("equal")
        ax.set_title(title, fontsize=10)
        return fig, ax

    def marks(ax):
        ax.scatter(*world.start, s=70, color="green", zorder=6, gid="start")
        ax.scatter(*world.goal, s=110, marker="*", color="red", zorder=6, gid="goal")

    figs = {}
    fig, ax = base(f"1. initial map: {len(graph0)} regions, {graph0.num_components} components")
    plot_regions(graph0, ax)
    marks(ax)
    figs["1_components"] = fig

    fig, ax = base("2. ranked cross-component witness pairs (closest first)")
    plot_regions(graph0, ax, alpha=0.2)
    plot_bridge(ax, witness_pairs=[(p.q_a, p.q_b) for p in ranked[:6]])
    for k, p in enumerate(ranked[:6]):
        m = (np.asarray(p.q_a) + np.asarray(p.q_b)) / 2
        ax.text(m[0], m[1], f"#{k + 1}", fontsize=8, color="black")
    marks(ax)
    figs["2_witness_pairs"] = fig

    bridged = [p for p in res.pair_log if p.path is not None]
    fig, ax = base(f"3. bridge paths ({len(bridged)} found; {res.num_added} regions added, outlined)")
    colors = plots_component_colors(graph0)
    colors.update({i: "gold" for i in res.added_ids})
    plot_regions(res.graph, ax, alpha=0.2, labels=False, colors=colors, highlight=res.added_ids)
    for p in bridged:
        plot_bridge(ax, witness_pairs=[(p.q_a, p.q_b)], path=p.path)
    marks(ax)
    figs["3_bridge_paths"] = fig

    # one zoomed panel per bridge: path points numbered in binary-midpoint order, inflated ones filled
    inflated_pairs = [p for p in res.pair_log if p.inflation is not None and p.path is not None]
    n = max(1, len(inflated_pairs))
    fig = Figure(figsize=(4.0 * n, 4.2))
    axes = fig.subplots(1, n, squeeze=False)[0]
    fig.suptitle("4. binary-midpoint inflation order (Algorithm 3): numbered, filled = inflated", fontsize=10)
    for ax, p in zip(axes, inflated_pairs):
        bi = p.inflation
        plot_obstacles(world.obstacles, ax)
        plot_regions(res.graph, ax, alpha=0.15, labels=False,
                     colors={i: "lightsteelblue" for i in res.graph.ids()})
        plot_bridge(ax, path=bi.path, order=list(bi.order), seeds_inflated=list(bi.inflated_indices))
        P = np.asarray(bi.path)
        lo, hi = P.min(axis=0), P.max(axis=0)
        pad = max(0.35, 0.25 * float((hi - lo).max()))
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
        ax.set_aspect("equal")
        ax.set_title(f"(R{p.pair[0]}, R{p.pair[1]}) {p.method}: {len(P)} points, {len(bi.inflated_indices)} "
                     f"inflated, {p.outcome.value}", fontsize=8)
    figs["4_binary_order"] = fig

    cost = f"cost L + T = {tr.cost:.2f}" if tr.trajectory is not None else tr.status.value
    fig, ax = base(f"5. connected map ({res.num_regions_after} regions) and GCS trajectory, {cost}")
    colors = plots_component_colors(graph0)
    colors.update({i: "gold" for i in res.added_ids})
    plot_regions(res.graph, ax, alpha=0.3, labels=False, colors=colors, highlight=res.added_ids)
    if tr.trajectory is not None:
        plot_trajectory(tr.trajectory, ax, num_samples=300)
    marks(ax)
    figs["5_trajectory"] = fig
    for f in figs.values():
        f.tight_layout()
    return figs


# ------------------------------------------------------------------------------------------------------------
# the 7-DoF demo
# ------------------------------------------------------------------------------------------------------------
def run_demo_robot(robot: str = "panda", scene: str = "cage", out: str | Path = "gcsbridge-out", *,
                   seed: int = 0, num_random_seeds: int = 6, verbose: bool = True) -> dict:
    """Panda in a MotionBenchMaker scene: initial map (IRIS-ZO at start, goal and random seeds), GCS-Bridging
    (hybrid), GCS trajectory verified densely and repaired by ``plan`` (see ``docs/algorithms/repair.md``),
    and ``<out>/<robot>_<scene>.html`` animating the arm's collision spheres along it (only a verified
    trajectory)."""
    from .api import plan
    from .bridging.initial_map import build_initial_map
    from .iris.registry import make_inflator
    from .scenes import load_mbm_problem, make_checker
    from .viz import animate_robot

    t_all = time.perf_counter()
    if robot != "panda":
        from .errors import InvalidInputError

        raise InvalidInputError(f"demo --robot: only 'panda' has MotionBenchMaker scenes, got {robot!r}")
    sc = load_mbm_problem(scene, 0)
    checker = make_checker(sc)
    start, goal = np.asarray(sc.start, float), np.asarray(sc.goals[0], float)
    from .bench.bridging import QUICK_IRIS_ZO

    inflator = make_inflator("iris_zo", checker, **QUICK_IRIS_ZO)  # modest budgets: ~1-2 s per region
    g_map, g_plan = np.random.default_rng(seed).spawn(2)
    init = build_initial_map(checker, start, goal, inflator, num_random_seeds=num_random_seeds, rng=g_map)
    if verbose:
        print(f"{robot} in {scene}: initial map {init.num_regions} regions, {init.num_components} "
              f"components, start and goal {'connected' if init.start_goal_connected else 'disconnected'} "
              f"({init.seconds:.1f} s)")
    res = plan(checker=checker, start=start, goal=goal, regions=init.graph, inflator=inflator,
               strategy="hybrid", rng=g_plan)
    out = Path(out)
    html_path = out / f"{robot}_{scene}.html"
    verified = res.success  # plan() verified the trajectory densely (and repaired it if it collided)
    if verified:
        animate_robot(checker, res.trajectory, list(sc.obstacles), html_path,
                      title=f"gcsbridge: {robot} in {scene}, {res.status.value}, cost L + T = {res.cost:.2f}")
    if verbose:
        b = res.bridging[0] if res.bridging else None
        if b is not None:
            print(f"GCS-Bridging (hybrid): {b.status.value}; components {b.num_components_before} -> "
                  f"{b.num_components_after}; +{b.num_added} regions; {b.times.total:.1f} s")
        if res.initial_verification is not None:
            print(f"GCS trajectory check: {res.initial_verification.summary()}")
        if res.repair is not None:
            print(f"repair: {res.repair.status.value}; {res.repair.num_rounds} round(s), "
                  f"{len(res.repair.planes)} cut planes, {len(res.repair.patches)} RRT-Connect patch(es); "
                  f"{res.repair.seconds:.1f} s")
        print(f"plan: {res.status.value}; cost L + T = "
              f"{res.cost:.3f}" + (f" ({res.message})" if res.message else ""))
        if res.verification is not None:
            print(f"returned trajectory: {res.verification.summary()}")
        print(f"wrote {html_path}" if verified else "no verified trajectory: no animation written")
        print(f"total {time.perf_counter() - t_all:.1f} s")
    return {"plan": res, "initial_map": init, "html": html_path if verified else None}
