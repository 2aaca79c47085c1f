"""The ``near_path`` seed distribution of the initial map (``sample_near_path_seeds``, ``build_initial_map``,
``gcsbridge bench bridging --seed-distribution``).

Independent checks: freeness by plain numpy box tests (toys) and by python-fcl (Panda), the distribution
against its closed-form marginal CDF (Kolmogorov–Smirnov), the experiment's own sampler as an oracle, and
committed config hashes for the default protocol.
"""

from __future__ import annotations

import importlib.util
import json
import logging
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.bench import bridging as bench
from gcsbridge.bench import harness
from gcsbridge.bridging import build_initial_map, sample_free_seeds, sample_near_path_seeds
from gcsbridge.bridging.initial_map import NEAR_PATH_SIGMA, check_seed_distribution
from gcsbridge.cli import main
from gcsbridge.collision.toys import Box, PointWorld
from gcsbridge.errors import InvalidInputError
from gcsbridge.sets import HPolyhedron

ROOT = Path(__file__).resolve().parents[1]


def _box_world(rng: np.random.Generator, dim: int, num_boxes: int):
    """``PointWorld`` in ``[0, 2] x [0, 1]^(dim-1)`` (unequal ranges) with random axis-aligned boxes."""
    upper = np.ones(dim)
    upper[0] = 2.0
    centers = rng.uniform(0.1, 0.9, (num_boxes, dim)) * upper
    halves = rng.uniform(0.03, 0.2, (num_boxes, dim))
    return PointWorld(np.zeros(dim), upper, [Box(c, h) for c, h in zip(centers, halves)]), centers, halves


def _in_any_box(Q, centers, halves):
    """Plain numpy: is each row inside (closed) any of the boxes? Not the checker's code."""
    if len(centers) == 0:
        return np.zeros(len(Q), bool)
    return np.any(np.all(np.abs(Q[:, None, :] - centers[None]) <= halves[None], axis=2), axis=1)


def _dist_to_polyline(Q, P):
    """Euclidean distance of each row of ``Q`` to the polyline through the rows of ``P``."""
    best = np.full(len(Q), np.inf)
    for a, b in zip(P[:-1], P[1:]):
        d = b - a
        t = np.clip(((Q - a) @ d) / max(float(d @ d), 1e-300), 0.0, 1.0)
        best = np.minimum(best, np.linalg.norm(Q - (a + t[:, None] * d), axis=1))
    return best


@given(seed=st.integers(0, 2**31 - 1), dim=st.integers(1, 5), num_boxes=st.integers(0, 6),
       num=st.integers(0, 25), sigma=st.floats(0.01, 0.6), m=st.integers(2, 4),
       max_samples=st.integers(1, 3000))
def test_near_path_seeds_are_free_inside_the_limits_outside_exclude_and_deterministic(
        seed, dim, num_boxes, num, sigma, m, max_samples):
    rng = np.random.default_rng(seed)
    world, centers, halves = _box_world(rng, dim, num_boxes)
    path = rng.uniform(world.lower, world.upper, (m, dim))
    ex = HPolyhedron.from_box(path[0] - 0.05, path[0] + 0.05)
    seeds, n, n_coll, n_cov, n_out = sample_near_path_seeds(world, path, num, sigma=sigma, rng=seed + 1,
                                                            max_samples=max_samples, batch=64, exclude=[ex])
    assert seeds.shape[1] == dim and len(seeds) <= num
    assert np.all(seeds >= world.lower) and np.all(seeds <= world.upper)
    assert not np.any(_in_any_box(seeds, centers, halves))  # free, by a test that is not PointWorld's
    assert not np.any(np.all(np.abs(seeds - path[0]) <= 0.05, axis=1))  # outside the excluded box
    assert n <= max_samples and n >= len(seeds) + n_coll + n_cov + n_out
    if len(seeds) < num:  # fewer seeds only when the draw budget is spent
        assert n == max_samples
    again = sample_near_path_seeds(world, path, num, sigma=sigma, rng=seed + 1, max_samples=max_samples,
                                   batch=64, exclude=[ex])
    assert np.array_equal(again[0], seeds) and again[1:] == (n, n_coll, n_cov, n_out)


