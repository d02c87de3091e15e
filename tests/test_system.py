"""LinearSystem: validation, immutability, replace, fingerprint, serialisation, control interop."""

from __future__ import annotations

import dataclasses
import json
import re
import struct
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from obscert.errors import ModelError
from obscert.system import MAX_ENTRY_MAGNITUDE, LinearSystem, as_real_matrix, as_square_matrix

A2 = [[0.0, 1.0], [-2.0, -3.0]]
C2 = [[1.0, 0.0]]
B2 = [[0.0], [1.0]]
D2 = [[0.5]]


def _full(dt=None) -> LinearSystem:
    return LinearSystem(A2, C2, B=B2, D=D2, dt=dt, state_names=["pos", "vel"],
                        output_names=["y_pos"], input_names=["force"])


def _bits(x: float) -> int:
    return struct.unpack("<Q", struct.pack("<d", x))[0]


def _from_bits(b: int) -> float:
    return struct.unpack("<d", struct.pack("<Q", b))[0]


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.asarray(a, dtype="<f8"), np.asarray(b, dtype="<f8")
    return a.shape == b.shape and a.tobytes() == b.tobytes()


# ----------------------------------------------------------------------------- construction
def test_minimal_system_defaults():
    s = LinearSystem(A2, C2)
    assert (s.n, s.p, s.m) == (2, 1, 0)
    assert s.B.shape == (2, 0) and s.D.shape == (1, 0)
    assert s.dt is None and not s.discrete
    assert s.state_names == ("x0", "x1")
    assert s.output_names == ("y0",)
    assert s.input_names == ()
    assert s.A.dtype == np.float64 and s.C.dtype == np.float64
    assert np.array_equal(s.A, A2) and np.array_equal(s.C, C2)


def test_full_system_and_default_D():
    s = LinearSystem(A2, C2, B=[[0.0, 1.0], [1.0, 0.0]], dt=0.25)
    assert (s.n, s.p, s.m) == (2, 1, 2)
    assert np.array_equal(s.D, np.zeros((1, 2)))
    assert s.input_names == ("u0", "u1")
    assert s.dt == 0.25 and s.discrete
    assert "discrete" in repr(s) and "n=2" in repr(s)


def test_integer_data_becomes_float64():
    s = LinearSystem([[1, 2], [3, 4]], [[1, 0]], B=np.array([[1], [2]], dtype=np.int32))
    assert s.A.dtype == np.float64 and s.B.dtype == np.float64
    assert s.A[1, 0] == 3.0


