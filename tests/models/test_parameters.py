"""models.parameters: the checks every builder applies to its keyword arguments."""

from __future__ import annotations

import math

import numpy as np
import pytest

from obscert.errors import ModelError
from obscert.models.parameters import vector_value


@pytest.mark.parametrize("value", [[0.5, -2, 1e-300], (0.5, -2, 1e-300),
                                   np.array([0.5, -2.0, 1e-300]), [np.float64(0.5), -2, 1e-300]])
def test_vector_reads_plain_numbers_like_arrays(value):
    out = vector_value("alpha", value, 3)
    assert out.dtype == np.float64 and out.shape == (3,)
    np.testing.assert_array_equal(out, [0.5, -2.0, 1e-300])


@pytest.mark.parametrize("value, message", [
    ([0.1, math.inf, 0.2], r"alpha\[1\]"), ((0.1, math.nan, 0.2), r"alpha\[1\]"),
    (np.array([0.1, 0.2, -math.inf]), r"alpha\[2\]"), (np.zeros(4), "sequence of 3"),
    ([0.1, True, 0.2], r"alpha\[1\]"), ([0.1, 0.2], "sequence of 3"), ([0.1, "x", 0.2], r"alpha\[1\]"),
])
def test_vector_names_the_bad_entry(value, message):
    with pytest.raises(ModelError, match=message):
        vector_value("alpha", value, 3)


def test_vector_keeps_infinite_entries_where_allowed():
    np.testing.assert_array_equal(vector_value("tau", [1.0, math.inf, 2], 3, allow_inf=True),
                                  [1.0, math.inf, 2.0])


def test_vector_returns_a_copy_of_a_float_array():
    value = np.array([0.5, -2.0, 3.0])
    out = vector_value("alpha", value, 3)
    np.testing.assert_array_equal(out, value)
    out[0] = 9.0
    assert value[0] == 0.5
