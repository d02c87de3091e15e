r"""One H2 observer LMI solve in given coordinates, and the covariance rescaling between solves.

**LMI** (observability-Gramian form of the H2 cost; Boyd, El Ghaoui, Feron &
Balakrishnan, "Linear Matrix Inequalities in System and Control Theory", SIAM 1994,
sec. 6.3.2 and 10.2, with the change of variables ``Y = P L~``).  With ``B = [B_w, -L~ R_c]``
and ``F = A~ - L~ C`` (decorrelated, scaled data of :mod:`obscert.lmi.h2_scaling`),
``trace(W X_L) = trace(B' P_L B)`` for the Gramian ``F' P_L + P_L F + W = 0`` (discrete
``P_L = F' P_L F + W``), and any ``P`` with ``F' P + P F + W <= 0`` bounds ``P >= P_L``.
Hence, for ``W > 0``,

    minimise   trace(B_w' P B_w) + trace(Z)
    subject to -(He(P A~ - Y C) + W) >= 0                           (continuous)
               [[P - W, (P A~ - Y C)'], [P A~ - Y C, P]] >= 0         (discrete)
               [[Z, R_c' Y'], [Y R_c, P]] >= 0       (Z >= R_c' L~' P L~ R_c)

is exactly ``min_L trace(W X_L)`` (infimum over stabilising gains; ``W > 0`` makes every
feasible ``P`` definite and every ``L~ = P^-1 Y`` stabilising).  Unlike the covariance form
(variable ``X^-1``), ``P`` stays bounded when the process noise is singular.  The LMI is
built with ``W = I`` (the weight does not change the optimal gain, see
:mod:`obscert.lmi.h2`) and solved by :func:`obscert.lmi.solver.solve`; its gain is evaluated
on the original data (:func:`obscert.filters.h2_norm.h2_norm_observer`).

**Covariance rescaling.**  The next coordinates scale the states by powers of two
``S_ii ~ sqrt(X_ii)`` for the covariance ``X`` of a stabilising gain
(:func:`covariance_scale`), normalised to geometric mean about 1.  When the first solve
leaves no stabilising gain, ``X`` is that of a gain of the detectability LMI
(:func:`obscert.lmi.detectability_lmi`) on the same data (:func:`seed_covariance`): a
preconditioner only, never the result.
"""

from __future__ import annotations

from dataclasses import dataclass

import cvxpy as cp
import numpy as np
from numpy.typing import NDArray

from ..filters.h2_norm import ObserverCovariance, h2_norm_observer
from .detectability import detectability_lmi
from .h2_polish import scaled_gain_covariance
from .h2_scaling import ObserverScaling, ScaledNoise, scaled_noise_data
from .solver import ClarabelSettings, SolveOutcome, solve

Array = NDArray[np.float64]


def _sym(X: cp.Expression) -> cp.Expression:
    return (X + X.T) / 2


def _lmi(d: ScaledNoise, discrete: bool) -> tuple[cp.Problem, cp.Variable, cp.Variable]:
    n, p = d.C.shape[1], d.C.shape[0]
    P = cp.Variable((n, n), symmetric=True, name="P")
    Y = cp.Variable((n, p), name="Y")
    Z = cp.Variable((p, p), symmetric=True, name="Z")
    eye = np.eye(n)
    M = P @ d.A - Y @ d.C
    if discrete:
        gram = _sym(cp.bmat([[P - eye, M.T], [M, P]])) >> 0
    else:
        gram = _sym(-(M + M.T) - eye) >> 0
    YR = Y @ d.Rc
    cost_block = _sym(cp.bmat([[Z, YR.T], [YR, P]])) >> 0
    objective = cp.Minimize(cp.trace(d.Bw.T @ P @ d.Bw) + cp.trace(Z))
    return cp.Problem(objective, [gram, cost_block]), P, Y


