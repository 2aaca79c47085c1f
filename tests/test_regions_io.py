"""Tests of the Drake-compatible IRIS-region YAML files (gcsbridge.regions_io)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gcsbridge import load_regions_yaml, save_regions_yaml
from gcsbridge.errors import FileFormatError, InvalidInputError
from gcsbridge.regions_io import dump_regions_yaml, format_float
from gcsbridge.sets import HPolyhedron

from strategies import polytopes

GOOD = """\
a_third:
  ambient_dimension: 2
  A:
    - [0.1234567890123, 0.3333333333333333]
  b: [0.6666666666666666]
box:
  ambient_dimension: 2
  A:
    - [1.0, 0.0]
    - [0.0, 1.0]
    - [-1.0, -0.0]
    - [-0.0, -1.0]
  b: [1.0, 0.5, 1.0, 2.0]
"""


def test_drake_documented_example_round_trips_byte_for_byte(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text(GOOD)
    regions = load_regions_yaml(p)
    assert list(regions) == ["a_third", "box"]
    np.testing.assert_array_equal(regions["box"].b, [1.0, 0.5, 1.0, 2.0])
    assert np.signbit(regions["box"].A[2, 1])  # -0.0 kept
    q = tmp_path / "out.yaml"
    save_regions_yaml(q, regions)
    assert q.read_text() == GOOD


def test_float_format_always_has_a_dot():
    assert format_float(1e-20) == "1.e-20" and format_float(1e300) == "1.e+300"
    assert format_float(-0.0) == "-0.0" and format_float(3.0) == "3.0"
    for x in (1e-20, -2.5e-7, 1e300, 123456.789, -0.0, 5e-324):
        s = format_float(x)
        assert "." in s and float(s) == x
        assert isinstance(yaml.safe_load(s), float)  # PyYAML reads it as a float, not a string
    with pytest.raises(InvalidInputError):
        format_float(float("inf"))


def test_keys_sorted_in_byte_order_and_child_name(tmp_path):
    R = HPolyhedron.from_box([0.0], [1.0])
    names = ["a", "Z", "2", "B", "10", "true", "with space", "ünï"]
    text = dump_regions_yaml({k: R for k in names})
    keys = [line[:-1] for line in text.splitlines() if not line.startswith(" ")]
    assert keys == ["10", "2", "B", "Z", "a", "true", '"with space"', '"ünï"']
    p = tmp_path / "c.yaml"
    save_regions_yaml(p, {k: R for k in names}, child_name="my_regions")
    assert p.read_text().startswith("my_regions:\n  10:\n")
    back = load_regions_yaml(p, child_name="my_regions")
    assert sorted(back) == sorted(names) and all(back[k] == R for k in names)  # "true" is a name, not a bool
    with pytest.raises(FileFormatError, match="child_name"):
        load_regions_yaml(p, child_name="other")


def test_reader_coerces_numbers_and_accepts_flow_style(tmp_path):
    p = tmp_path / "f.yaml"
    p.write_text("{r: {b: [1, 1e-3], A: [[1, 0], [-1, 0]], ambient_dimension: 2}}\n")
    r = load_regions_yaml(p)["r"]
    np.testing.assert_array_equal(r.b, [1.0, 1e-3])
    assert r.A.dtype == float
    (tmp_path / "e.yaml").write_text("")
    assert load_regions_yaml(tmp_path / "e.yaml", allow_empty=True) == {}


def test_empty_or_truncated_files_are_errors_unless_allowed(tmp_path):
    """Issue 15: an empty file, ``{}``, or a file cut inside a region raise; ``allow_empty`` accepts an empty
    map."""
    p = tmp_path / "e.yaml"
    for body in ("", "\n\n", "{}\n", "# nothing\n"):
        p.write_text(body)
        with pytest.raises(FileFormatError, match="allow_empty"):
            load_regions_yaml(p)
        assert load_regions_yaml(p, allow_empty=True) == {}
    save_regions_yaml(p, {}, child_name="kids")
    with pytest.raises(FileFormatError, match="no regions"):
        load_regions_yaml(p, child_name="kids")
    assert load_regions_yaml(p, child_name="kids", allow_empty=True) == {}
    # cut at every byte of a two-region file: either an error or the complete prefix of regions, never a
    # region with fewer rows than written; cut inside the last line (no final newline) is always an error
    full = {
        "a": HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0]),
        "b": HPolyhedron.from_box([0.5, 0.5], [2.0, 2.0]),
    }
    save_regions_yaml(p, full)
    text = p.read_text()
    q = tmp_path / "cut.yaml"
    complete_prefixes = 0
    for n in range(len(text)):
        q.write_text(text[:n])
        try:
            got = load_regions_yaml(q)
        except FileFormatError:
            continue
        assert text[:n].endswith("\n"), repr(text[:n][-30:])
        assert all(got[k] == full[k] for k in got) and list(got) == ["a"]
        complete_prefixes += 1
        with pytest.raises(FileFormatError, match="expected 2"):
            load_regions_yaml(q, expected_count=2)
    assert complete_prefixes == 1  # only the cut exactly after region "a" parses (detected by expected_count)
    assert load_regions_yaml(p, expected_count=2) == full
    # a complete one-line flow-style file without a final newline is fine
    q.write_text("{r: {b: [1.0], A: [[1.0]], ambient_dimension: 1}}")
    assert list(load_regions_yaml(q)) == ["r"]


@pytest.mark.parametrize(
    "body, message",
    [
        ("r:\n  A:\n    - [1.0]\n  b: [1.0]\n", "ambient_dimension"),
        ("r:\n  ambient_dimension: 2\n  A:\n    - [1.0]\n  b: [1.0]\n", "row 0 of A has 1 entries"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [1.0]\n  b: [1.0, 2.0]\n", "b has 2 entries"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [1.0]\n  b: [.inf]\n", "not finite"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [.nan]\n  b: [1.0]\n", "not finite"),
        ("r:\n  ambient_dimension: 1\n  A: []\n  b: []\n", "no rows"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [x]\n  b: [1.0]\n", "expected a number"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [true]\n  b: [1.0]\n", "expected a number"),
        ("r:\n  ambient_dimension: -1\n  A:\n    - [1.0]\n  b: [1.0]\n", "positive integer"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [1.0]\n", "missing entry 'b'"),
        ("r:\n  ambient_dimension: 1\n  A:\n    - [1.0]\n  b: [1.0]\n  c: 3\n", "unknown entries"),
        ("r: [1, 2]\n", "expected a mapping"),
        ("- 1\n- 2\n", "expected a mapping"),
        ("r: {ambient_dimension: 1, A: [[1.0]], b: [1.0]\n", "not valid YAML"),
    ],
)
def test_malformed_files_raise_clear_errors(tmp_path, body, message):
    p = tmp_path / "bad.yaml"
    p.write_text(body)
    with pytest.raises(FileFormatError, match=message):
        load_regions_yaml(p)


def test_failed_save_writes_nothing(tmp_path):
    p = tmp_path / "keep.yaml"
    save_regions_yaml(p, {"a": HPolyhedron.from_box([0.0], [1.0])})
    before = p.read_text()
    with pytest.raises(InvalidInputError, match="no rows"):
        save_regions_yaml(
            p, {"a": HPolyhedron.from_box([0.0], [1.0]), "z": HPolyhedron(np.zeros((0, 1)), [])}
        )
    with pytest.raises(InvalidInputError, match="HPolyhedron"):
        save_regions_yaml(p, {"a": np.eye(2)})
    with pytest.raises(InvalidInputError, match="strings"):
        save_regions_yaml(p, {3: HPolyhedron.from_box([0.0], [1.0])})
    assert p.read_text() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["keep.yaml"]  # no temporary left behind


names = st.text(
    alphabet=st.characters(codec="utf-8", exclude_categories=("Cs", "Cc")), min_size=1, max_size=12
)


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.dictionaries(names, polytopes(max_extra_faces=4), min_size=1, max_size=4), st.booleans())
def test_round_trip_is_exact(tmp_path, regions, nested):
    p = tmp_path / "rt.yaml"
    child = "kids" if nested else None
    save_regions_yaml(p, regions, child_name=child)
    back = load_regions_yaml(p, child_name=child)
    assert list(back) == sorted(regions, key=lambda s: s.encode("utf-8"))
    for k, R in regions.items():
        assert np.array_equal(back[k].A, R.A) and np.array_equal(back[k].b, R.b)
        assert np.array_equal(np.signbit(back[k].A), np.signbit(R.A))


def test_drake_cross_check(tmp_path):
    opt = pytest.importorskip("pydrake.geometry.optimization")
    rng = np.random.default_rng(0)
    ours = {
        "box": HPolyhedron.from_box([0.0, -1.0], [1.0, 2.0]),
        "10": HPolyhedron(rng.standard_normal((5, 3)), rng.uniform(0.5, 1, 5)),
        "tiny": HPolyhedron(np.array([[1e-20, -0.0], [1.0 / 3.0, 1e300]]), np.array([1.0, 2.0])),
    }
    mine = tmp_path / "ours.yaml"
    save_regions_yaml(mine, ours, child_name="regions")
    loaded = opt.LoadIrisRegionsYamlFile(str(mine), child_name="regions")
    assert sorted(loaded) == sorted(ours)
    for k, R in ours.items():
        np.testing.assert_array_equal(loaded[k].A(), R.A)
        np.testing.assert_array_equal(loaded[k].b(), R.b)
    theirs = tmp_path / "drake.yaml"
    opt.SaveIrisRegionsYamlFile(str(theirs), {k: opt.HPolyhedron(R.A, R.b) for k, R in ours.items()},
                                child_name="regions")
    back = load_regions_yaml(theirs, child_name="regions")
    assert all(back[k] == R for k, R in ours.items())
    assert theirs.read_text() == mine.read_text()  # byte-identical files
