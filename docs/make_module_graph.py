"""Regenerate the module dependency picture (``docs/module_graph.md``, ``docs/design.md``) from the code.

Run ``python docs/make_module_graph.py``.

The imports of every module of ``gcsbridge`` are read with :mod:`ast` (nothing is imported), resolved to
modules of ``gcsbridge`` (imports of other packages are dropped) and sorted into three kinds:

* ``module``: executed when the module is imported (the module body, also inside ``try``/``if`` at top level);
* ``function``: inside a ``def`` (executed when the function runs: lazy imports);
* ``typing``: inside ``if TYPE_CHECKING:`` (never executed; left out of the picture and of the cycle check).

``docs/module_graph.md`` holds a Mermaid picture of the layers (subpackages and top-level modules grouped by
the layers of ``docs/design.md``; a solid arrow for a module-level import, a dotted one where every import
between the two is function-level) and, below it, the full module-to-module table; the same picture is written
between the ``module-graph`` markers of ``docs/design.md``. ``tests/test_architecture.py`` regenerates both
and fails when the committed ones are stale, and checks the rules of ``docs/design.md`` (layers, no import
cycles, no private names imported across modules, no module named like a public function of its package) with
the functions of this file.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "gcsbridge"
OUTPUT = ROOT / "docs" / "module_graph.md"
DESIGN = ROOT / "docs" / "design.md"
BEGIN, END = "<!-- module-graph:begin -->", "<!-- module-graph:end -->"

#: Optional third-party packages: a gcsbridge module that imports one of them at module level is an adapter of
#: an optional dependency, and function-level imports *of* such a module are lazy on purpose (not a hidden
#: cycle).
OPTIONAL_DEPENDENCIES = frozenset(
    {"pydrake", "fcl", "matplotlib", "plotly", "dask", "distributed", "ompl", "trimesh", "meshcat"}
)


@dataclass(frozen=True)
class Import:
    """One import statement's effect: ``source`` imports ``target`` (both dotted module names).

    ``names`` are the names taken from ``target`` by ``from target import ...`` (empty for ``import target``
    and for a submodule taken with ``from package import submodule``); ``kind`` is ``"module"``,
    ``"function"`` or ``"typing"``; ``line`` is the line number in ``source``.
    """

    source: str
    target: str
    kind: str
    line: int
    names: tuple[str, ...] = ()


def module_files(root: Path = ROOT) -> dict[str, Path]:
    """Map each module name of the package (``gcsbridge.bridging`` for its ``__init__.py``) to its file."""
    out = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        rel = path.relative_to(root).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


_TREES: dict[tuple[str, int, int], ast.Module] = {}


def parse(path: Path) -> ast.Module:
    """The syntax tree of a file, parsed once per version of the file (path, size, modification time)."""
    st = path.stat()
    key = (str(path), st.st_size, st.st_mtime_ns)
    if key not in _TREES:
        _TREES[key] = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return _TREES[key]


def is_package(name: str, modules: dict[str, Path]) -> bool:
    return modules[name].name == "__init__.py"


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _walk_imports(tree: ast.Module):
    """Yield ``(node, kind)`` for every import statement of a module (see the module docstring for the
    kinds)."""

    def visit(node: ast.AST, kind: str):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.Import, ast.ImportFrom)):
                yield child, kind
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
                yield from visit(child, "typing" if kind == "typing" else "function")
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    yield from visit(ast.Module(body=[stmt], type_ignores=[]), "typing")
                for stmt in child.orelse:
                    yield from visit(ast.Module(body=[stmt], type_ignores=[]), kind)
            else:
                yield from visit(child, kind)

    yield from visit(tree, "module")


def _resolve_from(source: str, source_is_package: bool, node: ast.ImportFrom) -> str:
    """The absolute module name of ``from <node.module> import ...`` written in module ``source``."""
    if node.level == 0:
        return node.module or ""
    base = source.split(".")
    if not source_is_package:
        base = base[:-1]
    if node.level > 1:
        base = base[: len(base) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def bound_names(name: str, modules: dict[str, Path]) -> frozenset[str]:
    """Names a package's ``__init__`` binds at top level (imports, assignments, defs); empty for a module."""
    if name not in modules or not is_package(name, modules):
        return frozenset()
    tree = parse(modules[name])
    key = (name, id(tree))
    if key not in _BOUND:
        names = set()
        for node in tree.body:
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module is None:
                # ``from . import sub``: the attribute is the submodule itself
                names |= {a.asname or a.name for a in node.names
                          if f"{name}.{a.name}" not in modules or (a.asname and a.asname != a.name)}
            elif isinstance(node, (ast.Import, ast.ImportFrom)):
                names |= {(a.asname or a.name).split(".")[0] for a in node.names}
            elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                for t in node.targets if isinstance(node, ast.Assign) else [node.target]:
                    names |= {n.id for n in ast.walk(t) if isinstance(n, ast.Name)}
        _BOUND[key] = frozenset(names)
    return _BOUND[key]


