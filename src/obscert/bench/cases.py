"""What the benchmark measures: one timed call per case, the baselines, the targets.

Systems are built in :mod:`obscert.bench.systems`, the machine is described by
:mod:`obscert.bench.machine` (both re-exported here).

Cases
-----
Each :class:`Case` turns a :class:`BenchSystem` into a zero-argument callable (the timed
work) after any untimed preparation, e.g. computing the certificate whose verification is
timed.  The callable returns a short outcome string for the report.  A case whose verdict
is not ``"detectable"`` raises :class:`BenchmarkError`: timing a failed certification
would be meaningless.  A case that depends on an optional part of obscert that is missing
or fails raises :class:`Unavailable`, and the runner records the row as "not available".
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.linalg as sla

from ..system import LinearSystem
from ..verify.inputs import Verification
from .machine import library_blas_note, machine_info
from .systems import (
    FLIGHT_P0,
    SINS16_PARAMS,
    BenchmarkError,
    BenchSystem,
    Unavailable,
    cd_player_bench_system,
    exact_block_bench_system,
    few_modes_bench_system,
    flight_bench_system,
    integer_bench_system,
    parametric_bench_system,
    planted_bench_system,
    sins16_bench_system,
    sins16_printed_bench_system,
)

if TYPE_CHECKING:
    from ..certify.certificate import DetectabilityCertificate
    from ..lmi.detectability import LmiSolution

__all__ = ["BenchmarkError", "Unavailable", "BenchSystem", "Case", "SINS16_PARAMS",
           "OBSERVER_DECAY_RATE", "planted_bench_system", "sins16_bench_system",
           "sins16_printed_bench_system", "exact_block_bench_system", "flight_bench_system",
           "integer_bench_system", "cd_player_bench_system", "few_modes_bench_system",
           "pbh_test", "CASES", "SINS16_CASES", "EXACT_BLOCK_CASES", "INTEGER_CASES",
           "FEW_MODES_CASES", "CROSS_CHECK_CASE", "FLIGHT_CASES", "DESIGN_CASES",
           "PARAMETRIC_CASES",
           "parametric_bench_system",
           "warm_up", "bare_care", "machine_info", "library_blas_note"]

OBSERVER_DECAY_RATE = 0.05
"""Decay rate ``a`` (1/s) asked of the 16-state decay observer and of its plain SDP."""

# --------------------------------------------------------------------------- baselines
def bare_care(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """SciPy CARE of the dual (filter) pair with identity weights:
    ``A X + X A' - X C' C X + I = 0``, i.e. ``solve_continuous_are(A', C', I, I)``."""
    n, p = A.shape[0], C.shape[0]
    return sla.solve_continuous_are(A.T, C.T, np.eye(n), np.eye(p))


def pbh_test(A: np.ndarray, C: np.ndarray) -> float:
    """Popov-Belevitch-Hautus test as a user would write it.

    Computes the eigenvalues of ``A`` and, for each, the smallest singular value of
    ``[A - lambda I; C]`` (Hautus, Indag. Math. 31, 1969); returns the smallest of those
    over eigenvalues with ``Re lambda >= 0`` (``inf`` when there is none), which is zero
    exactly when the pair is not detectable.
    """
    n = A.shape[0]
    worst = np.inf
    Cc = C.astype(complex)
    for lam in np.linalg.eigvals(A):
        s = np.linalg.svd(np.vstack([A - lam * np.eye(n), Cc]), compute_uv=False)
        if lam.real >= 0.0:
            worst = min(worst, float(s[-1]))
    return worst


# --------------------------------------------------------------------------- cases
Timed = Callable[[], str]


@dataclass(frozen=True, eq=False)
class Case:
    """One measured computation.

    Attributes
    ----------
    name
        Identifier in the report and JSON (``"plain_sdp"``).
    title
        What is timed, in words.
    prepare
        ``prepare(bench_system) -> timed``: untimed set-up returning the timed callable.
    solver_heavy
        The cost is that of an SDP of the system's size (skipped above the run's
        ``sdp_max_n``).
    baseline
        Name of the case this one is compared with beyond CARE and the plain SDP, if any.
    """

    name: str
    title: str
    prepare: Callable[[BenchSystem], Timed]
    solver_heavy: bool = False
    baseline: str | None = None


def _care(bs: BenchSystem) -> Timed:
    A, C = np.asarray(bs.system.A), np.asarray(bs.system.C)

    def run() -> str:
        X = bare_care(A, C)
        return f"X computed, ||X||_2 = {np.linalg.norm(X, 2):.3g}"
    return run


def _pbh(bs: BenchSystem) -> Timed:
    A, C = np.asarray(bs.system.A), np.asarray(bs.system.C)

    def run() -> str:
        return f"min PBH sigma over Re >= 0: {pbh_test(A, C):.3g}"
    return run


def _sdp_outcome(sol: LmiSolution) -> str:
    ok = "feasible (numpy check)" if sol.float_feasible else "NOT feasible (numpy check)"
    return f"{sol.outcome.status.name} ({sol.outcome.raw_status}), {ok}"


def _plain_sdp(bs: BenchSystem) -> Timed:
    from ..lmi.detectability import plain_detectability_sdp

    A, C = np.asarray(bs.system.A), np.asarray(bs.system.C)
    return lambda: _sdp_outcome(plain_detectability_sdp(A, C))


def _require_detectable(cert: DetectabilityCertificate, what: str) -> None:
    if cert.verdict != "detectable":
        raise BenchmarkError(f"{what}: verdict {cert.verdict!s}, expected 'detectable' "
                             f"(reason: {cert.reason})")


def _certify(method: str) -> Callable[[BenchSystem], Timed]:
    def prepare(bs: BenchSystem) -> Timed:
        from ..certify.pipeline import certify_detectability

        def run() -> str:
            cert = certify_detectability(bs.system, method=method)
            _require_detectable(cert, f"{bs.key} certify_detectability(method={method!r})")
            return f"{cert.verdict!s}, {cert.verification}, route {cert.solver.method}"
        return run
    return prepare


def _certify_fast(bs: BenchSystem) -> Timed:
    """``robust=False``, timed; the robust route's verdict (untimed, once) must be the same."""
    from ..certify.pipeline import certify_detectability

    robust = certify_detectability(bs.system)
    _require_detectable(robust, f"{bs.key} certify_detectability() (the robust route)")

    def run() -> str:
        cert = certify_detectability(bs.system, robust=False)
        _require_detectable(cert, f"{bs.key} certify_detectability(robust=False)")
        return (f"{cert.verdict!s}, {cert.verification}, route {cert.solver.method}; the "
                f"robust route: {robust.verdict!s}")
    return run


