"""Tests of obscert.distance.singular: smallest triples, values along points, threshold tests.

smallest_triple: one QR and warm-started inverse subspace iteration give the smallest
singular triple of the SVD, never a value below sigma_min, and the SVD where the iteration
does not converge.

Cholesky threshold test of sigma_min([A - c I; C]): proves what it should on planted pairs
with a known smallest singular value, never a level above it, and declines below its
resolution.

smallest_values: inverse iteration on the normal matrix along a grid gives the smallest
singular values of the SVD from above, and nan wherever it cannot be trusted.
"""

from __future__ import annotations

import numpy as np
import pytest

from obscert.distance import singular as nv
from obscert.distance.singular import (
    BLOCK,
    normal_form,
    smallest_triple,
    smallest_values,
    threshold_resolvable,
    threshold_test,
)
from obscert.errors import ModelError

__all__ = []


def _pair_matrix(n, p, rng, spread=1.0):
    """``[A - lam I; C]`` for a random real pair (columns graded by ``spread``)."""
    D = np.geomspace(1.0, spread, n)
    A = (rng.standard_normal((n, n)) * D[None, :]) / D[:, None]
    C = rng.standard_normal((p, n)) * D[None, :]
    return np.vstack([A, C]).astype(complex), n


def _at(stacked, n, lam):
    M = stacked.copy()
    M[np.arange(n), np.arange(n)] -= lam
    return M


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_warm_started_triple_matches_the_svd_and_is_never_below_it(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(8, 60))
    stacked, n = _pair_matrix(n, int(rng.integers(1, 4)), rng,
                              spread=[1.0, 1e3, 1e6][seed % 3])
    lam = complex(rng.uniform(0, 1), rng.uniform(0, 2))
    start = smallest_triple(_at(stacked, n, lam), None)
    assert start.fallback and start.block.shape == (n, BLOCK)
    # a nearby point, as in the search: the block of the previous one starts it
    for _ in range(6):
        lam += complex(1e-2 * rng.standard_normal(), 1e-2 * rng.standard_normal())
        M = _at(stacked, n, lam)
        t = smallest_triple(M, start.block)
        U, s, Vh = np.linalg.svd(M, full_matrices=False)
        # the value is ||M v|| for a unit v: never below sigma_min (up to one rounding)
        assert t.sigma >= s[-1] * (1.0 - 1e-13) - 1e-15 * s[0]
        assert t.sigma <= s[-1] * (1.0 + 1e-10) + 1e-13 * s[0]
        assert abs(np.linalg.norm(t.v) - 1.0) < 1e-12
        assert np.allclose(M @ t.v, t.sigma * t.u, atol=1e-12 * s[0])
        gap = (s[-2] - s[-1]) / s[0]
        if gap > 1e-4 and not t.fallback:  # the vector is the SVD's up to a phase
            assert abs(abs(np.vdot(Vh[-1].conj(), t.v)) - 1.0) < 1e-8
        q = t.block.conj().T @ t.block
        assert np.allclose(q, np.eye(q.shape[0]), atol=1e-10)
        start = t


def test_clustered_smallest_values_fall_back_to_the_svd():
    """Two nearly equal smallest singular values and a start block orthogonal to both: the
    iteration cannot settle in one step; the SVD's triple is returned."""
    rng = np.random.default_rng(3)
    n = 30
    Q1 = np.linalg.qr(rng.standard_normal((n + 2, n)))[0]
    Q2 = np.linalg.qr(rng.standard_normal((n, n)))[0]
    s = np.linspace(2.0, 1.0, n)
    s[-2:] = [1e-3 * (1 + 1e-12), 1e-3]
    M = ((Q1 * s) @ Q2.T).astype(complex)
    start = np.ascontiguousarray(Q2[:, :BLOCK]).astype(complex)  # largest directions
    t = smallest_triple(M, start, max_steps=1)
    assert t.fallback and t.steps == 1
    assert t.sigma == pytest.approx(1e-3, rel=1e-9)
    t8 = smallest_triple(M, start)
    assert t8.sigma >= 1e-3 * (1 - 1e-12) and t8.sigma <= 1e-3 * (1 + 1e-8)


