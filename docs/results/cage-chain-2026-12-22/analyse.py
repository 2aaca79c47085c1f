"""Offline analysis of a captured ``inflation_failed`` pair (``capture_trial<T>.npz`` from ``capture.py``).

Independent of the bridging code's overlap test: every LP here is built from the raw ``A x <= b`` rows and
solved with ``scipy.optimize.linprog`` (HiGHS). For each region: Chebyshev radius; for each pair of regions:
the signed depth ``r*`` of ``max r  s.t.  a_i^T x + r ||a_i|| <= b_i`` over the rows of both (``r* > 0``: the
Chebyshev radius of the intersection; ``r* < 0``: the sets are apart, ``-r*`` is the uniform relaxation that
makes them meet). Overlap graph at tolerance 0 and 1e-7 (``r* >= -tol``), breadth-first search from ``R_a``,
the first gap along the path, containment of the neighbouring path points, certificates, a dense collision
check of the path and a crude clearance estimate of the path points around the gap.

Usage::

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=/work/sweep2 python docs/results/cage-chain-2026-12-22/analyse.py \
        docs/results/cage-chain-2026-12-22/capture_trial2.npz
"""

from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

import numpy as np
from scipy.optimize import linprog


def region_rows(A: np.ndarray, b: np.ndarray, rows: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows ``A_k x <= b_k`` of the ``k``-th stacked region, each normalized to a unit normal."""
    Ak, bk = A[rows[k] : rows[k + 1]], b[rows[k] : rows[k + 1]]
    n = np.linalg.norm(Ak, axis=1)
    return Ak / n[:, None], bk / n


def signed_depth(
    Ab_list: list[tuple[np.ndarray, np.ndarray]], r_max: float = 10.0
) -> tuple[float, np.ndarray]:
    """``max r`` with ``a_i^T x + r <= b_i`` over all (unit-normal) rows of the given sets; ``r`` in
    ``[-r_max, r_max]``. Returns ``(r*, x*)``; raises RuntimeError if HiGHS does not report optimal."""
    A = np.vstack([a for a, _ in Ab_list])
    b = np.concatenate([v for _, v in Ab_list])
    dim = A.shape[1]
    c = np.zeros(dim + 1)
    c[-1] = -1.0
    A_ub = np.hstack([A, np.ones((A.shape[0], 1))])
    res = linprog(c, A_ub=A_ub, b_ub=b, bounds=[(None, None)] * dim + [(-r_max, r_max)], method="highs")
    if res.status != 0:
        raise RuntimeError(f"linprog: {res.message}")
    return float(res.x[-1]), res.x[:dim]


def bounding_box(Ab: tuple[np.ndarray, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bounding box of a bounded polytope by 2 dim LPs."""
    A, b = Ab
    dim = A.shape[1]
    lo, hi = np.empty(dim), np.empty(dim)
    for d in range(dim):
        for sgn, out in ((1.0, lo), (-1.0, hi)):
            c = np.zeros(dim)
            c[d] = sgn
            res = linprog(c, A_ub=A, b_ub=b, bounds=[(None, None)] * dim, method="highs")
            if res.status != 0:
                raise RuntimeError(f"bounding box LP: {res.message}")
            out[d] = res.x[d]
    return lo, hi


def max_violation(Ab: tuple[np.ndarray, np.ndarray], q: np.ndarray) -> float:
    """``max_i a_i^T q - b_i`` (unit normals): <= 0 iff ``q`` is in the set; the signed distance to the worst
    face."""
    A, b = Ab
    return float(np.max(A @ q - b))


def bfs(adj: np.ndarray, start: int) -> set[int]:
    """Vertices reachable from ``start`` in the boolean adjacency matrix ``adj``."""
    seen = {start}
    todo = collections.deque([start])
    while todo:
        u = todo.popleft()
        for v in np.flatnonzero(adj[u]):
            if int(v) not in seen:
                seen.add(int(v))
                todo.append(int(v))
    return seen


def clearance_estimate(
    checker,
    q: np.ndarray,
    rng: np.random.Generator,
    *,
    num_dirs: int = 256,
    t_max: float = 0.1,
    step: float = 0.0025,
) -> float:
    """Upper bound on the Euclidean C-space distance from ``q`` to a collision: the smallest ``t`` on a grid
    of ``step`` up to ``t_max`` at which ``q + t d`` collides, over ``num_dirs`` random unit directions ``d``
    (``inf`` when none collides)."""
    D = rng.standard_normal((num_dirs, q.size))
    D /= np.linalg.norm(D, axis=1)[:, None]
    ts = np.arange(step, t_max + 1e-12, step)
    Q = q[None, None, :] + ts[None, :, None] * D[:, None, :]
    lo, hi = np.asarray(checker.lower), np.asarray(checker.upper)
    Q = np.clip(Q, lo, hi).reshape(-1, q.size)
    free = np.asarray(checker.are_free(Q), bool).reshape(num_dirs, ts.size)
    hit = ~free
    first = np.where(hit.any(axis=1), ts[np.argmax(hit, axis=1)], np.inf)
    return float(first.min())


def analyse(npz_path: Path) -> dict:
    """Run every check on one capture; prints a report and returns the summary numbers."""
    z = np.load(npz_path, allow_pickle=False)
    Q = z["path"]
    m = len(Q)
    a_id, b_id = (int(v) for v in z["pair"])
    gids = [int(i) for i in z["graph_ids"]]
    regions = [region_rows(z["graph_A"], z["graph_b"], z["graph_rows"], k) for k in range(len(gids))]
    names = [f"G{i}" for i in gids]
    pidx = [-1] * len(gids)  # path index of the seed (-1: a map region)
    n_staged = len(z["staged_rows"]) - 1
    for k in range(n_staged):
        regions.append(region_rows(z["staged_A"], z["staged_b"], z["staged_rows"], k))
        pidx.append(int(z["staged_path_index"][k]))
        names.append(f"P{int(z['staged_path_index'][k])}")
    N = len(regions)
    ia, ib = gids.index(a_id), gids.index(b_id)
    own = {pidx[k]: k for k in range(len(gids), N)}
    assert np.allclose(z["staged_seed"], Q[[pidx[k] for k in range(len(gids), N)]]), (
        "seed / path index mismatch"
    )
    failed = [int(k) for k in z["failed"]]
    interior = set(range(1, m - 1))
    out: dict = {
        "trial": int(z["trial"]),
        "pair": [a_id, b_id],
        "path_points": m,
        "path_raw_points": int(len(z["path_raw"])),
        "num_staged": n_staged,
        "failed": failed,
        "status": str(z["status"]),
        "num_batches": int(z["num_batches"]),
        "not_inflated": sorted(interior - set(int(k) for k in z["inflated"])),
    }
    steps = np.linalg.norm(np.diff(Q, axis=0), axis=1)
    out["step_min_max"] = [float(steps.min()), float(steps.max())]
    print(
        f"pair ({a_id}, {b_id}); path {m} points (raw {len(z['path_raw'])}), step {steps.min():.4f}-"
        f"{steps.max():.4f}; {n_staged} staged regions, refused {failed}, not inflated {out['not_inflated']}"
    )

    # --- per region: Chebyshev radius, certificate
    cheb = np.array([signed_depth([R])[0] for R in regions])
    cert = np.concatenate([np.ones(len(gids), bool), z["staged_certified"]])
    out["chebyshev_radius_staged"] = {
        "min": float(cheb[len(gids) :].min()),
        "median": float(np.median(cheb[len(gids) :])),
        "max": float(cheb[len(gids) :].max()),
    }
    out["uncertified_staged"] = [names[k] for k in range(len(gids), N) if not cert[k]]

    # --- path endpoints and containment (hypothesis e)
    viol = np.array([[max_violation(R, q) for q in Q] for R in regions])  # N x m, <= 0: contained
    in_a = np.flatnonzero(viol[ia] <= 1e-9)
    in_b = np.flatnonzero(viol[ib] <= 1e-9)
    covered = (viol <= 1e-9).any(axis=0)
    out["path_in_Ra"] = in_a.tolist()
    out["path_in_Rb"] = in_b.tolist()
    out["uncovered_points"] = np.flatnonzero(~covered).tolist()
    print(f"path points in R_a: {in_a.tolist()}; in R_b: {in_b.tolist()}")
    print(f"path points in no region at all: {out['uncovered_points']}")

    # --- pairwise signed depth (bounding boxes first: disjoint boxes -> disjoint sets, depth not needed)
    boxes = [bounding_box(R) for R in regions]
    depth = np.full((N, N), -np.inf)
    n_lp = 0
    for i in range(N):
        for j in range(i + 1, N):
            if np.all(boxes[i][0] <= boxes[j][1] + 1e-6) and np.all(boxes[j][0] <= boxes[i][1] + 1e-6):
                depth[i, j] = depth[j, i] = signed_depth([regions[i], regions[j]])[0]
                n_lp += 1
    out["num_pair_lps"] = n_lp
    res_by_tol = {}
    for tol in (0.0, 1e-7):
        adj = depth >= -tol
        np.fill_diagonal(adj, False)
        reach_a = bfs(adj, ia)
        reach_b = bfs(adj, ib)
        res_by_tol[tol] = (reach_a, reach_b, ib in reach_a)
        print(
            f"tol {tol:g}: R_b reachable from R_a: {ib in reach_a}; component of R_a {len(reach_a)} regions, "
            f"of R_b {len(reach_b)}; edges {int(adj.sum() // 2)}"
        )
    reach_a, reach_b, conn = res_by_tol[1e-7]
    # cross-check against the library's overlap graph on the same regions (RegionGraph, tol 1e-7)
    from gcsbridge.graph import RegionGraph
    from gcsbridge.sets import HPolyhedron

    lib = RegionGraph([HPolyhedron(A, b) for A, b in regions])
    lib_edges = {tuple(sorted(e)) for e in lib.edges()}
    adj7 = depth >= -1e-7
    mine = {(i, j) for i in range(N) for j in range(i + 1, N) if adj7[i, j]}
    diff = sorted((names[i], names[j], float(depth[i, j])) for i, j in mine ^ lib_edges)
    out["library_edges"] = len(lib_edges)
    out["edges_differing_from_library"] = diff
    out["library_connected"] = bool(lib.connected(ia, ib))
    print(
        f"library RegionGraph: {len(lib_edges)} edges, R_a-R_b connected {lib.connected(ia, ib)}; "
        f"edges differing from mine: {diff}"
    )
    out["connected_tol0"] = bool(res_by_tol[0.0][2])
    out["connected_tol1e-7"] = bool(conn)
    near_miss = [
        (names[i], names[j], float(depth[i, j]))
        for i in range(N)
        for j in range(N)
        if i in reach_a and j in reach_b and np.isfinite(depth[i, j])
    ]
    near_miss.sort(key=lambda t: -t[2])
    out["closest_cross_pairs"] = near_miss[:8]
    print("closest pairs (component of R_a, component of R_b), signed depth:", near_miss[:8])

    # --- along the path: own region, neighbours contained, depth to the next inflated point's region
    lines = []
    side = {}

    def region_at(j: int):
        return ia if j == 0 else (ib if j == m - 1 else own.get(j))

    for k in range(m):
        r = region_at(k)
        lab = "-" if r is None else ("A" if r in reach_a else ("B" if r in reach_b else "x"))
        side[k] = lab
        nxt = next((region_at(j) for j in range(k + 1, m) if region_at(j) is not None), None)
        d_next = float(depth[r, nxt]) if (r is not None and nxt is not None) else float("nan")
        cprev = bool(viol[r, k - 1] <= 1e-9) if (r is not None and k > 0) else None
        cnext = bool(viol[r, k + 1] <= 1e-9) if (r is not None and k < m - 1) else None
        lines.append(
            f"{k:3d} {lab} {'' if r is None else names[r]:>5s} cheb {cheb[r] if r is not None else 0:.4f} "
            f"contains k-1 {cprev!s:5s} k+1 {cnext!s:5s} depth(next region) {d_next:+.4f} "
            f"cert {bool(cert[r]) if r is not None else '-'} step {steps[k] if k < m - 1 else 0:.4f}"
        )
    print("\n".join(lines))
    last_a = max(k for k in range(m) if side[k] == "A")
    first_b = min(k for k in range(m) if side[k] == "B")
    out["last_point_in_Ra_component"] = last_a
    out["first_point_in_Rb_component"] = first_b
    out["labels"] = "".join(side[k] for k in range(m))
    print(
        f"labels along the path (A: reached from R_a, B: from R_b, x: neither, -: no region): {out['labels']}"
    )
    print(f"last path index whose region is reached from R_a: {last_a}; first reached from R_b: {first_b}")

    # --- collision checks (the checker of the regenerated scene)
    from gcsbridge.bench import harness
    from gcsbridge.bench.bridging import make_problem

    problem = make_problem("cage", np.random.default_rng(harness.trial_seed(0, int(z["trial"]), 0)))
    assert np.allclose(problem.goal, z["goal"]) and np.allclose(problem.start, z["start"]), "scene mismatch"
    ck = problem.checker
    free_fine = np.asarray(ck.edges_free(Q[:-1], Q[1:], 0.001), bool)
    out["path_segments_in_collision_step_1e-3"] = np.flatnonzero(~free_fine).tolist()
    print(f"dense check at 0.001: segments in collision {out['path_segments_in_collision_step_1e-3']}")
    rng = np.random.default_rng(0)
    window = sorted(set(range(max(1, last_a - 3), min(m - 1, first_b + 4))) | set(failed))
    clr = {k: clearance_estimate(ck, Q[k], rng) for k in window}
    out["clearance_upper_bound"] = {int(k): v for k, v in clr.items()}
    print(
        "clearance (upper bound, random directions) around the gap:", {k: round(v, 4) for k, v in clr.items()}
    )

    # --- extent of each region along the path's direction at its seed, own-seed containment
    ext_lines = []
    ext = {}
    for k in range(max(1, last_a - 8), min(m - 1, first_b + 5)):
        r = own.get(k)
        if r is None:
            continue
        d = Q[k + 1] - Q[k - 1]
        d /= np.linalg.norm(d)
        A, b = regions[r]
        lo_hi = []
        for sgn in (1.0, -1.0):
            res = linprog(sgn * d, A_ub=A, b_ub=b, bounds=[(None, None)] * len(d), method="highs")
            lo_hi.append(sgn * res.fun - float(d @ Q[k]))
        ext[k] = (lo_hi[0], lo_hi[1])
        ext_lines.append(f"{k}: [{lo_hi[0]:+.4f}, {lo_hi[1]:+.4f}] own seed violation {viol[r, k]:+.1e}")
    out["extent_along_path"] = {int(k): [float(v[0]), float(v[1])] for k, v in ext.items()}
    out["own_seed_contained"] = bool(all(viol[own[k], k] <= 1e-9 for k in own))
    print("extent of region k along the path tangent, relative to q_k (neighbours at about -/+ one step):")
    print("\n".join(ext_lines))

    # --- clearance profile along the path at 0.01 spacing around the gap
    lo_k, hi_k = max(0, last_a - 3), min(m - 1, first_b + 3)
    prof = []
    for k in range(lo_k, hi_k):
        for t in np.arange(0.0, 1.0, 0.1):
            q = Q[k] + t * (Q[k + 1] - Q[k])
            prof.append((k + t, clearance_estimate(ck, q, rng, num_dirs=128, t_max=0.03)))
    below = [round(float(s), 1) for s, c in prof if c <= 0.01]
    out["clearance_profile"] = [[float(s), float(c)] for s, c in prof]
    out["path_parameter_with_clearance_le_margin"] = below
    print(f"clearance profile (path parameter k + t, upper bound <= 0.03) from {lo_k} to {hi_k}:")
    print(" ".join(f"{s:.1f}:{c:.4f}" for s, c in prof))
    print(f"path parameters with clearance <= 0.01 (the margin): {below}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("npz", type=Path)
    args = ap.parse_args()
    out = analyse(args.npz)
    path = args.npz.with_name(args.npz.stem + "_summary.json")
    path.write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    print(f"summary: {path}")


if __name__ == "__main__":
    main()