def _cross_check(bs: BenchSystem) -> Timed:
    """:func:`obscert.cross_check` with its defaults: the SDP item runs or is skipped by its
    size-based estimate (:mod:`obscert.crosscheck.sdp_plan`)."""
    from ..crosscheck import cross_check

    def run() -> str:
        chk = cross_check(bs.system)
        if not chk.consistent or chk.verdict != "detectable":
            raise BenchmarkError(f"{bs.key}: cross_check is {chk.verdict}, "
                                 f"{len(chk.disagreements)} disagreement(s)")
        lmi = chk.item("lmi")
        sdp = ("LMI item not run (SDP estimated by size at "
               f"{lmi.sdp.factor:.3g}x the other tests)" if lmi.skipped and lmi.sdp is not None
               else f"LMI item {lmi.verdict}")
        return f"{chk.verdict}, consistent, {len(chk.items)} items; {sdp}"
    return run


def _flight(bs: BenchSystem) -> Timed:
    from ..structure import degree_of_observability, interval_observability

    if bs.flight is None or bs.interval is None:
        raise BenchmarkError(f"{bs.key}: the flight case needs a system with a flight and an "
                             f"interval, found a time-invariant system")
    fresh, (t0, tf) = bs.flight, bs.interval
    P0 = np.diag(FLIGHT_P0)
    if P0.shape[0] != bs.n:
        raise BenchmarkError(f"{bs.key}: the flight prior has {P0.shape[0]} states, the "
                             f"model {bs.n}")

    def run() -> str:
        system_at = fresh()      # the profile and an empty model cache, as a first analysis
        iv = interval_observability(system_at, t0, tf)
        dg = degree_of_observability(system_at, t0, tf, P0=P0, R=1.0)
        worst = int(np.argmax(dg.ratio))
        return (f"interval rank {iv.rank} of {iv.n}, {len(iv.grid)} grid points; largest "
                f"posterior/prior ratio {float(dg.ratio[worst]):.2g} ({dg.states[worst]})")
    return run


def _certify_exact(bs: BenchSystem) -> Timed:
    from ..certify.pipeline import certify_detectability

    def run() -> str:
        cert = certify_detectability(bs.system, exact=True)
        _require_detectable(cert, f"{bs.key} certify_detectability(exact=True)")
        return f"{cert.verdict!s}, {cert.verification}, route {cert.solver.method}"
    return run