@dataclass(frozen=True, eq=False)
class H2Pass:
    """One H2 LMI solve in given coordinates.

    ``Lt`` is the LMI gain ``P^-1 Y`` of the decorrelated scaled pair, ``lmi_L`` the same
    gain in original coordinates, ``lmi_cov`` its covariance (``None`` unless it
    stabilises), ``X`` that covariance in the pass's scaled coordinates, ``reason`` why the
    pass left no stabilising gain (empty otherwise).
    """

    scaling: ObserverScaling
    data: ScaledNoise
    outcome: SolveOutcome
    Lt: Array | None
    lmi_L: Array | None
    lmi_cov: ObserverCovariance | None
    X: Array | None
    reason: str

    def summary(self) -> str:
        """Raw status, iterations and the cost of the LMI gain."""
        att = self.outcome.attempts[-1] if self.outcome.attempts else None
        raw = f"{att.raw_status}, {att.iterations} iterations" if att is not None else "no attempt"
        cost = (f"cost {self.lmi_cov.value:.10g}" if self.lmi_cov is not None
                else "no stabilising gain")
        return f"{raw}, {cost}"

    def stabilising(self) -> _Stabilising | None:
        """The gains and covariances of the pass when its LMI gain stabilises, else ``None``."""
        if self.Lt is None or self.lmi_L is None or self.lmi_cov is None or self.X is None:
            return None
        return _Stabilising(self.Lt, self.lmi_L, self.lmi_cov, self.X)


@dataclass(frozen=True, eq=False)
class _Stabilising:
    """A pass whose LMI gain stabilises: ``Lt``, ``lmi_L``, ``lmi_cov`` and ``X`` all exist."""

    Lt: Array
    lmi_L: Array
    lmi_cov: ObserverCovariance
    X: Array


def solve_pass(sc: ObserverScaling, a: Array, c: Array, g: Array, q: Array, r: Array,
               nn: Array | None, w: Array | None, discrete: bool,
               settings: ClarabelSettings | None) -> H2Pass:
    """Solve the H2 LMI in the coordinates ``sc`` and evaluate its gain on the original data.

    Parameters
    ----------
    sc : ObserverScaling
    a, c, g, q, r, nn, w : ndarray or None
        Validated original data (``nn``, ``w`` may be None).
    discrete : bool
    settings : ClarabelSettings or None

    Returns
    -------
    H2Pass
    """
    d = scaled_noise_data(sc, g, q, r, nn)
    problem, P, Y = _lmi(d, discrete)
    outcome = solve(problem, settings=settings)

    def failed(reason: str, Lt: Array | None = None, lmi_L: Array | None = None) -> H2Pass:
        return H2Pass(sc, d, outcome, Lt, lmi_L, None, None, reason)

    if P.value is None or Y.value is None:
        return failed("the LMI solve left no candidate: " + (outcome.message or "no values"))
    Pv = 0.5 * (np.asarray(P.value) + np.asarray(P.value).T)
    try:
        Lt = np.linalg.solve(Pv, np.asarray(Y.value))
    except np.linalg.LinAlgError:
        return failed("the LMI's P is singular: no gain P^-1 Y")
    if not np.all(np.isfinite(Lt)):
        return failed("the LMI's gain P^-1 Y is not finite")
    lmi_L = sc.gain_to_original(Lt + d.cross)
    cov = h2_norm_observer(a, c, lmi_L, g, q, r, nn, 1.0 if discrete else None, w)
    X = scaled_gain_covariance(d, Lt, discrete)
    if not cov.stable or X is None:
        return failed("the LMI's gain does not stabilise the error dynamics"
                      + (f" ({outcome.message})" if outcome.message else ""), Lt, lmi_L)
    return H2Pass(sc, d, outcome, Lt, lmi_L, cov, X, "")


def seed_covariance(d: ScaledNoise, discrete: bool, settings: ClarabelSettings | None
                    ) -> Array | None:
    """Covariance of a detectability-LMI gain of ``(A~, C)``: the first rescaling's data.

    Returns
    -------
    ndarray or None
        ``None`` when that LMI leaves no stabilising gain either.
    """
    sol = detectability_lmi(d.A, d.C, discrete=discrete, settings=settings)
    if sol.L is None or not np.all(np.isfinite(sol.L)):
        return None
    return scaled_gain_covariance(d, np.asarray(sol.L), discrete)


def covariance_scale(X: Array) -> Array | None:
    """Power-of-two state factors ``~ sqrt(X_ii)``, normalised to geometric mean about 1.

    Returns
    -------
    ndarray or None
        ``None`` when a diagonal entry is not positive and finite.
    """
    v = np.diag(X)
    if not (np.all(np.isfinite(v)) and np.all(v > 0.0)):
        return None
    e = np.round(0.5 * np.log2(v))
    return np.exp2(e - np.round(np.mean(e)))
