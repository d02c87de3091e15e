"""Ball-arithmetic (Arb) counterparts of the hand-proven rounding bounds.

The residual enclosure of :mod:`obscert.verify.lyapunov` has an Arb version here, computed with
FLINT's ball arithmetic (F. Johansson, "Arb: efficient arbitrary-precision midpoint-radius
interval arithmetic", IEEE Trans. Comput. 66 (2017) 1281-1292) at 53-bit precision on the
binary64 data taken exactly:

* :func:`residual_enclosure_arb`: ``(F, E)`` with ``|R - F| <= E`` entrywise for the
  Lyapunov/Stein residual ``R`` of :mod:`obscert.verify.residual`.  ``F`` is the nearest
  binary64 matrix to the ball midpoints and ``E`` a float upper bound of the ball radius
  plus the distance ``|midpoint - F|``.  The bound is proven by Arb's own error analysis
  (every ball operation encloses the exact result, whatever the processor's floating-point
  environment); the hand bound of :func:`~obscert.verify.residual.continuous_residual` is
  proven by the a-priori analysis of Higham's model (``gamma_n |P||K|``-type terms) and
  assumes IEEE binary64 with rounding to nearest and non-Strassen BLAS.  The Arb radius is
  the rounding actually accumulated, entry by entry; the a-priori bound is a worst case
  over summation orders.  On the benchmark certificates (16-state model, planted n = 32
  and 100) the Arb bound was 10 to 90 times smaller (median entry) and 10 to 20 times
  slower to compute than the BLAS-based hand bound.

Positive definiteness was compared the same way (a preconditioned congruence in ball
arithmetic with Gershgorin discs, against Rump's shifted Cholesky test of
:mod:`obscert.verify.definiteness`): the hand-proven test gave the tighter lower bound of
``lambda_min`` (within ``1e-6`` relative of the eigenvalue estimate on the benchmark
certificates, where the ball version lost up to two orders of magnitude on ill-scaled
data and failed on the n = 100 residual) and ran 3-50 times faster, so only the
hand-proven test is kept for that check.

For the residual both are kept: the hand-proven enclosure is the default (faster), and
:func:`obscert.verify.lyapunov.verify_lyapunov` falls back to the Arb enclosure when the
hand-proven one does not prove ``R > 0``; the tests check each enclosure against the other
and both against the exact residual.
"""

from __future__ import annotations

import numpy as np
from flint import arb, arb_mat, ctx
from numpy.typing import NDArray

from .floating import up

__all__ = ["residual_enclosure_arb"]

Array = NDArray[np.float64]

_PREC = 53


def _ball(a: Array) -> arb_mat:
    """Exact ball matrix of binary64 data (radius zero)."""
    a = np.atleast_2d(np.asarray(a, dtype=float))
    return arb_mat(a.shape[0], a.shape[1], a.ravel().tolist())


def _split(balls: arb_mat) -> tuple[Array, Array]:
    """``(F, E)``: nearest floats to the midpoints and ``E >= |x - F|`` for every x in the ball."""
    m, n = balls.nrows(), balls.ncols()
    entries = balls.entries()
    mids = [float(b.mid()) for b in entries]
    # ``|x - f| <= (b - f).abs_upper()`` for every x in the ball; its nearest float one ulp
    # up is a float above it (whether the conversion rounds to nearest or truncates)
    dist = np.array([float((b - f).abs_upper()) for b, f in zip(entries, mids)], dtype=float)
    F = np.array(mids, dtype=float).reshape(m, n)
    E = np.asarray(up(dist), dtype=float).reshape(m, n)
    return F, E


def residual_enclosure_arb(A: Array, C: Array, P: Array, L: Array, rate: float,
                           discrete: bool) -> tuple[Array, Array]:
    """``(F, E)`` with ``|R - F| <= E``, ``R`` the residual of the certificate (Arb balls).

    ``R = -[(A - L C)'P + P(A - L C) + 2 a P]`` (continuous, ``rate = a``) or ``rho^2 P -
    (A - L C)' P (A - L C)`` (discrete, ``rate = rho``), evaluated in 53-bit ball
    arithmetic on the exact binary64 inputs; ``F`` is exactly symmetric when ``P`` is.
    """
    old = ctx.prec
    ctx.prec = _PREC
    try:
        a, c, p, l_ = _ball(A), _ball(C), _ball(P), _ball(L)
        k = a - l_ * c
        r = arb(float(rate))
        if discrete:
            res = p * (r * r) - k.transpose() * p * k
        else:
            pk = p * k
            res = -(pk + pk.transpose() + p * (2 * r))
    finally:
        ctx.prec = old
    F, E = _split(res)
    asym = F != F.T
    Fs = 0.5 * (F + F.T)              # exact where F is already symmetric (2 F, halved)
    # where it is not, the sum rounds once (u |2 Fs|); 2**-1000 covers underflow
    extra = np.where(asym, np.abs(Fs) * 2.0**-52, 0.0) + 2.0**-1000
    return Fs, np.asarray(up(np.maximum(E, E.T) + extra), dtype=float)
