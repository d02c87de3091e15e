"""Exact observability and detectability (obscert.structure.exact).

``exact_observability`` is checked on planted systems with integer / dyadic data: a
block-triangular observability form with a known unobservable block, moved to other
coordinates by an integer unimodular matrix so the data stay exact.  The polynomial
stability tests it relies on are in test_polystab.py.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
import scipy.linalg
from flint import fmpq

from obscert import ModelError
from obscert.structure.exact import ExactObservability, exact_observability
from obscert.verify.elimination import rank_exact
from obscert.verify.rational import mat_mul, to_fractions


def F(p: int | float | fmpq, q: int = 1) -> fmpq:
    """Exact rational (``flint.fmpq``); a float is taken at its exact binary64 value."""
    if isinstance(p, float):
        return fmpq(*p.as_integer_ratio())
    return fmpq(p, q) if q != 1 else fmpq(p)


# --------------------------------------------------------------------------- planted systems


def _unimodular(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Integer T with integer inverse: a product of elementary row operations."""
    t = np.eye(n, dtype=object)
    for _ in range(3 * n):
        i, j = (int(v) for v in rng.choice(n, 2, replace=False))
        e = np.eye(n, dtype=object)
        e[i, j] = int(rng.integers(-2, 3))
        t = t.dot(e)
    ti = np.array([[int(x) for x in r] for r in
                   np.array(scipy.linalg.inv(t.astype(float))).round()], dtype=object)
    assert (t.dot(ti) == np.eye(n, dtype=object)).all()
    return t, ti


def _planted(n1: int, a22: list[list[fmpq]], p: int, rng: np.random.Generator):
    """(A, C, T) with A = T A0 T^-1, C = C0 T^-1, A0 = [[A11, 0], [A21, A22]], C0 = [C1, 0].

    (A11, C1) is in observability form: C1 = e_1', rows 1..n1-1 of A11 are e_2', ..., so
    [C1; C1 A11; ...] = I and the pair is observable; the unobservable subspace is
    T [0; I].
    """
    k = len(a22)
    n = n1 + k
    a0 = np.zeros((n, n), dtype=object)
    for i in range(n1 - 1):
        a0[i, i + 1] = F(1)
    a0[n1 - 1, :n1] = [F(int(x)) for x in rng.integers(-3, 4, n1)]
    a0[n1:, :n1] = [[F(int(x), 2) for x in r] for r in rng.integers(-3, 4, (k, n1))]
    a0[n1:, n1:] = a22
    c0 = np.zeros((p, n), dtype=object)
    c0[0, 0] = F(1)
    if p > 1:
        c0[1:, :n1] = [[F(int(x)) for x in r] for r in rng.integers(-2, 3, (p - 1, n1))]
    a0 = np.vectorize(F)(a0)
    c0 = np.vectorize(F)(c0)
    t, ti = _unimodular(n, rng)
    return t.dot(a0).dot(ti), c0.dot(ti), t


def _upper(diag: list[fmpq], rng: np.random.Generator) -> list[list[fmpq]]:
    k = len(diag)
    return [[diag[i] if i == j else (F(int(rng.integers(-3, 4)), 4) if j > i else F(0))
             for j in range(k)] for i in range(k)]


def _check_witness(res: ExactObservability, a, c) -> None:
    assert res.witness is not None
    lam, v = res.witness
    fa, fc = to_fractions(a), to_fractions(c)
    col = [[x] for x in v]
    assert any(x != 0 for x in v)
    assert mat_mul(fa, col) == [[lam * x] for x in v]
    assert all(r[0] == 0 for r in mat_mul(fc, col))


@pytest.mark.parametrize(
    "diag, discrete, verdict, lam",
    [
        ([F(-1), F(-1, 2), F(-3)], False, "detectable", None),
        ([F(-1), F(0), F(-3)], False, "not_detectable", F(0)),
        ([F(1, 1024), F(-1), F(2)], False, "not_detectable", F(2)),
        ([F(-1), F(-1)], False, "detectable", None),
        ([F(1, 2), F(-1, 2), F(0)], True, "detectable", None),
        ([F(1, 2), F(-1)], True, "not_detectable", F(-1)),
        ([F(3, 2), F(1, 4), F(3, 2)], True, "not_detectable", F(3, 2)),
    ],
)
def test_planted_unobservable_block(diag, discrete, verdict, lam) -> None:
    rng = np.random.default_rng(len(diag) * 7 + int(discrete))
    n1 = 4
    a, c, t = _planted(n1, _upper(diag, rng), 2, rng)
    res = exact_observability(a, c, dt=0.1 if discrete else None)
    k = len(diag)
    assert (res.n, res.rank, res.discrete) == (n1 + k, n1, discrete)
    assert res.verdict == verdict and res.stable == (verdict == "detectable")
    # charpoly of A22 = prod (x - d_i), exactly
    expected = [F(1)]
    for d in diag:
        expected = [x - d * y for x, y in zip(expected + [F(0)], [F(0)] + expected)]
    assert list(res.charpoly) == expected
    # the basis spans T [0; I]
    planted = [[F(int(x)) for x in r[n1:]] for r in t]
    both = [list(r) + p for r, p in zip(res.unobservable_basis, planted)]
    assert rank_exact(both) == k and rank_exact([list(r) for r in res.unobservable_basis]) == k
    if lam is None:
        assert res.witness is None
    else:
        assert res.witness[0] == lam
        _check_witness(res, a, c)
    assert res.verify()


