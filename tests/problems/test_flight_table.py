"""[flight] problem files: loading, the flight [expect] keys, evaluation and the bundled flights.

Invalid [flight] tables with their golden messages are in tests/data/problems/invalid/flight-*;
hostile values are fuzzed in tests/problems/test_fuzz.py (bad_flights).
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

import obscert as oc
from obscert.errors import ModelError, ProblemFileError
from obscert.models import ned15, sins16
from obscert.models.flight import flight_system, two_position
from obscert.models.ned15 import normal_gravity
from obscert.problems import (
    FlightOutcome,
    evaluate_flight,
    evaluate_problem,
    load_problem,
    parse_problem,
    rank_steps,
)

ROOT = Path(__file__).resolve().parents[2]
FLIGHTS = sorted((ROOT / "problems" / "flights").glob("*.toml"))
LAT = 0.7
HEAD = '[problem]\nname = "f"\n'


def _flight(body: str, expect: str = "", path: Path | None = None):
    text = HEAD + "[flight]\n" + body + ("\n[expect]\n" + expect if expect else "") + "\n"
    if path is not None:
        path.write_text(text, encoding="utf-8")
        return load_problem(path)
    return parse_problem(text, path="f.toml")


STATIONARY = 'builder = "ned15"\nparams = { latitude = 0.7 }\nmanoeuvre = "stationary"\n' \
             'manoeuvre_params = { duration = 30.0 }\n'
DEGREE = "[flight.degree]\nP0 = [100.0, 100.0, 100.0, 1.0, 1.0, 1.0, 1e-4, 1e-4, 1e-4, " \
         "1e-10, 1e-10, 1e-10, 1e-4, 1e-4, 1e-4]\nR = 1.0\n"


# --------------------------------------------------------------------------- loading
def test_named_manoeuvre_loads_with_interval_defaults() -> None:
    prob = _flight(STATIONARY)
    spec = prob.flight
    assert spec.builder == "ned15" and spec.manoeuvre == "stationary"
    assert (spec.t0, spec.tf) == (0.0, 30.0)
    assert spec.degree is None
    assert prob.builder == "ned15" and dict(prob.params) == {"latitude": 0.7}
    # the system at t0 is the builder with the profile's values there
    assert np.array_equal(prob.system.A, ned15(LAT).A)
    assert prob.system.state_names == ned15(LAT).state_names
    assert prob.certify.exact is False and prob.synthesize.vertices == ()


def test_sampled_profile_equals_the_manoeuvre() -> None:
    """The samples of two_position written out give the same system at every time."""
    prof = two_position(20.0, rotation=math.pi / 2, turn_time=5.0)
    rows = ", ".join(str([float(x) for x in row]) for row in prof.attitude)
    body = (f'builder = "ned15"\nparams = {{ latitude = 0.7 }}\n'
            f"times = {list(map(float, prof.times))}\nattitude = [{rows}]\n"
            "velocity = [0.0, 0.0, 0.0]\nt0 = 10.0\ntf = 40.0\n")
    prob = _flight(body)
    ref = flight_system(prof, latitude=LAT)
    for t in (10.0, 21.0, 23.5, 40.0):
        assert np.array_equal(prob.flight.system_at(t).A, ref(t).A)
    assert (prob.flight.t0, prob.flight.tf) == (10.0, 40.0)
    assert prob.flight.manoeuvre is None and prob.flight.profile.interpolation == "linear"


def test_sins16_flight_and_previous_interpolation() -> None:
    body = ('builder = "sins16"\ntimes = [0.0, 10.0, 20.0]\n'
            "attitude = [[0.1, 0.2, 0.1], [0.1, 0.2, 0.6], [0.1, 0.2, 0.6]]\n"
            'interpolation = "previous"\n')
    prob = _flight(body)
    assert prob.system.n == 16
    assert np.array_equal(prob.flight.system_at(9.0).A, sins16(angles=(0.1, 0.2, 0.1)).A)


def test_accelerate_then_turn_takes_the_builder_latitude() -> None:
    body = ('builder = "ned15"\nparams = { latitude = 0.3 }\nmanoeuvre = "accelerate_then_turn"\n'
            "manoeuvre_params = { rest = 5.0, accelerate = 4.0, cruise = 5.0, turn = 5.0, after = 5.0 }\n")
    prob = _flight(body)
    g = normal_gravity(0.3)
    # at rest the body specific force is (0, 0, -g) of the builder's latitude
    assert prob.flight.profile.specific_force[0][2] == pytest.approx(-g, rel=1e-15)


def test_degree_inputs_are_checked_on_loading() -> None:
    prob = _flight(STATIONARY + DEGREE)
    assert prob.flight.degree.R == 1.0 and prob.flight.degree.P0.shape == (15,)
    assert not prob.flight.degree.P0.flags.writeable
    with pytest.raises(ProblemFileError) as info:
        _flight(STATIONARY + "[flight.degree]\nP0 = 1.0\n"
                "R = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n")
    assert info.value.key == "flight.degree.R" and "positive definite" in str(info.value)
    with pytest.raises(ProblemFileError) as info:
        _flight(STATIONARY + "[flight.degree]\nR = 1.0\n")
    assert info.value.key == "flight.degree" and "needs the key 'P0'" in str(info.value)
    with pytest.raises(ProblemFileError) as info:
        _flight(STATIONARY + "[flight.degree]\nP0 = 1.0\nR = 1.0\nQ = [1.0, 1.0]\n")
    assert info.value.key == "flight.degree.Q"  # ned15 has 12 noise inputs (B)


def test_flight_expect_keys_belong_to_flights_only() -> None:
    with pytest.raises(ProblemFileError) as info:
        _flight(STATIONARY, "min_decay_rate = 0.1")
    assert info.value.key == "expect.min_decay_rate" and "interval_rank" in str(info.value)
    with pytest.raises(ProblemFileError) as info:
        parse_problem(HEAD + '[model]\nbuilder = "single_channel"\n[expect]\nratio_min = { x = 0.5 }\n')
    assert info.value.key == "expect.ratio_min" and "needs a [flight] table" in str(info.value)
    with pytest.raises(ProblemFileError) as info:
        _flight(STATIONARY + DEGREE, "ratio_max = {}")
    assert info.value.key == "expect.ratio_max" and "at least one state" in str(info.value)
    with pytest.raises(ProblemFileError) as info:
        _flight(STATIONARY, "interval_rank = 16")
    assert info.value.key == "expect.interval_rank" and "n = 15" in str(info.value)


# --------------------------------------------------------------------------- evaluation
def test_stationary_flight_matches_the_time_invariant_rank() -> None:
    prob = _flight(STATIONARY + DEGREE, 'interval_rank = 12\nobservable = false\n'
                   'ratio_min = { ba_x = 0.9 }\nratio_max = { dr_N = 0.1 }')
    out = evaluate_problem(prob)
    assert isinstance(out, FlightOutcome)
    assert out.interval.rank == oc.observability(ned15(LAT)).rank == 12
    assert set(out.interval.unobservable_states) == set(oc.observability(ned15(LAT)).unobservable_states)
    assert out.verdict == "not_observable" and out.passed and out.certificate is None
    assert [r.key for r in out.results] == ["interval_rank", "observable", "ratio_max.dr_N",
                                            "ratio_min.ba_x"]
    assert out.report is out.interval
    assert rank_steps(out.interval, prob.flight) == [(0.0, 3), (30.0, 12)]


def test_failing_flight_expectations_say_expected_and_found() -> None:
    prob = _flight(STATIONARY + DEGREE, 'interval_rank = 15\nobservable = true\n'
                   'unobservable_states = []\nratio_max = { ba_x = 0.5 }\nratio_min = { dr_N = 0.5 }')
    out = evaluate_problem(prob)
    assert not out.passed and not any(r.ok for r in out.results)
    msgs = [r.message for r in out.results]
    assert msgs[0] == "interval_rank: expected 15, found 12 (n = 15, over [0, 30])"
    assert msgs[1] == "observable: expected True, found False (over [0, 30])"
    assert msgs[2].startswith("unobservable_states: expected [], found ['ba_x', 'ba_y',")
    assert msgs[3].startswith("ratio_max.ba_x: expected at most 0.5, found 0.")
    assert msgs[4].startswith("ratio_min.dr_N: expected at least 0.5, found 0.")
    ratio = out.results[3].found
    assert 0.5 < ratio <= 1.0 and ratio == float(out.degree.ratio[out.degree.states.index("ba_x")])


def test_rotation_makes_the_flight_observable() -> None:
    body = ('builder = "ned15"\nparams = { latitude = 0.7 }\nmanoeuvre = "two_position"\n'
            "manoeuvre_params = { dwell = 30.0, turn_time = 10.0 }\n")
    out = evaluate_problem(_flight(body + DEGREE, "interval_rank = 15\nratio_max = { ba_x = 0.5 }"))
    assert out.verdict == "observable" and out.passed
    steps = rank_steps(out.interval, out.problem.flight)
    assert steps[0] == (0.0, 3) and steps[-1][1] == 15
    assert dict(steps)[30.0] == 12  # still the stationary rank when the rotation starts
    doc = out.to_dict()
    json.dumps(doc, allow_nan=False)
    assert doc["verdict"] == "observable" and doc["kind"] == "flight"
    assert doc["rank_steps"][-1]["rank"] == 15 and doc["passed"] is True
    assert len(doc["degree_of_observability"]["ratio"]) == 15
    text = out.summary()
    assert "verdict:      observable" in text and "rank:         15 of 15" in text
    assert "expect:       ok     interval_rank" in text
    assert "prior std: P0 propagated to tf" in text   # what "prior" means in the table


def test_inconclusive_when_the_interval_analysis_doubts_its_rank() -> None:
    prob = _flight(STATIONARY)
    doubt = SimpleNamespace(reason="halving every step changed the rank (11 -> 12)", observable=False)
    assert FlightOutcome(prob, doubt, None, ()).verdict == "inconclusive"
    sure = SimpleNamespace(reason="", observable=True)
    assert FlightOutcome(prob, sure, None, ()).verdict == "observable"


def test_run_time_model_errors_name_the_flight_key(tmp_path: Path) -> None:
    prob = _flight(STATIONARY + "[flight.degree]\nP0 = 1.0\nR = 1.0\nQ = -1.0\n", path=tmp_path / "q.toml")
    with pytest.raises(ProblemFileError) as info:
        evaluate_flight(prob)
    assert info.value.key == "flight.degree.Q" and "positive semidefinite" in str(info.value)
    assert info.value.file == str(tmp_path / "q.toml") and info.value.line == 11
    with pytest.raises(ModelError, match="no exact route"):
        evaluate_problem(prob, exact=True)


# --------------------------------------------------------------------------- bundled
@pytest.mark.slow
def test_bundled_flights_hold_their_expectations() -> None:
    assert {p.stem for p in FLIGHTS} >= {"stationary", "two-position", "accelerate-then-turn"}
    ranks = {}
    for path in FLIGHTS:
        prob = load_problem(path)
        assert prob.flight is not None and prob.source and prob.description
        assert "Goshen-Meskin" in prob.source or "Groves" in prob.source
        assert prob.expect.interval_rank is not None and prob.expect.ratio_max
        out = evaluate_problem(prob)
        assert out.passed, [r.message for r in out.results if not r.ok]
        assert out.interval.refinement_consistent and out.interval.reason == ""
        ranks[path.stem] = out.interval.rank
    assert ranks["stationary"] == 12 and ranks["two-position"] == 15
    assert ranks["accelerate-then-turn"] == 15 and ranks.get("accelerate-only", 14) == 14


@pytest.mark.slow
def test_process_noise_from_the_file_reaches_the_riccati_route() -> None:
    base = STATIONARY + "[flight.degree]\nP0 = 1e-2\nR = 1.0\n"
    without = evaluate_problem(_flight(base)).degree
    noisy = evaluate_problem(_flight(base + "Q = 1e-6\n")).degree
    assert not without.process_noise and noisy.process_noise
    # process noise keeps the unobservable accelerometer biases at their prior uncertainty
    k = noisy.states.index("ba_x")
    assert noisy.ratio[k] > 0.9 and without.ratio[k] > 0.9
    assert np.all(noisy.ratio >= 0.0) and np.all(noisy.ratio <= 1.0 + 1e-12)