def _residual_bound(kind: str) -> Callable[[BenchSystem], Timed]:
    def prepare(bs: BenchSystem) -> Timed:
        from ..certify.pipeline import certify_detectability
        from ..verify.balls import residual_enclosure_arb
        from ..verify.inputs import certificate_data
        from ..verify.residual import continuous_residual, discrete_residual

        cert = certify_detectability(bs.system)
        _require_detectable(cert, f"{bs.key} certificate for the residual enclosure")
        if cert.P is None or cert.L is None or cert.decay_rate is None:
            raise BenchmarkError(f"{bs.key}: detectable certificate without P, L or decay rate")
        a, c, p, l_ = certificate_data(bs.system.A, bs.system.C, cert.P, cert.L)
        rate, discrete = cert.decay_rate, bs.system.discrete

        def run() -> str:
            if kind == "ball":
                _, E = residual_enclosure_arb(a, c, p, l_, rate, discrete)
            else:
                _, E = (discrete_residual if discrete else continuous_residual)(a, c, p, l_, rate)
            return f"median entrywise bound {float(np.median(E)):.3g}"
        return run
    return prepare


def _verify(mode: Verification) -> Callable[[BenchSystem], Timed]:
    def prepare(bs: BenchSystem) -> Timed:
        from ..certify.pipeline import certify_detectability
        from ..verify import verify_lyapunov

        cert = certify_detectability(bs.system)
        _require_detectable(cert, f"{bs.key} certificate for verification")
        A, C, P, L = bs.system.A, bs.system.C, cert.P, cert.L
        if P is None or L is None:
            raise BenchmarkError(f"{bs.key}: detectable certificate without P or L")

        def run() -> str:
            chk = verify_lyapunov(A, C, P, L, decay_rate=cert.decay_rate, dt=bs.system.dt,
                                  mode=mode)
            if not chk.ok:
                raise BenchmarkError(f"{bs.key}: {mode} verification of a certified (P, L) "
                                     f"failed: {chk.reason}")
            return f"verified ({chk.mode}) at rate {chk.decay_rate:.4g}"
        return run
    return prepare


def _noise(sys: LinearSystem) -> tuple[np.ndarray, np.ndarray]:
    g = sys.m if sys.m else sys.n
    return np.eye(g), np.eye(sys.p)


def _kalman(bs: BenchSystem) -> Timed:
    from ..filters.riccati import kalman_filter

    Q, R = _noise(bs.system)

    def run() -> str:
        kf = kalman_filter(bs.system, Q, R)
        return "stabilising" if kf.ok else f"not verified: {kf.reason}"
    return run


def _observer(objective: str) -> Callable[[BenchSystem], Timed]:
    def prepare(bs: BenchSystem) -> Timed:
        try:
            from ..observer import synthesize_observer
        except Exception as exc:  # the module is optional until it lands
            raise Unavailable(f"{type(exc).__name__}: {exc}") from exc
        kwargs: dict[str, Any]
        if objective == "h2":
            Q, R = _noise(bs.system)
            kwargs = {"Q": Q, "R": R}
        elif objective == "hinf":
            kwargs = {}
        else:
            kwargs = {"decay_rate": OBSERVER_DECAY_RATE}

        def run() -> str:
            try:
                des = synthesize_observer(bs.system, objective, **kwargs)
            except Exception as exc:
                raise Unavailable(f"{type(exc).__name__}: {exc}") from exc
            if str(des.verdict) != "designed":
                raise Unavailable(f"verdict {des.verdict!s}: {des.reason}")
            bound = "none" if des.bound is None else f"{float(des.bound):.4g}"
            route = des.verification.get("structured", {})
            how = (f"structured ({route.get('method')})" if "failed" not in route and route
                   and des.outcome is None else "SDP")
            return f"designed, bound {bound}, {how}"
        return run
    return prepare


EXPORT_DT = 0.01
"""Sample time (s) of the exported 16-state filter."""


