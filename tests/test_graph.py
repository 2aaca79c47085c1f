"""Tests of gcsbridge.graph.RegionGraph: components, ranking, incremental updates, paths."""

from __future__ import annotations

import itertools

import networkx as nx
import numpy as np
from _oracles import lp_overlap_margin
import pytest
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge.errors import EmptySetError, InvalidInputError, UnboundedSetError
from gcsbridge.graph import CandidatePair, RegionGraph
from gcsbridge.overlap import intersects, witness_points
from gcsbridge.sets import HPolyhedron

from strategies import random_polytope, seeds

box = HPolyhedron.from_box


def _chain():
    # 0-1-2 chain, 3-4 pair, 5 alone
    boxes = [([0, 0], [2, 1]), ([1.5, 0], [3, 1]), ([2.5, 0.5], [4, 2]), ([6, 6], [7, 7]), ([7, 6.5], [8, 9]),
             ([0, 5], [1, 6])]
    return [box(np.array(lo, float), np.array(hi, float)) for lo, hi in boxes]


def _random_regions(seed, n, dim=2, spread=4.0):
    rng = np.random.default_rng(seed)
    return [
        random_polytope(rng, dim, center=rng.uniform(-spread, spread, dim), extra_faces=3, min_slack=0.3,
                        max_slack=1.5)[0]
        for _ in range(n)
    ]


_scipy_margin = lp_overlap_margin  # scipy oracle, independent of gcsbridge.overlap (tests/_oracles.py)


def _brute_components(regs):
    """Components and edges by brute force over all pairs, each decided by scipy (not by gcsbridge's LP)."""
    G = nx.Graph()
    G.add_nodes_from(range(len(regs)))
    for i, j in itertools.combinations(range(len(regs)), 2):
        m = _scipy_margin(regs[i], regs[j])
        assert abs(m) > 1e-6, "pair too close to touching for a tolerance-free answer"
        if m > 0:
            G.add_edge(i, j)
    return sorted((frozenset(c) for c in nx.connected_components(G)), key=min), sorted(G.edges())


# ------------------------------------------------------------------ worked examples
def test_chain_components_paths_and_lookup():
    G = RegionGraph(_chain(), seeds=[None] * 6)
    assert G.ids() == list(range(6)) and len(G) == 6 and 3 in G and 9 not in G
    assert G.edges() == [(0, 1), (1, 2), (3, 4)]
    assert G.components() == [frozenset({0, 1, 2}), frozenset({3, 4}), frozenset({5})]
    assert G.num_components == 3
    assert G.component_of(2) == frozenset({0, 1, 2})
    assert G.connected(0, 2) and not G.connected(0, 3)
    assert G.shortest_overlap_path(0, 2) == [0, 1, 2]
    assert G.shortest_overlap_path(2, 2) == [2]
    with pytest.raises(InvalidInputError, match="not connected"):
        G.shortest_overlap_path(0, 3)
    assert G.region_containing([1.7, 0.5]) == 0
    assert G.regions_containing([1.7, 0.5]) == [0, 1]
    assert G.region_containing([5.0, 5.0]) is None
    assert G.dim == 2
    assert G.num_lps <= 15 and G.num_pairs_pruned == 15 - G.num_lps


def test_rank_cross_component_pairs_known():
    G = RegionGraph(_chain())
    L = G.rank_cross_component_pairs()
    assert all(isinstance(c, CandidatePair) for c in L)
    assert all(not G.connected(c.i, c.j) and c.i < c.j for c in L)
    assert len(L) == 3 * 2 + 3 * 1 + 2 * 1  # 3*2 + 3*1 + 2*1 cross pairs
    d = [c.distance for c in L]
    assert d == sorted(d)
    assert (L[0].i, L[0].j) == (2, 5)  # corner (2.5, 2) of box 2 to corner (1, 5) of box 5
    assert L[0].distance == pytest.approx(np.hypot(1.5, 3.0), abs=1e-6)
    np.testing.assert_allclose(L[0].q_a, [2.5, 2.0], atol=1e-6)
    np.testing.assert_allclose(L[0].q_b, [1.0, 5.0], atol=1e-6)
    L2 = G.rank_cross_component_pairs(failed_pairs=[(5, 2)])
    assert (2, 5) not in [(c.i, c.j) for c in L2] and len(L2) == len(L) - 1
    top = G.rank_cross_component_pairs(max_pairs=2)
    assert [(c.i, c.j) for c in top] == [(c.i, c.j) for c in L[:2]]
    assert G.rank_cross_component_pairs(max_pairs=0) == []


