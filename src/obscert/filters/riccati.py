"""Steady-state Kalman filters from the algebraic Riccati equations (CARE / DARE).

Continuous time, ``E[w w'] = Q delta``, ``E[v v'] = R delta``, ``E[w v'] = N delta``::

    dx/dt = A x + G w,   y = C x + v
    A X + X A' - (X C' + G N) R^-1 (C X + N' G') + G Q G' = 0,   L = (X C' + G N) R^-1

and ``dx_hat/dt = A x_hat + L (y - C x_hat)`` has error covariance ``X``.  Discrete time::

    x[k+1] = A x[k] + G w[k],   y[k] = C x[k] + v[k],   S = C X C' + R
    X = A X A' - (A X C' + G N) S^-1 (A X C' + G N)' + G Q G'
    predictor gain  L_p = (A X C' + G N) S^-1   x_hat[k+1|k] = A x_hat[k|k-1] + L_p e[k]
    filter gain     M   = X C' S^-1             x_hat[k|k]   = x_hat[k|k-1] + M e[k]

with innovation ``e[k] = y[k] - C x_hat[k|k-1]``, a-priori covariance ``X``, a-posteriori
covariance ``(I - M C) X`` and ``L_p = A M + G N S^-1`` (``A M`` when ``N = 0``).
Removing the cross term (``A_bar = A - G N R^-1 C``, ``Q_bar = Q - N R^-1 N'``) leaves
``X`` unchanged and gives ``L = L_bar + G N R^-1`` in both time domains (B.D.O. Anderson,
J.B. Moore, "Optimal Filtering", Prentice-Hall 1979, ch. 5).

A stabilising solution (``A - L C`` stable) exists iff ``R > 0``, ``[[Q, N], [N', R]] >= 0``,
``(A, C)`` is detectable and no mode of ``(A_bar, G Q_bar^(1/2))`` is unreachable and on
the imaginary axis / unit circle (V. Kucera, "A contribution to matrix quadratic
equations", IEEE TAC 17(3), 1972; C.E. de Souza, M.R. Gevers, G.C. Goodwin, "Riccati
equations in optimal filtering of nonstabilizable systems having singular state transition
matrices", IEEE TAC 31(9), 1986).  Nothing a solver returns is trusted: ``X`` must be
symmetric positive semidefinite, the relative residual (recomputed here) small and
``A - L C`` stable by more than the margin of :class:`~obscert.Tolerances`; such a solution
proves existence.

A solver answer whose residual exceeds :data:`NEWTON_TRIGGER_RTOL`, or that fails a
check, but whose gain stabilises ``A - L C``, is refined by
Newton (Kleinman / Hewer) steps, :func:`obscert.filters.riccati_newton.newton_refine`, before
the checks decide; ``newton_steps`` of the result says how many were taken.  The checks
themselves stay as strict as for an unrefined answer.  When the solver raises or its answer
(refined or not) fails, the existence conditions are tested with
:func:`obscert.structure.pbh_modes` and the error names the offending mode (so their
rank tolerance can never veto a solution that verifies).  A verified stabilising solution
whose closed loop keeps a mode within the stability margin is refused, and the error gives
that margin.  The noise validation, the residual and the existence test are in
:mod:`obscert.filters.kalman_data`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen, frozen_or_none, matrix_to_json
from ..entry import entry_point
from ..errors import ModelError
from ..structure.balance import balance_pair
from ..system import LinearSystem
from ..tolerances import DEFAULT_TOLERANCES, Tolerances
from .discretization import rel_asymmetry
from .kalman_data import (  # RiccatiError re-exported
    KalmanNoise,
    RiccatiError,
    diagnose_existence,
    kalman_noise,
    riccati_residual,
)
from .riccati_newton import NEWTON_MAX_STEPS, newton_refine

__all__ = ["RICCATI_RTOL", "NEWTON_TRIGGER_RTOL", "RiccatiError", "KalmanFilter",
           "KalmanComparison", "kalman_filter", "compare_kalman_methods"]

RICCATI_RTOL = 1e-8
"""A computed ``X`` is accepted when its relative residual, relative asymmetry and most
negative eigenvalue relative to ``||X||_2`` each stay below this."""

NEWTON_TRIGGER_RTOL = 1e-10
"""A solver's ``X`` with a larger relative residual is refined by Newton steps (so that an
accepted solution has a residual at most this, or has been refined as far as rounding
allows); typical solver answers stay near ``1e-15`` and are left as they are."""

Method = Literal["scipy", "control"]


def _solve(sys: LinearSystem, noise: KalmanNoise, method: Method) -> tuple[NDArray, NDArray | None]:
    """Return ``X`` and, from python-control, its gain (the predictor gain in discrete time)."""
    A, C = sys.A, sys.C
    try:
        if method == "scipy":
            W = noise.G @ noise.Q @ noise.G.T
            solve = sla.solve_discrete_are if sys.discrete else sla.solve_continuous_are
            X, L = solve(A.T, C.T, 0.5 * (W + W.T), noise.R,
                         s=noise.GN if noise.correlated else None), None
        else:
            import control

            W = noise.G @ noise.Q_bar @ noise.G.T
            lqe = control.dlqe if sys.discrete else control.lqe
            # G = I keeps W exactly symmetric for python-control's strict symmetry test.
            L_bar, X, _ = lqe(noise.A_bar, np.eye(sys.n), C, 0.5 * (W + W.T), noise.R)
            L = np.asarray(L_bar, dtype=float) + noise.cross_gain
    except (ValueError, TypeError, ArithmeticError, NotImplementedError) as exc:
        raise RiccatiError(f"the {method} Riccati solver raised {type(exc).__name__}: {exc}",
                           kind="solver_failed") from exc
    X = np.asarray(X, dtype=float)
    if not (np.all(np.isfinite(X)) and (L is None or np.all(np.isfinite(L)))):
        raise RiccatiError(f"the {method} solver returned non-finite numbers", kind="solver_failed")
    return X, L



@dataclass(frozen=True, eq=False)
class KalmanFilter:
    """A steady-state Kalman filter and the checks of its Riccati solution.

    Attributes
    ----------
    L : ndarray, shape (n, p)
        Gain with error dynamics ``A - L C``: ``(X C' + G N) R^-1`` in continuous time,
        the predictor gain in discrete time.
    X : ndarray, shape (n, n)
        Stabilising solution: the steady-state error covariance (continuous), the
        a-priori covariance ``P[k|k-1]`` (discrete).
    residual : float
        Relative Riccati residual, recomputed from ``X`` and the data.
    closed_loop_eigenvalues : ndarray, shape (n,)
        Eigenvalues of ``A - L C``.
    stable, stability_margin, required_margin : bool, float, float
        Distance of ``A - L C`` to the boundary, ``-max Re(lambda)`` (continuous) or
        ``1 - max |lambda|`` (discrete), and the margin it must exceed: that of the
        tolerances, relative to the balanced ``||A||`` as in :mod:`obscert.structure`.
    method, dt : str, float or None
        ``"scipy"`` or ``"control"``; the sample time (``None``: continuous).
    predictor_gain, filter_gain : ndarray or None
        Discrete time only: ``L_p`` (the same array as ``L``) and ``M``.
    prior_covariance, posterior_covariance : ndarray or None
        Discrete time only: ``P[k|k-1] = X`` and ``P[k|k] = (I - M C) X``.
    reason : str
        Empty when every post-solve check passed, else what failed.
    newton_steps : int
        Newton (Kleinman / Hewer) steps that refined the solver's ``X`` (0: none).
    solver_residual : float
        Relative residual of the solver's own ``X`` (equal to ``residual`` without steps).
    system : LinearSystem or None
        The system the filter is for (set by :func:`kalman_filter`).
    noise : dict
        The validated noise model: ``G``, ``Q``, ``R`` and, when given, ``N`` (read-only),
        so that the filter can be exported (:func:`obscert.export_filter`) or re-derived.
    """

    L: NDArray[np.float64]
    X: NDArray[np.float64]
    residual: float
    closed_loop_eigenvalues: NDArray[np.complex128]
    stable: bool
    stability_margin: float
    required_margin: float
    method: str
    dt: float | None
    predictor_gain: NDArray[np.float64] | None
    filter_gain: NDArray[np.float64] | None
    prior_covariance: NDArray[np.float64] | None
    posterior_covariance: NDArray[np.float64] | None
    reason: str
    newton_steps: int
    solver_residual: float
    system: LinearSystem | None = field(default=None, repr=False)
    noise: dict[str, NDArray[np.float64]] = field(default_factory=dict, repr=False)

    @property
    def ok(self) -> bool:
        """True when every post-solve check passed."""
        return not self.reason

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (matrices losslessly as ``float.hex``)."""
        out: dict[str, Any] = {"method": self.method,
                               "dt": None if self.dt is None else float(self.dt).hex()}
        for key in ("L", "X", "filter_gain", "posterior_covariance", "closed_loop_eigenvalues"):
            out[key] = matrix_to_json(getattr(self, key))
        out.update({key: getattr(self, key) for key in
                    ("residual", "stable", "stability_margin", "required_margin", "reason",
                     "newton_steps", "solver_residual")})
        return out


def _assemble(sys: LinearSystem, noise: KalmanNoise, X_raw: NDArray, L_solver: NDArray | None,
              method: str, tol: Tolerances, *, newton_steps: int = 0,
              solver_residual: float | None = None) -> KalmanFilter:
    """Gains from ``X`` and the post-solve checks, all on the original data."""
    A, C, R = sys.A, sys.C, noise.R
    failures, asym = [], rel_asymmetry(X_raw)
    if asym > RICCATI_RTOL:
        failures.append(f"X is not symmetric (relative asymmetry {asym:.3g})")
    X = 0.5 * (X_raw + X_raw.T)
    norm_x, low = float(np.linalg.norm(X, 2)), float(np.linalg.eigvalsh(X)[0])
    if low < -RICCATI_RTOL * norm_x:
        failures.append(f"X is not positive semidefinite (eigenvalue {low:.3g}, "
                        f"||X|| {norm_x:.3g})")
    M = P_post = None
    if sys.discrete:
        S = C @ X @ C.T + R
        L = np.linalg.solve(S, C @ X @ A.T + noise.GN.T).T
        M = np.linalg.solve(S, C @ X).T
        P_post = 0.5 * ((X - M @ C @ X) + (X - M @ C @ X).T)
    else:
        L = np.linalg.solve(R, C @ X + noise.GN.T).T
    L = L if L_solver is None else L_solver
    residual = riccati_residual(sys, noise, X)
    if not residual <= RICCATI_RTOL:
        failures.append(f"relative Riccati residual {residual:.3g} exceeds {RICCATI_RTOL:g}")
    eigs = np.linalg.eigvals(A - L @ C)
    margin = (1.0 - float(np.max(np.abs(eigs)))) if sys.discrete else -float(np.max(eigs.real))
    required = tol.stability_margin(balance_pair(A, C).norm_A, sys.discrete)
    what = "1 - max|eig|" if sys.discrete else "-max Re(eig)"
    if not margin > required and margin > 0.0 and residual <= RICCATI_RTOL:
        edge = "unit circle" if sys.discrete else "imaginary axis"
        failures.append(f"the stabilising solution leaves a closed-loop mode within the "
                        f"stability margin of the {edge} ({what} = {margin:.3g}, required > "
                        f"{required:.3g}): A - L C is stable but not by the margin")
    elif not margin > required:
        failures.append(f"A - L C is not stable with margin ({what} = {margin:.3g}, "
                        f"required > {required:.3g}): a non-stabilising solution")
    L_, X_ = frozen(L), frozen(X)
    return KalmanFilter(
        L=L_, X=X_, residual=residual, closed_loop_eigenvalues=frozen(eigs),
        stable=bool(margin > required), stability_margin=margin, required_margin=required,
        method=method, dt=sys.dt, predictor_gain=L_ if sys.discrete else None,
        filter_gain=frozen_or_none(M), prior_covariance=X_ if sys.discrete else None,
        posterior_covariance=frozen_or_none(P_post), reason="; ".join(failures),
        newton_steps=newton_steps,
        solver_residual=residual if solver_residual is None else solver_residual)


def _refine(sys: LinearSystem, noise: KalmanNoise, kf: KalmanFilter, method: str, tol: Tolerances,
            max_steps: int) -> KalmanFilter:
    """Newton steps from the solver's ``X`` when it failed a check or its residual is large.

    The steps run on the decorrelated data (``A_bar``, ``G Q_bar G'``) in the balanced
    coordinates of ``(A_bar, C)`` (an exact power-of-two diagonal scaling ``D``:
    ``A_b = D^-1 A_bar D``, ``C_b = C D``, ``W_b = D^-1 W D^-1``, ``X_b = D^-1 X D^-1``);
    every iterate is judged by its residual on the original data.  Returns ``kf`` itself
    when no refinement is called for or no step was accepted (then with the reason why
    appended when ``kf`` failed a check); else the refined filter, checked afresh by
    :func:`_assemble`.
    """
    if max_steps <= 0 or (kf.ok and kf.residual <= NEWTON_TRIGGER_RTOL):
        return kf
    d = np.asarray(balance_pair(noise.A_bar, sys.C).state_scale, dtype=float)
    dd = d[:, None] * d[None, :]
    W = noise.G @ noise.Q_bar @ noise.G.T
    ref = newton_refine((noise.A_bar * d[None, :]) / d[:, None], sys.C * d[None, :],
                        0.5 * (W + W.T) / dd, noise.R, np.asarray(kf.X) / dd, sys.discrete,
                        lambda Xb: riccati_residual(sys, noise, Xb * dd), max_steps=max_steps)
    if ref.steps == 0:
        if kf.ok:
            return kf
        return dataclasses.replace(kf, reason=f"{kf.reason}; Newton refinement: {ref.note}")
    return _assemble(sys, noise, ref.X * dd, None, method, tol, newton_steps=ref.steps,
                     solver_residual=kf.residual)


@entry_point()
def kalman_filter(sys: LinearSystem, Q: ArrayLike, R: ArrayLike, G: ArrayLike | None = None,
                  N: ArrayLike | None = None, *, method: Method = "scipy",
                  tol: Tolerances | None = None, throw: bool = True,
                  max_newton_steps: int = NEWTON_MAX_STEPS,
                  blas_threads: int | None = None) -> KalmanFilter:
    """Steady-state Kalman filter of a continuous- or discrete-time system.

    Parameters
    ----------
    sys : LinearSystem
        Supplies ``A``, ``C`` and the time domain.
    Q : array_like, shape (g, g)
        Process noise covariance (spectral density in continuous time), ``Q >= 0``.
    R : array_like, shape (p, p)
        Measurement noise covariance, ``R > 0``.
    G : array_like, shape (n, g), optional
        Noise input matrix; default (:func:`obscert.filters.discretization.noise_input_matrix`, shared
        with the ``"h2"`` and ``"hinf"`` observers) ``sys.B`` when ``Q`` is ``m x m``, the
        identity when ``Q`` is ``n x n``.
    N : array_like, shape (g, p), optional
        Cross covariance ``E[w v']``; ``[[Q, N], [N', R]] >= 0`` is required.
    method : {"scipy", "control"}
        SciPy's ``solve_continuous_are`` / ``solve_discrete_are`` on the dual (filter) form
        with ``s = G N``, or python-control's ``lqe`` / ``dlqe`` (SLICOT when installed,
        else SciPy) on the decorrelated system, since python-control has no cross term.
    tol : Tolerances, optional
        Stability margin of the closed loop and rank tolerance of the diagnosis.
    throw : bool
        A solution that fails a post-solve check (while the existence conditions appear
        to hold) raises by default; ``False`` returns it with ``reason`` saying what failed.
    max_newton_steps : int
        Upper limit of the Newton steps that refine a solver answer whose relative
        residual exceeds :data:`NEWTON_TRIGGER_RTOL` or that fails a check, provided its
        gain stabilises ``A - L C``; 0 checks the solver's answer as it is.
    blas_threads : int, optional
        BLAS threads for this call (default: ``OBSCERT_BLAS_THREADS``, else 1; ignored
        inside another obscert call; :mod:`obscert.entry`).

    Returns
    -------
    KalmanFilter

    Raises
    ------
    ModelError
        Malformed input: shapes, asymmetric or indefinite ``Q``, singular ``R``, combined
        noise covariance not positive semidefinite, unknown method.
    RiccatiError
        No stabilising solution exists, the solver failed, or (``throw=True``) its
        solution failed verification; ``kind`` says which (see :class:`RiccatiError`).
        A verified stabilising solution whose closed loop has a mode within the stability
        margin is refused (``kind="not_verified"``) with the margin in the message.

    Notes
    -----
    The benchmark collections CAREX and DAREX (P. Benner, A.J. Laub, V. Mehrmann, "A
    collection of benchmark examples for the numerical solution of algebraic Riccati
    equations I: continuous-time case" and "II: discrete-time case", Tech. Reports SPC
    95_22 and 95_23, TU Chemnitz-Zwickau, 1995) hold cases where SciPy's Schur-method
    solution has a relative residual of order ``1e-4``; run on the dual pair
    ``(A', B')`` they are refined here to rounding level.
    """
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"kalman_filter expects a LinearSystem, found {type(sys).__name__}")
    if method not in ("scipy", "control"):
        raise ModelError(f"method must be 'scipy' or 'control', found {method!r}")
    if (isinstance(max_newton_steps, bool) or not isinstance(max_newton_steps, (int, np.integer))
            or max_newton_steps < 0):
        raise ModelError(f"max_newton_steps must be a non-negative integer, found "
                         f"{max_newton_steps!r}")
    tol_ = DEFAULT_TOLERANCES if tol is None else tol
    noise = kalman_noise(sys, Q, R, G, N)
    try:
        X, L_solver = _solve(sys, noise, method)
    except RiccatiError as exc:
        diagnose_existence(sys, noise, tol_, str(exc))
        raise RiccatiError(f"{exc}; the existence conditions appear to hold, so the problem "
                           "is probably badly scaled or close to their boundary",
                           kind="solver_failed") from exc
    kf = _refine(sys, noise, _assemble(sys, noise, X, L_solver, method, tol_), method, tol_,
                 int(max_newton_steps))
    given = {"G": noise.G, "Q": noise.Q, "R": noise.R}
    if noise.correlated:
        given["N"] = np.asarray(N, dtype=float)
    kf = dataclasses.replace(kf, system=sys, noise={k: frozen(v) for k, v in given.items()})
    if not kf.ok:
        diagnose_existence(sys, noise, tol_, kf.reason)
        if throw:
            raise RiccatiError(f"the {method} Riccati solution failed verification: "
                               f"{kf.reason}", kind="not_verified")
    return kf


