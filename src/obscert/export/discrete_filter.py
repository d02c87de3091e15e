r"""The complete discrete-time filter of an observer design or a steady-state Kalman filter.

An embedded filter runs at a sample time ``dt`` on the model

.. math:: x_{k+1} = \Phi x_k + w_k,\qquad y_k = H x_k + v_k

in one of two forms, each with its own gain ``K`` and error dynamics:

* ``"filter"`` (predict, then update; the estimate uses the newest measurement)::

      x_pred = Phi x_hat[k-1];   x_hat[k] = x_pred + K (y[k] - H x_pred)
      error dynamics  F = (I - K H) Phi = Phi - K H Phi

* ``"predictor"`` (the one-step-ahead estimate)::

      x_hat[k+1] = Phi x_hat[k] + K (y[k] - H x_hat[k])
      error dynamics  F = Phi - K H

A continuous-time source is discretised by zero-order hold with a proven error bound
(:mod:`obscert.export.zoh`); ``H`` is its ``C``.  The gain is chosen as follows.

* **Kalman filter** (:func:`obscert.kalman_filter`).  Continuous time: the process noise
  ``G Q G'`` becomes Van Loan's ``Q_d`` and the measurement noise of samples averaged over
  ``dt`` has covariance ``R_d = R / dt`` (unless given); the discrete steady-state Kalman
  filter of ``(Phi, H, Q_d, R_d)`` is solved (DARE, :func:`obscert.kalman_filter` on the
  discrete model, checked there).  The filter form takes its filter gain
  ``M = X H' (H X H' + R_d)^{-1}``, the predictor form its predictor gain ``Phi M``
  (B.D.O. Anderson, J.B. Moore, "Optimal Filtering", 1979, ch. 3).  A discrete-time Kalman
  filter is taken as it is.
* **Continuous-time observer design** (gain ``L`` of ``A - L C``).  Sampled exactly, the
  design's error decays over one step by ``Psi = e^{(A - L C) dt}``.  The discrete gain is
  the one whose error dynamics come closest to it,

  .. math:: K = \arg\min_K \big\|D^{-1}(F(K) - \Psi) D\big\|_F,

  a linear least-squares problem (``F(K) = Phi - K H Phi`` or ``Phi - K H``) solved in the
  balanced coordinates ``D`` of ``(Phi, H)``: ``K_b = M_b \tilde H_b^+`` with
  ``M = Phi - Psi`` and ``\tilde H = H Phi`` (filter) or ``H`` (predictor).  For small
  ``dt`` it is ``L dt + O(dt^2)``, the sampled design; its relative mismatch
  ``||D^{-1}(F - Psi) D||_F / ||D^{-1} Psi D||_F`` is reported.  Nothing is assumed of it:
  the closed loop is certified afresh (:mod:`obscert.export.filter_check`).
* **Discrete-time observer design** (predictor gain ``L``): ``K = L`` (predictor form) or
  ``K = A^{-1} L`` (filter form, so that ``A K = L``; refused when ``A`` is singular).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..errors import ModelError
from ..filters.riccati import KalmanFilter, RiccatiError, kalman_filter
from ..structure.balance import balance_pair
from ..system import LinearSystem, as_real_matrix
from .rounding import ExportError
from .zoh import zoh_enclosure

__all__ = ["DiscreteFilter", "discrete_filter", "closed_loop", "FORMS", "matched_gain"]

SINGULAR_RCOND = 1e-12
"""``A`` is too close to singular for the filter form when ``sigma_min < SINGULAR_RCOND sigma_max``."""

Array = NDArray[np.float64]
FORMS = ("filter", "predictor")


@dataclass(frozen=True, eq=False)
class DiscreteFilter:
    """A discrete-time filter in binary64, before rounding to the embedded number format.

    Attributes
    ----------
    form : str
        ``"filter"`` or ``"predictor"`` (module docstring).
    system : LinearSystem
        ``(Phi, H)`` with sample time ``dt`` and the state and output names.
    K : ndarray, shape (n, p)
    Phi_error : ndarray, shape (n, n)
        Proven entrywise bound of ``|Phi - e^{A dt}|`` (zero for a discrete-time source).
    source : str
        ``"kalman"`` or the design's objective (``"decay"``, ``"h2"``, ...).
    gain_method : str
        How ``K`` was obtained, in words.
    Q_d, R_d, prior_covariance, posterior_covariance : ndarray or None
        Kalman filters: the discrete noise covariances and the steady-state covariances
        ``P[k|k-1]``, ``P[k|k]``.
    Q_d_error : ndarray or None
        Proven entrywise bound of the error of ``Q_d`` (continuous-time Kalman filters).
    match_error : float or None
        Continuous-time designs: the relative mismatch of the matched gain (module docstring).
    continuous : LinearSystem or None
        The continuous-time model that was discretised.
    data_rtol : float or None
        The source's data precision, if it has one.
    """

    form: str
    system: LinearSystem
    K: Array
    Phi_error: Array
    source: str
    gain_method: str
    Q_d: Array | None = None
    R_d: Array | None = None
    prior_covariance: Array | None = None
    posterior_covariance: Array | None = None
    Q_d_error: Array | None = None
    match_error: float | None = None
    continuous: LinearSystem | None = None
    data_rtol: float | None = None

    @property
    def dt(self) -> float:
        """The sample time."""
        return float(self.system.dt)  # type: ignore[arg-type]

    @property
    def closed_loop(self) -> Array:
        """The error dynamics ``F`` of the form, in binary64."""
        return closed_loop(self.system.A, self.system.C, self.K, self.form)


def closed_loop(Phi: Array, H: Array, K: Array, form: str) -> Array:
    """``Phi - K H Phi`` (``"filter"``) or ``Phi - K H`` (``"predictor"``), in binary64."""
    return Phi - K @ (H @ Phi) if form == "filter" else Phi - K @ H


def matched_gain(Phi: Array, H: Array, Psi: Array, form: str) -> tuple[Array, float]:
    """The gain whose error dynamics come closest to ``Psi`` (module docstring) and the
    relative mismatch it leaves."""
    bal = balance_pair(Phi, H)
    d, e = np.asarray(bal.state_scale), np.asarray(bal.output_scale)
    Ht = H @ Phi if form == "filter" else H
    Hb = (Ht * d[None, :]) / e[:, None]
    Mb = ((Phi - Psi) * d[None, :]) / d[:, None]
    Kb_t, *_ = np.linalg.lstsq(Hb.T, Mb.T, rcond=None)
    Kb = Kb_t.T
    K = (Kb * d[:, None]) / e[None, :]
    Psib = (Psi * d[None, :]) / d[:, None]
    Fb = (closed_loop(Phi, H, K, form) * d[None, :]) / d[:, None]
    top = float(np.linalg.norm(Psib))
    return K, (float(np.linalg.norm(Fb - Psib)) / top if top > 0 else 0.0)


def _same_dt(sys: LinearSystem, dt: float | None) -> None:
    if dt is not None and float(dt) != float(sys.dt):  # type: ignore[arg-type]
        raise ExportError(f"the source is a discrete-time filter with dt = {sys.dt!r}, but dt = "
                          f"{dt!r} was asked: a discrete-time design cannot be resampled. Give "
                          "dt=None (or its own dt), or design for the continuous-time model")


def _need_dt(dt: float | None) -> float:
    if dt is None:
        raise ExportError("the source is a continuous-time model: give the sample time dt of the "
                          "embedded filter (e.g. dt=0.01)")
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.floating)) or not (
            math.isfinite(float(dt)) and float(dt) > 0):
        raise ExportError(f"dt must be a finite positive number, found {dt!r}")
    return float(dt)


def _from_kalman(kf: KalmanFilter, dt: float | None, form: str,
                 R_discrete: ArrayLike | None) -> DiscreteFilter:
    sys = kf.system
    if sys is None or not kf.noise:
        raise ExportError("this KalmanFilter does not carry its model and noise; compute it with "
                          "obscert.kalman_filter")
    if not kf.ok:
        raise ExportError(f"the Kalman filter failed its checks ({kf.reason}); there is no "
                          "verified filter to export")
    if "N" in kf.noise:
        raise ExportError("a Kalman filter with correlated process and measurement noise (N) "
                          "cannot be exported as a filter/predictor of this form; export one "
                          "computed without N")
    n = sys.n
    if sys.discrete:
        _same_dt(sys, dt)
        if R_discrete is not None:
            raise ExportError("R_discrete applies to a continuous-time Kalman filter only; a "
                              "discrete-time filter keeps its own R")
        G = np.asarray(kf.noise["G"])
        Qd = G @ np.asarray(kf.noise["Q"]) @ G.T
        K = kf.filter_gain if form == "filter" else kf.predictor_gain
        assert K is not None
        return DiscreteFilter(form, sys, np.asarray(K, float), np.zeros((n, n)), "kalman",
                              f"the discrete steady-state Kalman {form} gain", frozen(0.5 * (Qd + Qd.T)),
                              np.asarray(kf.noise["R"]), kf.prior_covariance,
                              kf.posterior_covariance)
    h = _need_dt(dt)
    G = np.asarray(kf.noise["G"])
    W = G @ np.asarray(kf.noise["Q"]) @ G.T
    zoh = zoh_enclosure(sys, h, 0.5 * (W + W.T))
    assert zoh.Q_d is not None
    if R_discrete is None:
        Rd = np.asarray(kf.noise["R"]) / h
        how = "R_d = R / dt (samples averaged over dt)"
    else:
        Rd = as_real_matrix("R_discrete", R_discrete, (sys.p, sys.p))
        how = "R_d as given"
    model = LinearSystem(zoh.system.A, sys.C, dt=h, state_names=sys.state_names,
                         output_names=sys.output_names)
    try:
        kd = kalman_filter(model, zoh.Q_d, Rd, G=np.eye(n))
    except RiccatiError as exc:
        raise ExportError(f"the sampled model has no verified steady-state Kalman filter at dt = "
                          f"{h:g}: {exc}") from exc
    K = kd.filter_gain if form == "filter" else kd.predictor_gain
    assert K is not None
    return DiscreteFilter(form, model, np.asarray(K, float), zoh.Phi_error, "kalman",
                          f"discrete steady-state Kalman {form} gain of (Phi, H, Q_d, R_d) "
                          f"(DARE; Q_d by Van Loan, {how})", zoh.Q_d, frozen(Rd),
                          kd.prior_covariance, kd.posterior_covariance, zoh.Q_d_error,
                          continuous=sys)


def _from_design(des: Any, dt: float | None, form: str) -> DiscreteFilter:
    if not des.designed or des.L is None:
        raise ExportError(f"the observer design is {des.verdict.value!r}, not 'designed': it "
                          "holds no verified gain to export")
    sys, L = des.system, np.asarray(des.L, float)
    n = sys.n
    note = "" if len(des.systems) == 1 else f" (nominal system of {len(des.systems)} vertices)"
    if sys.discrete:
        _same_dt(sys, dt)
        model = LinearSystem(sys.A, sys.C, dt=sys.dt, state_names=sys.state_names,
                             output_names=sys.output_names)
        if form == "predictor":
            return DiscreteFilter(form, model, L, np.zeros((n, n)), des.objective,
                                  "the design's own gain" + note, data_rtol=des.data_rtol)
        sv = np.linalg.svd(np.asarray(sys.A), compute_uv=False)
        if not sv[-1] > SINGULAR_RCOND * sv[0]:
            raise ExportError("the filter form needs K with A K = L, but A is singular (or "
                              "nearly so); export it with form='predictor'")
        K = np.linalg.solve(sys.A, L)
        return DiscreteFilter(form, model, K, np.zeros((n, n)), des.objective,
                              "K = A^-1 L from the design's predictor gain L" + note,
                              data_rtol=des.data_rtol)
    h = _need_dt(dt)
    zoh = zoh_enclosure(sys, h)
    model = LinearSystem(zoh.system.A, sys.C, dt=h, state_names=sys.state_names,
                         output_names=sys.output_names)
    Psi = sla.expm((sys.A - L @ sys.C) * h)
    K, mismatch = matched_gain(model.A, model.C, Psi, form)
    return DiscreteFilter(form, model, K, zoh.Phi_error, des.objective,
                          "matched to the design's sampled error dynamics e^((A - L C) dt) "
                          "(least squares, balanced coordinates)" + note, match_error=mismatch,
                          continuous=sys, data_rtol=des.data_rtol)


def discrete_filter(source: Any, dt: float | None, form: str,
                    R_discrete: ArrayLike | None = None) -> DiscreteFilter:
    """The discrete-time filter of a design or Kalman filter (module docstring).

    Raises
    ------
    ExportError
        For an unknown ``form``, a source without a verified gain, a missing or wrong
        ``dt``, or a sampled Kalman model without a verified steady-state filter.
    """
    from ..observer.design import ObserverDesign

    if form not in FORMS:
        raise ExportError(f"form must be 'filter' or 'predictor', found {form!r}")
    try:
        if isinstance(source, KalmanFilter):
            return _from_kalman(source, dt, form, R_discrete)
        if isinstance(source, ObserverDesign):
            if R_discrete is not None:
                raise ExportError("R_discrete applies to a continuous-time Kalman filter only")
            return _from_design(source, dt, form)
    except ModelError as exc:
        raise ExportError(str(exc)) from exc
    raise ExportError("export_filter expects an ObserverDesign or a KalmanFilter, found "
                      f"{type(source).__name__}")
