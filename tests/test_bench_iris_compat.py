"""``gcsbridge bench iris-compat`` (Table I): formatting, bad input, results-file checks (the run itself is a
benchmark, minutes to hours in 14-D, so it is not run here)."""

from __future__ import annotations

import json

from gcsbridge.bench import iris_compat
from gcsbridge.cli import main

ROW = {"generator": "iris_zo", "label": "IRIS-ZO (gcsbridge)", "quick": True, "N_R": [25, 40], "N_V": [17, 1],
       "T_inflate_s": 120.0, "ORI": [16, 102, 28], "T_bridge_s": [60.0, 30.0, 6.0], "gcs_status": "success",
       "cost": 34.289}


def test_table1_columns_and_paper_rows():
    md = iris_compat.format_table1([ROW])
    head = md.splitlines()[0]
    for col in ("N_R init → final", "N_V init → final", "T_inflate (min)", "[O, R, I]",
                "T_bridge (min) [R + I + C]", "GCS cost L + T"):
        assert col in head
    assert ("| IRIS-ZO (gcsbridge) (quick) | 25 → 40 | 17 → 1 | 2.00 | 16, 102, 28 | 1.00 + 0.50 + 0.10 | "
            "34.29") in md
    assert "| paper: IRIS-NP2 | 24 → 28 | 6 → 1 | 180.35 | 4, 7, 4 | 0.73 + 106.40 + 0.20 | 19.26 |" in md
    assert set(iris_compat.available()) <= set(iris_compat.INFLATORS) and "iris_zo" in iris_compat.available()


def test_bad_input(tmp_path, capsys):
    assert main(["bench", "iris-compat", "--inflators", "iris_np", "--out", str(tmp_path)]) == 2
    assert "unknown region generator ['iris_np']" in capsys.readouterr().err
    (tmp_path / "table1.json").write_text(
        json.dumps({"config_hash": "other", "config": {"seed": 9}, "rows": []}))
    before = (tmp_path / "table1.json").read_bytes()
    assert main(["bench", "iris-compat", "--inflators", "iris_zo", "--out", str(tmp_path)]) == 2
    assert "another configuration" in capsys.readouterr().err
    assert (tmp_path / "table1.json").read_bytes() == before
    (tmp_path / "table1.json").write_text("{not json")
    assert main(["bench", "iris-compat", "--inflators", "iris_zo", "--out", str(tmp_path)]) == 2
    assert "corrupt" in capsys.readouterr().err


# --- the GCS stage on a saved map: ours beside Drake's GcsTrajectoryOptimization (bench gcs --map) --------

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from gcsbridge.bench import gcs as bench_gcs  # noqa: E402
from gcsbridge.collision.base import BatchCollisionChecker  # noqa: E402
from gcsbridge.errors import FileFormatError, InvalidInputError  # noqa: E402
from gcsbridge.gcs import GcsTrajoptOptions  # noqa: E402
from gcsbridge.sets import HPolyhedron  # noqa: E402

# An L-shaped 2-D map: A (bottom), B (right column), C (top); q0 in A, q1 in B only, q2 in C. Every path from
# A to C climbs through B (x in [1.5, 2.5]).
BOXES = [([0.0, 0.0], [2.0, 1.0]), ([1.5, 0.0], [2.5, 3.0]), ([0.0, 2.5], [2.5, 3.0])]
WAYPOINTS = np.array([[0.2, 0.5], [2.0, 2.0], [0.2, 2.8]])


class _Boxes(BatchCollisionChecker):
    """Obstacles given as axis-aligned boxes (an oracle independent of the GCS code)."""

    def __init__(self, boxes):
        super().__init__([-1.0, -1.0], [4.0, 4.0], resolution=0.02)
        self.boxes = [(np.asarray(lo), np.asarray(hi)) for lo, hi in boxes]

    def _are_free(self, Q):
        hit = np.zeros(len(Q), bool)
        for lo, hi in self.boxes:
            hit |= np.all((Q >= lo) & (Q <= hi), axis=1)
        return ~hit


def _map():
    regions = [HPolyhedron.from_box(lo, hi) for lo, hi in BOXES]
    return regions, [(0, 1), (1, 2)]


