"""``gcsbridge bench iris``: IRIS-ZO regions at the starts and goals of the MotionBenchMaker sample problems.

For every selected problem (Panda, 59-sphere model through :class:`~gcsbridge.collision.SphereRobotChecker`) a region
is grown at the start and at the first goal inside the joint-limit box, with the same :class:`IrisZoOptions` for

* ``ours``: :func:`gcsbridge.iris.iris_zo` (QUIRKS fixed; ``--drake-compat`` turns every compatibility flag on);
* ``drake_np2`` (with ``--np2``): Drake's ``IrisNp2`` on the same checker;
* ``drake``: Drake's ``IrisZo`` on a ``SceneGraphCollisionChecker`` built from the same sphere model and obstacles
  (:func:`gcsbridge.iris.drake_adapter.build_drake_checker`), single-threaded by default, when pydrake imports.

Per region: seconds, faces, log-volume of the maximum-volume inscribed ellipsoid, Chebyshev radius, and a Monte Carlo
collision fraction from ``--mc-samples`` hit-and-run samples (rng independent of the algorithm's, ``--mc-mixing``
= 250 steps per sample, five times IRIS-ZO's default)
checked with our sphere checker (both generators are judged by the same checker; the two agree exactly on the
sphere model). Rows go to ``<out>/iris.jsonl``; a summary table (medians) is printed and written to
``<out>/iris_summary.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

import numpy as np

__all__ = ["add_arguments", "run", "measure_region"]

FAMILIES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick", "table_under_pick")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Command-line options of ``gcsbridge bench iris``."""
    parser.add_argument("--families", nargs="+", default=list(FAMILIES), help="MBM families (default: all 7)")
    parser.add_argument("--problems", type=int, default=3, help="problems per family (the first N shipped)")
    parser.add_argument("--which", choices=["start", "goal", "both"], default="both", help="seeds to inflate")
    parser.add_argument("--num-particles", type=int, default=1000)
    parser.add_argument("--epsilon", type=float, default=0.01)
    parser.add_argument("--delta", type=float, default=0.05)
    parser.add_argument("--tau", type=float, default=0.5)
    parser.add_argument("--max-iterations", type=int, default=3)
    parser.add_argument("--mixing-steps", type=int, default=50)
    parser.add_argument("--seed-radius", type=float, default=0.01, help="starting ball radius (rad)")
    parser.add_argument("--drake-compat", action="store_true", help="turn every drake_compat_* flag on (ours)")
    parser.add_argument("--mc-samples", type=int, default=4000, help="Monte Carlo samples per region")
    parser.add_argument("--mc-mixing", type=int, default=250,
                        help="hit-and-run steps per Monte Carlo sample (5x IRIS-ZO's default, for an independent check)")
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even if pydrake imports")
    parser.add_argument("--drake-threads", type=int, default=1, help="Drake's parallelism (default 1)")
    parser.add_argument("--np2", action="store_true", help="also run Drake's IrisNp2 (SNOPT/IPOPT) on each seed")
    parser.add_argument("--seed", type=int, default=0, help="rng seed (ours) / random_seed source (Drake)")
    parser.add_argument("--quick", action="store_true", help="cage, box, table_pick; 1 problem each; start + goal")
    parser.add_argument("--out", default="bench_results/iris", help="output folder")


def measure_region(region, checker, *, mc_samples: int, rng, mc_mixing: int = 250) -> dict:
    """Faces, MVE log-volume, Chebyshev radius and Monte Carlo collision fraction of ``region``."""
    from ..iris.iris_zo import hit_and_run_samples

    row: dict = {"faces": int(region.num_faces)}
    try:
        E = region.max_volume_inscribed_ellipsoid()
        row["log_volume"] = float(E.log_volume())
    except Exception as exc:  # noqa: BLE001 - a degenerate region is a result, not a crash
        row["log_volume"] = float("nan")
        row["mve_error"] = str(exc)
    row["chebyshev_radius"] = float(region.chebyshev_center()[1])
    S = hit_and_run_samples(region, mc_samples, rng=np.random.default_rng(rng), mixing_steps=mc_mixing)
    row["collision_fraction"] = float(np.mean(~checker.are_free(S)))
    return row


def _median(xs):
    xs = [x for x in xs if x is not None and np.isfinite(x)]
    return float(np.median(xs)) if xs else float("nan")