def test_stable_ids_and_incremental():
    G = RegionGraph(_chain())
    G.remove_regions([1])
    assert G.ids() == [0, 2, 3, 4, 5] and G.edges() == [(3, 4)]
    new = G.add_regions([box([1.0, 0.0], [3.0, 1.0])], seeds=[[2.0, 0.5]])
    assert new == [6]
    np.testing.assert_allclose(G.seed(6), [2.0, 0.5])
    assert G.seed(0) is None
    assert G.edges() == [(0, 6), (2, 6), (3, 4)]
    G.remove_regions([6])
    assert G.add_regions([box([0.0, 0.0], [1.0, 1.0])]) == [7]  # ids never reused


def test_copy_is_independent():
    G = RegionGraph(_chain())
    H = G.copy()
    H.add_regions([box([3.5, 1.5], [6.5, 6.5])])
    assert H.num_components == 2 and G.num_components == 3
    assert len(G) == 6 and len(H) == 7
    assert H.region(0) is G.region(0)


def test_bad_input():
    with pytest.raises(InvalidInputError, match="dimension"):
        RegionGraph([box([0.0], [1.0]), box([0.0, 0.0], [1.0, 1.0])])
    with pytest.raises(InvalidInputError, match="seeds"):
        RegionGraph([box([0.0], [1.0])], seeds=[None, None])
    with pytest.raises(InvalidInputError, match="HPolyhedron"):
        RegionGraph([np.eye(2)])
    with pytest.raises(UnboundedSetError):
        RegionGraph([HPolyhedron(np.array([[1.0, 0.0]]), np.array([1.0]))])
    empty = HPolyhedron(np.array([[1.0], [-1.0]]), np.array([0.0, -1.0]))
    G = RegionGraph([box([0.0], [1.0])])
    with pytest.raises(EmptySetError):
        G.add_regions([empty])
    assert len(G) == 1  # nothing added on failure
    with pytest.raises(InvalidInputError, match="no region"):
        G.region(5)
    with pytest.raises(InvalidInputError, match="no region"):
        G.remove_regions([0, 5])
    assert len(G) == 1
    with pytest.raises(InvalidInputError):
        G.rank_cross_component_pairs(max_pairs=-1)
    with pytest.raises(InvalidInputError):
        G.region_containing([0.0, 1.0])
    with pytest.raises(InvalidInputError, match="tol"):
        RegionGraph(tol=-1)


def test_empty_graph():
    G = RegionGraph()
    assert len(G) == 0 and G.dim is None and G.components() == [] and G.num_components == 0
    assert G.rank_cross_component_pairs() == [] and G.region_containing([0.0]) is None


# ------------------------------------------------------------------ properties
@given(seeds, st.integers(2, 14), st.integers(1, 4))
def test_components_equal_brute_force(seed, n, dim):
    regs = _random_regions(seed, n, dim)
    G = RegionGraph(regs)
    comps, edges = _brute_components(regs)
    assert G.components() == comps
    assert G.edges() == edges


@given(seeds, st.integers(3, 12), st.data())
def test_incremental_add_remove_equals_rebuild(seed, n, data):
    regs = _random_regions(seed, n)
    k = data.draw(st.integers(1, n - 1))
    G = RegionGraph(regs[:k])
    G.add_regions(regs[k:])
    full = RegionGraph(regs)
    assert G.edges() == full.edges() and G.components() == full.components()
    assert G.num_lps <= full.num_lps + k * (n - k)  # never more pairs than needed
    drop = data.draw(st.lists(st.integers(0, n - 1), unique=True, max_size=n - 1))
    G.remove_regions(drop)
    keep = [i for i in range(n) if i not in drop]
    rebuilt = RegionGraph([regs[i] for i in keep])
    relabel = dict(enumerate(keep))
    assert G.edges() == sorted((relabel[a], relabel[b]) for a, b in rebuilt.edges())
    assert G.components() == sorted((frozenset(relabel[v] for v in c) for c in rebuilt.components()), key=min)


