"""Tests of obscert.observer.gamma_certificate: a proven level of the error system's norm."""

from __future__ import annotations

import numpy as np
import pytest

from obscert.filters.h2_norm import error_system
from obscert.filters.hinf import hinf_norm
from obscert.observer import synthesize_observer
from obscert.observer.gamma_certificate import gamma_certificate, verify_gamma_certificate
from obscert.testing.planted import planted_system


def _data(dt):
    eigs = [-0.5] if dt is None else [0.5]
    sys = planted_system(6, eigs, p=2, spread=10.0, dt=dt, rng=np.random.default_rng(7)).system
    kal = synthesize_observer(sys, "h2", Q=np.eye(6), R=np.eye(2))
    Bw = np.hstack([np.eye(6), np.zeros((6, 2))])
    Dw = np.hstack([np.zeros((2, 6)), np.eye(2)])
    return sys, np.asarray(kal.L), Bw, Dw, np.eye(6)


@pytest.mark.parametrize("dt", [None, 0.1])
def test_level_just_above_the_norm_is_proven_and_below_it_is_not(dt):
    sys, L, Bw, Dw, E = _data(dt)
    got = gamma_certificate(sys.A, sys.C, L, Bw, Dw, E, discrete=sys.discrete)
    h = hinf_norm(*error_system(sys.A, sys.C, L, Bw, Dw, E), 1.0 if dt else None).value
    assert got.gamma is not None and got.reason == ""
    assert h < got.gamma <= h * (1 + 2.0**-10)
    ok, why = verify_gamma_certificate(sys.A, sys.C, L, Bw, Dw, E, got.P, got.gamma,
                                       discrete=sys.discrete)
    assert ok and why == ""
    # below the norm no matrix can prove the level
    ok, why = verify_gamma_certificate(sys.A, sys.C, L, Bw, Dw, E, got.P, 0.9 * h,
                                       discrete=sys.discrete)
    assert not ok and "not proven" in why


def test_unstable_error_dynamics_have_no_level():
    sys, L, Bw, Dw, E = _data(None)
    got = gamma_certificate(sys.A, sys.C, np.zeros_like(L) - L, Bw, Dw, E, discrete=False)
    assert got.gamma is None and got.P is None


@pytest.mark.slow
def test_continuous_hinf_design_with_a_large_gain_proves_its_level():
    # the LMI's gain is large (||L|| ~ 1e5): the Hamiltonian test could not confirm any
    # level near the norm; the certificate gamma P of the LMI proves one
    rng = np.random.default_rng(100)
    eigs = -rng.uniform(0.5, 2, size=3)
    sys = planted_system(12, eigs, p=4, spread=1e3, rng=rng).system
    des = synthesize_observer(sys, "hinf")
    assert des.designed and des.verify()
    nz = des.noise
    h = hinf_norm(*error_system(sys.A, sys.C, des.L, nz["B_w"], nz["D_w"], nz["E"])).value
    assert h < des.bound <= 1.01 * h


@pytest.mark.parametrize(("bad", "name"), [("A", "A"), ("L", "L"), ("D_w", "D_w")])
def test_gamma_residual_validates_the_error_system_like_the_norms(bad, name) -> None:
    """The level's residual takes its data through the error system's own validation: a
    non-square A (accepted before), a gain or feedthrough of the wrong shape is refused,
    naming the matrix."""
    from obscert.errors import ModelError
    from obscert.observer.gamma_certificate import gamma_residual

    data = {"A": np.eye(3), "C": np.ones((1, 3)), "L": np.ones((3, 1)), "B_w": np.eye(3),
            "D_w": np.zeros((1, 3)), "E": np.eye(3)}
    data[bad] = {"A": np.ones((3, 4)), "L": np.ones((3, 2)), "D_w": np.zeros((2, 3))}[bad]
    with pytest.raises(ModelError, match=name):
        gamma_residual(**data, P=np.eye(3), gamma=2.0, discrete=False)
    with pytest.raises(ModelError, match=name):
        error_system(data["A"], data["C"], data["L"], data["B_w"], data["D_w"], data["E"])
