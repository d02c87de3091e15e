"""Exact discretisation of a continuous-time model and its process noise.

Zero-order hold over a sample time ``dt``: with the input held constant,

    Ad = e^{A dt},   Bd = int_0^dt e^{A s} ds B,
    exp([[A, B], [0, 0]] dt) = [[Ad, Bd], [0, I]]

(one matrix exponential; C, D and the names carry over).  White process noise ``w`` with
spectral density ``Q`` entering through ``G`` accumulates over one step to a discrete noise
of covariance

    Qd = int_0^dt e^{A s} G Q G' e^{A' s} ds,

computed by Van Loan's method (C.F. Van Loan, "Computing integrals involving the matrix
exponential", IEEE TAC 23(3), 1978, Theorem 1): with ``W = G Q G'``,

    exp([[-A, W], [0, A']] dt) = [[F11, F12], [0, F22]],   F22 = Ad',   Qd = F22' F12.

The discrete noise enters every state directly, so the discrete Kalman filter of the result
uses ``G = I`` (n x n) and ``Qd``.  A continuous measurement spectral density ``R`` becomes
about ``R / dt`` for samples averaged over ``dt``; that choice is the user's.

This module also holds the validation of noise descriptions (:func:`noise_input_matrix`,
:func:`as_covariance`) that :mod:`obscert.filters.riccati` shares.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla
from numpy.typing import ArrayLike, NDArray

from ..arrays import frozen
from ..entry import entry_point
from ..errors import ModelError
from ..system import LinearSystem, as_real_matrix

__all__ = ["COVARIANCE_RTOL", "discretize", "noise_input_matrix", "as_covariance"]

COVARIANCE_RTOL = 1e-10
"""Given covariances: asymmetry ``max|M - M'| <= rtol max|M|``; an eigenvalue below
``-rtol max|eig|`` makes a covariance indefinite, one at or below ``rtol max|eig|`` makes
a covariance that must be definite singular."""


def rel_asymmetry(M: NDArray[np.float64]) -> float:
    """``max|M - M'| / max|M|`` (0 for a zero matrix)."""
    scale = float(np.max(np.abs(M))) if M.size else 0.0
    return 0.0 if scale == 0.0 else float(np.max(np.abs(M - M.T))) / scale


def noise_input_matrix(sys: LinearSystem, G: ArrayLike | None,
                       Q: ArrayLike | None = None) -> NDArray[np.float64]:
    """Process-noise input matrix ``G``: the one default of every noise model.

    :func:`obscert.kalman_filter`, :func:`obscert.discretize` and the ``"h2"`` and
    ``"hinf"`` objectives of :func:`obscert.synthesize_observer` all take ``G`` from here,
    so that the same call means the same noise model everywhere.

    Parameters
    ----------
    sys : LinearSystem
    G : array_like, shape (n, g), or None
        Given: checked to have ``n`` rows and returned.
    Q : array_like or None
        The covariance (spectral density) of the noise ``w`` in ``G w``; only its shape is
        used here, to choose the default.

    Returns
    -------
    ndarray, shape (n, g)
        ``G`` if given; else ``sys.B`` when ``Q`` is ``m x m`` (noise on the ``m`` inputs),
        the identity when ``Q`` is ``n x n`` (noise on every state); without ``Q`` (the
        ``"hinf"`` disturbance input) ``sys.B``, or the identity when the system has no
        inputs.  ``sys.B`` wins when ``m == n``.

    Raises
    ------
    ModelError
        ``G`` without ``n`` rows, or (``G`` omitted) a ``Q`` that is neither ``m x m`` nor
        ``n x n``; the message names ``Q``'s shape and the two that would do.
    """
    if G is not None:
        return as_real_matrix("G", G, (sys.n, None))
    n, m = sys.n, sys.m
    if Q is None:
        return np.array(sys.B) if m > 0 else np.eye(n)
    shape = as_real_matrix("Q", Q, (None, None), allow_empty=True).shape
    if m > 0 and shape == (m, m):
        return np.array(sys.B)
    if shape == (n, n):
        return np.eye(n)
    g = shape[0] if len(set(shape)) == 1 else "g"
    need = f"a {shape[0]} x {shape[1]} Q needs the noise input matrix G ({n} x {g})"
    if m > 0:
        raise ModelError(f"matrix Q must have shape ({m}, {m}) or ({n}, {n}), found {shape}: "
                         f"without G, a {m} x {m} Q is noise on the inputs (G = B) and a "
                         f"{n} x {n} Q noise on every state (G = I); {need}")
    raise ModelError(f"matrix Q must have shape ({n}, {n}), found {shape}: the system has no B, "
                     f"so without G the noise enters every state (G = I); {need}")


