"""Tests of obscert.distance.pair: the exactly scaled (balanced, shifted) pair."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest

from obscert.distance.pair import (
    check_bound_pair,
    check_search_budget,
    pair_from_scales,
    plain_rate,
    scaled_pair,
    shift_error_bound,
    shifted_matrix,
)
from obscert.errors import ModelError
from obscert.testing.planted import planted_system


def _system(seed: int = 0):
    return planted_system(6, [-0.5, 0.2], p=2, spread=1e3, rng=np.random.default_rng(seed)).system


@pytest.mark.parametrize("discrete", [False, True])
def test_the_scaled_pair_is_the_exact_rescaling(discrete: bool) -> None:
    sys = _system()
    pair = scaled_pair(sys.A, sys.C, discrete=discrete)
    d, e, tau = (np.asarray(pair.state_scale), np.asarray(pair.output_scale), pair.time_scale)
    assert tau == 1.0 if discrete else math.frexp(tau)[0] == 0.5  # a power of two
    for i in range(sys.n):
        for j in range(sys.n):  # A_s = D^-1 A D / tau, entry by entry, in exact rationals
            want = Fraction(sys.A[i, j]) * Fraction(d[j]) / Fraction(d[i]) / Fraction(tau)
            assert Fraction(float(pair.A[i, j])) == want
    for i in range(sys.p):
        for j in range(sys.n):
            want = Fraction(sys.C[i, j]) * Fraction(d[j]) / Fraction(e[i]) / Fraction(tau)
            assert Fraction(float(pair.C[i, j])) == want
    nu = float(np.linalg.norm(np.vstack([pair.A, pair.C]), 2))
    assert pair.norm_lower <= nu <= pair.norm_upper


def test_stored_scales_rebuild_the_same_pair() -> None:
    sys = _system(1)
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    again = pair_from_scales(sys.A, sys.C, pair.state_scale, pair.output_scale, pair.time_scale,
                             discrete=False)
    assert np.array_equal(again.A, pair.A) and np.array_equal(again.C, pair.C)
    with pytest.raises(ModelError):  # a scale that is not a power of two is refused
        pair_from_scales(sys.A, sys.C, np.asarray(pair.state_scale) * 3.0, pair.output_scale,
                         pair.time_scale, discrete=False)


def test_the_shift_and_its_rounding_bound() -> None:
    sys = _system(2)
    assert plain_rate(0.0, False) and plain_rate(1.0, True) and not plain_rate(0.1, False)
    S = shifted_matrix(sys.A, 0.1, False)
    pair = scaled_pair(S, sys.C, discrete=False)
    err = shift_error_bound(sys.A, S, 0.1, pair)
    # the exact diagonal error of fl(A + a I), in balanced coordinates (unchanged by D)
    exact = max(abs(Fraction(float(S[i, i])) - Fraction(sys.A[i, i]) - Fraction(0.1))
                for i in range(sys.n))
    assert err >= float(exact) and err < 1e-12 * (1.0 + float(np.max(np.abs(sys.A))))
    assert shift_error_bound(sys.A, sys.A, 0.0, scaled_pair(sys.A, sys.C, discrete=False)) == 0.0


def test_global_bound_arguments_are_checked_in_one_place():
    sys = _system()
    pair = scaled_pair(sys.A, sys.C, discrete=False)
    check_bound_pair(pair, 0.5, "a covering bound")          # accepted
    check_search_budget(0.25, 10)
    with pytest.raises(ModelError, match="pair must be a ScaledPair, found tuple"):
        check_bound_pair((sys.A, sys.C), 0.5, "a covering bound")  # type: ignore[arg-type]
    for bad in (-1.0, math.inf, math.nan, True, "1"):
        with pytest.raises(ModelError, match="upper_abs must be a finite nonnegative"):
            check_bound_pair(pair, bad, "a covering bound")  # type: ignore[arg-type]
    for bad in (0.0, 1.0, True, "0.5"):
        with pytest.raises(ModelError, match=r"target_ratio must be a number in \(0, 1\)"):
            check_search_budget(bad, 10)  # type: ignore[arg-type]
    for bad in (0, -5, True, 2.0):
        with pytest.raises(ModelError, match="max_evaluations must be a positive integer"):
            check_search_budget(0.5, bad)  # type: ignore[arg-type]

