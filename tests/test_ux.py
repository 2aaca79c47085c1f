"""Issue 15: progress and logging, budgets, short results, clean CLI errors (the user-facing behaviour)."""

from __future__ import annotations

import io
import logging
import os
import subprocess
import sys
import time

import numpy as np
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


# --------------------------------------------------------------------------------------------- CLI: arguments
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
    (["bench", "bridging", "--seed", "-3"], ["argument --seed", ">= 0"]),
    (["bench", "bridging", "--trials", "x"], ["argument --trials", "invalid int value"]),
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


# ---------------------------------------------- plan(): budgets, Ctrl-C, progress, logging, presets, messages
def _door_world():
    from gcsbridge.collision.toys import Box, PointWorld

    world = PointWorld([0, 0], [4, 2], [Box.from_bounds([1.7, 0.0], [2.3, 0.85]),
                                        Box.from_bounds([1.7, 1.15], [2.3, 2.0])])
    return world, np.array([0.4, 0.4]), np.array([3.6, 1.6])


def _fast_bridging():
    from gcsbridge.bridging import BinaryInflationOptions, GcsBridgingOptions

    return GcsBridgingOptions(stop_when_start_goal_connected=True,
                              binary_inflation=BinaryInflationOptions(batch_size=2))


class _Clock:
    """A fake ``time`` module for gcsbridge.api: each inflation advances it by ``step`` seconds."""

    def __init__(self):
        self.now = 1000.0

    def perf_counter(self):
        return self.now


class _SlowInflator:
    """Wraps an inflator: advances ``clock`` by ``step`` per inflation; raises KeyboardInterrupt at call
    ``interrupt_at``."""

    def __init__(self, inner, clock=None, step=1.0, interrupt_at=None):
        self.inner, self.clock, self.step, self.interrupt_at, self.calls = inner, clock, step, interrupt_at, 0
        self.name = "slow"

    def inflate(self, seed, domain, *, rng=None, **kw):
        self.calls += 1
        if self.interrupt_at is not None and self.calls >= self.interrupt_at:
            raise KeyboardInterrupt
        if self.clock is not None:
            self.clock.now += self.step
        return self.inner.inflate(seed, domain, rng=rng, **kw)


def test_plan_returns_the_partial_map_when_the_budget_runs_out(monkeypatch):
    import gcsbridge.api as api
    from gcsbridge.api import PlanBudget, PlanStatus, plan
    from gcsbridge.iris.registry import make_inflator

    clock = _Clock()
    monkeypatch.setattr(api, "time", clock)  # plan's stage clock: 1 s per inflation, deterministic
    world, start, goal = _door_world()
    seeds = np.array([[2.0, 1.0], [1.0, 1.0]])  # in the door, and in the start's room
    slow = _SlowInflator(make_inflator("convex", world), clock)
    res = plan(checker=world, start=start, goal=goal, seeds=seeds, inflator=slow,
               bridging_options=_fast_bridging(), budget=PlanBudget(total=1.5), rng=0)
    # start and goal are inflated at t = 0 and 1; the door seed is dropped at t = 2 >= 1.5; no time left to
    # bridge
    assert res.status is PlanStatus.BUDGET_EXHAUSTED and not res.success
    assert res.stopped_in == "bridge" and "bridge budget exhausted" in res.message
    assert slow.calls == 2 and len(res.regions) == 2 and res.num_components_initial == 2
    assert res.graph.region_containing(start) is not None and res.graph.region_containing(goal) is not None
    assert res.trajectory is None and res.bridging == ()
    assert "BUDGET_EXHAUSTED" in repr(res) and "stopped_in='bridge'" in repr(res)
    # no region yet for the goal: stopped in the inflate stage, saying so
    res = plan(checker=world, start=start, goal=goal,
               inflator=_SlowInflator(make_inflator("convex", world), clock), budget=PlanBudget(inflate=0.5),
               rng=0)
    assert res.status is PlanStatus.BUDGET_EXHAUSTED and res.stopped_in == "inflate"
    assert "no region yet contains the goal" in res.message and len(res.regions) == 1