def test_singular_matrix_and_bad_input():
    M = np.zeros((5, 4), dtype=complex)
    M[:4, :3] = np.eye(4)[:, :3]  # last column zero: sigma_min = 0 exactly
    start = np.linalg.qr(np.random.default_rng(0).standard_normal((4, 3)))[0].astype(complex)
    t = smallest_triple(M, start)
    assert t.sigma == pytest.approx(0.0, abs=1e-15)
    with pytest.raises(ModelError, match="matrix M"):
        smallest_triple(np.ones((2, 3), dtype=complex))
    with pytest.raises(ModelError, match="start block"):
        smallest_triple(np.ones((6, 5), dtype=complex), np.ones((4, 3), dtype=complex))
    with pytest.raises(AttributeError):
        t.sigma = 1.0  # type: ignore[misc]


def _orthogonal(n, rng):
    q, r = np.linalg.qr(rng.standard_normal((n, n)))
    return q * np.sign(np.diag(r))


def _planted(n, rng):
    """A = Q diag(a) Q^T, C = [w^T Q^T] with w = w0 e_0: the columns of
    [diag(a) - c I; w0 e_0^T] are orthogonal, so sigma_min(M(c)) =
    min(sqrt(|a_0 - c|^2 + w0^2), min_{j>0} |a_j - c|), unchanged by Q (up to rounding)."""
    a = rng.uniform(-3.0, 1.0, n)
    w0 = 0.7
    Q = _orthogonal(n, rng)
    A = (Q * a) @ Q.T
    A = 0.5 * (A + A.T)  # exactly symmetric, as Q diag(a) Q^T is
    C = (w0 * Q[:, 0])[None, :]

    def sigma(c):
        d = np.abs(a[:, None] - c[None, :])
        d[0] = np.hypot(d[0], w0)
        return d.min(axis=0)

    return A, C, sigma


def _nonnormal(n, p, rng):
    """A general pair; the reference is a stacked SVD (accurate to ~1e-13 relative here)."""
    A = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
    C = rng.standard_normal((p, n))

    def sigma(c):
        M = np.broadcast_to(np.vstack([A, C]).astype(complex), (c.size, n + p, n)).copy()
        M[:, np.arange(n), np.arange(n)] -= c[:, None]
        return np.linalg.svd(M, compute_uv=False)[:, -1]

    return A, C, sigma


@pytest.mark.parametrize("n,kind", [(6, "planted"), (40, "planted"), (12, "general"),
                                    (60, "general")])
def test_proves_levels_below_sigma_min_and_never_above(n, kind):
    rng = np.random.default_rng(n)
    A, C, sigma = _planted(n, rng) if kind == "planted" else _nonnormal(n, 2, rng)
    form = normal_form(A, C)
    c = rng.uniform(-1.0, 2.0, 40) + 1j * rng.uniform(0.0, 2.0, 40)
    s = sigma(c)
    assert np.all(s > 1e-3)  # well above the test's resolution here
    assert np.all(threshold_test(form, c, 0.999 * s))
    assert np.all(threshold_test(form, c, s * (1.0 - 1e-6)))
    # a level above sigma_min is false: a proof there would be wrong
    assert not np.any(threshold_test(form, c, s * (1.0 + 1e-6)))
    assert not np.any(threshold_test(form, c, 2.0 * s))