def run(args) -> int:
    """Run the benchmark; print the table; write ``<out>/iris.jsonl`` and ``<out>/iris_summary.json``."""
    from ..iris import IrisZoOptions, iris_zo
    from ..scenes.mbm import load_mbm_problems
    from ..sets import HPolyhedron

    families, n_problems, which = list(args.families), int(args.problems), args.which
    if args.quick:
        families, n_problems, which = ["cage", "box", "table_pick"], 1, "both"
    kw = dict(
        num_particles=args.num_particles, epsilon=args.epsilon, delta=args.delta, tau=args.tau,
        max_iterations=args.max_iterations, mixing_steps=args.mixing_steps, starting_ellipsoid_radius=args.seed_radius,
    )
    options = IrisZoOptions.drake_compatible(**kw) if args.drake_compat else IrisZoOptions(**kw)
    use_drake = not args.no_drake
    if use_drake:
        try:
            import pydrake  # noqa: F401
        except ImportError:
            use_drake = False
    os.makedirs(args.out, exist_ok=True)
    rows_path = os.path.join(args.out, "iris.jsonl")
    rows: list[dict] = []
    master = np.random.default_rng(args.seed)
    with open(rows_path, "w") as fh:
        for fam in families:
            problems = load_mbm_problems(fam)[:n_problems]
            for scene in problems:
                checker = scene.checker
                domain = HPolyhedron.from_box(checker.lower, checker.upper)
                drake_runs = []
                if use_drake:
                    from ..iris.drake_adapter import DrakeInflator

                    dinf = DrakeInflator("iris_zo", checker, options=options, parallelism=args.drake_threads,
                                         edge_step_size=0.05)
                    drake_runs.append(("drake", dinf))
                    if getattr(args, "np2", False):
                        np2 = DrakeInflator("iris_np2", checker, drake_checker=dinf.drake_checker, options=options,
                                            parallelism=args.drake_threads)
                        drake_runs.append(("drake_np2", np2))
                seeds = []
                if which in ("start", "both"):
                    seeds.append(("start", np.asarray(scene.start, float)))
                if which in ("goal", "both"):
                    seeds.append(("goal", np.asarray(scene.goals[0], float)))
                for kind, q in seeds:
                    rs, rd, rm = (int(x) for x in master.integers(0, 2**31 - 1, 3))
                    base = {"family": fam, "scene": scene.name, "seed_kind": kind}
                    if not checker.is_free(q):
                        row = {**base, "generator": "ours", "error": "seed in collision"}
                        rows.append(row)
                        fh.write(json.dumps(row) + "\n")
                        continue
                    t0 = time.perf_counter()
                    res = iris_zo(q, domain, checker, options=options, rng=rs)
                    sec = time.perf_counter() - t0
                    row = {**base, "generator": "ours", "seconds": sec, "status": res.status.value,
                           "certified": res.certified, "num_checks": res.num_checks,
                           "contains_seed": bool(res.region.contains(q, tol=1e-8)),
                           "sampling_seconds": res.certificate.timings.sampling,
                           **measure_region(res.region, checker, mc_samples=args.mc_samples, rng=rm,
                                            mc_mixing=args.mc_mixing)}
                    rows.append(row)
                    fh.write(json.dumps(row) + "\n")
                    fh.flush()
                    print(_fmt(row), flush=True)
                    for gen, dinf in drake_runs:
                        try:
                            out = dinf.inflate(q, domain, rng=rd)
                            row = {**base, "generator": gen, "seconds": out.seconds,
                                   "contains_seed": bool(out.region.contains(q, tol=1e-8)),
                                   **measure_region(out.region, checker, mc_samples=args.mc_samples, rng=rm,
                                                    mc_mixing=args.mc_mixing)}
                        except Exception as exc:  # noqa: BLE001 - record Drake's failure and go on
                            row = {**base, "generator": gen, "error": f"{type(exc).__name__}: {exc}"}
                        rows.append(row)
                        fh.write(json.dumps(row) + "\n")
                        fh.flush()
                        print(_fmt(row), flush=True)
    summary = _summary(rows, options)
    with open(os.path.join(args.out, "iris_summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2, sort_keys=True)
    _print_summary(summary)
    return 0


def _fmt(row: dict) -> str:
    if "error" in row:
        return f"{row['scene']:32s} {row['seed_kind']:5s} {row['generator']:9s} ERROR {row['error']}"
    return (f"{row['scene']:32s} {row['seed_kind']:5s} {row['generator']:9s} {row['seconds']:7.2f} s "
            f"faces {row['faces']:4d} logvol {row['log_volume']:8.2f} cheb {row['chebyshev_radius']:.3f} "
            f"col {row['collision_fraction']:.4f} seed_in {row['contains_seed']}")


def _summary(rows: list[dict], options) -> dict:
    out: dict = {"options": {k: v for k, v in dataclasses.asdict(options).items()
                             if isinstance(v, (int, float, bool, str))}}
    for gen in ("ours", "drake", "drake_np2"):
        rs = [r for r in rows if r.get("generator") == gen and "error" not in r]
        if not rs:
            continue
        entry = {"regions": len(rs), "errors": sum(1 for r in rows if r.get("generator") == gen and "error" in r)}
        for kind in ("all", "start", "goal"):
            sel = [r for r in rs if kind == "all" or r["seed_kind"] == kind]
            if not sel:
                continue
            entry[kind] = {
                "median_seconds": _median([r["seconds"] for r in sel]),
                "median_faces": _median([r["faces"] for r in sel]),
                "median_log_volume": _median([r["log_volume"] for r in sel]),
                "max_collision_fraction": float(max(r["collision_fraction"] for r in sel)),
                "frac_regions_over_epsilon": float(np.mean([r["collision_fraction"] > options.epsilon for r in sel])),
                "frac_contains_seed": float(np.mean([r["contains_seed"] for r in sel])),
            }
        out[gen] = entry
    return out


def _print_summary(summary: dict) -> None:
    print("\nmedians per region (MVE log-volume; Monte Carlo collision fraction with our sphere checker)")
    print(f"{'generator':9s} {'seeds':6s} {'n':>3s} {'sec':>8s} {'faces':>6s} {'logvol':>8s} {'max col':>8s} "
          f"{'>eps':>5s} {'seed in':>7s}")
    for gen in ("ours", "drake", "drake_np2"):
        if gen not in summary:
            continue
        for kind in ("all", "start", "goal"):
            e = summary[gen].get(kind)
            if e is None:
                continue
            n = summary[gen]["regions"] if kind == "all" else ""
            print(f"{gen:9s} {kind:6s} {n!s:>3s} {e['median_seconds']:8.2f} {e['median_faces']:6.0f} "
                  f"{e['median_log_volume']:8.2f} {e['max_collision_fraction']:8.4f} "
                  f"{e['frac_regions_over_epsilon']:5.2f} {e['frac_contains_seed']:7.2f}")
