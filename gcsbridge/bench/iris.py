"""``gcsbridge bench iris``: IRIS-ZO regions on the MotionBenchMaker Panda problems, judged independently.

For every selected problem (Panda, 59-sphere model through :class:`~gcsbridge.collision.SphereRobotChecker`) a
region is grown inside the joint-limit box at the start, at the first goal and at ``--random-seeds`` random
collision-free configurations of that scene, with the same :class:`IrisZoOptions` (default: Drake's defaults)
for

* ``ours``: :func:`gcsbridge.iris.iris_zo` (QUIRKS fixed, rounded sampler; ``--drake-compat`` turns every
  compatibility flag on, Drake's single-chain sampler included);
* ``drake_np2`` (with ``--np2``): Drake's ``IrisNp2`` on the same checker;
* ``drake``: Drake's ``IrisZo`` on a ``SceneGraphCollisionChecker`` built from the same sphere model and
  obstacles (:func:`gcsbridge.iris.drake_adapter.build_drake_checker`), single-threaded by default, when
  pydrake imports.

Per region: wall and CPU seconds, faces, log-volume of the maximum-volume inscribed ellipsoid, Chebyshev
radius, and the region's **true collision fraction** estimated by :func:`collision_fraction` (never with
IRIS-ZO's own particles): exactly uniform points by rejection from the region's bounding box, or, when the box
is so much larger than the region that too few points are accepted within ``--rejection-draws``, the validated
sampler (rounded hit-and-run, :meth:`HPolyhedron.hit_and_run`, tested against rejection sampling in
``tests/test_sampling_uniformity.py``); the row's ``collision_method`` says which. Both generators' regions
are judged by our sphere checker (the two checkers agree exactly on the sphere model).

The summary gives the issue-12 region target: the fraction of regions whose collision fraction exceeds
``epsilon`` (must be at most ``delta``), the number above ``2 epsilon`` (must be 0), and our time per region
over Drake's on the same seeds in the same run. Rows go to ``<out>/iris.jsonl`` (``--resume`` skips the seeds
already there), the summary to ``<out>/iris_summary.json``; ``--time-budget`` stops starting new seeds after
that many seconds.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import time
import zlib

import numpy as np

__all__ = ["add_arguments", "run", "measure_region", "collision_fraction", "random_free_configurations"]

FAMILIES = ("bookshelf_small", "bookshelf_tall", "bookshelf_thin", "box", "cage", "table_pick",
            "table_under_pick")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Command-line options of ``gcsbridge bench iris``."""
    parser.add_argument("--families", nargs="+", default=list(FAMILIES), help="MBM families (default: all 7)")
    parser.add_argument("--problems", type=int, default=3, help="problems per family (the first N shipped)")
    parser.add_argument("--which", choices=["start", "goal", "both", "none"], default="both",
                        help="problem configurations to inflate at")
    parser.add_argument("--random-seeds", type=int, default=0,
                        help="also inflate at this many random collision-free configurations per problem")
    parser.add_argument("--num-particles", type=int, default=1000)
    parser.add_argument("--epsilon", type=float, default=0.01)
    parser.add_argument("--delta", type=float, default=0.05)
    parser.add_argument("--tau", type=float, default=0.5)
    parser.add_argument("--max-iterations", type=int, default=3)
    parser.add_argument("--mixing-steps", type=int, default=50)
    parser.add_argument("--sampler", default=None,
                        choices=["rounded", "independent_chains", "drake_single_chain"],
                        help="IRIS-ZO particle sampler (ours; default rounded, or drake_single_chain with "
                             "--drake-compat)")
    parser.add_argument("--seed-radius", type=float, default=0.01, help="starting ball radius (rad)")
    parser.add_argument("--drake-compat", action="store_true",
                        help="turn every drake_compat_* flag on (ours)")
    parser.add_argument("--mc-samples", type=int, default=4000,
                        help="uniform points per region (collision fraction)")
    parser.add_argument("--rejection-draws", type=int, default=4_000_000,
                        help="most bounding-box draws for rejection sampling before the validated sampler is "
                             "used")
    parser.add_argument("--mc-mixing", type=int, default=100,
                        help="hit-and-run steps per point when the validated (rounded) sampler is used")
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even if pydrake imports")
    parser.add_argument("--drake-threads", type=int, default=1, help="Drake's parallelism (default 1)")
    parser.add_argument("--np2", action="store_true",
                        help="also run Drake's IrisNp2 (SNOPT/IPOPT) on each seed")
    parser.add_argument("--seed", type=int, default=0, help="rng seed (ours) / random_seed source (Drake)")
    parser.add_argument("--quick", action="store_true",
                        help="cage, box, table_pick; 1 problem each; start + goal")
    parser.add_argument("--resume", action="store_true", help="keep <out>/iris.jsonl and skip the seeds done")
    parser.add_argument("--time-budget", type=float, default=None,
                        help="stop starting new seeds after this (s)")
    parser.add_argument("--out", default="bench_results/iris", help="output folder")


