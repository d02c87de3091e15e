"""Tests of obscert.filters.hinf: the solver-free H-infinity norm, sweep and level test.

References: python-control 0.10 (``control.norm``, its own Hamiltonian bisection) on
random stable systems; textbook closed forms: ``1 / (s + a)`` has H-infinity norm ``1 / a``
at ``w = 0``; the second-order system ``w0^2 / (s^2 + 2 z w0 s + w0^2)`` peaks at
``1 / (2 z sqrt(1 - z^2))`` at ``w0 sqrt(1 - 2 z^2)`` for ``z < 1/sqrt(2)`` (K. Ogata,
"Modern Control Engineering", 5th ed., sec. 7-2).
"""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.filters.hinf import hinf_lower_bound_sweep, hinf_norm, verify_gamma


def stable_ct(rng, n, m, p, feedthrough=True):
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(0.05, 1.0)) * np.eye(n)
    B, C = rng.standard_normal((n, m)), rng.standard_normal((p, n))
    D = rng.standard_normal((p, m)) if feedthrough else np.zeros((p, m))
    return A, B, C, D


def stable_dt(rng, n, m, p):
    A = rng.standard_normal((n, n))
    A *= rng.uniform(0.3, 0.97) / np.max(np.abs(np.linalg.eigvals(A)))
    return A, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m))


def control_hinf(A, B, C, D, dt=None):
    sys = control.ss(A, B, C, D) if dt is None else control.ss(A, B, C, D, dt)
    return float(control.norm(sys, "inf", tol=1e-10, print_warning=False, method="scipy"))


@pytest.mark.parametrize("seed", range(12))
def test_hinf_matches_python_control_ct(seed):
    rng = np.random.default_rng(seed)
    n, m = int(rng.integers(2, 11)), int(rng.integers(1, 4))
    A, B, C, D = stable_ct(rng, n, m, m, feedthrough=bool(seed % 2))  # control needs p = m
    h = hinf_norm(A, B, C, D)
    ref = control_hinf(A, B, C, D)
    assert h.stable and h.lower <= h.upper <= h.lower * (1 + 3e-10)
    # python-control's bisection stops within its tolerance of the peak: 1e-6 relative
    assert abs(h.value - ref) <= 1e-6 * ref
    sweep = hinf_lower_bound_sweep(A, B, C, D)
    assert sweep.value <= h.value * (1 + 1e-12)
    assert verify_gamma(A, B, C, D, h.value * (1 + 1e-6))
    assert not verify_gamma(A, B, C, D, h.value * (1 - 1e-3))


@pytest.mark.parametrize("seed", range(6))
def test_hinf_matches_python_control_dt(seed):
    rng = np.random.default_rng(100 + seed)
    n = int(rng.integers(2, 9))
    A, B, C, D = stable_dt(rng, n, 2, 2)
    h = hinf_norm(A, B, C, D, dt=0.1)
    ref = control_hinf(A, B, C, D, 0.1)
    assert abs(h.value - ref) <= 1e-6 * ref
    sweep = hinf_lower_bound_sweep(A, B, C, D, dt=0.1)
    assert sweep.value <= h.value * (1 + 1e-12)
    assert sweep.value >= h.value * (1 - 1e-3)       # a fine grid comes close to the peak
    assert 0.0 <= h.frequency <= math.pi / 0.1
    assert verify_gamma(A, B, C, D, h.value * (1 + 1e-6), dt=0.1)
    assert not verify_gamma(A, B, C, D, h.value * (1 - 1e-3), dt=0.1)


def test_hinf_first_order_known_answer():
    a = 0.3
    h = hinf_norm([[-a]], [[1.0]], [[1.0]])
    assert h.value == pytest.approx(1 / a, rel=1e-9)
    assert h.frequency == 0.0


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.5])
def test_hinf_resonance_known_answer(zeta):
    w0 = 7.0
    A = np.array([[0.0, 1.0], [-w0**2, -2 * zeta * w0]])
    B, C = np.array([[0.0], [w0**2]]), np.array([[1.0, 0.0]])
    h = hinf_norm(A, B, C)
    peak = 1 / (2 * zeta * math.sqrt(1 - zeta**2))
    assert h.value == pytest.approx(peak, rel=1e-9)
    assert h.frequency == pytest.approx(w0 * math.sqrt(1 - 2 * zeta**2), rel=1e-3)
    assert verify_gamma(A, B, C, None, peak * (1 + 1e-6))
    assert not verify_gamma(A, B, C, None, peak * (1 - 1e-3))


def test_hinf_peak_at_infinite_frequency():
    # G(s) = 2 - 1/(s + 1): |G(jw)| increases from 1 (w = 0) to 2 (w -> inf)
    h = hinf_norm([[-1.0]], [[1.0]], [[-1.0]], [[2.0]])
    assert h.value == pytest.approx(2.0, rel=1e-9)
    assert h.frequency == math.inf
    assert not verify_gamma([[-1.0]], [[1.0]], [[-1.0]], [[2.0]], 2.0)   # sigma(D) = gamma


def test_hinf_is_invariant_under_ill_scaling():
    rng = np.random.default_rng(7)
    A, B, C, D = stable_ct(rng, 6, 2, 2)
    s = 10.0 ** rng.uniform(-4, 4, 6)
    h1 = hinf_norm(A, B, C, D)
    h2 = hinf_norm(A * s[None, :] / s[:, None], B / s[:, None], C * s[None, :], D)
    assert h2.value == pytest.approx(h1.value, rel=1e-8)


