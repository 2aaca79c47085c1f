"""Every ``Examples`` section of a gcsbridge docstring runs as a doctest (DESIGN.md §3.2)."""

from __future__ import annotations

import doctest
import importlib
import importlib.util
import pkgutil
from pathlib import Path

import pytest

import gcsbridge

OPTIONAL = ("pydrake", "ompl", "dask", "distributed")


def _is_shim(name: str) -> bool:
    """A deprecated alias of a renamed module (``gcsbridge._compat.retire_module``): it has no examples of its
    own, and importing it would replace the package's function of the same name for the rest of the session
    (its own tests import it with ``sys.modules`` restored)."""
    spec = importlib.util.find_spec(name)
    origin = getattr(spec, "origin", None)
    return bool(origin) and origin.endswith(".py") and "retire_module(" in Path(origin).read_text() \
        and not name.endswith("_compat")


def _modules():
    names = []
    for info in pkgutil.walk_packages(gcsbridge.__path__, prefix="gcsbridge."):
        if not _is_shim(info.name):
            names.append(info.name)
    return sorted(names)


@pytest.mark.parametrize("name", _modules())
def test_docstring_examples(name):
    try:
        module = importlib.import_module(name)
    except ImportError as exc:  # only peers may be missing; anything else is a real failure
        if exc.name and exc.name.split(".")[0] in OPTIONAL:
            pytest.skip(f"{name} needs the optional {exc.name}")
        raise
    finder = doctest.DocTestFinder(exclude_empty=True)
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    for test in finder.find(module, name):  # globals: a copy of the module namespace, as doctest.testmod
        if test.examples:
            runner.run(test)
    res = runner.summarize(verbose=False)
    assert res.failed == 0, f"{res.failed} doctest example(s) failed in {name} (see output above)"