@given(seeds, st.integers(4, 8), st.integers(1, 4))
def test_ranking_with_pruning_equals_all_pairs(seed, n, max_pairs):
    regs = _random_regions(seed, n, spread=6.0)
    G = RegionGraph(regs)
    full = G.copy().rank_cross_component_pairs()
    brute = []
    for i, j in itertools.combinations(range(n), 2):
        if not G.connected(i, j):
            brute.append((witness_points(regs[i], regs[j]).distance, i, j))
    brute.sort()
    assert [(c.i, c.j) for c in full] == [(i, j) for _, i, j in brute] or np.allclose(
        [c.distance for c in full], [d for d, _, _ in brute], atol=1e-6)
    top = RegionGraph(regs).rank_cross_component_pairs(max_pairs=max_pairs)
    np.testing.assert_allclose([c.distance for c in top], [c.distance for c in full[:max_pairs]], atol=1e-6)
    for c in top:
        assert G.region(c.i).contains(c.q_a, tol=1e-6) and G.region(c.j).contains(c.q_b, tol=1e-6)
        assert c.distance == pytest.approx(np.linalg.norm(c.q_a - c.q_b))


@given(seeds, st.integers(3, 12))
def test_shortest_path_is_a_shortest_overlap_chain(seed, n):
    regs = _random_regions(seed, n, spread=2.5)
    G = RegionGraph(regs)
    for comp in G.components():
        a, b = min(comp), max(comp)
        path = G.shortest_overlap_path(a, b)
        assert path[0] == a and path[-1] == b
        assert all(G.graph.has_edge(u, v) for u, v in zip(path, path[1:]))
        assert len(path) - 1 == nx.shortest_path_length(G.graph, a, b)
        assert path == G.copy().shortest_overlap_path(a, b)  # deterministic


def test_pruning_skips_qps():
    regs = _random_regions(3, 30, spread=10.0)
    G = RegionGraph(regs)
    G.rank_cross_component_pairs(max_pairs=3)
    assert G.num_qps_pruned > 0 and G.num_qps < 30 * 29 // 2


def test_accepts_inflation_results_and_keeps_their_seeds():
    from gcsbridge.iris.base import InflationResult

    res = [InflationResult(region=box([0.0, 0.0], [1.0, 1.0]), seed=np.array([0.5, 0.5])),
           InflationResult(region=box([1.0, 0.0], [2.0, 1.0]), seed=np.array([1.5, 0.5]))]
    G = RegionGraph(res)
    assert G.edges() == [(0, 1)]
    np.testing.assert_array_equal(G.seed(1), [1.5, 0.5])


def test_counters_and_caching():
    regs = _random_regions(5, 12, spread=6.0)
    G = RegionGraph(regs)
    assert G.num_box_lps == 12 * 2 * 2  # 2 n LPs per region, boxes cached afterwards
    H = RegionGraph(regs)
    assert H.num_box_lps == 0 and H.edges() == G.edges()
    G.rank_cross_component_pairs()
    q = G.num_qps
    G.rank_cross_component_pairs()
    assert G.num_qps == q  # witness pairs are cached per pair
    assert G.seconds_lps > 0 and G.seconds_qps >= 0


def test_graph_edges_agree_with_intersects_for_small_gaps():
    """A gap accepted by intersects() (<= 2 tol) must not be rejected by the bounding-box prefilter."""
    from gcsbridge.overlap import pairwise_intersections

    A = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0])
    for gap in (0.0, 0.5e-7, 1.5e-7, 1e-5):
        B = HPolyhedron.from_box([1.0 + gap, 0.0], [2.0, 1.0])
        expected = intersects(A, B)
        assert expected == (gap <= 1.5e-7)
        assert (RegionGraph([A, B]).edges() == [(0, 1)]) == expected
        assert (pairwise_intersections([A, B]) == [(0, 1)]) == expected


def test_candidate_pair_deprecated_q_i_q_j_aliases_warn_and_agree():
    from gcsbridge.graph import CandidatePair

    c = CandidatePair(i=0, j=1, distance=1.0, q_a=np.zeros(2), q_b=np.ones(2))
    with pytest.warns(DeprecationWarning, match="q_a"):
        qi = c.q_i
    with pytest.warns(DeprecationWarning, match="q_b"):
        qj = c.q_j
    assert qi is c.q_a and qj is c.q_b


def test_seed_or_center_is_the_seed_or_the_chebyshev_centre():
    R0, R1 = HPolyhedron.from_box([0.0, 0.0], [1.0, 1.0]), HPolyhedron.from_box([2.0, 0.0], [4.0, 1.0])
    G = RegionGraph([R0, R1], [np.array([0.2, 0.3]), None])
    i0, i1 = G.ids()
    np.testing.assert_array_equal(G.seed_or_center(i0), [0.2, 0.3])
    c = G.seed_or_center(i1)  # no seed: the centre of the largest inscribed ball, found here independently
    assert R1.contains(c) and min(c[0] - 2.0, 4.0 - c[0], c[1], 1.0 - c[1]) == pytest.approx(0.5, abs=1e-7)
