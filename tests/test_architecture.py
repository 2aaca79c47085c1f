"""Architecture rules of docs/design.md, checked on the code (read with ``ast``, nothing imported).

* ``docs/module_graph.md`` (the module dependency picture) is what ``docs/make_module_graph.py`` writes today;
* no import cycles among the modules of gcsbridge, counting function-level (lazy) imports;
* no private name imported from another module (``from .x import _y``);
* no module named like a public name its package re-exports (``import pkg.mod as m`` must give the module);
  the deprecated shims at the old paths (they call ``gcsbridge._compat.retire_module``) are exempt.

The allow-lists below hold the violations that existed when these rules were introduced (issue 17), each with
the reason; the tests fail on anything new, and warn when an entry no longer exists (shrink the list then).
"""

from __future__ import annotations

import importlib.util
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _load_graph_module():
    spec = importlib.util.spec_from_file_location("make_module_graph", ROOT / "docs" / "make_module_graph.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look the module up while the class is created
    spec.loader.exec_module(mod)
    return mod


mg = _load_graph_module()

#: Imports (source module, target module) left out of the cycle check: each closes an import cycle today.
ALLOWED_CYCLE_IMPORTS: dict[tuple[str, str], str] = {
    ("gcsbridge.collision.spheres", "gcsbridge.scenes.obstacles"): (
        "the collision layer takes Obstacle from scenes, whose __init__ imports scenes.toys -> collision"
    ),
    ("gcsbridge.collision.fcl_checker", "gcsbridge.scenes.obstacles"): (
        "the collision layer takes Obstacle from scenes (same cycle as collision.spheres)"
    ),
    ("gcsbridge.robots.model", "gcsbridge.scenes.obstacles"): (
        "robots takes quat_wxyz_to_rotation from scenes inside a function (scenes -> robots otherwise)"
    ),
    ("gcsbridge.scenes.format", "gcsbridge.scenes.generators"): (
        "the file-format module reaches into the collision layer (make_checker) inside a function"
    ),
    ("gcsbridge.collision.spheres", "gcsbridge.collision.fcl_checker"): (
        "spheres imports fcl_checker inside a function; fcl_checker imports spheres at module level"
    ),
}

#: Private names imported across modules: (importing module, module imported from, name).
ALLOWED_PRIVATE_IMPORTS: dict[tuple[str, str, str], str] = {
    ("gcsbridge.api", "gcsbridge.repair", "_require_edges_free"): "edge-check helper shared with plan()",
    ("gcsbridge.bridging.connect", "gcsbridge.rrt", "_check_inside"): "box checks shared with RRT",
    ("gcsbridge.bridging.connect", "gcsbridge.rrt", "_validate_box"): "box checks shared with RRT",
    ("gcsbridge.collision.spheres", "gcsbridge.robots.model", "_axis_frame"): "cylinder frame from the model",
    ("gcsbridge.scenes.generators", "gcsbridge.scenes.format", "_rotation_to_quat"): "pose conversion",
}

#: Modules named like a public name of their package, not yet renamed (the renames keep a shim at the old
#: path).
ALLOWED_SHADOWING: dict[tuple[str, str], str] = {
    ("gcsbridge.bridging.binary_inflation", "gcsbridge.bridging"): "rename to bridging/inflation.py",
    ("gcsbridge.bridging.gcs_bridging", "gcsbridge.bridging"): "rename to bridging/outer_loop.py",
    ("gcsbridge.bridging.local_rrtc", "gcsbridge.bridging"): "rename to bridging/connect.py",
    ("gcsbridge.iris.convex_iris", "gcsbridge.iris"): "rename to iris/convex.py",
    ("gcsbridge.iris.iris_zo", "gcsbridge.iris"): "rename to iris/zo.py",
}


@pytest.fixture(scope="module")
def code():
    return mg.collect(ROOT)


def _warn_stale(kind: str, stale) -> None:
    if stale:
        msg = f"{kind}: allow-list entries that no longer occur (remove them): {sorted(stale)}"
        warnings.warn(msg, stacklevel=2)


def test_module_graph_is_up_to_date():
    committed = (ROOT / "docs" / "module_graph.md").read_text(encoding="utf-8")
    stale = "docs/module_graph.md is stale: run `python docs/make_module_graph.py`"
    assert mg.render(ROOT) == committed, stale


def test_no_import_cycles(code):
    modules, imports, external = code
    kept = [i for i in imports if (i.source, i.target) not in ALLOWED_CYCLE_IMPORTS]
    cycles = mg.find_cycles(mg.runtime_edges(modules, kept, external))
    assert not cycles, f"import cycles among gcsbridge modules (counting function-level imports): {cycles}"
    present = {(i.source, i.target) for i in imports if i.kind != "typing"}
    _warn_stale("cycles", set(ALLOWED_CYCLE_IMPORTS) - present)


def test_no_private_imports_across_modules(code):
    _, imports, _ = code
    found = set(mg.private_imports(imports))
    new = sorted(found - set(ALLOWED_PRIVATE_IMPORTS))
    assert not new, f"private names imported from another module (source, target, name): {new}"
    _warn_stale("private imports", set(ALLOWED_PRIVATE_IMPORTS) - found)


def test_no_module_shadowed_by_a_public_name(code):
    modules, _, _ = code
    found = set(mg.shadowing_modules(modules))
    new = sorted(found - set(ALLOWED_SHADOWING))
    assert not new, f"modules named like a public name their package re-exports (module, package): {new}"
    _warn_stale("shadowing", set(ALLOWED_SHADOWING) - found)


# --- the checker itself must be able to fail: small synthetic packages --------------------------------------


def _write(root: Path, files: dict[str, str]) -> Path:
    for rel, text in files.items():
        path = root / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    return root


def test_checker_finds_a_function_level_cycle_through_a_package_init(tmp_path):
    root = _write(tmp_path, {
        "gcsbridge/__init__.py": "",
        "gcsbridge/a/__init__.py": "from .x import f\n",
        "gcsbridge/a/x.py": "def f():\n    from ..b.y import g\n    return g\n",
        "gcsbridge/b/__init__.py": "",
        "gcsbridge/b/y.py": "from ..a.z import h\n",
        "gcsbridge/a/z.py": "h = 1\n",
        "gcsbridge/c.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from .a import x\n",
    })
    modules, imports, external = mg.collect(root)
    cycles = mg.find_cycles(mg.runtime_edges(modules, imports, external))
    # b.y -> a.z runs a/__init__ first, which imports a.x, which (lazily) imports b.y.
    assert cycles == [["gcsbridge.a", "gcsbridge.a.x", "gcsbridge.b.y"]]
    kinds = {(i.source, i.target): i.kind for i in imports}
    assert kinds[("gcsbridge.a.x", "gcsbridge.b.y")] == "function"
    assert kinds[("gcsbridge.c", "gcsbridge.a.x")] == "typing"


def test_checker_finds_private_imports_and_shadowing(tmp_path):
    root = _write(tmp_path, {
        "gcsbridge/__init__.py": "from . import _util\n",
        "gcsbridge/_util.py": "_x = 1\n",
        "gcsbridge/p/__init__.py": (
            "from .solve import solve\nfrom .old import old\n__all__ = ['solve', 'old']\n"
        ),
        "gcsbridge/p/solve.py": "from .._util import _x\nfrom .. import _util\ndef solve():\n    return _x\n",
        "gcsbridge/p/old.py": (
            "from .._compat import retire_module\nretire_module(__name__, None)\ndef old(): pass\n"
        ),
    })
    modules, imports, _ = mg.collect(root)
    assert mg.private_imports(imports) == [("gcsbridge.p.solve", "gcsbridge._util", "_x")]
    assert mg.shadowing_modules(modules) == [("gcsbridge.p.solve", "gcsbridge.p")]