def test_plan_returns_the_partial_result_on_ctrl_c():
    from gcsbridge.api import PlanStatus, plan
    from gcsbridge.bridging import BridgingStatus
    from gcsbridge.iris.registry import make_inflator

    world, start, goal = _door_world()
    # calls 1-2 inflate the start and goal regions; call 3 (the first bridge inflation) is "Ctrl-C"
    res = plan(checker=world, start=start, goal=goal, inflator=_SlowInflator(make_inflator("convex", world),
               interrupt_at=3), bridging_options=_fast_bridging(), rng=0)
    assert res.status is PlanStatus.INTERRUPTED and res.stopped_in == "bridge"
    assert len(res.regions) == 2 and res.num_components_initial == 2
    assert len(res.bridging) == 1 and res.bridging[0].status is BridgingStatus.INTERRUPTED
    assert "interrupted (Ctrl-C) in bridge" in res.message
    # Ctrl-C while the initial map is inflated
    res = plan(checker=world, start=start, goal=goal, inflator=_SlowInflator(make_inflator("convex", world),
               interrupt_at=2), rng=0)
    assert res.status is PlanStatus.INTERRUPTED and res.stopped_in == "inflate" and len(res.regions) == 1
    with pytest.raises(KeyboardInterrupt):
        plan(checker=world, start=start, goal=goal, inflator=_SlowInflator(make_inflator("convex", world),
             interrupt_at=3), bridging_options=_fast_bridging(), rng=0, catch_interrupt=False)


def test_plan_logs_every_stage_and_shows_progress(caplog, capsys):
    from gcsbridge.api import plan

    world, start, goal = _door_world()
    with caplog.at_level(logging.INFO, logger="gcsbridge"):
        res = plan(checker=world, start=start, goal=goal, inflator="convex",
                   bridging_options=_fast_bridging(), rng=0, progress=True)
    assert res.success
    names = {r.name for r in caplog.records}
    assert {"gcsbridge.plan", "gcsbridge.inflate", "gcsbridge.bridge", "gcsbridge.trajopt"} <= names
    text = "\n".join(r.getMessage() for r in caplog.records)
    assert "region 1 inflated" in text and "region 2 inflated" in text  # heartbeat per region
    assert "pairs tried" in text and "components" in text  # heartbeat per pair
    assert "inflation batch" in text
    import re

    assert re.search(r"region 2 inflated \(seed 2/2\), \d+ s \(budget \d+ s\)", text)  # elapsed / budget
    err = capsys.readouterr().err
    assert err.startswith("plan ") and "plan: success" in err  # the display: first line at once, final state


def test_presets_and_budgets_are_documented_objects():
    from gcsbridge.api import DEFAULT_BUDGET, PRESETS, PlanBudget, plan, plan_preset
    from gcsbridge.errors import InvalidInputError

    assert PRESETS == ("fast", "paper")
    fast, paper = plan_preset("fast"), plan_preset("paper")
    assert fast.iris_zo_options["num_particles"] == 200 and paper.iris_zo_options == {}
    assert fast.budget.total < paper.budget.total and fast.bridging_options.max_time == 120.0
    assert DEFAULT_BUDGET.total == 600.0 and PlanBudget.unlimited().total is None
    doc = " ".join(plan.__doc__.split())  # the default budgets are named in plan's docstring
    assert "DEFAULT_BUDGET` (600 s in total; inflate 300 s, bridge 300 s, trajopt 300 s, repair 120 s)" in doc
    with pytest.raises(InvalidInputError, match="preset"):
        plan_preset("fastest")
    with pytest.raises(InvalidInputError, match="PlanBudget.bridge"):
        PlanBudget(bridge=-1)
    world, start, goal = _door_world()
    with pytest.raises(InvalidInputError, match="budget"):
        plan(checker=world, start=start, goal=goal, budget=-5)
    res = plan(checker=world, start=start, goal=goal, inflator="convex", preset="fast", budget=100, rng=0)
    assert res.success and res.budget.total == 100 and res.budget.bridge == fast.budget.bridge