def collision_fraction(region, checker, *, num_samples: int, rng, max_draws: int = 4_000_000,
                       mixing_steps: int = 100) -> dict:
    """The fraction of ``region``'s volume in collision, from uniform points drawn independently of IRIS-ZO.

    Rejection sampling from the bounding box (exactly uniform) in chunks of 200,000 draws until
    ``num_samples`` points are accepted or ``max_draws`` draws are spent. If fewer were accepted, the
    validated sampler is used instead: ``num_samples`` independent chains of rounded hit-and-run
    (:meth:`HPolyhedron.hit_and_run`, ``rounding="mve"``, ``mixing_steps`` steps). Standard error
    ``sqrt(p (1 - p) / N)`` (independent points).

    Returns
    -------
    dict
        ``collision_fraction``, ``collision_stderr``, ``collision_samples``, ``collision_method``
        (``"rejection_bbox"`` or ``"hit_and_run_rounded"``) and ``rejection_acceptance``.
    """
    gen = np.random.default_rng(rng)
    lo, hi = region.bounding_box()
    got, count, draws = [], 0, 0
    while count < num_samples and draws < max_draws:
        k = min(200_000, max_draws - draws)
        X = lo + (hi - lo) * gen.random((k, lo.shape[0]))
        X = X[region.contains(X, tol=0.0)]
        got.append(X)
        count += X.shape[0]
        draws += k
    acceptance = count / max(draws, 1)
    if count >= num_samples:
        S = np.vstack(got)[:num_samples]
        method = "rejection_bbox"
    else:
        S = region.hit_and_run(num_samples, rng=gen, mixing_steps=mixing_steps, rounding="mve")
        method = "hit_and_run_rounded"
    p = float(np.mean(~np.asarray(checker.are_free(S), dtype=bool)))
    return {"collision_fraction": p, "collision_stderr": math.sqrt(p * (1 - p) / S.shape[0]),
            "collision_samples": int(S.shape[0]), "collision_method": method,
            "rejection_acceptance": float(acceptance)}


def measure_region(region, checker, *, mc_samples: int, rng, mc_mixing: int = 100,
                   max_draws: int = 4_000_000) -> dict:
    """Faces, MVE log-volume, Chebyshev radius and the collision fraction (:func:`collision_fraction`)."""
    row: dict = {"faces": int(region.num_faces)}
    try:
        E = region.max_volume_inscribed_ellipsoid()
        row["log_volume"] = float(E.log_volume())
    except Exception as exc:  # noqa: BLE001 - a degenerate region is a result, not a crash
        row["log_volume"] = float("nan")
        row["mve_error"] = str(exc)
    row["chebyshev_radius"] = float(region.chebyshev_center()[1])
    row.update(collision_fraction(region, checker, num_samples=mc_samples, rng=rng, max_draws=max_draws,
                                  mixing_steps=mc_mixing))
    return row