def test_exact_eigenvalue_is_refused_and_tiny_levels_are_not_resolvable():
    """At c = a_j (j > 0) M(c) has an exactly zero singular value: no positive level is
    proven; a level far below sqrt(n u) ||M|| is declined without a factorisation."""
    A = np.diag([-1.0, -2.0, 0.5, 3.0])
    C = np.array([[1.0, 0.0, 0.0, 0.0]])
    form = normal_form(A, C)
    c = np.array([-2.0 + 0j, 0.5 + 0j, 3.0 + 0j])
    for level in (1e-3, 1e-1, 1.0):
        assert not np.any(threshold_test(form, c, np.full(3, level)))
    away = np.array([-2.0 + 1.0j])  # sigma_min = 1 exactly (|a_1 - c| = 1, others larger)
    assert threshold_test(form, away, np.array([0.99]))[0]
    assert not threshold_test(form, away, np.array([1.0 + 1e-9]))[0]
    assert not threshold_resolvable(form, away, np.array([1e-9]))[0]
    assert not threshold_test(form, away, np.array([1e-9]))[0]  # declined, though true
    assert threshold_resolvable(form, away, np.array([0.5]))[0]


def test_bad_input_is_named():
    form = normal_form(np.eye(3), np.ones((1, 3)))
    with pytest.raises(ModelError, match="levels"):
        threshold_test(form, np.array([1j, 2j]), np.array([0.1]))
    with pytest.raises(ModelError, match="levels"):
        threshold_test(form, np.array([1j]), np.array([-0.1]))
    with pytest.raises(ModelError, match="matrix A"):
        normal_form(np.ones((2, 3)), np.ones((1, 3)))
    with pytest.raises(ModelError, match="finite"):
        normal_form(np.array([[np.nan]]), np.ones((1, 1)))
    with pytest.raises(AttributeError):
        form.e0 = 0.0  # type: ignore[misc]


@pytest.mark.parametrize("seed", range(16))
def test_complex_cholesky_never_proves_a_level_above_the_svd(seed):
    """Random pairs, graded up to 1e6 and with centres at eigenvalues of A (ill-conditioned
    M(c)): a level above the SVD's sigma_min (plus its rounding) is never proven, and a
    level of half of it is proven wherever the test resolves it."""
    rng = np.random.default_rng(100 + seed)
    n, p = int(rng.integers(3, 70)), int(rng.integers(1, 4))
    D = np.geomspace(1.0, [1.0, 1e2, 1e6, 1e3][seed % 4], n)
    A = (rng.standard_normal((n, n)) * D[None, :]) / D[:, None]
    C = rng.standard_normal((p, n)) * D[None, :]
    form = normal_form(A, C)
    eig = np.linalg.eigvals(A)
    c = np.concatenate([rng.uniform(-2, 2, 24) + 1j * rng.uniform(0, 2, 24),
                        eig[:8] + 1e-9 * rng.standard_normal(min(8, n))])
    M = np.broadcast_to(np.vstack([A, C]).astype(complex), (c.size, n + p, n)).copy()
    M[:, np.arange(n), np.arange(n)] -= c[:, None]
    sv = np.linalg.svd(M, compute_uv=False)
    s, big = sv[:, -1], sv[:, 0]
    slack = 1e3 * (n + p) * n * 2.0**-53 * big  # the SVD's own error, generously
    for factor in (1.0 + 1e-9, 1.0 + 1e-6, 2.0):
        assert not np.any(threshold_test(form, c, s * factor + slack))
    # at half sigma_min, a resolvable level (epsilon + loss <= level^2 / 16) leaves the shifted
    # matrix a smallest eigenvalue near 3/4 sigma_min^2, far above the factorisation's error
    low = 0.5 * s
    ok = threshold_test(form, c, low)
    assert np.array_equal(ok, threshold_resolvable(form, c, low))
    if seed % 4 == 0:  # ungraded: most centres are within the test's resolution
        assert np.count_nonzero(ok) >= c.size // 2


@pytest.mark.slow
def test_benchmark_model_covering_bracket_is_kept():
    """The 100-state 2-output integer model: the covering with the complex test reaches its
    target at least as high as the real-embedding test did (lower 0.0011770 relative)."""
    from obscert.bench.systems import integer_bench_system
    from obscert.distance.covering import covering_lower_bound
    from obscert.distance.pair import scaled_pair
    from obscert.distance.witness_bound import witness_upper_bound

    sys = integer_bench_system().system
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    w = witness_upper_bound(pair)
    assert w.upper <= 0.004709
    cov = covering_lower_bound(pair, w.upper_abs, target_ratio=0.25, max_evaluations=2000)
    assert cov.stopped == "target" and cov.lower >= 0.0011770
    assert cov.threshold_proven >= 600  # most cells settled without an SVD


