"""Exact polynomial stability tests (obscert.structure.polystab).

Routh-Hurwitz, Schur-Cohn and the bilinear Routh test are checked on polynomials built from
chosen roots, whose position relative to the boundary is known exactly, and against
floating-point roots far from the boundary.
"""

from __future__ import annotations

import numpy as np
import pytest
from flint import fmpq

from obscert import ModelError
from obscert.structure.polystab import (
    bilinear_routh,
    polynomial_stability,
    routh_hurwitz,
    schur_cohn,
    unstable_rational_roots,
)


def F(p: int | float | fmpq, q: int = 1) -> fmpq:
    """Exact rational (``flint.fmpq``); a float is taken at its exact binary64 value."""
    if isinstance(p, float):
        return fmpq(*p.as_integer_ratio())
    return fmpq(p, q) if q != 1 else fmpq(p)

# A root is a fmpq (real) or a pair (a, b) meaning the conjugate pair a +/- b i.
Root = fmpq | tuple[fmpq, fmpq]


ONE = F(1)


def _poly(roots: list[Root], lead: fmpq = ONE) -> list[fmpq]:
    p = [lead]
    for r in roots:
        q = [F(1), -2 * r[0], r[0] ** 2 + r[1] ** 2] if isinstance(r, tuple) else [F(1), -r]
        p = [sum((p[i] * q[k - i] for i in range(len(p)) if 0 <= k - i < len(q)), F(0))
             for k in range(len(p) + len(q) - 1)]
    return p


def _truth(roots: list[Root], discrete: bool) -> tuple[int, int]:
    """(strictly unstable, on the boundary) with multiplicity, exactly."""
    out = bnd = 0
    for r in roots:
        mult = 2 if isinstance(r, tuple) else 1
        if discrete:
            m2 = r[0] ** 2 + r[1] ** 2 if isinstance(r, tuple) else r * r
            out += mult * (m2 > 1)
            bnd += mult * (m2 == 1)
        else:
            re = r[0] if isinstance(r, tuple) else r
            out += mult * (re > 0)
            bnd += mult * (re == 0)
    return out, bnd


CASES: dict[str, list[Root]] = {
    "stable distinct": [F(-1), F(-2), F(-1, 2)],
    "stable repeated": [F(-1), F(-1), F(-1)],
    "stable complex": [(F(-1), F(2)), F(-3)],
    "zero root": [F(0), F(-1)],
    "double zero": [F(0), F(0), F(-2)],
    "imaginary pair": [(F(0), F(1)), F(-1)],
    "repeated imaginary pair": [(F(0), F(2)), (F(0), F(2))],
    "rhp real": [F(1, 1000), F(-1)],
    "rhp complex": [(F(1, 4), F(1)), F(-2)],
    "repeated rhp": [F(2), F(2), F(-1)],
    "unit root": [F(1), F(1, 2)],
    "minus unit root": [F(-1), F(1, 3)],
    "unit circle pair": [(F(3, 5), F(4, 5)), F(0)],  # |3/5 + 4/5 i| = 1 exactly
    "outside disk": [F(-3, 2), F(1, 2)],
    "inside disk complex": [(F(1, 2), F(1, 2)), F(-9, 10)],
    "large lead": [F(-1, 3), F(-1, 7)],
}


TESTS = {"routh-hurwitz": (routh_hurwitz, False), "schur-cohn": (schur_cohn, True),
         "bilinear-routh": (bilinear_routh, True)}


@pytest.mark.parametrize("name", sorted(CASES))
@pytest.mark.parametrize("test", sorted(TESTS))
def test_stability_tests_on_chosen_roots(name: str, test: str) -> None:
    func, discrete = TESTS[test]
    roots = CASES[name]
    out, bnd = _truth(roots, discrete)
    lead = F(-7, 3) if name == "large lead" else F(1)  # sign and scale must not matter
    res = func(_poly(roots, lead))
    assert res.test == test
    assert res.stable == (out == 0 and bnd == 0)
    if res.unstable_count is not None:
        assert (res.unstable_count, res.boundary_count) == (out, bnd)
    assert polynomial_stability(_poly(roots), discrete).stable == res.stable


