"""arrays: read-only copies, bit-exact matrix JSON, strict-JSON conversion."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from obscert.arrays import frozen, frozen_or_none, json_safe, matrix_from_json, matrix_to_json

SPECIAL = [0.0, -0.0, 5e-324, -5e-324, 2.2250738585072014e-308, 2.225073858507201e-308,
           1.7976931348623157e308, -1.7976931348623157e308, 0.1, 1.0 / 3.0, 1e-300, 2.0**60]


def _same_bits(a, b) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.dtype == b.dtype and a.tobytes() == b.tobytes()


# ----------------------------------------------------------------------------- frozen
def test_frozen_is_a_read_only_copy():
    src = np.arange(6.0).reshape(2, 3)
    out = frozen(src)
    assert not out.flags.writeable and out.flags.c_contiguous
    assert not np.shares_memory(out, src)
    with pytest.raises(ValueError):
        out[0, 0] = 1.0
    src[0, 0] = 42.0
    assert out[0, 0] == 0.0
    assert src.flags.writeable  # the caller's array is untouched


def test_frozen_of_a_view_and_of_nested_lists():
    src = np.arange(16.0).reshape(4, 4)
    view = src[::2, 1::2]
    out = frozen(view)
    assert out.flags.c_contiguous and not out.flags.writeable
    assert np.array_equal(out, [[1.0, 3.0], [9.0, 11.0]]) and not np.shares_memory(out, src)
    lst = [[1, 2], [3, 4]]
    out = frozen(lst, dtype=float)
    assert out.dtype == np.float64 and not out.flags.writeable
    lst[0][0] = 9
    assert out[0, 0] == 1.0


def test_frozen_or_none():
    assert frozen_or_none(None) is None
    out = frozen_or_none([1.0, 2.0], complex)
    assert out.dtype == np.complex128 and not out.flags.writeable


# ----------------------------------------------------------------------------- matrix JSON
def test_special_values_round_trip_to_the_bit():
    a = np.array(SPECIAL).reshape(3, 4)
    enc = matrix_to_json(a)
    assert enc["shape"] == [3, 4] and enc["complex"] is False
    assert all(isinstance(h, str) for h in enc["hex"])
    back = matrix_from_json(json.loads(json.dumps(enc, allow_nan=False)))
    assert _same_bits(back, a)
    assert np.signbit(back[0, 1]) and back[0, 2] == 5e-324


def test_complex_round_trip_to_the_bit_including_signed_zeros():
    a = np.array([[complex(-0.0, 0.0), complex(0.0, -0.0)],
                  [complex(5e-324, -1.7976931348623157e308), complex(1 / 3, 0.1)]])
    enc = matrix_to_json(a)
    assert enc["complex"] is True and all(len(pair) == 2 for pair in enc["hex"])
    back = matrix_from_json(json.loads(json.dumps(enc, allow_nan=False)))
    assert back.dtype == np.complex128
    assert _same_bits(back, a)
    assert np.signbit(back[0, 0].real) and np.signbit(back[0, 1].imag)


@pytest.mark.parametrize("shape", [(0,), (3,), (2, 0), (0, 3), (1, 1), (2, 3, 2)])
def test_shapes_round_trip(shape):
    a = np.arange(float(np.prod(shape))).reshape(shape) - 1.5
    back = matrix_from_json(matrix_to_json(a))
    assert back.shape == shape and _same_bits(back, a)


def test_scalar_array_and_none():
    back = matrix_from_json(matrix_to_json(np.float64(-0.0)))
    assert back.shape == () and np.signbit(back)
    assert matrix_to_json(None) is None and matrix_from_json(None) is None


def test_non_finite_entries_survive_as_hex_strings():
    a = np.array([np.inf, -np.inf, np.nan])
    enc = matrix_to_json(a)
    json.dumps(enc, allow_nan=False)  # strict JSON: every entry is a string
    back = matrix_from_json(enc)
    assert back[0] == np.inf and back[1] == -np.inf and np.isnan(back[2])


def test_integer_input_is_encoded_as_float():
    back = matrix_from_json(matrix_to_json(np.array([[1, -2], [3, 2**53]])))
    assert back.dtype == np.float64 and np.array_equal(back, [[1.0, -2.0], [3.0, 2.0**53]])


@settings(max_examples=100, deadline=None)
@given(hnp.arrays(np.float64, hnp.array_shapes(min_dims=1, max_dims=3, min_side=0, max_side=5),
                  elements=st.floats(allow_nan=False, allow_subnormal=True, width=64)))
def test_random_real_arrays_round_trip(a):
    back = matrix_from_json(json.loads(json.dumps(matrix_to_json(a), allow_nan=False)))
    assert _same_bits(back, a)


@settings(max_examples=100, deadline=None)
@given(hnp.arrays(np.complex128, hnp.array_shapes(min_dims=1, max_dims=2, min_side=1, max_side=4),
                  elements=st.complex_numbers(allow_nan=False, allow_infinity=False, width=128)))
def test_random_complex_arrays_round_trip(a):
    back = matrix_from_json(json.loads(json.dumps(matrix_to_json(a), allow_nan=False)))
    assert _same_bits(back, a)


# ----------------------------------------------------------------------------- json_safe
def test_json_safe_non_finite_floats_become_strings_recursively():
    data = {"a": math.inf, "b": [-math.inf, (math.nan, 1.5)], 3: {"deep": [[math.inf]]},
            "ok": 2.0, "s": "text", "n": None, "t": True}
    out = json_safe(data)
    assert out == {"a": "inf", "b": ["-inf", ["nan", 1.5]], "3": {"deep": [["inf"]]},
                   "ok": 2.0, "s": "text", "n": None, "t": True}
    assert json.loads(json.dumps(out, allow_nan=False)) == out


def test_json_safe_numpy_scalars_become_python_numbers():
    out = json_safe({"f64": np.float64(1.25), "f32": np.float32(0.5), "i": np.int64(-3),
                     "u": np.uint8(7), "b": np.bool_(False),
                     "nf": np.float64(np.inf), "nf32": np.float32(-np.inf), "nn": np.float32(np.nan),
                     "list": [np.float64(np.nan), np.int32(2)]})
    assert type(out["f64"]) is float and out["f64"] == 1.25
    assert type(out["f32"]) is float and out["f32"] == 0.5
    assert type(out["i"]) is int and out["i"] == -3
    assert type(out["u"]) is int and out["u"] == 7
    assert type(out["b"]) is bool and out["b"] is False
    assert out["nf"] == "inf" and out["nf32"] == "-inf" and out["nn"] == "nan"
    assert out["list"] == ["nan", 2] and type(out["list"][1]) is int
    json.dumps(out, allow_nan=False)


def test_json_safe_leaves_finite_python_data_alone():
    data = {"x": [1, 2.5, -0.0, "inf"], "y": {"z": 1e308}}
    assert json_safe(data) == data
    assert math.copysign(1.0, json_safe(-0.0)) == -1.0


@settings(max_examples=100, deadline=None)
@given(st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-2**60, 2**60), st.text(max_size=5),
              st.floats(allow_nan=True, allow_infinity=True),
              st.floats(allow_nan=True, allow_infinity=True).map(np.float64),
              st.floats(allow_nan=True, allow_infinity=True, width=32).map(np.float32),
              st.integers(-2**31, 2**31 - 1).map(np.int64)),
    lambda children: st.one_of(st.lists(children, max_size=4),
                               st.lists(children, max_size=4).map(tuple),
                               st.dictionaries(st.one_of(st.text(max_size=3), st.integers(0, 9)),
                                               children, max_size=4)),
    max_leaves=20))
@pytest.mark.slow
def test_json_safe_output_is_always_strict_json(obj):
    json.dumps(json_safe(obj), allow_nan=False)


def test_frozen_arrays_cannot_be_made_writeable_again():
    a = frozen(np.arange(4.0).reshape(2, 2))
    with pytest.raises(ValueError):
        a.setflags(write=True)
    with pytest.raises(ValueError):
        a[0, 0] = 1.0


def test_json_safe_arrays_and_complex_numbers():
    out = json_safe({"a": np.array([[1.0, np.inf], [np.nan, -0.5]]), "z": 1 + 2j,
                     "w": np.complex128(-1j), "v": np.array([1 + 1j])})
    assert out == {"a": [[1.0, "inf"], ["nan", -0.5]], "z": [1.0, 2.0], "w": [-0.0, -1.0],
                   "v": [[1.0, 1.0]]}
    json.dumps(out, allow_nan=False)
