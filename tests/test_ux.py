"""Issue 15: progress and logging, budgets, short results, clean CLI errors (the user-facing behaviour)."""

from __future__ import annotations

import io
import logging
import os
import subprocess
import sys
import time

import pytest

from gcsbridge.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _cli(*args, timeout=300):
    """Run ``python -m gcsbridge.cli ARGS`` in a fresh process from the repository root."""
    return subprocess.run([sys.executable, "-m", "gcsbridge.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)


class _Tty(io.StringIO):
    """A text buffer that says it is a terminal (the display then redraws in place)."""

    def isatty(self):
        return True


def _one_line_error(proc, *needles):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    err = proc.stderr.strip()
    assert "Traceback" not in proc.stderr and "Traceback" not in proc.stdout
    assert len(err.splitlines()) == 1, err
    for n in needles:
        assert n in err, err
    return err


# ------------------------------------------------------------------------------------------------ CLI: arguments
@pytest.mark.parametrize("args, needles", [
    (["bench", "bridging", "--out", "/proc/forbidden"], ["argument --out", "/proc/forbidden"]),
    (["bench", "bridging", "--out", "README.md"], ["argument --out", "README.md", "existing file"]),
    (["bench", "bridging", "--max-time", "-1"], ["argument --max-time", "> 0", "-1"]),
    (["bench", "bridging", "--num-random-seeds", "-5"], ["argument --num-random-seeds", ">= 0", "-5"]),
    (["bench", "bridging", "--jobs", "0"], ["argument --jobs", ">= 1"]),
    (["bench", "bridging", "--trials", "0"], ["argument --trials", ">= 1"]),
    (["bench", "bridging", "--scene", "cagee"], ["argument --scene", "cagee"]),
    (["demo", "--out", "/proc/x"], ["argument --out", "/proc/x"]),
    (["demo", "--out", "README.md"], ["argument --out", "existing file"]),
    (["demo", "--robot", "panda", "--scene", "cagee"], ["argument --scene", "cagee"]),
    (["bench", "rrtc", "--max-seconds", "0"], ["argument --max-seconds", "> 0"]),
    (["bench", "iris", "--epsilon", "1.5"], ["argument --epsilon", "(0, 1)"]),
])
def test_bad_arguments_exit_2_with_one_line_naming_the_argument(args, needles, tmp_path):
    if "--out" not in args:
        args = args + ["--out", str(tmp_path / "o")]
    _one_line_error(_cli(*args, timeout=120), *needles)
    assert not (tmp_path / "o" / "results.jsonl").exists()  # nothing ran


def test_bad_arguments_fail_before_any_work(tmp_path, monkeypatch):
    """The in-process entry point refuses a bad --out before the demo computes anything."""
    import gcsbridge.demo_bridging as db

    def boom(*a, **k):
        raise AssertionError("the demo ran although --out is not writable")

    monkeypatch.setattr(db, "run_demo_2d", boom)
    target = tmp_path / "a-file"
    target.write_text("x")
    assert main(["demo", "--out", str(target)]) == 2
    assert main(["demo", "--out", str(target / "below")]) == 2


def test_help_shows_defaults_and_no_stray_positional():
    top = _cli("--help")
    assert top.returncode == 0
    assert "rest" not in top.stdout.split("positional arguments:")[1].split("options:")[0]
    assert "usage: gcsbridge {demo,bench}" in top.stdout
    h = _cli("bench", "bridging", "--help")
    assert h.returncode == 0
    text = " ".join(h.stdout.split())
    for default in ("(default: cage)", "(default: 10)", "(default: bench-results/bridging)", "(default: 0)",
                    "(default: 1)"):
        assert default in text, default
    d = " ".join(_cli("demo", "--help").stdout.split())
    assert "(default: gcsbridge-out)" in d and "(default: cage)" in d and "(default: hybrid)" in d
    # arguments without a help text still show their default
    c = " ".join(_cli("bench", "collision", "--help").stdout.split())
    assert "--repeats REPEATS (default: 3)" in c


def test_exit_status_nonzero_when_trials_raise(tmp_path, monkeypatch, capsys):
    from gcsbridge.bench import bridging as bench

    def broken_trial(config, trial, units):
        raise RuntimeError("a bug in the trial")
        yield  # pragma: no cover

    monkeypatch.setattr(bench, "bridging_trial", broken_trial)
    rc = main(["bench", "bridging", "--scene", "narrow_passage_2d", "--inflator", "convex", "--trials", "2",
               "--strategies", "direct_line", "--no-progress", "--no-figure", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 1
    assert "2 trial(s) raised" in err and "sweep.log" in err


# ------------------------------------------------------------------------------------------------ progress
def test_bench_progress_shows_before_the_first_trial_ends_and_counts_strategies(tmp_path):
    from gcsbridge.bench import harness

    seen_before_first_record = []

    def trial(config, t, units):
        seen_before_first_record.append(buf.getvalue())
        time.sleep(0.25)  # a "long step": the terminal display redraws at most 5 times a second
        logging.getLogger("gcsbridge.bridge").info("heartbeat inside trial %d", t)
        yield from harness.synthetic_trial(config, t, units)

    buf = _Tty()
    harness.run_sweep("ux", trial, {"seed": 0}, trials=2, units=["a", "b"], out=tmp_path, progress=True,
                      progress_stream=buf)
    assert "0/4" in seen_before_first_record[0]  # the bar is drawn at once, counting (trial, unit) items
    out = buf.getvalue()
    assert "4/4" in out
    assert "bridge: heartbeat inside trial" in out


def test_progress_renderer_ticks_and_heartbeats():
    from gcsbridge.progress import Progress, show_progress

    s = _Tty()
    p = Progress(None, "plan", stream=s, tick=0.05)
    p.heartbeat("inflate: region 3/10")
    time.sleep(0.3)
    p.close()
    text = s.getvalue()
    assert text.count("\r") >= 3  # the ticker redrew the line during the "long step"
    assert "inflate: region 3/10" in text and text.endswith("\n")
    buf = io.StringIO()
    with show_progress("x", enabled=True, stream=buf):
        logging.getLogger("gcsbridge.trajopt").info("solving %d regions", 5)
        logging.getLogger("gcsbridge.trajopt").debug("not shown")
    assert "trajopt: solving 5 regions" in buf.getvalue() and "not shown" not in buf.getvalue()
    quiet = io.StringIO()
    level = logging.getLogger("gcsbridge").level
    with show_progress("x", enabled=False, stream=quiet):
        logging.getLogger("gcsbridge.trajopt").info("hidden")
    assert quiet.getvalue() == ""
    assert logging.getLogger("gcsbridge").level == level
