"""``gcsbridge bench collision``: configurations checked per second, sphere model vs FCL vs Drake.

For the Panda on one problem of each MotionBenchMaker sample family, and for the dual iiwa on the bimanual
shelves scene, the same uniformly sampled configurations go through

* :class:`~gcsbridge.collision.SphereRobotChecker` (float32) at batch sizes N = 1 (one ``is_free`` call per
  configuration), 100 and 10 000;
* :class:`~gcsbridge.collision.FclChecker` on the same sphere / primitive geometry (and, for the Panda, on the
  collision meshes, on fewer configurations);
* Drake's ``SceneGraphCollisionChecker`` on the same sphere model, single-threaded, when ``pydrake`` imports.

Rates are configurations per second of wall-clock time and of process CPU time (the CPU rate is the fairer
number on a shared machine). Agreement is the fraction of configurations on which a checker agrees with the
sphere checker. Results are printed as a table and written to ``--out/collision.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from ..geometry import Obstacle

__all__ = ["add_arguments", "run", "bimanual_world", "mbm_problem"]

FAMILIES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
            "table_under_pick")


def _aabb(name: str, lo, hi) -> Obstacle:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    return Obstacle("box", (lo + hi) / 2, half_extents=(hi - lo) / 2, name=name)


def bimanual_world() -> tuple[list[Obstacle], list[tuple[str, str]]]:
    """Obstacles of the bimanual iiwa shelves scene and its robot-obstacle collision filters.

    World-frame boxes from the gcs-science-robotics models (shelves at (0.8, 0.25, 0.4) without the bottom
    board, bins at (0, -0.6, 0) and (0, 1.1, 0) yawed 90 deg, table_wide with its top at z = 0); filters from
    :func:`gcsbridge.robots.filters.dual_iiwa_obstacle_filters`. Returns
    ``(obstacles, ignored_obstacle_links)``.
    """
    from ..robots.filters import dual_iiwa_obstacle_filters

    shelves = [
        _aabb("shelves_right_wall", [0.65, 0.534, 0.0085], [0.95, 0.55, 0.7915]),
        _aabb("shelves_left_wall", [0.65, -0.05, 0.0085], [0.95, -0.034, 0.7915]),
        _aabb("shelves_top", [0.65, -0.05, 0.7915], [0.95, 0.55, 0.8075]),
        _aabb("shelves_upper_shelf", [0.65, -0.05, 0.5232], [0.95, 0.55, 0.5392]),
        _aabb("shelves_lower_shelf", [0.65, -0.05, 0.2609], [0.95, 0.55, 0.2769]),
    ]

    def bin_boxes(prefix: str, y0: float) -> list[Obstacle]:
        # local frame yawed by 90 deg: local x (front/back at +-0.22) -> world y;
        # local y (sides at +-0.29) -> world x
        out = [_aabb(f"{prefix}_{tag}", [-0.315, y0 + s * 0.22 - 0.025, 0.0],
                     [0.315, y0 + s * 0.22 + 0.025, 0.21])
               for s, tag in ((-1, "front"), (1, "back"))]
        out += [_aabb(f"{prefix}_{tag}", [s * 0.29 - 0.025, y0 - 0.245, 0.0],
                      [s * 0.29 + 0.025, y0 + 0.245, 0.21])
                for s, tag in ((-1, "side_a"), (1, "side_b"))]
        out.append(_aabb(f"{prefix}_bottom", [-0.315, y0 - 0.245, 0.0], [0.315, y0 + 0.245, 0.015]))
        return out

    bin_r, bin_l = bin_boxes("binR", -0.6), bin_boxes("binL", 1.1)
    table = [_aabb("table", [-0.85, -1.0, -0.2], [1.65, 1.5, 0.0])]
    filters = dual_iiwa_obstacle_filters(shelves=[o.name for o in shelves], bin_right=[o.name for o in bin_r],
                                         bin_left=[o.name for o in bin_l], table=["table"])
    return shelves + bin_r + bin_l + table, filters


def mbm_problem(family: str, index: int = 0) -> tuple[list[Obstacle], str]:
    """Obstacles of one shipped MBM problem (as the file lists them) and the cylinder model VAMP uses."""
    from importlib import resources

    path = resources.files("gcsbridge.scenes").joinpath("data", "mbm_sample", f"{family}.json")
    d = json.loads(path.read_text())
    p = d["problems"][index]
    models = {o["vamp_model"] for o in p["obstacles"] if o["type"] == "cylinder"}
    return [Obstacle.from_dict(o) for o in p["obstacles"]], (models.pop() if models else "capsule")


def _rate(fn, Q, repeats: int = 3, per_config: bool = False, batch: int | None = None):
    """Best-of-``repeats`` (wall, cpu) configurations per second of ``fn`` over ``Q``: one call per
    configuration (``per_config``), one call per ``batch`` rows, or one call for all of ``Q``."""
    best_w = best_c = np.inf
    out = None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        if per_config:
            out = np.array([fn(q) for q in Q])
        elif batch:
            out = np.concatenate([np.asarray(fn(Q[i:i + batch]), dtype=bool)
                                  for i in range(0, len(Q), batch)])
        else:
            out = fn(Q)
        best_w = min(best_w, time.perf_counter() - w0)
        best_c = min(best_c, time.process_time() - c0)
    n = len(Q)
    return n / max(best_w, 1e-12), n / max(best_c, 1e-12), np.asarray(out, dtype=bool)


def _batch_rows(n: int, nmax: int) -> int:
    """Configurations timed at batch size ``n``: at least 20 batches (up to 2000 rows) for small ``n``."""
    return min(nmax, max(n, min(20 * n, 2000)))


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Command-line options of ``gcsbridge bench collision``."""
    parser.add_argument("--n", type=int, nargs="+", default=[1, 100, 10000],
                        help="batch sizes (default 1 100 10000)")
    parser.add_argument("--fcl-n", type=int, default=2000, help="configurations through FclChecker (spheres)")
    parser.add_argument("--mesh-n", type=int, default=200, help="configurations through FclChecker (meshes)")
    parser.add_argument("--drake-n", type=int, default=10000, help="configurations through Drake's checker")
    parser.add_argument("--single-n", type=int, default=300, help="configurations for the N = 1 rate")
    parser.add_argument("--scenes", nargs="+", default=list(FAMILIES) + ["bimanual"], help="which scenes")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even if pydrake imports")
    parser.add_argument("--quick", action="store_true", help="small sizes (N <= 1000, 3 scenes)")
    parser.add_argument("--out", default="bench_results/collision", help="output folder (collision.json)")


