"""Problem files: schema validation (golden error messages) and loading.

The line search of error messages is tested in tests/problems/test_schema.py, the
``[expect]`` checks in tests/problems/test_expectations.py.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from obscert.errors import ProblemFileError
from obscert.models import BUILDERS, single_channel_augmented
from obscert.problems import (
    check_expectations,
    load_problem,
    parse_problem,
)
from obscert.structure import observability
from obscert.testing.planted import planted_system

DATA = Path(__file__).resolve().parents[1] / "data" / "problems"
INVALID = sorted((DATA / "invalid").glob("*.toml"))


# --------------------------------------------------------------------------- invalid files
@pytest.mark.parametrize("path", INVALID, ids=lambda p: p.stem)
def test_invalid_file_gives_golden_message(path: Path) -> None:
    golden = path.with_suffix(".expected").read_text(encoding="utf-8").strip()
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    exc = info.value
    assert str(exc) == golden.replace("{file}", str(path))
    assert exc.file == str(path)
    assert isinstance(exc, ValueError)
    # the golden text names the key (all but the syntax error) and the line where found
    if exc.key is not None:
        assert f"key '{exc.key}'" in golden
    if exc.line is not None:
        assert golden.startswith(f"{{file}}:{exc.line}")


def test_every_invalid_file_has_a_golden_message() -> None:
    assert len(INVALID) >= 20
    for path in INVALID:
        assert path.with_suffix(".expected").is_file(), path


def test_syntax_error_line_comes_from_tomllib() -> None:
    with pytest.raises(ProblemFileError) as info:
        parse_problem('[problem]\nname = "x"\n\n[model]\nbuilder = \n')
    assert info.value.line == 5
    assert info.value.file is None
    assert str(info.value).startswith("TOML syntax error")


def test_syntax_error_at_end_of_document_names_the_last_line() -> None:
    # tomllib reports "(at end of document)" without a line; the error had none
    with pytest.raises(ProblemFileError) as info:
        parse_problem('[problem]\nname = "x"\n[model]\nbuilder =')
    assert info.value.line == 4 and "at end of document" in str(info.value)
    with pytest.raises(ProblemFileError) as info:
        parse_problem('[problem]\nname = "x\n')
    assert info.value.line == 2


def test_wrong_matrix_shape_against_other_matrices() -> None:
    text = '[problem]\nname = "x"\n[system]\nA = [[0.0]]\nC = [[1.0]]\nB = [[1.0, 2.0]]\nD = [[1.0]]\n'
    with pytest.raises(ProblemFileError) as info:
        parse_problem(text)
    assert info.value.key == "system.D" and info.value.line == 7
    assert "matrix D must have shape (1, 2)" in str(info.value)


# --------------------------------------------------------------------------- valid files
def test_builder_problem_loads_options_and_system() -> None:
    text = """