def _export_filter(bs: BenchSystem) -> Timed:
    """The timed export of the H2 design (``Q = I``, ``R = I``; designed untimed).  The
    16-state filter at 100 Hz is proven stable but its robustness radius is not proven above
    ``data_rtol`` by the discrete-time bounded-real certificate, so the export is forced (the
    same work; the outcome says so)."""
    try:
        from ..export import export_filter
        from ..observer import synthesize_observer
    except Exception as exc:  # the modules are optional until they land
        raise Unavailable(f"{type(exc).__name__}: {exc}") from exc
    Q, R = _noise(bs.system)
    des = synthesize_observer(bs.system, "h2", Q=Q, R=R)
    if str(des.verdict) != "designed":
        raise Unavailable(f"the H2 design is {des.verdict!s}: {des.reason}")

    def run() -> str:
        text = export_filter(des, dt=EXPORT_DT, form="filter", dtype="float32", fmt="c",
                             force=True)
        forced = "; radius not proven above data_rtol (forced)" if "FORCED EXPORT" in text else ""
        return f"C header, {text.count(chr(10))} lines{forced}"
    return run


def _design_radius(bs: BenchSystem) -> Timed:
    """The H2 design is made untimed; the radius certificate of its gain is timed
    (:func:`obscert.observer.design_radius.design_distance`: the level-set norm, the
    Riccati certificate, its rigorous check and the witness upper end)."""
    try:
        from ..observer import synthesize_observer
        from ..observer.design_radius import design_distance
    except Exception as exc:  # the module is optional until it lands
        raise Unavailable(f"{type(exc).__name__}: {exc}") from exc
    Q, R = _noise(bs.system)
    des = synthesize_observer(bs.system, "h2", Q=Q, R=R)
    if not des.designed or des.L is None:
        raise Unavailable(f"verdict {des.verdict!s}: {des.reason}")
    L, P = np.asarray(des.L), None if des.P is None else np.asarray(des.P)

    def run() -> str:
        bracket, _ = design_distance(bs.system, L, P)
        return f"proven radius {bracket.lower:.3g} (relative)"
    return run


def _plain_decay_sdp(bs: BenchSystem) -> Timed:
    from ..lmi.detectability import plain_detectability_sdp

    A = np.asarray(bs.system.A) + OBSERVER_DECAY_RATE * np.eye(bs.n)
    C = np.asarray(bs.system.C)
    # (A + aI)'P + P(A + aI) - C'Y' - YC < 0 is the plain decay-rate-a SDP.
    return lambda: _sdp_outcome(plain_detectability_sdp(A, C))


CASES: tuple[Case, ...] = (
    Case("scipy_care", "bare SciPy CARE, dual pair, identity weights", _care),
    Case("pbh", "PBH test: eigenvalues + one SVD per eigenvalue", _pbh),
    Case("plain_sdp", "plain cvxpy + Clarabel detectability SDP, compile included",
         _plain_sdp, solver_heavy=True),
    Case("certify_auto", "certify_detectability(method='auto'): the default, robust "
         "certificate with its distance bracket", _certify("auto")),
    Case("certify_fast", "certify_detectability(robust=False): feasibility only (its verdict "
         "checked against the robust route's)", _certify_fast),
    Case("certify_lmi", "certify_detectability(method='lmi'): the whole default certificate "
         "(bracket and verdict) plus the detectability LMI on balanced, time-scaled data for "
         "the Lyapunov (P, L), verified on the original data; the LMI has the plain SDP's "
         "size but runs to obscert's full-accuracy tolerances (1e-8) from the normalisation "
         "P >= I, He(PA - YC) <= -I (about 9 interior-point iterations against the plain "
         "SDP's 6-7 at n = 16 and 32), hence about the default certificate plus 1.3-1.5 "
         "plain SDPs", _certify("lmi"), solver_heavy=True),
)
"""Cases run on every benchmark system."""

SINS16_CASES: tuple[Case, ...] = (
    Case("verify_float", "verify_lyapunov(mode='rigorous-float') of the certificate",
         _verify(Verification.RIGOROUS_FLOAT)),
    Case("verify_exact", "verify_lyapunov(mode='exact') of the certificate", _verify(Verification.EXACT),
         baseline="verify_float"),
    Case("residual_bound", "a-priori (hand-proven) enclosure of the certificate residual",
         _residual_bound("hand")),
    Case("residual_ball", "Arb ball enclosure of the certificate residual",
         _residual_bound("ball"), baseline="residual_bound"),
    Case("kalman_filter", "obscert.filters.riccati.kalman_filter, Q = I, R = I, G = B", _kalman),
    Case("observer_h2", "synthesize_observer(sys, 'h2', Q = I, R = I)", _observer("h2"),
         baseline="kalman_filter"),
    Case("design_radius_h2", "the proven robustness radius of the H2 design's gain "
         "(design_distance, the design itself untimed)", _design_radius),
    Case("plain_decay_sdp", f"plain SDP at decay rate {OBSERVER_DECAY_RATE} (A + aI)",
         _plain_decay_sdp),
    Case("observer_decay", f"synthesize_observer(sys, 'decay', decay_rate={OBSERVER_DECAY_RATE})",
         _observer("decay"), baseline="plain_decay_sdp"),
    Case("export_filter", f"export_filter of the H2 design, dt = {EXPORT_DT}, float32 C header "
         "(discretisation, discrete gain, certificate after rounding)", _export_filter),
)
"""Additional cases run on the 16-state model only."""

