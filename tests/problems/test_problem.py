"""The loaded problem: the empty expectation, errors of a loaded problem located in its file."""

from __future__ import annotations

from pathlib import Path

from obscert.problems import (
    Expectation,
    load_problem,
)


def test_expectation_empty_flag() -> None:
    assert Expectation().empty
    assert not Expectation(rank=3).empty
    assert Expectation(paper_claim="x", note="y").empty


# --------------------------------------------------------------------------- hostile values
# Each case was an internal error (exit 5) or an unnamed key before the loader checked it;
# (case, text, key, line, fragment of the message).
_HEAD = '[problem]\nname = "x"\n'
_SYS = '[system]\nA = [[-1.0, 0.0], [1.0, -2.0]]\nC = [[1.0, 0.0]]\n'


def test_problem_error_names_the_key_the_message_mentions(tmp_path: Path) -> None:
    from obscert.errors import ModelError
    from obscert.problems import problem_error

    path = tmp_path / "s.toml"
    path.write_text(_HEAD + _SYS + "[synthesize]\nobjective = \"decay\"\ndecay_rate = 0.5\n",
                    encoding="utf-8")
    prob = load_problem(path)
    exc = problem_error(prob, "synthesize", ModelError("decay_rate must be finite and >= 0"))
    assert (exc.file, exc.key, exc.line) == (str(path), "synthesize.decay_rate", 8)
    exc = problem_error(prob, "synthesize", ModelError("no key of the table mentioned"))
    assert (exc.key, exc.line) == ("synthesize", 6)
