"""Tests of obscert.crosscheck.result: item look-up, the JSON form and the printed table."""

from __future__ import annotations

import json

import numpy as np
import pytest

import obscert as oc
from obscert.crosscheck.result import CheckItem, CrossCheck, Disagreement


def _check(items, disagreements=(), explained=(), notes=()):
    sys = oc.LinearSystem([[0.0, 1.0], [0.0, -1.0]], [[1.0, 0.0]])
    return CrossCheck(consistent=not disagreements, items=tuple(items),
                      disagreements=tuple(disagreements), notes=tuple(notes), system=sys,
                      explained=tuple(explained))


def test_items_are_found_by_name_and_verdicts_skip_comparisons():
    chk = _check([CheckItem("lmi", "detectable", 0.5, "certified"),
                  CheckItem("h2_gain", None, 1e-9, "relative difference", 1e-5)])
    assert chk.item("lmi").value == 0.5
    assert chk.verdicts == {"lmi": "detectable"}
    with pytest.raises(KeyError, match="pbh"):
        chk.item("pbh")


def test_json_form_turns_complex_and_numpy_numbers_into_plain_values():
    dis = Disagreement("lmi vs pbh", {"eigenvalue": np.complex128(0.5 - 2j), "rank": np.int64(3),
                                      "modes": [1 + 1j]}, "boundary")
    chk = _check([CheckItem("pbh", "not_detectable", np.float64(0.25), "mode")], [dis])
    d = json.loads(json.dumps(chk.to_dict()))
    assert d["items"][0]["value"] == 0.25
    assert d["disagreements"][0]["values"] == {"eigenvalue": [0.5, -2.0], "rank": 3,
                                               "modes": [[1.0, 1.0]]}
    assert d["consistent"] is False and d["system_fingerprint"] == chk.system.fingerprint()


def test_table_marks_comparisons_and_lists_every_section():
    items = [CheckItem("h2_gain", None, 1e-9, "relative difference", 1e-5),
             CheckItem("h2_bound", None, 1.0, "x" * 120, 1e-7)]
    chk = _check(items, [Disagreement("h2_bound: H2 observer vs Kalman filter", {"h2_bound": 1.0},
                                      "solver inaccuracy")],
                 [Disagreement("exact vs floating point", {"exact_rank": 2},
                               "rounding removed exact structure")], ["a note"])
    text = str(chk)
    assert "1 disagreement(s)" in text and "agrees" in text and "DIFFERS" in text
    assert "x" * 97 + "..." in text and "x" * 98 not in text
    assert "likely cause: solver inaccuracy" in text and "cause: rounding removed" in text
    assert "explained differences (not inconsistencies):" in text and "  - a note" in text