def test_plan_errors_name_what_the_user_passed():
    from gcsbridge.api import plan
    from gcsbridge.errors import InCollisionError, InvalidInputError

    world, start, goal = _door_world()
    wall = np.array([2.0, 0.3])
    with pytest.raises(InCollisionError, match="plan: the goal \\[2.0, 0.3\\] is in collision"):
        plan(checker=world, start=start, goal=wall, inflator="convex")
    with pytest.raises(InCollisionError, match="plan: the goals\\[1\\]"):
        plan(checker=world, start=start, goals=[goal, wall], inflator="convex")
    with pytest.raises(InCollisionError, match="plan: the start"):
        plan(checker=world, start=wall, goal=goal, inflator="convex")
    with pytest.raises(InvalidInputError, match="^start must have dimension 2, got 6"):
        plan(checker=world, start=np.zeros(6), goal=goal)
    with pytest.raises(InvalidInputError, match="^goal must have dimension 2"):
        plan(checker=world, start=start, goal=np.zeros(3))


# ---------------------------------------------------------------------------------------------- short results
def _check_short(obj, *, max_lines=30):
    from gcsbridge._repr import MAX_REPR

    r = repr(obj)
    assert "\n" not in r and len(r) <= MAX_REPR, (type(obj).__name__, len(r), r[:300])
    assert "array(" not in r and "np.float64" not in r, r[:300]
    if hasattr(obj, "summary"):
        s = obj.summary()
        assert isinstance(s, str) and 1 <= len(s.splitlines()) <= max_lines and "array(" not in s, s
    return r


def test_every_result_of_a_plan_prints_on_one_screen():
    from gcsbridge.api import plan

    world, start, goal = _door_world()
    res = plan(
        checker=world, start=start, goal=goal, inflator="convex", bridging_options=_fast_bridging(), rng=0
    )
    r = _check_short(res)
    assert r.startswith("PlanResult(status=SUCCESS") and "regions=3 (2 initial, +1)" in r
    b = res.bridging[0]
    for obj in (b, b.times, b.iterations, b.pair_log[0], b.pair_log[0].inflation, res.trajopt,
                res.verification):
        _check_short(obj)
    assert repr(b.times).count(" s") == 4 and "e-0" not in repr(b.times)  # rounded seconds, no raw floats
    assert "GcsBridgingResult(status=START_GOAL_CONNECTED" in repr(b) or "status=CONNECTED" in repr(b)
    assert "cost" in res.summary() and "bridging leg 0" in res.summary()


def test_plots_of_results(tmp_path):
    from gcsbridge.api import plan
    from gcsbridge.viz.plots import artists_with_gid

    world, start, goal = _door_world()
    res = plan(checker=world, start=start, goal=goal, inflator="convex", bridging_options=_fast_bridging(),
               rng=0)
    ax = res.plot()
    assert artists_with_gid(ax, "trajectory") and artists_with_gid(ax, "region:")
    ax = res.bridging[0].plot()
    assert artists_with_gid(ax, "bridge-path")
    ax.figure.savefig(tmp_path / "b.png")
    # a 7-D trajectory: joint values against time
    from gcsbridge.gcs.trajectory import Trajectory

    traj = Trajectory.from_polyline(np.linspace(np.zeros(7), np.ones(7), 5), order=1)
    from gcsbridge.viz.plots import plot_joint_trajectory

    ax = plot_joint_trajectory(traj, lower=-np.ones(7), upper=np.ones(7))
    assert len(artists_with_gid(ax, "joint:")) == 7 and ax.get_xlabel() == "time (s)"


def test_trajopt_warns_when_the_time_term_has_no_velocity_bounds(caplog):
    import warnings

    from gcsbridge.gcs import GcsTrajoptOptions, solve_gcs_trajopt
    from gcsbridge.sets import HPolyhedron

    regions = [HPolyhedron.from_box([0, 0], [2, 1]), HPolyhedron.from_box([1, 0], [3, 3])]
    with pytest.warns(UserWarning, match="no velocity bounds"):
        res = solve_gcs_trajopt(regions, [0.5, 0.5], [2.5, 2.5])
    assert res.trajectory.duration < 1e-3  # what the warning is about: T collapses to ~h_min
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bounded = solve_gcs_trajopt(regions, [0.5, 0.5], [2.5, 2.5],
                                    options=GcsTrajoptOptions(velocity_lower=-1.0, velocity_upper=1.0))
        solve_gcs_trajopt(regions, [0.5, 0.5], [2.5, 2.5], options=GcsTrajoptOptions(time_weight=0.0))
    assert bounded.trajectory.duration >= 2.0 - 1e-6  # |dq|_inf = 2 at speed <= 1
    _check_short(bounded)


