"""planted: the planted truth holds, checked by independent numpy computations."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import obscert as oc
from obscert.errors import ModelError
from obscert.testing.planted import PlantedSystem, detectable_family, planted_system, random_orthogonal

EPS = np.finfo(float).eps


def _observability_singular_values(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    blocks, M = [], C
    for _ in range(A.shape[0]):
        blocks.append(M)
        M = M @ A
    return np.linalg.svd(np.vstack(blocks), compute_uv=False)


def _restricted(A: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, float]:
    """M with A V = V M (least squares) and the relative invariance residual."""
    M = np.linalg.lstsq(V, A @ V, rcond=None)[0]
    res = np.linalg.norm(A @ V - V @ M, 2) / (np.linalg.norm(A, 2) * np.linalg.norm(V, 2))
    return M, float(res)


def _sorted(z: np.ndarray) -> np.ndarray:
    z = np.asarray(z, dtype=complex)
    return z[np.lexsort((z.imag, z.real))]


# ----------------------------------------------------------------------------- random_orthogonal
@pytest.mark.parametrize("n", [1, 2, 5, 30])
def test_random_orthogonal_is_orthogonal_and_qr_with_positive_diagonal(n):
    Q = random_orthogonal(n, np.random.default_rng(n))
    assert Q.shape == (n, n)
    assert np.linalg.norm(Q.T @ Q - np.eye(n), 2) < 10 * n * EPS
    assert np.linalg.norm(Q @ Q.T - np.eye(n), 2) < 10 * n * EPS
    assert abs(abs(np.linalg.det(Q)) - 1.0) < 10 * n * EPS
    # Q is the orthogonal factor of the Gaussian draw with a positive-diagonal R
    G = np.random.default_rng(n).standard_normal((n, n))
    R = Q.T @ G
    assert np.all(np.diag(R) > 0)
    assert np.max(np.abs(np.tril(R, -1))) < 100 * n * EPS * np.linalg.norm(G, 2)


def test_random_orthogonal_reproducible_and_seed_dependent():
    a = random_orthogonal(6, np.random.default_rng(1))
    b = random_orthogonal(6, np.random.default_rng(1))
    c = random_orthogonal(6, np.random.default_rng(2))
    assert np.array_equal(a, b) and not np.allclose(a, c)


# ----------------------------------------------------------------------------- planted truth
@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 8), k=st.integers(0, 8), seed=st.integers(0, 2**32 - 1),
       discrete=st.booleans())
def test_small_well_scaled_rank_matches_observability_matrix(n, k, seed, discrete):
    k = min(k, n - 1)
    rng = np.random.default_rng(seed)
    eigs = rng.uniform(-0.9, 0.9, k) if discrete else -rng.uniform(0.1, 1.0, k)
    pl = planted_system(n, eigs, dt=0.1 if discrete else None, rng=rng)
    assert isinstance(pl, PlantedSystem)
    assert pl.rank == n - k and pl.system.n == n
    assert pl.system.p == max(1, n // 4) and pl.system.dt == (0.1 if discrete else None)
    s = _observability_singular_values(np.array(pl.system.A), np.array(pl.system.C))
    r = pl.rank
    # the planted unobservable directions give singular values at rounding level
    if k:
        assert s[r] <= 1e-10 * s[0]
    if r:
        assert s[r - 1] > 1e4 * (s[r] if k else EPS * s[0])


@settings(max_examples=40, deadline=None)
@given(n=st.integers(2, 25), k_frac=st.floats(0.05, 1.0), log_spread=st.floats(0.0, 6.0),
       seed=st.integers(0, 2**32 - 1), discrete=st.booleans())
def test_planted_subspace_is_invariant_in_ker_C_with_the_planted_spectrum(
        n, k_frac, log_spread, seed, discrete):
    rng = np.random.default_rng(seed)
    k = max(1, int(round(k_frac * n)))
    if discrete:
        eigs = rng.uniform(0.2, 1.8, k) * rng.choice([-1.0, 1.0], k)
    else:
        eigs = rng.uniform(-1.0, 1.0, k)
    pl = planted_system(n, eigs, spread=10.0**log_spread, dt=0.1 if discrete else None, rng=rng)
    A, C, V = np.array(pl.system.A), np.array(pl.system.C), np.array(pl.unobservable_basis)
    assert V.shape == (n, k) and np.linalg.matrix_rank(V) == k
    M, res = _restricted(A, V)
    assert res < 1e-12
    assert np.linalg.norm(C @ V, 2) <= 1e-12 * np.linalg.norm(C, 2) * np.linalg.norm(V, 2)
    assert np.allclose(_sorted(np.linalg.eigvals(M)), _sorted(eigs), rtol=0, atol=1e-8)
    assert np.array_equal(pl.unobservable_eigenvalues, np.asarray(eigs, dtype=complex))
    expected = bool(np.all(np.abs(eigs) < 1)) if discrete else bool(np.all(eigs < 0))
    assert pl.detectable is expected


def test_complex_conjugate_pairs_are_planted():
    eigs = [-0.1 + 2.0j, -0.1 - 2.0j, 0.3, 0.5 + 0.5j, 0.5 - 0.5j]
    pl = planted_system(9, eigs, rng=np.random.default_rng(4))
    A, V = np.array(pl.system.A), np.array(pl.unobservable_basis)
    M, res = _restricted(A, V)
    assert res < 1e-12
    assert np.allclose(_sorted(np.linalg.eigvals(M)), _sorted(eigs), atol=1e-10)
    assert pl.rank == 4 and not pl.detectable
    assert np.isrealobj(pl.system.A)


def test_observable_system_and_discrete_observable_part_is_stable():
    pl = planted_system(6, [], dt=0.5, rng=np.random.default_rng(8))
    assert pl.rank == 6 and pl.unobservable_basis.shape == (6, 0) and pl.detectable
    A = np.array(pl.system.A)
    # with nothing planted A is the (orthogonally similar) observable block, radius <= 0.9
    assert np.max(np.abs(np.linalg.eigvals(A))) <= 0.9 * (1 + 1e-12)
    s = _observability_singular_values(A, np.array(pl.system.C))
    assert s[-1] > 1e-8 * s[0]


def test_spread_one_means_orthonormal_basis():
    pl = planted_system(7, [-0.5, -0.2], spread=1.0, rng=np.random.default_rng(2))
    V = np.array(pl.unobservable_basis)
    assert np.linalg.norm(V.T @ V - np.eye(2), 2) < 100 * EPS


@pytest.mark.parametrize("spread", [1e2, 1e8])
def test_spread_of_the_ill_scaling(spread):
    """With every state planted unobservable, B = S^-1 Q and S^2 = inv(B B') exactly."""
    n = 40
    eigs = -np.linspace(0.1, 1.0, n)
    pl = planted_system(n, eigs, spread=spread, rng=np.random.default_rng(3))
    V = np.array(pl.unobservable_basis)
    s = 1.0 / np.sqrt(np.einsum("ij,ij->i", V, V))
    Q = s[:, None] * V
    assert np.linalg.norm(Q.T @ Q - np.eye(n), 2) < 1e3 * n * EPS   # S V is orthogonal
    ratio = s.max() / s.min()
    assert ratio <= spread * (1 + 1e-12)
    assert ratio >= spread**0.8          # 40 log-uniform draws cover most of the range
    assert s.min() >= 1.0 * (1 - 1e-12)  # factors drawn in [1, spread]


def test_reproducible_with_a_seed():
    a = planted_system(10, [-0.3, 0.2], spread=1e4, rng=np.random.default_rng(99))
    b = planted_system(10, [-0.3, 0.2], spread=1e4, rng=np.random.default_rng(99))
    c = planted_system(10, [-0.3, 0.2], spread=1e4, rng=np.random.default_rng(100))
    assert a.system.fingerprint() == b.system.fingerprint() != c.system.fingerprint()
    assert np.array_equal(a.unobservable_basis, b.unobservable_basis)
    d = planted_system(10, [-0.3, 0.2])
    e = planted_system(10, [-0.3, 0.2])
    assert d.system.fingerprint() == e.system.fingerprint()   # rng=None is seeded too


def test_p_and_observable_scale():
    pl = planted_system(8, [-1.0], p=3, observable_scale=5.0, rng=np.random.default_rng(0))
    assert pl.system.p == 3 and pl.rank == 7


def test_results_are_read_only():
    pl = planted_system(5, [-1.0])
    for arr in (pl.unobservable_basis, pl.unobservable_eigenvalues, pl.system.A):
        assert not arr.flags.writeable


@pytest.mark.parametrize("kwargs, match", [
    ({"n": 3, "unobservable_eigenvalues": [-1.0] * 4}, "4 unobservable eigenvalues do not fit n = 3"),
    ({"n": -1, "unobservable_eigenvalues": []}, "do not fit n = -1"),
    ({"n": 4, "unobservable_eigenvalues": [1j]}, "adjacent conjugate pairs"),
    ({"n": 4, "unobservable_eigenvalues": [1j, 1.0, -1j]}, "adjacent conjugate pairs"),
    ({"n": 4, "unobservable_eigenvalues": [1 + 1j, 1 + 1j]}, "adjacent conjugate pairs"),
    ({"n": 0, "unobservable_eigenvalues": []}, "matrix A must not be empty"),
    ({"n": 4, "unobservable_eigenvalues": [-1.0], "p": 0}, "p must be an integer >= 1"),
    ({"n": 4, "unobservable_eigenvalues": [np.nan]}, "must be finite"),
    ({"n": 4, "unobservable_eigenvalues": [-1.0], "dt": 0.0}, "dt must be None"),
])
def test_bad_arguments_rejected(kwargs, match):
    with pytest.raises(ModelError, match=match):
        planted_system(**kwargs)


@pytest.mark.parametrize("spread", [0.5, 0.0, -3.0, float("nan"), float("inf")])
def test_bad_spread_rejected(spread):
    with pytest.raises(ModelError, match="spread"):
        planted_system(4, [-1.0], spread=spread)


def test_negative_p_rejected():
    with pytest.raises(ModelError, match="p"):
        planted_system(4, [-1.0], p=-1)


def test_detectable_family_is_seeded_and_within_its_ranges():
    a, b = detectable_family(None, 5, 3), detectable_family(None, 5, 3)
    assert [s.n for s in a] == [s.n for s in b]
    assert all(np.array_equal(x.A, y.A) and np.array_equal(x.C, y.C) for x, y in zip(a, b))
    for s in a + detectable_family(0.1, 6, 3):
        assert 4 <= s.n <= 40 and 1 <= s.p <= max(2, s.n // 4)
    assert all(s.dt == 0.1 for s in detectable_family(0.1, 6, 3))


def test_detectable_family_is_detectable_by_construction():
    for dt in (None, 0.1):
        for s in detectable_family(dt, 7, 3):
            assert oc.certify_detectability(s, robust=False).verdict == "detectable"