def _rel_diff(a: NDArray | None, b: NDArray | None) -> float:
    if a is None or b is None:
        return 0.0
    scale = max(np.linalg.norm(a), np.linalg.norm(b))
    return 0.0 if scale == 0.0 else float(np.linalg.norm(a - b) / scale)


@dataclass(frozen=True, eq=False)
class KalmanComparison:
    """One Kalman filter computed by SciPy and by python-control.

    Attributes
    ----------
    scipy, control : KalmanFilter
    gain_difference, covariance_difference, filter_gain_difference : float
        Relative differences ``||a - b||_F / max(||a||_F, ||b||_F)`` of ``L``, ``X`` and
        ``filter_gain`` (0 in continuous time).
    """

    scipy: KalmanFilter
    control: KalmanFilter
    gain_difference: float
    covariance_difference: float
    filter_gain_difference: float

    @property
    def max_difference(self) -> float:
        """The largest of the three relative differences."""
        return max(self.gain_difference, self.covariance_difference, self.filter_gain_difference)


def compare_kalman_methods(sys: LinearSystem, Q: ArrayLike, R: ArrayLike,
                           G: ArrayLike | None = None, N: ArrayLike | None = None, *,
                           tol: Tolerances | None = None,
                           throw: bool = True) -> KalmanComparison:
    """Run :func:`kalman_filter` with both methods and report their relative differences."""
    a = kalman_filter(sys, Q, R, G, N, method="scipy", tol=tol, throw=throw)
    b = kalman_filter(sys, Q, R, G, N, method="control", tol=tol, throw=throw)
    return KalmanComparison(scipy=a, control=b, gain_difference=_rel_diff(a.L, b.L),
                            covariance_difference=_rel_diff(a.X, b.X),
                            filter_gain_difference=_rel_diff(a.filter_gain, b.filter_gain))