def test_every_other_result_type_prints_on_one_screen(tmp_path):
    from gcsbridge.bench import harness
    from gcsbridge.bridging.initial_map import build_initial_map
    from gcsbridge.bridging.connect import direct_line
    from gcsbridge.demo import foundation_stage
    from gcsbridge.iris.zo import IrisZoOptions, iris_zo
    from gcsbridge.iris.registry import make_inflator
    from gcsbridge.overlap import witness_points
    from gcsbridge.rrt import rrt_connect
    from gcsbridge.sets import HPolyhedron
    from gcsbridge.viz.plots import artists_with_gid

    world, start, goal = _door_world()
    dom = HPolyhedron.from_box(world.lower, world.upper)
    iz = iris_zo(start, dom, world, options=IrisZoOptions(max_iterations=1, num_particles=100), rng=0)
    r = _check_short(iz)
    assert r.startswith("IrisZoResult(status=") and "certified=" in r
    for obj in (iz.certificate, iz.certificate.timings, iz.certificate.rounds[0]):
        _check_short(obj)
    assert artists_with_gid(iz.plot(), "region:")
    rr = rrt_connect(start, goal, world, lower=world.lower, upper=world.upper, rng=0)
    assert _check_short(rr).startswith("RRTConnectResult(status=SUCCESS")
    _check_short(rr.trees[0])
    assert artists_with_gid(rr.plot(), "bridge-path")
    _check_short(direct_line(start, start + 0.1, world))
    init = build_initial_map(world, start, goal, make_inflator("convex", world), num_random_seeds=2, rng=0)
    _check_short(init)
    _check_short(init.inflations[0])
    _check_short(witness_points(init.regions[0], init.regions[1]))
    rep = harness.run_sweep("ux", harness.synthetic_trial, {"seed": 0}, trials=2, units=["a"], out=tmp_path,
                            progress=False)
    _check_short(rep)
    _check_short(foundation_stage(verbose=False))


def test_witness_points_names_itself_and_the_empty_argument():
    from gcsbridge.errors import EmptySetError
    from gcsbridge.overlap import witness_points
    from gcsbridge.sets import HPolyhedron

    empty = HPolyhedron(np.array([[1.0, 0.0], [-1.0, 0.0]]), np.array([-1.0, -1.0]))
    box = HPolyhedron.from_box([0, 0], [1, 1])
    with pytest.raises(EmptySetError, match="^witness_points: region_a \\(the first set\\) is empty"):
        witness_points(empty, box)
    with pytest.raises(EmptySetError, match="^witness_points: region_b \\(the second set\\) is empty"):
        witness_points(box, empty)


def test_prints_do_not_garble_the_terminal_progress_line(monkeypatch):
    import sys as _sys

    from gcsbridge.progress import show_progress

    err, out = _Tty(), io.StringIO()
    monkeypatch.setattr(_sys, "stdout", out)
    with show_progress("demo", stream=err, tick=None):
        print("a line of results")
    assert _sys.stdout is out and out.getvalue() == "a line of results\n"
    assert "\r\x1b[K" in err.getvalue()  # the progress line was erased before the print


def test_demo_cli_shows_progress_on_stderr(tmp_path):
    proc = _cli("demo", "--stage", "foundation", "--no-figures", timeout=300)
    assert proc.returncode == 0 and "gcsbridge demo" in proc.stdout
    assert proc.stderr.startswith("gcsbridge demo ")  # the progress line, drawn at once
    quiet = _cli("demo", "--stage", "foundation", "--no-figures", "--no-progress", timeout=300)
    assert quiet.returncode == 0 and quiet.stderr == ""


