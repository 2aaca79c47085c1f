"""Every ``examples/*.py`` imports and its ``main(out_dir=...)`` runs (smoke test) and writes what it says."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parent.parent / "examples").glob("*.py"))

# examples whose main() is a long benchmark-like run even in its smallest setting: imported, not run
IMPORT_ONLY: dict[str, str] = {}


def _load(path: Path):
    spec = importlib.util.spec_from_file_location(f"example_{path.stem}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mod = _load(path)
    assert callable(getattr(mod, "main", None)), f"{path.name} has no main()"
    assert mod.__doc__, f"{path.name} has no module docstring"
    if path.stem in IMPORT_ONLY:
        pytest.skip(IMPORT_ONLY[path.stem])
    out = tmp_path / "out"
    mod.main(out_dir=out)
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert written, f"{path.name}: main() wrote nothing"
    for p in written:
        if p.suffix == ".png":
            assert p.stat().st_size > 2000, f"{p} looks empty"