def random_free_configurations(checker, k: int, rng, max_tries: int = 100) -> np.ndarray:
    """``k`` uniformly random collision-free configurations in the checker's joint limits (rejection)."""
    gen = np.random.default_rng(rng)
    lo, hi = np.asarray(checker.lower, float), np.asarray(checker.upper, float)
    out = np.empty((0, lo.shape[0]))
    for _ in range(max_tries):
        if out.shape[0] >= k:
            break
        Q = lo + (hi - lo) * gen.random((max(64, 4 * k), lo.shape[0]))
        out = np.vstack([out, Q[np.asarray(checker.are_free(Q), dtype=bool)]])
    return out[:k]


def _median(xs):
    xs = [x for x in xs if x is not None and np.isfinite(x)]
    return float(np.median(xs)) if xs else float("nan")


def _key(row: dict) -> tuple:
    return (row["scene"], row["seed_kind"], int(row.get("seed_index", 0)), row["generator"])


def _stable_seed(*parts) -> int:
    return int(np.random.SeedSequence([zlib.crc32(str(p).encode()) for p in parts]).generate_state(1)[0])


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
        max_iterations=args.max_iterations, mixing_steps=args.mixing_steps,
        starting_ellipsoid_radius=args.seed_radius,
    )
    if getattr(args, "sampler", None):
        kw["sampler"] = args.sampler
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
    if getattr(args, "resume", False) and os.path.exists(rows_path):
        with open(rows_path) as fh:
            rows = [json.loads(line) for line in fh if line.strip()]
    done = {_key(r) for r in rows}
    mc = dict(mc_samples=args.mc_samples, mc_mixing=args.mc_mixing,
              max_draws=getattr(args, "rejection_draws", 4_000_000))
    budget = getattr(args, "time_budget", None)
    t_run = time.perf_counter()
    stopped = False
    with open(rows_path, "a" if rows else "w") as fh:

        def emit(row: dict) -> None:
            rows.append(row)
            fh.write(json.dumps(row) + "\n")
            fh.flush()
            print(_fmt(row), flush=True)

        for fam in families:
            if stopped:
                break
            problems = load_mbm_problems(fam)[:n_problems]
            for scene in problems:
                if stopped:
                    break
                checker = scene.checker
                domain = HPolyhedron.from_box(checker.lower, checker.upper)
                seeds = []
                if which in ("start", "both"):
                    seeds.append(("start", 0, np.asarray(scene.start, float)))
                if which in ("goal", "both"):
                    seeds.append(("goal", 0, np.asarray(scene.goals[0], float)))
                n_rand = int(getattr(args, "random_seeds", 0) or 0)
                if n_rand > 0:
                    Qr = random_free_configurations(checker, n_rand,
                                                    _stable_seed(args.seed, scene.name, "random"))
                    seeds += [("random", j, q) for j, q in enumerate(Qr)]
                drake_runs = None
                for kind, idx, q in seeds:
                    gens = ["ours"] + (["drake"] if use_drake else []) + (
                        ["drake_np2"] if use_drake and getattr(args, "np2", False) else [])
                    if all((scene.name, kind, idx, g) in done for g in gens):
                        continue
                    if budget is not None and time.perf_counter() - t_run > budget:
                        print(f"time budget of {budget:.0f} s spent; stopping (rerun with --resume to go on)")
                        stopped = True
                        break
                    if use_drake and drake_runs is None:
                        from ..iris.drake_adapter import DrakeInflator

                        dinf = DrakeInflator("iris_zo", checker, options=options,
                                             parallelism=args.drake_threads, edge_step_size=0.05)
                        drake_runs = [("drake", dinf)]
                        if getattr(args, "np2", False):
                            drake_runs.append(("drake_np2", DrakeInflator(
                                "iris_np2", checker, drake_checker=dinf.drake_checker, options=options,
                                parallelism=args.drake_threads)))
                    rs = _stable_seed(args.seed, scene.name, kind, idx, "ours")
                    rd = _stable_seed(args.seed, scene.name, kind, idx, "drake")
                    rm = _stable_seed(args.seed, scene.name, kind, idx, "mc")
                    base = {"family": fam, "scene": scene.name, "seed_kind": kind, "seed_index": idx,
                            "q": [float(v) for v in q]}
                    if not checker.is_free(q):
                        emit({**base, "generator": "ours", "error": "seed in collision"})
                        continue
                    if (scene.name, kind, idx, "ours") not in done:
                        t0, c0 = time.perf_counter(), time.process_time()
                        res = iris_zo(q, domain, checker, options=options, rng=rs)
                        sec, cpu = time.perf_counter() - t0, time.process_time() - c0
                        tm = res.certificate.timings
                        emit({**base, "generator": "ours", "seconds": sec, "cpu_seconds": cpu,
                              "status": res.status.value, "certified": res.certified,
                              "num_checks": res.num_checks, "rounds": len(res.certificate.rounds),
                              "contains_seed": bool(res.region.contains(q, tol=1e-8)),
                              "sampling_seconds": tm.sampling, "rounding_seconds": tm.rounding,
                              **measure_region(res.region, checker, rng=rm, **mc)})
                    for gen, dinf in drake_runs or []:
                        if (scene.name, kind, idx, gen) in done:
                            continue
                        try:
                            c0 = time.process_time()
                            out = dinf.inflate(q, domain, rng=rd)
                            cpu = time.process_time() - c0
                            row = {**base, "generator": gen, "seconds": out.seconds, "cpu_seconds": cpu,
                                   "contains_seed": bool(out.region.contains(q, tol=1e-8)),
                                   **measure_region(out.region, checker, rng=rm, **mc)}
                        except Exception as exc:  # noqa: BLE001 - record Drake's failure and go on
                            row = {**base, "generator": gen, "error": f"{type(exc).__name__}: {exc}"}
                        emit(row)
    summary = _summary(rows, options)
    summary["stopped_by_time_budget"] = stopped
    with open(os.path.join(args.out, "iris_summary.json"), "w") as fh:
        json.dump(summary, fh, indent=2, sort_keys=True)
    _print_summary(summary)
    return 0


