"""The section "Where the claims hold": the claim's parameter set read off the exact locus."""

from __future__ import annotations

import obscert as oc
from obscert.parametric.text_rendering import shown_equation
from obscert.report.parametric_claims import PARAMETRIC_CASES, holds_on


def test_c2_holds_exactly_on_equal_rates_with_a_stable_rate() -> None:
    case = PARAMETRIC_CASES[0]
    assert case.claim == "C2"
    res = oc.parametric_observability(case.builder, list(case.params))
    text = holds_on(case, res)
    assert "on `alpha_gyro = alpha_accel` with alpha_accel < 0" in text
    assert "rank only, on `alpha_accel = 0`" in text
    assert "every parameter value" not in text  # rank 5 at generic points: C2 fails there


def test_c3_holds_off_the_sets_listed() -> None:
    case = PARAMETRIC_CASES[1]
    fixed = {k: (list(v) if isinstance(v, tuple) else v) for k, v in case.fixed}
    res = oc.parametric_observability(case.builder, list(case.params), fixed)
    assert holds_on(case, res) == "every parameter value off the sets listed"


def test_long_numbers_are_rounded_for_display() -> None:
    shown = shown_equation((("f[0]", "27328854213997137/2348854730185637"),), ())
    assert shown == "f[0] = ~11.63"
    assert shown_equation((), ("40*alpha - 1 = 0",)) == "40*alpha - 1 = 0"
