"""One helper for the tests of the deprecated module paths (``gcsbridge._compat.retire_module``)."""

from __future__ import annotations

import importlib
import re
import sys
import types

import pytest


def import_shim(monkeypatch, old_name: str, new_module: types.ModuleType, *, function: bool = True):
    """Import the retired module ``old_name`` afresh and check what every shim promises.

    It warns ``DeprecationWarning`` naming ``new_module``, re-exports every name of ``new_module.__all__``
    and, with ``function``, is bound on its package in place of the function of the same name and callable
    (Python binds an imported submodule on its package). ``sys.modules`` and the package attribute are put
    back after the test (``monkeypatch`` undo). Returns the shim module.
    """
    pkg_name, _, attr = old_name.rpartition(".")
    pkg = importlib.import_module(pkg_name)
    monkeypatch.setitem(sys.modules, old_name, None)  # remembers whether it was there, for the undo
    monkeypatch.delitem(sys.modules, old_name)
    monkeypatch.setattr(pkg, attr, getattr(pkg, attr, None), raising=False)
    pattern = rf"{re.escape(old_name)} was renamed {re.escape(new_module.__name__)}"
    with pytest.warns(DeprecationWarning, match=pattern):
        shim = importlib.import_module(old_name)
    for name in new_module.__all__:
        assert getattr(shim, name) is getattr(new_module, name), name
    if function:
        assert getattr(pkg, attr) is shim and callable(shim)
    return shim