def _fmt(row: dict) -> str:
    name = f"{row['scene']:26s} {row['seed_kind']:6s}{row.get('seed_index', 0):2d}"
    if "error" in row:
        return f"{name} {row['generator']:9s} ERROR {row['error']}"
    return (f"{name} {row['generator']:9s} {row['seconds']:7.2f} s (cpu "
            f"{row.get('cpu_seconds', float('nan')):6.2f}) faces {row['faces']:4d} logvol "
            f"{row['log_volume']:8.2f} cheb {row['chebyshev_radius']:.3f} col "
            f"{row['collision_fraction']:.4f}±{row['collision_stderr']:.4f} ({row['collision_method']}) "
            f"seed_in {row['contains_seed']}")


def _summary(rows: list[dict], options) -> dict:
    eps, delta = options.epsilon, options.delta
    out: dict = {"options": {k: v for k, v in dataclasses.asdict(options).items()
                             if isinstance(v, (int, float, bool, str))}}
    for gen in ("ours", "drake", "drake_np2"):
        rs = [r for r in rows if r.get("generator") == gen and "error" not in r]
        if not rs:
            continue
        entry = {"regions": len(rs),
                 "errors": sum(1 for r in rows if r.get("generator") == gen and "error" in r)}
        for kind in ("all", "start", "goal", "random"):
            sel = [r for r in rs if kind == "all" or r["seed_kind"] == kind]
            if not sel:
                continue
            col = np.array([r["collision_fraction"] for r in sel])
            se = np.array([r.get("collision_stderr", 0.0) for r in sel])
            entry[kind] = {
                "regions": len(sel),
                "median_seconds": _median([r["seconds"] for r in sel]),
                "median_cpu_seconds": _median([r.get("cpu_seconds") for r in sel]),
                "median_faces": _median([r["faces"] for r in sel]),
                "median_log_volume": _median([r["log_volume"] for r in sel]),
                "max_collision_fraction": float(col.max()),
                "frac_regions_over_epsilon": float(np.mean(col > eps)),
                "frac_regions_significantly_over_epsilon": float(np.mean(col - 2 * se > eps)),
                "regions_over_2_epsilon": int(np.sum(col > 2 * eps)),
                "frac_contains_seed": float(np.mean([r["contains_seed"] for r in sel])),
                "frac_rejection_sampled": float(np.mean([r.get("collision_method") == "rejection_bbox"
                                                         for r in sel])),
            }
        entry["target_over_epsilon_at_most_delta"] = bool(entry["all"]["frac_regions_over_epsilon"] <= delta)
        entry["target_none_over_2_epsilon"] = bool(entry["all"]["regions_over_2_epsilon"] == 0)
        out[gen] = entry
    # paired timing: our time / Drake's on the same seeds in the same run
    by = {}
    for r in rows:
        if "error" not in r and r.get("generator") in ("ours", "drake"):
            by.setdefault((r["scene"], r["seed_kind"], int(r.get("seed_index", 0))), {})[r["generator"]] = r
    pairs = [v for v in by.values() if "ours" in v and "drake" in v]
    if pairs:
        wall = np.array([v["ours"]["seconds"] / v["drake"]["seconds"] for v in pairs])
        cpu = [v["ours"].get("cpu_seconds", np.nan) / v["drake"].get("cpu_seconds", np.nan) for v in pairs]
        out["paired_ours_over_drake"] = {
            "pairs": len(pairs),
            "median_wall_ratio": float(np.median(wall)),
            "max_wall_ratio": float(wall.max()),
            "total_wall_ratio": float(sum(v["ours"]["seconds"] for v in pairs)
                                      / sum(v["drake"]["seconds"] for v in pairs)),
            "median_cpu_ratio": _median(cpu),
            "total_cpu_ratio": float(sum(v["ours"].get("cpu_seconds", np.nan) for v in pairs)
                                     / sum(v["drake"].get("cpu_seconds", np.nan) for v in pairs)),
            "frac_ours_faster_wall": float(np.mean(wall < 1.0)),
        }
    return out


