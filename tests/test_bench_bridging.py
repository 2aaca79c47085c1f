"""``gcsbridge bench bridging`` end to end on a 2-D toy family (fast), plus resume, bad input and Dask."""

from __future__ import annotations

import argparse
import json

import pytest

import gcsbridge.bridging as bridging_pkg
from gcsbridge.bench import bridging as bench
from gcsbridge.bench import harness
from gcsbridge.cli import main
from gcsbridge.errors import InvalidInputError, MarginError

# a 2-D narrow passage: start and goal regions on either side of a wall, 2 random seeds; fast RRT budgets
FAST = {"local_rrtc": {"n_maxiter": 3, "n_restart": 1, "rrt": {"max_iterations": 3000}}, "max_iterations": 3}
ARGS = ["bench", "bridging", "--scene", "narrow_passage_2d", "--inflator", "convex", "--num-random-seeds",
        "2", "--no-progress", "--no-figure"]


def _sweep(out, trials, strategies, **kw):
    return bench.run_bridging_sweep("narrow_passage_2d", trials=trials, strategies=strategies, seed=0,
                                    out=out, inflator="convex", num_random_seeds=2, bridging_options=FAST,
                                    progress=False, figure=kw.pop("figure", False), **kw)


def test_all_strategies_paired_on_the_same_initial_map(tmp_path):
    files = _sweep(tmp_path, 1, ["direct_line", "rrtc", "hybrid"], figure=True)
    sf = harness.read_results(tmp_path / harness.RESULTS_NAME)
    by_trial: dict[int, list[dict]] = {}
    for r in sf.results:
        by_trial.setdefault(r["trial"], []).append(r)
    assert len(sf.skips) + len(by_trial) == 1
    assert by_trial, "trial 0 was skipped: the toy protocol no longer gives it a disconnected map"
    for t, recs in by_trial.items():
        assert sorted(r["strategy"] for r in recs) == ["direct_line", "hybrid", "rrtc"]
        # paired: identical initial map for every strategy
        assert len({(r["n_regions_init"], r["n_components_init"]) for r in recs}) == 1
        for r in recs:
            assert r["n_components_init"] >= 2 and r["seconds"] >= 0
            assert r["n_regions_final"] == r["n_regions_init"] + r["delta_regions"]
            assert len(r["iterations"]) == 3 and r["status"] in {
                "connected", "start_goal_connected", "no_untried_pairs", "budget_exhausted"}
            if r["success"]:
                assert r["delta_regions"] >= 1
        dl = next(r for r in recs if r["strategy"] == "direct_line")
        assert dl["iterations"][1] == 0  # DirectLine never calls RRT-Connect
    md = files.markdown.read_text()
    assert "| point | narrow_passage_2d | RRT-C |" in md and "skipped" in md
    assert files.csv.exists() and files.figure is not None and files.figure.exists()
    # the same seed gives the same records (timings aside)
    again = _sweep(tmp_path / "again", 1, ["direct_line"])
    strip = lambda rs: sorted((r["trial"], r["n_regions_init"], r.get("delta_regions"), r.get("success"))  # noqa
                              for r in rs if r.get("strategy", "direct_line") == "direct_line")
    again_records = harness.read_results(again.markdown.parent / harness.RESULTS_NAME).records
    assert strip(again_records) == strip(sf.records)


def test_interrupted_sweep_resumes(tmp_path, monkeypatch):
    real = bridging_pkg.gcs_bridging
    calls = {"n": 0}

    def stub(*a, **kw):  # raises KeyboardInterrupt at the 2nd bridging call
        calls["n"] += 1
        if calls["n"] == 2:
            raise KeyboardInterrupt
        return real(*a, **kw)

    monkeypatch.setattr(bridging_pkg, "gcs_bridging", stub)
    with pytest.raises(KeyboardInterrupt):
        _sweep(tmp_path, 4, ["direct_line"])
    first = harness.read_results(tmp_path / harness.RESULTS_NAME)
    assert len(first.results) == 1  # one finished trial (plus any skipped ones before the interruption)
    monkeypatch.setattr(bridging_pkg, "gcs_bridging", real)
    _sweep(tmp_path, 4, ["direct_line"])
    sf = harness.read_results(tmp_path / harness.RESULTS_NAME)
    assert sorted({r["trial"] for r in sf.records}) == list(range(4))
    assert sf.records[: len(first.records)] == first.records  # earlier lines untouched
    assert len(sf.results) + len(sf.skips) == 4  # nothing run twice