def test_counts_are_given_without_boundary_symmetry() -> None:
    # regular Routh array / Schur-Cohn chain: the counts must be reported
    assert routh_hurwitz(_poly([F(1), F(2), F(-3)])).unstable_count == 2
    assert routh_hurwitz(_poly([F(0), F(0), F(-1)])).boundary_count == 2
    assert schur_cohn(_poly([F(1), F(1), F(3), F(1, 2)])).unstable_count == 1
    assert schur_cohn(_poly([F(1), F(1), F(3), F(1, 2)])).boundary_count == 2
    assert schur_cohn(_poly([F(-1), F(1, 5)])).boundary_count == 1
    assert bilinear_routh(_poly([F(1), F(1), F(3), F(1, 2)])).unstable_count == 1
    assert bilinear_routh(_poly([F(1), F(1), F(3), F(1, 2)])).boundary_count == 2


def test_discrete_tests_agree_on_matrix_charpolys() -> None:
    from obscert.verify.elimination import charpoly_exact

    rng = np.random.default_rng(13)
    for _ in range(20):
        n = int(rng.integers(3, 11))
        a = rng.standard_normal((n, n))
        a *= rng.uniform(0.5, 1.5) / max(abs(np.linalg.eigvals(a)))
        rho = max(abs(np.linalg.eigvals(a)))
        cp = charpoly_exact(a)
        sc, br = schur_cohn(cp), bilinear_routh(cp)
        assert sc.stable == br.stable
        assert (sc.unstable_count, sc.boundary_count) == (br.unstable_count, br.boundary_count)
        if abs(rho - 1) > 1e-9:
            assert sc.stable == (rho < 1)


def test_stability_tests_random_rational_roots() -> None:
    rng = np.random.default_rng(11)
    values = [F(int(p), int(q)) for p, q in zip(rng.integers(-9, 10, 40), rng.integers(1, 6, 40))]
    counted = 0
    for _ in range(300):
        roots: list[Root] = []
        for _ in range(int(rng.integers(1, 7))):
            a = values[int(rng.integers(len(values)))]
            if rng.random() < 0.3:
                roots.append((a, values[int(rng.integers(len(values)))] or F(1)))
            else:
                roots.append(a)
        for func, discrete in TESTS.values():
            out, bnd = _truth(roots, discrete)
            res = func(_poly(roots))
            assert res.stable == (out == 0 and bnd == 0), (roots, res.test)
            if res.unstable_count is not None:
                assert (res.unstable_count, res.boundary_count) == (out, bnd), (roots, res.test)
                counted += 1
    assert counted > 600


def test_stability_against_numpy_roots_on_random_integer_polynomials() -> None:
    rng = np.random.default_rng(12)
    for _ in range(200):
        tail = rng.integers(-6, 7, int(rng.integers(1, 8)))
        c = [int(rng.integers(1, 5))] + [int(x) for x in tail]
        z = np.roots(np.array(c, dtype=float))
        for func, discrete in TESTS.values():
            dist = np.abs(z) - 1.0 if discrete else z.real
            if np.all(np.abs(dist) > 1e-6):  # far from the boundary: float truth is safe
                res = func(c)
                assert res.stable == bool(np.all(dist < 0))
                if res.unstable_count is not None:
                    assert res.unstable_count == int(np.sum(dist > 0))
                    assert res.boundary_count == 0


def test_trivial_and_bad_polynomials() -> None:
    assert routh_hurwitz([F(3)]).stable and routh_hurwitz([3]).test == "trivial"
    assert schur_cohn([-2.5]).stable and bilinear_routh([1]).test == "trivial"
    with pytest.raises(ModelError, match="nonzero leading"):
        routh_hurwitz([0, 1])
    with pytest.raises(ModelError, match="nonzero leading"):
        schur_cohn([])
    with pytest.raises(ModelError, match="finite"):
        schur_cohn([1, float("nan")])


def test_unstable_rational_roots() -> None:
    p = _poly([F(5, 3), F(0), F(-2), (F(1), F(1)), F(5, 3)])
    assert unstable_rational_roots(p, discrete=False) == [F(5, 3), F(0)]
    assert unstable_rational_roots(p, discrete=True) == [F(-2), F(5, 3)]
    # a binary64 root with a huge denominator: found exactly by factorisation
    a = F(0.001)
    q = _poly([a, a, F(-0.04)])
    assert unstable_rational_roots(q, discrete=False) == [a]
    assert unstable_rational_roots(_poly([(F(0), F(1))]), discrete=False) == []