def _marginal_cdf(x, a, b, s):
    """CDF of ``a + u (b - a) + s z``, ``u ~ U(0, 1)``, ``z ~ N(0, 1)``: ``s/(b-a) [G((x-a)/s) - G((x-b)/s)]``
    with ``G(t) = t Phi(t) + phi(t)`` (the integral of the normal CDF)."""
    from scipy.stats import norm

    G = lambda t: t * norm.cdf(t) + norm.pdf(t)  # noqa: E731
    return s / (b - a) * (G((x - a) / s) - G((x - b) / s))


def test_near_path_marginals_follow_the_definition():
    """Per joint, the draws are the segment's uniform point plus ``sigma * range`` Gaussian noise (KS test
    against the closed-form CDF), and a noise 2x too large or too small is rejected by the same test."""
    from scipy.stats import kstest

    world = PointWorld([-20.0, -10.0], [20.0, 10.0], [])  # wide limits: no rejection at the box faces
    a, b = np.array([-1.0, 2.0]), np.array([1.0, 1.0])
    sigma = 0.01
    seeds, n, *rejected = sample_near_path_seeds(world, [a, b], 10_000, sigma=sigma, rng=7, batch=10_000)
    assert len(seeds) == n == 10_000 and rejected == [0, 0, 0]
    for joint, rng_width in ((0, 40.0), (1, 20.0)):
        s = sigma * rng_width
        lo, hi = sorted((a[joint], b[joint]))
        assert kstest(seeds[:, joint], lambda x: _marginal_cdf(x, lo, hi, s)).pvalue > 1e-3
        for wrong in (0.5, 2.0):  # e.g. the other joint's range: the test can tell
            assert kstest(seeds[:, joint], lambda x: _marginal_cdf(x, lo, hi, wrong * s)).pvalue < 1e-6
    # the joints share u (the point on the segment): correlation -0.68 here, 0 for independent joints
    assert np.corrcoef(seeds[:, 0], seeds[:, 1])[0, 1] < -0.5


def test_near_path_seeds_on_a_panda_scene_are_free_for_fcl_and_closer_than_uniform():
    """Cage trial 0: near-path seeds are free for python-fcl on the same spheres (a second checker) and on
    average less than half as far from the start-goal segment as uniform seeds (about 3x when written)."""
    pytest.importorskip("fcl")
    from gcsbridge.scenes import make_checker

    p = bench.make_problem("cage", np.random.default_rng(harness.trial_seed(0, 0, 0)))
    seg = np.vstack([p.start, p.goal])
    near = sample_near_path_seeds(p.checker, seg, 200, rng=1)[0]
    uni = sample_free_seeds(p.checker, 200, rng=1)[0]
    assert len(near) == len(uni) == 200
    assert np.all(near >= p.checker.lower) and np.all(near <= p.checker.upper)
    assert np.all(make_checker(p.scene, backend="fcl", geometry="spheres").are_free(near[:40]))
    d_near, d_uni = _dist_to_polyline(near, seg).mean(), _dist_to_polyline(uni, seg).mean()
    assert d_near < 0.5 * d_uni, (d_near, d_uni)


def test_the_experiments_sampler_is_reproduced_exactly():
    """``near_path_seeds`` of docs/results/directline-gap-2026-12-18/run.py is an oracle: same generator,
    same seeds, bit for bit (the option is the experiment's distribution)."""
    path = ROOT / "docs" / "results" / "directline-gap-2026-12-18" / "run.py"
    spec = importlib.util.spec_from_file_location("directline_gap_run", path)
    run = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(run)
    p = bench.make_problem("narrow_passage_2d", np.random.default_rng(3))
    ex = [HPolyhedron.from_box(p.start - 0.2, p.start + 0.2)]
    ref, drawn = run.near_path_seeds(p.checker, p.start, p.goal, 30, 0.1, np.random.default_rng(5), ex)
    ours = sample_near_path_seeds(p.checker, [p.start, p.goal], 30, sigma=0.1, rng=np.random.default_rng(5),
                                  exclude=ex)
    assert np.array_equal(ours[0], ref) and ours[1] == drawn
    assert NEAR_PATH_SIGMA == 0.1  # the experiment's --sigma default


@pytest.mark.parametrize("sigma", [0.0, -0.1, float("nan"), float("inf"), "0.1"])
def test_bad_sigma_is_refused_with_its_name(sigma):
    world = PointWorld([0, 0], [1, 1], [])
    with pytest.raises(InvalidInputError, match="near_path_sigma"):
        sample_near_path_seeds(world, [[0.1, 0.1], [0.9, 0.9]], 3, sigma=sigma)
    with pytest.raises(InvalidInputError, match="near_path_sigma"):
        bench.make_config("narrow_passage_2d", seed_distribution="near_path", near_path_sigma=sigma)


