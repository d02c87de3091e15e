"""What the benchmark measures, and on what: test systems, one timed call per case, machine.

Systems
-------
* Planted systems (:func:`obscert.testing.planted.planted_system`): ``n`` states, ``p = n // 3``
  outputs, ``n // 4`` unobservable eigenvalues drawn uniformly from ``[-2, -0.5]`` (so the
  pair is detectable but not observable), a random orthogonal basis and, optionally, a
  random diagonal ill-scaling.
* The seed paper's 16-state SINS instrument-error model (:func:`obscert.models.sins16`)
  with its printed Markov rates made negative (:data:`SINS16_PARAMS`): the first-order
  Gauss-Markov models ``d x / dt = -alpha x + xi`` are then stable.

Cases
-----
Each :class:`Case` turns a :class:`BenchSystem` into a zero-argument callable (the timed
work) after any untimed preparation, e.g. computing the certificate whose verification is
timed.  The callable returns a short outcome string for the report.  A case whose verdict
is not ``"detectable"`` raises :class:`BenchmarkError`: timing a failed certification
would be meaningless.  A case that depends on an optional part of obscert that is missing
or fails raises :class:`Unavailable`, and the runner records the row as "not available".

Machine
-------
:func:`machine_info` records where the figures were measured, and :func:`blas_limited`
pins the BLAS thread count while measuring (``threadpoolctl``, a dependency).
"""

from __future__ import annotations

import contextlib
import importlib.metadata
import os
import platform
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla

from ..errors import ObscertError
from ..models import sins16
from ..testing.planted import planted_system
from ..system import LinearSystem

__all__ = ["BenchmarkError", "Unavailable", "BenchSystem", "Case", "SINS16_PARAMS",
           "OBSERVER_DECAY_RATE", "planted_bench_system", "sins16_bench_system",
           "sins16_printed_bench_system", "pbh_test",
           "CASES", "SINS16_CASES", "TARGETS", "warm_up", "bare_care", "machine_info",
           "blas_limited"]

SINS16_PARAMS = {"alpha_gyro": (-0.001, -0.04, -0.025), "alpha_accel": (-0.001, -0.04, -0.025)}
"""Keyword arguments of :func:`obscert.models.sins16` for the benchmark: the paper's rates
(section 4, first case) with a negative sign, so the Markov states are stable."""

OBSERVER_DECAY_RATE = 0.05
"""Decay rate ``a`` (1/s) asked of the 16-state decay observer and of its plain SDP."""

TARGETS = (
    ("certify_auto", "sins16", "ratio_care", 50.0,
     "16-state model, robust certificate (default certify_detectability, rigorous-float) "
     "in <= 50x a bare CARE solve"),
    ("certify_auto", "sins16-printed", "ratio_care", 50.0,
     "16-state model, the paper's printed data, robust certificate (rigorous-float) in "
     "<= 50x a bare CARE solve"),
    ("certify_fast", "sins16", "ratio_care", 3.0,
     "16-state model, robust=False (rigorous-float) in <= 3x a bare CARE solve"),
    ("certify_fast", "sins16-printed", "ratio_care", 3.0,
     "16-state model, the paper's printed data, robust=False (rigorous-float) in <= 3x a "
     "bare CARE solve"),
    ("certify_auto", "planted-n100", "ratio_sdp", 0.02,
     "n = 100 robust certificate in <= 2% of the plain SDP's time"),
    ("verify_exact", "sins16", "median_seconds", 0.05,
     "exact verification of the 16-state certificate < 50 ms"),
)
"""The benchmark's targets: ``(case, system key, row quantity, threshold, description)``;
a target is met when the row's quantity (a ratio, or seconds) is at most the threshold."""


class BenchmarkError(ObscertError, RuntimeError):
    """A benchmarked computation did not give the answer the benchmark relies on."""


class Unavailable(Exception):
    """A case cannot run in this installation (missing module, failed design)."""