def _opts():
    return GcsTrajoptOptions(order=3, velocity_lower=(-1.0, -1.0), velocity_upper=(1.0, 1.0))


def test_gcs_map_file_round_trip_and_bad_input(tmp_path):
    regions, edges = _map()
    path = bench_gcs.save_gcs_map(tmp_path / "m.npz", regions, edges, WAYPOINTS, velocity_lower=[-1, -1],
                                  velocity_upper=[1, 1], meta={"order": 3, "scene": "toy"})
    m = bench_gcs.load_gcs_map(path)
    assert len(m.regions) == 3 and m.edges == edges and m.meta == {"order": 3, "scene": "toy"}
    for R, S in zip(regions, m.regions):
        assert np.array_equal(R.A, S.A) and np.array_equal(R.b, S.b)
    assert np.array_equal(m.waypoints, WAYPOINTS) and np.array_equal(m.velocity_upper, [1.0, 1.0])
    with pytest.raises(InvalidInputError, match="waypoints"):
        bench_gcs.save_gcs_map(tmp_path / "x.npz", regions, edges, WAYPOINTS[:1])
    with pytest.raises(InvalidInputError, match="edges"):
        bench_gcs.save_gcs_map(tmp_path / "x.npz", regions, [(0, 3)], WAYPOINTS)
    np.savez(tmp_path / "other.npz", a=np.zeros(2))
    with pytest.raises(FileFormatError, match="not a gcsbridge-gcs-map-1 file"):
        bench_gcs.load_gcs_map(tmp_path / "other.npz")


def test_compare_waypoint_gcs_ours_only_restores_and_verifies():
    from gcsbridge.gcs import relaxation

    regions, edges = _map()
    before = (relaxation.GcsConvexProgram.__init__, relaxation.GcsConvexProgram.solve)
    free = _Boxes([([0.0, 1.1], [1.4, 2.4])])  # in no region
    rec = bench_gcs.compare_waypoint_gcs(regions, edges, WAYPOINTS, _opts(), checker=free, drake=False)
    # wrappers removed
    assert (relaxation.GcsConvexProgram.__init__, relaxation.GcsConvexProgram.solve) == before
    o = rec["ours"]
    assert o["status"] == "SUCCESS" and o["verified"] is True and rec["num_legs"] == 2 and "drake" not in rec
    paths = [leg["region_path"] for leg in o["legs"]]
    assert paths == [[0, 1], [1, 2]]  # the only region paths
    assert o["relaxation_cost"] <= o["cost"] + 1e-6
    # the cost is at least the straight-line L + T lower bound of each leg
    # (|v| <= 1 per axis: T >= max |dq_i|)
    lb = sum(np.linalg.norm(b - a) + np.max(np.abs(b - a)) for a, b in zip(WAYPOINTS[:-1], WAYPOINTS[1:]))
    assert o["cost"] >= lb - 1e-6
    for k in ("relaxation_solve", "restrictions", "setup"):
        assert o["stages"][k]["calls"] >= 1 and o["stages"][k]["cpu_s"] >= 0
    blocked = _Boxes([([1.4, 1.5], [2.6, 1.6])])  # across the only way from A to C
    assert bench_gcs.compare_waypoint_gcs(regions, edges, WAYPOINTS, _opts(), checker=blocked,
                                          drake=False)["ours"]["verified"] is False


