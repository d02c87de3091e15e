"""Tests of obscert.problems.expectations: the ``[expect]`` checks and the certify-and-check run."""

from __future__ import annotations

import math
from pathlib import Path

from obscert.certify.pipeline import certify_detectability
from obscert.problems import Problem, load_problem, parse_problem
from obscert.problems.expectations import check_expectations, evaluate_problem
from obscert.structure import observability

ROOT = Path(__file__).resolve().parents[2]


def _problem(expect: str, model: str = 'builder = "single_channel_augmented"\n'
             'params = { alpha_gyro = 0.001, alpha_accel = 0.001 }') -> Problem:
    return parse_problem(f'[problem]\nname = "p"\n[model]\n{model}\n[expect]\n{expect}\n')


def test_expectations_hold_and_fail_with_expected_vs_found() -> None:
    good = _problem('rank = 4\nobservable = false\nverdict = "not_detectable"\n'
                    'unobservable_states = ["alpha", "d_omega", "d_w"]')
    outcome = evaluate_problem(good)
    assert outcome.passed and [r.key for r in outcome.results] == [
        "rank", "observable", "verdict", "unobservable_states"]
    bad = _problem('rank = 5\nobservable = true\nverdict = "detectable"\nunobservable_states = ["d_w"]')
    results = check_expectations(bad, outcome.report, outcome.certificate)
    assert not any(r.ok for r in results)
    messages = [r.message for r in results]
    assert messages[0] == "rank: expected 5, found 4 (n = 5)"
    assert messages[1] == "observable: expected True, found False"
    assert messages[2] == "verdict: expected 'detectable', found 'not_detectable' (certificate)"
    assert messages[3] == "unobservable_states: expected ['d_w'], found ['alpha', 'd_omega', 'd_w']"
    assert results[0].expected == 5 and results[0].found == 4


def test_verdict_falls_back_to_structure_without_certificate() -> None:
    prob = _problem('verdict = "not_detectable"')
    [res] = check_expectations(prob, observability(prob.system))
    assert res.ok and "structural verdict" in res.message


def test_min_decay_rate_continuous_and_discrete() -> None:
    prob = _problem("min_decay_rate = 0.0009", model='builder = "single_channel_augmented"\n'
                    "params = { alpha_gyro = -0.001, alpha_accel = -0.001 }")
    cert = certify_detectability(prob.system, decay_rate=0.0009)
    [res] = check_expectations(prob, cert.structure, cert)
    assert res.ok and res.found == cert.best_decay_rate >= cert.decay_rate >= 0.0009
    [res] = check_expectations(prob, cert.structure, None)
    assert not res.ok and "no detectability certificate" in res.message
    # discrete time: rho is compared as a rate per unit time, -ln(rho)/dt
    disc = load_problem(ROOT / "problems" / "examples" / "explicit-discrete.toml")
    out = evaluate_problem(disc)
    [rate] = [r for r in out.results if r.key == "min_decay_rate"]
    assert math.isclose(rate.found, -math.log(out.certificate.best_decay_rate) / 0.1, rel_tol=1e-15)
    assert rate.ok and rate.found < -math.log(0.5) / 0.1  # never beyond the unobservable mode 0.5




def test_expectation_names_are_re_exported_from_problems():
    import obscert.problems as problems
    import obscert.problems.expectations as expectations

    for name in ("ExpectationResult", "ProblemOutcome", "check_expectations", "evaluate_problem"):
        assert getattr(problems, name) is getattr(expectations, name)


def test_distance_expectations_hold_and_fail_with_the_bracket() -> None:
    model = ('builder = "single_channel_augmented"\n'
             "params = { alpha_gyro = -0.001, alpha_accel = -0.001 }")
    prob = _problem("distance_lower_min = 0\ndistance_upper_max = 1", model=model)
    out = evaluate_problem(prob)
    d = out.certificate.distance
    assert out.passed and [r.key for r in out.results] == ["distance_lower_min",
                                                          "distance_upper_max"]
    assert out.results[0].found == d.lower and out.results[1].found == d.upper
    # bounds just beyond the bracket fail, and say what was proven and at which precision
    bad = _problem(f"distance_lower_min = {2 * d.upper!r}\ndistance_upper_max = {0.5 * d.lower!r}",
                   model=model)
    low, high = check_expectations(bad, out.report, out.certificate)
    assert not low.ok and not high.ok
    assert low.message.startswith("distance_lower_min: expected a proven lower bound of the "
                                  "relative distance to non-detectability >= ")
    assert "found the bracket [" in low.message and "decided at data_rtol 1e-09" in low.message
    assert high.message.startswith("distance_upper_max: expected a proven upper bound")
    [missing] = check_expectations(_problem("distance_upper_max = 1", model=model), out.report)
    assert not missing.ok and "no bracket" in missing.message


def test_distance_messages_carry_no_rounding_level_digits() -> None:
    """The shown bounds are rounded in the safe direction to 3 digits."""
    from obscert.tolerances import fmt_bracket

    model = ('builder = "single_channel_augmented"\n'
             "params = { alpha_gyro = -0.001, alpha_accel = -0.001 }")
    out = evaluate_problem(_problem("distance_upper_max = 0", model=model))
    [res] = out.results
    d = out.certificate.distance
    assert f"found the bracket {fmt_bracket(d.lower, d.upper, 3)}, decided at" in res.message
    assert repr(d.upper) not in res.message


def test_data_rtol_of_the_file_decides_the_verdict(tmp_path: Path) -> None:
    text = ('[problem]\nname = "p"\n[model]\nbuilder = "sins16"\n[tolerances]\n'
            'data_rtol = 1e-3\n[expect]\nverdict = "not_detectable"\ndistance_upper_max = 1e-3\n')
    prob = parse_problem(text)
    assert prob.tolerances.data_rtol == 1e-3 and prob.tolerances.rank_rtol == 1e-9
    out = evaluate_problem(prob)
    assert out.passed, [r.message for r in out.results]
    assert out.certificate.data_rtol == 1e-3
