"""The ``gcsbridge`` command: ``gcsbridge demo [...]`` and ``gcsbridge bench NAME [...]``.

Each benchmark lives in its own module ``gcsbridge.bench.<name>`` (dashes become underscores) that defines
``add_arguments(parser)`` and ``run(args) -> int``; the demo lives in :mod:`gcsbridge.demo` with the same two
functions. Modules are imported only when their command runs, so ``gcsbridge --help`` stays fast.

Every command's arguments are checked before any work starts (:func:`validate_args`): output folders must be
creatable and writable (``--out /proc/x`` or ``--out README.md``, an existing file, are refused), budgets
positive, ``--jobs`` at least 1, counts non-negative. A bad argument ends the command with exit status 2 and
one line ``gcsbridge <cmd>: argument --name: ...`` on stderr, without a traceback; so do the typed user errors
(:class:`~gcsbridge.errors.InvalidInputError`, :class:`~gcsbridge.errors.FileFormatError`) raised later.
Ctrl-C exits with status 130. Help texts show every default.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import sys
import tempfile
from pathlib import Path
from typing import Any

__all__ = ["BENCHMARKS", "main", "validate_args", "ArgumentCheckError", "check_output_folder"]

BENCHMARKS = {
    "overlap": "region-graph construction: LP overlap tests, pruning, vs Drake's "
               "ComputePairwiseIntersections",
    "collision": "configurations checked per second: sphere model, FCL, Drake's SceneGraphCollisionChecker",
    "iris": "IRIS-ZO regions at MotionBenchMaker starts and goals, vs Drake's IrisZo",
    "rrtc": "RRT-Connect start-to-goal on MotionBenchMaker problems, vs OMPL's RRTConnect",
    "gcs": "GCS trajectory optimization build and solve time, vs Drake's GcsTrajectoryOptimization",
    "bridging": "Table II: GCS-Bridging strategies on randomized single- and dual-arm scenes",
    "iris-compat": "Table I: GCS-Bridging with different region generators on the bimanual iiwa scene",
    "toys": "configurations checked per second by the exact toy checkers, vs Drake's "
            "SceneGraphCollisionChecker",
    "safety": "plan() end to end; every returned trajectory re-checked (spheres at 1/64 rad, FCL meshes): "
              "repair",
    "summarize": "re-summarize Table II results files (results.jsonl) beside the paper's numbers, no rerun",
}

# Checks by argument name (argparse ``dest``), applied to whichever command defines the argument:
# ("gt", x): > x; ("ge", x): >= x; ("open01",): in (0, 1). A list value (nargs) is checked element by element.
_CHECKS: dict[str, tuple] = {
    "jobs": ("ge", 1), "trials": ("ge", 1), "repeats": ("ge", 1), "problems": ("ge", 1),
    "max_iterations": ("ge", 1), "batch_size": ("ge", 1), "num_random_seeds": ("ge", 0),
    "generated": ("ge", 0),
    "num_particles": ("ge", 1), "mixing_steps": ("ge", 1), "mc_samples": ("ge", 1), "mc_mixing": ("ge", 1),
    "drake_threads": ("ge", 1), "n": ("ge", 1), "fcl_n": ("ge", 0), "mesh_n": ("ge", 0), "drake_n": ("ge", 0),
    "single_n": ("ge", 0), "dim": ("ge", 1), "faces": ("ge", 1), "regions": ("ge", 1),
    "baseline_max": ("ge", 0), "rank_pairs": ("ge", 1), "connect_chunk": ("ge", 1), "seed": ("ge", 0),
    "max_time": ("gt", 0), "max_seconds": ("gt", 0), "time_budget": ("gt", 0), "range": ("gt", 0),
    "resolution": ("gt", 0), "seed_radius": ("gt", 0), "spread": ("gt", 0), "rank_spread": ("gt", 0),
    "epsilon": ("open01",), "delta": ("open01",), "tau": ("open01",),
}


class ArgumentCheckError(Exception):
    """A command-line argument failed its check (the message names the argument)."""


def _load(module: str):
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name == module:
            return None
        raise


class _HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``ArgumentDefaultsHelpFormatter`` that also shows the default of arguments without a help text."""

    def _get_help_string(self, action: argparse.Action) -> str:
        help_text = action.help or ""
        if "%(default)" in help_text or action.default is argparse.SUPPRESS or action.option_strings == []:
            return help_text
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            return help_text
        return (help_text + " " if help_text else "") + "(default: %(default)s)"


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line ``prog: argument --x: ... (see --help)``, exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        print(f"{self.prog}: {message} (see {self.prog} --help)", file=sys.stderr)
        raise SystemExit(2)


def _option_name(parser: argparse.ArgumentParser, dest: str) -> str:
    for a in parser._actions:
        if a.dest == dest and a.option_strings:
            return max(a.option_strings, key=len)
    return dest


