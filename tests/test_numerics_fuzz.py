"""Numerical robustness of the LP / conic entry points (issue 13): fuzzing, fixtures, the fallback chain.

Every check compares gcsbridge against a formulation it does not share code with:

* Chebyshev centre and intersection margin: :func:`scipy.optimize.linprog` written out here (original rows for
  the radius, unit rows for the margin), never :func:`gcsbridge._lp.solve_lp`.
* Witness points: feasibility of both points, the exact gap of mirrored pairs (``dist = gap`` by
  construction), and a duality certificate: along ``w = (q - p) / ||q - p||`` the LP gap
  ``min_Q w^T y - max_P w^T x`` is a lower bound on the distance (weak duality), so ``||p - q||`` is optimal
  iff it matches that bound.
* MVE: containment of the ellipsoid (every row), a volume at least the Chebyshev ball's, and on a subsample
  the volume of Drake's ``MaximumVolumeInscribedEllipsoid`` (when pydrake is installed) or of SCS on the
  textbook formulation without our rescaling.

The seeded sweep draws pairs in 2-7 D of five kinds (overlapping, disjoint at a known gap, touching, nested,
nearly parallel faces), mapped by a random rotation, anisotropic stretch (up to 10x) and scale
``10^U(-4, 4)``.
The default suite runs ``GCSBRIDGE_FUZZ_PAIRS`` pairs (default 250); the full sweep is::

    GCSBRIDGE_FUZZ_PAIRS=10000 python -m pytest -q tests/test_numerics_fuzz.py -k sweep
    python tests/test_numerics_fuzz.py --pairs 10000          # same sweep, prints a summary line

Ambiguous cases are not judged: a margin within ``band = 1e-6 L`` of 0 (``L`` the length scale of the pair)
may be decided either way, as the solvers' feasibility tolerances allow.
"""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import time
import warnings

import numpy as np
import pytest
import scipy.optimize
from hypothesis import given
from hypothesis import strategies as st

from gcsbridge import _lp
from gcsbridge.errors import EmptySetError, SolverError, SolverFailedError
from gcsbridge.overlap import intersects, witness_points
from gcsbridge.sets import HPolyhedron, unit_ball_log_volume

from strategies import mirror_across, random_polytope, support_point

DATA = os.path.join(os.path.dirname(__file__), "data")
KINDS = ("overlap", "disjoint", "touching", "nested", "near_parallel")

try:  # Drake as the MVE oracle when installed (a peer, never a runtime dependency)
    from pydrake.geometry.optimization import HPolyhedron as _DrakeHPolyhedron
except ImportError:  # pragma: no cover - depends on the environment
    _DrakeHPolyhedron = None


# ---------------------------------------------------------------------------------------------- oracles
def _linprog(c, A_ub, b_ub, n_free, bounds=None):
    """SciPy's linprog, trying its three HiGHS methods until one ends optimal / infeasible / unbounded (the
    oracle must not fail where we ask gcsbridge not to)."""
    bounds = [(None, None)] * n_free if bounds is None else bounds
    for method in ("highs", "highs-ipm", "highs-ds"):
        res = scipy.optimize.linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=bounds, method=method)
        if res.status in (0, 2, 3):
            return res
    return res


def oracle_chebyshev_radius(P: HPolyhedron) -> float | None:
    """``max r  s.t.  a_i^T x + ||a_i|| r <= b_i`` by SciPy on the original rows; ``None`` if infeasible."""
    n = P.ambient_dimension
    nr = np.linalg.norm(P.A, axis=1)
    res = _linprog(np.r_[np.zeros(n), -1.0], np.hstack([P.A, nr[:, None]]), P.b, 0,
                   bounds=[(None, None)] * n + [(0, None)])
    if res.status == 2:
        return None
    assert res.status == 0, res.message
    return float(res.x[-1])


def oracle_margin(P: HPolyhedron, Q: HPolyhedron) -> float:
    """``max r  s.t.  â_i^T x + r <= b̂_i`` over the unit rows of both (r free; bounded since P is
    bounded)."""
    A = np.vstack([P.A, Q.A])
    b = np.concatenate([P.b, Q.b])
    nr = np.linalg.norm(A, axis=1)
    n = A.shape[1]
    res = _linprog(
        np.r_[np.zeros(n), -1.0], np.hstack([A / nr[:, None], np.ones((len(b), 1))]), b / nr, n + 1
    )
    assert res.status == 0, res.message
    return float(res.x[-1])