def as_covariance(name: str, value: ArrayLike, size: int, *, definite: bool = False,
                  what: str = "covariance") -> NDArray[np.float64]:
    """Validate a ``size x size`` covariance and return its symmetrised copy.

    Raises
    ------
    ModelError
        Naming ``name``, unless the matrix has the right shape, is symmetric up to
        :data:`COVARIANCE_RTOL` and is positive semidefinite (``definite=False``) or
        positive definite (``definite=True``), both relative to its largest eigenvalue.
    """
    M = as_real_matrix(name, value, (size, size))
    asym = rel_asymmetry(M)
    if asym > COVARIANCE_RTOL:
        raise ModelError(f"matrix {name} ({what}) must be symmetric; found relative asymmetry "
                         f"max|{name} - {name}'| / max|{name}| = {asym:.3g}")
    M = 0.5 * (M + M.T)
    eig = np.linalg.eigvalsh(M)
    top = float(np.max(np.abs(eig)))
    if definite and not eig[0] > COVARIANCE_RTOL * top:
        raise ModelError(f"matrix {name} ({what}) must be positive definite; its smallest "
                         f"eigenvalue is {eig[0]:.6g} (largest {eig[-1]:.6g}): singular or "
                         "indefinite")
    if not definite and eig[0] < -COVARIANCE_RTOL * top:
        raise ModelError(f"matrix {name} ({what}) must be positive semidefinite; found "
                         f"eigenvalue {eig[0]:.6g} (largest {eig[-1]:.6g})")
    return M


def _check_step(dt: object) -> float:
    if isinstance(dt, bool) or not isinstance(dt, (int, float, np.integer, np.floating)):
        raise ModelError(f"dt must be a finite positive number, found {dt!r}")
    value = float(dt)
    if not (math.isfinite(value) and value > 0.0):
        raise ModelError(f"dt must be a finite positive number, found {dt!r}")
    return value


@entry_point()
def discretize(sys: LinearSystem, dt: float, Q: ArrayLike | None = None, *,
               G: ArrayLike | None = None) -> tuple[LinearSystem, NDArray[np.float64] | None]:
    """Zero-order-hold discretisation and, optionally, the discrete process noise.

    Parameters
    ----------
    sys : LinearSystem
        A continuous-time system.
    dt : float
        Sample time, finite and positive.
    Q : array_like, shape (g, g), optional
        Spectral density of the continuous white process noise (``Q >= 0``).
    G : array_like, shape (n, g), optional
        Noise input matrix; default (:func:`noise_input_matrix`) ``sys.B`` when ``Q`` is
        ``m x m``, the identity when ``Q`` is ``n x n``.

    Returns
    -------
    sys_d : LinearSystem
        ``(Ad, Bd, C, D)`` with sample time ``dt`` and the names of ``sys``.
    Qd : ndarray, shape (n, n), or None
        Read-only ``int_0^dt e^{A s} G Q G' e^{A' s} ds`` (Van Loan); ``None`` without ``Q``.

    Raises
    ------
    ModelError
        For a discrete-time input, a non-positive or non-finite ``dt``, a malformed ``G``
        or a ``Q`` that is not a symmetric positive semidefinite ``g x g`` matrix.

    Notes
    -----
    Both exponentials are evaluated by :func:`scipy.linalg.expm` (scaling and squaring
    with Pade approximation); the Van Loan block contains ``e^{-A dt}``, so its accuracy
    degrades when ``||A|| dt`` is large (many e-foldings per step).
    """
    if not isinstance(sys, LinearSystem):
        raise ModelError(f"discretize expects a LinearSystem, found {type(sys).__name__}")
    if sys.discrete:
        raise ModelError(f"discretize expects a continuous-time system, found one with "
                         f"dt={sys.dt:g}")
    h = _check_step(dt)
    n, m = sys.n, sys.m
    Qd = None
    if Q is not None:
        G_ = noise_input_matrix(sys, G, Q)
        g = G_.shape[1]
        Q_ = as_covariance("Q", Q, g, what=f"process noise spectral density, {g} x {g} for G "
                           f"with {g} columns")
        W = G_ @ Q_ @ G_.T
        V = np.zeros((2 * n, 2 * n))
        V[:n, :n], V[:n, n:], V[n:, n:] = -sys.A, 0.5 * (W + W.T), sys.A.T
        F = sla.expm(V * h)
        Qd_raw = F[n:, n:].T @ F[:n, n:]
        Qd = frozen(0.5 * (Qd_raw + Qd_raw.T))
    elif G is not None:
        raise ModelError("discretize: G was given without Q; pass the noise spectral density Q")
    Z = np.zeros((n + m, n + m))
    Z[:n, :n], Z[:n, n:] = sys.A, sys.B
    E = sla.expm(Z * h)
    sys_d = LinearSystem(
        E[:n, :n], sys.C, B=E[:n, n:] if m else None, D=sys.D if m else None, dt=h,
        state_names=sys.state_names, output_names=sys.output_names,
        input_names=sys.input_names if m else None,
    )
    return sys_d, Qd
