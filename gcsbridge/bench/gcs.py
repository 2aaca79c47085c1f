"""``gcsbridge bench gcs``: GCS trajectory optimization build and solve time, side by side with Drake.

Cases (each with the paper's cost ``L + T`` of Eq. (11) unless stated):

* ``simple2d-o1``: Drake's SimpleEnv2D, order 1, path length only, ``h_min = 1`` (Drake's BasicShortestPath);
* ``simple2d-o3``: SimpleEnv2D, order 3, ``L + T``, ``|v| <= 1`` per axis;
* ``corridor3d-8``: the issue-13 corridor of 8 overlapping 3-D boxes
  (:func:`gcsbridge.gcs.fixtures.corridor_3d_boxes`), order 3, ``L + T``, ``|v| <= 1``;
* ``chain7d-N``: a synthetic 7-D branching chain of ``N`` overlapping polytopes
  (:func:`gcsbridge.gcs.fixtures.synthetic_region_chain`), order 3, ``L + T``, ``|v| <= 1`` (stand-in for a
  Panda map).

For each case gcsbridge is timed on a first query (vertex sets, preprocessing, program build, CVXPY
compilation, relaxation solve, rounding, restrictions) and on a second query with other endpoints in the same
regions (the compiled program is reused). When ``pydrake`` is importable, Drake's
``GcsTrajectoryOptimization.SolvePath`` runs on the same regions, the same edges, costs and bounds, with
Clarabel, in the same process; its region path is read off its trajectory and, when it differs from ours, our
convex restriction on Drake's path gives the same-path cost comparison. Results are printed and, with
``--out``, written to ``<out>/gcs_bench.json``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

from .harness import region_arrays, write_npz

__all__ = ["add_arguments", "run", "save_gcs_map", "load_gcs_map", "GcsMap", "compare_waypoint_gcs"]

MAP_FORMAT = "gcsbridge-gcs-map-1"
"""Value of the ``format`` entry of a map file written by :func:`save_gcs_map`."""


@dataclasses.dataclass(frozen=True)
class GcsMap:
    """A region map with the waypoints and velocity bounds of one GCS query (the content of a map file).

    Attributes
    ----------
    regions : list of HPolyhedron
    edges : list of (int, int)
        Intersecting region pairs ``i < j`` (indices into ``regions``).
    waypoints : np.ndarray, shape (k, n)
        ``q_0 -> q_1 -> ... -> q_{k-1}`` (``k >= 2``), planned leg by leg.
    velocity_lower, velocity_upper : np.ndarray or None, shape (n,)
    meta : dict
        Free-form provenance (JSON text in the file: the command, commit, scene, generator).
    """

    regions: list
    edges: list
    waypoints: np.ndarray
    velocity_lower: np.ndarray | None = None
    velocity_upper: np.ndarray | None = None
    meta: dict = dataclasses.field(default_factory=dict)


def save_gcs_map(path, regions, edges, waypoints, *, velocity_lower=None, velocity_upper=None,
                 meta: dict | None = None) -> Path:
    """Write a GCS map file (``.npz``, compressed): ``A_k``, ``b_k`` of every region, the edges, the
    waypoints, the velocity bounds and ``meta`` (JSON). Read it back with :func:`load_gcs_map` (exact float64
    round trip).

    Raises
    ------
    InvalidInputError
        No regions, regions of different dimensions, waypoints not of shape ``(k >= 2, n)``, an edge out of
        range.
    """
    from ..errors import InvalidInputError

    regions = list(regions)
    if not regions:
        raise InvalidInputError("save_gcs_map: regions is empty")
    n = regions[0].ambient_dimension
    if any(R.ambient_dimension != n for R in regions):
        raise InvalidInputError("save_gcs_map: regions have different dimensions")
    W = np.atleast_2d(np.asarray(waypoints, dtype=float))
    if W.ndim != 2 or W.shape[1] != n or W.shape[0] < 2:
        raise InvalidInputError(f"save_gcs_map: waypoints must have shape (k >= 2, {n}), got {W.shape}")
    E = np.asarray(list(edges), dtype=np.int64).reshape(-1, 2)
    if E.size and (E.min() < 0 or E.max() >= len(regions) or np.any(E[:, 0] == E[:, 1])):
        raise InvalidInputError(
            f"save_gcs_map: edges must join two different regions in 0..{len(regions) - 1}")
    arrays = region_arrays(regions)
    for name, v in (("velocity_lower", velocity_lower), ("velocity_upper", velocity_upper)):
        if v is not None:
            arrays[name] = np.broadcast_to(np.asarray(v, float), (n,)).copy()
    return write_npz(path, format=np.array(MAP_FORMAT), num_regions=np.array(len(regions)), edges=E,
                     waypoints=W, meta=np.array(json.dumps(meta or {}, default=str)), **arrays)


def load_gcs_map(path) -> GcsMap:
    """Read a map file written by :func:`save_gcs_map`.

    Raises
    ------
    FileFormatError
        Not a map file (no ``format`` entry, another format, missing arrays).
    """
    from ..errors import FileFormatError
    from ..sets import HPolyhedron

    try:
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z.files or str(z["format"]) != MAP_FORMAT:
                raise FileFormatError(f"load_gcs_map: {path} is not a {MAP_FORMAT} file")
            m = int(z["num_regions"])
            regions = [HPolyhedron(z[f"A_{k}"], z[f"b_{k}"]) for k in range(m)]
            edges = [(int(i), int(j)) for i, j in z["edges"]]
            W = np.array(z["waypoints"], float)
            lo = np.array(z["velocity_lower"]) if "velocity_lower" in z.files else None
            hi = np.array(z["velocity_upper"]) if "velocity_upper" in z.files else None
            meta = json.loads(str(z["meta"]))
    except FileFormatError:
        raise
    except (KeyError, ValueError, OSError) as exc:
        raise FileFormatError(f"load_gcs_map: cannot read {path}: {exc}") from exc
    return GcsMap(regions, edges, W, lo, hi, meta)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="SimpleEnv2D and a 20-region 7-D chain only")
    parser.add_argument("--regions", type=int, nargs="+", default=[20, 40], help="sizes of the 7-D chains")
    parser.add_argument("--dim", type=int, default=7, help="dimension of the synthetic chains")
    parser.add_argument("--seed", type=int, default=0,
                        help="seed of the synthetic chains and of the rounding")
    parser.add_argument("--solver", default="CLARABEL", help="CVXPY solver for gcsbridge (default CLARABEL)")
    parser.add_argument("--repeats", type=int, default=1,
                        help="repeat each timing and keep the fastest "
                             "(at least 3 for cases under 20 regions)")
    parser.add_argument("--no-drake", action="store_true", help="skip Drake even when pydrake is importable")
    parser.add_argument("--corridors", type=int, default=0,
                        help="instead of the map cases: this many random 3-D box corridors "
                             "(gcs.fixtures.random_box_corridor, seeds 0..N-1), rounded cost vs Drake's")
    parser.add_argument("--calls", type=int, default=2, help="calls of ours per corridor (all must agree)")
    parser.add_argument("--map", type=Path, default=None,
                        help="instead of the cases: a map file (bench iris-compat --save-map) planned "
                             "through its waypoints, ours vs Drake in this process (gcs_map.json)")
    parser.add_argument("--order", type=int, default=None,
                        help="Bézier order for --map (default: the file's, else 3)")
    parser.add_argument("--verify", action="store_true",
                        help="with --map: check both trajectories densely against the map's scene")
    parser.add_argument("--profile", type=Path, default=None,
                        help="with --map: write a cProfile listing here")
    parser.add_argument("--out", type=Path, default=None, help="folder for gcs_bench.json")


def _cases(args):
    from ..gcs import GcsTrajoptOptions, simple_env_2d
    from ..gcs.fixtures import corridor_3d_boxes, synthetic_region_chain

    regions, s, g = simple_env_2d()
    yield ("simple2d-o1", regions, s, g,
           GcsTrajoptOptions(order=1, h_min=1.0, time_weight=0.0, max_rounded_paths=3))
    yield ("simple2d-o3", regions, s, g, GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0,
                                                            velocity_upper=1.0))
    regions, s, g = corridor_3d_boxes()
    yield ("corridor3d-8", regions, s, g, GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0,
                                                             velocity_upper=1.0))
    sizes = [20] if args.quick else args.regions
    for n in sizes:
        regions, s, g = synthetic_region_chain(args.dim, n, rng=args.seed)
        yield (f"chain{args.dim}d-{n}", regions, s, g,
               GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0, velocity_upper=1.0))


def _second_endpoints(opt, s, g, rng):
    """Other endpoints inside the same start/goal regions (a second query that can reuse the program)."""
    S, T = opt.regions_containing(s), opt.regions_containing(g)
    out = []
    for q, regs in ((s, S), (g, T)):
        for _ in range(50):
            cand = q + rng.normal(0, 0.05, q.shape)
            if opt.regions_containing(cand) == regs:
                out.append(cand)
                break
        else:
            out.append(q)
    return out


def _ours(regions, pairs, s, g, opts, solver, seed, repeats):
    from ..gcs import GcsTrajectoryOptimizer

    best = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        opt = GcsTrajectoryOptimizer(regions, edges=pairs, options=opts, solver=solver)
        res = opt.solve(s, g, rng=seed)
        wall = time.perf_counter() - t0
        s2, g2 = _second_endpoints(opt, s, g, np.random.default_rng(seed))
        t1 = time.perf_counter()
        res2 = opt.solve(s2, g2, rng=seed)
        wall2 = time.perf_counter() - t1
        rec = dict(
            status=res.status.name, cost=res.cost, relaxation_cost=res.relaxation_cost, gap=res.gap,
            region_path=list(res.region_path), wall_s=wall, setup_s=opt.setup_seconds,
            build_s=res.build_seconds, solve_s=res.solve_seconds, preprocessing_s=res.preprocessing_seconds,
            paths=res.num_paths_tried, edges=res.num_edges, pruned=res.num_edges_pruned, second_wall_s=wall2,
            second_build_s=res2.build_seconds,
            second_solve_s=res2.solve_seconds, second_status=res2.status.name,
        )
        if best is None or rec["wall_s"] < best["wall_s"]:
            best = rec
            best["_opt"] = opt
    return best


def _drake_program(regions, directed, s, g, opts):
    """Drake's ``GcsTrajectoryOptimization`` for one query ``s -> g`` on ``regions`` with our options' order,
    ``h`` bounds, costs and velocity bounds, and the ``GraphOfConvexSetsOptions`` matching ours (Clarabel,
    convex relaxation). Returns ``(gcs, regs, src, tgt, gcs_options)``."""
    from pydrake.geometry.optimization import GraphOfConvexSetsOptions
    from pydrake.geometry.optimization import HPolyhedron as DH
    from pydrake.geometry.optimization import Point
    from pydrake.planning import GcsTrajectoryOptimization
    from pydrake.solvers import ClarabelSolver

    n = regions[0].ambient_dimension
    gcs = GcsTrajectoryOptimization(n)
    regs = gcs.AddRegions([DH(R.A, R.b) for R in regions], directed, order=opts.order, h_min=opts.h_min,
                          h_max=opts.h_max)
    src = gcs.AddRegions([Point(s)], order=0, h_min=0.0)
    tgt = gcs.AddRegions([Point(g)], order=0, h_min=0.0)
    gcs.AddEdges(src, regs)
    gcs.AddEdges(regs, tgt)
    if opts.time_weight:
        gcs.AddTimeCost(opts.time_weight)
    if opts.path_length_weight:
        gcs.AddPathLengthCost(opts.path_length_weight)
    lb, ub = opts.velocity_bounds(n)
    if lb is not None or ub is not None:
        gcs.AddVelocityBounds(np.full(n, -np.inf) if lb is None else lb,
                              np.full(n, np.inf) if ub is None else ub)
    o = GraphOfConvexSetsOptions()
    o.solver = ClarabelSolver()
    o.convex_relaxation = True
    o.preprocessing = opts.preprocessing
    o.max_rounded_paths = opts.max_rounded_paths
    o.max_rounding_trials = opts.max_rounding_trials
    o.flow_tolerance = opts.flow_tolerance
    return gcs, regs, src, tgt, o


def _drake(regions, directed, s, g, opts, repeats):
    best = None
    for _ in range(max(1, repeats)):
        t0 = time.perf_counter()
        gcs, regs, src, tgt, o = _drake_program(regions, directed, s, g, opts)
        t1 = time.perf_counter()
        traj, result = gcs.SolvePath(src, tgt, o)
        t2 = time.perf_counter()
        path = []
        if result.is_success():  # Drake's vertex path (flows of the winning restriction), as region indices
            ids = {v.id(): k for k, v in enumerate(regs.Vertices())}
            G = gcs.graph_of_convex_sets()
            for e in G.GetSolutionPath(src.Vertices()[0], tgt.Vertices()[0], result, 0.5):
                if e.v().id() in ids:
                    path.append(ids[e.v().id()])
        rec = dict(success=bool(result.is_success()), cost=float(result.get_optimal_cost()), build_s=t1 - t0,
                   solve_s=t2 - t1, wall_s=t2 - t0, region_path=path)
        if best is None or rec["wall_s"] < best["wall_s"]:
            best = rec
    return best


def _passed(outcome) -> bool:
    """``outcome.success`` (every result object's name for it; ``.ok`` is a deprecated alias)."""
    return bool(outcome.success)


class _StageTimes:
    """CPU (``time.process_time``, all threads of this process) and wall time spent inside named functions.

    :meth:`wrap` replaces ``owner.attr`` (a module function or a class method) by a timing wrapper until
    :meth:`restore`; a missing attribute is skipped (its stage is then absent from :meth:`record`). Nested
    calls of the same stage are counted once. Used to split our GCS time into relaxation and rounding without
    editing :mod:`gcsbridge.gcs`.
    """

    def __init__(self) -> None:
        self.cpu: dict[str, float] = {}
        self.wall: dict[str, float] = {}
        self.calls: dict[str, int] = {}
        self._saved: list[tuple[object, str, object]] = []
        self._depth: dict[str, int] = {}
        self.active: str | None = None  # the outermost stage running now (read by _ClarabelLog)

    def wrap(self, owner, attr: str, stage: str) -> None:
        import functools

        fn = getattr(owner, attr, None)
        if fn is None:
            return
        self.cpu.setdefault(stage, 0.0)
        self.wall.setdefault(stage, 0.0)
        self.calls.setdefault(stage, 0)

        @functools.wraps(fn)
        def timed(*a, **kw):
            if self._depth.get(stage, 0):
                return fn(*a, **kw)
            self._depth[stage] = 1
            outer = self.active
            self.active = stage if outer is None else outer
            c0, w0 = time.process_time(), time.perf_counter()
            try:
                return fn(*a, **kw)
            finally:
                self.cpu[stage] += time.process_time() - c0
                self.wall[stage] += time.perf_counter() - w0
                self.calls[stage] += 1
                self._depth[stage] = 0
                self.active = outer

        self._saved.append((owner, attr, owner.__dict__[attr] if isinstance(owner, type) else fn))
        setattr(owner, attr, timed)

    def restore(self) -> None:
        for owner, attr, fn in reversed(self._saved):
            setattr(owner, attr, fn)
        self._saved.clear()

    def record(self) -> dict:
        return {k: {"cpu_s": self.cpu[k], "wall_s": self.wall[k], "calls": self.calls[k]} for k in self.cpu}


class _ClarabelLog:
    """Records size, iterations and in-solver time of every ``clarabel.DefaultSolver`` solve while installed
    (a proxy in place of ``clarabel.DefaultSolver``; the solver itself is untouched)."""

    def __init__(self, stages: "_StageTimes | None" = None) -> None:
        self.solves: list[dict] = []
        self._real = None
        self._stages = stages

    def install(self) -> None:
        try:
            import clarabel
        except ImportError:  # pragma: no cover - clarabel is a core dependency
            return
        real = clarabel.DefaultSolver
        log = self.solves
        stages = self._stages

        class _Proxy:
            def __init__(self, P, q, A, b, cones, settings):
                self._s = real(P, q, A, b, cones, settings)
                self._size = (int(A.shape[1]), int(A.shape[0]), int(A.nnz))

            def solve(self):
                sol = self._s.solve()
                log.append(dict(vars=self._size[0], rows=self._size[1], nnz=self._size[2],
                                iterations=int(sol.iterations), solve_time_s=float(sol.solve_time),
                                status=str(sol.status), stage=None if stages is None else stages.active))
                return sol

            def __getattr__(self, name):
                return getattr(self._s, name)

        self._real = real
        clarabel.DefaultSolver = _Proxy

    def restore(self) -> None:
        if self._real is not None:
            import clarabel

            clarabel.DefaultSolver = self._real
            self._real = None


def _ours_waypoints(regions, edges, W, opts, solver, rng, checker):
    """Our GCS through the waypoints as ``bench iris-compat`` runs it (one optimizer, ``solve(goals=...)``),
    with CPU and wall time of: setup, preprocessing, relaxation (program build + solve), rounding (path
    sampling), the convex restrictions; and the dense collision check of the trajectory when ``checker`` is
    given."""
    from ..gcs import GcsTrajectoryOptimizer
    from ..gcs import relaxation as _relax
    from ..gcs import trajopt as _trajopt

    st = _StageTimes()
    st.wrap(_trajopt, "preprocess_edges", "preprocessing")
    st.wrap(_relax.GcsConvexProgram, "__init__", "relaxation_build")
    st.wrap(_relax.GcsConvexProgram, "solve", "relaxation_solve")
    st.wrap(_trajopt, "sample_paths", "rounding_sample")
    st.wrap(_trajopt, "max_flow_path", "rounding_sample")
    st.wrap(_trajopt, "relaxed_edge_costs", "rounding_sample")
    st.wrap(_trajopt, "solve_convex_restrictions", "restrictions")
    clog = _ClarabelLog(st)
    try:
        clog.install()
        c0, w0 = time.process_time(), time.perf_counter()
        opt = GcsTrajectoryOptimizer(regions, edges=edges, options=opts, solver=solver)
        c1, w1 = time.process_time(), time.perf_counter()
        res = opt.solve(W[0], goals=list(W[1:]), rng=rng)
        c2, w2 = time.process_time(), time.perf_counter()
    finally:
        st.restore()
        clog.restore()
    stages = st.record()
    stages["setup"] = {"cpu_s": c1 - c0, "wall_s": w1 - w0, "calls": 1}
    legs = res.legs if res.legs else (res,)
    rec = dict(status=res.status.name, cost=float(res.cost), relaxation_cost=float(res.relaxation_cost),
               gap=float(res.gap), cpu_s=c2 - c0, wall_s=w2 - w0, stages=stages,
               legs=[dict(status=r.status.name, cost=float(r.cost), relaxation_cost=float(r.relaxation_cost),
                          region_path=list(r.region_path), paths_tried=r.num_paths_tried, edges=r.num_edges,
                          pruned=r.num_edges_pruned, solver=r.solver) for r in legs],
               verified=None, clarabel=clog.solves)
    if checker is not None and res.trajectory is not None:
        from ..verification import verify_trajectory

        c3 = time.process_time()
        ver = verify_trajectory(res.trajectory, checker, regions=opt.regions)
        rec["verified"] = _passed(ver)
        rec["verify_cpu_s"] = time.process_time() - c3
        rec["verify_points"] = int(ver.num_points)
    return rec, opt, res


def _drake_trajectory(traj):
    """Drake's CompositeTrajectory of Bézier segments as our :class:`~gcsbridge.gcs.trajectory.Trajectory`
    (order-0 point segments raised to the common order by repeating the point)."""
    from ..gcs.trajectory import Trajectory

    segs = [traj.segment(i) for i in range(traj.get_number_of_segments())]
    K = max(s.control_points().shape[1] for s in segs)
    P, h = [], []
    for s in segs:
        C = np.asarray(s.control_points(), float).T  # (N+1, n)
        if C.shape[0] < K:  # a point (order 0) or a lower order: same curve, degree-elevated only for a point
            if C.shape[0] != 1:
                raise ValueError("mixed Bézier orders other than points are not supported")
            C = np.repeat(C, K, axis=0)
        P.append(C)
        h.append(s.end_time() - s.start_time())
    return Trajectory(np.array(P), np.maximum(np.array(h), 1e-12), float(segs[0].start_time()))


def _drake_leg(regions, directed, s, g, opts, *, relaxation_only: bool):
    """Drake's ``GcsTrajectoryOptimization`` for one leg (fresh program: build, then solve), Clarabel.

    ``relaxation_only=False``: ``SolvePath`` as a user calls it (relaxation, rounding, restrictions in
    parallel).
    ``relaxation_only=True``: the same steps one by one, timed apart: ``SolvePath`` with
    ``max_rounded_paths = 0`` (preprocessing and relaxation), then ``GraphOfConvexSets.SamplePaths`` on its
    flows and ``SolveConvexRestriction`` on each sampled path (what ``SolvePath`` does after the relaxation;
    the restrictions run one after another here).
    """
    c0, w0 = time.process_time(), time.perf_counter()
    gcs, regs, src, tgt, o = _drake_program(regions, directed, s, g, opts)
    if relaxation_only:
        o.max_rounded_paths = 0
    c1, w1 = time.process_time(), time.perf_counter()
    traj, result = gcs.SolvePath(src, tgt, o)
    c2, w2 = time.process_time(), time.perf_counter()
    rec = dict(success=bool(result.is_success()), cost=float(result.get_optimal_cost()), region_path=[],
               build_cpu_s=c1 - c0, build_wall_s=w1 - w0, solve_cpu_s=c2 - c1, solve_wall_s=w2 - w1,
               cpu_s=c2 - c0, wall_s=w2 - w0)
    ids = {v.id(): k for k, v in enumerate(regs.Vertices())}
    G = gcs.graph_of_convex_sets()
    sv, tv = src.Vertices()[0], tgt.Vertices()[0]
    if relaxation_only:
        try:
            det = result.get_solver_details()
            rec["clarabel_iterations"] = int(det.iterations)
            rec["clarabel_solve_time_s"] = float(det.solve_time)
        except (AttributeError, RuntimeError, TypeError):  # another solver answered
            pass
        if result.is_success():
            o.max_rounded_paths = opts.max_rounded_paths
            paths = G.SamplePaths(sv, tv, result, o)
            c3, w3 = time.process_time(), time.perf_counter()
            costs = []
            for p in paths:
                r = G.SolveConvexRestriction(p, o)
                costs.append(float(r.get_optimal_cost()) if r.is_success() else float("nan"))
            c4, w4 = time.process_time(), time.perf_counter()
            rec.update(rounding_paths=len(paths), sample_cpu_s=c3 - c2, sample_wall_s=w3 - w2,
                       restrictions_cpu_s=c4 - c3, restrictions_wall_s=w4 - w3, rounding_cpu_s=c4 - c2,
                       rounding_wall_s=w4 - w2, restriction_costs=costs)
        return rec, traj
    if result.is_success():
        for e in G.GetSolutionPath(sv, tv, result, 0.5):
            if e.v().id() in ids:
                rec["region_path"].append(ids[e.v().id()])
    return rec, traj


def compare_waypoint_gcs(regions, edges, waypoints, options, *, solver: str = "CLARABEL", checker=None,
                         drake: bool = True, rng=None) -> dict:
    """Our GCS and Drake's ``GcsTrajectoryOptimization`` through the same waypoints on the same map, in this
    process.

    Ours runs exactly as ``bench iris-compat``'s GCS stage (one
    :class:`~gcsbridge.gcs.GcsTrajectoryOptimizer`, ``solve(q_0, goals=[q_1, ...])``, leg by leg). Drake runs
    each leg ``q_k -> q_{k+1}`` as one ``SolvePath`` on a fresh program with the same regions, directed edges,
    order, ``h`` bounds, costs, velocity bounds and rounding options, with Clarabel; it runs each leg twice:
    once as ``SolvePath`` (the headline time, cost and path) and once step by step (``SolvePath`` with
    ``max_rounded_paths = 0`` for preprocessing and relaxation, then ``SamplePaths`` and
    ``SolveConvexRestriction``), which gives Drake's relaxation and rounding times apart. Clarabel's iteration
    counts and in-solver times of the relaxations are recorded on both sides (``clarabel``), so a difference
    can be told apart into iterations and time per iteration.

    CPU times are ``time.process_time`` (every thread of this process: Drake's parallel preprocessing and
    restrictions included), wall times ``time.perf_counter``. When ``checker`` is given both trajectories are
    checked densely (:func:`gcsbridge.repair.verify_trajectory`).

    Returns
    -------
    dict
        ``ours`` (cost, relaxation cost, per-stage CPU/wall, per-leg records, ``verified``), ``drake`` (the
        same per leg, ``relaxation_cpu_s``, ``rounding_cpu_s``), and the ratios ours/Drake (``ratio_cpu``,
        ``ratio_wall``, ``ratio_relaxation_cpu``, ``ratio_rounding_cpu``), plus our cost on each of Drake's
        region paths (``ours_cost_on_drake_paths``) when the paths differ.
    """
    from ..gcs import solve_convex_restrictions

    W = np.atleast_2d(np.asarray(waypoints, float))
    ours, opt, res = _ours_waypoints(regions, edges, W, options, solver, rng, checker)
    out = dict(num_regions=len(regions), dim=regions[0].ambient_dimension, num_pairs=len(opt.pairs),
               num_legs=len(W) - 1, order=options.order, ours=ours)
    st = ours["stages"]

    def _cpu(*names):
        return sum(st[k]["cpu_s"] for k in names if k in st)

    ours["relaxation_cpu_s"] = _cpu("setup", "preprocessing", "relaxation_build", "relaxation_solve")
    ours["rounding_cpu_s"] = _cpu("rounding_sample", "restrictions")
    if not drake:
        return out
    legs, trajs = [], []
    for k in range(len(W) - 1):
        relax, _ = _drake_leg(regions, opt.directed_edges, W[k], W[k + 1], options, relaxation_only=True)
        full, traj = _drake_leg(regions, opt.directed_edges, W[k], W[k + 1], options, relaxation_only=False)
        full["relaxation_cost"] = relax["cost"]
        full["relaxation_run"] = relax
        legs.append(full)
        trajs.append(traj)
    ok = all(r["success"] for r in legs)
    dr = dict(success=ok, cost=float(sum(r["cost"] for r in legs)) if ok else float("nan"),
              relaxation_cost=float(sum(r["relaxation_cost"] for r in legs)),
              cpu_s=sum(r["cpu_s"] for r in legs), wall_s=sum(r["wall_s"] for r in legs),
              relaxation_cpu_s=sum(r["relaxation_run"]["cpu_s"] for r in legs),
              relaxation_wall_s=sum(r["relaxation_run"]["wall_s"] for r in legs),
              rounding_cpu_s=sum(r["relaxation_run"].get("rounding_cpu_s", float("nan")) for r in legs),
              rounding_wall_s=sum(r["relaxation_run"].get("rounding_wall_s", float("nan")) for r in legs),
              legs=legs, verified=None)
    if checker is not None and ok:
        from ..verification import verify_trajectory

        dr["verified"] = all(_passed(verify_trajectory(_drake_trajectory(t), checker)) for t in trajs)
    out["drake"] = dr
    out["ratio_cpu"] = ours["cpu_s"] / dr["cpu_s"]
    out["ratio_wall"] = ours["wall_s"] / dr["wall_s"]
    out["ratio_relaxation_cpu"] = ours["relaxation_cpu_s"] / max(dr["relaxation_cpu_s"], 1e-12)
    out["ratio_rounding_cpu"] = ours["rounding_cpu_s"] / max(dr["rounding_cpu_s"], 1e-12)
    same = []
    for k, (mine, theirs) in enumerate(zip(ours["legs"], legs)):
        p = theirs["region_path"]
        if p == mine["region_path"] or not theirs["success"] or not p:
            same.append(None if p != mine["region_path"] else mine["cost"])
            continue
        sols, _, _ = solve_convex_restrictions(opt.formulation, [tuple(p)], W[k], W[k + 1], solver=solver)
        same.append(float(sols[0].cost) if _passed(sols[0]) else float("nan"))
    out["ours_cost_on_drake_paths"] = same
    return out


def run_map(args, have_drake: bool) -> int:
    """``bench gcs --map FILE``: our GCS vs Drake's through the file's waypoints (see
    :func:`compare_waypoint_gcs`)."""
    from ..errors import FileFormatError
    from ..gcs import GcsTrajoptOptions

    try:
        m = load_gcs_map(args.map)
    except FileFormatError as exc:
        print(f"gcsbridge bench gcs: {exc}", file=sys.stderr)
        return 2
    order = args.order if args.order is not None else int(m.meta.get("order", 3))
    opts = GcsTrajoptOptions(
        order=order, velocity_lower=None if m.velocity_lower is None else tuple(m.velocity_lower),
        velocity_upper=None if m.velocity_upper is None else tuple(m.velocity_upper))
    checker = None
    if args.verify:
        scene = m.meta.get("scene")
        if scene != "bimanual_iiwa_shelves":
            print(f"gcsbridge bench gcs: --verify knows the scene 'bimanual_iiwa_shelves' only, the map says "
                  f"{scene!r}", file=sys.stderr)
            return 2
        from ..scenes import bimanual_shelves_scene, make_checker

        checker = make_checker(bimanual_shelves_scene())
    print(f"gcsbridge bench gcs --map {args.map}: {len(m.regions)} regions, "
          f"{m.regions[0].ambient_dimension}-D, "
          f"{len(m.edges)} pairs, {len(m.waypoints) - 1} legs, order {order}, cost L + T, drake="
          f"{'yes' if have_drake else 'no'}", flush=True)
    prof = None
    if args.profile is not None:
        import cProfile

        prof = cProfile.Profile()
        prof.enable()
    rec = compare_waypoint_gcs(m.regions, m.edges, m.waypoints, opts, solver=args.solver, checker=checker,
                               drake=have_drake, rng=args.seed)
    if prof is not None:
        import io
        import pstats

        prof.disable()
        buf = io.StringIO()
        pstats.Stats(prof, stream=buf).sort_stats("cumulative").print_stats(60)
        args.profile.parent.mkdir(parents=True, exist_ok=True)
        args.profile.write_text(buf.getvalue())
        print(f"wrote {args.profile} (cProfile of ours and Drake's calls; profiling slows Python code)")
    rec["map"] = str(args.map)
    rec["map_meta"] = m.meta
    print(format_map_comparison(rec))
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "gcs_map.json"
        path.write_text(json.dumps(rec, indent=1, default=float))
        print(f"wrote {path}")
    return 0


def format_map_comparison(rec: dict) -> str:
    """The result of :func:`compare_waypoint_gcs` as a small Markdown table (CPU and wall seconds)."""
    o = rec["ours"]
    st = o["stages"]

    def cw(d):
        return f"{d['cpu_s']:.2f} / {d['wall_s']:.2f}" if d else "–"

    lines = ["| | cost L + T | relaxation cost | verified | CPU / wall (s) total | relaxation | rounding |",
             "|---|---|---|---|---|---|---|"]
    relax_w = sum(st[k]["wall_s"] for k in ("setup", "preprocessing", "relaxation_build", "relaxation_solve")
                  if k in st)
    round_w = sum(st[k]["wall_s"] for k in ("rounding_sample", "restrictions") if k in st)
    lines.append(f"| gcsbridge | {o['cost']:.4f} ({o['status']}) | {o['relaxation_cost']:.4f} | "
                 f"{o['verified']} | "
                 f"{o['cpu_s']:.2f} / {o['wall_s']:.2f} | {o['relaxation_cpu_s']:.2f} / {relax_w:.2f} | "
                 f"{o['rounding_cpu_s']:.2f} / {round_w:.2f} |")
    d = rec.get("drake")
    if d:
        lines.append(f"| Drake | {d['cost']:.4f} ({'success' if d['success'] else 'failed'}) | "
                     f"{d['relaxation_cost']:.4f} | {d['verified']} | {d['cpu_s']:.2f} / {d['wall_s']:.2f} | "
                     f"{d['relaxation_cpu_s']:.2f} / {d['relaxation_wall_s']:.2f} | "
                     f"{d['rounding_cpu_s']:.2f} / "
                     f"{d['rounding_wall_s']:.2f} |")
        lines.append(f"| ours / Drake | | | | {rec['ratio_cpu']:.2f} / {rec['ratio_wall']:.2f} | "
                     f"{rec['ratio_relaxation_cpu']:.2f} (CPU) | {rec['ratio_rounding_cpu']:.2f} (CPU) |")
    lines.append("")
    lines.append("our stages (CPU / wall s, calls): " + "; ".join(
        f"{k} {v['cpu_s']:.2f} / {v['wall_s']:.2f} ({v['calls']})" for k, v in st.items()))
    relax = [c for c in o.get("clarabel", []) if c.get("stage") == "relaxation_solve"]
    if relax:
        line = ("Clarabel on the relaxations, ours: " + ", ".join(
            f"{c['iterations']} iterations {c['solve_time_s']:.2f} s "
            f"({c['vars']} variables, {c['rows']} rows)"
            for c in relax))
        if d:
            line += "; Drake: " + ", ".join(
                f"{r.get('clarabel_iterations', '?')} iterations "
                f"{r.get('clarabel_solve_time_s', float('nan')):.2f} s"
                for r in (leg["relaxation_run"] for leg in d["legs"]))
        lines.append(line + " (in-solver wall times)")
    for k, leg in enumerate(o["legs"]):
        tail = ""
        if d:
            dl = d["legs"][k]
            tail = (f"; Drake cost {dl['cost']:.4f}, relaxation {dl['relaxation_cost']:.4f}, path "
                    f"{'same' if dl['region_path'] == leg['region_path'] else dl['region_path']}")
            oc = rec.get("ours_cost_on_drake_paths", [None] * (k + 1))[k]
            if dl["region_path"] != leg["region_path"] and oc is not None:
                tail += f" (ours on Drake's path: {oc:.4f})"
        lines.append(f"leg {k}: ours cost {leg['cost']:.4f}, relaxation {leg['relaxation_cost']:.4f}, path "
                     f"{leg['region_path']}, {leg['paths_tried']} paths, {leg['edges']} edges "
                     f"({leg['pruned']} "
                     f"pruned){tail}")
    return "\n".join(lines)


def corridor_case(seed: int):
    """Regions, start, goal and options of random corridor ``seed`` (order 3, ``h_min = 1e-6``, ``|v| <= 1``,
    L+T)."""
    from ..gcs import GcsTrajoptOptions
    from ..gcs.fixtures import random_box_corridor
    from ..sets import HPolyhedron

    lo, hi, s, g = random_box_corridor(rng=seed)
    regions = [HPolyhedron.from_box(a, b) for a, b in zip(lo, hi)]
    return regions, s, g, GcsTrajoptOptions(order=3, h_min=1e-6, velocity_lower=-1.0, velocity_upper=1.0)


def run_corridors(args, have_drake: bool) -> int:
    """Random corridors: every call of ours vs Drake's ``SolvePath`` (same regions, edges, costs, bounds)."""
    from ..gcs import GcsTrajectoryOptimizer, solve_gcs_trajopt

    rows = []
    print(f"gcsbridge bench gcs --corridors {args.corridors}: {args.calls} calls of ours per corridor, "
          f"drake={'yes' if have_drake else 'no'}")
    print(f"{'seed':>4s} {'ours cost':>11s} {'relax':>10s} {'calls agree':>11s} {'ours s':>7s} | "
          f"{'drake cost':>11s} {'drake s':>7s} {'ours-drake':>11s}")
    for seed in range(args.corridors):
        regions, s, g, opts = corridor_case(seed)
        costs, walls = [], []
        for _ in range(max(1, args.calls)):
            t0 = time.perf_counter()
            res = solve_gcs_trajopt(regions, s, g, options=opts, solver=args.solver)
            walls.append(time.perf_counter() - t0)
            costs.append(res.cost)
        rec = dict(seed=seed, ours_costs=costs, relaxation_cost=res.relaxation_cost, ours_wall_s=min(walls),
                   region_path=list(res.region_path), agree=bool(np.ptp(costs) == 0.0))
        tail = ""
        if have_drake:
            directed = GcsTrajectoryOptimizer(regions, options=opts).directed_edges
            dr = _drake(regions, directed, s, g, opts, 1)
            rec["drake"] = dr
            rec["diff"] = max(costs) - dr["cost"]
            tail = f"{dr['cost']:11.6f} {dr['wall_s']:7.3f} {rec['diff']:+11.2e}"
        rows.append(rec)
        print(f"{seed:4d} {costs[0]:11.6f} {res.relaxation_cost:10.6f} "
              f"{'yes' if rec['agree'] else 'NO':>11s} "
              f"{rec['ours_wall_s']:7.3f} | {tail}")
    n = len(rows)
    agree = sum(r["agree"] for r in rows)
    print(f"{agree}/{n} corridors: all {args.calls} calls of ours returned the identical cost")
    if have_drake:
        d = np.array([r["diff"] for r in rows])
        ours_t = sum(r["ours_wall_s"] for r in rows)
        dr_t = sum(r["drake"]["wall_s"] for r in rows)
        print(f"ours - drake: max {d.max():+.2e}, min {d.min():+.2e}; worse than drake by > 1e-4: "
              f"{int(np.sum(d > 1e-4))}/{n}; better by > 1e-4: {int(np.sum(d < -1e-4))}/{n}; "
              f"total wall ours {ours_t:.2f} s vs drake {dr_t:.2f} s (ratio {ours_t / dr_t:.2f})")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "gcs_corridors.json"
        path.write_text(json.dumps(rows, indent=2, default=float))
        print(f"wrote {path}")
    return 0


def run(args) -> int:
    from ..gcs import GcsTrajectoryOptimizer, solve_convex_restrictions

    try:
        if args.no_drake:
            raise ImportError
        import pydrake  # noqa: F401

        have_drake = True
    except ImportError:
        have_drake = False
    if getattr(args, "map", None) is not None:
        return run_map(args, have_drake)
    if getattr(args, "corridors", 0):
        return run_corridors(args, have_drake)
    rows = []
    print(f"gcsbridge bench gcs: solver={args.solver}, drake={'yes' if have_drake else 'no'}")
    hdr = (f"{'case':14s} {'edges':>5s} {'ours cost':>11s} {'relax':>9s} {'wall s':>7s} {'build':>6s} "
           f"{'solve':>6s}"
           f" {'2nd s':>6s} | {'drake cost':>11s} {'wall s':>7s} {'same':>4s} {'rel.diff':>9s} {'ratio':>6s}")
    print(hdr)
    for name, regions, s, g, opts in _cases(args):
        probe = GcsTrajectoryOptimizer(regions, options=opts)
        pairs = probe.pairs
        # small cases: best of 3 (first calls pay one-time import and initialization costs on both sides)
        reps = max(args.repeats, 3) if len(regions) < 20 else args.repeats
        ours = _ours(regions, pairs, s, g, opts, args.solver, args.seed, reps)
        opt = ours.pop("_opt")
        rec = dict(case=name, num_regions=len(regions), dim=regions[0].ambient_dimension,
                   num_pairs=len(pairs), ours=ours)
        if have_drake:
            dr = _drake(regions, probe.directed_edges, s, g, opts, reps)
            rec["drake"] = dr
            same = dr["region_path"] == ours["region_path"]
            ref = dr["cost"]
            ours_same = ours["cost"]
            if not same and dr["success"] and -1 not in dr["region_path"] and dr["region_path"]:
                sols, _, _ = solve_convex_restrictions(opt.formulation, [tuple(dr["region_path"])], s, g,
                                                       solver=args.solver)
                ours_same = sols[0].cost if _passed(sols[0]) else float("nan")
            rec["same_path"] = same
            rec["ours_cost_on_drake_path"] = ours_same
            rec["rel_diff_same_path"] = abs(ours_same - ref) / max(abs(ref), 1e-12)
            rec["wall_ratio"] = ours["wall_s"] / dr["wall_s"]
            tail = (f"{dr['cost']:11.6f} {dr['wall_s']:7.3f} {'yes' if same else 'no':>4s} "
                    f"{rec['rel_diff_same_path']:9.2e} {rec['wall_ratio']:6.2f}")
        else:
            tail = "(drake not installed)"
        rows.append(rec)
        print(f"{name:14s} {ours['edges']:5d} {ours['cost']:11.6f} {ours['relaxation_cost']:9.4f} "
              f"{ours['wall_s']:7.3f} {ours['build_s'] + ours['preprocessing_s']:6.3f} "
              f"{ours['solve_s']:6.3f} "
              f"{ours['second_wall_s']:6.3f} | {tail}")
    print("wall = first query end to end; build = vertex sets + preprocessing + program assembly "
          "(+ CVXPY compile"
          " for solvers other than Clarabel);"
          " 2nd = second query on the same map (compiled program reused); ratio = ours/drake wall time;"
          " rel.diff = cost difference on the same region path")
    if args.out is not None:
        args.out.mkdir(parents=True, exist_ok=True)
        path = args.out / "gcs_bench.json"
        path.write_text(json.dumps(rows, indent=2, default=float))
        print(f"wrote {path}")
    return 0