def oracle_support(P: HPolyhedron, w: np.ndarray) -> float:
    """``max w^T x`` over ``P`` (SciPy)."""
    res = _linprog(-w, P.A, P.b, P.ambient_dimension)
    assert res.status == 0, res.message
    return float(-res.fun)


def oracle_distance(P: HPolyhedron, Q: HPolyhedron) -> float:
    """``min ||p - q||`` by SCS at 1e-10 on the unit rows (a different solver than gcsbridge's Clarabel;
    called on sets in the oracle frame, where absolute tolerances are adequate), or by Clarabel at 1e-12 on
    the same plain formulation where SCS does not converge. OSQP on ``||p - q||^2`` was tried
    first and is not accurate enough (errors of 1e-5 relative, checked against Clarabel and SCS)."""
    import cvxpy as cp

    n = P.ambient_dimension

    def rows(R):
        nr = np.linalg.norm(R.A, axis=1)
        return R.A / nr[:, None], R.b / nr

    (AP, bP), (AQ, bQ) = rows(P), rows(Q)
    p, q = cp.Variable(n), cp.Variable(n)
    prob = cp.Problem(cp.Minimize(cp.norm(p - q, 2)), [AP @ p <= bP, AQ @ q <= bQ])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prob.solve(solver="SCS", eps_abs=1e-10, eps_rel=1e-10, max_iters=200_000)
        if prob.status != cp.OPTIMAL:  # SCS not converged (seen once in 10,000 pairs): Clarabel at 1e-12 here
            prob.solve(solver="CLARABEL", tol_gap_abs=1e-12, tol_gap_rel=1e-12, tol_feas=1e-12)
    return float(prob.value)


ORACLE_FAILURES = {"drake": 0}