def run(args) -> int:
    """Run the benchmark; print a table; write ``<out>/collision.json``. Returns 0."""
    from ..collision import SphereRobotChecker
    from ..collision.fcl_checker import FclChecker
    from ..robots import load_robot

    sizes = sorted(set(args.n))
    scenes = list(args.scenes)
    if args.quick:
        sizes = [n for n in sizes if n <= 1000] or [1, 100]
        scenes = [s for s in scenes if s in ("cage", "bookshelf_thin", "bimanual")]
        args.fcl_n, args.mesh_n, args.drake_n, args.single_n = 300, 50, 1000, 100
    try:
        if args.no_drake:
            raise ImportError
        import pydrake  # noqa: F401

        have_drake = True
    except ImportError:
        have_drake = False
    rng = np.random.default_rng(args.seed)
    rows = []
    robots = {}
    for scene in scenes:
        if scene == "bimanual":
            rname = "dual_iiwa14"
            obs, ignored = bimanual_world()
            model = "capsule"
        else:
            rname = "panda"
            obs, model = mbm_problem(scene)
            ignored = []
        robot = robots.setdefault(rname, load_robot(rname))
        ch = SphereRobotChecker(robot, obs, cylinder_model=model, ignored_obstacle_links=ignored)
        nmax = max(sizes + [args.fcl_n, args.drake_n])
        Q = robot.sample_uniform(nmax, rng=rng)
        ref = ch.are_free(Q)
        row = {"scene": scene, "robot": rname, "obstacles": len(obs), "free_fraction": float(ref.mean()),
               "sphere": {}}
        for n in sizes:
            if n == 1:
                Qs = Q[: args.single_n]
                w, c, _ = _rate(ch.is_free, Qs, args.repeats, per_config=True)
            else:
                w, c, _ = _rate(ch.are_free, Q[:_batch_rows(n, nmax)], args.repeats, batch=n)
            row["sphere"][str(n)] = {"wall": w, "cpu": c}
        nf = min(args.fcl_n, nmax)
        fcl = FclChecker(robot, obs, cylinder_model=model, ignored_obstacle_links=ignored)
        w, c, out = _rate(fcl.are_free, Q[:nf], 1)
        row["fcl_spheres"] = {"n": nf, "wall": w, "cpu": c, "agreement": float(np.mean(out == ref[:nf]))}
        if robot.mesh_urdf_path is not None and args.mesh_n > 0:
            nm = min(args.mesh_n, nmax)
            fm = FclChecker(robot, obs, geometry="meshes", cylinder_model=model,
                            ignored_obstacle_links=ignored)
            w, c, out = _rate(fm.are_free, Q[:nm], 1)
            row["fcl_meshes"] = {"n": nm, "wall": w, "cpu": c, "agreement": float(np.mean(out == ref[:nm]))}
        if have_drake:
            try:
                from pydrake.common import Parallelism

                from ..iris.drake_adapter import build_drake_checker

                # the same sphere model, base pose and filters
                dk = build_drake_checker(ch, edge_step_size=0.05)
                nd = min(args.drake_n, nmax)
                cfgs = list(Q[:nd])
                fn = lambda Qd: np.array(dk.CheckConfigsCollisionFree(list(Qd), Parallelism(False)))  # noqa: E731
                w, c, out = _rate(fn, cfgs, 1)
                row["drake"] = {"n": nd, "wall": w, "cpu": c, "agreement": float(np.mean(out == ref[:nd]))}
                w1, c1, _ = _rate(lambda q: dk.CheckConfigCollisionFree(q), Q[: args.single_n], args.repeats,
                                  per_config=True)
                row["drake"]["single"] = {"wall": w1, "cpu": c1}
                row["drake"]["batches"] = {}
                for n in sizes:  # Drake's batched call at our batch sizes (the same rows)
                    if 1 < n < nd:
                        w2, c2, _ = _rate(fn, cfgs[:_batch_rows(n, nd)], args.repeats, batch=n)
                        row["drake"]["batches"][str(n)] = {"wall": w2, "cpu": c2}
            except Exception as exc:  # report, do not fail the benchmark
                row["drake"] = {"error": f"{type(exc).__name__}: {exc}"}
        rows.append(row)
        _print_row(row, sizes)
    os.makedirs(args.out, exist_ok=True)
    path = os.path.join(args.out, "collision.json")
    with open(path, "w") as f:
        json.dump({"sizes": sizes, "rows": rows, "cpu_count": os.cpu_count(),
                   "loadavg": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}, f, indent=1)
    print(f"wrote {path}")
    return 0