@dataclass(frozen=True, eq=False)
class BenchSystem:
    """A benchmark system.

    Attributes
    ----------
    key
        Short name used in the report (``"planted-n32"``, ``"sins16"``).
    system
        The system.
    description
        One line for the report.
    """

    key: str
    system: LinearSystem
    description: str

    @property
    def n(self) -> int:
        """State dimension."""
        return self.system.n


def planted_bench_system(n: int, *, seed: int, spread: float = 1.0) -> BenchSystem:
    """Planted detectable system with ``n`` states, ``n // 3`` outputs and ``n // 4``
    stable unobservable eigenvalues (generator seeded with ``seed + n``)."""
    rng = np.random.default_rng(seed + n)
    k = n // 4
    eigs = -rng.uniform(0.5, 2.0, size=k)
    p = max(1, n // 3)
    planted = planted_system(n, eigs, p=p, spread=spread, rng=rng)
    if not planted.detectable:
        raise BenchmarkError(f"planted system n = {n} is not detectable by construction")
    text = (f"planted, n = {n}, p = {p}, {k} unobservable eigenvalues in [-2, -0.5], "
            f"spread {spread:g}, seed {seed + n}")
    return BenchSystem(f"planted-n{n}", planted.system, text)


def sins16_bench_system() -> BenchSystem:
    """The seed paper's 16-state model with stable Markov states (:data:`SINS16_PARAMS`)."""
    sys = sins16(**SINS16_PARAMS)
    return BenchSystem("sins16", sys, "seed paper 16-state SINS model, Markov rates "
                       "-(0.001, 0.04, 0.025) for gyro and accelerometer, p = 6")


def sins16_printed_bench_system() -> BenchSystem:
    """The seed paper's 16-state model with its printed data (positive Markov rates)."""
    return BenchSystem("sins16-printed", sins16(), "seed paper 16-state SINS model with the "
                       "printed data (Markov rates +(0.001, 0.04, 0.025): unstable but "
                       "observable), p = 6")


# --------------------------------------------------------------------------- machine
def _version(dist: str) -> str:
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "not installed"


def _blas_info() -> list[dict[str, Any]]:
    try:
        import threadpoolctl
    except ImportError:
        cfg = np.show_config(mode="dicts").get("Build Dependencies", {})
        blas = cfg.get("blas", {})
        return [{"source": "numpy.show_config", "name": blas.get("name"),
                 "version": blas.get("version"), "num_threads": "unknown"}]
    return [{"source": "threadpoolctl", **{k: v for k, v in info.items() if k != "filepath"}}
            for info in threadpoolctl.threadpool_info()]


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def machine_info() -> dict[str, Any]:
    """Platform, CPU count, library versions, BLAS (and its threads), load average."""
    try:
        affinity: int | None = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = None
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    return {
        "platform": platform.platform(), "machine": platform.machine(),
        "processor": _cpu_model(), "python": platform.python_version(),
        "cpu_count": os.cpu_count(), "cpus_usable": affinity,
        "load_average": list(load) if load else None,
        "versions": {d: _version(d) for d in ("obscert", "numpy", "scipy", "cvxpy", "clarabel",
                                              "control", "threadpoolctl")},
        "blas": _blas_info(),
        "env": {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS",
                                           "MKL_NUM_THREADS") if k in os.environ},
    }


@contextlib.contextmanager
def blas_limited(threads: int | None) -> Iterator[str]:
    """Limit BLAS to ``threads`` threads inside the block (threadpoolctl); yields a note."""
    if threads is None:
        yield "not limited (blas_threads=None)"
        return
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:
        yield "not limited (threadpoolctl not installed)"
        return
    with threadpool_limits(limits=threads, user_api="blas"):
        yield f"limited to {threads} thread(s) with threadpoolctl"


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