def test_irrational_unstable_pair_has_no_rational_witness() -> None:
    rng = np.random.default_rng(21)
    a, c, _ = _planted(3, [[F(0), F(-1)], [F(1), F(0)]], 1, rng)  # eigenvalues +/- i
    res = exact_observability(a, c)
    assert res.rank == 3 and res.verdict == "not_detectable" and res.witness is None
    assert list(res.charpoly) == [1, 0, 1]
    assert res.verify()


def test_seed_single_channel_cases() -> None:
    # seed paper eq. 12 with Markov models; seed-notes.md: rank 4 iff alpha_gyro ==
    # alpha_accel (or alpha_accel = 0), unobservable eigenvalue alpha itself.
    g = 9.8

    def five(ag: float, aw: float) -> tuple[np.ndarray, np.ndarray]:
        a = np.zeros((5, 5))
        a[0, 3], a[1, 0], a[1, 4], a[2, 1], a[3, 3], a[4, 4] = 1.0, g, 1.0, 1.0, ag, aw
        c = np.zeros((2, 5))
        c[0, 1] = c[1, 2] = 1.0
        return a, c

    assert exact_observability(five(0.001, 0.04)[0][:3, :3], five(0, 0)[1][:, :3]).rank == 3
    assert exact_observability(*five(0.001, 0.04)).rank == 5
    cases = ((0.001, "not_detectable"), (-0.001, "detectable"), (0.0, "not_detectable"))
    for alpha, verdict in cases:
        a, c = five(alpha, alpha)
        res = exact_observability(a, c)
        assert res.rank == 4 and res.verdict == verdict
        assert list(res.charpoly) == [1, -F(alpha)]
        if alpha >= 0:
            assert res.witness[0] == F(alpha)
            _check_witness(res, a, c)
        assert res.verify()


def test_exact_and_float_agree_on_exact_zeros_and_differ_after_rounding() -> None:
    rng = np.random.default_rng(22)
    a, c, _ = _planted(3, _upper([F(-1), F(-2)], rng), 1, rng)
    af, cf = a.astype(float), c.astype(float)  # small dyadic values: exact in binary64
    obs = np.vstack([cf @ np.linalg.matrix_power(af, j) for j in range(5)])
    res = exact_observability(af, cf)
    assert res.rank == np.linalg.matrix_rank(obs) == 3
    # the float kernel and the exact basis span the same subspace
    q = scipy.linalg.null_space(obs)
    b = res.basis_float()
    assert np.linalg.norm(q - b @ np.linalg.lstsq(b, q, rcond=None)[0]) < 1e-9
    # a random orthogonal change of basis rounds the structure away: exactly observable
    qm, _ = np.linalg.qr(rng.standard_normal((5, 5)))
    res2 = exact_observability(qm.T @ af @ qm, cf @ qm)
    assert res2.rank == 5 and res2.verify()