@pytest.mark.parametrize("A, C, kwargs, pattern", [
    ([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]], [[1.0, 0.0, 0.0]], {},
     r"matrix A must be square, found shape \(2, 3\)"),
    (A2, [[1.0, 0.0, 0.0]], {}, r"matrix C must have shape \(\*, 2\), found \(1, 3\)"),
    (A2, C2, {"B": [[1.0], [2.0], [3.0]]}, r"matrix B must have shape \(2, \*\), found \(3, 1\)"),
    (A2, C2, {"B": B2, "D": [[1.0], [2.0]]}, r"matrix D must have shape \(1, 1\), found \(2, 1\)"),
    (A2, C2, {"D": [[1.0]]}, r"matrix D must have shape \(1, 0\), found \(1, 1\)"),
    ([1.0, 2.0], C2, {}, r"matrix A must be 2-D .*found 1-D array of shape \(2\)"),
    (np.zeros((2, 2, 2)), C2, {}, r"matrix A must be 2-D .*found 3-D"),
    ([], C2, {}, r"matrix A must be 2-D .*shape \(0\)"),
    (np.zeros((0, 0)), np.zeros((1, 0)), {}, r"matrix A must not be empty, found shape \(0, 0\)"),
    ([[]], [[]], {}, r"matrix A must not be empty, found shape \(1, 0\)"),
    (A2, np.zeros((0, 2)), {}, r"matrix C must not be empty, found shape \(0, 2\)"),
    (A2, C2, {"B": np.zeros((2, 0))}, r"matrix B must not be empty, found shape \(2, 0\)"),
    ([[1.0, 2.0], [3.0]], C2, {}, r"matrix A must be a rectangular .*ragged"),
    (A2, [[1.0, [2.0]]], {}, r"matrix C must be a rectangular"),
    ("1 2; 3 4", C2, {}, r"matrix A must be numeric .*found a string"),
    (b"12", C2, {}, r"matrix A must be numeric .*found a string"),
    ([["a", "b"], ["c", "d"]], C2, {}, r"matrix A must be numeric .*text entries"),
    (A2, [[1.0, "x"]], {}, r"matrix C must be numeric .*text entries"),
    ([[Fraction(1), Fraction(2)], [Fraction(3), Fraction(4)]], C2, {}, r"matrix A .*non-numeric"),
    ([[None, 1.0], [1.0, 1.0]], C2, {}, r"matrix A .*non-numeric"),
    ([[object(), 1.0], [1.0, 1.0]], C2, {}, r"matrix A .*non-numeric"),
    ([[1.0, 2.0], [3.0, 4.0 + 1e-300j]], C2, {}, r"matrix A must be real.*index \(1, 1\)"),
    (A2, np.array([[1.0, 0.0]], dtype=complex), {}, r"matrix C must be real, found complex"),
    (np.array([[1, 2], [3, 4]], dtype="datetime64[s]"), C2, {}, r"matrix A must be numeric, found dtype"),
    ([[1.0, np.nan], [0.0, 1.0]], C2, {}, r"matrix A must be finite, found nan at index \(0, 1\)"),
    (A2, [[np.inf, 0.0]], {}, r"matrix C must be finite, found inf at index \(0, 0\)"),
    (A2, C2, {"B": [[0.0], [-np.inf]]}, r"matrix B must be finite, found -inf at index \(1, 0\)"),
    ([[1.0, 0.0], [0.0, -1e308]], C2, {}, r"matrix A has an entry of magnitude 1e\+308 at index \(1, 1\)"),
    (A2, [[2.0**501, 0.0]], {},
     r"matrix C has an entry .* at index \(0, 0\); entries must be at most 3.27e\+150"),
    (A2, C2, {"B": B2, "D": [[np.nan]]}, r"matrix D must be finite, found nan at index \(0, 0\)"),
])
def test_bad_matrices_are_rejected_with_a_precise_message(A, C, kwargs, pattern):
    with pytest.raises(ModelError, match=pattern):
        LinearSystem(A, C, **kwargs)


def test_model_error_is_a_value_error():
    with pytest.raises(ValueError):
        LinearSystem([[np.nan]], [[1.0]])


@pytest.mark.parametrize("bad", [[[True, False], [False, True]], np.eye(2, dtype=bool)],
                         ids=["list", "ndarray"])
def test_boolean_matrices_are_rejected(bad):
    with pytest.raises(ModelError, match="matrix A"):
        LinearSystem(bad, C2)


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 5), p=st.integers(1, 4), m=st.integers(1, 4),
       which=st.sampled_from("ACBD"), bad=st.sampled_from([np.nan, np.inf, -np.inf]),
       data=st.data())
def test_random_non_finite_entry_is_located(n, p, m, which, bad, data):
    shapes = {"A": (n, n), "C": (p, n), "B": (n, m), "D": (p, m)}
    rng = np.random.default_rng(n * 1000 + p * 100 + m)
    mats = {k: rng.standard_normal(s) for k, s in shapes.items()}
    rows, cols = shapes[which]
    i = data.draw(st.integers(0, rows - 1), label="row")
    j = data.draw(st.integers(0, cols - 1), label="col")
    mats[which][i, j] = bad
    with pytest.raises(ModelError) as exc:
        LinearSystem(mats["A"], mats["C"], B=mats["B"], D=mats["D"])
    msg = str(exc.value)
    assert msg.startswith(f"matrix {which} must be finite")
    assert f"at index ({i}, {j})" in msg
    assert repr(float(bad)) in msg


@settings(max_examples=60, deadline=None)
@given(n=st.integers(1, 5), p=st.integers(1, 4), m=st.integers(1, 4),
       which=st.sampled_from("CBD"), delta=st.sampled_from([-1, 1, 2]), axis=st.integers(0, 1))
