"""Small file helpers shared by the readers and writers of gcsbridge (regions YAML, scene JSON, HTML
pages)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def atomic_write_text(path, text: str, *, fsync: bool = True) -> Path:
    """Write ``text`` to ``path`` atomically: a temporary file in the same folder, then :func:`os.replace`.

    If anything fails, the temporary file is removed and ``path`` is untouched (an existing file keeps its old
    content); the parent folder is created if needed.
    """
    path = Path(path)
    folder = path.parent if str(path.parent) else Path(".")
    folder.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path