def test_bad_names_paths_and_budgets_are_refused():
    world = PointWorld([0, 0], [1, 1], [])
    with pytest.raises(InvalidInputError, match="unknown seed distribution 'gaussian'.*uniform, near_path"):
        check_seed_distribution("gaussian")
    with pytest.raises(InvalidInputError, match="unknown seed distribution"):
        bench.make_config("cage", seed_distribution="gaussian")
    with pytest.raises(InvalidInputError, match="only used with the 'near_path'"):
        bench.make_config("cage", near_path_sigma=0.2)
    with pytest.raises(InvalidInputError, match="path must have shape"):
        sample_near_path_seeds(world, [[0.1, 0.1]], 3)
    with pytest.raises(InvalidInputError, match="path must have shape"):
        sample_near_path_seeds(world, [[0.1, 0.1, 0.1], [0.2, 0.2, 0.2]], 3)
    with pytest.raises(InvalidInputError, match="NaN"):
        sample_near_path_seeds(world, [[0.1, np.nan], [0.2, 0.2]], 3)
    with pytest.raises(InvalidInputError, match="max_samples"):
        sample_near_path_seeds(world, [[0.1, 0.1], [0.2, 0.2]], 3, max_samples=0)
    with pytest.raises(InvalidInputError, match="num"):
        sample_near_path_seeds(world, [[0.1, 0.1], [0.2, 0.2]], -1)


def test_build_initial_map_near_path_pairs_with_uniform_and_warns_when_the_budget_runs_out(caplog):
    from gcsbridge.iris.registry import make_inflator

    p = bench.make_problem("narrow_passage_2d", np.random.default_rng(0))
    inflator = make_inflator("convex", p.checker)
    uni = build_initial_map(p.checker, p.start, p.goal, inflator, num_random_seeds=4, rng=9)
    near = build_initial_map(p.checker, p.start, p.goal, inflator, num_random_seeds=4, rng=9,
                             seed_distribution="near_path")
    again = build_initial_map(p.checker, p.start, p.goal, inflator, num_random_seeds=4, rng=9,
                              seed_distribution="near_path")
    assert near.seed_distribution == "near_path" and uni.seed_distribution == "uniform"
    assert near.regions[:2] == uni.regions[:2]  # the same start and goal regions: paired maps
    assert again.regions == near.regions
    seeds = np.array([near.graph.seed(i) for i in near.graph.ids()[2:]])
    assert len(seeds) == 4 and np.all(p.checker.are_free(seeds))
    ref = sample_near_path_seeds(p.checker, [p.start, p.goal], 4, rng=np.random.default_rng(9).spawn(3)[0],
                                 exclude=near.regions[:2])[0]
    assert np.array_equal(seeds, ref)
    with caplog.at_level(logging.WARNING, logger="gcsbridge.inflate"):
        short = build_initial_map(p.checker, p.start, p.goal, inflator, num_random_seeds=50, rng=9,
                                  max_samples=20, seed_distribution="near_path", near_path_sigma=0.05)
    assert short.num_samples == 20 and short.num_regions < 52
    assert "random seeds found in 20 draws" in caplog.text


def _committed_bridging_headers():
    for f in sorted((ROOT / "docs" / "results").glob("**/results.jsonl")):
        h = json.loads(f.read_text(encoding="utf-8").splitlines()[0])
        if h.get("name") == "bridging" and "scene" in h.get("config", {}):
            yield f, h


def test_a_plain_config_is_unchanged_and_near_path_is_recorded():
    """Every committed ``bench bridging`` header under docs/results is rebuilt by make_config with its hash:
    the default (uniform) protocol adds no key, so those sweeps stay resumable."""
    n = 0
    for f, h in _committed_bridging_headers():
        c = h["config"]
        bo = c["bridging_options"]
        if c["quick"]:
            bo = {k: v for k, v in bo.items() if bench.QUICK_BRIDGING.get(k) != v}
        cfg = bench.make_config(c["scene"], seed=c["seed"], inflator=c["inflator"], quick=c["quick"],
                                inflator_options=None if c["quick"] else c["inflator_options"],
                                num_random_seeds=c["num_random_seeds"], bridging_options=bo)
        if c.get("initial_maps_only"):
            cfg["initial_maps_only"] = True
        assert cfg == c and harness.config_hash(cfg) == h["config_hash"], f
        n += 1
    assert n >= 8  # the default-fidelity sweep, the calibration and the dual-arm pilot
    assert "seed_distribution" not in bench.make_config("cage")
    assert bench.make_config("cage", seed_distribution="uniform") == bench.make_config("cage")
    near = bench.make_config("cage", seed_distribution="near_path")
    assert near["seed_distribution"] == {"kind": "near_path", "sigma": 0.1}
    assert harness.config_hash(near) != harness.config_hash(bench.make_config("cage"))