def test_random_wrong_shape_names_expected_and_found(n, p, m, which, delta, axis):
    shapes = {"A": (n, n), "C": (p, n), "B": (n, m), "D": (p, m)}
    # C: only its columns are prescribed; B: only its rows
    if which == "C":
        axis = 1
    if which == "B":
        axis = 0
    shape = list(shapes[which])
    shape[axis] += delta
    if shape[axis] <= 0:
        shape[axis] = shapes[which][axis] + 1
    mats = {k: np.ones(s) for k, s in shapes.items()}
    mats[which] = np.ones(shape)
    with pytest.raises(ModelError) as exc:
        LinearSystem(mats["A"], mats["C"], B=mats["B"], D=mats["D"])
    msg = str(exc.value)
    expected = {"C": f"(*, {n})", "B": f"({n}, *)", "D": f"({p}, {m})"}[which]
    assert msg.startswith(f"matrix {which} must have shape {expected}")
    assert f"found ({shape[0]}, {shape[1]})" in msg


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 6), data=st.data())
def test_random_complex_entry_is_located(n, data):
    A = np.eye(n, dtype=complex)
    i = data.draw(st.integers(0, n - 1))
    j = data.draw(st.integers(0, n - 1))
    A[i, j] += 1j
    with pytest.raises(ModelError, match=re.escape(f"matrix A must be real, found complex dtype "
                                                   f"(first nonzero imaginary part at index ({i}, {j}))")):
        LinearSystem(A, np.ones((1, n)))


def test_as_real_matrix_directly():
    out = as_real_matrix("Q", [[1, 2]], (1, 2))
    assert out.dtype == np.float64 and out.flags.writeable
    with pytest.raises(ModelError, match=r"matrix Q must have shape \(3, 3\), found \(1, 2\)"):
        as_real_matrix("Q", [[1, 2]], (3, 3))
    assert as_real_matrix("E", np.zeros((2, 0)), allow_empty=True).shape == (2, 0)


# ----------------------------------------------------------------------------- dt
@pytest.mark.parametrize("dt", [0, 0.0, -0.0, -1.0, -1e-300, np.nan, np.inf, -np.inf,
                                np.float64(np.nan), True, False, np.bool_(True), "0.1", 1j,
                                [0.1], Fraction(1, 10)],
                         ids=lambda v: repr(v))
def test_bad_dt_rejected(dt):
    with pytest.raises(ModelError, match="dt must be None"):
        LinearSystem(A2, C2, dt=dt)


@pytest.mark.parametrize("dt, expected", [(1, 1.0), (0.1, 0.1), (np.float32(0.5), 0.5),
                                          (np.int64(2), 2.0), (5e-324, 5e-324), (1e300, 1e300)])
def test_good_dt_is_a_python_float(dt, expected):
    s = LinearSystem(A2, C2, dt=dt)
    assert type(s.dt) is float and s.dt == expected and s.discrete


def test_dt_integer_overflow_is_a_model_error():
    with pytest.raises(ModelError, match="dt"):
        LinearSystem(A2, C2, dt=10**400)


# ----------------------------------------------------------------------------- names
@pytest.mark.parametrize("kwargs, pattern", [
    ({"state_names": ["a"]}, r"state_names must have 2 entries, found 1"),
    ({"state_names": ["a", "b", "c"]}, r"state_names must have 2 entries, found 3"),
    ({"state_names": ["a", "a"]}, r"state_names must be unique: 'a' appears at 0 and 1"),
    ({"state_names": ["a", 3]}, r"state_names\[1\] must be a non-empty string, found 3"),
    ({"state_names": ["", "b"]}, r"state_names\[0\] must be a non-empty string"),
    ({"state_names": "ab"}, r"state_names must be a sequence of 2 strings, found a single string"),
    ({"output_names": ["y", "z"]}, r"output_names must have 1 entries, found 2"),
    ({"output_names": [None]}, r"output_names\[0\] must be a non-empty string, found None"),
    ({"input_names": ["u"]}, r"input_names must have 0 entries, found 1"),
    ({"B": [[1.0, 0.0], [0.0, 1.0]], "input_names": ["u", "u"]},
     r"input_names must be unique: 'u' appears at 0 and 1"),
])
def test_bad_names_rejected(kwargs, pattern):
    with pytest.raises(ModelError, match=pattern):
        LinearSystem(A2, C2, **kwargs)


def test_names_from_any_iterable_are_stored_as_tuples():
    s = LinearSystem(A2, C2, state_names=(nm for nm in ["p", "v"]), output_names=["y"],
                     input_names=[])
    assert s.state_names == ("p", "v") and s.output_names == ("y",) and s.input_names == ()