def _print_row(row, sizes) -> None:
    big = str(max(n for n in sizes))
    s = row["sphere"]
    parts = [f"{row['scene']:17s} {row['robot']:11s} obst={row['obstacles']:2d} "
             f"free={row['free_fraction']:.2f}"]
    parts.append("spheres[" + " ".join(f"N={n}: {s[str(n)]['wall']:,.0f}/{s[str(n)]['cpu']:,.0f}"
                                       for n in sizes)
                 + "] (wall/cpu cfg/s)")
    ref = s[big]["cpu"]
    f = row["fcl_spheres"]
    parts.append(f"fcl-spheres {f['cpu']:,.0f} cpu/s (x{ref / f['cpu']:.0f} slower), agree "
                 f"{100 * f['agreement']:.2f}%")
    if "fcl_meshes" in row:
        m = row["fcl_meshes"]
        parts.append(f"fcl-meshes {m['cpu']:,.0f} cpu/s (x{ref / m['cpu']:.0f}), agree "
                     f"{100 * m['agreement']:.1f}%")
    if "drake" in row:
        d = row["drake"]
        if "error" in d:
            parts.append(f"drake: {d['error']}")
        else:
            bs = "".join(f", N={k} {v['cpu']:,.0f}/s" for k, v in d.get("batches", {}).items())
            parts.append(f"drake N={d['n']} {d['cpu']:,.0f} cpu/s (ours x{ref / d['cpu']:.1f}), "
                         f"N=1 {d['single']['cpu']:,.0f}/s{bs}, agree {100 * d['agreement']:.2f}%")
            parts.append("ours/drake (cpu) " + ", ".join(
                f"N={n}: x{s[str(n)]['cpu'] / dr:.2f}" for n in sizes
                for dr in [d['single']['cpu'] if n == 1
                           else d.get("batches", {}).get(str(n), {}).get("cpu", d['cpu'])]))
    print("\n    ".join(parts), flush=True)
