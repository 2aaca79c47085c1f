"""The ``gcsbridge`` command: ``gcsbridge demo [...]`` and ``gcsbridge bench NAME [...]``.

Each benchmark lives in its own module ``gcsbridge.bench.<name>`` (dashes become underscores) that defines
``add_arguments(parser)`` and ``run(args) -> int``; the demo lives in :mod:`gcsbridge.demo` with the same two
functions. Modules are imported only when their command runs, so ``gcsbridge --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

BENCHMARKS = {
    "overlap": "region-graph construction: LP overlap tests, pruning, vs Drake's ComputePairwiseIntersections",
    "collision": "configurations checked per second: sphere model, FCL, Drake's SceneGraphCollisionChecker",
    "iris": "IRIS-ZO regions at MotionBenchMaker starts and goals, vs Drake's IrisZo",
    "rrtc": "RRT-Connect start-to-goal on MotionBenchMaker problems, vs OMPL's RRTConnect",
    "gcs": "GCS trajectory optimization build and solve time, vs Drake's GcsTrajectoryOptimization",
    "bridging": "Table II: GCS-Bridging strategies on randomized single-arm scenes",
    "iris-compat": "Table I: GCS-Bridging with different region generators on the bimanual iiwa scene",
    "toys": "configurations checked per second by the exact toy checkers, vs Drake's SceneGraphCollisionChecker",
}


def _load(module: str):
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name == module:
            return None
        raise


def _run_module(module_name: str, prog: str, description: str, argv: list[str]) -> int:
    module = _load(module_name)
    if module is None:
        print(f"{prog}: not available in this version of gcsbridge", file=sys.stderr)
        return 2
    parser = argparse.ArgumentParser(prog=prog, description=description)
    module.add_arguments(parser)
    args = parser.parse_args(argv)
    return int(module.run(args) or 0)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gcsbridge`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    top = argparse.ArgumentParser(
        prog="gcsbridge",
        description="GCS-Bridging: repair disconnected maps of convex regions for GCS motion planning.",
        epilog="benchmarks: " + "; ".join(f"{k} ({v})" for k, v in BENCHMARKS.items()),
    )
    top.add_argument("command", choices=["demo", "bench"], help="what to run")
    top.add_argument("rest", nargs=argparse.REMAINDER, help="arguments of the command")
    if not argv or argv[0] in ("-h", "--help"):
        top.print_help()
        return 0 if argv else 2
    ns = top.parse_args(argv[:1])
    rest = argv[1:]
    if ns.command == "demo":
        return _run_module("gcsbridge.demo", "gcsbridge demo", "Run the main demo and write its figures.", rest)
    if not rest or rest[0] in ("-h", "--help"):
        print("usage: gcsbridge bench NAME [options]\n\nNAME is one of:")
        for k, v in BENCHMARKS.items():
            print(f"  {k:12s} {v}")
        return 0 if rest else 2
    name = rest[0]
    if name not in BENCHMARKS:
        print(f"gcsbridge bench: unknown benchmark {name!r}; choose from {', '.join(BENCHMARKS)}", file=sys.stderr)
        return 2
    return _run_module(
        "gcsbridge.bench." + name.replace("-", "_"), f"gcsbridge bench {name}", BENCHMARKS[name], rest[1:]
    )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