def oracle_mve_log_volume(P: HPolyhedron) -> float:
    """Log-volume of the MVE by Drake (if installed) or by SCS on the textbook program (shifted to a point of
    ``P`` found by linprog, no other scaling). Where Drake itself fails (it does, on some thin sets: Clarabel
    InsufficientProgress) SCS is used and the failure counted in ``ORACLE_FAILURES``."""
    if _DrakeHPolyhedron is not None:
        try:
            return math.log(_DrakeHPolyhedron(P.A, P.b).MaximumVolumeInscribedEllipsoid().CalcVolume())
        except RuntimeError:
            ORACLE_FAILURES["drake"] += 1
    import cvxpy as cp

    n = P.ambient_dimension
    x0 = _linprog(np.zeros(n), P.A, P.b, n).x
    B = cp.Variable((n, n), PSD=True)
    d = cp.Variable(n)
    prob = cp.Problem(cp.Maximize(cp.log_det(B)), [cp.norm(P.A @ B, 2, axis=1) + P.A @ d <= P.b - P.A @ x0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        prob.solve(solver="SCS", eps_abs=1e-9, eps_rel=1e-9, max_iters=100_000)
    return unit_ball_log_volume(n) + float(np.linalg.slogdet(B.value)[1])


# --------------------------------------------------------------------------------------------- pair generator
@dataclasses.dataclass
class Pair:
    kind: str
    dim: int
    P: HPolyhedron
    Q: HPolyhedron
    L: float  # length scale of the pair
    gap: float | None  # exact distance when known (mirrored pairs)
    label: str
    c0: np.ndarray  # the generator's similarity frame x = c0 + s y (used by the oracles, not by gcsbridge)
    s: float

    def oracle_frame(self, R: HPolyhedron) -> HPolyhedron:
        """``{y : c0 + s y in R}``: the set at scale ~1, where the oracles' absolute tolerances are
        adequate."""
        return HPolyhedron(R.A * self.s, R.b - R.A @ self.c0)


def _frame(rng, dim, isotropic=False):
    """A random map ``x -> c0 + M x`` (rotation, stretch up to 10x, scale ``s = 10^U(-4,4)``).

    Returns ``M, c0``, the length scale ``L`` of the image and ``s``.
    """
    Qm, R = np.linalg.qr(rng.standard_normal((dim, dim)))
    Qm = Qm * np.sign(np.diag(R))
    stretch = np.ones(dim) if isotropic else 10.0 ** rng.uniform(-0.5, 0.5, dim)
    s = 10.0 ** rng.uniform(-4.0, 4.0)
    M = s * (Qm * stretch)
    c0 = s * rng.uniform(-20.0, 20.0, dim)
    return M, c0, s * float(stretch.max()), s


def _mapped(P: HPolyhedron, M, c0) -> HPolyhedron:
    """The image ``{c0 + M x : x in P}`` = ``{y : A M^{-1} y <= b + A M^{-1} c0}``."""
    Minv = np.linalg.inv(M)
    A = P.A @ Minv
    return HPolyhedron(A, P.b + A @ c0)


def _unit(rng, d):
    u = rng.standard_normal(d)
    return u / np.linalg.norm(u)


def make_pair(seed: int, index: int) -> Pair:
    """Pair number ``index`` of the sweep with ``seed`` (reproducible one by one)."""
    rng = np.random.default_rng([seed, index])
    kind = KINDS[index % len(KINDS)]
    dim = int(rng.integers(2, 8))
    P, c = random_polytope(rng, dim, extra_faces=int(rng.integers(0, 3 * dim + 4)))
    gap = None
    if kind == "overlap":
        Q, _ = random_polytope(rng, dim, center=c + rng.uniform(-2.0, 2.0, dim),
                               extra_faces=int(rng.integers(0, 3 * dim + 4)))
    elif kind in ("disjoint", "touching"):
        u = _unit(rng, dim)
        _, h = support_point(P, u)
        Q = mirror_across(P, u, h)
        if kind == "disjoint":
            gap = float(10.0 ** rng.uniform(-3.0, 0.5))
            Q = HPolyhedron(Q.A, Q.b + gap * (Q.A @ u))  # translate by gap * u
    elif kind == "nested":
        lam = float(10.0 ** rng.uniform(-3.0, -0.05))
        x0 = c  # inside P by construction
        Q = HPolyhedron(P.A, lam * P.b + (1.0 - lam) * (P.A @ x0))  # x0 + lam (P - x0)
        if rng.random() < 0.5:
            P, Q = Q, P
    else:  # near_parallel: a face of Q nearly parallel to a face of P, across a tiny gap / overlap
        u = _unit(rng, dim)
        xs, h = support_point(P, u)
        eps = float(10.0 ** rng.uniform(-9.0, -3.0))
        u2 = u + eps * _unit(rng, dim)
        u2 /= np.linalg.norm(u2)
        g = float(rng.choice([-1.0, 0.0, 1.0]) * 10.0 ** rng.uniform(-9.0, -2.0))
        Qb, _ = random_polytope(rng, dim, center=c + 1.5 * u, extra_faces=int(rng.integers(0, dim + 2)))
        Q = Qb.add_halfspaces(-u2[None, :], [-(h + g)])  # u2^T x >= h + g
        # and P itself gets a second, nearly parallel copy of its face u (a near-duplicate row)
        P = P.add_halfspaces(u2[None, :] * 3.0, [3.0 * (h + abs(g))])
        if (
            oracle_chebyshev_radius(Q) is None
        ):  # the extra face emptied Q: the face alone, in a box around the
            Q = HPolyhedron.from_box(xs - 4.0, xs + 4.0).add_halfspaces(
                -u2[None, :], [-(h + g)]
            )  # support point
    # disjoint pairs: a similarity map (rotation and scale), so that the exact gap is known after the map
    M, c0, L, s = _frame(rng, dim, isotropic=(kind == "disjoint"))
    gap = gap * s if gap is not None else None
    P, Q = _mapped(P, M, c0), _mapped(Q, M, c0)
    return Pair(
        kind, dim, P, Q, L, gap, f"seed={seed} index={index} kind={kind} dim={dim} scale={L:.3g}", c0, s
    )


# ---------------------------------------------------------------------------------------------- checks
@dataclasses.dataclass
class Report:
    pairs: int = 0
    solver_errors: int = 0
    wrong: int = 0
    warnings: int = 0
    mve_oracle: int = 0
    fallback_answers: int = 0
    failures: list = dataclasses.field(default_factory=list)

    def fail(self, label, what):
        self.wrong += 1
        if len(self.failures) < 20:
            self.failures.append(f"{label}: {what}")


def _inside(P: HPolyhedron, x, tol) -> bool:
    nr = np.linalg.norm(P.A, axis=1)
    return bool(np.all((P.A @ x - P.b) / nr <= tol))


def check_pair(pair: Pair, report: Report, *, mve_oracle: bool) -> None:
    """Run chebyshev_center, intersects, witness_points and MVE on ``pair`` and judge them against the
    oracles."""
    P, Q, L, lab = pair.P, pair.Q, pair.L, pair.label
    band = 1e-6 * L + 1e-9
    report.pairs += 1
    # oracles first (their own warnings do not count)
    Po, Qo, sc = pair.oracle_frame(P), pair.oracle_frame(Q), pair.s
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rP = oracle_chebyshev_radius(Po)
        rP = None if rP is None else sc * rP
        marg = sc * oracle_margin(Po, Qo)
    PQ = P.intersection(Q)
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            # Chebyshev centre of P (non-empty by construction)
            cP, rad = P.chebyshev_center()
            if rP is None or abs(rad - rP) > band or not _inside(P, cP, band - rad):
                report.fail(lab, f"chebyshev_center(P) radius {rad!r} vs linprog {rP!r}")
            # Chebyshev centre of the intersection: empty / radius consistent with the margin LP
            try:
                cI, rI = PQ.chebyshev_center()
            except EmptySetError:
                if marg > band:
                    report.fail(lab, f"chebyshev_center(P∩Q) says empty, margin LP {marg:.3g}")
            else:
                if marg < -band:
                    report.fail(
                        lab, f"chebyshev_center(P∩Q) radius {rI:.3g}, but margin LP {marg:.3g} (empty)"
                    )
                elif abs(rI - max(marg, 0.0)) > band or not _inside(PQ, cI, band):
                    report.fail(lab, f"chebyshev_center(P∩Q) radius {rI:.3g} vs margin LP {marg:.3g}")
            # intersects
            hit = intersects(P, Q)
            if (marg > band + 1e-7 and not hit) or (marg < -band - 1e-7 and hit):
                report.fail(lab, f"intersects={hit} but margin LP {marg:.3g}")
            # witness points
            w = witness_points(P, Q)
            wtol = band + (1e-7 if w.distance == 0.0 else 0.0)  # p = q may violate both by intersects' tol
            if not (_inside(P, w.q_a, wtol) and _inside(Q, w.q_b, wtol)):
                report.fail(lab, "witness points outside their sets")
            if marg > band + 1e-7 and w.distance != 0.0:
                report.fail(lab, f"intersecting (margin {marg:.3g}) but witness distance {w.distance:.3g}")
            if w.solver.split("+")[0] not in ("highs", "CLARABEL"):
                report.fallback_answers += 1
            # MVE of P
            E = P.max_volume_inscribed_ellipsoid()
            Cm = np.linalg.inv(E.A)
            reach = np.linalg.norm(P.A @ Cm, axis=1) + P.A @ E.center - P.b
            if np.any(reach / np.linalg.norm(P.A, axis=1) > band):
                report.fail(lab, f"MVE leaves P by {float(np.max(reach)):.3g}")
            ball = unit_ball_log_volume(pair.dim) + pair.dim * math.log(rad)
            if E.log_volume() < ball - 1e-6:
                report.fail(lab, f"MVE log-volume {E.log_volume():.6g} below the Chebyshev ball's {ball:.6g}")
        report.warnings += len(caught)
        if caught:
            report.fail(lab, f"solver warnings reached the user: {[str(c.message)[:60] for c in caught[:3]]}")
    except SolverError as exc:
        report.solver_errors += 1
        report.fail(lab, f"{type(exc).__name__}: {exc}")
        return
    except Exception as exc:  # any other exception on valid input is a bug too
        report.fail(lab, f"unexpected {type(exc).__name__}: {exc}")
        return
    # the witness distance against the duality certificate / the exact gap
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        if w.distance > 0:
            wdir = (w.q_b - w.q_a) / w.distance
            # min_Q w.y - max_P w.x <= dist, in the oracle frame (w is unchanged by a similarity map)
            lower = sc * (-oracle_support(Qo, -wdir) - oracle_support(Po, wdir))
            if lower < w.distance - band:  # not certified by this direction: an independent QP decides
                ref = sc * oracle_distance(Po, Qo)
                if abs(w.distance - ref) > band:
                    report.fail(lab, f"witness distance {w.distance:.8g}, SCS/Clarabel oracle {ref:.8g} "
                                     f"(LP lower bound {lower:.8g})")
        elif marg < -band - 1e-7:
            report.fail(lab, f"disjoint (margin {marg:.3g}) but witness distance 0")
        if pair.gap is not None and w.distance > 0 and abs(w.distance - pair.gap) > band:
            report.fail(lab, f"witness distance {w.distance:.6g}, exact gap {pair.gap:.6g}")
        if mve_oracle:
            report.mve_oracle += 1
            ref = oracle_mve_log_volume(Po) + pair.dim * math.log(sc)
            if (
                E.log_volume() < ref - 1e-4
            ):  # (a larger volume is fine: the ellipsoid was checked to be inside)
                report.fail(lab, f"MVE log-volume {E.log_volume():.8g} vs oracle {ref:.8g}")


def run_sweep(num_pairs: int, seed: int = 20261218, mve_every: int = 10) -> Report:
    report = Report()
    for i in range(num_pairs):
        check_pair(make_pair(seed, i), report, mve_oracle=(i % mve_every == 0))
    return report


def _pairs_from_env() -> int:
    return int(os.environ.get("GCSBRIDGE_FUZZ_PAIRS", "250"))


# ---------------------------------------------------------------------------------------------- tests
def test_seeded_sweep_no_solver_error_and_answers_agree_with_oracles():
    """The seeded sweep (250 pairs by default; ``GCSBRIDGE_FUZZ_PAIRS=10000`` for the full one)."""
    report = run_sweep(_pairs_from_env())
    assert report.solver_errors == 0 and report.wrong == 0, "\n".join(report.failures)
    assert report.pairs == _pairs_from_env()


@given(kind=st.sampled_from(range(len(KINDS))), index=st.integers(min_value=0, max_value=10**6),
       seed=st.integers(min_value=0, max_value=2**31 - 1))
def test_property_random_pairs_agree_with_oracles(kind, index, seed):
    report = Report()
    i = index - index % len(KINDS) + kind  # choose the kind
    check_pair(make_pair(seed, i), report, mve_oracle=True)
    assert report.solver_errors == 0 and report.wrong == 0, "\n".join(report.failures)


@given(dim=st.integers(min_value=2, max_value=7), seed=st.integers(min_value=0, max_value=2**31 - 1),
       log_scale=st.floats(min_value=-4.0, max_value=4.0))
def test_property_lp_entry_point_matches_linprog(dim, seed, log_scale):
    """solve_lp on random (possibly infeasible or unbounded) LPs: same status and value as linprog."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 4 * dim))
    A = rng.standard_normal((m, dim)) * 10.0 ** rng.uniform(-3, 3, (m, 1))  # badly scaled rows
    b = rng.standard_normal(m) * 10.0**log_scale
    c = rng.standard_normal(dim)
    lb = np.where(rng.random(dim) < 0.5, -10.0**log_scale * 5, -np.inf)
    ub = np.where(rng.random(dim) < 0.5, 10.0**log_scale * 5, np.inf)
    sol = _lp.solve_lp(c, A, b, lb, ub)
    ref = scipy.optimize.linprog(c, A_ub=A, b_ub=b, bounds=list(zip(np.where(np.isfinite(lb), lb, None),
                                                                      np.where(np.isfinite(ub), ub, None))),
                                 method="highs-ipm")
    expected = {0: "optimal", 2: "infeasible", 3: "unbounded"}.get(ref.status)
    if expected is None:  # the oracle itself had trouble: only require a definite answer
        assert sol.status in ("optimal", "infeasible", "unbounded")
        return
    assert sol.status == expected, (sol, ref.message)
    if expected == "optimal":
        assert abs(sol.fun - ref.fun) <= 1e-6 * (1.0 + abs(ref.fun))


# ---------------------------------------------------------------------------------------------- fixtures
def test_fixture_chebyshev_highs_unknown_gives_a_definite_answer():
    """HiGHS (presolve off) returned model status Unknown here; the chain answers, consistent with linprog."""
    d = np.load(os.path.join(DATA, "chebyshev_highs_unknown.npz"))
    P = HPolyhedron(d["A"], d["b"])
    ref = oracle_chebyshev_radius(P)
    assert ref is None  # SciPy's HiGHS: infeasible
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(EmptySetError):
            P.chebyshev_center()
        with pytest.raises(EmptySetError):
            P.bounding_box()
        assert P.is_empty()
        assert P.is_bounded()  # its rows include a box


def test_fixture_chebyshev_highs_unknown_needed_the_fallback():
    """Without the fallback chain the first solver gives no answer here (documents why the chain exists)."""
    d = np.load(os.path.join(DATA, "chebyshev_highs_unknown.npz"))
    A, b = d["A"], d["b"]
    n = A.shape[1]
    args = (np.r_[np.zeros(n), -1.0], np.hstack([A, np.linalg.norm(A, axis=1)[:, None]]), b,
            np.r_[np.full(n, -np.inf), 0.0], None)
    try:
        first = _lp.solve_lp(*args, fallback=False)
    except SolverFailedError as exc:
        assert exc.shape == (15, 4) and "15x4" in str(exc) and "row-norm ratio" in str(exc)
    else:  # pragma: no cover - a newer HiGHS may solve it directly
        pytest.skip(f"this HiGHS answers directly ({first.status})")
    sol = _lp.solve_lp(*args)
    assert sol.status == "infeasible" and sol.solver != "highs"


@pytest.mark.parametrize("solver", ["CLARABEL", "SCS"])
def test_fixture_mve_clarabel_fails_solved_every_time(solver):
    d = np.load(os.path.join(DATA, "mve_clarabel_fails.npz"))
    vols = []
    for _ in range(3):
        P = HPolyhedron(d["A"], d["b"])  # fresh instance: nothing cached on the set
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            E = P.max_volume_inscribed_ellipsoid(solver=solver)
        Cm = np.linalg.inv(E.A)
        assert np.all(np.linalg.norm(P.A @ Cm, axis=1) + P.A @ E.center <= P.b + 1e-9)
        vols.append(E.log_volume())
    ref = oracle_mve_log_volume(P)
    assert max(abs(v - ref) for v in vols) <= (1e-6 if solver == "CLARABEL" else 1e-3)


@pytest.mark.peers
@pytest.mark.skipif(_DrakeHPolyhedron is None, reason="pydrake not installed")
def test_fixture_mve_matches_drake_and_scs():
    d = np.load(os.path.join(DATA, "mve_clarabel_fails.npz"))
    P = HPolyhedron(d["A"], d["b"])
    vol = P.max_volume_inscribed_ellipsoid().volume()
    vol_drake = _DrakeHPolyhedron(d["A"], d["b"]).MaximumVolumeInscribedEllipsoid().CalcVolume()
    vol_scs = HPolyhedron(d["A"], d["b"]).max_volume_inscribed_ellipsoid(
        solver="SCS", solver_options={"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 100_000}).volume()
    assert abs(vol / vol_drake - 1.0) <= 1e-6
    assert abs(vol_scs / vol_drake - 1.0) <= 1e-4


# ------------------------------------------------------------------------------------------- the chain itself
def test_lp_fallback_when_the_first_solver_gives_no_answer(monkeypatch):
    """A first step that never answers: the next step answers, the solution names it, nothing is printed."""
    def broken(lp, solver_options, **kw):
        if not kw.get("presolve"):
            raise _lp._NotAnAnswer("highs: model status Unknown (simulated)")
        return real(lp, solver_options, **kw)

    real = _lp._solve_highspy
    monkeypatch.setattr(_lp, "_solve_highspy", broken)
    P = HPolyhedron.from_box([0.0, 0.0, 0.0], [1.0, 2.0, 4.0])
    sol = _lp.solve_lp(np.array([0.0, 0.0, 0.0, -1.0]), np.hstack([P.A, np.ones((6, 1))]), P.b)
    assert sol.status == "optimal" and sol.solver == "highs(scaled, presolve)"
    assert abs(sol.x[-1] - 0.5) < 1e-9


def test_lp_chain_exhausted_raises_typed_error_naming_size_and_conditioning(monkeypatch):
    def never(*args, **kwargs):
        raise _lp._NotAnAnswer("simulated failure")

    for name in ("_solve_highspy", "_solve_scipy", "_solve_cvxpy_lp"):
        monkeypatch.setattr(_lp, name, never)
    A = np.array([[1.0, 0.0], [0.0, 1e3], [-1.0, 0.0], [0.0, -1.0]])
    with pytest.raises(SolverFailedError) as info:
        _lp.solve_lp(np.zeros(2), A, np.ones(4), what="test LP", chebyshev_radius=0.5)
    err = info.value
    assert err.shape == (4, 2) and err.row_norm_ratio == pytest.approx(1e3)
    assert "4x2" in str(err) and "row-norm ratio 1e+03" in str(err) and "Chebyshev radius 0.5" in str(err)
    assert len(err.attempts) >= 5 and isinstance(err, SolverError)


def test_conic_fallback_reports_the_solver_and_hides_warnings(monkeypatch, caplog):
    """Clarabel made to fail: the MVE comes from the next step, which is named; warnings go to the DEBUG
    log."""
    import logging

    monkeypatch.setitem(_lp.CONIC_RETRY_SETTINGS, "CLARABEL", [{"max_iter": 1}])
    P = HPolyhedron.from_box([0.0, 0.0], [1.0, 3.0])
    import cvxpy as cp

    from gcsbridge.sets import _mve_pad, _mve_problem

    prob, (A_par, b_par), _ = _mve_problem(_mve_pad(4), 2)
    A_val = np.zeros(A_par.shape)
    A_val[:4] = P.A
    b_val = np.ones(b_par.shape[0])
    b_val[:4] = P.b
    A_par.value, b_par.value = A_val, b_val
    with caplog.at_level(logging.DEBUG, logger=_lp.LOGGER_NAME), warnings.catch_warnings():
        warnings.simplefilter("error")
        sol = _lp.solve_cvxpy(prob, solver="CLARABEL", solver_options={"max_iter": 1}, what="mve test")
    assert sol.status == "optimal" and sol.solver.startswith("SCS")
    assert sol.attempts and sol.attempts[0][0] == "CLARABEL"
    assert any("mve test" in r.getMessage() for r in caplog.records)
    assert prob.status == cp.OPTIMAL


def main(argv=None) -> int:  # pragma: no cover - command-line entry of the full sweep
    import argparse

    ap = argparse.ArgumentParser(description="Seeded numerics fuzz sweep (issue 13).")
    ap.add_argument("--pairs", type=int, default=10_000)
    ap.add_argument("--seed", type=int, default=20261218)
    ap.add_argument(
        "--mve-every", type=int, default=10, help="compare the MVE with the oracle every k-th pair"
    )
    args = ap.parse_args(argv)
    t0, c0 = time.perf_counter(), time.process_time()
    report = Report()
    kinds = {k: 0 for k in KINDS}
    for i in range(args.pairs):
        pair = make_pair(args.seed, i)
        kinds[pair.kind] += 1
        check_pair(pair, report, mve_oracle=(i % args.mve_every == 0))
    for f in report.failures:
        print("FAIL", f)
    print(
        f"{report.solver_errors} solver errors, {report.wrong} wrong answers, {report.warnings} warnings on "
        f"{report.pairs} pairs ({kinds}); MVE oracle ({'Drake' if _DrakeHPolyhedron else 'SCS'}) on "
        f"{report.mve_oracle} (Drake failed on {ORACLE_FAILURES['drake']}, SCS used there); witness answers "
        f"from a fallback step: {report.fallback_answers}; "
        f"{time.perf_counter() - t0:.0f} s wall, {time.process_time() - c0:.0f} s CPU"
    )
    return 0 if report.wrong == 0 and report.solver_errors == 0 else 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
