"""Static checks (pyflakes rules through ruff): undefined names, unused imports/variables, syntax errors."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_ruff_pyflakes_rules():
    ruff = shutil.which("ruff")
    cmd = [ruff] if ruff else [sys.executable, "-m", "ruff"]
    try:
        proc = subprocess.run(
            [*cmd, "check", "--select", "F,E9", "--output-format", "concise", "gcsbridge", "tests", "examples", "docs"],
            cwd=ROOT, capture_output=True, text=True, timeout=300,
        )
    except FileNotFoundError:  # pragma: no cover - ruff is in the test extras
        pytest.skip("ruff is not installed")
    if "No module named ruff" in proc.stderr:  # pragma: no cover
        pytest.skip("ruff is not installed")
    assert proc.returncode == 0, proc.stdout + proc.stderr
