"""Rigorous floating-point helpers: the whole-array sum of squares against the vector
form bit for bit, and against the exact value in rationals."""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from obscert.verify.floating import entry_squares_upper, sum_squares_upper


def _arrays(rng):
    for shape in ((1,), (7,), (3, 5), (16, 16), (2, 3, 4), (0,), (4, 0)):
        for scale in (1.0, 1e-160, 1e150, 2.0**-1070):
            yield scale * rng.standard_normal(shape)
    base = rng.standard_normal((6, 9))
    yield np.asfortranarray(base)            # a copy in the other order
    yield base[::2, 1::3]                     # a strided view
    yield base.T


def test_entry_squares_upper_is_the_vector_bound_of_the_absolute_values_bit_for_bit():
    rng = np.random.default_rng(11)
    for X in _arrays(rng):
        want = sum_squares_upper(np.abs(X).ravel())
        got = entry_squares_upper(X)
        assert type(got) is float and got == want


def test_entry_squares_upper_bounds_the_exact_sum_of_squares():
    rng = np.random.default_rng(12)
    for X in _arrays(rng):
        exact = sum((Fraction(float(v)) ** 2 for v in X.ravel()), Fraction(0))
        got = entry_squares_upper(X)
        assert Fraction(got) >= exact
        if X.size:
            assert got > 0.0
        else:
            assert got == 0.0