# ----------------------------------------------------------------------------- immutability
def test_arrays_are_read_only_copies():
    A = np.array(A2)
    s = LinearSystem(A, C2, B=B2, D=D2)
    for mat in (s.A, s.B, s.C, s.D):
        assert not mat.flags.writeable
        with pytest.raises(ValueError):
            mat[0, 0] = 42.0
        assert not np.shares_memory(mat, A)
    A[0, 0] = 99.0
    assert s.A[0, 0] == 0.0


@pytest.mark.parametrize("attr", ["A", "B", "C", "D", "dt", "state_names", "output_names",
                                  "input_names"])
def test_attributes_cannot_be_set_or_deleted(attr):
    s = _full()
    with pytest.raises(dataclasses.FrozenInstanceError):
        setattr(s, attr, None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        delattr(s, attr)
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.new_attribute = 1  # type: ignore[attr-defined]


def test_equality_is_identity():
    a, b = _full(), _full()
    assert a == a and a != b
    assert a.fingerprint() == b.fingerprint()


# ----------------------------------------------------------------------------- replace
def test_replace_keeps_everything_else_and_leaves_the_original_alone():
    s = _full()
    r = s.replace(dt=0.5)
    assert r is not s and r.dt == 0.5 and s.dt is None
    for k in ("A", "B", "C", "D"):
        assert _same_bits(getattr(r, k), getattr(s, k))
    assert (r.state_names, r.output_names, r.input_names) == (s.state_names, s.output_names,
                                                              s.input_names)
    back = r.replace(dt=None)
    assert back.fingerprint() == s.fingerprint()


def test_replace_B_by_none_resets_D_and_input_names():
    r = _full().replace(B=None)
    assert r.m == 0 and r.B.shape == (2, 0) and r.D.shape == (1, 0) and r.input_names == ()
    assert r.state_names == ("pos", "vel") and r.output_names == ("y_pos",)


def test_replace_B_with_other_column_count_resets_D_and_input_names():
    r = _full().replace(B=[[1.0, 0.0], [0.0, 1.0]])
    assert r.m == 2
    assert np.array_equal(r.D, np.zeros((1, 2)))
    assert r.input_names == ("u0", "u1")


def test_replace_B_with_same_column_count_keeps_D_and_input_names():
    r = _full().replace(B=[[2.0], [3.0]])
    assert np.array_equal(r.B, [[2.0], [3.0]])
    assert np.array_equal(r.D, D2) and r.input_names == ("force",)


def test_replace_B_and_D_together_uses_the_given_ones():
    r = _full().replace(B=[[1.0, 0.0], [0.0, 1.0]], D=[[1.0, 2.0]], input_names=["a", "b"])
    assert np.array_equal(r.D, [[1.0, 2.0]]) and r.input_names == ("a", "b")


def test_replace_adds_inputs_to_an_input_free_system():
    r = LinearSystem(A2, C2, state_names=["p", "v"]).replace(B=B2)
    assert r.m == 1 and np.array_equal(r.D, [[0.0]]) and r.input_names == ("u0",)
    assert r.state_names == ("p", "v")


def test_replace_C_with_other_row_count_resets_D_and_output_names():
    r = _full().replace(C=[[1.0, 0.0], [0.0, 1.0]])
    assert r.p == 2
    assert np.array_equal(r.D, np.zeros((2, 1)))
    assert r.output_names == ("y0", "y1")
    assert r.input_names == ("force",) and np.array_equal(r.B, B2)


def test_replace_C_with_same_row_count_keeps_D_and_output_names():
    r = _full().replace(C=[[0.0, 1.0]])
    assert np.array_equal(r.D, D2) and r.output_names == ("y_pos",)


def test_replace_is_validated():
    with pytest.raises(ModelError, match="matrix A must be finite"):
        _full().replace(A=[[np.nan, 0.0], [0.0, 1.0]])
    with pytest.raises(ModelError, match="dt must be None"):
        _full().replace(dt=0.0)
    with pytest.raises(ModelError, match="matrix B must be a rectangular"):
        _full().replace(B=[[1.0], [1.0, 2.0]])
    with pytest.raises(TypeError):
        _full().replace(E=[[1.0]])


# ----------------------------------------------------------------------------- fingerprint
def test_fingerprint_is_stable_and_data_based():
    a = LinearSystem([[1, 2], [3, 4]], [[1, 0]], dt=1)
    b = LinearSystem(np.array([[1.0, 2.0], [3.0, 4.0]]), np.array([[1.0, 0.0]]), dt=1.0)
    assert a.fingerprint() == b.fingerprint() == a.fingerprint()
    assert re.fullmatch(r"[0-9a-f]{64}", a.fingerprint())


@settings(max_examples=80, deadline=None)
@given(which=st.sampled_from("ACBD"), data=st.data(),
       bit=st.one_of(st.integers(0, 51), st.just(63)))
def test_fingerprint_changes_when_one_bit_changes(which, bit, data):
    rng = np.random.default_rng(bit)
    mats = {"A": rng.standard_normal((3, 3)), "C": rng.standard_normal((2, 3)),
            "B": rng.standard_normal((3, 2)), "D": rng.standard_normal((2, 2))}
    base = LinearSystem(mats["A"], mats["C"], B=mats["B"], D=mats["D"], dt=0.1)
    rows, cols = mats[which].shape
    i = data.draw(st.integers(0, rows - 1))
    j = data.draw(st.integers(0, cols - 1))
    flipped = {k: v.copy() for k, v in mats.items()}
    flipped[which][i, j] = _from_bits(_bits(mats[which][i, j]) ^ (1 << bit))
    other = LinearSystem(flipped["A"], flipped["C"], B=flipped["B"], D=flipped["D"], dt=0.1)
    assert other.fingerprint() != base.fingerprint()


def test_fingerprint_distinguishes_signed_zero_dt_and_shapes():
    s = LinearSystem(A2, C2)
    assert s.fingerprint() != LinearSystem([[0.0, 1.0], [-2.0, -3.0]], [[1.0, -0.0]]).fingerprint()
    assert s.fingerprint() != s.replace(dt=1.0).fingerprint()
    d1 = s.replace(dt=0.1)
    assert d1.fingerprint() != s.replace(dt=float(np.nextafter(0.1, 1.0))).fingerprint()
    assert d1.fingerprint() == s.replace(dt=0.1).fingerprint()
    # an explicit zero input is not "no input"
    assert s.fingerprint() != s.replace(B=[[0.0], [0.0]]).fingerprint()


# ----------------------------------------------------------------------------- to_dict / from_dict
SPECIAL = [-0.0, 5e-324, 2.2250738585072014e-308, 2.0**500, -(2.0**500),  # the largest accepted
           0.1, 1.0 / 3.0, -2.0**-1074]


def test_to_dict_is_strict_json_and_round_trips_to_the_bit():
    A = np.array(SPECIAL[:4] + SPECIAL[4:8] + [1.0]).reshape(3, 3)
    s = LinearSystem(A, [[-0.0, 1.0, 5e-324]], B=[[1.0], [-0.0], [1e-310]], D=[[-0.0]],
                     dt=0.1, state_names=["a", "b", "c"], output_names=["o"],
                     input_names=["i"])
    text = json.dumps(s.to_dict(), allow_nan=False)
    back = LinearSystem.from_dict(json.loads(text))
    for k in ("A", "B", "C", "D"):
        assert _same_bits(getattr(back, k), getattr(s, k)), k
    assert back.dt == s.dt and type(back.dt) is float
    assert (back.state_names, back.output_names, back.input_names) == (
        s.state_names, s.output_names, s.input_names)
    assert back.fingerprint() == s.fingerprint()
    assert back.to_dict() == s.to_dict()
    assert np.signbit(back.D[0, 0]) and np.signbit(back.C[0, 0])


def test_to_dict_of_continuous_input_free_system():
    s = LinearSystem(A2, C2)
    d = s.to_dict()
    assert d["B"] is None and d["D"] is None and d["dt"] is None and d["input_names"] == []
    assert d["fingerprint"] == s.fingerprint()
    back = LinearSystem.from_dict(json.loads(json.dumps(d)))
    assert back.m == 0 and back.dt is None and back.fingerprint() == s.fingerprint()


def test_unbounded_magnitude_outside_systems():
    # the verification primitives take any finite matrix; only a LinearSystem is bounded
    assert as_real_matrix("M", [[1e300]])[0, 0] == 1e300
    with pytest.raises(ModelError, match="matrix M has an entry of magnitude 1e\\+300"):
        as_real_matrix("M", [[1e300]], max_magnitude=1e10)


@settings(max_examples=50, deadline=None)
@given(n=st.integers(1, 4), p=st.integers(1, 3), m=st.integers(0, 3),
       discrete=st.booleans(), data=st.data())
def test_random_systems_round_trip_to_the_bit(n, p, m, discrete, data):
    fl = st.floats(min_value=-MAX_ENTRY_MAGNITUDE, max_value=MAX_ENTRY_MAGNITUDE,
                   allow_subnormal=True, width=64)

    def mat(r, c):
        return np.array(data.draw(st.lists(fl, min_size=r * c, max_size=r * c)),
                        dtype=float).reshape(r, c)

    A, C = mat(n, n), mat(p, n)
    B, D = (mat(n, m), mat(p, m)) if m else (None, None)
    dt = data.draw(st.floats(min_value=5e-324, max_value=1e300)) if discrete else None
    s = LinearSystem(A, C, B=B, D=D, dt=dt)
    back = LinearSystem.from_dict(json.loads(json.dumps(s.to_dict(), allow_nan=False)))
    for k in ("A", "B", "C", "D"):
        assert _same_bits(getattr(back, k), getattr(s, k)), k
    assert back.dt == s.dt
    assert back.fingerprint() == s.fingerprint()


def test_from_dict_rejects_a_corrupt_dictionary():
    d = _full().to_dict()
    d["A"]["hex"][0] = (1.0).hex()
    with pytest.raises(ModelError, match="fingerprint does not match"):
        LinearSystem.from_dict(d)
    d = _full().to_dict()
    d["dt"] = (0.5).hex()
    with pytest.raises(ModelError, match="fingerprint does not match"):
        LinearSystem.from_dict(d)
    d = _full().to_dict()
    del d["fingerprint"]
    assert LinearSystem.from_dict(d).fingerprint() == _full().fingerprint()


# ----------------------------------------------------------------------------- python-control
control = pytest.importorskip("control")


@pytest.mark.parametrize("dt", [None, 0.01])
def test_to_control_and_back(dt):
    s = _full(dt)
    ss = s.to_control()
    assert isinstance(ss, control.StateSpace)
    assert np.array_equal(ss.A, s.A) and np.array_equal(ss.B, s.B)
    assert np.array_equal(ss.C, s.C) and np.array_equal(ss.D, s.D)
    assert ss.dt == (0 if dt is None else dt)
    assert list(ss.state_labels) == ["pos", "vel"]
    assert list(ss.output_labels) == ["y_pos"] and list(ss.input_labels) == ["force"]
    back = LinearSystem.from_control(ss)
    assert back.fingerprint() == s.fingerprint()
    assert back.dt == dt
    assert (back.state_names, back.output_names, back.input_names) == (
        s.state_names, s.output_names, s.input_names)


@pytest.mark.parametrize("dt", [0, 0.2])
def test_from_control_and_back(dt):
    ss = control.ss([[-1.0, 0.5], [0.0, -2.0]], [[1.0], [1.0]], [[1.0, 1.0]], [[0.0]], dt,
                    states=["s1", "s2"], outputs=["o"], inputs=["i"])
    s = LinearSystem.from_control(ss)
    assert s.dt == (None if dt == 0 else dt)
    assert s.state_names == ("s1", "s2") and s.output_names == ("o",) and s.input_names == ("i",)
    again = s.to_control()
    for k in "ABCD":
        assert np.array_equal(getattr(again, k), getattr(ss, k))
    assert again.dt == ss.dt
    assert list(again.state_labels) == list(ss.state_labels)


def test_to_control_without_inputs_needs_zero_input():
    s = LinearSystem(A2, C2, dt=0.5)
    with pytest.raises(ModelError, match="no inputs.*zero_input=True"):
        s.to_control()
    with pytest.raises(ModelError, match="zero_input"):
        s.to_control(zero_input=False)
    ss = s.to_control(zero_input=True)
    assert np.array_equal(ss.B, np.zeros((2, 1))) and np.array_equal(ss.D, np.zeros((1, 1)))
    assert list(ss.input_labels) == ["u_zero"] and ss.dt == 0.5
    assert np.array_equal(ss.A, s.A) and np.array_equal(ss.C, s.C)
    # back in obscert the zero input is an explicit (zero) input column
    back = LinearSystem.from_control(ss)
    assert back.m == 1 and back.input_names == ("u_zero",) and np.array_equal(back.B, [[0.0], [0.0]])
    assert back.replace(B=None).fingerprint() == s.fingerprint()


def test_zero_input_is_ignored_for_a_system_with_inputs():
    s = _full()
    ss = s.to_control(zero_input=True)
    assert np.array_equal(ss.B, s.B) and list(ss.input_labels) == ["force"]


def test_from_control_rejects_unspecified_sample_time_and_non_statespace():
    ss = control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], True)
    with pytest.raises(ModelError, match="dt=True"):
        LinearSystem.from_control(ss)
    with pytest.raises(ModelError, match="from_control expects a control.StateSpace, found TransferFunction"):
        LinearSystem.from_control(control.tf([1.0], [1.0, 1.0]))
    with pytest.raises(ModelError, match="found ndarray"):
        LinearSystem.from_control(np.eye(2))