def test_cli_bad_input_and_config_mismatch(tmp_path, capsys):
    assert main(["bench", "bridging", "--scene", "nowhere", "--out", str(tmp_path)]) == 2
    assert "unknown scene ['nowhere']" in capsys.readouterr().err
    assert main(["bench", "bridging", "--strategies", "rrtc,teleport", "--out", str(tmp_path)]) == 2
    assert "unknown strategy ['teleport']" in capsys.readouterr().err
    assert main(["bench", "bridging", "--inflator", "magic", "--out", str(tmp_path)]) == 2
    assert "inflator 'magic'" in capsys.readouterr().err
    out = tmp_path / "run"
    assert main(ARGS + ["--trials", "1", "--strategies", "direct_line", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "| point | narrow_passage_2d | DirectLine |" in text
    before = (out / harness.RESULTS_NAME).read_bytes()
    assert main(ARGS + ["--trials", "1", "--strategies", "direct_line", "--seed", "1", "--out",
                        str(out)]) == 2
    err = capsys.readouterr().err
    assert "another configuration" in err and "seed" in err
    # a corrupt line
    p = out / harness.RESULTS_NAME
    p.write_bytes(before + b'{"kind": "result", "trial": 5\n')
    corrupt = p.read_bytes()
    assert main(ARGS + ["--trials", "2", "--strategies", "direct_line", "--out", str(out)]) == 2
    assert "line 3" in capsys.readouterr().err and p.read_bytes() == corrupt


def test_options_from_dict():
    from gcsbridge.bridging import GcsBridgingOptions

    o = bench.options_from_dict(GcsBridgingOptions, FAST)
    assert o.local_rrtc.n_maxiter == 3 and o.local_rrtc.rrt.max_iterations == 3000 and o.max_iterations == 3
    with pytest.raises(InvalidInputError, match="no option 'nope'"):
        bench.options_from_dict(GcsBridgingOptions, {"nope": 1})
    with pytest.raises(InvalidInputError):
        bench.make_config("moon")
    with pytest.raises(InvalidInputError):
        bench.parse_strategies("rrtc,,warp")


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        files = _sweep(tmp_path, 2, ["direct_line"], executor=client.get_executor())
    recs = harness.read_results(tmp_path / harness.RESULTS_NAME).records
    assert sorted(r["trial"] for r in recs) == [0, 1]
    # The reference runs serially in this (warm) thread, after whatever it solved before: the harness resets
    # the per-thread solver caches at each trial, so trial t gives the same records wherever and after
    # whatever it runs.
    ref = _sweep(tmp_path / "serial", 2, ["direct_line"])
    strip = lambda rs: sorted((r["trial"], r["kind"], r["n_regions_init"], r.get("success")) for r in rs)  # noqa
    assert strip(recs) == strip(harness.read_results(ref.markdown.parent / harness.RESULTS_NAME).records)
    assert files.rows[0].trials + files.rows[0].skipped == 2
    json.dumps([r for r in recs])  # every record is plain JSON


# ------------------------------------------------------------------------------------------------------------
# protocol 2: the paper-calibrated seed count, dual-arm scenes, sessions
# ------------------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("scene", ["cage", "box", "table_pick", "dual_iiwa", "dual_panda"])
def test_seed_count_distribution_has_the_papers_moments(scene):
    """Sampling oracle: N_R = fixed + K has the paper's mean and std (binomial: std within 3 %)."""
    import numpy as np

    from gcsbridge.bench.summary import PAPER_INIT

    dist = bench.seed_count_distribution(scene)
    rng = np.random.default_rng(0)
    nr = dist["fixed"] + np.array([bench.draw_num_random_seeds(dist, rng) for _ in range(40000)])
    mean, std = PAPER_INIT[scene][:2]
    assert abs(nr.mean() - mean) < 0.05 * std + 0.02
    assert abs(nr.std() - std) < 0.03 * std
    assert nr.min() >= dist["fixed"]


def test_paper_seed_count_is_per_trial_and_independent_of_the_sweep_size():
    cfg = bench.make_config("cage")
    assert cfg["num_random_seeds"] == "paper" and cfg["fidelity"] == "default"
    assert cfg["inflator_options"] == {}  # iris_zo defaults = Drake's IrisZoOptions defaults
    ks = [bench._num_random_seeds(cfg, t) for t in range(40)]
    assert ks == [bench._num_random_seeds(bench.make_config("cage"), t) for t in range(40)]
    assert len(set(ks)) > 5
    assert bench.make_config("cage", quick=True)["fidelity"] == "quick"
    assert bench.make_config("cage", num_random_seeds=6)["num_random_seeds"] == 6
    assert bench.make_config("narrow_passage_2d")["num_random_seeds"] is None  # no paper numbers for toys
    with pytest.raises(InvalidInputError, match="num_random_seeds"):
        bench.make_config("cage", num_random_seeds=-1)
    with pytest.raises(InvalidInputError, match="num_random_seeds"):
        bench.make_config("cage", num_random_seeds="many")


def test_dual_arm_problems():
    import numpy as np

    iiwa = bench.make_problem("dual_iiwa", np.random.default_rng(0))
    assert iiwa.robot == "dual_iiwa14" and len(iiwa.sequence) == 4  # q0 -> q1 -> q2 -> q3
    assert iiwa.checker.are_free(np.array(iiwa.sequence)).all()
    panda = bench.make_problem("dual_panda", np.random.default_rng(1))
    assert panda.robot == "dual_panda" and len(panda.sequence) == 2 and panda.checker.dim == 14
    assert panda.checker.are_free(np.array(panda.sequence)).all()
    assert "dual_iiwa" in bench.parse_scenes("dual_iiwa,dual_panda")


def test_sequence_initial_map_and_legs_on_a_toy(tmp_path):
    """Three milestones on the 2-D narrow passage: every milestone in a region; legs bridged in turn."""
    import numpy as np

    from gcsbridge.iris.registry import make_inflator

    p = bench.make_problem("narrow_passage_2d", np.random.default_rng(0))
    mid = np.array(p.start) * 0.5 + np.array(p.goal) * 0.5
    free = p.checker.are_free(np.array([mid]))[0]
    ms = (p.start, p.goal, p.start) if not free else (p.start, mid, p.goal)
    inflator = make_inflator("convex", p.checker)
    init = bench.build_sequence_initial_map(p.checker, ms, inflator, num_random_seeds=2,
                                            rng=np.random.default_rng(3))
    assert len(init.graph) >= 3
    for q in ms:
        assert any(init.graph.region(i).contains(q, tol=1e-6) for i in init.graph.ids())
    seq = bench.TrialProblem("toy", "point", p.checker, ms[0], ms[-1], None, ms)
    opts = bench.bridging_options({"bridging_options": FAST})
    legs, final = bench._bridge_sequence(init.graph, seq, inflator, "rrtc", opts, np.random.default_rng(4))
    assert len(legs) <= 2
    if all(r is None or r.success for r in legs) and len(legs) == 2:
        assert bench._legs_connected(final, ms)


def test_initial_maps_only_and_sessions(tmp_path):
    files = bench.run_bridging_sweep("narrow_passage_2d", trials=2, out=tmp_path, inflator="convex",
                                     num_random_seeds=2, progress=False, figure=False, initial_maps_only=True,
                                     command="test")
    sf = harness.read_results(tmp_path / harness.RESULTS_NAME)
    assert [r["unit"] for r in sf.results] == ["initial_map", "initial_map"]
    assert all(r["n_regions_init"] >= 2 and r["num_random_seeds"] == 2 for r in sf.results)
    assert "Initial maps" in files.markdown.read_text()
    (line,) = [json.loads(x) for x in (tmp_path / "sessions.jsonl").read_text().splitlines()]
    assert line["command"] == "test" and line["trials_run"] == 2 and line["machine"]["cpus"] >= 1
    assert line["commit"] is None or len(line["commit"]) >= 7


def test_fixed_seed_margin_retry_relaxes_only_fixed_configurations():
    """A fixed configuration closer than the margin to a collision gets its region with relax_margin=True (the
    outcome checked against IRIS-ZO's own relaxed call); a random seed there still fails."""
    import numpy as np

    from gcsbridge.iris import IrisZoInflator, IrisZoOptions
    from gcsbridge.collision.toys import Box, PointWorld
    from gcsbridge.sets import HPolyhedron

    checker = PointWorld([-2, -2], [2, 2], [Box([0.75, 0.0], [0.25, 1.0])])  # a wall at 0.5 <= x <= 1
    domain = HPolyhedron.from_box([-2, -2], [2, 2])
    opts = IrisZoOptions(num_particles=200, max_iterations=1, configuration_space_margin=0.05)
    inner = IrisZoInflator(checker, opts)
    near = np.array([0.48, 0.0])  # 0.02 from the wall, inside the 0.05 margin
    with pytest.raises(MarginError, match="configuration_space_margin"):
        inner.inflate(near, domain, rng=np.random.default_rng(0))
    wrapped = bench.FixedSeedMarginRetry(inner, [np.array([-1.0, 0.0]), near])
    region = wrapped.inflate(near, domain, rng=np.random.default_rng(0))
    relaxed = IrisZoInflator(checker, IrisZoOptions(num_particles=200, max_iterations=1,
                                                    configuration_space_margin=0.05, relax_margin=True))
    assert wrapped.num_relaxed == 1 and wrapped.name == getattr(inner, "name", type(inner).__name__)
    region_ref = relaxed.inflate(near, domain, rng=np.random.default_rng(0))
    for r in (region, region_ref):
        R = getattr(r, "region", r)
        assert R.contains(near) and not R.contains(np.array([0.75, 0.0]))
        # rejection sampling, not IRIS-ZO's sampler
        X = np.random.default_rng(1).uniform(-2, 2, size=(20000, 2))
        inside = X[R.contains(X)]
        assert len(inside) > 100 and (~checker.are_free(inside)).mean() < 0.05
    with pytest.raises(MarginError, match="configuration_space_margin"):  # not a fixed configuration
        wrapped.inflate(near + [0.001, 0.0], domain, rng=np.random.default_rng(0))
    assert wrapped.num_relaxed == 1

    class OtherRefusal:  # another bad-input error is not a margin refusal, whatever its message says
        name = "other"
        options = opts

        def inflate(self, seed, domain, **kw):
            raise InvalidInputError("seed out of configuration_space_margin bounds")

        def with_relaxed_margin(self):  # must not be called
            raise AssertionError("retried a refusal that is not a MarginError")

    other = bench.FixedSeedMarginRetry(OtherRefusal(), [near])
    with pytest.raises(InvalidInputError, match="bounds"):
        other.inflate(near, domain)
    assert other.num_relaxed == 0


def test_gap_refinement_flags_reach_binary_inflation_and_the_config(tmp_path, monkeypatch, capsys):
    import gcsbridge.bridging.outer_loop as outer_loop

    seen = []
    real = outer_loop.binary_inflation

    def spy(*args, options, **kw):
        seen.append((options.refine_gaps, options.relax_refused_seeds))
        return real(*args, options=options, **kw)

    monkeypatch.setattr(outer_loop, "binary_inflation", spy)
    assert main([*ARGS, "--trials", "1", "--strategies", "rrtc", "--max-iterations", "3",
                 "--refine-gaps", "2", "--out", str(tmp_path / "refine")]) == 0
    header = harness.read_results(tmp_path / "refine" / harness.RESULTS_NAME).header
    assert header["config"]["bridging_options"]["binary_inflation"] == {"refine_gaps": 2}
    assert seen and all(s == (2, False) for s in seen)
    # the relaxed retry needs IRIS-ZO's relax_margin: refused before anything runs for another inflator
    assert main([*ARGS, "--trials", "1", "--relax-refused-seeds", "--out", str(tmp_path / "bad")]) == 2
    assert "--relax-refused-seeds: only with --inflator iris_zo" in capsys.readouterr().err
    assert main([*ARGS, "--trials", "1", "--refine-gaps", "-1", "--out", str(tmp_path / "bad")]) == 2
    assert not (tmp_path / "bad" / harness.RESULTS_NAME).exists()
    args = argparse.Namespace(max_time=None, max_iterations=None, skip_covered_points=False,
                                    refine_gaps=1, relax_refused_seeds=True)
    assert bench.bridging_overrides(args) == {"binary_inflation": {"refine_gaps": 1,
                                                                   "relax_refused_seeds": True}}


def test_skip_covered_points_flag_reaches_binary_inflation_and_the_config(tmp_path, monkeypatch):
    import gcsbridge.bridging.outer_loop as outer_loop

    seen = []
    real = outer_loop.binary_inflation

    def spy(*args, options, **kw):
        seen.append(options.skip_covered_points)
        return real(*args, options=options, **kw)

    monkeypatch.setattr(outer_loop, "binary_inflation", spy)
    assert main([*ARGS, "--trials", "1", "--strategies", "rrtc", "--max-iterations", "3",
                 "--skip-covered-points", "--out", str(tmp_path / "skip")]) == 0
    header = harness.read_results(tmp_path / "skip" / harness.RESULTS_NAME).header
    assert header["config"]["bridging_options"]["binary_inflation"] == {"skip_covered_points": True}
    assert seen and all(seen)
    seen.clear()
    assert main([*ARGS, "--trials", "1", "--strategies", "rrtc", "--max-iterations", "3",
                 "--out", str(tmp_path / "plain")]) == 0
    plain = harness.read_results(tmp_path / "plain" / harness.RESULTS_NAME).header
    # without the flag the config (and so its hash) is what it always was
    assert "binary_inflation" not in plain["config"]["bridging_options"]
    assert plain["config"] == bench.make_config("narrow_passage_2d", inflator="convex", num_random_seeds=2,
                                                bridging_options={"max_iterations": 3})
    assert seen and not any(seen)
