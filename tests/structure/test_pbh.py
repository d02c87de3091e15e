"""pbh: sigma_min of [A - lam I; C], stability classification with margins, modes."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from hypothesis import given, settings
from hypothesis import strategies as st

from obscert.structure import pbh as pbh_module
from obscert.structure.observability import pbh_modes
from obscert.structure.pbh import SCHUR_MIN_STATES, Mode, pbh_sigma_min, pbh_smallest, stability_of
from obscert.tolerances import Tolerances

EPS = np.finfo(float).eps


def test_hand_example_known_answers():
    A = np.diag([-1.0, -2.0])
    C = np.array([[1.0, 0.0]])
    s, v = pbh_sigma_min(A, C, -2.0)       # [A + 2I; C] = [[1, 0], [0, 0], [1, 0]]
    assert s == 0.0
    assert abs(abs(v[1]) - 1.0) < 1e-15 and abs(v[0]) < 1e-15
    s, _ = pbh_sigma_min(A, C, -1.0)       # [[0, 0], [0, -1], [1, 0]]: singular values 1, 1
    assert s == pytest.approx(1.0, rel=1e-15)
    s, _ = pbh_sigma_min(A, C, 0.0)        # [[-1, 0], [0, -2], [1, 0]]: sqrt(2), 2
    assert s == pytest.approx(np.sqrt(2.0), rel=1e-15)


@settings(max_examples=50, deadline=None)
@given(n=st.integers(1, 7), p=st.integers(1, 3), seed=st.integers(0, 2**32 - 1),
       re=st.floats(-3, 3), im=st.floats(-3, 3))
def test_sigma_min_matches_an_independent_computation(n, p, seed, re, im):
    rng = np.random.default_rng(seed)
    A, C = rng.standard_normal((n, n)), rng.standard_normal((p, n))
    lam = complex(re, im)
    s, v = pbh_sigma_min(A, C, lam)
    M = np.vstack([A - lam * np.eye(n), C])
    ref = sla.svdvals(M, check_finite=True).min()
    assert s == pytest.approx(ref, rel=1e-10, abs=1e-14 * np.linalg.norm(M, 2))
    # the vector is a unit minimiser: ||M v|| = sigma_min
    assert np.linalg.norm(v) == pytest.approx(1.0, rel=1e-13)
    assert np.linalg.norm(M @ v) == pytest.approx(s, rel=1e-8, abs=1e-13 * np.linalg.norm(M, 2))
    # and through the eigenvalues of M^H M (Hermitian eigensolver)
    ev = np.linalg.eigvalsh(M.conj().T @ M).min()
    assert s**2 == pytest.approx(max(ev, 0.0), abs=1e-12 * np.linalg.norm(M, 2) ** 2)


def test_unobservable_eigenvalue_has_zero_distance_and_kernel_vector():
    rng = np.random.default_rng(4)
    Q = np.linalg.qr(rng.standard_normal((3, 3)))[0]
    A = Q @ np.diag([-1.0, 0.5, 2.0]) @ Q.T
    C = np.array([[1.0, 0.0, 0.0]]) @ Q.T
    C = np.vstack([C, [0.0, 1.0, 0.0] @ Q.T])         # mode 2.0 (third) unmeasured
    s, v = pbh_sigma_min(A, C, 2.0)
    assert s < 1e-14
    assert np.linalg.norm(A @ v - 2.0 * v) < 1e-14 and np.linalg.norm(C @ v) < 1e-14


@pytest.mark.parametrize("lam, margin, expected", [
    (-1.0, 0.1, True), (-0.1, 0.1, None), (-0.10000001, 0.1, True), (0.0, 0.1, None),
    (0.1, 0.1, None), (0.1000001, 0.1, False), (2.0, 0.1, False),
    (-1e-3 + 5j, 1e-4, True), (1e-3 - 5j, 1e-4, False), (5j, 1e-4, None),
    (0.0, 0.0, None), (-1e-300, 0.0, True), (1e-300, 0.0, False),
])
def test_stability_of_continuous(lam, margin, expected):
    assert stability_of(complex(lam), margin, discrete=False) is expected


@pytest.mark.parametrize("lam, margin, expected", [
    (0.5, 0.1, True), (-0.5, 0.1, True), (0.9, 0.1, None), (0.89, 0.1, True),
    (1.0, 0.1, None), (1.05, 0.1, None), (-1.11, 0.1, False), (3.0, 0.1, False),
    (0.6 + 0.8j, 1e-6, None), (0.6 + 0.79j, 1e-6, True), (0.6 + 0.81j, 1e-6, False),
    (1j, 0.0, None), (1.0 + 1e-15, 0.0, False), (1.0 - 1e-15, 0.0, True), (0.0, 0.5, True),
    (-1e-3, 0.0, True),
])
def test_stability_of_discrete(lam, margin, expected):
    assert stability_of(complex(lam), margin, discrete=True) is expected


def test_same_eigenvalue_differs_between_time_domains():
    # Re lam = -0.5 is stable in continuous time; |lam| = 1.5 is unstable in discrete time
    lam = complex(-0.5, np.sqrt(2.0))
    assert stability_of(lam, 1e-8, discrete=False) is True
    assert stability_of(lam, 1e-8, discrete=True) is False


def test_pbh_modes_classification_and_margins():
    A = np.diag([-1.0, -2.0, 0.5])
    C = np.array([[1.0, 0.0, 0.0]])
    modes = pbh_modes(A, C)
    assert len(modes) == 3 and all(isinstance(m, Mode) for m in modes)
    obs = [m for m in modes if m.observable]
    unobs = sorted((m for m in modes if not m.observable), key=lambda m: m.value.real)
    assert [m.value for m in obs] == [pytest.approx(-1.0)]
    assert [m.value.real for m in unobs] == pytest.approx([-2.0, 0.5])
    assert [m.stable for m in unobs] == [True, False]
    assert all(m.sigma_min < 1e-14 for m in unobs) and obs[0].sigma_min > 0.1
    for m in unobs:   # the vector is an eigenvector in ker C, original coordinates
        assert np.linalg.norm(A @ m.vector - m.value * m.vector) < 1e-14
        assert np.linalg.norm(C @ m.vector) < 1e-14
        assert np.linalg.norm(m.vector) == pytest.approx(1.0)
    d = modes[0].to_dict()
    assert set(d) == {"value", "sigma_min", "observable", "structural_observable", "threshold",
                      "stable"}
    assert [m.structural_observable for m in modes] == [m.observable for m in modes]
    assert not any(m.pbh_conflict for m in modes)
    # discrete: the same spectrum read against the unit circle
    dm = {round(m.value.real, 12): m.stable for m in pbh_modes(A, C, dt=1.0)}
    assert dm == {-1.0: None, -2.0: False, 0.5: True}
    # a wide margin makes the boundary band swallow 0.5 in discrete time
    wide = {round(m.value.real, 12): m.stable
            for m in pbh_modes(A, C, dt=1.0, tol=Tolerances(stability_atol=0.6))}
    assert wide[0.5] is None


def _system_with_an_unobservable_mode(n: int, p: int, seed: int):
    """A random (A, C) with the eigenvalue -0.5 unobservable (planted by a similarity)."""
    rng = np.random.default_rng(seed)
    A0 = rng.standard_normal((n, n)) / np.sqrt(n)
    A0[:, 0] = 0.0
    A0[0, 0] = -0.5                         # e_1 an eigenvector of A0 ...
    C0 = rng.standard_normal((p, n))
    C0[:, 0] = 0.0                          # ... in ker C0
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    return Q @ A0 @ Q.T, C0 @ Q.T


def test_schur_route_agrees_with_one_svd_per_eigenvalue():
    n, p = SCHUR_MIN_STATES + 10, 3
    A, C = _system_with_an_unobservable_mode(n, p, 7)
    eig = np.linalg.eigvals(A)
    lams = [complex(z) for z in eig[:: n // 12]] + [-0.5 + 0j, 0.3 + 1.0j]
    fast = pbh_smallest(A, C, lams)
    scale = float(np.linalg.norm(np.vstack([A, C]), 2))
    for lam, (s, v) in zip(lams, fast):
        s_ref, v_ref = pbh_sigma_min(A, C, lam)
        assert abs(s - s_ref) <= 1e-12 * scale
        assert np.linalg.norm(v) == pytest.approx(1.0, abs=1e-12)
        M = np.vstack([A - lam * np.eye(n), C])
        # v is a minimising vector: its residual is the smallest singular value
        assert np.linalg.norm(M @ v) <= s_ref + 1e-12 * scale
    # the planted unobservable mode is found at rounding level
    assert fast[-2][0] <= 1e-13 * scale


def test_below_the_threshold_and_on_failure_the_svd_is_used(monkeypatch):
    rng = np.random.default_rng(3)
    A, C = rng.standard_normal((6, 6)), rng.standard_normal((2, 6))
    lams = [0.1 + 0.2j, -1.0 + 0j]
    for (s, v), lam in zip(pbh_smallest(A, C, lams), lams):
        s_ref, v_ref = pbh_sigma_min(A, C, lam)
        assert s == s_ref and np.array_equal(v, v_ref)
    # above it, a factor with a zero diagonal (no output, an exact eigenvalue) takes the SVD
    monkeypatch.setattr(pbh_module, "SCHUR_MIN_STATES", 4)
    D = np.diag([-1.0, -2.0, -3.0, -4.0, -5.0])
    none = np.zeros((0, 5))
    (s, v), (s_half, v_half) = pbh_smallest(D, none, [-2.0 + 0j, 0.5 + 0j])
    s_ref, v_ref = pbh_sigma_min(D, none, -2.0 + 0j)
    assert s == s_ref == 0.0 and np.array_equal(v, v_ref)
    # a nonsingular factor stays on the Schur route: sigma_min(D - 0.5 I) = 1.5 at e_1
    assert s_half == pytest.approx(1.5, rel=1e-14)
    assert abs(abs(v_half[0]) - 1.0) <= 1e-12


def test_an_eigenvalue_whose_iteration_does_not_converge_takes_the_svd(monkeypatch):
    n = SCHUR_MIN_STATES + 2
    A, C = _system_with_an_unobservable_mode(n, 2, 9)
    lam = complex(np.linalg.eigvals(A)[3])
    monkeypatch.setattr(pbh_module, "ARNOLDI_RESTARTS", 1)
    monkeypatch.setattr(pbh_module, "ARNOLDI_RTOL", 1e-300)
    calls: list[complex] = []
    real = pbh_module.pbh_sigma_min

    def counting(A_, C_, z):
        calls.append(z)
        return real(A_, C_, z)

    monkeypatch.setattr(pbh_module, "pbh_sigma_min", counting)
    (s, v), = pbh_smallest(A, C, [lam])
    assert calls == [lam]
    s_ref, v_ref = real(A, C, lam)
    assert s == s_ref and np.array_equal(v, v_ref)
