"""Tests of obscert.problems.schema: the best-effort line of a dotted key in error messages."""

from __future__ import annotations

import pytest

from obscert.errors import ProblemFileError
from obscert.problems import parse_problem


@pytest.mark.parametrize(
    ("text", "key", "line"),
    [
        # dotted key on one line under the top-level table
        ('[problem]\nname = "x"\n[model]\nbuilder = "sins16"\nparams.angel = 1\n', "model.params.angel", 5),
        # a sub-table header for the parameters
        ('[problem]\nname = "x"\n[model]\nbuilder = "sins16"\n[model.params]\ng = 9.8\nangel = 1\n',
         "model.params.angel", 7),
        # a bracket line inside a multi-line array is not a table header
        ('[problem]\nname = "x"\n[system]\nA = [[0.0],\n  [1.0]]\nC = [[1.0]]\nB = [[1.0]]\n'
         'state_names = ["a"]\nbogus = 1\n', "system.bogus", 9),
        # a key that does not occur: the line of its table header
        ('[problem]\nname = "x"\n\n[model]\nparams = {}\n', "model", 4),
    ],
)
def test_error_lines_found_by_scanning(text: str, key: str, line: int) -> None:
    with pytest.raises(ProblemFileError) as info:
        parse_problem(text, path="scan.toml")
    assert info.value.key == key
    assert info.value.line == line