def test_bench_gcs_map_against_drake(tmp_path, capsys):
    pytest.importorskip("pydrake")
    from gcsbridge.cli import main as cli

    regions, edges = _map()
    rec = bench_gcs.compare_waypoint_gcs(regions, edges, WAYPOINTS, _opts(), checker=_Boxes([([0.0, 1.1],
                                                                                              [1.4, 2.4])]))
    o, d = rec["ours"], rec["drake"]
    assert d["success"] and d["verified"] is True and o["verified"] is True
    for mine, theirs in zip(o["legs"], d["legs"]):  # Drake is the oracle: same path, same cost
        assert mine["region_path"] == theirs["region_path"]
        assert mine["cost"] == pytest.approx(theirs["cost"], rel=1e-5, abs=1e-6)
        assert mine["relaxation_cost"] == pytest.approx(theirs["relaxation_cost"], rel=1e-4, abs=1e-5)
    assert rec["ratio_cpu"] == pytest.approx(o["cpu_s"] / d["cpu_s"])
    # Drake's step-by-step run (relaxation, SamplePaths, restrictions) finds SolvePath's answer
    for leg in d["legs"]:
        steps = leg["relaxation_run"]
        assert steps["rounding_paths"] >= 1 and steps["rounding_cpu_s"] >= 0
        assert min(steps["restriction_costs"]) == pytest.approx(leg["cost"], rel=1e-6)
    assert d["rounding_cpu_s"] == pytest.approx(
        sum(leg["relaxation_run"]["rounding_cpu_s"] for leg in d["legs"]))
    assert all(c["iterations"] > 0 for c in o["clarabel"])
    assert sum(c["stage"] == "relaxation_solve" for c in o["clarabel"]) == 2  # one relaxation per leg
    assert {c["stage"] for c in o["clarabel"]} == {"relaxation_solve", "restrictions"}
    path = bench_gcs.save_gcs_map(tmp_path / "m.npz", regions, edges, WAYPOINTS, velocity_lower=[-1, -1],
                                  velocity_upper=[1, 1], meta={"order": 3})
    assert cli(["bench", "gcs", "--map", str(path), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "| ours / Drake |" in out and "leg 1:" in out
    saved = json.loads((tmp_path / "out" / "gcs_map.json").read_text())
    assert saved["num_legs"] == 2 and saved["drake"]["success"] and saved["ratio_cpu"] > 0
    np.savez(tmp_path / "bad.npz", a=np.zeros(1))
    assert cli(["bench", "gcs", "--map", str(tmp_path / "bad.npz")]) == 2
    assert "not a gcsbridge-gcs-map-1 file" in capsys.readouterr().err


# --- Table I over several sittings (checkpoint, resume), on a 2-D toy so it runs in seconds -----------------

from gcsbridge.collision.toys import Box, PointWorld  # noqa: E402


def _toy_problem() -> iris_compat.Table1Problem:
    """Three rooms of ``[0, 1]^2`` (walls at x = 1/3 open at the top, x = 2/3 open at the bottom), seeds in
    each: three components, two pairs to bridge at least."""
    walls = [Box([0.33, 0.42], [0.03, 0.42]), Box([0.66, 0.58], [0.03, 0.42])]
    world = PointWorld([0.0, 0.0], [1.0, 1.0], walls, resolution=0.01)
    seeds = np.array([[0.15, 0.2], [0.5, 0.5], [0.85, 0.8], [0.15, 0.6], [0.85, 0.3]])
    return iris_compat.Table1Problem("toy-wall", world, tuple(seeds[:4]), seeds, np.array([1.0, 1.0]))


def _same_regions(Rs, Ss) -> bool:
    return len(Rs) == len(Ss) and all(np.array_equal(R.A, S.A) and np.array_equal(R.b, S.b)
                                      for R, S in zip(Rs, Ss))


def test_checkpoint_round_trip_and_bad_files(tmp_path):
    regions = [HPolyhedron.from_box([0, 0], [1, 1]), HPolyhedron.from_box([0.5, 0], [2, 1])]
    seeds = [np.array([0.5, 0.5]), np.array([1.0 / 3.0, 0.1])]
    meta = {"phase": "bridging", "failed_pairs": [[0, 1]], "x": 0.1}
    path = iris_compat.save_checkpoint(tmp_path / "c.npz", regions, seeds, meta)
    ck = iris_compat.load_checkpoint(path)
    assert _same_regions(regions, ck.regions) and ck.meta == meta
    assert all(np.array_equal(a, b) for a, b in zip(seeds, ck.seeds))
    with pytest.raises(InvalidInputError, match="2 regions but 1 seeds"):
        iris_compat.save_checkpoint(tmp_path / "d.npz", regions, seeds[:1], meta)
    assert not (tmp_path / "d.npz").exists()
    np.savez(tmp_path / "other.npz", a=np.zeros(2))
    with pytest.raises(FileFormatError, match="not a gcsbridge-table1-checkpoint/1 file"):
        iris_compat.load_checkpoint(tmp_path / "other.npz")
    (tmp_path / "torn.npz").write_bytes(path.read_bytes()[:200])
    with pytest.raises(FileFormatError, match="unreadable"):
        iris_compat.load_checkpoint(tmp_path / "torn.npz")


def test_initial_inflations_resume_exactly_after_an_interrupt(tmp_path, monkeypatch):
    """A stop during the initial inflations loses only the seed in progress; the resumed map is, bit for bit,
    the one of an uninterrupted run (each seed has its own stream)."""
    prob = _toy_problem()
    whole = iris_compat.run_generator("iris_zo", quick=True, gcs=False, progress=False, problem=prob,
                                      checkpoint=tmp_path / "whole.npz", sitting_pairs=1)
    first = iris_compat.load_checkpoint(tmp_path / "whole.npz").regions[:whole["N_R"][0]]

    from gcsbridge.iris.zo import IrisZoInflator

    real = IrisZoInflator.inflate
    calls = []

    def stop_at_third(self, *a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return real(self, *a, **k)

    monkeypatch.setattr(IrisZoInflator, "inflate", stop_at_third)
    ck = tmp_path / "cut.npz"
    with pytest.raises(KeyboardInterrupt):
        iris_compat.run_generator("iris_zo", quick=True, gcs=False, progress=False, problem=prob,
                                  checkpoint=ck)
    saved = iris_compat.load_checkpoint(ck)
    assert saved.meta["phase"] == "initial" and [r["index"] for r in saved.meta["initial"]] == [0, 1]
    monkeypatch.setattr(IrisZoInflator, "inflate", real)
    iris_compat.run_generator("iris_zo", quick=True, gcs=False, progress=False, problem=prob, checkpoint=ck,
                              sitting_pairs=1)
    resumed = iris_compat.load_checkpoint(ck)
    assert [r["index"] for r in resumed.meta["initial"]] == list(range(len(prob.seeds)))
    assert _same_regions(first, resumed.regions[:len(first)])


def test_bridging_over_sittings_never_retries_a_failed_pair(tmp_path, monkeypatch):
    import gcsbridge.gcs as gcs_pkg

    captured = []
    real_solve = gcs_pkg.solve_gcs_trajopt

    def capture(*a, **k):  # keep the GCS trajectory for the independent check below
        out = real_solve(*a, **k)
        captured.append(out.trajectory)
        return out

    monkeypatch.setattr(gcs_pkg, "solve_gcs_trajopt", capture)
    prob = _toy_problem()
    ck = tmp_path / "ck.npz"
    rows = []
    for _ in range(30):
        rows.append(iris_compat.run_generator("iris_zo", quick=True, progress=False, problem=prob,
                                              checkpoint=ck, sitting_pairs=1))
        if rows[-1]["complete"]:
            break
    row = rows[-1]
    assert row["complete"] and all(not r["complete"] for r in rows[:-1])
    assert row["N_V"][0] >= 2, "the toy must start disconnected"
    sit = row["sittings"]
    assert len(sit) == len(rows) and all(s["pairs"] <= 1 for s in sit)
    assert row["ORI"][0] == sum(s["pairs"] for s in sit)
    failed_before: set[tuple[int, int]] = set()
    for s in sit:  # a pair that failed in an earlier sitting is never tried again
        for i, j, outcome, cut in s["pairs_tried"]:
            assert (min(i, j), max(i, j)) not in failed_before
            if outcome != "bridged" and not cut:
                failed_before.add((min(i, j), max(i, j)))
    assert row["bridging_status"] in ("connected", "no_untried_pairs")
    final = iris_compat.load_checkpoint(ck)
    assert final.meta["phase"] == "done" and len(final.regions) == row["N_R"][1]
    if row["bridging_status"] == "connected":
        assert row["N_V"][1] == 1 and row["gcs_status"] == "success" and row["cost"] > 0
        # the row's dense re-check agrees with plain box tests on 20,000 points of the trajectory itself
        ver = row["gcs_verified"]
        (traj,) = captured
        Q = traj.value(np.linspace(traj.start_time, traj.end_time, 20_000))
        inside = np.zeros(len(Q), bool)
        for lo, hi in (([0.30, 0.0], [0.36, 0.84]), ([0.63, 0.16], [0.69, 1.0])):  # the two walls
            inside |= np.all((Q >= lo) & (Q <= hi), axis=1)
        assert ver["edges"] > 0 and ver["collision_free"] == (not inside.any())
        assert ("collision-free" in iris_compat.format_table1([row])) == ver["collision_free"]
        assert "certified" not in ver  # a point world has no motion bound: no certificate
    # the finished row is returned again without new work
    again = iris_compat.run_generator("iris_zo", quick=True, progress=False, problem=prob, checkpoint=ck,
                                      sitting_pairs=1)
    assert again["sittings"] == sit and again["N_R"] == row["N_R"]
    # a checkpoint of another run is refused, and left as it was
    before = ck.read_bytes()
    with pytest.raises(InvalidInputError, match="checkpoint of another run"):
        iris_compat.run_generator("iris_zo", quick=True, seed=1, progress=False, problem=prob, checkpoint=ck)
    assert ck.read_bytes() == before


class _MachineStopped(BaseException):
    """Stands for a machine that stops without a signal: nothing in the run can catch it."""


def test_a_machine_stop_mid_sitting_loses_at_most_the_pair_in_progress(tmp_path, monkeypatch):
    """The checkpoint is rewritten after every pair attempt, so a sitting killed without Ctrl-C / SIGTERM
    resumes from its last finished pair; the resumed row adds up (pairs, regions, failed pairs skipped)."""
    from gcsbridge.iris.zo import IrisZoInflator

    prob = _toy_problem()
    ck = tmp_path / "ck.npz"
    real_save, real_inflate = iris_compat.save_checkpoint, IrisZoInflator.inflate
    saves = []

    def save(path, regions, seeds, meta):
        saves.append((len(regions), meta["sittings"][-1]["status"] if meta["sittings"] else meta["phase"]))
        return real_save(path, regions, seeds, meta)

    def inflate(self, *a, **k):  # the machine stops at the first inflation after a pair's checkpoint
        if any(st.startswith("cut off") for _, st in saves):
            raise _MachineStopped
        return real_inflate(self, *a, **k)

    monkeypatch.setattr(iris_compat, "save_checkpoint", save)
    monkeypatch.setattr(IrisZoInflator, "inflate", inflate)
    with pytest.raises(_MachineStopped):
        iris_compat.run_generator("iris_zo", quick=True, gcs=False, progress=False, problem=prob,
                                  checkpoint=ck)
    cut = iris_compat.load_checkpoint(ck)
    last = cut.meta["sittings"][-1]
    assert cut.meta["phase"] == "bridging" and last["status"] == "cut off (saved after pair 1)"
    assert last["pairs"] == 1 == len(last["pairs_tried"]) and cut.meta["ORI"][0] == 1
    n0 = cut.meta["N_R0"]
    assert cut.meta["N_V0"] == 3 and len(cut.regions) == n0 + last["regions_added"]
    assert [n for n, st in saves] == [1, 2, 3, 4, 5, 5, len(cut.regions)]  # per seed, phase, pair 1
    monkeypatch.setattr(iris_compat, "save_checkpoint", real_save)
    monkeypatch.setattr(IrisZoInflator, "inflate", real_inflate)
    row = iris_compat.run_generator("iris_zo", quick=True, gcs=False, progress=False, problem=prob,
                                    checkpoint=ck)
    assert row["complete"] and row["bridging_status"] == "connected" and row["N_V"] == [3, 1]
    sit = row["sittings"]
    assert sit[-2]["status"].startswith("cut off") and row["ORI"][0] == sum(s["pairs"] for s in sit)
    final = iris_compat.load_checkpoint(ck)
    assert row["N_R"][1] == n0 + sum(s["regions_added"] for s in sit) == len(final.regions)
    assert _same_regions(cut.regions, final.regions[:len(cut.regions)])  # pair 1's commits were kept


def test_a_finished_sitting_reports_gcs_bridgings_own_counts_and_times(tmp_path, monkeypatch):
    """[O, R, I] and R + I + C of a sitting are gcs_bridging's (its C includes the graph builds and rankings
    between pairs), not sums over the pair records that the per-pair checkpoints use."""
    import gcsbridge.bridging as bridging_pkg

    results = []
    real = bridging_pkg.gcs_bridging

    def keep(*a, **k):
        results.append(real(*a, **k))
        return results[-1]

    monkeypatch.setattr(bridging_pkg, "gcs_bridging", keep)
    row = iris_compat.run_generator("iris_zo", quick=True, gcs=False, progress=False, problem=_toy_problem(),
                                    checkpoint=tmp_path / "ck.npz")
    (res,) = results
    assert row["complete"] and len(row["sittings"]) == 1
    assert row["ORI"] == [res.iterations.outer, res.iterations.rrt, res.iterations.inflation]
    assert row["T_bridge_s"] == [res.times.rrt, res.times.inflation, res.times.connectivity]
    assert res.times.connectivity > sum(a.seconds_connectivity for a in res.pair_log)  # the ranking time


def test_a_pair_cut_by_the_sitting_budget_is_tried_again():
    from types import SimpleNamespace as NS

    from gcsbridge.bridging import BinaryInflationStatus as S

    def attempt(pair, status):
        return NS(pair=pair, inflation=None if status is None else NS(status=status))

    res = NS(failed_pairs=((0, 1), (0, 2), (1, 3)),
             pair_log=(attempt((0, 1), None), attempt((0, 2), S.PATH_EXHAUSTED),
                       attempt((1, 3), S.BUDGET_EXHAUSTED)))
    assert iris_compat.resumable_failed_pairs(res, paused=True) == [(0, 1), (0, 2)]
    assert iris_compat.resumable_failed_pairs(res, paused=False) == [(0, 1), (0, 2), (1, 3)]


def test_cli_pauses_with_code_3_and_resumes(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(iris_compat, "bimanual_problem", _toy_problem)
    argv = ["bench", "iris-compat", "--inflators", "iris_zo", "--quick", "--sitting-pairs", "1", "--no-gcs",
            "--no-progress", "--out", str(tmp_path)]
    codes = [main(argv)]
    assert codes[0] == 3 and "in progress, 1 sitting |" in (tmp_path / "table1.md").read_text()
    assert "run the same command to resume" in capsys.readouterr().out
    while codes[-1] == 3 and len(codes) < 30:
        codes.append(main(argv))
    assert codes[-1] == 0 and set(codes[:-1]) == {3}
    data = json.loads((tmp_path / "table1.json").read_text())
    (row,) = data["rows"]
    assert row["complete"] and len(row["sittings"]) == len(codes)
    assert main(argv) == 0 and "already in" in capsys.readouterr().out


def test_a_call_for_one_generator_keeps_every_row_in_table1_md(tmp_path, monkeypatch, capsys):
    """Rows are added generator by generator (one call each, possibly on other days); table1.md lists all
    rows of table1.json, and --drake-threads reaches the generator without changing the configuration."""
    seen = []

    def fake_row(name, **kw):
        seen.append((name, kw["drake_threads"]))
        return dict(ROW, generator=name, label=iris_compat.LABELS[name], quick=False, complete=True,
                    sittings=[{"status": "done"}], drake_threads=kw["drake_threads"])

    monkeypatch.setattr(iris_compat, "run_generator", fake_row)
    monkeypatch.setattr(iris_compat, "available", lambda: list(iris_compat.INFLATORS))
    base = ["bench", "iris-compat", "--no-progress", "--out", str(tmp_path)]
    assert main(base + ["--inflators", "iris_zo"]) == 0
    assert main(base + ["--inflators", "drake_iris_zo", "--drake-threads", "1"]) == 0
    md = (tmp_path / "table1.md").read_text()
    assert "| IRIS-ZO (gcsbridge) |" in md and "| IRIS-ZO (Drake) |" in md
    assert seen == [("iris_zo", None), ("drake_iris_zo", 1)]
    rows = json.loads((tmp_path / "table1.json").read_text())["rows"]
    assert [r["generator"] for r in rows] == ["iris_zo", "drake_iris_zo"] and rows[1]["drake_threads"] == 1
    assert main(base + ["--inflators", "drake_iris_zo", "--drake-threads", "2"]) == 0  # same configuration
    assert "already in" in capsys.readouterr().out and len(seen) == 2
    assert main(base + ["--inflators", "iris_zo", "--drake-threads", "0"]) == 2  # validated
