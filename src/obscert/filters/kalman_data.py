"""The data of the Kalman Riccati equations: validated noise, the residual, the existence test.

:func:`kalman_noise` checks ``Q >= 0``, ``R > 0`` and ``[[Q, N], [N', R]] >= 0`` and removes the
cross term (``A_bar = A - G N R^-1 C``, ``Q_bar = Q - N R^-1 N'``; B.D.O. Anderson,
J.B. Moore, "Optimal Filtering", Prentice-Hall 1979, ch. 5); :func:`riccati_residual` is the
relative residual of a CARE / DARE solution on the original data; :func:`diagnose_existence` tests
the existence conditions of a stabilising solution ((A, C) detectable, no unreachable mode
of ``(A_bar, G Q_bar^(1/2))`` on the stability boundary; V. Kucera, IEEE TAC 17(3), 1972)
and raises :class:`RiccatiError` naming the offending mode; :func:`boundary_obstruction`
returns that error instead, for an H2 design that must give the same cause.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import ModelError, ObscertError
from ..structure.observability import pbh_modes
from ..system import LinearSystem, as_real_matrix
from ..tolerances import Tolerances
from .discretization import COVARIANCE_RTOL, as_covariance, noise_input_matrix

__all__ = ["RiccatiError", "boundary_obstruction"]


class RiccatiError(ObscertError, ValueError):
    """No stabilising Riccati solution exists, or the solver did not deliver one.

    Attributes
    ----------
    kind : str
        ``"not_detectable"`` (an unobservable mode of (A, C) that is not strictly stable),
        ``"unreachable_boundary_mode"`` (a noise-free mode on the stability boundary),
        ``"solver_failed"`` (the backend raised or returned non-finite numbers) or
        ``"not_verified"`` (the returned ``X`` failed the post-solve checks).
    values : tuple of complex
        The offending eigenvalues for the first two kinds, else empty.
    """

    def __init__(self, message: str, *, kind: str, values: Sequence[complex] = ()) -> None:
        super().__init__(message)
        self.kind = kind
        self.values = tuple(complex(v.real + 0.0, v.imag + 0.0) for v in map(complex, values))


@dataclass(frozen=True, eq=False)
class KalmanNoise:
    """Validated noise data; ``GN = G N`` (zero without cross term), ``A_bar``, ``Q_bar``."""

    G: NDArray[np.float64]
    Q: NDArray[np.float64]
    R: NDArray[np.float64]
    GN: NDArray[np.float64]
    correlated: bool
    A_bar: NDArray[np.float64]
    Q_bar: NDArray[np.float64]
    cross_gain: NDArray[np.float64]  # G N R^-1


def kalman_noise(sys: LinearSystem, Q: ArrayLike, R: ArrayLike, G: ArrayLike | None,
                 N: ArrayLike | None) -> KalmanNoise:
    """The validated :class:`KalmanNoise` of ``(G, Q, R, N)``: ``[[Q, N], [N', R]] >= 0``, ``R > 0``."""
    G_ = noise_input_matrix(sys, G, Q)
    g, p = G_.shape[1], sys.p
    Q_ = as_covariance("Q", Q, g, what=f"process noise covariance, {g} x {g} as G has {g} columns")
    R_ = as_covariance("R", R, p, definite=True, what=f"measurement noise covariance, {p} x {p}")
    if N is None:
        zero = np.zeros((sys.n, p))
        return KalmanNoise(G_, Q_, R_, zero, False, np.array(sys.A), Q_, zero)
    N_ = as_real_matrix("N", N, (g, p))
    RinvNt = np.linalg.solve(R_, N_.T)
    NRN = 0.5 * (N_ @ RinvNt + (N_ @ RinvNt).T)
    Q_bar = Q_ - NRN
    low = float(np.linalg.eigvalsh(Q_bar)[0])
    scale = float(np.linalg.norm(Q_, 2) + np.linalg.norm(NRN, 2))
    if low < -COVARIANCE_RTOL * scale:
        raise ModelError("the combined noise covariance [[Q, N], [N', R]] must be positive "
                         f"semidefinite; its Schur complement Q - N R^-1 N' has eigenvalue "
                         f"{low:.6g} (scale {scale:.6g}): N is too large for Q and R")
    cross = G_ @ RinvNt.T
    return KalmanNoise(G_, Q_, R_, G_ @ N_, True, sys.A - cross @ sys.C, Q_bar, cross)


def _fmt(z: complex) -> str:  # "1", "0+2j": no "-0" or "+0j" noise
    return f"{z.real + 0.0:.6g}" + ("" if z.imag == 0 else f"{z.imag:+.6g}j")


def _obstruction(sys: LinearSystem, noise: KalmanNoise, tol: Tolerances, tail: str
                 ) -> RiccatiError | None:
    """The :class:`RiccatiError` naming a mode that rules out a stabilising solution, or
    ``None`` when both existence conditions hold."""
    edge = "unit circle" if sys.discrete else "imaginary axis"
    bad = [m for m in pbh_modes(sys.A, sys.C, dt=sys.dt, tol=tol)
           if not m.observable and m.stable is not True]
    if bad:
        where = ", ".join(f"{_fmt(m.value)} (" + ("unstable" if m.stable is False else
                          f"on the {edge} within the stability margin") + ")" for m in bad)
        return RiccatiError(
            f"(A, C) is not detectable: unobservable mode(s) at {where}; no gain L makes A - L C "
            "stable, so there is no steady-state Kalman filter. Measure these states or model "
            "them as decaying" + tail, kind="not_detectable", values=[m.value for m in bad])
    w, V = np.linalg.eigh(noise.Q_bar)
    keep = w > COVARIANCE_RTOL * max(float(np.max(np.abs(w))), np.finfo(float).tiny)
    B = noise.G @ (V[:, keep] * np.sqrt(w[keep]))  # G Q_bar^(1/2)
    norms = np.linalg.norm(B, axis=0)
    if np.any(norms > 0):  # unit columns: same range, comparable rows for the rank test
        vals = [complex(np.conj(m.value)) for m in
                pbh_modes(noise.A_bar.T, (B[:, norms > 0] / norms[norms > 0]).T, dt=sys.dt,
                          tol=tol) if not m.observable and m.stable is None]
    else:  # no process noise at all: every mode is unreachable
        vals = [m.value for m in pbh_modes(noise.A_bar, sys.C, dt=sys.dt, tol=tol)
                if m.stable is None]
    if vals:
        return RiccatiError(
            f"mode(s) at {', '.join(_fmt(v) for v in vals)} of A - G N R^-1 C lie on the "
            f"{edge} (within the stability margin) and get no process noise (unreachable from "
            "G (Q - N R^-1 N')^(1/2)): no stabilising solution exists, the optimal gain on them "
            "decays to zero and leaves them undamped. Add process noise on these modes (e.g. a "
            "small random walk on a constant bias), or use a decay or region design" + tail,
            kind="unreachable_boundary_mode", values=vals)
    return None


def diagnose_existence(sys: LinearSystem, noise: KalmanNoise, tol: Tolerances, failure: str) -> None:
    """Raise :class:`RiccatiError` naming a mode that rules out a stabilising solution.

    Returns silently when both existence conditions hold (the failure is numerical).
    """
    err = _obstruction(sys, noise, tol, f" (solver outcome: {failure})")
    if err is not None:
        raise err


def boundary_obstruction(sys: LinearSystem, Q: ArrayLike, R: ArrayLike,
                         G: ArrayLike | None = None, N: ArrayLike | None = None,
                         tol: Tolerances | None = None) -> RiccatiError | None:
    """Why no stabilising steady-state Kalman filter exists for this noise, or ``None``.

    The existence conditions of the module docstring, tested as :func:`obscert.kalman_filter`
    tests them when its Riccati solve fails: an unobservable mode of ``(A, C)`` that is not
    strictly stable (``kind = "not_detectable"``), or a mode on the stability boundary that
    the process noise does not reach (``kind = "unreachable_boundary_mode"``).  The message
    is the one ``kalman_filter`` raises (without the solver outcome), so an H2 design can
    give the same cause and remedy.

    Raises
    ------
    ModelError
        For malformed noise data (as :func:`obscert.kalman_filter`).
    """
    from ..tolerances import DEFAULT_TOLERANCES

    return _obstruction(sys, kalman_noise(sys, Q, R, G, N), DEFAULT_TOLERANCES if tol is None else tol, "")


def riccati_residual(sys: LinearSystem, noise: KalmanNoise, X: NDArray) -> float:
    """Relative residual: ``||Res||_F`` over the sum of the Frobenius norms of its terms."""
    A, C = sys.A, sys.C
    if sys.discrete:
        K = A @ X @ C.T + noise.GN
        terms = [A @ X @ A.T, -X, -K @ np.linalg.solve(C @ X @ C.T + noise.R, K.T)]
    else:
        K = X @ C.T + noise.GN
        terms = [A @ X, X @ A.T, -K @ np.linalg.solve(noise.R, K.T)]
    terms.append(noise.G @ noise.Q @ noise.G.T)
    scale = sum(float(np.linalg.norm(t)) for t in terms)
    return 0.0 if scale == 0.0 else float(np.linalg.norm(sum(terms))) / scale