EXACT_BLOCK_CASES: tuple[Case, ...] = (
    Case("certify_auto", "certify_detectability(method='auto')", _certify("auto")),
    Case("certify_exact", "certify_detectability(exact=True): exact structure and exact "
         "verification", _certify_exact, baseline="certify_auto"),
)
"""Cases run on the exactly structured block models (exact route against the float one)."""

INTEGER_CASES: tuple[Case, ...] = tuple(c for c in CASES if c.name in ("scipy_care",
                                                                      "certify_auto"))
"""Cases run on the integer block model (the robust route against a bare CARE; the fast
route and the SDPs fall back to an LMI of 100 states there)."""

CROSS_CHECK_CASE = Case("cross_check", "cross_check(sys): every test side by side, the LMI item "
                        "run or skipped by its size-based cost estimate", _cross_check,
                        baseline="certify_auto")
"""``cross_check`` against the default certificate (the CD player and the few-modes models)."""

FEW_MODES_CASES: tuple[Case, ...] = tuple(c for c in CASES if c.name in (
    "scipy_care", "certify_auto", "certify_fast")) + (CROSS_CHECK_CASE,)
"""Cases run on the few-modes model (:func:`~obscert.bench.systems.few_modes_bench_system`):
both routes against a bare CARE, and ``cross_check`` against the default certificate."""


def _parametric(bs: BenchSystem) -> Timed:
    from ..parametric import parametric_observability

    if bs.parametric is None:
        raise BenchmarkError(f"{bs.key}: the parametric case needs a parametric bench system")
    builder, params, fixed = bs.parametric

    def run() -> str:
        res = parametric_observability(builder, list(params), fixed, cross_check=False)
        return (f"generic rank {res.generic_rank} of {res.n}, {len(res.components)} component(s), "
                f"{len(res.unresolved)} unresolved")
    return run


PARAMETRIC_CASES: tuple[Case, ...] = (
    Case("parametric", "parametric_observability (exact locus, no cross-check)", _parametric),
)
"""Cases run on the parametric bench systems (:func:`~obscert.bench.systems.parametric_bench_system`)."""


DESIGN_CASES: tuple[Case, ...] = (
    Case("scipy_care", "bare SciPy CARE, dual pair, identity weights", _care),
    Case("certify_auto", "certify_detectability(method='auto'): the default, robust "
         "certificate with its distance bracket", _certify("auto")),
    CROSS_CHECK_CASE,
    Case("observer_decay", f"synthesize_observer(sys, 'decay', decay_rate={OBSERVER_DECAY_RATE})",
         _observer("decay")),
    Case("observer_h2", "synthesize_observer(sys, 'h2', Q = I, R = I)", _observer("h2")),
    Case("observer_hinf", "synthesize_observer(sys, 'hinf'): G = B, E = I", _observer("hinf")),
)
"""Cases run on the CD player benchmark (observer designs at n = 120 against a bare CARE;
the structured candidates, with the SDP only as their fallback; the cross-check against the
default certificate)."""

FLIGHT_CASES: tuple[Case, ...] = (
    Case("flight", "interval_observability + degree_of_observability (P0 diagonal, R = 1) "
         "over the whole flight", _flight),
)
"""Cases run on the flight (:func:`~obscert.bench.systems.flight_bench_system`)."""


def warm_up(seed: int) -> None:
    """One untimed pass over every case on small systems (imports, first-call set-up)."""
    for bs in (planted_bench_system(6, seed=seed), sins16_bench_system()):
        for case in CASES + (SINS16_CASES if bs.key == "sins16" else ()):
            with contextlib.suppress(Unavailable):
                case.prepare(bs)()
    small = exact_block_bench_system(8, seed=seed)
    for case in EXACT_BLOCK_CASES:
        case.prepare(small)()
    short = flight_bench_system(60.0)
    for case in FLIGHT_CASES:
        case.prepare(short)()
    small_parametric = parametric_bench_system("parametric-single-channel")
    for case in PARAMETRIC_CASES:
        case.prepare(small_parametric)()