def test_unstable_system_has_infinite_norm():
    A = np.array([[0.1, 1.0], [0.0, -1.0]])
    B, C = np.ones((2, 1)), np.ones((1, 2))
    h = hinf_norm(A, B, C)
    assert not h.stable and h.value == math.inf
    assert not verify_gamma(A, B, C, None, 1e6)
    assert not verify_gamma(np.diag([0.5, 1.2]), B, C, None, 1e6, dt=1.0)


def test_zero_system_and_sweep_frequencies():
    h = hinf_norm([[-1.0]], [[0.0]], [[1.0]])
    assert h.value == 0.0
    sweep = hinf_lower_bound_sweep([[-1.0]], [[1.0]], [[1.0]], frequencies=[0.0, 1.0, 10.0])
    assert sweep.value == pytest.approx(1.0) and sweep.frequency == 0.0 and sweep.points == 3


@pytest.mark.parametrize("bad", [
    dict(A=np.ones((2, 3))),
    dict(B=np.ones((3, 1))),
    dict(C=np.ones((1, 3))),
    dict(D=np.ones((2, 2))),
    dict(dt=-0.1),
    dict(dt=True),
])
def test_hinf_rejects_bad_input(bad):
    args = dict(A=-np.eye(2), B=np.ones((2, 1)), C=np.ones((1, 2)), D=np.zeros((1, 1)), dt=None)
    args.update(bad)
    with pytest.raises(ModelError):
        hinf_norm(args["A"], args["B"], args["C"], args["D"], args["dt"])


@pytest.mark.parametrize("gamma", [0.0, -1.0, math.inf, math.nan, True])
def test_verify_gamma_rejects_bad_level(gamma):
    with pytest.raises(ModelError, match="gamma"):
        verify_gamma(-np.eye(2), np.ones((2, 1)), np.ones((1, 2)), None, gamma)


def _lightly_damped_system(n: int, seed: int):
    """A stable random system with one pair of poles close to the axis among many."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    blocks = np.zeros((n, n))
    for k in range(0, n - 1, 2):
        sigma = -0.01 if k == 2 * (n // 4) else -rng.uniform(0.5, 3.0)
        omega = rng.uniform(0.1, 20.0)
        blocks[k:k + 2, k:k + 2] = [[sigma, omega], [-omega, sigma]]
    if n % 2:
        blocks[-1, -1] = -1.0
    A = Q @ blocks @ Q.T
    return A, rng.standard_normal((n, 3)), rng.standard_normal((2, n))


def test_large_systems_start_from_the_lightly_damped_poles_and_find_the_same_norm(monkeypatch):
    import obscert.filters.hinf as hinf

    n = hinf.START_MIN_STATES + 6
    A, B, C = _lightly_damped_system(n, 4)
    poles = np.linalg.eigvals(A)
    start = hinf.start_frequencies(poles)
    assert start.size <= hinf.START_FREQUENCIES and start[0] == 0.0
    light = poles[np.argmin(np.abs(poles.real) / np.abs(poles))]
    assert np.any(start == abs(light.imag))
    capped = hinf_norm(A, B, C)
    with monkeypatch.context() as m:
        m.setattr(hinf, "START_MIN_STATES", 10**6)   # every pole's frequencies
        assert hinf.start_frequencies(poles).size > 2 * hinf.START_FREQUENCIES
        full = hinf_norm(A, B, C)
    assert capped.lower <= full.upper and full.lower <= capped.upper
    # an independent dense sweep never exceeds the norm
    sweep = hinf_lower_bound_sweep(A, B, C, points=400)
    assert sweep.value <= capped.upper


def test_start_frequencies_below_the_threshold_are_those_of_every_pole():
    import obscert.filters.hinf as hinf

    poles = np.array([-1.0 + 2.0j, -1.0 - 2.0j, -3.0 + 0j])
    assert np.array_equal(hinf.start_frequencies(poles),
                          np.unique([0.0, abs(poles[0]), 2.0, 3.0]))


def test_crossings_are_evaluated_in_rounds_nearest_the_axis_first(monkeypatch):
    import obscert.filters.hinf as hinf

    rng = np.random.default_rng(8)
    n = 10
    a = -np.eye(n) + 0.3 * rng.standard_normal((n, n))
    b, c, d = rng.standard_normal((n, 2)), rng.standard_normal((2, n)), np.zeros((2, 2))
    cand = np.linspace(0.1, 8.0, 40)
    closeness = rng.uniform(0.0, 1e-7, cand.size)
    mids = np.concatenate([cand, 0.5 * (cand[:-1] + cand[1:])])
    every = hinf._sigma_max(a, b, c, d, mids)
    calls: list[int] = []
    real = hinf._sigma_max

    def counting(a_, b_, c_, d_, w):
        calls.append(np.size(w))
        return real(a_, b_, c_, d_, w)

    monkeypatch.setattr(hinf, "_sigma_max", counting)
    # below the size threshold: every point at once, the largest value
    value, where = hinf._level_crossed(a, b, c, d, cand, closeness, 0.0)
    assert calls == [mids.size] and value == every.max() and where == mids[every.argmax()]
    monkeypatch.setattr(hinf, "START_MIN_STATES", n)
    calls.clear()
    # a level below every value: the first round (the points nearest the axis) decides
    value, where = hinf._level_crossed(a, b, c, d, cand, closeness, 0.0)
    assert calls == [hinf.CROSSING_ROUND] and value > 0.0
    near = np.concatenate([closeness, np.maximum(closeness[:-1], closeness[1:])])
    first = mids[np.argsort(near, kind="stable")[: hinf.CROSSING_ROUND]]
    assert where in first
    calls.clear()
    # a level above every value: every point is evaluated, the largest value comes back
    value, where = hinf._level_crossed(a, b, c, d, cand, closeness, 10.0 * every.max())
    assert sum(calls) == mids.size and value == every.max() and where == mids[every.argmax()]
