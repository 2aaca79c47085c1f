"""``gcsbridge bench toys``: configurations checked per second by the exact toy checkers, vs Drake.

For each toy scene (cross, maze, 3-D narrow passage, two rooms, planar arm) the same uniformly sampled
configurations go through the scene's :class:`~gcsbridge.collision.toys.PointWorld` / ``PlanarArm`` and, for
the point worlds and when ``pydrake`` imports, through Drake's ``SceneGraphCollisionChecker`` on the same
geometry (:func:`gcsbridge.iris.drake_adapter.build_drake_checker`, single-threaded). Rates are configurations
per second of process CPU time (fair on a shared machine); ``agree`` is the fraction of configurations on
which Drake gives the same answer. The table is printed and written to ``--out/toys.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

__all__ = ["add_arguments", "run"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``gcsbridge bench toys``."""
    parser.add_argument("--n", type=int, default=100_000, help="configurations per scene (default 100000)")
    parser.add_argument("--quick", action="store_true", help="n = 5000")
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even when installed")
    parser.add_argument("--seed", type=int, default=0, help="rng seed of the sampled configurations")
    parser.add_argument("--out", default=None, help="folder for toys.json (default: print only)")


def _rate(fn, n: int) -> tuple[float, np.ndarray]:
    t = time.process_time()
    out = fn()
    dt = max(time.process_time() - t, 1e-9)
    return n / dt, out


def run(args: argparse.Namespace) -> int:
    """Run the benchmark; returns 0."""
    from ..scenes.toys import cross_cspace, maze_2d, narrow_passage_3d, planar_arm_scene, two_rooms_2d

    n = 5000 if args.quick else int(args.n)
    rng = np.random.default_rng(args.seed)
    drake_ok = False
    if not args.no_drake:
        from ..iris.drake_adapter import build_drake_checker, drake_available

        drake_ok = drake_available()
    scenes = [cross_cspace(), maze_2d(0, rows=6, cols=6), narrow_passage_3d(rng=1, robot_radius=0.05),
              two_rooms_2d(0), planar_arm_scene(3)]
    rows = []
    for scene in scenes:
        checker = scene.checker
        Q = rng.uniform(checker.lower, checker.upper, size=(n, checker.dim))
        ours, free = _rate(lambda: checker.are_free(Q), n)
        row = {"scene": scene.name, "dim": checker.dim, "obstacles": len(checker.obstacles), "n": n,
               "gcsbridge_per_s": ours, "free_fraction": float(free.mean()), "drake_per_s": None,
               "agree": None}
        if drake_ok and type(checker).__name__ == "PointWorld":
            dchecker = build_drake_checker(checker)
            theirs, dfree = _rate(
                lambda: np.array(dchecker.CheckConfigsCollisionFree(list(Q), parallelize=False), dtype=bool),
                n,
            )
            row.update(drake_per_s=theirs, agree=float(np.mean(dfree == free)))
        rows.append(row)
    print(f"{'scene':28s} {'dim':>3s} {'obst':>4s} {'gcsbridge/s':>12s} {'drake/s':>10s} {'ratio':>7s} "
          f"{'agree':>8s}")
    for r in rows:
        d = r["drake_per_s"]
        drake = "-" if d is None else f"{d:.0f}"
        ratio = "-" if d is None else f"{r['gcsbridge_per_s'] / d:.1f}"
        agree = "-" if r["agree"] is None else f"{r['agree']:.5f}"
        print(f"{r['scene']:28s} {r['dim']:3d} {r['obstacles']:4d} {r['gcsbridge_per_s']:12.0f} {drake:>10s} "
              f"{ratio:>7s} {agree:>8s}")
    if args.out:
        os.makedirs(args.out, exist_ok=True)
        with open(os.path.join(args.out, "toys.json"), "w", encoding="utf-8") as fh:
            json.dump({"benchmark": "toys", "cpu_rates": True, "rows": rows}, fh, indent=1)
    return 0
