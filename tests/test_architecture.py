"""Architecture rules of docs/design.md, checked on the code (read with ``ast``, nothing imported).

* ``docs/module_graph.md`` and the picture in ``docs/design.md`` are what ``docs/make_module_graph.py`` writes
  today;
* a layer of ``docs/design.md`` imports only itself and lower layers (``plot()`` methods may import
  ``gcsbridge.viz`` inside the function), and every module belongs to a layer;
* no import cycles among the modules of gcsbridge, counting function-level (lazy) imports;
* no private name imported from another module (``from .x import _y``);
* no module named like a public name its package re-exports (``import pkg.mod as m`` must give the module);
  the deprecated shims at the old paths (they call ``gcsbridge._compat.retire_module``) are exempt.

The allow-lists below may hold known violations, each with its reason; the tests fail on anything not listed,
and warn when an entry no longer occurs (remove it then).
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

# The allow-lists held the violations that existed when these rules came in (issue 17): six imports closing
# cycles through collision <-> scenes <-> robots and gcs.trajopt <-> repair, twelve private names imported
# across modules, five modules named like their package's function. All were fixed in the same pass; an entry
# here must name one import with its reason.

#: Imports (source module, target module) left out of the cycle check, each with the reason.
ALLOWED_CYCLE_IMPORTS: dict[tuple[str, str], str] = {}

#: Private names imported across modules: (importing module, module imported from, name) -> reason.
ALLOWED_PRIVATE_IMPORTS: dict[tuple[str, str, str], str] = {}

#: Modules named like a public name their package re-exports: (module, package) -> reason.
ALLOWED_SHADOWING: dict[tuple[str, str], str] = {}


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
    design = (ROOT / "docs" / "design.md").read_text(encoding="utf-8")
    stale = "the picture in docs/design.md is stale: run `python docs/make_module_graph.py`"
    assert mg.render_design(design, ROOT) == design, stale


def test_layers(code):
    """A layer of docs/design.md imports only itself and the layers below it; every module is in a layer."""
    modules, imports, _ = code
    found = mg.layer_violations(modules, imports)
    new = [v for v in found if not _allowed_upward(v)]
    assert not new, f"imports of a higher layer, or modules in no layer (source, target, kind): {new}"


def _allowed_upward(violation: tuple[str, str, str]) -> bool:
    source, target, kind = violation
    # the plot() methods of result types draw with gcsbridge.viz, imported when called (matplotlib is
    # optional)
    return kind == "function" and (target == "gcsbridge.viz" or target.startswith("gcsbridge.viz."))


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


def test_nothing_imports_a_deprecated_shim(code):
    modules, imports, _ = code
    found = mg.shim_imports(modules, imports)
    assert not found, f"modules importing a deprecated shim instead of the renamed module: {found}"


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
            "from .solve import solve\nfrom .new import old\n__all__ = ['solve', 'old']\n"
        ),
        "gcsbridge/p/solve.py": "from .._util import _x\nfrom .. import _util\ndef solve():\n    return _x\n",
        "gcsbridge/p/new.py": "def old(): pass\n",
        "gcsbridge/p/old.py": (
            "from .._compat import retire_module\nretire_module(__name__, None)\ndef old(): pass\n"
        ),
        # the package binds ``old`` (the function), so this takes the function, not the shim module
        "gcsbridge/q.py": "from .p import old\n",
        "gcsbridge/r.py": "from .p.old import old\n",
    })
    modules, imports, _ = mg.collect(root)
    assert mg.private_imports(imports) == [("gcsbridge.p.solve", "gcsbridge._util", "_x")]
    assert mg.shadowing_modules(modules) == [("gcsbridge.p.solve", "gcsbridge.p")]
    assert mg.is_shim("gcsbridge.p.old", modules) and not mg.is_shim("gcsbridge.p.solve", modules)
    assert [(i.target, i.names) for i in imports if i.source == "gcsbridge.q"] == [("gcsbridge.p", ("old",))]
    assert mg.shim_imports(modules, imports) == [("gcsbridge.r", "gcsbridge.p.old")]