[problem]
name = "c2"
source = "seed"
[model]
builder = "single_channel_augmented"
params = { alpha_gyro = -0.001, alpha_accel = -0.001 }
[tolerances]
rank_rtol = 1e-10
stability_atol = 0
[certify]
exact = true
decay_rate = 1
method = "lyapunov"
[expect]
rank = 4
unobservable_states = ["d_w", "alpha", "d_omega"]
min_decay_rate = 0
paper_claim = "rank 4"
"""
    prob = parse_problem(text, path="c2.toml")
    assert prob.name == "c2" and prob.source == "seed" and prob.path == Path("c2.toml")
    assert prob.builder == "single_channel_augmented"
    assert dict(prob.params) == {"alpha_gyro": -0.001, "alpha_accel": -0.001}
    assert prob.system.fingerprint() == single_channel_augmented(-0.001, -0.001).fingerprint()
    assert prob.tolerances.rank_rtol == 1e-10 and prob.tolerances.stability_atol == 0.0
    assert prob.certify.exact is True and prob.certify.method == "lyapunov"
    assert isinstance(prob.certify.decay_rate, float) and prob.certify.decay_rate == 1.0
    assert prob.expect.rank == 4
    assert prob.expect.unobservable_states == frozenset({"alpha", "d_omega", "d_w"})
    assert isinstance(prob.expect.min_decay_rate, float)
    assert prob.expect.paper_claim == "rank 4" and not prob.expect.empty
    assert prob.raw["model"]["builder"] == "single_channel_augmented"
    with pytest.raises(TypeError):
        prob.raw["model"] = {}  # type: ignore[index]


def test_toml_inf_reaches_the_builder() -> None:
    text = '[problem]\nname = "n"\n[model]\nbuilder = "ned15"\nparams = { latitude = 0.5, tau_gyro = inf }\n'
    prob = parse_problem(text)
    assert np.all(prob.system.A[9:12, 9:12] == 0.0)


def test_planted_explicit_systems_round_trip_exactly(tmp_path: Path) -> None:
    rng = np.random.default_rng(20240611)
    for trial in range(4):
        planted = planted_system(6, [-0.3, -2.0], spread=1e4, rng=rng)
        sys_ = planted.system

        def rows(M: np.ndarray) -> str:
            return "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in r) + "]" for r in M) + "]"

        path = tmp_path / f"planted{trial}.toml"
        path.write_text(f'[problem]\nname = "planted{trial}"\n[system]\nA = {rows(sys_.A)}\n'
                        f'C = {rows(sys_.C)}\n[expect]\nrank = {planted.rank}\n', encoding="utf-8")
        prob = load_problem(path)
        assert prob.system.fingerprint() == sys_.fingerprint()  # bit-exact matrices
        assert prob.builder is None and dict(prob.params) == {}
        results = check_expectations(prob, observability(prob.system))
        assert [r.ok for r in results] == [True]


def test_builder_registry_is_what_problem_files_accept() -> None:
    for name in BUILDERS:
        text = f'[problem]\nname = "x"\n[model]\nbuilder = "{name}"\nparams = {{ nonsense = 1 }}\n'
        with pytest.raises(ProblemFileError, match=f"builder '{name}' has no parameter 'nonsense'"):
            parse_problem(text)


# --------------------------------------------------------------------------- hostile values
# Each case was an internal error (exit 5) or an unnamed key before the loader checked it;
# (case, text, key, line, fragment of the message).
_HEAD = '[problem]\nname = "x"\n'
_SYS = '[system]\nA = [[-1.0, 0.0], [1.0, -2.0]]\nC = [[1.0, 0.0]]\n'
_MODEL = '[model]\nbuilder = "{}"\nparams = {{ {} }}\n'
_HOSTILE = [
    # tomllib accepts integers of any size; TOML 1.0 allows 64 bits (was OverflowError)
    ("integer-beyond-int64-tolerance", _HEAD + _SYS + "[tolerances]\nrank_rtol = " + "9" * 400 + "\n",
     "tolerances.rank_rtol", 7, "integer with 400 digits is outside the 64-bit range"),
    ("integer-beyond-int64-matrix", _HEAD + "[system]\nA = [[18446744073709551615]]\nC = [[1]]\n",
     "system.A", 4, "integer (entry [0][0]) 18446744073709551615 is outside the 64-bit range"),
    ("integer-beyond-int64-parameter", _HEAD + _MODEL.format("sins16", "angles = [0, 1, " + "9" * 31 + "]"),
     "model.params.angles", 5, "integer (entry [2]) with 31 digits"),
    ("integer-beyond-int64-expect", _HEAD + _SYS + "[expect]\nmin_decay_rate = -" + "9" * 40 + "\n",
     "expect.min_decay_rate", 7, "outside the 64-bit range"),
    # an integer literal beyond Python's text-to-int limit: tomllib raised a bare ValueError
    ("integer-literal-too-long", _HEAD + _SYS + "[certify]\ndecay_rate = " + "1" * 5000 + "\n",
     "certify.decay_rate", 7, "TOML value cannot be read"),
    # nesting beyond tomllib's recursion (was RecursionError)
    ("deep-array", _HEAD + _SYS + "[expect]\nnote = " + "[" * 3000 + "]" * 3000 + "\n",
     "expect.note", 7, "nested too deeply"),
    ("deep-inline-table", _HEAD + _MODEL.format("ned15", "latitude = " + "{a = " * 3000 + "1" + "}" * 3000),
     "model.params", 5, "nested too deeply"),
    # a nested array as a builder parameter: numpy's message named no parameter
    ("nested-parameter", _HEAD + _MODEL.format("sins16", "angles = [[1, 2], [3]]"),
     "model.params.angles", 5, "must be a number, a string, a boolean or a flat array of them"),
    # overflow inside a builder: a RuntimeWarning on stderr (an error under pytest)
    ("builder-overflow", _HEAD + _MODEL.format("ned15", "latitude = 0.1, velocity = [1e200, 1e200, 1e200]"),
     "model.params", 5, "cannot evaluate these parameter values in binary64 arithmetic"),
    # [certify] decay_rate was only checked by certify_detectability: no key, no line
    ("certify-decay-rate-negative", _HEAD + _SYS + "[certify]\ndecay_rate = -1\n",
     "certify.decay_rate", 7, "must be finite and >= 0, found -1.0"),
    ("certify-decay-factor-above-one", _HEAD + _SYS + "dt = 0.1\n[certify]\ndecay_rate = 2\n",
     "certify.decay_rate", 8, "factor rho in (0, 1], found 2.0"),
    ("certify-decay-rate-nan", _HEAD + _SYS + "[certify]\ndecay_rate = nan\n",
     "certify.decay_rate", 7, "found nan"),
    # [expect] values that could never hold were reported as a failed expectation (exit 1)
    ("expect-rank-negative", _HEAD + _SYS + "[expect]\nrank = -3\n",
     "expect.rank", 7, "must be between 0 and n = 2"),
    ("expect-rank-above-n", _HEAD + _SYS + "[expect]\nrank = 3\n", "expect.rank", 7, "found 3"),
    ("expect-min-decay-rate-nan", _HEAD + _SYS + "[expect]\nmin_decay_rate = nan\n",
     "expect.min_decay_rate", 7, "found nan"),
    # data precision and distance expectations
    ("data-rtol-above-one", _HEAD + _SYS + "[tolerances]\ndata_rtol = 2\n",
     "tolerances.data_rtol", 7, "tolerance data_rtol must be < 1, found 2.0"),
    ("data-rtol-negative", _HEAD + _SYS + "[tolerances]\ndata_rtol = -1e-3\n",
     "tolerances.data_rtol", 7, "must be finite and >= 0"),
    ("data-rtol-string", _HEAD + _SYS + "[tolerances]\ndata_rtol = \"1e-3\"\n",
     "tolerances.data_rtol", 7, "must be a number, found a string"),
    ("distance-lower-min-negative", _HEAD + _SYS + "[expect]\ndistance_lower_min = -1\n",
     "expect.distance_lower_min", 7, "must be a finite number >= 0"),
    ("distance-upper-max-nan", _HEAD + _SYS + "[expect]\ndistance_upper_max = nan\n",
     "expect.distance_upper_max", 7, "found nan"),
    # [synthesize] values accepted at load and refused only by `obscert synthesize`
    ("region-disk-negative-radius", _HEAD + _SYS + "[synthesize.region]\ndisk = [0, -1]\n",
     "synthesize.region.disk", 7, "disk radius must be positive"),
    ("region-sector-too-wide", _HEAD + _SYS + "[synthesize.region]\nsector = 2.0\n",
     "synthesize.region.sector", 7, "0 <= theta < pi/2"),
    ("synthesize-decay-rate-negative", _HEAD + _SYS + "[synthesize]\ndecay_rate = -5\n",
     "synthesize.decay_rate", 7, "must be finite and >= 0, found -5.0"),
    ("max-gain-norm-zero", _HEAD + _SYS + "[synthesize]\nmax_gain_norm = 0\n",
     "synthesize.max_gain_norm", 7, "must be a positive finite number"),
    # a blank name printed as an empty problem name
    ("blank-name", '[problem]\nname = "  "\n' + _SYS, "problem.name", 2, "must be a non-empty string"),
]


@pytest.mark.parametrize(("text", "key", "line", "fragment"), [c[1:] for c in _HOSTILE],
                         ids=[c[0] for c in _HOSTILE])
def test_hostile_values_are_problem_file_errors(tmp_path: Path, text: str, key: str, line: int,
                                                fragment: str) -> None:
    path = tmp_path / "hostile.toml"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    exc = info.value
    assert (exc.file, exc.key, exc.line) == (str(path), key, line)
    assert fragment in str(exc)
    assert len(str(exc)) < 600  # a huge value is described, not printed
