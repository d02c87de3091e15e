"""The benchmark systems (obscert.bench.systems): the flight and the planted sizes."""

from __future__ import annotations

import pytest

from obscert.bench.systems import (
    FLIGHT_MANOEUVRE,
    FLIGHT_P0,
    FLIGHT_SECONDS,
    exact_block_bench_system,
    flight_bench_system,
    planted_bench_system,
)


def test_flight_phases_add_up_to_the_flight():
    assert sum(v for k, v in FLIGHT_MANOEUVRE.items() if k != "acceleration") == FLIGHT_SECONDS
    bs = flight_bench_system()
    assert bs.key == "ned15-flight600" and bs.interval == (0.0, 600.0)
    assert bs.flight is not None and bs.n == 15 == len(FLIGHT_P0)
    a, b = bs.flight(), bs.flight()
    assert a is not b and a(0.0).p == bs.system.p
    assert a(300.0).n == 15
    short = flight_bench_system(60.0)
    assert short.key == "ned15-flight60" and short.interval == pytest.approx((0.0, 60.0))


def test_time_invariant_systems_have_no_interval():
    for bs in (planted_bench_system(8, seed=1), exact_block_bench_system(8, seed=1)):
        assert bs.flight is None and bs.interval is None
    assert planted_bench_system(8, seed=1).system.p == 2
