"""Static checks through ruff: pyflakes rules (undefined names, unused imports/variables), syntax errors, and
line length (E501 at the 110 columns of pyproject's ``[tool.ruff] line-length``)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PATHS = ["gcsbridge", "tests", "examples", "docs"]
LINE_LENGTH = 110

#: Files still over 110 columns when E501 was enabled (issue 17): their owners are re-wrapping them. Shrink
#: this set as they are fixed (the test warns about entries that pass); a file not listed here must be clean.
E501_NOT_YET_CLEAN: frozenset[str] = frozenset()  # empty since issue 17: every file is within the limit


def _ruff(*args: str) -> subprocess.CompletedProcess:
    ruff = shutil.which("ruff")
    cmd = [ruff] if ruff else [sys.executable, "-m", "ruff"]
    try:
        proc = subprocess.run([*cmd, *args], cwd=ROOT, capture_output=True, text=True, timeout=300)
    except FileNotFoundError:  # pragma: no cover - ruff is in the test extras
        pytest.skip("ruff is not installed")
    if "No module named ruff" in proc.stderr:  # pragma: no cover
        pytest.skip("ruff is not installed")
    return proc


def test_ruff_pyflakes_rules():
    proc = _ruff("check", "--select", "F,E9", "--output-format", "concise", *PATHS)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_line_length():
    proc = _ruff(
        "check", "--select", "E501", "--line-length", str(LINE_LENGTH), "--output-format", "json",
        "--exit-zero", *PATHS,
    )
    assert proc.returncode == 0, proc.stderr
    found: dict[str, list[int]] = {}
    for d in json.loads(proc.stdout or "[]"):
        rel = Path(d["filename"]).resolve().relative_to(ROOT).as_posix()
        found.setdefault(rel, []).append(d["location"]["row"])
    new = {f: rows for f, rows in sorted(found.items()) if f not in E501_NOT_YET_CLEAN}
    assert not new, f"lines over {LINE_LENGTH} columns (file: line numbers): {new}"
    clean = sorted(E501_NOT_YET_CLEAN - set(found))
    if clean:
        warnings.warn(f"E501: files now clean, remove them from E501_NOT_YET_CLEAN: {clean}", stacklevel=1)
