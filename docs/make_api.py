"""Regenerate ``docs/api.md`` from the docstrings: ``python docs/make_api.py``.

For each public module (its ``__all__``) one table row per name: the kind, the signature of functions and
classes, and the first line of the docstring.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path

MODULES = [
    ("gcsbridge.api", "The one-call facade"),
    ("gcsbridge.sets", "Convex sets"),
    ("gcsbridge.overlap", "Overlap tests and witness points (Eq. 4; Algorithm 1, line 8)"),
    ("gcsbridge.graph", "The region overlap graph (Algorithm 1, lines 3-4 and 8; Algorithm 3, line 8)"),
    ("gcsbridge.geometry", "Obstacle primitives and rotations (the bottom layer)"),
    ("gcsbridge.collision.base", "The collision-checker protocol"),
    ("gcsbridge.collision.toys", "Toy worlds"),
    ("gcsbridge.collision.spheres", "Sphere-model robot checker"),
    ("gcsbridge.collision.kernels", "Distance kernels and separating-axis tests of the sphere checker"),
    ("gcsbridge.robots", "Robot models"),
    ("gcsbridge.scenes", "Scenes"),
    ("gcsbridge.iris.base", "The region-generator protocol"),
    ("gcsbridge.iris.zo", "IRIS-ZO"),
    ("gcsbridge.iris.convex", "Exact IRIS for convex obstacles"),
    ("gcsbridge.iris.registry", "Region generators by name"),
    ("gcsbridge.rrt", "RRT-Connect"),
    ("gcsbridge.verification", "Dense verification of a trajectory"),
    ("gcsbridge.repair", "Verified trajectories and automatic repair (after GCSTrajOpt)"),
    ("gcsbridge.bridging", "GCS-Bridging (Algorithms 1-3)"),
    ("gcsbridge.gcs", "GCS trajectory optimization (Eq. 5, Eq. 11)"),
    ("gcsbridge.viz", "Plots and HTML viewers"),
    ("gcsbridge.bench.harness", "Experiment harness"),
    ("gcsbridge.bench.summary", "Table statistics"),
    ("gcsbridge.bench.bridging", "Table II benchmark"),
    ("gcsbridge.bench.iris_compat", "Table I benchmark"),
    ("gcsbridge.demo_bridging", "The demos behind gcsbridge demo"),
]


def first_line(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    line = doc.strip().split("\n\n")[0].replace("\n", " ").strip()
    return line.replace("|", "\\|")


def signature(obj) -> str:
    try:
        sig = str(inspect.signature(obj))
    except (TypeError, ValueError):
        return ""
    sig = sig if len(sig) <= 90 else sig[:87] + "...)"
    return sig.replace("|", "\\|")


def render() -> str:
    out = ["# API reference", "",
           "Generated from the docstrings by `python docs/make_api.py`; the numpydoc docstrings themselves "
           "(with units, paper symbols and the Algorithm line / Equation each step implements) are the full "
           "reference: `help(gcsbridge.bridging.outer_loop)`.", ""]
    checks = []
    for name, title in MODULES:
        try:
            mod = importlib.import_module(name)
        except ImportError:
            continue
        names = getattr(mod, "__all__", None) or []
        out += [f"## `{name}` — {title}", "", first_line(mod), "", "| name | kind | summary |",
                "|---|---|---|"]
        for n in names:
            obj = getattr(mod, n, None)
            if obj is None:
                continue
            if inspect.isclass(obj):
                kind = "enum" if hasattr(obj, "__members__") else "class"
                sig = f"`{n}`"
            elif callable(obj):
                kind = "function"
                sig = f"`{n}{signature(obj)}`"
            else:
                kind = "constant"
                sig = f"`{n}`"
            out.append(f"| {sig} | {kind} | {first_line(obj) if kind != 'constant' else ''} |")
            checks.append((name, n))
        out.append("")
    out += ["## Check", "", "The docs test runs this block: every name above still exists.", "", "```python",
            "import importlib", "", "DOCUMENTED = {"]
    by_mod: dict[str, list[str]] = {}
    for m, n in checks:
        by_mod.setdefault(m, []).append(n)
    for m, ns in by_mod.items():
        out.append(f"    {m!r}: {ns!r},")
    out += ["}", "missing = [(m, n) for m, ns in DOCUMENTED.items() for n in ns",
            "           if not hasattr(importlib.import_module(m), n)]",
            "assert not missing, missing", "```", ""]
    return "\n".join(out)


if __name__ == "__main__":
    path = Path(__file__).resolve().parent / "api.md"
    path.write_text(render(), encoding="utf-8")
    print(path)