def _sdp_outcome(sol) -> str:
    ok = "feasible (numpy check)" if sol.float_feasible else "NOT feasible (numpy check)"
    return f"{sol.outcome.status.name} ({sol.outcome.raw_status}), {ok}"


def _plain_sdp(bs: BenchSystem) -> Timed:
    from ..lmi.detectability import plain_detectability_sdp

    A, C = np.asarray(bs.system.A), np.asarray(bs.system.C)
    return lambda: _sdp_outcome(plain_detectability_sdp(A, C))


def _require_detectable(cert, what: str) -> None:
    if cert.verdict != "detectable":
        raise BenchmarkError(f"{what}: verdict {cert.verdict!s}, expected 'detectable' "
                             f"(reason: {cert.reason})")


def _certify(method: str) -> Callable[[BenchSystem], Timed]:
    def prepare(bs: BenchSystem) -> Timed:
        from ..certify.detectability import certify_detectability

        def run() -> str:
            cert = certify_detectability(bs.system, method=method)
            _require_detectable(cert, f"{bs.key} certify_detectability(method={method!r})")
            return f"{cert.verdict!s}, {cert.verification}, route {cert.solver.method}"
        return run
    return prepare


def _certify_fast(bs: BenchSystem) -> Timed:
    from ..certify.detectability import certify_detectability

    try:
        certify_detectability(bs.system, robust=False)
    except TypeError as exc:  # a version without the robust/fast switch
        raise Unavailable(f"certify_detectability has no robust=False ({exc})") from exc

    def run() -> str:
        cert = certify_detectability(bs.system, robust=False)
        _require_detectable(cert, f"{bs.key} certify_detectability(robust=False)")
        return f"{cert.verdict!s}, {cert.verification}, route {cert.solver.method}"
    return run


def _verify(mode: str) -> Callable[[BenchSystem], Timed]:
    def prepare(bs: BenchSystem) -> Timed:
        from ..certify.detectability import certify_detectability
        from ..verify import verify_lyapunov

        cert = certify_detectability(bs.system)
        _require_detectable(cert, f"{bs.key} certificate for verification")
        A, C, P, L = bs.system.A, bs.system.C, cert.P, cert.L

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
        if objective == "h2":
            Q, R = _noise(bs.system)
            kwargs = {"Q": Q, "R": R}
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
            return f"designed, bound {bound}"
        return run
    return prepare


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
    Case("certify_fast", "certify_detectability(robust=False): feasibility only",
         _certify_fast),
    Case("certify_lmi", "certify_detectability(method='lmi')", _certify("lmi"),
         solver_heavy=True),
)
"""Cases run on every benchmark system."""

SINS16_CASES: tuple[Case, ...] = (
    Case("verify_float", "verify_lyapunov(mode='rigorous-float') of the certificate",
         _verify("rigorous-float")),
    Case("verify_exact", "verify_lyapunov(mode='exact') of the certificate", _verify("exact"),
         baseline="verify_float"),
    Case("kalman_filter", "obscert.filters.riccati.kalman_filter, Q = I, R = I, G = B", _kalman),
    Case("observer_h2", "synthesize_observer(sys, 'h2', Q = I, R = I)", _observer("h2"),
         baseline="kalman_filter"),
    Case("plain_decay_sdp", f"plain SDP at decay rate {OBSERVER_DECAY_RATE} (A + aI)",
         _plain_decay_sdp),
    Case("observer_decay", f"synthesize_observer(sys, 'decay', decay_rate={OBSERVER_DECAY_RATE})",
         _observer("decay"), baseline="plain_decay_sdp"),
)
"""Additional cases run on the 16-state model only."""


def warm_up(seed: int) -> None:
    """One untimed pass over every case on small systems (imports, first-call set-up)."""
    for bs in (planted_bench_system(6, seed=seed), sins16_bench_system()):
        for case in CASES + (SINS16_CASES if bs.key == "sins16" else ()):
            with contextlib.suppress(Unavailable):
                case.prepare(bs)()