def _pair(n, p, rng, spread=1.0):
    D = np.geomspace(1.0, spread, n)
    A = (rng.standard_normal((n, n)) * D[None, :]) / D[:, None] / np.sqrt(n)
    C = rng.standard_normal((p, n)) * D[None, :]
    return A, C


def _svd_values(A, C, lams):
    n = A.shape[0]
    M = np.broadcast_to(np.vstack([A, C]).astype(complex), (len(lams), n + C.shape[0], n)).copy()
    M[:, np.arange(n), np.arange(n)] -= np.asarray(lams)[:, None]
    return np.linalg.svd(M, compute_uv=False)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(8))
def test_values_along_a_grid_are_the_svd_values_from_above(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(10, 70))
    A, C = _pair(n, int(rng.integers(1, 4)), rng, spread=[1.0, 1e1, 1e2][seed % 3])
    if seed % 2:   # the unit circle (discrete time)
        lams = [complex(np.cos(t), np.sin(t)) for t in np.linspace(0.0, np.pi, 40)]
    else:          # the imaginary axis
        lams = [complex(0.0, t) for t in np.linspace(0.0, 3.0, 40)]
    got = smallest_values(normal_form(A, C), np.vstack([A, C]).astype(complex), lams)
    s = _svd_values(A, C, lams)
    smin, smax = s[:, -1], s[:, 0]
    settled = ~np.isnan(got)
    assert settled.sum() >= len(lams) // 2
    # ||M v|| for a unit v: never below sigma_min (up to the rounding of one product)
    assert np.all(got[settled] >= smin[settled] * (1 - 1e-13) - 1e-15 * smax[settled])
    # and close to it: the ranking of grid points is the SVD's
    assert np.all(got[settled] <= smin[settled] * (1 + 1e-4))


def test_a_small_value_is_left_to_the_svd():
    """An exactly unobservable mode at lambda = 0: sigma_min(M(0)) = 0, below the level
    where the normal matrix can be trusted, so the point gets nan; the others a value."""
    A = np.diag([0.0, -1.0, -2.0])
    A[1, 2] = 0.5
    C = np.array([[0.0, 1.0, 1.0]])
    lams = [0j, 0.5j, 1j]
    got = smallest_values(normal_form(A, C), np.vstack([A, C]).astype(complex), lams)
    assert np.isnan(got[0])
    assert np.all(np.isfinite(got[1:]))
    assert got[1:] == pytest.approx(_svd_values(A, C, lams[1:])[:, -1], rel=1e-6)


def test_values_far_below_the_norm_are_left_to_the_svd():
    """Graded columns (1 to 1e4) push sigma_min below 1e-6 ||M||_F: every point is nan."""
    rng = np.random.default_rng(2)
    A, C = _pair(60, 2, rng, spread=1e4)
    lams = [complex(0.0, t) for t in np.linspace(0.0, 3.0, 5)]
    s = _svd_values(A, C, lams)
    assert np.all(s[:, -1] < nv.SMALL_RTOL * np.linalg.norm(np.vstack([A, C])))
    got = smallest_values(normal_form(A, C), np.vstack([A, C]).astype(complex), lams)
    assert np.all(np.isnan(got))


def test_points_that_do_not_settle_get_nan(monkeypatch):
    rng = np.random.default_rng(4)
    A, C = _pair(20, 2, rng)
    monkeypatch.setattr(nv, "VALUES_MAX_STEPS", 1)   # one step never shows a settled value
    got = smallest_values(normal_form(A, C), np.vstack([A, C]).astype(complex), [0j, 1j])
    assert np.all(np.isnan(got))


def test_no_points():
    A, C = np.eye(2), np.ones((1, 2))
    assert smallest_values(normal_form(A, C), np.vstack([A, C]).astype(complex), []).shape == (0,)
