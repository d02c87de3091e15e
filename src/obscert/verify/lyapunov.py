"""Independent verification of detectability certificates, without any solver.

A detectability certificate is a gain ``L`` and a symmetric ``P``.  It is valid when
``P > 0`` and ``R > 0`` with

    continuous time (dt None):  R = -[(A - L C)' P + P (A - L C) + 2 a P],   a >= 0
    discrete time (dt > 0):     R = rho^2 P - (A - L C)' P (A - L C),        0 < rho <= 1

Then ``V(e) = e' P e`` decreases along the observer error ``e`` at least like
``exp(-2 a t)`` (``rho^(2k)``): ``A - L C`` is stable with every eigenvalue satisfying
``Re(lambda) < -a`` (``|lambda| < rho``), so the pair ``(A, C)`` is detectable (Boyd,
El Ghaoui, Feron, Balakrishnan, "Linear Matrix Inequalities in System and Control Theory",
SIAM 1994, sec. 5.1).  The keyword ``decay_rate`` is ``a`` in continuous time (default 0)
and ``rho`` in discrete time (default 1).

Two verification modes decide ``P > 0`` and ``R > 0`` on the binary64 numbers given:

* ``"rigorous-float"``: ``R`` is evaluated in floating point with an entrywise bound on its
  rounding error (:mod:`obscert.verify.residual`), and positive definiteness of every
  matrix in that error ball is proven by a shifted Cholesky test
  (:func:`certify_positive_definite`).  The test works in diagonally scaled coordinates,
  so ill-scaled data verifies whenever the scaled inequality holds by more than about
  ``n**2 u``.  When that fails, the residual is enclosed once more in Arb ball arithmetic
  (:mod:`obscert.verify.balls`: the rounding actually committed rather than the a-priori
  worst case, typically 10 to 90 times tighter) and the same definiteness test is applied.
  Assumes IEEE binary64 with rounding to nearest and a LAPACK/BLAS using standard
  (non-Strassen) arithmetic, as NumPy does by default.
* ``"exact"``: ``R`` is formed in integer arithmetic (FLINT) and its definiteness, and
  that of ``P``, decided exactly (:func:`~obscert.verify.exact_definiteness.is_positive_definite_exact`:
  the exact leading minors of a small matrix, a preconditioned congruence proven
  diagonally dominant, else the exact characteristic polynomial): a proof about the
  numbers given, with no assumption on the floating-point environment.

Evidence of *non*-detectability (witnesses, dual matrices, the distance to
non-detectability) is checked by :func:`verify_witness`, :func:`verify_dual` and
:func:`distance_estimate` (the proven bracket is
:func:`obscert.distance_to_non_detectability`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..entry import entry_point
from ..errors import ModelError
from .balls import residual_enclosure_arb
from .definiteness import (
    DefinitenessCheck,
    certify_positive_definite,
    certify_validated,
    row_sum_norm_upper,
)
from .dual_certificate import DistanceEstimate, DualCheck, distance_estimate, verify_dual
from .exact_definiteness import integer_pd
from .floating import down, up
from .inputs import SYMMETRY_RTOL, Verification, certificate_data, time_domain, verification_mode
from .norms import norm2_upper
from .residual import (
    closed_loop,
    continuous_residual,
    discrete_residual,
    exact_residual_and_p,
    residual_estimate,
)
from .witness import WitnessCheck, verify_witness, verify_witness_exact

__all__ = [
    "SYMMETRY_RTOL",
    "DefinitenessCheck",
    "LyapunovCheck",
    "WitnessCheck",
    "DualCheck",
    "DistanceEstimate",
    "certify_positive_definite",
    "verify_lyapunov",
    "verify_lyapunov_data",
    "robustness_radius",
    "robustness_radius_data",
    "verify_witness",
    "verify_witness_exact",
    "verify_dual",
    "distance_estimate",
]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class _FloatAnalysis:
    """What the rigorous-float analysis proved (the numeric fields of :class:`LyapunovCheck`)."""

    ok: bool
    reason: str
    p_lower_bound: float
    residual_lower_bound: float
    evaluation_bound: float
    margin: float
    scaled_margin: float
    p_norm_upper: float


@dataclass(frozen=True, eq=False)
class LyapunovCheck:
    """Outcome of :func:`verify_lyapunov`.

    Attributes
    ----------
    ok : bool
        ``P > 0`` and ``R > 0`` proven in the given ``mode``.
    mode : Verification
        ``"rigorous-float"`` or ``"exact"``.
    discrete : bool
    decay_rate : float
        The ``a`` (continuous) or ``rho`` (discrete) that was verified.
    reason : str
        Empty when ``ok``; otherwise what failed, with the numbers.
    p_lower_bound, residual_lower_bound : float
        Proven lower bounds on ``lambda_min(P)`` and ``lambda_min(R)`` from the
        rigorous-float analysis; ``nan`` where it did not prove positivity.
    evaluation_bound : float
        Upper bound of ``||fl(R) - R||_2`` from the float analysis.
    margin : float
        ``min(p_lower_bound, residual_lower_bound) / ||P||_2`` (a proven lower bound,
        invariant under scaling of ``P``), ``nan`` when not proven in floating point.
    scaled_margin : float
        The same smallest bound in diagonally scaled coordinates (unit-order diagonal):
        how far the certificate is above the rounding level ``~ n**2 * 1.1e-16``.
    p_norm_upper : float
        Proven upper bound of ``||P||_2`` (``nan`` when not proven in floating point).

    Notes
    -----
    The numeric bounds come from the rigorous-float analysis in both modes.  In exact mode
    the verdict does not depend on them, and they are computed on first access (then
    kept); in rigorous-float mode they are the analysis that decided.
    """

    ok: bool
    mode: Verification
    discrete: bool
    decay_rate: float
    reason: str
    _analysis: _FloatAnalysis | None = field(default=None, repr=False)
    _inputs: tuple[Array, Array, Array, Array] | None = field(default=None, repr=False)

    @cached_property
    def _float(self) -> _FloatAnalysis:
        if self._analysis is not None:
            return self._analysis
        assert self._inputs is not None, "a LyapunovCheck keeps its analysis or its inputs"
        return _float_analysis(*self._inputs, self.discrete, self.decay_rate)

    @property
    def p_lower_bound(self) -> float:
        return self._float.p_lower_bound

    @property
    def residual_lower_bound(self) -> float:
        return self._float.residual_lower_bound

    @property
    def evaluation_bound(self) -> float:
        return self._float.evaluation_bound

    @property
    def margin(self) -> float:
        return self._float.margin

    @property
    def scaled_margin(self) -> float:
        return self._float.scaled_margin

    @property
    def p_norm_upper(self) -> float:
        return self._float.p_norm_upper

    def __bool__(self) -> bool:
        """Truth value is ``ok`` (so ``if check:`` cannot mistake a failed check for a pass)."""
        return self.ok


# --------------------------------------------------------------------------- float checks
def _float_checks(a: Array, c: Array, p: Array, l_: Array, discrete: bool, rate: float
                  ) -> tuple[DefinitenessCheck, DefinitenessCheck, float]:
    """The checks of ``P > 0`` and ``R > 0`` and the bound of ``||fl(R) - R||_2``."""
    p_chk = certify_validated(p, None)
    F, E = (discrete_residual if discrete else continuous_residual)(a, c, p, l_, rate)
    r_chk = certify_validated(F, E)
    if p_chk.ok and not r_chk.ok and np.isfinite(F).all():
        # the tighter (slower) ball-arithmetic enclosure may prove what the a-priori one
        # cannot (not tried when P > 0 already failed: the check fails either way)
        Fb, Eb = residual_enclosure_arb(a, c, p, l_, rate, discrete)
        b_chk = certify_validated(Fb, Eb)
        if b_chk.ok:
            return p_chk, b_chk, row_sum_norm_upper(Eb)
    return p_chk, r_chk, row_sum_norm_upper(E)


def _reason(p_chk: DefinitenessCheck, r_chk: DefinitenessCheck, discrete: bool) -> str:
    parts = []
    if not p_chk.ok:
        parts.append(f"P > 0 not proven: {p_chk.reason}")
    if not r_chk.ok:
        what = "rho^2 P - (A-LC)'P(A-LC)" if discrete else "-[(A-LC)'P + P(A-LC) + 2aP]"
        parts.append(f"residual {what} > 0 not proven: {r_chk.reason}")
    return "; ".join(parts)


@entry_point(models=())
def verify_lyapunov(
    A: ArrayLike,
    C: ArrayLike,
    P: ArrayLike,
    L: ArrayLike,
    *,
    decay_rate: float | None = None,
    dt: float | None = None,
    mode: Verification | str = Verification.RIGOROUS_FLOAT,
) -> LyapunovCheck:
    """Verify a detectability certificate ``(P, L)`` on the original data.

    Parameters
    ----------
    A : array_like, shape (n, n)
    C : array_like, shape (p, n)
    P : array_like, shape (n, n)
        Symmetric (see :data:`SYMMETRY_RTOL`).
    L : array_like, shape (n, p)
        Observer gain.
    decay_rate : float, optional
        Continuous time: the rate ``a >= 0`` (default 0).  Discrete time: the factor
        ``rho`` in ``(0, 1]`` (default 1).
    dt : float, optional
        ``None`` for continuous time, a positive sample time for discrete time.
    mode : Verification or {"rigorous-float", "exact"}
        See the module docstring.  In exact mode the verdict is the exact one; the float
        analysis supplies the numeric bounds of the result, on first access (at once when
        the exact test fails, for the reason).

    Returns
    -------
    LyapunovCheck

    Raises
    ------
    ModelError
        For malformed matrices, an asymmetric ``P``, a bad ``dt``, ``decay_rate`` or
        ``mode``.
    """
    mode = verification_mode(mode)
    a, c, p, l_ = certificate_data(A, C, P, L)
    discrete, rate = time_domain(dt, decay_rate)
    return verify_lyapunov_data(a, c, p, l_, discrete, rate, mode)


def verify_lyapunov_data(a: Array, c: Array, p: Array, l_: Array, discrete: bool, rate: float,
                         mode: Verification | str = Verification.RIGOROUS_FLOAT) -> LyapunovCheck:
    """:func:`verify_lyapunov` on data validated already (as
    :func:`~obscert.verify.inputs.certificate_data` and
    :func:`~obscert.verify.inputs.time_domain` return it: finite float arrays of matching
    shapes, ``p`` exactly symmetric, a valid ``rate``), for callers that hold such data
    (the fast route verifies the validated system's ``A``, ``C`` with its own candidate)."""
    mode = verification_mode(mode)
    if mode is Verification.RIGOROUS_FLOAT:
        analysis = _float_analysis(a, c, p, l_, discrete, rate)
        return LyapunovCheck(analysis.ok, mode, discrete, rate, analysis.reason, analysis)
    z, zp = exact_residual_and_p(a, c, p, l_, rate, discrete)
    p_ok = integer_pd(zp, p)
    r_ok = integer_pd(z, residual_estimate(a, c, p, l_, rate, discrete))
    if p_ok and r_ok:
        return LyapunovCheck(True, mode, discrete, rate, "", None, (a, c, p, l_))
    analysis = _float_analysis(a, c, p, l_, discrete, rate)
    failed = " and ".join(x for x, good in (("P > 0", p_ok), ("R > 0", r_ok)) if not good)
    reason = f"exact check: {failed} is false for the numbers given"
    if analysis.ok:
        reason += " (although the rigorous-float test passed: report this)"
    return LyapunovCheck(False, mode, discrete, rate, reason, analysis)


def _float_analysis(a: Array, c: Array, p: Array, l_: Array, discrete: bool, rate: float
                    ) -> _FloatAnalysis:
    """The rigorous-float checks of the module docstring and what they proved."""
    p_chk, r_chk, ebound = _float_checks(a, c, p, l_, discrete, rate)
    ok = p_chk.ok and r_chk.ok
    p_lb = p_chk.lower_bound if p_chk.ok else math.nan
    r_lb = r_chk.lower_bound if r_chk.ok else math.nan
    margin = scaled = norm_p = math.nan
    if ok:
        norm_p = norm2_upper(p)
        margin = float(down(min(p_lb, r_lb) / norm_p))
        scaled = min(p_chk.scaled_lower_bound, r_chk.scaled_lower_bound)
    return _FloatAnalysis(ok, _reason(p_chk, r_chk, discrete), p_lb, r_lb, ebound, margin,
                          scaled, norm_p)


@entry_point(models=())
def robustness_radius(
    A: ArrayLike,
    C: ArrayLike,
    P: ArrayLike,
    L: ArrayLike,
    *,
    decay_rate: float | None = None,
    dt: float | None = None,
    perturb: Literal["A", "A,C"] = "A,C",
    check: LyapunovCheck | None = None,
) -> float:
    """Proven radius within which the same ``(P, L)`` certifies every perturbed system.

    Perturbation model: ``A -> A + dA`` and, with ``perturb="A,C"``, ``C -> C + dC``, with
    ``||dA||_2 < delta`` and ``||dC||_2 < delta`` (real or complex).  The closed loop
    changes by ``G = dA - L dC`` with ``||G|| < eps = delta (1 + ||L||)`` (``delta`` for
    ``perturb="A"``), ``P`` is unchanged, and with ``lam`` a proven lower bound of
    ``lambda_min(R)`` (:func:`verify_lyapunov`):

    * continuous time: ``R`` changes by ``-(G'P + P G)``, so ``R`` stays positive definite
      while ``2 ||P|| eps <= lam``:  ``delta = lam / (2 ||P|| (1 + ||L||))``;
    * discrete time: ``R`` changes by ``-(G'P K + K'P G + G'P G)`` (``K = A - L C``), so
      it is enough that ``||P|| (2 ||K|| eps + eps^2) <= lam``:
      ``eps = q / (||K|| + sqrt(||K||^2 + q))`` with ``q = lam / ||P||``.

    Norms are rigorous upper bounds (:func:`~obscert.verify.norms.norm2_upper`) and the
    result is rounded down.  The radius is a lower bound on the distance to
    non-detectability (:func:`distance_estimate`) for the ``"A,C"`` model.

    Parameters
    ----------
    check : LyapunovCheck, optional
        The result of :func:`verify_lyapunov` on exactly these ``A, C, P, L``, rate and
        time domain: its proven bounds are reused instead of being established again.
        Ignored unless it passed in floating point at the same rate and time domain.

    Returns
    -------
    float
        The radius; ``0.0`` when the certificate itself does not verify.
    """
    if perturb not in ("A", "A,C"):
        raise ModelError(f"perturb must be 'A' or 'A,C', found {perturb!r}")
    a, c, p, l_ = certificate_data(A, C, P, L)
    discrete, rate = time_domain(dt, decay_rate)
    return robustness_radius_data(a, c, p, l_, discrete, rate, perturb, check)


def robustness_radius_data(a: Array, c: Array, p: Array, l_: Array, discrete: bool,
                           rate: float, perturb: Literal["A", "A,C"] = "A,C",
                           check: LyapunovCheck | None = None) -> float:
    """:func:`robustness_radius` on validated data (see :func:`verify_lyapunov_data`)."""
    if perturb not in ("A", "A,C"):
        raise ModelError(f"perturb must be 'A' or 'A,C', found {perturb!r}")
    reusable = (check is not None and check.discrete == discrete and check.decay_rate == rate
                and check.residual_lower_bound > 0.0 and math.isfinite(check.p_norm_upper))
    if reusable and check is not None:
        lam, norm_p = check.residual_lower_bound, check.p_norm_upper
    else:
        p_chk, r_chk, _ = _float_checks(a, c, p, l_, discrete, rate)
        if not (p_chk.ok and r_chk.ok) or r_chk.lower_bound <= 0.0:
            return 0.0
        lam, norm_p = r_chk.lower_bound, norm2_upper(p)
    gain = 1.0 if perturb == "A" else float(up(1.0 + norm2_upper(l_)))
    if not discrete:
        eps = float(down(lam / float(up(2.0 * norm_p))))
    else:
        K, EK = closed_loop(a, c, l_)
        nk = float(up(norm2_upper(K) + norm2_upper(EK)))
        q = float(down(lam / norm_p))
        root = float(up(math.sqrt(float(up(float(up(nk * nk)) + q)))))
        eps = float(down(q / float(up(nk + root))))
    return max(0.0, float(down(eps / gain)))