def test_float_views_and_json() -> None:
    rng = np.random.default_rng(23)
    a, c, _ = _planted(2, _upper([F(1, 2), F(-3)], rng), 1, rng)
    res = exact_observability(a, c)
    basis = res.basis_float()
    assert basis.shape == (4, 2) and not basis.flags.writeable
    kf = res.restricted_matrix_float()
    assert np.allclose(a.astype(float) @ basis, basis @ kf, atol=1e-12)
    assert np.allclose(np.sort(np.linalg.eigvals(kf).real), [-3.0, 0.5])
    assert np.allclose(res.charpoly_float(), np.poly([0.5, -3.0]))
    lam, v = res.witness_float()
    assert lam == 0.5 and np.allclose(a.astype(float) @ v, 0.5 * v)
    d = json.loads(json.dumps(res.to_dict()))
    assert [F(x) for x in d["charpoly"]] == list(res.charpoly)
    assert d["verdict"] == "not_detectable" and F(d["witness"]["eigenvalue"]) == F(1, 2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        res.rank = 0  # type: ignore[misc]


def test_verify_rejects_tampering() -> None:
    rng = np.random.default_rng(24)
    a, c, _ = _planted(3, _upper([F(-1), F(2)], rng), 2, rng)
    res = exact_observability(a, c)
    assert res.verify()
    basis = [list(r) for r in res.unobservable_basis]
    basis[0][0] += 1  # no longer in ker C or no longer invariant
    bad_basis = tuple(tuple(r) for r in basis)
    for change in (
        {"rank": res.rank + 1},
        {"charpoly": (F(1), F(0), F(0))},
        {"stable": True, "verdict": "detectable"},
        {"witness": (F(3), res.witness[1])},
        {"witness": (res.witness[0], tuple(F(0) for _ in res.witness[1]))},
        {"unobservable_basis": bad_basis},
        {"restricted_matrix": tuple(tuple(F(0) for _ in r) for r in res.restricted_matrix)},
        {"verdict": "inconclusive"},
    ):
        assert not dataclasses.replace(res, **change).verify(), change


def test_observable_and_blind_extremes() -> None:
    a = [[0, 1], [-2, -3]]
    full = exact_observability(a, [[1, 0]])
    assert full.observable and full.verdict == "detectable" and full.charpoly == (1,)
    assert full.stability.test == "trivial" and full.verify()
    blind = exact_observability(a, np.zeros((0, 2)))
    assert blind.rank == 0 and blind.verdict == "detectable"  # eigenvalues -1, -2
    assert list(blind.charpoly) == [1, 3, 2] and blind.verify()
    zero_c = exact_observability(a, [[0.0, 0.0]], dt=1.0)
    assert zero_c.rank == 0 and zero_c.verdict == "not_detectable"  # |-2| > 1
    assert zero_c.witness[0] == -2 and zero_c.verify()


@pytest.mark.parametrize(
    "a, c, dt, fragment",
    [
        (np.ones((2, 3)), np.ones((1, 3)), None, "square"),
        (np.zeros((0, 0)), np.zeros((0, 0)), None, "non-empty"),
        (np.eye(2), np.ones((1, 3)), None, r"shape \(p, 2\)"),
        (np.eye(2), np.zeros((0, 3)), None, r"shape \(p, 2\)"),
        ([[1.0, float("nan")], [0, 1]], [[1, 0]], None, "finite"),
        (np.eye(2) * 1j, [[1, 0]], None, "real"),
        (np.eye(2), [[True, False]], None, "boolean"),
        (np.eye(2), [[1, 0]], 0.0, "dt"),
        (np.eye(2), [[1, 0]], -1.0, "dt"),
        (np.eye(2), [[1, 0]], float("inf"), "dt"),
        (np.eye(2), [[1, 0]], "0.1", "dt"),
        (np.eye(2), [[1, 0]], True, "dt"),
    ],
)
def test_bad_input_raises(a, c, dt, fragment) -> None:
    with pytest.raises(ModelError, match=fragment):
        exact_observability(a, c, dt)


# --------------------------------------------------------------------------- sizes
# (timed by `obscert bench`, not here)


def _sins16_shape(rng: np.random.Generator, zero_markov: bool) -> tuple[np.ndarray, np.ndarray]:
    """Dense-ish 16x16 with the seed model's entry scales (seed-notes.md eq. 2 blocks)."""
    a = np.zeros((16, 16))
    a[0:4, 0:4] = rng.choice([0.0, 0.05, -0.05, 0.0005], (4, 4))
    a[0:4, 10:13] = 0.5 * rng.standard_normal((4, 3))
    a[4:7, 0:4] = rng.choice([0.0, 0.1, -19.6, 19.6, 0.2], (3, 4))
    a[5, 8] = 1.5e-6
    a[7:10, 4:7] = np.eye(3)
    a[4:7, 13:16] = rng.standard_normal((3, 3))
    if not zero_markov:
        a[10:13, 10:13] = a[13:16, 13:16] = np.diag([0.001, 0.04, 0.025])
    c = np.zeros((6, 16))
    c[0:3, 4:7] = c[3:6, 7:10] = np.eye(3)
    return a, c


@pytest.mark.parametrize("zero_markov", [False, True])
def test_sixteen_state_shape(zero_markov: bool) -> None:
    a, c = _sins16_shape(np.random.default_rng(31), zero_markov)
    res = exact_observability(a, c)
    assert res.verify()
    obs = np.vstack([c @ np.linalg.matrix_power(a, j) for j in range(16)])
    if zero_markov:  # the three zero-drift accelerometer/gyro states: modes at 0
        assert res.rank < 16 and res.verdict == "not_detectable" and res.witness[0] == 0
    else:
        assert res.rank == 16 == np.linalg.matrix_rank(obs)


def test_thirty_states_feasible() -> None:
    rng = np.random.default_rng(32)
    a, c, _ = _planted(26, _upper([F(-1), F(-1, 8), F(1, 16), F(-2)], rng), 3, rng)
    res = exact_observability(a, c)
    assert res.rank == 26 and res.verdict == "not_detectable" and res.witness[0] == F(1, 16)
    assert res.verify()


def test_thirty_states_float_data() -> None:
    rng = np.random.default_rng(33)
    a = rng.standard_normal((30, 30)) * np.logspace(-7, 1, 30)
    c = np.eye(30)[:6]
    res = exact_observability(a, c)
    assert res.rank == 30 and res.verdict == "detectable" and res.verify()
