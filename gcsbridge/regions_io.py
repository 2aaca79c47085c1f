"""Drake-compatible IRIS-region YAML files: :func:`save_regions_yaml` and :func:`load_regions_yaml`.

The format is that of Drake's ``SaveIrisRegionsYamlFile`` / ``LoadIrisRegionsYamlFile`` (a
``std::map<std::string, HPolyhedron>``; facts from Drake 1.x, see ``docs/design.md``)::

    box:
      ambient_dimension: 2
      A:
        - [1.0, 0.0]
        - [-1.0, -0.0]
      b: [1.0, 2.0]

* region names are sorted in byte order (``"10" < "2" < "B" < "Z" < "a"``), as a ``std::map`` does;
* each region is ``ambient_dimension``, then ``A`` (one flow-style row per line), then ``b`` (flow style);
* floats use the shortest round-trip form and always contain a ``'.'`` (``1e-20`` is written ``1.e-20``, as
  Drake does, because PyYAML reads ``1e-20`` as a string); signs are kept (``-0.0``);
* an optional ``child_name`` nests everything one level down.

Our writer produces byte-identical files to Drake's for the same regions (tested when ``pydrake`` is
installed). Our reader accepts Drake's files, block or flow style, integers and ``1e-3``-style numbers, keys
in any order, and reads region names as written (``true:`` is the name ``"true"``, not a boolean). Where Drake
aborts the process on malformed content, we raise :class:`~gcsbridge.errors.FileFormatError` naming the file,
the region and the problem. Files are written to a temporary file in the same folder and renamed, so a failed
save never leaves a half-written file.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ._io import atomic_write_text
from ._validation import check_scalar
from .errors import FileFormatError, InvalidInputError
from .sets import HPolyhedron

__all__ = ["save_regions_yaml", "load_regions_yaml", "format_float", "dump_regions_yaml"]

_PLAIN_KEY = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]*$")


def format_float(x: float) -> str:
    """Shortest round-trip text of ``x`` that always contains a ``'.'`` (Drake's style: ``1.e-20``, ``-0.0``).

    >>> format_float(1e-20), format_float(-0.0), format_float(1 / 3), format_float(2.0)
    ('1.e-20', '-0.0', '0.3333333333333333', '2.0')
    """
    x = float(x)
    if not math.isfinite(x):
        raise InvalidInputError(f"format_float: {x!r} is not finite")
    r = repr(x)
    if "e" in r:
        mant, exp = r.split("e")
        if "." not in mant:
            mant += "."
        return f"{mant}e{exp}"
    if "." not in r:  # pragma: no cover - repr of a finite float always has '.' or 'e'
        r += ".0"
    return r


def _yaml_printable(ch: str) -> bool:
    o = ord(ch)
    return (
        0x20 <= o <= 0x7E
        or (0xA0 <= o <= 0xD7FF and o not in (0x2028, 0x2029))  # line separators would be folded
        or 0xE000 <= o <= 0xFFFD
        or 0x10000 <= o <= 0x10FFFF
    )


def _quote(name: str) -> str:
    """A YAML double-quoted scalar: printable characters as they are, everything else escaped."""
    out = []
    for ch in name:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch in "\t\n\r" or not _yaml_printable(ch):
            o = ord(ch)
            out.append(f"\\x{o:02x}" if o < 0x100 else (f"\\u{o:04x}" if o < 0x10000 else f"\\U{o:08x}"))
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def _format_key(name: str) -> str:
    return name if _PLAIN_KEY.match(name) else _quote(name)


def _check_regions(regions: Mapping[str, HPolyhedron]) -> list[tuple[str, HPolyhedron]]:
    if not isinstance(regions, Mapping):
        raise InvalidInputError(
            f"save_regions_yaml: regions must be a mapping name -> HPolyhedron, got {type(regions)!r}"
        )
    items = []
    for name, R in regions.items():
        if not isinstance(name, str):
            raise InvalidInputError(f"save_regions_yaml: region names must be strings, got {name!r}")
        if not isinstance(R, HPolyhedron):
            raise InvalidInputError(
                f"save_regions_yaml: region {name!r} is a {type(R).__name__}, not an HPolyhedron"
            )
        if R.num_faces == 0:
            raise InvalidInputError(
                f"save_regions_yaml: region {name!r} has no rows; Drake cannot load a 0-row HPolyhedron"
            )
        items.append((name, R))
    items.sort(key=lambda kv: kv[0].encode("utf-8"))
    return items


def dump_regions_yaml(regions: Mapping[str, HPolyhedron], child_name: str | None = None) -> str:
    """The text :func:`save_regions_yaml` writes."""
    items = _check_regions(regions)
    if child_name is not None and not isinstance(child_name, str):
        raise InvalidInputError(f"save_regions_yaml: child_name must be a string or None, got {child_name!r}")
    ind = "  " if child_name is not None else ""
    lines = [f"{_format_key(child_name)}:"] if child_name is not None else []
    for name, R in items:
        lines.append(f"{ind}{_format_key(name)}:")
        lines.append(f"{ind}  ambient_dimension: {R.ambient_dimension}")
        lines.append(f"{ind}  A:")
        for row in R.A:
            lines.append(f"{ind}    - [{', '.join(format_float(v) for v in row)}]")
        lines.append(f"{ind}  b: [{', '.join(format_float(v) for v in R.b)}]")
    if child_name is not None and not items:
        lines[-1] += " {}"
    if child_name is None and not items:
        return "{}\n"
    return "\n".join(lines) + "\n"


def save_regions_yaml(path, regions: Mapping[str, HPolyhedron], child_name: str | None = None) -> None:
    """Write ``regions`` to ``path`` in Drake's IRIS-region YAML format (see the module docstring).

    Parameters
    ----------
    path : str or os.PathLike
    regions : mapping str -> HPolyhedron
        Every region must have at least one row.
    child_name : str, optional
        Nest the regions under this key (Drake's ``child_name``).

    Raises
    ------
    InvalidInputError
        A name is not a string, a value is not an HPolyhedron, or a region has no rows. Nothing is written.
    """
    text = dump_regions_yaml(regions, child_name)
    atomic_write_text(path, text)


def _loader():
    import yaml

    class _RawKeyLoader(yaml.SafeLoader):
        """SafeLoader that keeps mapping keys as their text (``true:`` -> ``"true"``, ``10:`` -> ``"10"``)."""

    def construct_mapping(loader, node, deep=False):
        if not isinstance(node, yaml.MappingNode):
            raise yaml.constructor.ConstructorError(None, None, "expected a mapping", node.start_mark)
        out = {}
        for key_node, value_node in node.value:
            key = (
                key_node.value if isinstance(key_node, yaml.ScalarNode) else loader.construct_object(key_node)
            )
            out[key] = loader.construct_object(value_node, deep=True)
        return out

    _RawKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, construct_mapping)
    return _RawKeyLoader


def _number(v: Any, where: str) -> float:
    if isinstance(v, bool) or v is None:
        raise FileFormatError(f"{where}: expected a number, got {v!r}")
    if isinstance(v, (int, float)):
        x = float(v)
    elif isinstance(v, str):
        try:
            x = float(v)  # PyYAML reads "1e-20" (no '.') as a string
        except ValueError:
            raise FileFormatError(f"{where}: expected a number, got {v!r}") from None
    else:
        raise FileFormatError(f"{where}: expected a number, got {type(v).__name__}")
    if not math.isfinite(x):
        raise FileFormatError(f"{where}: {v!r} is not finite")
    return x


def _parse_region(name: str, data: Any, where: str) -> HPolyhedron:
    w = f"{where}: region {name!r}"
    if not isinstance(data, Mapping):
        raise FileFormatError(
            f"{w}: expected a mapping with ambient_dimension, A and b, got {type(data).__name__}"
        )
    for key in ("ambient_dimension", "A", "b"):
        if key not in data:
            raise FileFormatError(f"{w}: missing entry {key!r}")
    extra = set(data) - {"ambient_dimension", "A", "b"}
    if extra:
        raise FileFormatError(f"{w}: unknown entries {sorted(map(str, extra))}")
    dim = data["ambient_dimension"]
    if isinstance(dim, str) and dim.strip().lstrip("+").isdigit():
        dim = int(dim)
    if isinstance(dim, bool) or not isinstance(dim, int) or dim < 1:
        raise FileFormatError(f"{w}: ambient_dimension must be a positive integer, got {dim!r}")
    A, b = data["A"], data["b"]
    if not isinstance(A, list) or not all(isinstance(row, list) for row in A):
        raise FileFormatError(f"{w}: A must be a list of rows")
    if not isinstance(b, list):
        raise FileFormatError(f"{w}: b must be a list")
    if len(A) == 0:
        raise FileFormatError(f"{w}: A has no rows (an empty 0-row HPolyhedron is not a valid region)")
    for k, row in enumerate(A):
        if len(row) != dim:
            raise FileFormatError(f"{w}: row {k} of A has {len(row)} entries, ambient_dimension is {dim}")
    if len(b) != len(A):
        raise FileFormatError(f"{w}: b has {len(b)} entries but A has {len(A)} rows")
    A_arr = np.array(
        [[_number(v, f"{w}: A[{k}][{c}]") for c, v in enumerate(row)] for k, row in enumerate(A)]
    )
    b_arr = np.array([_number(v, f"{w}: b[{k}]") for k, v in enumerate(b)])
    return HPolyhedron(A_arr, b_arr)


def load_regions_yaml(path, child_name: str | None = None, *, allow_empty: bool = False,
                      expected_count: int | None = None) -> dict[str, HPolyhedron]:
    """Read a Drake IRIS-region YAML file: ``{name: HPolyhedron}`` in the file's (sorted) order.

    Parameters
    ----------
    path : str or os.PathLike
    child_name : str, optional
        Read the regions nested under this key.
    allow_empty : bool
        Accept a file (or ``child_name`` entry) with no regions — an empty file, ``{}`` or a bare key — and
        return ``{}``. Default False: a map with no regions is an error (an empty or truncated file is more
        likely than an intentionally empty map).
    expected_count : int, optional
        The number of regions the caller expects; another count raises. This is the only way to detect a file
        cut exactly at a line boundary between two regions: the format has no trailer or count, so such a
        prefix is a valid, shorter file. (A block-style file cut inside a line, i.e. without its final
        newline, is always reported as truncated: every writer, Drake's and ours, ends the file with a
        newline.)

    Raises
    ------
    FileFormatError
        Not YAML, not a mapping, ``child_name`` missing, no regions (unless ``allow_empty``), a block-style
        file without its final newline (truncated), a count different from ``expected_count``, or a region
        with a missing ``ambient_dimension`` / ``A`` / ``b``, rows of the wrong length, ``len(b) != rows``,
        non-numeric or non-finite entries, or no rows.
    FileNotFoundError
        ``path`` does not exist.
    """
    import yaml

    expected_count = check_scalar(expected_count, "load_regions_yaml: expected_count", int, min_val=0,
                                  optional=True)
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    where = str(path)
    if text and not text.endswith("\n"):
        last = text.rsplit("\n", 1)[-1]
        if last[:1].isspace() or last.lstrip().startswith("-"):  # inside a block-style region: cut mid-line
            raise FileFormatError(
                f"{where}: the file ends inside a region without its final newline; it looks "
                f"truncated (last line {last.strip()[:40]!r}). Add the newline if it is complete"
            )
    try:
        data = yaml.load(text, Loader=_loader())  # noqa: S506 - a SafeLoader subclass
    except yaml.YAMLError as exc:
        raise FileFormatError(f"{where}: not valid YAML ({exc})") from exc
    if child_name is not None:
        if not isinstance(data, Mapping) or child_name not in data:
            raise FileFormatError(f"{where}: no entry {child_name!r} (child_name)")
        data = data[child_name]
        where = f"{where} [{child_name}]"
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise FileFormatError(
            f"{where}: expected a mapping of region names to regions, got {type(data).__name__}"
        )
    if not data and not allow_empty:
        what = "is empty" if not text.strip() else "holds no regions"
        raise FileFormatError(f"{where}: the file {what}; pass allow_empty=True to accept an empty map")
    out = {str(name): _parse_region(str(name), value, where) for name, value in data.items()}
    if expected_count is not None and len(out) != expected_count:
        raise FileFormatError(
            f"{where}: {len(out)} regions, expected {expected_count} (expected_count); the file "
            "may be truncated"
        )
    return out
