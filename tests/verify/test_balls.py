"""Arb ball enclosure of the certificate residual against the hand-proven a-priori bound.

Both enclosures must contain the exact residual (checked in exact rational arithmetic on
FLINT), hence each other's midpoints within the sum of the radii; the ball radius is the
rounding actually committed and must be the tighter one on these certificates.
"""

from __future__ import annotations

import numpy as np
import pytest
from flint import fmpq, fmpq_mat

import obscert as oc
from obscert.testing.planted import planted_system
from obscert.verify.balls import residual_enclosure_arb
from obscert.verify.inputs import certificate_data
from obscert.verify.residual import continuous_residual, discrete_residual


def _exact_residual(a, c, p, l_, rate, discrete) -> fmpq_mat:
    def q(x):
        x = np.atleast_2d(np.asarray(x, dtype=float))
        return fmpq_mat([[fmpq(*float(v).as_integer_ratio()) for v in r] for r in x])
    A, C, P, L = q(a), q(c), q(p), q(l_)
    r = fmpq(*float(rate).as_integer_ratio())
    K = A - L * C
    if discrete:
        return P * (r * r) - K.transpose() * P * K
    PK = P * K
    return -(PK + PK.transpose() + P * (2 * r))


def _encloses(F: np.ndarray, E: np.ndarray, R: fmpq_mat) -> bool:
    n = F.shape[0]
    return all(abs(fmpq(*float(F[i, j]).as_integer_ratio()) - R[i, j])
               <= fmpq(*float(E[i, j]).as_integer_ratio()) for i in range(n) for j in range(n))


@pytest.mark.parametrize("n, dt, seed", [(6, None, 1), (12, None, 2), (8, 0.1, 3), (16, 0.1, 4)])
def test_both_enclosures_contain_the_exact_residual_and_agree(n, dt, seed) -> None:
    rng = np.random.default_rng(seed)
    eigs = -rng.uniform(0.5, 2.0, n // 4) if dt is None else rng.uniform(-0.8, 0.8, n // 4)
    sys = planted_system(n, eigs, p=max(1, n // 3), spread=100.0, dt=dt, rng=rng).system
    cert = oc.certify_detectability(sys)
    assert cert.verdict.value == "detectable"
    a, c, p, l_ = certificate_data(sys.A, sys.C, cert.P, cert.L)
    rate, discrete = cert.decay_rate, dt is not None
    F, E = (discrete_residual if discrete else continuous_residual)(a, c, p, l_, rate)
    Fb, Eb = residual_enclosure_arb(a, c, p, l_, rate, discrete)
    R = _exact_residual(a, c, p, l_, rate, discrete)
    assert _encloses(F, E, R) and _encloses(Fb, Eb, R)
    # each against the other: the two boxes overlap entrywise
    assert np.all(np.abs(F - Fb) <= E + Eb)
    assert np.array_equal(Fb, Fb.T) and np.all(Eb >= 0)
    # the ball radius is the tighter bound (the a-priori one is a worst case)
    assert np.median(E / Eb) > 2.0


def test_ball_enclosure_is_exact_where_every_operation_is() -> None:
    # integer data: every ball operation is exact, so the radius is only the 2**-1000 floor
    A = np.array([[-2.0, 1.0], [0.0, -3.0]])
    C = np.array([[1.0, 0.0]])
    P, L = np.eye(2), np.array([[1.0], [0.0]])
    Fb, Eb = residual_enclosure_arb(A, C, P, L, 0.5, False)
    R = _exact_residual(A, C, P, L, 0.5, False)
    assert all(fmpq(*float(Fb[i, j]).as_integer_ratio()) == R[i, j] for i in range(2) for j in range(2))
    assert np.all(Eb < 1e-290)
    F, E = continuous_residual(A, C, P, L, 0.5)
    assert np.all(E > 1e-17)                     # the a-priori bound does not know this


def test_split_bounds_every_point_of_each_ball_by_the_entry_formula() -> None:
    """``_split`` gives, entry by entry, the nearest float ``f`` of the midpoint and one ulp
    above the nearest float of ``(b - f).abs_upper()``; each ball lies in ``[F - E, F + E]``."""
    from flint import arb, arb_mat, ctx

    from obscert.verify.balls import _split

    rng = np.random.default_rng(7)
    old = ctx.prec
    ctx.prec = 53
    try:
        a = arb_mat(6, 5, rng.standard_normal(30).tolist())
        b = arb_mat(5, 4, (rng.standard_normal(20) * 1e-3).tolist())
        balls = a * b + arb_mat(6, 4, [arb(1.0 / 3.0, 1e-9)] * 24)   # radii from rounding + 1e-9
    finally:
        ctx.prec = old
    F, E = _split(balls)
    assert F.shape == E.shape == (6, 4)
    for k, ball in enumerate(balls.entries()):
        f = float(ball.mid())
        assert F.flat[k] == f
        assert E.flat[k] == np.nextafter(float((ball - f).abs_upper()), np.inf)
        assert E.flat[k] > 0
        lo, hi = arb(F.flat[k]) - arb(E.flat[k]), arb(F.flat[k]) + arb(E.flat[k])
        assert bool(ball.lower() >= lo.lower()) and bool(ball.upper() <= hi.upper())