_BOUND: dict[tuple[str, int], frozenset[str]] = {}  # keyed by the cached tree, so a changed file is re-read


def module_imports(name: str, modules: dict[str, Path]) -> tuple[list[Import], set[str]]:
    """The imports of module ``name`` that land in the package, and the top-level names of the external
    packages it imports at module level."""
    tree = parse(modules[name])
    out: list[Import] = []
    external: set[str] = set()
    for node, kind in _walk_imports(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == PACKAGE or alias.name.startswith(PACKAGE + "."):
                    target = alias.name
                    while target not in modules and "." in target:
                        target = target.rsplit(".", 1)[0]
                    out.append(Import(name, target, kind, node.lineno))
                elif kind == "module":
                    external.add(alias.name.split(".")[0])
            continue
        target = _resolve_from(name, is_package(name, modules), node)
        if not (target == PACKAGE or target.startswith(PACKAGE + ".")):
            if kind == "module" and node.level == 0 and node.module:
                external.add(node.module.split(".")[0])
            continue
        plain = []
        for alias in node.names:
            sub = f"{target}.{alias.name}"
            # ``from package import submodule``, unless the package's __init__ binds that name itself (then
            # Python takes the attribute, e.g. a function re-exported under the name of a shim module)
            if sub in modules and alias.name not in bound_names(target, modules):
                out.append(Import(name, sub, kind, node.lineno))
            else:
                plain.append(alias.name)
        if plain and target in modules:
            out.append(Import(name, target, kind, node.lineno, tuple(plain)))
    return out, external


def collect(root: Path = ROOT) -> tuple[dict[str, Path], list[Import], dict[str, set[str]]]:
    """All modules, all their package-internal imports, and each module's module-level external packages."""
    modules = module_files(root)
    imports: list[Import] = []
    external: dict[str, set[str]] = {}
    for name in modules:
        found, ext = module_imports(name, modules)
        imports += [i for i in found if i.target != name]
        external[name] = ext
    return modules, imports, external


def optional_adapters(external: dict[str, set[str]]) -> set[str]:
    """Modules that import an optional dependency at module level (see :data:`OPTIONAL_DEPENDENCIES`)."""
    return {m for m, ext in external.items() if ext & OPTIONAL_DEPENDENCIES}


def runtime_edges(
    modules: dict[str, Path], imports: list[Import], external: dict[str, set[str]]
) -> set[tuple]:
    """Edges ``(source, target)`` that execute code: module-level and function-level imports, without the
    ``TYPE_CHECKING`` ones and without function-level imports of optional-dependency adapters.

    Importing ``a.b.c`` first runs the packages ``a.b`` and ``a`` (their ``__init__``), so the edge also goes
    to every package above the target that is not a package above the source (those are already running).
    """
    adapters = optional_adapters(external)
    edges = set()
    for imp in imports:
        if imp.kind == "typing" or (imp.kind == "function" and imp.target in adapters):
            continue
        edges.add((imp.source, imp.target))
        parts = imp.target.split(".")
        for k in range(len(parts) - 1, 1, -1):
            parent = ".".join(parts[:k])
            if imp.source.startswith(parent + "."):
                break
            edges.add((imp.source, parent))
    return edges


def find_cycles(edges: set[tuple]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each sorted, sorted by first
    name."""
    graph: dict[str, list[str]] = {}
    for a, b in sorted(edges):
        graph.setdefault(a, []).append(b)
        graph.setdefault(b, [])
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def strongconnect(v: str):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                strongconnect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10 * len(graph) + 100))
    try:
        for v in sorted(graph):
            if v not in index:
                strongconnect(v)
    finally:
        sys.setrecursionlimit(limit)
    return sorted(out)


def private_imports(imports: list[Import]) -> list[tuple[str, str, str]]:
    """``(source, target, name)`` for every ``from target import _name`` where ``target`` is another module
    (a private *module* such as ``gcsbridge._lp`` may be imported; private names inside it may not)."""
    out = set()
    for imp in imports:
        for n in imp.names:
            if n.startswith("_") and not n.startswith("__") and imp.target != imp.source:
                out.add((imp.source, imp.target, n))
    return sorted(out)


def package_exports(name: str, modules: dict[str, Path]) -> set[str]:
    """The public names a package re-exports: its ``__all__`` if it has one, else the public names it
    imports."""
    tree = parse(modules[name])
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else []
        if any(isinstance(t, ast.Name) and t.id == "__all__" for t in targets):
            try:
                return set(ast.literal_eval(node.value))
            except ValueError:
                break
    names = set()
    for node in tree.body:
        if isinstance(node, ast.ImportFrom):
            names |= {(a.asname or a.name) for a in node.names if not (a.asname or a.name).startswith("_")}
    return names


def is_shim(name: str, modules: dict[str, Path]) -> bool:
    """A deprecated alias module: its body calls ``retire_module(__name__, ...)`` (``gcsbridge._compat``)."""
    tree = parse(modules[name])
    for node in tree.body:
        call = node.value if isinstance(node, ast.Expr) else None
        if isinstance(call, ast.Call) and getattr(call.func, "id", getattr(call.func, "attr", None)) == (
            "retire_module"
        ) and call.args and isinstance(call.args[0], ast.Name) and call.args[0].id == "__name__":
            return True
    return False


def shadowing_modules(modules: dict[str, Path]) -> list[tuple[str, str]]:
    """``(module, package)`` for every non-shim module whose last name is a public name its package
    re-exports."""
    out = []
    for pkg in modules:
        if not is_package(pkg, modules):
            continue
        exports = package_exports(pkg, modules)
        for mod in modules:
            if mod.rsplit(".", 1)[0] == pkg and mod != pkg and mod.rsplit(".", 1)[1] in exports:
                if not is_shim(mod, modules):
                    out.append((mod, pkg))
    return sorted(out)


def shim_imports(modules: dict[str, Path], imports: list[Import]) -> list[tuple[str, str]]:
    """``(source, shim)`` for every import of a deprecated shim by a module that is not itself a shim."""
    shims = {m for m in modules if is_shim(m, modules)}
    return sorted({(i.source, i.target) for i in imports if i.target in shims and i.source not in shims})


# ------------------------------------------------------------------------------------------------------------
# The picture
# ------------------------------------------------------------------------------------------------------------


#: The layers of ``docs/design.md`` (boxes of the picture); a module missing here is drawn in "other".
GROUP_ORDER = [
    "support: errors, types, checks, shared helpers",
    "geometry: convex sets, LPs, overlap graph",
    "robots and worlds: models, collision checking, scenes",
    "algorithms: region inflation, RRT, GCS-Bridging, GCS",
    "front ends: facade, commands, benchmarks, plots",
]
_SUPPORT, _GEOMETRY, _WORLDS, _ALGORITHMS, _FRONT = GROUP_ORDER
GROUPS = {
    **dict.fromkeys(
        ["errors", "typing", "_validation", "_compat", "_timing", "_repr", "_io", "progress"], _SUPPORT
    ),
    **dict.fromkeys(["sets", "_lp", "overlap", "graph", "geometry", "regions_io"], _GEOMETRY),
    **dict.fromkeys(["robots", "collision", "scenes"], _WORLDS),
    **dict.fromkeys(["iris", "rrt", "rrt_connect", "bridging", "gcs", "verification", "repair"], _ALGORITHMS),
    **dict.fromkeys(["api", "cli", "demo", "demo_bridging", "bench", "viz", "testing"], _FRONT),
}


def group_of(name: str) -> str:
    """The layer (a title of :data:`GROUP_ORDER`) of a module, or ``"other"``."""
    return GROUPS.get(_short(layer_of(name)), "other")


def layer_violations(modules: dict[str, Path], imports: list[Import]) -> list[tuple[str, str, str]]:
    """``(source, target, kind)`` for every import of a module of a higher layer (:data:`GROUP_ORDER`, lowest
    first) by a module of a lower one, and ``(module, "", "no layer")`` for a module in no layer."""
    rank = {title: k for k, title in enumerate(GROUP_ORDER)}
    out = {(m, "", "no layer") for m in modules if m != PACKAGE and group_of(m) == "other"}
    for imp in imports:
        if imp.kind == "typing" or PACKAGE in (imp.source, imp.target):
            continue
        a, b = group_of(imp.source), group_of(imp.target)
        if a in rank and b in rank and rank[b] > rank[a]:
            out.add((imp.source, imp.target, imp.kind))
    return sorted(out)


def layer_of(name: str) -> str:
    """The node of the layer picture a module belongs to: its subpackage, or itself for a top-level module."""
    parts = name.split(".")
    return ".".join(parts[:2])


def _node_id(name: str) -> str:
    return name.replace(".", "_")


def _short(name: str) -> str:
    return name[len(PACKAGE) + 1 :] if name.startswith(PACKAGE + ".") else name


def _drawn(root: Path):
    """Modules and imports of the picture: the shims at renamed modules' old paths are left out."""
    modules, imports, _ = collect(root)
    shims = {m for m in modules if is_shim(m, modules)}
    modules = {m: p for m, p in modules.items() if m not in shims}
    imports = [i for i in imports if i.source not in shims and i.target not in shims]
    return modules, imports


def mermaid(root: Path = ROOT) -> list[str]:
    """The Mermaid picture of the layers (a fenced block, as lines)."""
    modules, imports = _drawn(root)
    layer_kind: dict[tuple[str, str], str] = {}
    for imp in imports:
        if imp.kind == "typing":
            continue
        a, b = layer_of(imp.source), layer_of(imp.target)
        if a == b or PACKAGE in (a, b):
            continue  # within a layer, or the top-level package (it re-exports the public API)
        if layer_kind.get((a, b)) != "module":
            layer_kind[(a, b)] = imp.kind
    layers = sorted({layer_of(m) for m in modules} - {PACKAGE})
    lines = [
        "```mermaid",
        "flowchart BT",
    ]
    groups: dict[str, list[str]] = {}
    for layer in layers:
        groups.setdefault(GROUPS.get(_short(layer), "other"), []).append(layer)
    for title in [*GROUP_ORDER, "other"]:
        if title not in groups:
            continue
        lines.append(f'  subgraph layer_{title.split(":")[0].replace(" ", "_")}["{title}"]')
        for layer in groups[title]:
            label = _short(layer) + ("/" if is_package(layer, modules) else "")
            lines.append(f'    {_node_id(layer)}["{label}"]')
        lines.append("  end")
    for (a, b) in sorted(transitive_reduction(set(layer_kind))):
        arrow = "-->" if layer_kind[(a, b)] == "module" else "-.->"
        lines.append(f"  {_node_id(a)} {arrow} {_node_id(b)}")
    lines.append("```")
    return lines


def transitive_reduction(edges: set[tuple[str, str]]) -> set[tuple[str, str]]:
    """The edges no longer path implies (all of them if the graph has a cycle): the picture stays readable."""
    import networkx as nx  # a dependency of gcsbridge (the GCS rounding uses it)

    graph = nx.DiGraph(list(edges))
    if not nx.is_directed_acyclic_graph(graph):
        return set(edges)
    return set(nx.transitive_reduction(graph).edges())


def render(root: Path = ROOT) -> str:
    """The text of ``docs/module_graph.md``."""
    modules, imports = _drawn(root)
    lines = [
        "# Module dependencies of gcsbridge",
        "",
        "Generated by `python docs/make_module_graph.py` from the imports in the code (do not edit by",
        "hand; `tests/test_architecture.py` fails when this file is stale). One node per subpackage or",
        "top-level module; an arrow `a --> b` means some module of `a` imports some module of `b` when it is",
        "imported, a dotted arrow `a -.-> b` that every such import is inside a function (lazy); an arrow",
        "implied by a longer path is not drawn (transitive reduction; the table below lists every import).",
        "Imports under `if TYPE_CHECKING:` are left out. The top-level package `gcsbridge` re-exports the",
        "public API and is not drawn, nor are the deprecated shims at renamed modules' old paths. The boxes",
        "group the nodes by the layers of `docs/design.md`.",
        "",
    ]
    lines += mermaid(root)
    lines += ["", "## Module to module", ""]
    lines += [
        "Each module of `gcsbridge` with the modules of `gcsbridge` it imports at module level and, in the",
        "last column, those it imports only inside functions. `TYPE_CHECKING` imports are not listed.",
        "",
        "| module | imports | lazy imports (inside functions) |",
        "|---|---|---|",
    ]
    for mod in sorted(modules):
        eager = sorted({i.target for i in imports if i.source == mod and i.kind == "module"})
        lazy = sorted({i.target for i in imports if i.source == mod and i.kind == "function"} - set(eager))
        fmt = ", ".join
        lines.append(
            f"| `{_short(mod) or PACKAGE}` | {fmt(_short(t) or PACKAGE for t in eager)} | "
            f"{fmt(_short(t) or PACKAGE for t in lazy)} |"
        )
    return "\n".join(lines) + "\n"


def render_design(text: str, root: Path = ROOT) -> str:
    """``text`` (of ``docs/design.md``) with the picture between its ``module-graph`` markers replaced."""
    i, j = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:i] + "\n" + "\n".join(mermaid(root)) + "\n" + text[j:]


def main(argv: list[str] | None = None) -> int:
    OUTPUT.write_text(render(), encoding="utf-8")
    DESIGN.write_text(render_design(DESIGN.read_text(encoding="utf-8")), encoding="utf-8")
    print(f"wrote {OUTPUT.relative_to(ROOT)} and the picture in {DESIGN.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
