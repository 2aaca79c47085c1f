"""``gcsbridge._validation`` (one scalar check for every option), ``gcsbridge._compat`` (retired modules)
and ``gcsbridge._timing``."""

from __future__ import annotations

import dataclasses
import math
import sys
import types
import warnings

import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge._compat import retire_module
from gcsbridge._validation import check_instance, check_options_fields, check_scalar
from gcsbridge.errors import InvalidInputError


def _expected_ok(v, kind, lo, hi, finite):
    """Oracle written from the rules in the module docstring, independently of the implementation."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    if v != v or (finite and v in (math.inf, -math.inf)):
        return False
    if kind is int and (v in (math.inf, -math.inf) or float(v) != math.floor(v)):
        return False
    return (lo is None or v >= lo) and (hi is None or v <= hi)


values = st.one_of(st.integers(-5, 5), st.floats(allow_nan=True, allow_infinity=True, width=32),
                   st.sampled_from([True, False, None, "3", 2.0, 2.5, math.inf, -math.inf]))


@given(v=values, kind=st.sampled_from([int, float]), lo=st.sampled_from([None, 0, 1]),
       hi=st.sampled_from([None, 3, 1e9]), finite=st.booleans())
def test_check_scalar_matches_the_documented_rules(v, kind, lo, hi, finite):
    ok = _expected_ok(v, kind, lo, hi, finite)
    if ok:
        out = check_scalar(v, "X.f", kind, min_val=lo, max_val=hi, finite=finite)
        assert type(out) is kind and out == v
    else:
        with pytest.raises(InvalidInputError, match=r"^X\.f must be .*, got "):
            check_scalar(v, "X.f", kind, min_val=lo, max_val=hi, finite=finite)


def test_open_bounds_optional_and_messages():
    assert check_scalar(None, "a", optional=True) is None
    with pytest.raises(InvalidInputError, match=r"a must be a finite number > 0 \(or None\), got 0"):
        check_scalar(0, "a", min_val=0, include_min=False, optional=True)
    with pytest.raises(InvalidInputError, match="must be an int >= 1, got True"):
        check_scalar(True, "n", int, min_val=1)
    assert check_scalar(1.0, "x", max_val=1.0) == 1.0
    with pytest.raises(InvalidInputError):
        check_scalar(1.0, "x", max_val=1.0, include_max=False)
    with pytest.raises(TypeError):
        check_scalar(1, "x", complex)
    assert check_instance(None, "y", int, optional=True) is None
    with pytest.raises(InvalidInputError, match="y must be of type int or str, got 1.5"):
        check_instance(1.5, "y", (int, str))


def test_check_options_fields_converts_and_names_the_class():
    @dataclasses.dataclass(frozen=True)
    class Opt:
        n: int = 3
        step: float = 0.5

        def __post_init__(self):
            check_options_fields(self, n=dict(kind=int, min_val=1), step=dict(min_val=0, include_min=False))

    o = Opt(n=4.0)
    assert o.n == 4 and type(o.n) is int
    with pytest.raises(InvalidInputError, match=r"Opt\.step must be a finite number > 0, got nan"):
        Opt(step=float("nan"))
    with pytest.raises(TypeError):
        check_options_fields(object(), n={})


def test_retired_module_warns_reexports_and_stays_callable(monkeypatch):
    pkg = types.ModuleType("_gcsb_fake_pkg")
    new = types.ModuleType("_gcsb_fake_pkg.newname")
    exec("__all__ = ['f', 'K']\ndef f(x):\n    return x + 1\nclass K: pass", new.__dict__)
    old = types.ModuleType("_gcsb_fake_pkg.f")
    for m in (pkg, new, old):
        monkeypatch.setitem(sys.modules, m.__name__, m)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        retire_module(old.__name__, new, new.f)
    assert any(issubclass(x.category, DeprecationWarning)
               and "renamed _gcsb_fake_pkg.newname" in str(x.message) for x in w)
    assert old.K is new.K and old(1) == 2 and old.__all__ == ["f", "K"]


def test_stage_clock_accumulates_against_perf_counter():
    import time

    from gcsbridge._timing import StageClock

    clock = StageClock()
    t0 = time.perf_counter()
    for _ in range(3):
        with clock("a"):
            time.sleep(0.01)
    with pytest.raises(ValueError), clock("b"):
        raise ValueError  # a stage that raises still counts its time
    clock.add("c", 2.5, count=4)
    outer = time.perf_counter() - t0
    assert clock.count("a") == 3 and 0.03 <= clock.seconds("a") <= outer
    assert clock.count("b") == 1 and clock.seconds("c") == 2.5 and clock.count("c") == 4
    assert clock.seconds("never") == 0.0 and clock.count("never") == 0 and clock.elapsed() >= outer
    assert "a=" in repr(clock)