def test_cli_flag_reaches_the_config_and_the_initial_map(tmp_path, monkeypatch, capsys):
    import gcsbridge.bridging.initial_map as im

    seen = []
    real = im.sample_initial_seeds

    def spy(*a, distribution="uniform", sigma=None, **kw):
        seen.append((distribution, sigma))
        return real(*a, distribution=distribution, sigma=sigma, **kw)

    monkeypatch.setattr(im, "sample_initial_seeds", spy)
    args = ["bench", "bridging", "--scene", "narrow_passage_2d", "--inflator", "convex", "--num-random-seeds",
            "2", "--no-progress", "--no-figure", "--trials", "1", "--initial-maps-only"]
    assert main([*args, "--seed-distribution", "near_path", "--near-path-sigma", "0.05",
                 "--out", str(tmp_path / "near")]) == 0
    header = harness.read_results(tmp_path / "near" / harness.RESULTS_NAME).header
    assert header["config"]["seed_distribution"] == {"kind": "near_path", "sigma": 0.05}
    assert seen == [("near_path", 0.05)]
    assert "seed distribution `near_path` (sigma 0.05)" in (tmp_path / "near" / "table2.md").read_text()
    seen.clear()
    assert main([*args, "--out", str(tmp_path / "plain")]) == 0
    plain = harness.read_results(tmp_path / "plain" / harness.RESULTS_NAME).header["config"]
    assert plain == bench.make_config("narrow_passage_2d", inflator="convex", num_random_seeds=2) | {
        "initial_maps_only": True}
    assert seen == [("uniform", None)]
    capsys.readouterr()
    assert main([*args, "--seed-distribution", "gaussian", "--out", str(tmp_path / "bad")]) == 2
    assert "unknown seed distribution 'gaussian'" in capsys.readouterr().err
    assert main([*args, "--seed-distribution", "near_path", "--near-path-sigma", "nan",
                 "--out", str(tmp_path / "bad")]) == 2
    assert "near_path_sigma" in capsys.readouterr().err
    assert main([*args, "--near-path-sigma", "0.2", "--out", str(tmp_path / "bad")]) == 2
    assert "only used with the 'near_path'" in capsys.readouterr().err


def test_sequence_map_near_path_seeds_lie_around_the_milestone_polyline():
    from _bridging_worlds import TinyInflator

    world = PointWorld([0.0, 0.0], [4.0, 4.0], [Box([2.0, 2.0], [0.3, 0.3])])
    ms = [np.array([0.5, 0.5]), np.array([3.5, 0.5]), np.array([3.5, 3.5])]
    init = bench.build_sequence_initial_map(world, ms, TinyInflator(0.05), num_random_seeds=30,
                                            rng=np.random.default_rng(2), seed_distribution="near_path",
                                            near_path_sigma=0.02)
    seeds = np.array([init.graph.seed(i) for i in init.graph.ids()[3:]])
    assert len(seeds) == 30 and not np.any(_in_any_box(seeds, np.array([[2.0, 2.0]]), np.array([[0.3, 0.3]])))
    d = _dist_to_polyline(seeds, np.array(ms))
    assert d.max() < 6 * 0.02 * 4.0  # 6 sigma of the per-joint noise (0.08)
    # both legs get seeds (u is uniform in arc length; the legs have equal length)
    assert (seeds[:, 1] < 0.9).sum() >= 5 and (seeds[:, 0] > 3.1).sum() >= 5
    uniform = bench.build_sequence_initial_map(world, ms, TinyInflator(0.05), num_random_seeds=30,
                                               rng=np.random.default_rng(2))
    assert uniform.graph.regions[:3] == init.graph.regions[:3]
    assert _dist_to_polyline(np.array(uniform.graph.seeds[3:]), np.array(ms)).mean() > 3 * d.mean()
