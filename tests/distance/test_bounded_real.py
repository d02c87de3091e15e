"""Tests of obscert.distance.bounded_real: the rigorous bounded-real verification.

Proven radii hold for sampled perturbations, tampered certificates and overclaimed radii are
rejected, bad input raises.
"""

from __future__ import annotations

import numpy as np
import pytest

from obscert.distance.bounded_real import verify_bounded_real
from obscert.distance.gamma_iteration import robust_certificate
from obscert.errors import ModelError
from obscert.testing import planted_system

__all__ = []


def _system(dt, seed=11, n=10):
    rng = np.random.default_rng(seed)
    eigs = [-0.3, -0.6] if dt is None else [0.5, -0.4]
    return planted_system(n, eigs, p=2, spread=1e4, dt=dt, rng=rng).system


def _stable(M, discrete):
    ev = np.linalg.eigvals(M)
    return bool(np.all(np.abs(ev) < 1)) if discrete else bool(np.all(ev.real < 0))


@pytest.mark.parametrize("dt", [None, 0.1])
def test_proven_radius_holds_for_sampled_complex_perturbations(dt):
    sys = _system(dt)
    cert = robust_certificate(sys.A, sys.C, dt=dt)
    assert cert.ok, cert.reason
    chk = cert.check
    assert chk.delta_rel > 0 and chk.delta_rel * chk.norm_upper <= chk.delta_scaled * (1 + 1e-15)
    A, C = np.asarray(cert.pair.A), np.asarray(cert.pair.C)
    L = np.asarray(cert.L)
    n, p = C.shape[1], C.shape[0]
    B = np.hstack([np.eye(n), -L])
    F = A - L @ C
    rng = np.random.default_rng(0)
    for _ in range(40):
        D = rng.standard_normal((n + p, n)) + 1j * rng.standard_normal((n + p, n))
        if rng.random() < 0.5:  # rank one: the worst case of the unstructured radius
            D = np.outer(D[:, 0], D[0].conj())
        D *= chk.delta_scaled / np.linalg.norm(D, 2)
        assert _stable(F + B @ D, dt is not None)


@pytest.mark.parametrize("dt", [None, 0.1])
def test_overclaimed_radius_and_tampered_certificate_are_rejected(dt):
    sys = _system(dt)
    cert = robust_certificate(sys.A, sys.C, dt=dt)
    pair = cert.pair
    kw = dict(state_scale=pair.state_scale, output_scale=pair.output_scale,
              time_scale=pair.time_scale, dt=dt)
    Y, L = np.asarray(cert.Y), np.asarray(cert.L)
    ok = verify_bounded_real(sys.A, sys.C, Y, L, delta=0.5 * cert.check.delta_scaled, **kw)
    assert ok.ok and ok.delta_scaled >= 0.5 * cert.check.delta_scaled
    over = verify_bounded_real(sys.A, sys.C, Y, L, delta=2.0 * cert.check.estimate, **kw)
    assert not over.ok and over.delta_rel == 0.0 and "not proven" in over.reason
    bad = verify_bounded_real(sys.A, sys.C, Y, 0.0 * L, **kw)
    assert not bad.ok and bad.reason
    neg = verify_bounded_real(sys.A, sys.C, -Y, L, **kw)
    assert not neg.ok and "> 0 not proven" in neg.reason


def test_bad_input_raises_with_the_name_of_the_matrix():
    sys = _system(None, n=4)
    Y = np.eye(4)
    Y[0, 1] = 1e-3
    with pytest.raises(ModelError, match="matrix Y must be exactly symmetric"):
        verify_bounded_real(sys.A, sys.C, Y, np.zeros((4, 2)))
    with pytest.raises(ModelError, match="L"):
        verify_bounded_real(sys.A, sys.C, np.eye(4), np.zeros((3, 2)))
    with pytest.raises(ModelError, match="time_scale must be 1"):
        verify_bounded_real(sys.A, sys.C, np.eye(4), np.zeros((4, 2)), dt=0.1, time_scale=2.0)
    with pytest.raises(ModelError, match="delta"):
        verify_bounded_real(sys.A, sys.C, np.eye(4), np.zeros((4, 2)), delta=-1.0)