def _print_summary(summary: dict) -> None:
    print("\nper region (medians; collision fraction by rejection sampling or the validated sampler, our "
          "sphere checker)")
    print(f"{'generator':9s} {'seeds':6s} {'n':>3s} {'sec':>7s} {'cpu':>7s} {'faces':>6s} {'logvol':>8s} "
          f"{'max col':>8s} {'>eps':>5s} {'>2eps':>5s} {'seed in':>7s}")
    for gen in ("ours", "drake", "drake_np2"):
        if gen not in summary:
            continue
        for kind in ("all", "start", "goal", "random"):
            e = summary[gen].get(kind)
            if e is None:
                continue
            print(f"{gen:9s} {kind:6s} {e['regions']:3d} {e['median_seconds']:7.2f} "
                  f"{e['median_cpu_seconds']:7.2f} {e['median_faces']:6.0f} {e['median_log_volume']:8.2f} "
                  f"{e['max_collision_fraction']:8.4f} {e['frac_regions_over_epsilon']:5.2f} "
                  f"{e['regions_over_2_epsilon']:5d} {e['frac_contains_seed']:7.2f}")
    p = summary.get("paired_ours_over_drake")
    if p:
        print(f"\nours / Drake on the same {p['pairs']} seeds: wall median {p['median_wall_ratio']:.2f}x "
              f"(total {p['total_wall_ratio']:.2f}x, max {p['max_wall_ratio']:.2f}x), CPU median "
              f"{p['median_cpu_ratio']:.2f}x (total {p['total_cpu_ratio']:.2f}x)")