def test_iris_zo_heartbeat_moves_the_progress_line_inside_one_inflation():
    from gcsbridge.iris.zo import IrisZoOptions, iris_zo
    from gcsbridge.progress import show_progress
    from gcsbridge.sets import HPolyhedron

    world, start, _ = _door_world()
    seen = []
    with show_progress("x", stream=io.StringIO(), tick=None) as bar:
        orig = bar.heartbeat
        bar.heartbeat = lambda note: (seen.append(note), orig(note))
        iris_zo(start, HPolyhedron.from_box(world.lower, world.upper), world,
                options=IrisZoOptions(max_iterations=1, num_particles=100), rng=0)
    assert seen and all(s.startswith("iris_zo: iteration 1, round ") for s in seen)


def test_unknown_command_is_one_line():
    _one_line_error(_cli("foo", timeout=60), "invalid choice: 'foo'")
    _one_line_error(_cli("bench", "bridging", "--bogus", timeout=60), "unrecognized arguments: --bogus")


def test_plan_result_plot_of_an_arm_is_a_joint_space_plot():
    import dataclasses

    from gcsbridge.api import plan
    from gcsbridge.gcs.trajectory import Trajectory
    from gcsbridge.graph import RegionGraph
    from gcsbridge.sets import HPolyhedron
    from gcsbridge.viz.plots import artists_with_gid

    world, start, goal = _door_world()
    res = plan(checker=world, start=start, goal=goal, inflator="convex", bridging_options=_fast_bridging(),
               rng=0)
    box = HPolyhedron.from_box(-np.ones(7), np.ones(7))
    arm = dataclasses.replace(
        res,
        graph=RegionGraph([box]),
        regions=(box,),
        trajectory=Trajectory.from_polyline(np.linspace(-0.5 * np.ones(7), 0.5 * np.ones(7), 4), order=1),
    )

    class Limits:
        lower, upper = -np.ones(7), np.ones(7)

    ax = arm.plot(checker=Limits())
    assert len(artists_with_gid(ax, "joint:")) == 7 and ax.get_xlabel() == "time (s)"
    _check_short(arm)


def test_initial_map_logs_on_the_inflate_stage_logger(caplog):
    from gcsbridge.bridging.initial_map import build_initial_map
    from gcsbridge.iris.registry import make_inflator

    world, start, goal = _door_world()
    with caplog.at_level(logging.INFO, logger="gcsbridge.inflate"):
        build_initial_map(world, start, goal, make_inflator("convex", world), num_random_seeds=2, rng=0)
    text = [r.getMessage() for r in caplog.records if r.name == "gcsbridge.inflate"]
    assert any("start and goal regions inflated" in t for t in text)
    assert any(t.startswith("initial map: ") and "components" in t for t in text)


def test_repair_results_print_on_one_screen():
    """A plan whose first trajectory collides (regions overlapping inside an obstacle) and gets repaired."""
    from gcsbridge.api import plan
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.gcs import GcsTrajoptOptions
    from gcsbridge.sets import HPolyhedron

    world = PointWorld([0, 0], [1, 1], [Box.from_bounds([0.45, 0.3], [0.55, 0.7])])
    regions = [HPolyhedron.from_box([0, 0], [0.6, 1]), HPolyhedron.from_box([0.4, 0], [1, 1]),
               HPolyhedron.from_box([0.3, 0.75], [0.7, 1])]
    res = plan(checker=world, start=[0.1, 0.5], goal=[0.9, 0.5], regions=regions, inflator="convex", rng=0,
               trajopt_options=GcsTrajoptOptions(order=1, velocity_lower=-1.0, velocity_upper=1.0))
    assert (
        res.repair is not None
        and res.initial_verification is not None
        and not res.initial_verification.success
    )
    r = _check_short(res.repair)
    assert r.startswith("RepairResult(status=")
    _check_short(res.initial_verification)
    for obj in (*res.repair.rounds, *res.repair.planes, *res.repair.patches):
        _check_short(obj)
    assert "repair: " in res.summary()