def test_from_control_keeps_python_control_default_labels():
    ss = control.ss([[0.5, 0.0], [0.0, 1.0]], [[1.0], [0.0]], [[1.0, 0.0]], [[0.0]], 0.1)
    s = LinearSystem.from_control(ss)
    assert s.n == 2 and s.dt == 0.1
    assert s.state_names == tuple(ss.state_labels)
    assert s.output_names == tuple(ss.output_labels) and s.input_names == tuple(ss.input_labels)


def test_stored_matrices_cannot_be_made_writeable():
    s = LinearSystem(A2, C2)
    for M in (s.A, s.B, s.C, s.D):
        with pytest.raises(ValueError):
            M.setflags(write=True)


# ----------------------------------------------------------------------------- problem files
@pytest.mark.parametrize("dt", [None, 0.01])
def test_to_toml_round_trips_bit_for_bit(dt):
    from obscert.problems import parse_problem

    rng = np.random.default_rng(7)
    A = rng.standard_normal((4, 4)) * np.array([1e-7, 1.0, 10.0, 3.3])
    A[1, 2] = 0.0
    A[0, 3] = -0.0
    s = LinearSystem(A, rng.standard_normal((2, 4)), B=rng.standard_normal((4, 1)), dt=dt,
                     state_names=["dv_N", "x[1]", "phi E", "7"], output_names=["y_a", "y.b"],
                     input_names=["u"])
    back = parse_problem(s.to_toml("round-trip", source="test")).system
    assert back.fingerprint() == s.fingerprint()
    assert (back.state_names, back.output_names, back.input_names, back.dt) == (
        s.state_names, s.output_names, s.input_names, s.dt)