def check_output_folder(path: Any) -> Path:
    """Make sure ``path`` is (or can be made) a writable folder, and create it; :class:`ArgumentCheckError`.

    A file (``README.md``), a path under a file, or a folder where nothing can be written (``/proc/x``) is
    refused. The check creates the folder (as the command would) and writes and removes one probe file in it.
    """
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ArgumentCheckError(f"{str(p)!r} is an existing file, not a folder")
    for parent in p.parents:
        if parent.exists() and not parent.is_dir():
            raise ArgumentCheckError(f"{str(p)!r}: {str(parent)!r} is a file, not a folder")
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=p, prefix=".gcsbridge-write-test-")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ArgumentCheckError(f"cannot write to folder {str(p)!r}: {exc.strerror or exc}") from None
    return p


def _check_value(value: Any, rule: tuple) -> str | None:
    if value is None or isinstance(value, bool):
        return None
    values = value if isinstance(value, (list, tuple)) else [value]
    for v in values:
        if not isinstance(v, (int, float)):
            continue
        if isinstance(v, float) and not math.isfinite(v):
            return f"must be a finite number, got {v}"
        kind = rule[0]
        if kind == "gt" and not v > rule[1]:
            return f"must be > {rule[1]}, got {v}"
        if kind == "ge" and not v >= rule[1]:
            return f"must be >= {rule[1]}, got {v}"
        if kind == "open01" and not 0 < v < 1:
            return f"must be in the open interval (0, 1), got {v}"
    return None


def validate_args(parser: argparse.ArgumentParser, args: argparse.Namespace, *, output: bool = True) -> None:
    """Check every parsed argument of a command before it runs; raise :class:`ArgumentCheckError` naming it.

    Numbers are checked by name (see ``_CHECKS``: ``--jobs >= 1``, ``--max-time > 0``,
    ``--num-random-seeds >= 0``, ...). With ``output``, ``--out`` (when set) must be a writable folder
    (:func:`check_output_folder`); a command that writes nothing (``gcsbridge demo --no-figures``) sets
    ``args.writes_output = False`` to skip it.
    """
    for dest, rule in _CHECKS.items():
        if hasattr(args, dest):
            why = _check_value(getattr(args, dest), rule)
            if why:
                raise ArgumentCheckError(f"argument {_option_name(parser, dest)}: {why}")
    if output and getattr(args, "out", None) is not None and getattr(args, "writes_output", True):
        try:
            check_output_folder(args.out)
        except ArgumentCheckError as exc:
            raise ArgumentCheckError(f"argument {_option_name(parser, 'out')}: {exc}") from None


def _run_module(module_name: str, prog: str, description: str, argv: list[str]) -> int:
    from .errors import FileFormatError, InvalidInputError

    module = _load(module_name)
    if module is None:
        print(f"{prog}: not available in this version of gcsbridge", file=sys.stderr)
        return 2
    parser = _Parser(prog=prog, description=description, formatter_class=_HelpFormatter)
    module.add_arguments(parser)
    # argparse prints no help line (so no default) for an argument without help text
    for a in parser._actions:
        if a.help is None and a.option_strings and a.default is not argparse.SUPPRESS:
            a.help = "(default: %(default)s)"
    try:
        args = parser.parse_args(argv)  # a malformed argument: one line, status 2; --help: status 0
    except SystemExit as exc:
        return int(exc.code or 0) if isinstance(exc.code, (int, type(None))) else 2
    try:
        prepare = getattr(module, "prepare_args", None)
        if prepare is not None:
            prepare(args)
        validate_args(parser, args)
    except (ArgumentCheckError, InvalidInputError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    try:
        return int(module.run(args) or 0)
    except (InvalidInputError, FileFormatError) as exc:  # user errors found later: one line, no traceback
        print(f"{prog}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return 130


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``gcsbridge`` console script."""
    argv = list(sys.argv[1:] if argv is None else argv)
    top = _Parser(
        prog="gcsbridge",
        usage="gcsbridge {demo,bench} [options]",
        description="GCS-Bridging: repair disconnected maps of convex regions for GCS motion planning.",
        epilog="benchmarks (gcsbridge bench NAME --help): "
        + "; ".join(f"{k} ({v})" for k, v in BENCHMARKS.items()),
    )
    top.add_argument("command", choices=["demo", "bench"],
                     help="what to run: 'demo' (gcsbridge demo --help) or 'bench NAME' (gcsbridge bench "
                          "--help)")
    if not argv or argv[0] in ("-h", "--help"):
        top.print_help()
        return 0 if argv else 2
    try:
        ns = top.parse_args(argv[:1])
    except SystemExit as exc:
        return int(exc.code or 0) if isinstance(exc.code, (int, type(None))) else 2
    rest = argv[1:]
    if ns.command == "demo":
        return _run_module("gcsbridge.demo", "gcsbridge demo", "Run the main demo and write its figures.",
                           rest)
    if not rest or rest[0] in ("-h", "--help"):
        print("usage: gcsbridge bench NAME [options]\n\nNAME is one of:")
        for k, v in BENCHMARKS.items():
            print(f"  {k:12s} {v}")
        return 0 if rest else 2
    name = rest[0]
    if name not in BENCHMARKS:
        print(f"gcsbridge bench: unknown benchmark {name!r}; choose from {', '.join(BENCHMARKS)}",
              file=sys.stderr)
        return 2
    return _run_module(
        "gcsbridge.bench." + name.replace("-", "_"), f"gcsbridge bench {name}", BENCHMARKS[name], rest[1:]
    )


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