def test_to_toml_writes_only_nonzero_entries_by_name():
    s = LinearSystem([[0.0, 1.0], [0.0, 0.0]], [[1.0, 0.0]], state_names=["pos", "vel"],
                     output_names=["gps"])
    text = s.to_toml("dbl")
    assert "pos.vel = 1.0" in text and "gps.pos = 1.0" in text and "vel.pos" not in text
    assert "input_names" not in text and "[system.B]" not in text


def test_as_square_matrix_names_the_matrix_and_its_shape():
    out = as_square_matrix("F", [[1, 2], [3, 4]])
    assert out.dtype == np.float64 and out.shape == (2, 2)
    with pytest.raises(ModelError, match=r"matrix F must be square, found shape \(2, 3\)"):
        as_square_matrix("F", np.ones((2, 3)))
    with pytest.raises(ModelError, match="matrix F"):   # what as_real_matrix refuses
        as_square_matrix("F", [[1.0, np.nan], [0.0, 1.0]])


def test_functions_taking_a_state_matrix_refuse_a_rectangular_one():
    from obscert.distance.pair import scaled_pair
    from obscert.lmi.detectability import detectability_lmi
    from obscert.verify.inputs import state_space

    A, C = np.ones((3, 2)), np.ones((1, 3))
    for call in (lambda: scaled_pair(A, C, discrete=False), lambda: detectability_lmi(A, C),
                 lambda: state_space(A, C)):
        with pytest.raises(ModelError, match=r"matrix A must be square, found shape \(3, 2\)"):
            call()
